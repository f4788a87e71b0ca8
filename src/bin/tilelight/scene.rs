//! The scene options `render` and `accuracy` share, and loading the scene they name.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::ValueEnum;

use tilelight::builtin::{self, scatter_lights, ColonnadeParams, SphereParams, StressParams};
use tilelight::gltf::{load as load_gltf, LoadOptions};
use tilelight::Scene;

#[derive(Clone, Copy, ValueEnum)]
pub enum SceneName {
    Lab,
    Stress,
    /// Bevy's many_lights layout: 100,000 point lights inside a sphere.
    Sphere,
    /// A hall seen along its length: pillars before a far wall, lights through its depth.
    Colonnade,
}

/// Which scene to render. The image size is not here: `render` and `accuracy`
/// default to different sizes, and a glTF camera's aspect needs it ([`SceneOptions::load`]).
#[derive(clap::Args)]
pub struct SceneOptions {
    /// A .gltf or .glb file to render instead of a built-in scene.
    pub file: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "lab", conflicts_with = "file")]
    pub scene: SceneName,
    /// glTF: index of the file's camera to view through (default: the first one placed).
    #[arg(long)]
    pub camera: Option<usize>,
    /// glTF: add N point and spot lights scattered in the scene's bounds (seeded by --seed).
    #[arg(long, default_value_t = 0)]
    pub add_lights: usize,
    /// Number of point and spot lights (stress and colonnade: default 1024; sphere: default 100000).
    #[arg(long)]
    pub lights: Option<usize>,
    /// RNG seed (stress, sphere and colonnade scenes, --add-lights).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Range of each light in scene units (stress scene: default 3; colonnade: 2.5).
    #[arg(long, allow_negative_numbers = true)]
    pub radius: Option<f64>,
    /// Which frame of the sphere scene's camera turn to render.
    #[arg(long, default_value_t = 0)]
    pub frame: u64,
    /// Add N tinted glass panes (BLEND materials, drawn as transparent layers) between the camera and its target.
    #[arg(long, default_value_t = 0)]
    pub panes: usize,
}

impl SceneOptions {
    /// The point and spot lights a built-in scene with a light count (stress, sphere,
    /// colonnade) has at `n` lights; None for the lab and files, whose lights are their own.
    pub fn lights_at(&self, n: usize) -> Option<Vec<tilelight::scene::Light>> {
        if self.file.is_some() || matches!(self.scene, SceneName::Lab) {
            return None;
        }
        let at = SceneOptions { lights: Some(n), file: None, camera: None, ..*self };
        at.load(16, 16).ok().map(|s| s.lights)
    }

    /// The scene, for an image of `width`×`height` (a glTF camera takes its aspect from it).
    pub fn load(&self, width: u32, height: u32) -> Result<Scene> {
        if let Some(r) = self.radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
            bail!("--radius must be finite and > 0, got {r}");
        }
        if self.file.is_none() && (self.camera.is_some() || self.add_lights > 0) {
            bail!("--camera and --add-lights apply to a glTF file (tilelight render FILE.gltf …)");
        }
        let (lights, seed, radius, frame) = (self.lights, self.seed, self.radius, self.frame);
        let mut scene = match (&self.file, self.scene) {
            (Some(path), _) => load_file(path, self.camera, self.add_lights, seed, width, height)?,
            (None, SceneName::Lab) => builtin::lab(),
            (None, SceneName::Stress) => builtin::stress(StressParams {
                lights: lights.unwrap_or(1024),
                seed,
                radius: radius.unwrap_or(3.0),
                ..Default::default()
            }),
            (None, SceneName::Colonnade) => builtin::colonnade(ColonnadeParams {
                lights: lights.unwrap_or(1024),
                seed,
                radius: radius.unwrap_or(2.5),
            }),
            (None, SceneName::Sphere) => builtin::sphere_lights(SphereParams {
                lights: lights.unwrap_or(100_000),
                seed,
                frame,
                ..Default::default()
            }),
        };
        builtin::add_panes(&mut scene, self.panes);
        Ok(scene)
    }

    pub fn name(&self) -> String {
        match &self.file {
            Some(p) => p.file_stem().map_or("gltf".into(), |s| s.to_string_lossy().into_owned()),
            None => match self.scene {
                SceneName::Lab => "lab".into(),
                SceneName::Stress => "stress".into(),
                SceneName::Sphere => "sphere".into(),
                SceneName::Colonnade => "colonnade".into(),
            },
        }
    }
}

/// A glTF file's scene, with its warnings printed to stderr.
pub fn load_file(
    path: &Path,
    camera: Option<usize>,
    add_lights: usize,
    seed: u64,
    width: u32,
    height: u32,
) -> Result<Scene> {
    let options = LoadOptions { camera, aspect: width as f64 / height.max(1) as f64, ..Default::default() };
    let loaded = load_gltf(path, &options).context("cannot load the glTF file")?;
    for n in &loaded.notes {
        eprintln!("note: {n}");
    }
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut scene = loaded.scene;
    if add_lights > 0 {
        match loaded.bounds {
            Some(b) => {
                scatter_lights(&mut scene, b, add_lights, seed);
                eprintln!("note: added {add_lights} point/spot lights in the scene's bounds (seed {seed})");
            }
            None => eprintln!("warning: --add-lights ignored: the file has no geometry to scatter lights in"),
        }
    }
    Ok(scene)
}
