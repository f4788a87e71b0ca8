//! glTF 2.0 files (`.gltf` with external or embedded buffers, `.glb`) → [`Scene`].
//!
//! 1. Parse (`buffers`): the `gltf` crate reads the JSON (or the GLB container) and checks
//!    every index in it; required extensions other than `KHR_lights_punctual`
//!    are refused first, by name.
//! 2. Buffers (`buffers`): GLB chunk, `data:` URIs and relative paths, read here (not by the
//!    crate's importer, which would also decode every image we do not use).
//! 3. Accessors (`accessor`): read here with every byte range checked against its buffer
//!    view and buffer, all component types, normalized integers, strides and
//!    sparse substitution; a bad range is an error naming the accessor.
//! 4. Nodes (`nodes`, `mesh`): the default scene's hierarchy, matrix or TRS, composed in f64.
//!    Each triangle primitive becomes one [`Mesh`]; each node × primitive one
//!    [`Instance`]. Strips and fans become lists; points and lines are skipped.
//! 5. Materials, lights and cameras (`material`, `light`, `camera`) are mapped as docs/gltf.md
//!    documents (`metallic_roughness_to_blinn_phong`, [`PHOTOMETRIC_SCALE`]).
//!    Base colour and emissive textures: their images are decoded (PNG, JPEG)
//!    once each, on first use; samplers, texture coordinate sets 0 and 1 and
//!    KHR_texture_transform are kept. An image that is missing, undecodable or
//!    larger than [`LoadOptions::max_texture_size`] is a warning, and the
//!    material keeps its factor.
//! 6. The result passes [`Scene::validate`], or loading fails naming the object.
//!
//! Whatever is skipped or substituted is reported in [`Loaded::warnings`]; a
//! malformed file is an [`Error::Gltf`], never a panic.

// `!(x > 0.0)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod accessor;
mod buffers;
mod camera;
mod extras;
mod label;
mod light;
mod material;
mod mesh;
mod nodes;

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::scene::*;
use label::R;
use material::ImageLoader;

/// Moved to [`crate::builtin`] (it is a benchmark helper); kept here for hosts that call it by this path.
pub use crate::builtin::scatter_lights;
pub use buffers::SUPPORTED_EXTENSIONS;
pub use camera::frame_points;
pub use light::PHOTOMETRIC_SCALE;
pub use material::metallic_roughness_to_blinn_phong;

/// Scene ambient I_a of a loaded file (glTF has none).
pub const DEFAULT_AMBIENT: f64 = 0.03;

/// How to turn a file into a scene.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Index in the file's `cameras` to view through; `None`: the first camera
    /// that a node of the scene places, or automatic framing when there is none.
    pub camera: Option<usize>,
    /// Width / height of the target, for automatic framing (a file's own
    /// cameras always get the target's aspect ratio at render time).
    pub aspect: f64,
    /// Largest image side kept (the device's `max_texture_dimension_2d`); a
    /// larger image is a warning and its material keeps the factor.
    pub max_texture_size: u32,
}

/// WebGPU's default `max_texture_dimension_2d` (desktop GPUs and lavapipe
/// allow more; a device below it makes `Renderer::load_scene` name the image).
pub const DEFAULT_MAX_TEXTURE_SIZE: u32 = 8192;

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { camera: None, aspect: 16.0 / 9.0, max_texture_size: DEFAULT_MAX_TEXTURE_SIZE }
    }
}

/// What a file holds, one line per object, for `tilelight info FILE`.
#[derive(Clone, Debug, Default)]
pub struct Contents {
    /// Meshes and their primitives.
    pub meshes: Vec<String>,
    /// Materials and what of each is used.
    pub materials: Vec<String>,
    /// Textures, images and samplers.
    pub textures: Vec<String>,
    /// KHR_lights_punctual lights.
    pub lights: Vec<String>,
    /// Cameras.
    pub cameras: Vec<String>,
    /// Scenes, nodes, skins, animations, extensions.
    pub other: Vec<String>,
}

/// A loaded file.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The file as a scene, validated.
    pub scene: Scene,
    /// What was skipped or approximated, one line each (the CLI prints them to stderr).
    pub warnings: Vec<String>,
    /// What was chosen: camera, framing, default light (the CLI prints them to stderr too).
    pub notes: Vec<String>,
    /// World-space bounds (min, max) of the drawn geometry; `None` when nothing is drawn.
    pub bounds: Option<(DVec3, DVec3)>,
    /// What the file holds, for `tilelight info`.
    pub contents: Contents,
}

