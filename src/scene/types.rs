//! The scene's types: what a host builds and [`super::Scene::validate`] checks.

use std::sync::Arc;

use glam::{DMat3, DMat4, DVec2, DVec3};

/// An RGB triple in linear space (intensity or reflectance, per channel).
pub type Rgb = DVec3;

/// A triangle mesh in its own model space.
///
/// Vertex data is f32 because it is mesh-local (small coordinates); where the
/// mesh sits in the world is the instance's f64 transform.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// For error messages and `tilelight info`.
    pub name: String,
    /// Vertex positions in model space.
    pub positions: Vec<[f32; 3]>,
    /// Per-vertex normals. `None`, or a zero-length entry, is repaired at
    /// upload from the area-weighted normals of the faces around the vertex.
    pub normals: Option<Vec<[f32; 3]>>,
    /// Triangle list.
    pub indices: Vec<u32>,
    /// Texture coordinate sets (glTF's TEXCOORD_0, TEXCOORD_1): one entry per
    /// vertex each, (0, 0) at the image's top-left corner as in glTF. Only the
    /// first two sets can be sampled.
    pub texcoords: Vec<Vec<[f32; 2]>>,
    /// Linear RGBA vertex colours in [0, 1] (glTF's COLOR_0): they multiply the
    /// base colour (RGB: K_d, K_a and the tinted part of K_s; A: the alpha MASK tests).
    pub colors: Option<Vec<[f32; 4]>>,
}

/// A decoded image: 8-bit RGBA rows from the top-left, colour channels
/// sRGB-encoded (as glTF stores base colour and emissive textures), alpha linear.
/// Shared (`Arc`) so that cloning a scene does not copy its pixels.
#[derive(Clone, Debug)]
pub struct Image {
    /// For error messages.
    pub name: String,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// width × height × 4 bytes.
    pub rgba8: Arc<Vec<u8>>,
}

impl Image {
    /// An image of `width` × `height` RGBA8 pixels (checked by [`super::Scene::validate`], not here).
    pub fn new(name: &str, width: u32, height: u32, rgba8: Vec<u8>) -> Self {
        Image { name: name.to_string(), width, height, rgba8: Arc::new(rgba8) }
    }
}

/// How texture coordinates outside [0, 1] fold back (glTF's wrapS/wrapT).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The image tiles the plane.
    #[default]
    Repeat,
    /// Coordinates clamp to the edge texels.
    ClampToEdge,
    /// Every other tile is mirrored.
    MirroredRepeat,
}

/// How a texture is sampled between texels (or between mip levels).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear (or linear between mips).
    #[default]
    Linear,
}

/// A texture's sampler (glTF's `samplers`); the default is glTF's usual
/// choice where a file names none: repeat, bilinear, trilinear between mips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sampler {
    /// Along u (glTF wrapS).
    pub wrap_u: Wrap,
    /// Along v (glTF wrapT).
    pub wrap_v: Wrap,
    /// Magnification: a texel covers several pixels.
    pub mag: Filter,
    /// Minification within a mip level.
    pub min: Filter,
    /// Filtering between mip levels; `None` samples the full-size image only
    /// (glTF's minFilter NEAREST or LINEAR).
    pub mipmap: Option<Filter>,
}

/// KHR_texture_transform: uv' = T(offset) · R(rotation) · S(scale) · uv.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last, in UV units.
    pub offset: DVec2,
    /// Radians, counter-clockwise in UV space as the extension defines it.
    pub rotation: f64,
    /// Applied first, per axis.
    pub scale: DVec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform { offset: DVec2::ZERO, rotation: 0.0, scale: DVec2::ONE }
    }
}

