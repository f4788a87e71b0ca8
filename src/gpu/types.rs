//! `#[repr(C)]` mirrors of the WGSL structs. Keep in sync with
//! shaders/shared/types.wgsl: `tests/shaders.rs` parses the WGSL with naga and
//! compares every struct's size and member offsets with these.

use bytemuck::{Pod, Zeroable};

pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;
/// An empty slot of the world-space light array (shaders/light_transform.wgsl).
pub const LIGHT_NONE: u32 = 3;
/// Material index in the G-buffer where no geometry was drawn.
pub const BACKGROUND: u32 = u32::MAX;
/// The lighting pass's workgroup side (`@workgroup_size(8, 8, 1)` in
/// shaders/lighting.wgsl): here so that the target check sizes dispatches
/// without depending on the passes.
pub const LIGHTING_WORKGROUP: u32 = 8;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    pub proj: [[f32; 4]; 4],
    pub ambient: [f32; 3],
    pub ortho: u32,
    pub background: [f32; 3],
    pub n_dir: u32,
    pub size: [u32; 2],
    pub n_local: u32,
    pub exposure: f32,
    pub tonemap: u32,
    pub tile_size: u32,
    pub tiles_x: u32,
    pub tiles_y: u32,
    /// Top-left of the frame's rectangle in the host's views.
    pub origin: [u32; 2],
    /// Depth handed back where no geometry covers.
    pub far_depth: f32,
    pub _pad0: u32,
    /// The camera's depth and w rows at z: depth = (a·z + b)/(c·z + d).
    pub depth_rows: [f32; 4],
}

impl GpuFrame {
    /// NDC x and y where u = 0 (u = x/−z, or x orthographic), as the shaders
    /// read it: the w column of an orthographic matrix, minus the z column of a perspective one.
    pub fn proj_offset(&self) -> [f32; 2] {
        let p = &self.proj;
        if self.ortho != 0 {
            [p[3][0], p[3][1]]
        } else {
            [-p[2][0], -p[2][1]]
        }
    }

    /// `proj[0][0]`, `proj[1][1]`.
    pub fn proj_scale(&self) -> [f32; 2] {
        [self.proj[0][0], self.proj[1][1]]
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    pub ka: [f32; 3],
    pub shininess: f32,
    pub kd: [f32; 3],
    /// Base colour alpha factor (what a BLEND layer's alpha starts from).
    pub alpha: f32,
    pub ks: [f32; 3],
    pub _pad1: f32,
    /// The part of K_s the pixel's colour scales (textured frames only).
    pub ks_tint: [f32; 3],
    pub _pad2: f32,
}

/// What the G-buffer pass's texture path needs of a material (shaders/shared/types.wgsl).
/// Each texture's UV transform is two rows of a 2×3 matrix: uv' = (row0·(u, v, 1), row1·(u, v, 1)).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSurface {
    pub base_uv0: [f32; 4],
    pub base_uv1: [f32; 4],
    pub emissive_uv0: [f32; 4],
    pub emissive_uv1: [f32; 4],
    pub emissive: [f32; 3],
    /// Base colour alpha factor.
    pub alpha: f32,
    /// Alpha below this is cut (MASK); −1 for OPAQUE and BLEND (nothing is).
    pub alpha_cutoff: f32,
    /// Texture coordinate set (0 or 1) of the base colour and emissive textures.
    pub base_set: u32,
    pub emissive_set: u32,
    pub _pad0: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 3],
    pub kind: u32,
    pub to_light: [f32; 3],
    pub inv_range: f32,
    pub ambient: [f32; 3],
    pub c0: f32,
    pub diffuse: [f32; 3],
    pub c1: f32,
    pub specular: [f32; 3],
    pub c2: f32,
    pub cos_inner: f32,
    pub cos_outer: f32,
    pub source: u32,
    pub _pad0: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuInstance {
    pub model_view: [[f32; 4]; 4],
    /// `mat3x3<f32>`: three columns, each padded to 16 bytes.
    pub normal_matrix: [[f32; 4]; 3],
    pub material: u32,
    /// 1 when the model → view transform has a negative determinant (a mirror):
    /// its triangles' winding is reversed on screen.
    pub mirrored: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Per-batch constants of the tile bounds and binning passes (shaders/shared/cull.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBinParams {
    /// NDC = proj_scale·u + proj_offset per axis (u = x/−z, or x orthographic).
    pub proj_scale: [f32; 2],
    pub proj_offset: [f32; 2],
    pub near: f32,
    pub ortho: u32,
    pub size: [u32; 2],
    pub tile_size: u32,
    pub coarse_size: u32,
    pub tiles: [u32; 2],
    pub coarse: [u32; 2],
    pub light_begin: u32,
    pub light_count: u32,
    pub n_chunks: u32,
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
    /// First light of the bound window of the light buffers (0 unless the
    /// lights pass the storage-binding limit): shaders index `i − light_base`.
    pub light_base: u32,
    /// Where the lighting pass's overflow path finds the fine tile bounds, the
    /// coarse masks and the batch's culling records in the fine list buffer
    /// (u32 indices; see `gpu::tiles::ListLayout`).
    pub bounds_base: u32,
    pub mask_base: u32,
    pub cull_base: u32,
    /// [`crate::binning::Culling::code`]: what the tile-bounds pass bounds.
    pub culling: u32,
    /// Depth slices per tile: 1, or the clusters' slice count (cell c = slice·tiles + tile).
    pub slices: u32,
    /// `Culling::Auto`: the slices of `slice_table` its statistic counts (0: none).
    pub auto_slices: u32,
    pub _pad3: u32,
    pub _pad4: u32,
    /// The clusters' slice boundaries, depths along −Z ([`crate::binning::SliceTable`]),
    /// `slices + 1` of them in order, four a row.
    pub slice_table: [[f32; 4]; 9],
}

/// What binning knows of a point or spot light: 48 bytes against the 96 of
/// [`GpuLight`], so the binning passes read half the memory per light.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuCullLight {
    pub center: [f32; 3],
    pub radius: f32,
    pub axis: [f32; 3],
    pub ambient_radius: f32,
    pub cos_outer: f32,
    pub sin_outer: f32,
    pub kind: u32,
    pub _pad0: u32,
}

/// A light as the GPU keeps it between frames (shaders/light_transform.wgsl):
/// everything of its shading and culling records that the camera does not
/// change. Its position, direction and radii are in the light's precise part
/// (`light_set::record`), in f64 or as f32 pairs.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuWorldLight {
    pub ambient: [f32; 3],
    pub c0: f32,
    pub diffuse: [f32; 3],
    pub c1: f32,
    pub specular: [f32; 3],
    pub c2: f32,
    pub cos_inner: f32,
    pub cos_outer: f32,
    pub inv_range: f32,
    pub kind: u32,
    pub cull_cos_outer: f32,
    pub cull_sin_outer: f32,
    pub source: u32,
    pub slot: u32,
}

