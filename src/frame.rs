//! From a [`Scene`] to what one frame uploads: everything is made
//! camera-relative (view space) in f64 and only then rounded to f32, so a
//! scene far from the origin keeps its precision near the camera.

use glam::{DMat3, DMat4, DVec3};

use crate::binning::{cull_light, influence_radius, LightRadii, LightingMode, TileGrid};
use crate::gpu::types::*;
use crate::scene::{Attenuation, LightKind, Scene};
use crate::settings::RenderSettings;
use crate::shader::{GBufferKey, LightingKey};

/// A light in view space, in f64: what the GPU gets (before rounding) and what
/// the CPU reference shades with.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewLight {
    pub kind: ViewLightKind,
    /// Index in `Scene::lights`.
    pub source: usize,
    pub position: DVec3,
    /// Unit vector towards the light: −direction (directional), −cone
    /// direction (spot); zero for a point light.
    pub to_light: DVec3,
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    pub attenuation: Attenuation,
    pub range: Option<f64>,
    pub cos_inner: f64,
    pub cos_outer: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewLightKind {
    Directional,
    Point,
    Spot,
}

/// The lights of a scene in view space, split as the GPU holds them:
/// directional lights apart, point and spot lights together, switched-off
/// lights left out. Order within each list follows the scene.
#[derive(Clone, Debug, Default)]
pub struct ViewLights {
    pub directional: Vec<ViewLight>,
    pub local: Vec<ViewLight>,
}

impl ViewLights {
    pub fn new(scene: &Scene, view: &DMat4) -> Self {
        let mut out = ViewLights::default();
        out.rebuild(scene, view);
        out
    }

    /// Refills the lists, keeping their allocations.
    pub fn rebuild(&mut self, scene: &Scene, view: &DMat4) {
        let rot = DMat3::from_mat4(*view);
        let out = self;
        out.directional.clear();
        out.local.clear();
        for (i, l) in scene.lights.iter().enumerate().filter(|(_, l)| l.on) {
            let base = |kind, position, to_light, attenuation, range, cos_inner, cos_outer| ViewLight {
                kind,
                source: i,
                position,
                to_light,
                ambient: l.ambient,
                diffuse: l.diffuse,
                specular: l.specular,
                attenuation,
                range,
                cos_inner,
                cos_outer,
            };
            match &l.kind {
                LightKind::Directional { direction } => out.directional.push(base(
                    ViewLightKind::Directional,
                    DVec3::ZERO,
                    (rot * -*direction).normalize(),
                    Attenuation::NONE,
                    None,
                    0.0,
                    0.0,
                )),
                LightKind::Point { position, attenuation, range } => out.local.push(base(
                    ViewLightKind::Point,
                    view.transform_point3(*position),
                    DVec3::ZERO,
                    *attenuation,
                    *range,
                    0.0,
                    0.0,
                )),
                LightKind::Spot { position, direction, attenuation, range, inner, outer } => out.local.push(base(
                    ViewLightKind::Spot,
                    view.transform_point3(*position),
                    (rot * -*direction).normalize(),
                    *attenuation,
                    *range,
                    inner.cos(),
                    outer.cos(),
                )),
            }
        }
    }

    pub fn has_spot(&self) -> bool {
        self.local.iter().any(|l| l.kind == ViewLightKind::Spot)
    }
}

