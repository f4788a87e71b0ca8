//! The benchmark's scenes: the stress scene and Bevy's `many_lights` sphere,
//! at a fixed light range or at a fixed light density, and what moves from
//! frame to frame ([`Motion`]). The lights are fed to the renderer by handles
//! (`Renderer::lights_mut`), as an engine with many lights would.

use glam::{DQuat, DVec3};

use crate::builtin::{self, SphereParams, StressParams};
use crate::scene::{LightKind, Scene};
use crate::{LightHandle, Renderer};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum BenchScene {
    /// Lights over a 40×40 floor with 64 spheres and boxes (a quarter of them spots).
    Stress,
    /// Bevy's `many_lights`: point lights on a sphere around the camera, which turns every frame.
    Sphere,
}

impl BenchScene {
    pub fn name(&self) -> &'static str {
        match self {
            BenchScene::Stress => "stress",
            BenchScene::Sphere => "sphere",
        }
    }
}

/// What moves between frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Motion {
    /// Nothing (the sphere scene's camera turns all the same: Bevy's `many_lights` does).
    None,
    /// The camera orbits; the lights stay.
    Camera,
    /// 1,000 of the lights move (all of them below 1,000).
    Some,
    /// Every light moves.
    All,
}

impl Motion {
    pub fn name(&self) -> &'static str {
        match self {
            Motion::None => "none",
            Motion::Camera => "camera",
            Motion::Some => "some",
            Motion::All => "all",
        }
    }
}

/// How the bench hands its lights to the renderer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Feed {
    /// By handles (`Renderer::lights_mut`): the calls change what moved, nothing else is read.
    #[default]
    Handles,
    /// In `scene.lights`: each frame the renderer compares every light with the one it holds.
    Scene,
}

impl Feed {
    pub fn name(&self) -> &'static str {
        match self {
            Feed::Handles => "handles",
            Feed::Scene => "scene",
        }
    }
}

/// Where a run's point and spot lights come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum LightSource {
    /// The CPU's light set (fed as `--feed` says).
    #[default]
    Cpu,
    /// Records in the renderer's GPU-written light buffer, written once before
    /// the case (as a host's shader would): the CPU never sees them again.
    Gpu,
}

impl LightSource {
    pub fn name(&self) -> &'static str {
        match self {
            LightSource::Cpu => "cpu",
            LightSource::Gpu => "gpu",
        }
    }
}

/// Lights that move under [`Motion::Some`].
pub const SOME_LIGHTS: usize = 1000;

/// How a light's range follows the light count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Density {
    /// The range stays put: more lights, more lights per pixel.
    Radius,
    /// The range shrinks as 1/√N, so the lights reaching a lit pixel stay about constant.
    Fixed,
}

impl Density {
    pub fn name(&self) -> &'static str {
        match self {
            Density::Radius => "radius",
            Density::Fixed => "fixed",
        }
    }
}

pub use crate::builtin::STRESS_DENSITY_C;

/// The stress scene's range when it is fixed (its default).
pub const STRESS_RADIUS: f64 = 3.0;

/// The sphere scene's range at fixed density: Bevy's 0.3 at 100,000 lights, as 1/√N.
fn sphere_fixed_range(lights: usize) -> f64 {
    0.3 * (100_000.0 / lights.max(1) as f64).sqrt()
}

/// The range of each light in a case.
pub fn light_range(scene: BenchScene, density: Density, lights: usize) -> f64 {
    match (scene, density) {
        (BenchScene::Stress, Density::Radius) => STRESS_RADIUS,
        (BenchScene::Stress, Density::Fixed) => (STRESS_DENSITY_C / lights.max(1) as f64).sqrt(),
        (BenchScene::Sphere, Density::Radius) => 0.3,
        (BenchScene::Sphere, Density::Fixed) => sphere_fixed_range(lights),
    }
}

/// A scene of a benchmark case, and the light positions its animation starts from.
pub struct BenchFrameScene {
    /// The scene with its lights, as they are this frame (the list statistics read them).
    pub scene: Scene,
    pub kind: BenchScene,
    base: Vec<DVec3>,
    range: f64,
    eye: DVec3,
    /// The lights' handles once [`Self::attach`] gave them to a renderer.
    handles: Vec<LightHandle>,
    /// `scene` without its lights: what the renderer is given once the lights are in its set.
    frame: Option<Scene>,
}

pub fn build(kind: BenchScene, density: Density, lights: usize, seed: u64) -> BenchFrameScene {
    let range = light_range(kind, density, lights);
    let scene = match kind {
        BenchScene::Stress => builtin::stress(StressParams { lights, seed, radius: range, ..Default::default() }),
        BenchScene::Sphere => builtin::sphere_lights(SphereParams { lights, seed, frame: 0, range }),
    };
    let base = scene.lights.iter().map(position).collect();
    let eye = scene.camera.eye;
    BenchFrameScene { scene, kind, base, range, eye, handles: Vec::new(), frame: None }
}

fn position(l: &crate::scene::Light) -> DVec3 {
    match &l.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position,
        LightKind::Directional { .. } => DVec3::ZERO,
    }
}