/// The light transform's constants: the camera in the f32 path's form, counts.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTransformParams {
    pub rot_x: [f32; 4],
    pub rot_y: [f32; 4],
    pub rot_z: [f32; 4],
    pub eye_hi: [f32; 3],
    pub count: u32,
    pub eye_lo: [f32; 3],
    pub write_cull: u32,
    pub updates: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// View-space box of a tile's covered pixels, their slab along one normal, and their depth slices.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTileBounds {
    pub lo: [f32; 3],
    pub covered: u32,
    pub hi: [f32; 3],
    pub slab_lo: f32,
    pub axis: [f32; 3],
    pub slab_hi: f32,
    pub depth_mask: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// One level of a prefix sum (shaders/scan.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuScanParams {
    pub n: u32,
    pub in_offset: u32,
    pub out_offset: u32,
    pub sum_offset: u32,
}

/// One vertex of the G-buffer pass: position and normal, mesh-local.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// The second vertex stream of the texture path: texture coordinate sets 0, 1 and the vertex colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuVertexExtra {
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
    pub color: [f32; 4],
}

const _: () = assert!(std::mem::size_of::<GpuFrame>() == 160);
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 64);
const _: () = assert!(std::mem::size_of::<GpuSurface>() == 96);
const _: () = assert!(std::mem::size_of::<GpuVertexExtra>() == 32);
const _: () = assert!(std::mem::size_of::<GpuLight>() == 96);
const _: () = assert!(std::mem::size_of::<GpuInstance>() == 128);
const _: () = assert!(std::mem::size_of::<GpuVertex>() == 24);
const _: () = assert!(std::mem::size_of::<GpuBinParams>() == 256);
const _: () = assert!(std::mem::size_of::<GpuCullLight>() == 48);
const _: () = assert!(std::mem::size_of::<GpuTileBounds>() == 64);
const _: () = assert!(std::mem::size_of::<GpuScanParams>() == 16);

/// A light written on the GPU by a host's shader (shaders/shared/gpu_light_record.wgsl
/// documents each field and `light_set::gpu` the rules it is validated by).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLightRecord {
    pub position: [f32; 3],
    /// 0 off, [`LIGHT_POINT`] or [`LIGHT_SPOT`].
    pub kind: u32,
    pub direction: [f32; 3],
    /// 0: infinite.
    pub range: f32,
    pub ambient: [f32; 3],
    pub c0: f32,
    pub diffuse: [f32; 3],
    pub c1: f32,
    pub specular: [f32; 3],
    pub c2: f32,
    pub cos_inner: f32,
    pub cos_outer: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// The GPU-written lights' validation constants (shaders/gpu_lights.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLightParams {
    pub eye_hi: [f32; 3],
    pub capacity: u32,
    pub eye_lo: [f32; 3],
    pub base: u32,
    pub cutoff: f32,
    pub cap: f32,
    pub source_base: u32,
    pub _pad1: u32,
    pub cutoff64: f64,
    pub _pad0: f64,
}