fn f3(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

impl ViewLight {
    pub fn to_gpu(&self) -> GpuLight {
        GpuLight {
            position: f3(self.position),
            kind: match self.kind {
                ViewLightKind::Directional => LIGHT_DIRECTIONAL,
                ViewLightKind::Point => LIGHT_POINT,
                ViewLightKind::Spot => LIGHT_SPOT,
            },
            to_light: f3(self.to_light),
            inv_range: self.range.map_or(0.0, |r| (1.0 / r) as f32),
            ambient: f3(self.ambient),
            c0: self.attenuation.c0 as f32,
            diffuse: f3(self.diffuse),
            c1: self.attenuation.c1 as f32,
            specular: f3(self.specular),
            c2: self.attenuation.c2 as f32,
            cos_inner: self.cos_inner as f32,
            cos_outer: self.cos_outer as f32,
            source: self.source as u32,
            _pad0: 0,
        }
    }
}

/// A texture's UV transform as the two rows the shader dots with (u, v, 1).
fn uv_rows(t: Option<&crate::scene::TextureRef>) -> ([f32; 4], [f32; 4]) {
    let m = t.map_or(DMat3::IDENTITY, |t| t.transform.matrix());
    let row = |r: usize| [m.x_axis[r] as f32, m.y_axis[r] as f32, m.z_axis[r] as f32, 0.0];
    (row(0), row(1))
}

fn surface(m: &crate::scene::Material) -> GpuSurface {
    let (base_uv0, base_uv1) = uv_rows(m.base_color_texture.as_ref());
    let (emissive_uv0, emissive_uv1) = uv_rows(m.emissive_texture.as_ref());
    GpuSurface {
        base_uv0,
        base_uv1,
        emissive_uv0,
        emissive_uv1,
        emissive: f3(m.emissive),
        alpha: m.alpha as f32,
        alpha_cutoff: match m.alpha_mode {
            crate::scene::AlphaMode::Mask { cutoff } => cutoff as f32,
            _ => -1.0,
        },
        base_set: m.base_color_texture.map_or(0, |t| t.texcoord),
        emissive_set: m.emissive_texture.map_or(0, |t| t.texcoord),
        _pad0: 0,
    }
}

/// Everything a frame uploads, ready for `queue.write_buffer`. The renderer
/// keeps one and refills it every frame, so its vectors are allocated once.
#[derive(Default)]
pub struct FrameData {
    pub frame: GpuFrame,
    pub materials: Vec<GpuMaterial>,
    /// What the G-buffer's texture path reads of each material (uploaded on textured frames).
    pub surfaces: Vec<GpuSurface>,
    pub instances: Vec<GpuInstance>,
    pub dir_lights: Vec<GpuLight>,
    pub local_lights: Vec<GpuLight>,
    pub key: Option<LightingKey>,
    pub gbuffer_key: GBufferKey,
    pub view_lights: ViewLights,
    /// Influence radii and culling records of `local_lights` (tiled frames only).
    pub radii: Vec<LightRadii>,
    pub cull_lights: Vec<GpuCullLight>,
    /// The camera's near-plane distance (binning clips light spheres by it).
    pub near: f32,
}

impl FrameData {
    /// Refills every list for this frame, reusing the allocations; the scene
    /// must have been validated.
    pub fn rebuild(&mut self, scene: &Scene, settings: &RenderSettings, width: u32, height: u32) {
        let view = scene.camera.view_matrix();
        let aspect = width as f64 / height as f64;
        let proj = scene.camera.projection_matrix(aspect);
        self.view_lights.rebuild(scene, &view);
        self.near = match scene.camera.projection {
            crate::scene::Projection::Perspective { near, .. }
            | crate::scene::Projection::Orthographic { near, .. } => near as f32,
        };
        self.materials.clear();
        self.materials.extend(scene.materials.iter().map(|m| GpuMaterial {
            ka: f3(m.ka()),
            shininess: (m.shininess * settings.specular.exponent_scale()) as f32,
            kd: f3(m.diffuse),
            _pad0: 0.0,
            ks: f3(m.specular),
            _pad1: 0.0,
            ks_tint: f3(m.specular_tint),
            _pad2: 0.0,
        }));
        let used = |f: &dyn Fn(&crate::scene::Instance) -> bool| scene.instances.iter().any(f);
        let textured =
            used(&|i| scene.materials[i.material].needs_texture_path() || scene.meshes[i.mesh].colors.is_some());
        let emissive = used(&|i| scene.materials[i.material].emits());
        let compact = settings.gbuffer == crate::settings::GBufferPrecision::Compact;
        self.gbuffer_key = GBufferKey { textured: textured || emissive, emissive, compact };
        self.surfaces.clear();
        if textured {
            self.surfaces.extend(scene.materials.iter().map(surface));
        }
        self.instances.clear();
        self.instances.extend(scene.instances.iter().map(|inst| {
            let mv = view * inst.transform;
            let m3 = DMat3::from_mat4(mv);
            let nm = m3.inverse().transpose();
            let col = |c: DVec3| [c.x as f32, c.y as f32, c.z as f32, 0.0];
            GpuInstance {
                model_view: mv.as_mat4().to_cols_array_2d(),
                normal_matrix: [col(nm.x_axis), col(nm.y_axis), col(nm.z_axis)],
                material: inst.material as u32,
                mirrored: (m3.determinant() < 0.0) as u32,
                ..Default::default()
            }
        }));
        self.dir_lights.clear();
        self.dir_lights.extend(self.view_lights.directional.iter().map(ViewLight::to_gpu));
        self.local_lights.clear();
        self.local_lights.extend(self.view_lights.local.iter().map(ViewLight::to_gpu));
        let gouraud = settings.shading == crate::settings::Shading::Gouraud;
        let tiled = settings.lighting == LightingMode::Tiled && !self.local_lights.is_empty() && !gouraud;
        self.radii.clear();
        self.cull_lights.clear();
        if tiled {
            let cutoff = settings.cutoff;
            self.radii.extend(self.view_lights.local.iter().map(|l| influence_radius(l, cutoff)));
            self.cull_lights.extend(self.view_lights.local.iter().zip(&self.radii).map(|(l, r)| cull_light(l, *r)));
        }
        let lights_on = || scene.lights.iter().filter(|l| l.on);
        let has_specular = scene.materials.iter().any(|m| m.specular.max_element() > 0.0)
            && lights_on().any(|l| l.specular.max_element() > 0.0);
        let has_light_ambient = lights_on().any(|l| l.ambient.max_element() > 0.0);
        self.key = Some(LightingKey {
            has_directional: !self.dir_lights.is_empty(),
            has_local: !self.local_lights.is_empty(),
            has_spot: self.view_lights.has_spot(),
            // One pipeline for both models where neither is compiled in.
            specular: if has_specular {
                settings.specular.shader_model()
            } else {
                crate::shader::SpecularModel::BlinnPhong
            },
            tiled,
            accumulate: false,
            has_specular,
            has_light_ambient,
            tile_size: if tiled { settings.tile_size } else { 0 },
            infinite_viewer: settings.viewer == crate::settings::Viewer::Infinite,
            f16: settings.arithmetic == crate::settings::Arithmetic::F16,
            gouraud,
            // Gouraud lights with the materials alone: no per-pixel colour or emission.
            textured: self.gbuffer_key.textured && !gouraud,
            emissive: self.gbuffer_key.emissive && !gouraud,
            compact,
        });
        let grid = tiled.then(|| TileGrid::new(width, height, settings.tile_size));
        self.frame = GpuFrame {
            proj: proj.as_mat4().to_cols_array_2d(),
            ambient: f3(scene.ambient),
            ortho: scene.camera.is_orthographic() as u32,
            background: f3(scene.background),
            n_dir: self.dir_lights.len() as u32,
            size: [width, height],
            n_local: self.local_lights.len() as u32,
            exposure: settings.exposure_ev.exp2() as f32,
            tonemap: settings.tonemap as u32,
            tile_size: grid.map_or(0, |g| g.tile_size),
            tiles_x: grid.map_or(0, |g| g.tiles_x),
            tiles_y: grid.map_or(0, |g| g.tiles_y),
        };
    }

    /// The lighting variant this frame needs (after `rebuild`).
    pub fn key(&self) -> LightingKey {
        self.key.expect("FrameData::rebuild ran")
    }
}
