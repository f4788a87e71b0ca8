//! From a [`Scene`] to what one frame uploads besides its point and spot
//! lights: everything is made camera-relative (view space) in f64 and only
//! then rounded to f32, so a scene far from the origin keeps its precision
//! near the camera. The point and spot lights stay on the GPU in world space
//! (`crate::light_set`) and a compute pass turns them into view space;
//! [`FrameData`] holds what the frame knows of them (their count, what the
//! lighting key needs, and — kept for the reference and the dump — their f64
//! view-space model), and the renderer keeps it between frames for its allocations.

use glam::{DMat3, DVec3};

use crate::binning::{LightRadii, LightingMode, TileGrid};
use crate::gpu::types::*;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::shader::{GBufferKey, LightingKey};

use crate::binning::{cull_light, influence_radius};
use crate::view_lights::f3;
pub use crate::view_lights::{ViewLight, ViewLightKind, ViewLights};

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

/// Everything a frame uploads. The renderer keeps one and refills it every
/// frame, so its vectors are allocated once.
#[derive(Default)]
pub struct FrameData {
    pub frame: GpuFrame,
    pub materials: Vec<GpuMaterial>,
    /// What the G-buffer's texture path reads of each material (uploaded on textured frames).
    pub surfaces: Vec<GpuSurface>,
    pub instances: Vec<GpuInstance>,
    pub dir_lights: Vec<GpuLight>,
    /// Places of the point and spot light arrays this frame (switched-on
    /// lights, and with handles the empty slots between them).
    pub n_local: u32,
    /// Switched-on point and spot lights.
    pub local_on: u32,
    pub key: Option<LightingKey>,
    pub gbuffer_key: GBufferKey,
    /// The lights in f64 view space (`local` one per place), influence radii
    /// and the CPU's culling records: filled only when the renderer keeps
    /// lights (radii and culling records on tiled frames only).
    pub view_lights: ViewLights,
    pub radii: Vec<LightRadii>,
    pub cull_lights: Vec<GpuCullLight>,
    /// The camera's near-plane distance (binning clips light spheres by it).
    pub near: f32,
    /// The last frame's culling strategy, and the clusters' depth slices (empty unless clusters).
    pub culling: crate::binning::Culling,
    pub slices: crate::binning::SliceTable,
    /// The cluster grid's slices for `Culling::Auto`'s statistic, whichever strategy
    /// the frame runs (empty unless auto): kept apart from `slices`, whose first bound
    /// moves the binning's near plane ([`Self::bin_near`]).
    pub auto_slices: crate::binning::SliceTable,
    has_spot: bool,
    has_specular_light: bool,
    has_light_ambient: bool,
}

impl FrameData {
    /// The near distance binning clips light spheres by: the near plane, or for clusters
    /// the first slice boundary (2⁻²⁰ before it), so a light reaching only that sliver is binned.
    pub fn bin_near(&self) -> f32 {
        self.slices.bounds.first().map_or(self.near, |b| self.near.min(*b))
    }

    /// Gives back what its per-light arrays hold past their use (see `gpu::target::fit_vec`).
    pub fn fit(&mut self) {
        use crate::gpu::target::fit_vec;
        fit_vec(&mut self.materials);
        fit_vec(&mut self.surfaces);
        fit_vec(&mut self.instances);
        fit_vec(&mut self.dir_lights);
        fit_vec(&mut self.view_lights.directional);
        fit_vec(&mut self.view_lights.local);
        fit_vec(&mut self.radii);
        fit_vec(&mut self.cull_lights);
    }

    /// What the frame's point and spot lights are (from the light set's totals).
    pub fn set_lights(&mut self, places: u32, on: u32, has_spot: bool, has_specular: bool, has_ambient: bool) {
        self.n_local = places;
        self.local_on = on;
        self.has_spot = has_spot;
        self.has_specular_light = has_specular;
        self.has_light_ambient = has_ambient;
    }