impl UvTransform {
    /// The 3×3 matrix of the extension (column-major; uv' = M · (u, v, 1)).
    pub fn matrix(&self) -> DMat3 {
        let (s, c) = self.rotation.sin_cos();
        let t = DMat3::from_cols(DVec3::X, DVec3::Y, DVec3::new(self.offset.x, self.offset.y, 1.0));
        let r = DMat3::from_cols(DVec3::new(c, -s, 0.0), DVec3::new(s, c, 0.0), DVec3::Z);
        let sc = DMat3::from_diagonal(DVec3::new(self.scale.x, self.scale.y, 1.0));
        t * r * sc
    }
}

/// A material's use of an image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index in [`Scene::images`].
    pub image: usize,
    /// Wrapping and filtering.
    pub sampler: Sampler,
    /// Which of the mesh's [`Mesh::texcoords`] sets (0 or 1).
    pub texcoord: u32,
    /// KHR_texture_transform, identity by default.
    pub transform: UvTransform,
}

impl TextureRef {
    /// Image `image`, sampled with glTF's defaults from texture coordinate set 0.
    pub fn new(image: usize) -> Self {
        TextureRef { image, sampler: Sampler::default(), texcoord: 0, transform: UvTransform::default() }
    }
}

/// glTF's alphaMode. OPAQUE and MASK surfaces go into the G-buffer; BLEND
/// surfaces are layers composited over it (docs/transparency.md).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    #[default]
    Opaque,
    /// Pixels whose alpha (base alpha × texture alpha × vertex alpha) is below
    /// `cutoff` are not drawn (what lies behind them shows).
    Mask {
        /// glTF's alphaCutoff (0.5 where a file gives none).
        cutoff: f64,
    },
    /// A transparent layer: shaded per fragment from its cluster's light list and
    /// composited over what lies behind it with alpha = base alpha × texture
    /// alpha × vertex alpha, nearest last, in f32 (docs/transparency.md).
    Blend,
}

/// A Blinn-Phong material: K_a, K_d, K_s per RGB channel and the shininess n,
/// plus what textures and vertex colours add to it.
///
/// A pixel's colour c (base colour texture × vertex colour, RGB, 1 without
/// either) scales K_a and K_d, and K_s by its tinted part:
/// K_s(c) = K_s + specular_tint ⊙ (c − 1). Emission E = emissive ⊙ texture is
/// added after lighting.
#[derive(Clone, Debug)]
pub struct Material {
    /// For error messages.
    pub name: String,
    /// K_a; `None` means K_a = K_d (as the seed's shader does).
    pub ambient: Option<Rgb>,
    /// K_d.
    pub diffuse: Rgb,
    /// K_s.
    pub specular: Rgb,
    /// The exponent n of the specular term (of Blinn-Phong's N·H; the Phong
    /// switch uses it on R·V).
    pub shininess: f64,
    /// The part of K_s that the pixel's colour scales, 0 ≤ tint ≤ K_s (glTF:
    /// a metal's highlight takes its base colour, base·metallic).
    pub specular_tint: Rgb,
    /// The base colour image, sRGB-decoded, multiplying K_a and K_d.
    pub base_color_texture: Option<TextureRef>,
    /// Base colour alpha (glTF's `baseColorFactor[3]`); [`AlphaMode::Mask`] and
    /// [`AlphaMode::Blend`] read it.
    pub alpha: f64,
    /// Opaque, cut by alpha, or a blended layer.
    pub alpha_mode: AlphaMode,
    /// Linear emitted radiance, added to the lit colour (×emissive texture if any).
    pub emissive: Rgb,
    /// The emissive image, sRGB-decoded, multiplying `emissive`.
    pub emissive_texture: Option<TextureRef>,
}

impl Material {
    /// An untextured opaque material with K_a = K_d and no emission.
    pub fn new(name: &str, diffuse: Rgb, specular: Rgb, shininess: f64) -> Self {
        Material {
            name: name.to_string(),
            ambient: None,
            diffuse,
            specular,
            shininess,
            specular_tint: DVec3::ZERO,
            base_color_texture: None,
            alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            emissive: DVec3::ZERO,
            emissive_texture: None,
        }
    }