impl BenchFrameScene {
    /// Gives the scene's lights to `renderer`'s light set (emptied first) and
    /// keeps their handles: from then on [`Self::frame_scene`] is what to render.
    pub fn attach(&mut self, renderer: &mut Renderer) -> Result<(), crate::error::SceneError> {
        let set = renderer.lights_mut();
        let old: Vec<LightHandle> = set.iter().map(|(h, _)| h).collect();
        for h in old {
            set.remove(h)?;
        }
        self.handles = self.scene.lights.iter().map(|l| set.add(l.clone())).collect::<Result<_, _>>()?;
        self.frame = Some(Scene { lights: Vec::new(), ..self.scene.clone() });
        Ok(())
    }

    /// Hands the point and spot lights to `renderer` as GPU-written records
    /// (a buffer of `capacity` records, at least the lights; written once
    /// through the queue as a host's shader would write it): the renderer's
    /// CPU light set is emptied, and the frame's scene keeps no light.
    pub fn attach_gpu(&mut self, renderer: &mut Renderer, capacity: Option<u32>) -> anyhow::Result<()> {
        let set = renderer.lights_mut();
        let old: Vec<LightHandle> = set.iter().map(|(h, _)| h).collect();
        for h in old {
            set.remove(h)?;
        }
        let records: Vec<_> = self.scene.lights.iter().filter_map(crate::light_set::gpu::light_record).collect();
        anyhow::ensure!(
            !self.scene.lights.iter().any(|l| matches!(l.kind, crate::LightKind::Directional { .. })),
            "the bench's scenes have no directional lights to keep beside GPU-written ones"
        );
        renderer.enable_gpu_lights(capacity.unwrap_or(0).max(records.len() as u32).max(1))?;
        let buffer = renderer.gpu_lights_buffer().expect("enabled");
        let mut bytes = vec![0u8; crate::GPU_LIGHT_HEADER_BYTES as usize];
        bytes[..4].copy_from_slice(&(records.len() as u32).to_le_bytes());
        bytes.extend_from_slice(bytemuck::cast_slice(&records));
        renderer.queue().write_buffer(buffer, 0, &bytes);
        self.frame = Some(Scene { lights: Vec::new(), ..self.scene.clone() });
        Ok(())
    }

    /// What to hand the renderer: the scene without its lights once attached (they are in its set), else the scene.
    pub fn frame_scene(&self) -> &Scene {
        self.frame.as_ref().unwrap_or(&self.scene)
    }

    /// Sets the scene to frame `frame` (the sphere's camera turns as Bevy's
    /// does, whatever the motion): the stress camera orbits the floor's
    /// centre under [`Motion::Camera`]; under `Some`/`All` lights move (stress:
    /// on a circle of a fifth of their range, so they still reach the floor;
    /// sphere: about the vertical axis, staying on the sphere), by their
    /// handles when attached (`renderer`), and in `scene` either way. Returns
    /// the CPU time spent in the light-set calls (the animation's own
    /// arithmetic is the host's, not counted).
    pub fn set_frame(&mut self, frame: u64, motion: Motion, renderer: Option<&mut Renderer>) -> std::time::Duration {
        let t = frame as f64;
        match self.kind {
            BenchScene::Sphere => self.scene.camera = builtin::sphere_camera(frame),
            BenchScene::Stress if motion == Motion::Camera => {
                let target = self.scene.camera.target;
                self.scene.camera.eye = target + DQuat::from_rotation_y(0.01 * t) * (self.eye - target);
            }
            BenchScene::Stress => {}
        }
        if let Some(f) = self.frame.as_mut() {
            f.camera = self.scene.camera;
        }
        let n = self.scene.lights.len();
        let step = match motion {
            Motion::None | Motion::Camera => return std::time::Duration::ZERO,
            Motion::Some => (n / SOME_LIGHTS).max(1),
            Motion::All => 1,
        };
        let turn = DQuat::from_rotation_y(0.002 * t);
        let r = 0.2 * self.range;
        let set = renderer.filter(|_| !self.handles.is_empty()).map(|r| r.lights_mut());
        let mut moved = Vec::new();
        for i in (0..n).step_by(step).take(if motion == Motion::Some { SOME_LIGHTS } else { n }) {
            let base = self.base[i];
            let p = match self.kind {
                BenchScene::Stress => {
                    let a = 2.399 * i as f64 + 0.3 * t;
                    base + DVec3::new(r * a.cos(), 0.0, r * a.sin())
                }
                BenchScene::Sphere => turn * base,
            };
            match &mut self.scene.lights[i].kind {
                LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position = p,
                LightKind::Directional { .. } => continue,
            }
            moved.push((self.handles.get(i).copied(), p));
        }
        let Some(set) = set else { return std::time::Duration::ZERO };
        let start = crate::clock::thread_cpu_time();
        let wall = std::time::Instant::now();
        for (h, p) in moved {
            set.set_position(h.expect("attached"), p).expect("a bench light moves within range");
        }
        match (start, crate::clock::thread_cpu_time()) {
            (Some(a), Some(b)) => b.saturating_sub(a),
            _ => wall.elapsed(),
        }
    }
}
