//! The benchmark's scenes: the stress scene and Bevy's `many_lights` sphere,
//! at a fixed light range or at a fixed light density, with lights still or
//! moving every frame.

use glam::{DQuat, DVec3};

use crate::builtin::{self, SphereParams, StressParams};
use crate::scene::{LightKind, Scene};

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

/// The stress scene's fixed-density constant: range R = √(C/N). A light of
/// range R at a height uniform in [0.1 R, R] lights about 0.63·πR² of the
/// 1600-unit floor, so C = 16·1600/(0.63π) would give 16 lights a floor
/// pixel; C was then set from the measured count (the benchmark reports it
/// per row, `contributing_per_px`).
pub const STRESS_DENSITY_C: f64 = 12_934.0;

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
    pub scene: Scene,
    pub kind: BenchScene,
    base: Vec<DVec3>,
    range: f64,
}

pub fn build(kind: BenchScene, density: Density, lights: usize, seed: u64) -> BenchFrameScene {
    let range = light_range(kind, density, lights);
    let scene = match kind {
        BenchScene::Stress => builtin::stress(StressParams { lights, seed, radius: range, ..Default::default() }),
        BenchScene::Sphere => builtin::sphere_lights(SphereParams { lights, seed, frame: 0, range }),
    };
    let base = scene.lights.iter().map(position).collect();
    BenchFrameScene { scene, kind, base, range }
}

fn position(l: &crate::scene::Light) -> DVec3 {
    match &l.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position,
        LightKind::Directional { .. } => DVec3::ZERO,
    }
}

impl BenchFrameScene {
    /// Sets the scene to frame `frame`: the sphere's camera turns as Bevy's
    /// does; with `moving`, every light moves too (stress: on a circle of a
    /// fifth of its range, so it still reaches the floor; sphere: the lights
    /// turn about the vertical axis, staying on the sphere).
    pub fn set_frame(&mut self, frame: u64, moving: bool) {
        if self.kind == BenchScene::Sphere {
            self.scene.camera = builtin::sphere_camera(frame);
        }
        if !moving {
            return;
        }
        let t = frame as f64;
        let turn = DQuat::from_rotation_y(0.002 * t);
        let r = 0.2 * self.range;
        for (i, (l, base)) in self.scene.lights.iter_mut().zip(&self.base).enumerate() {
            let p = match self.kind {
                BenchScene::Stress => {
                    let a = 2.399 * i as f64 + 0.3 * t;
                    *base + DVec3::new(r * a.cos(), 0.0, r * a.sin())
                }
                BenchScene::Sphere => turn * *base,
            };
            match &mut l.kind {
                LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position = p,
                LightKind::Directional { .. } => {}
            }
        }
    }
}