    /// Whether the material emits (an emissive texture with a zero factor does not).
    pub fn emits(&self) -> bool {
        self.emissive.max_element() > 0.0
    }

    /// Whether drawing it needs the texture path of the G-buffer pass (its
    /// colour varies per pixel, it can be cut by alpha, or it emits).
    pub fn needs_texture_path(&self) -> bool {
        self.base_color_texture.is_some() || matches!(self.alpha_mode, AlphaMode::Mask { .. }) || self.emits()
    }

    /// Whether it is drawn as a transparent layer rather than into the G-buffer.
    pub fn is_layer(&self) -> bool {
        self.alpha_mode == AlphaMode::Blend
    }

    /// K_a as used by the lighting model (K_d where none is given).
    pub fn ka(&self) -> Rgb {
        self.ambient.unwrap_or(self.diffuse)
    }
}

/// One placed copy of a mesh.
#[derive(Clone, Debug)]
pub struct Instance {
    /// Index in [`Scene::meshes`].
    pub mesh: usize,
    /// Index in [`Scene::materials`].
    pub material: usize,
    /// Model → world, in f64. A negative determinant (a mirror, common in
    /// exported files) is allowed: the G-buffer pass then swaps which side
    /// of its triangles counts as the front, so normals still face outwards.
    pub transform: DMat4,
}

/// Distance attenuation f(d) = min(1, 1 / (c0 + c1·d + c2·d²)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    /// The constant term.
    pub c0: f64,
    /// The linear term.
    pub c1: f64,
    /// The quadratic term.
    pub c2: f64,
}

impl Attenuation {
    /// f(d) = 1: no fall-off with distance.
    pub const NONE: Attenuation = Attenuation { c0: 1.0, c1: 0.0, c2: 0.0 };
    /// f(d) = min(1, 1 / (c0 + c1·d + c2·d²)).
    pub fn new(c0: f64, c1: f64, c2: f64) -> Self {
        Attenuation { c0, c1, c2 }
    }
}

/// What kind of light, with its geometry.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// A light at infinity shining along `direction` (no attenuation, never binned).
    Directional {
        /// The direction the light travels (world space; need not be unit length).
        direction: DVec3,
    },
    /// A light at a point, shining every way.
    Point {
        /// World space.
        position: DVec3,
        /// The fall-off with distance.
        attenuation: Attenuation,
        /// glTF-style range R: contribution × clamp(1 − (d/R)⁴, 0, 1)²; `None` = infinite.
        range: Option<f64>,
    },
    /// A point light limited to a cone, full inside `inner` and fading to zero at `outer`.
    Spot {
        /// World space.
        position: DVec3,
        /// The direction the cone points to.
        direction: DVec3,
        /// The fall-off with distance.
        attenuation: Attenuation,
        /// As a point light's range.
        range: Option<f64>,
        /// Half-angle in radians of the full-intensity cone, 0 ≤ inner ≤ outer.
        inner: f64,
        /// Half-angle in radians past which the light is zero, outer ≤ π/2.
        outer: f64,
    },
}

/// A light with the seed's three per-light intensities.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// For error messages and the dump.
    pub name: String,
    /// Directional, point or spot, with its geometry.
    pub kind: LightKind,
    /// I_a of the light: added as I_a ⊙ K_a, attenuated with distance (not by N·L or a cone).
    pub ambient: Rgb,
    /// I_d: scaled by K_d and max(N·L, 0).
    pub diffuse: Rgb,
    /// I_s: scaled by K_s and the specular power.
    pub specular: Rgb,
    /// Switched off lights stay in the scene but contribute nothing.
    pub on: bool,
}

impl Light {
    /// A directional light with its three intensities.
    pub fn directional(name: &str, direction: DVec3, ambient: Rgb, diffuse: Rgb, specular: Rgb) -> Self {
        Light { name: name.into(), kind: LightKind::Directional { direction }, ambient, diffuse, specular, on: true }
    }