    /// The CPU twin of the transform's culling records and the f64 radii,
    /// from `view_lights.local` (empty places: radius −1 and the empty record);
    /// cleared unless `tiled`.
    pub fn keep_culling(&mut self, tiled: bool, cutoff: f64) {
        self.radii.clear();
        self.cull_lights.clear();
        if !tiled {
            return;
        }
        for v in &self.view_lights.local {
            if v.source == usize::MAX {
                self.radii.push(LightRadii { radius: -1.0, ambient: -1.0 });
                self.cull_lights.push(crate::light_set::record::empty_cull());
            } else {
                let r = influence_radius(v, cutoff);
                self.radii.push(r);
                self.cull_lights.push(cull_light(v, r));
            }
        }
    }

    /// Refills everything but the lights for this frame, reusing the
    /// allocations; the light set must have been synced for the validated scene.
    /// `culling` is the strategy the frame runs (the setting's, or auto's choice).
    pub fn rebuild(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
        culling: crate::binning::Culling,
        width: u32,
        height: u32,
    ) {
        let view = scene.camera.view_matrix();
        let aspect = width as f64 / height as f64;
        let proj = scene.camera.projection_matrix(aspect);
        let (near, far) = scene.camera.depth_range();
        self.near = near as f32;
        self.culling = culling;
        let ortho = scene.camera.is_orthographic();
        if culling == crate::binning::Culling::Clusters {
            self.slices.rebuild(near, far, ortho, crate::binning::CLUSTER_SLICES);
        } else {
            self.slices.bounds.clear();
        }
        if settings.culling == crate::binning::Culling::Auto {
            self.auto_slices.rebuild(near, far, ortho, crate::binning::CLUSTER_SLICES);
        } else {
            self.auto_slices.bounds.clear();
        }
        self.materials.clear();
        self.materials.extend(scene.materials.iter().map(|m| GpuMaterial {
            ka: f3(m.ka()),
            shininess: (m.shininess * settings.specular.exponent_scale()) as f32,
            kd: f3(m.diffuse),
            alpha: m.alpha as f32,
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
        let tiled = Self::culls(settings) && self.n_local > 0;
        let gouraud = settings.shading == crate::settings::Shading::Gouraud;
        let has_specular = scene.materials.iter().any(|m| m.specular.max_element() > 0.0) && self.has_specular_light;
        let has_light_ambient = self.has_light_ambient;
        self.key = Some(LightingKey {
            has_directional: !self.dir_lights.is_empty(),
            has_local: self.n_local > 0,
            has_spot: self.has_spot,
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
            short_lists: tiled,
        });
        let grid = tiled.then(|| TileGrid::new(width, height, settings.tile_size));
        // The depth handed back is in the camera's own convention: the host's matrix, else reversed Z.
        let (depth_proj, far_depth) = match scene.camera.projection {
            crate::scene::Projection::Matrix { matrix, depth: crate::scene::DepthConvention::Standard } => {
                (matrix, 1.0)
            }
            _ => (proj, 0.0),
        };
        let depth_rows =
            [depth_proj.z_axis.z, depth_proj.w_axis.z, depth_proj.z_axis.w, depth_proj.w_axis.w].map(|v| v as f32);
        self.frame = GpuFrame {
            proj: proj.as_mat4().to_cols_array_2d(),
            ambient: f3(scene.ambient),
            ortho: scene.camera.is_orthographic() as u32,
            background: f3(scene.background),
            n_dir: self.dir_lights.len() as u32,
            size: [width, height],
            n_local: self.n_local,
            exposure: settings.exposure_ev.exp2() as f32,
            tonemap: settings.tonemap as u32,
            tile_size: grid.map_or(0, |g| g.tile_size),
            tiles_x: grid.map_or(0, |g| g.tiles_x),
            tiles_y: grid.map_or(0, |g| g.tiles_y),
            origin: [0, 0],
            far_depth,
            _pad0: 0,
            depth_rows,
        };
    }

    /// Whether frames under `settings` bin their point and spot lights (when
    /// they have any), so the light transform writes culling records.
    pub fn culls(settings: &RenderSettings) -> bool {
        settings.lighting == LightingMode::Tiled && settings.shading != crate::settings::Shading::Gouraud
    }

    /// The lighting variant this frame needs (after `rebuild`).
    pub fn key(&self) -> LightingKey {
        self.key.expect("FrameData::rebuild ran")
    }
}