/// Loads a `.gltf` or `.glb` file; external buffers are read relative to it.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Loaded> {
    let path = path.as_ref();
    let fail = |message: String| Error::Gltf { file: path.display().to_string(), message };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    guarded(&bytes, path.parent(), options).map_err(fail)
}

/// Loads glTF or GLB bytes held in memory. `base` is the directory relative
/// URIs are resolved against (`None`: only embedded buffers can be read).
pub fn load_slice(bytes: &[u8], base: Option<&Path>, name: &str, options: &LoadOptions) -> Result<Loaded> {
    guarded(bytes, base, options).map_err(|message| Error::Gltf { file: name.to_string(), message })
}

/// [`load_bytes`] behind `catch_unwind`. The gltf crate unwraps where its validation let
/// a file through (the three cases known are checked before it, in buffers.rs): whatever
/// else it may hold is an error for the host, not a crashed host. Under the fuzzer, whose
/// hook aborts on any panic outside the gltf crates before it unwinds, tilelight's own
/// panics are still findings (docs/robustness.md).
fn guarded(bytes: &[u8], base: Option<&Path>, options: &LoadOptions) -> R<Loaded> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load_bytes(bytes, base, options))).unwrap_or_else(|_| {
        Err("the glTF parser failed on this file (a bug in the gltf crate; please report it)".into())
    })
}

fn load_bytes(bytes: &[u8], base: Option<&Path>, options: &LoadOptions) -> R<Loaded> {
    let (doc, blob) = buffers::parse(bytes)?;
    let buffers = buffers::load_buffers(&doc, blob, base)?;
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    let mut contents = Contents::default();

    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} is used but not supported: ignored"));
        }
    }

    // Materials: the file's, then glTF's default one if a primitive needs it.
    let mut images = ImageLoader::new(&buffers, base, options.max_texture_size);
    let mut materials = material::load_materials(&doc, &mut images, &mut warnings, &mut contents.materials)?;
    let meshes = mesh::load_meshes(&doc, &buffers, &mut materials, &mut warnings, &mut contents.meshes)?;
    if meshes.default_material {
        notes.push("primitives without a material get glTF's default (white, metallic 1, roughness 1)".into());
    }
    contents.textures = images.texture_lines(&doc);
    let images = images.images;

    let placed = nodes::place(&doc, &meshes, &mut warnings, &mut notes)?;
    contents.other.push(format!(
        "{} scenes, {} nodes ({} placed)",
        doc.scenes().len(),
        doc.nodes().len(),
        placed.nodes
    ));
    let nodes::Placed { instances, mut lights, cameras, points, .. } = placed;
    if doc.animations().len() > 0 {
        warnings.push(format!(
            "{} animations skipped: the rest pose (node transforms as stored) is drawn",
            doc.animations().len()
        ));
    }
    contents.other.push(format!("{} skins, {} animations", doc.skins().len(), doc.animations().len()));
    if doc.extensions_used().count() > 0 {
        contents.other.push(format!("extensions used: {}", doc.extensions_used().collect::<Vec<_>>().join(", ")));
    }
    contents.lights = light::light_lines(&doc);
    contents.cameras = camera::camera_lines(&doc, &cameras);

    let bounds = points.iter().fold(None, |acc: Option<(DVec3, DVec3)>, p| match acc {
        None => Some((*p, *p)),
        Some((lo, hi)) => Some((lo.min(*p), hi.max(*p))),
    });
    let camera = camera::choose(&doc, options.camera, &cameras, &points, options.aspect, &mut notes)?;
    if points.is_empty() && !notes.iter().any(|n| n.starts_with("no geometry")) {
        notes.push("no geometry: only the background is drawn".into());
    }

    if lights.is_empty() {
        let forward = (camera.target - camera.eye).normalize();
        lights.push(Light::directional("headlight", forward, DVec3::ZERO, DVec3::splat(0.9), DVec3::splat(0.5)));
        notes.push("no lights in the file: added a directional headlight along the camera's view".into());
    }

    let scene = Scene {
        meshes: meshes.meshes,
        materials,
        instances,
        lights,
        images,
        ambient: DVec3::splat(DEFAULT_AMBIENT),
        background: DVec3::new(0.02, 0.02, 0.03),
        camera,
    };
    scene.validate().map_err(|e| format!("the loaded scene is invalid: {e}"))?;
    Ok(Loaded { scene, warnings, notes, bounds, contents })
}