    /// A point light of one colour (diffuse = specular = `color`, no ambient, infinite range).
    pub fn point(name: &str, position: DVec3, color: Rgb, attenuation: Attenuation) -> Self {
        Light {
            name: name.into(),
            kind: LightKind::Point { position, attenuation, range: None },
            ambient: DVec3::ZERO,
            diffuse: color,
            specular: color,
            on: true,
        }
    }

    /// A spot light of one colour (as [`Light::point`]) with cone half-angles `inner` ≤ `outer`.
    #[allow(clippy::too_many_arguments)]
    pub fn spot(
        name: &str,
        position: DVec3,
        direction: DVec3,
        color: Rgb,
        attenuation: Attenuation,
        inner: f64,
        outer: f64,
    ) -> Self {
        Light {
            name: name.into(),
            kind: LightKind::Spot { position, direction, attenuation, range: None, inner, outer },
            ambient: DVec3::ZERO,
            diffuse: color,
            specular: color,
            on: true,
        }
    }

    /// "directional", "point" or "spot", as messages and the dump spell it.
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            LightKind::Directional { .. } => "directional",
            LightKind::Point { .. } => "point",
            LightKind::Spot { .. } => "spot",
        }
    }

    /// Sets the range R of a point or spot light (no effect on a directional one).
    pub fn with_range(mut self, r: Option<f64>) -> Self {
        match &mut self.kind {
            LightKind::Point { range, .. } | LightKind::Spot { range, .. } => *range = r,
            LightKind::Directional { .. } => {}
        }
        self
    }
}

/// How the camera maps view space to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians; near and far distances along −Z.
    /// `far` may be `f64::INFINITY` (glTF's absent `zfar`): reversed Z then
    /// maps depth to near/distance, which never reaches 0.
    Perspective {
        /// Vertical field of view, radians.
        fovy: f64,
        /// Near plane distance, > 0.
        near: f64,
        /// Far plane distance, > near, or infinite.
        far: f64,
    },
    /// Height of the view volume in world units.
    Orthographic {
        /// World units from the bottom of the image to the top.
        height: f64,
        /// Near plane distance.
        near: f64,
        /// Far plane distance, > near.
        far: f64,
    },
    /// The host's own view → clip matrix (glam's column-major `DMat4`, clip
    /// w = −z for a perspective, w = 1 for an orthographic projection), used
    /// as given at every target size: off-centre frusta (a TAA sub-pixel
    /// jitter, an asymmetric VR eye) included. x and y may each depend on
    /// their own axis and on depth (a perspective's offsets, `m.z_axis.x`
    /// and `.y`) or be translated (an orthographic's, `m.w_axis.x` and `.y`);
    /// depth must come from z alone: an oblique near plane (a clip-plane
    /// trick that puts x or y into depth) is refused, as are skewed and
    /// mirrored projections. [`Camera::validate`] says which rule failed.
    Matrix {
        /// View → clip, in the host's depth convention.
        matrix: DMat4,
        /// How `matrix` maps depth into wgpu's [0, 1].
        depth: DepthConvention,
    },
}

/// How a projection maps depth into wgpu's clip-space depth range [0, 1].
/// Inside, tilelight always works in reversed Z; the host's convention is
/// read from its matrix and used for the depth it hands back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthConvention {
    /// Near plane at 0, far plane at 1 (wgpu's and Direct3D's default).
    Standard,
    /// Near plane at 1, far plane at 0 (better f32 precision far away; the
    /// far plane may be at infinity).
    Reversed,
}

/// What the renderer needs of a projection: NDC = `scale`·u + `offset` per
/// axis, u being x/(−z) (perspective) or x (orthographic) in view space,
/// and the depth range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    /// `proj[0][0]`, `proj[1][1]`.
    pub scale: [f64; 2],
    /// The off-centre shift of NDC x and y (0 for a centred projection).
    pub offset: [f64; 2],
    /// Near plane distance along −Z.
    pub near: f64,
    /// Far plane distance along −Z (+∞ allowed for a perspective).
    pub far: f64,
    /// u is x, not x/(−z).
    pub orthographic: bool,
}

impl Frustum {
    /// The scale and offset of an internal (reversed-Z) projection matrix, as
    /// the shaders read them: the offset of a perspective matrix is −z_axis,
    /// of an orthographic one w_axis.
    pub fn from_matrix(m: &DMat4, near: f64, far: f64) -> Frustum {
        let orthographic = m.w_axis.w == 1.0;
        let offset = if orthographic { [m.w_axis.x, m.w_axis.y] } else { [-m.z_axis.x, -m.z_axis.y] };
        Frustum { scale: [m.x_axis.x, m.y_axis.y], offset, near, far, orthographic }
    }
}

/// The camera, in f64 so that a scene far from the origin keeps its
/// precision near the eye: a look-at (eye, target, up) or the host's own
/// view matrix ([`Camera::from_matrices`]).
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Where the camera is, world space.
    pub eye: DVec3,
    /// A point it looks at (not equal to `eye`).
    pub target: DVec3,
    /// Which way is up (not parallel to `target − eye`).
    pub up: DVec3,
    /// Perspective or orthographic (the aspect ratio is the target's), or the host's matrix.
    pub projection: Projection,
    /// The host's world → view matrix, rendered in place of eye/target/up
    /// when set ([`Camera::from_matrices`] sets it and fills eye, target and
    /// up with the same camera, for what needs a position). It must be a
    /// rotation and a translation: lighting measures distances in view space.
    pub view: Option<DMat4>,
}

impl Camera {
    /// A look-at camera.
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, projection: Projection) -> Camera {
        Camera { eye, target, up, projection, view: None }
    }

    /// The host's camera as its world → view and view → clip matrices (f64,
    /// glam's column-major layout), the projection in `depth`'s convention.
    /// Nothing is checked here: [`Camera::validate`] (and every frame) does.
    pub fn from_matrices(view: DMat4, projection: DMat4, depth: DepthConvention) -> Camera {
        let (eye, target, up) = pose_of(view);
        Camera { eye, target, up, projection: Projection::Matrix { matrix: projection, depth }, view: Some(view) }
    }

    /// Eye, a target one unit ahead, and up, world space: read from the host's
    /// view matrix when set (the fields may be stale then), else the fields.
    pub fn pose(&self) -> (DVec3, DVec3, DVec3) {
        self.view.map_or((self.eye, self.target, self.up), pose_of)
    }

    /// World → view (right-handed, camera looking down −Z), in f64.
    pub fn view_matrix(&self) -> DMat4 {
        if let Some(v) = self.view {
            return v;
        }
        let f = (self.target - self.eye).normalize();
        let s = f.cross(self.up).normalize();
        let u = s.cross(f);
        DMat4::from_cols(
            glam::DVec4::new(s.x, u.x, -f.x, 0.0),
            glam::DVec4::new(s.y, u.y, -f.y, 0.0),
            glam::DVec4::new(s.z, u.z, -f.z, 0.0),
            glam::DVec4::new(-s.dot(self.eye), -u.dot(self.eye), f.dot(self.eye), 1.0),
        )
    }

    /// View → clip with reversed Z (depth 1 at near, 0 at far), in f64: the
    /// host's matrix keeps its x, y and w rows, its depth row turned to
    /// reversed Z where it is standard (depth′ = w − depth: one f64 rounding).
    pub fn projection_matrix(&self, aspect: f64) -> DMat4 {
        match self.projection {
            Projection::Matrix { matrix, depth: DepthConvention::Reversed } => matrix,
            Projection::Matrix { matrix, depth: DepthConvention::Standard } => {
                let mut m = matrix.transpose();
                m.z_axis = m.w_axis - m.z_axis;
                m.transpose()
            }
            Projection::Perspective { fovy, near, far } => {
                let f = 1.0 / (fovy * 0.5).tan();
                // The limits of both terms as far → ∞ (the finite formula gives ∞/∞ there).
                let (a, b) =
                    if far.is_infinite() { (0.0, near) } else { (near / (far - near), near * far / (far - near)) };
                DMat4::from_cols_array(&[
                    f / aspect,
                    0.0,
                    0.0,
                    0.0, //
                    0.0,
                    f,
                    0.0,
                    0.0, //
                    0.0,
                    0.0,
                    a,
                    -1.0, //
                    0.0,
                    0.0,
                    b,
                    0.0,
                ])
            }
            Projection::Orthographic { height, near, far } => {
                let sy = 2.0 / height;
                let sx = sy / aspect;
                let a = 1.0 / (far - near);
                let b = far / (far - near);
                DMat4::from_cols_array(&[
                    sx, 0.0, 0.0, 0.0, //
                    0.0, sy, 0.0, 0.0, //
                    0.0, 0.0, a, 0.0, //
                    0.0, 0.0, b, 1.0,
                ])
            }
        }
    }

    /// Whether the projection is orthographic (the view vector is then constant).
    pub fn is_orthographic(&self) -> bool {
        match self.projection {
            Projection::Orthographic { .. } => true,
            Projection::Matrix { matrix, .. } => matrix.w_axis.w == 1.0,
            Projection::Perspective { .. } => false,
        }
    }

    /// The near and far plane distances along −Z (far may be +∞ for a
    /// perspective), read from the host's matrix for [`Projection::Matrix`]
    /// (meaningful once [`Camera::validate`] accepts it).
    pub fn depth_range(&self) -> (f64, f64) {
        match self.projection {
            Projection::Perspective { near, far, .. } | Projection::Orthographic { near, far, .. } => (near, far),
            Projection::Matrix { .. } => {
                // Reversed Z: depth = (a·z + b)/w; near where it is 1, far where it is 0.
                let m = self.projection_matrix(1.0).transpose();
                let (a, b) = (m.z_axis.z, m.z_axis.w);
                if self.is_orthographic() {
                    ((b - 1.0) / a, b / a)
                } else {
                    (b / (1.0 + a), if a == 0.0 { f64::INFINITY } else { b / a })
                }
            }
        }
    }

    /// Scale, offset and depth range of the projection at this aspect ratio.
    pub fn frustum(&self, aspect: f64) -> Frustum {
        let (near, far) = self.depth_range();
        Frustum::from_matrix(&self.projection_matrix(aspect), near, far)
    }
}

/// Eye, target one unit ahead and up of a world → view matrix.
fn pose_of(view: DMat4) -> (DVec3, DVec3, DVec3) {
    let world = view.inverse();
    let eye = world.transform_point3(DVec3::ZERO);
    (eye, eye + world.transform_vector3(-DVec3::Z), world.transform_vector3(DVec3::Y))
}

/// Everything a frame needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Uploaded by `Renderer::load_scene`.
    pub meshes: Vec<Mesh>,
    /// Read every frame (a change costs nothing but the upload).
    pub materials: Vec<Material>,
    /// The meshes as placed, read every frame.
    pub instances: Vec<Instance>,
    /// Any number of directional, point and spot lights, read every frame.
    pub lights: Vec<Light>,
    /// Images that materials' textures sample; uploaded by `Renderer::load_scene`.
    pub images: Vec<Image>,
    /// Scene ambient I_a.
    pub ambient: Rgb,
    /// Linear HDR colour of pixels no geometry covers.
    pub background: Rgb,
    /// The view, read every frame.
    pub camera: Camera,
}
