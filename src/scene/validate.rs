//! Scene validation: every field of every object checked before a frame, each bad
//! value an error naming the object and the field (never a NaN image).

use glam::DVec3;

use super::types::*;
use crate::error::SceneError;

const F32_MAX: f64 = f32::MAX as f64;
/// The smallest normal f32: a projection entry below it would round to a subnormal or 0.
const F32_MIN_NORMAL: f64 = f32::MIN_POSITIVE as f64;

/// How far (scene units) a light may be from the camera: the shaders square
/// view-space distances in f32, which overflow past about 1.8e19.
pub const MAX_LIGHT_DISTANCE: f64 = 1e18;

/// The most one pixel may add up to before exposure: a quarter of f32's
/// range, so the f32 sum (and its rounding) never reaches Inf.
pub const MAX_PIXEL_SUM: f64 = F32_MAX / 4.0;

fn finite3(v: DVec3) -> bool {
    v.is_finite()
}

fn nonneg3(v: DVec3) -> bool {
    v.x >= 0.0 && v.y >= 0.0 && v.z >= 0.0
}

/// Names an object in errors: `light 3 "key"`. Formatted only when an error
/// is made: a frame of a million valid lights formats no string at all.
#[derive(Clone, Copy)]
struct Label<'a> {
    kind: &'a str,
    index: usize,
    name: &'a str,
}

fn label<'a>(kind: &'a str, index: usize, name: &'a str) -> Label<'a> {
    Label { kind, index, name }
}

impl std::fmt::Display for Label<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.name.is_empty() {
            write!(f, "{} {}", self.kind, self.index)
        } else {
            write!(f, "{} {} \"{}\"", self.kind, self.index, self.name)
        }
    }
}

fn invalid(object: &dyn std::fmt::Display, field: &'static str, reason: String) -> SceneError {
    SceneError { object: object.to_string(), field, reason }
}

// Each check is one inlined test on the success path (a frame checks a
// million lights) and a cold function that finds which rule failed and says so.

#[inline]
fn check_rgb(object: &dyn std::fmt::Display, field: &'static str, v: DVec3) -> Result<(), SceneError> {
    if finite3(v) && nonneg3(v) && v.max_element() <= F32_MAX {
        Ok(())
    } else {
        Err(rgb_error(object, field, v))
    }
}

#[cold]
fn rgb_error(object: &dyn std::fmt::Display, field: &'static str, v: DVec3) -> SceneError {
    if !finite3(v) {
        invalid(object, field, format!("must be finite, got {v:?}"))
    } else if !nonneg3(v) {
        invalid(object, field, format!("must be ≥ 0 per channel, got {v:?}"))
    } else {
        invalid(object, field, format!("{v:?} does not fit in f32"))
    }
}

#[inline]
fn check_scalar(object: &dyn std::fmt::Display, field: &'static str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && (0.0..=F32_MAX).contains(&v) {
        Ok(())
    } else {
        Err(scalar_error(object, field, v))
    }
}

#[cold]
fn scalar_error(object: &dyn std::fmt::Display, field: &'static str, v: f64) -> SceneError {
    if !v.is_finite() {
        invalid(object, field, format!("must be finite, got {v}"))
    } else if v < 0.0 {
        invalid(object, field, format!("must be ≥ 0, got {v}"))
    } else {
        invalid(object, field, format!("{v} does not fit in f32"))
    }
}

#[inline]
fn check_direction(object: &dyn std::fmt::Display, field: &'static str, v: DVec3) -> Result<(), SceneError> {
    // A normal length² is also non-zero.
    if finite3(v) && v.length_squared().is_normal() {
        Ok(())
    } else {
        Err(direction_error(object, field, v))
    }
}

#[cold]
fn direction_error(object: &dyn std::fmt::Display, field: &'static str, v: DVec3) -> SceneError {
    if !finite3(v) {
        invalid(object, field, format!("must be finite, got {v:?}"))
    } else {
        invalid(object, field, format!("must be a non-zero vector, got {v:?}"))
    }
}

#[inline]
fn check_position(object: &dyn std::fmt::Display, field: &'static str, v: DVec3) -> Result<(), SceneError> {
    if finite3(v) {
        Ok(())
    } else {
        Err(invalid(object, field, format!("must be finite, got {v:?}")))
    }
}

/// A view-space light position within [`MAX_LIGHT_DISTANCE`] of the camera, or its distance.
pub(crate) fn light_distance_ok(view_position: DVec3) -> Result<(), f64> {
    let d = view_position.length();
    if d <= MAX_LIGHT_DISTANCE {
        Ok(())
    } else {
        Err(d)
    }
}

pub(crate) fn light_too_far(index: usize, l: &Light, d: f64) -> SceneError {
    invalid(
        &label("light", index, &l.name),
        "position",
        format!(
            "{d:e} from the camera: at most {MAX_LIGHT_DISTANCE:e} (the shaders square view-space distances in f32)"
        ),
    )
}

impl Light {
    /// What this light can add to one pixel at most, given the largest material coefficients.
    pub(crate) fn pixel_term(&self, ka: f64, kd: f64, ks: f64) -> f64 {
        self.ambient.max_element() * ka + self.diffuse.max_element() * kd + self.specular.max_element() * ks
    }

    /// The check [`Self::validate`] makes of a position, for a light moved to `p`.
    pub(crate) fn validate_position(&self, index: usize, p: DVec3) -> Result<(), SceneError> {
        check_position(&label("light", index, &self.name), "position", p)
    }

    /// Checks every field of this light; `index` only names it in the error.
    #[inline]
    pub fn validate(&self, index: usize) -> Result<(), SceneError> {
        let object = label("light", index, &self.name);
        check_rgb(&object, "ambient", self.ambient)?;
        check_rgb(&object, "diffuse", self.diffuse)?;
        check_rgb(&object, "specular", self.specular)?;
        let check_att = |a: &Attenuation| -> Result<(), SceneError> {
            check_scalar(&object, "c0", a.c0)?;
            check_scalar(&object, "c1", a.c1)?;
            check_scalar(&object, "c2", a.c2)
        };
        let check_range = |r: Option<f64>| -> Result<(), SceneError> {
            match r {
                Some(r) if !(r.is_finite() && r > 0.0) => {
                    Err(invalid(&object, "range", format!("must be finite and > 0, got {r}")))
                }
                // 1/R is uploaded as f32: below f32's smallest normal it is infinite.
                Some(r) if r < f32::MIN_POSITIVE as f64 => Err(invalid(
                    &object,
                    "range",
                    format!(
                        "{r:e} is below f32's smallest normal {:e}: 1/R would be infinite in f32",
                        f32::MIN_POSITIVE
                    ),
                )),
                _ => Ok(()),
            }
        };
        match &self.kind {
            LightKind::Directional { direction } => check_direction(&object, "direction", *direction)?,
            LightKind::Point { position, attenuation, range } => {
                check_position(&object, "position", *position)?;
                check_att(attenuation)?;
                check_range(*range)?;
            }
            LightKind::Spot { position, direction, attenuation, range, inner, outer } => {
                check_position(&object, "position", *position)?;
                check_direction(&object, "direction", *direction)?;
                check_att(attenuation)?;
                check_range(*range)?;
                let half_pi = std::f64::consts::FRAC_PI_2;
                for (field, v) in [("inner", *inner), ("outer", *outer)] {
                    if !v.is_finite() || !(0.0..=half_pi).contains(&v) {
                        return Err(invalid(
                            &object,
                            field,
                            format!("cone half-angle must be in [0, π/2] radians, got {v}"),
                        ));
                    }
                }
                if inner > outer {
                    return Err(invalid(
                        &object,
                        "inner",
                        format!("inner cone angle {inner} is greater than outer cone angle {outer}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Material {
    /// Checks every field; `images` is the scene's image count (texture indices must be below it).
    pub fn validate(&self, index: usize, images: usize) -> Result<(), SceneError> {
        // Materials and images are few: their label is formatted once, not per light.
        let object = label("material", index, &self.name).to_string();
        if let Some(ka) = self.ambient {
            check_rgb(&object, "ambient", ka)?;
        }
        check_rgb(&object, "diffuse", self.diffuse)?;
        check_rgb(&object, "specular", self.specular)?;
        check_scalar(&object, "shininess", self.shininess)?;
        check_rgb(&object, "specular_tint", self.specular_tint)?;
        if (self.specular_tint - self.specular).max_element() > 0.0 {
            return Err(invalid(
                &object,
                "specular_tint",
                format!("{:?} exceeds the specular K_s {:?} in some channel", self.specular_tint, self.specular),
            ));
        }
        check_rgb(&object, "emissive", self.emissive)?;
        if !(self.alpha.is_finite() && (0.0..=1.0).contains(&self.alpha)) {
            return Err(invalid(&object, "alpha", format!("must be in [0, 1], got {}", self.alpha)));
        }
        if let AlphaMode::Mask { cutoff } = self.alpha_mode {
            if !(cutoff.is_finite() && cutoff >= 0.0) {
                return Err(invalid(&object, "alpha_mode", format!("cutoff must be ≥ 0, got {cutoff}")));
            }
        }
        for (field, t) in
            [("base_color_texture", &self.base_color_texture), ("emissive_texture", &self.emissive_texture)]
        {
            if let Some(t) = t {
                t.validate(&object, field, images)?;
            }
        }
        Ok(())
    }
}

impl TextureRef {
    fn validate(&self, object: &str, field: &'static str, images: usize) -> Result<(), SceneError> {
        if self.image >= images {
            return Err(SceneError::invalid(
                object,
                field,
                format!("image {} does not exist ({images} images)", self.image),
            ));
        }
        if self.texcoord > 1 {
            return Err(SceneError::invalid(
                object,
                field,
                format!("texture coordinate set {} (only sets 0 and 1 can be sampled)", self.texcoord),
            ));
        }
        let t = &self.transform;
        if !(t.offset.is_finite() && t.scale.is_finite() && t.rotation.is_finite()) {
            return Err(SceneError::invalid(object, field, format!("transform must be finite, got {t:?}")));
        }
        if t.offset.abs().max_element() > F32_MAX || t.scale.abs().max_element() > F32_MAX {
            return Err(SceneError::invalid(object, field, format!("transform {t:?} does not fit in f32")));
        }
        Ok(())
    }
}

impl Image {
    /// Checks image `index`: a size that matches its bytes, within `max_dimension` (the device's limit) where given.
    pub fn validate(&self, index: usize, max_dimension: Option<u32>) -> Result<(), SceneError> {
        let object = label("image", index, &self.name).to_string();
        if self.width == 0 || self.height == 0 {
            return Err(invalid(&object, "width", format!("{}×{} has a zero side", self.width, self.height)));
        }
        let want = self.width as u64 * self.height as u64 * 4;
        if self.rgba8.len() as u64 != want {
            return Err(invalid(
                &object,
                "rgba8",
                format!("{} bytes for {}×{} RGBA8 ({want} bytes)", self.rgba8.len(), self.width, self.height),
            ));
        }
        if let Some(max) = max_dimension {
            if self.width > max || self.height > max {
                return Err(invalid(
                    &object,
                    "width",
                    format!("{}×{} exceeds the device's max_texture_dimension_2d {max}", self.width, self.height),
                ));
            }
        }
        Ok(())
    }
}

impl Mesh {
    /// Checks mesh `index`: finite positions, indices in range, attribute lengths that match.
    pub fn validate(&self, index: usize) -> Result<(), SceneError> {
        let object = label("mesh", index, &self.name);
        if !self.indices.len().is_multiple_of(3) {
            return Err(invalid(
                &object,
                "indices",
                format!("a triangle list needs a multiple of 3 indices, got {}", self.indices.len()),
            ));
        }
        if let Some(i) = self.indices.iter().position(|&i| i as usize >= self.positions.len()) {
            return Err(invalid(
                &object,
                "indices",
                format!("index {} at {} is out of range for {} vertices", self.indices[i], i, self.positions.len()),
            ));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(invalid(&object, "positions", format!("vertex {i} is not finite")));
        }
        if let Some(normals) = &self.normals {
            if normals.len() != self.positions.len() {
                return Err(invalid(
                    &object,
                    "normals",
                    format!("{} normals for {} vertices", normals.len(), self.positions.len()),
                ));
            }
            if let Some(i) = normals.iter().position(|n| !n.iter().all(|c| c.is_finite())) {
                return Err(invalid(&object, "normals", format!("normal {i} is not finite")));
            }
        }
        for (set, uv) in self.texcoords.iter().enumerate() {
            if uv.len() != self.positions.len() {
                return Err(invalid(
                    &object,
                    "texcoords",
                    format!("set {set}: {} coordinates for {} vertices", uv.len(), self.positions.len()),
                ));
            }
            if let Some(i) = uv.iter().position(|t| !t.iter().all(|c| c.is_finite())) {
                return Err(invalid(&object, "texcoords", format!("set {set}: vertex {i} is not finite")));
            }
        }
        if let Some(colors) = &self.colors {
            if colors.len() != self.positions.len() {
                return Err(invalid(
                    &object,
                    "colors",
                    format!("{} colours for {} vertices", colors.len(), self.positions.len()),
                ));
            }
            if let Some(i) = colors.iter().position(|c| !c.iter().all(|x| (0.0..=1.0).contains(x))) {
                return Err(invalid(&object, "colors", format!("colour {i} {:?} is not in [0, 1]", colors[i])));
            }
        }
        Ok(())
    }
}

impl Camera {
    /// Checks the camera: a look-at's finite eye, a target apart from it and an
    /// up not along the view, or the host's view matrix (a rotation and a
    /// translation); a valid projection (a host matrix of a shape
    /// [`Projection::Matrix`] allows, whose depth follows its stated convention).
    pub fn validate(&self) -> Result<(), SceneError> {
        let object: &dyn std::fmt::Display = &"camera";
        if let Some(view) = self.view {
            check_view_matrix(view)?;
        } else {
            self.validate_look_at()?;
        }
        match self.projection {
            Projection::Matrix { matrix, depth } => {
                check_projection_matrix(&matrix)?;
                let (near, far) = self.depth_range();
                let ortho = self.is_orthographic();
                let ok = near.is_finite() && (ortho || near > 0.0) && far > near && (far.is_finite() || !ortho);
                if !ok {
                    return Err(invalid(
                        object,
                        "projection",
                        format!(
                            "its depth row does not follow the stated {depth:?} convention (it puts the near plane \
                             at {near} and the far plane at {far}; {})",
                            if ortho { "need near < far, both finite" } else { "need 0 < near < far" }
                        ),
                    ));
                }
            }
            _ => self.projection_range()?,
        }
        Ok(())
    }

    fn validate_look_at(&self) -> Result<(), SceneError> {
        let object: &dyn std::fmt::Display = &"camera";
        check_position(object, "eye", self.eye)?;
        check_position(object, "target", self.target)?;
        check_direction(object, "up", self.up)?;
        let forward = self.target - self.eye;
        if !(forward.length_squared() > 0.0) {
            return Err(invalid(object, "target", "must differ from eye".into()));
        }
        if forward.normalize().cross(self.up.normalize()).length_squared() < 1e-24 {
            return Err(invalid(object, "up", "must not be parallel to the view direction".into()));
        }
        Ok(())
    }

    /// The built-in projections' own fields.
    fn projection_range(&self) -> Result<(), SceneError> {
        let object: &dyn std::fmt::Display = &"camera";
        let (near, far, far_may_be_infinite) = match self.projection {
            Projection::Matrix { .. } => unreachable!("checked by validate"),
            Projection::Perspective { fovy, near, far } => {
                if !(fovy.is_finite() && fovy > 0.0 && fovy < std::f64::consts::PI) {
                    return Err(invalid(object, "fovy", format!("must be in (0, π) radians, got {fovy}")));
                }
                if !(near > 0.0) {
                    return Err(invalid(object, "near", format!("must be > 0, got {near}")));
                }
                if !near.is_finite() {
                    return Err(invalid(object, "near", format!("must be finite, got {near}")));
                }
                (near, far, true)
            }
            Projection::Orthographic { height, near, far } => {
                if !(height.is_finite() && height > 0.0) {
                    return Err(invalid(object, "height", format!("must be finite and > 0, got {height}")));
                }
                if !near.is_finite() {
                    return Err(invalid(object, "near", format!("must be finite, got {near}")));
                }
                (near, far, false)
            }
        };
        let far_ok = far.is_finite() || (far_may_be_infinite && far == f64::INFINITY);
        if !(far_ok && far > near) {
            let what = if far_may_be_infinite { "finite or +∞" } else { "finite" };
            return Err(invalid(object, "far", format!("must be {what} and > near ({near}), got {far}")));
        }
        Ok(())
    }
}

/// The host's view matrix: finite, and a rotation and a translation (its
/// 3×3 part orthonormal to 1e-5, so that a matrix built in f32 passes): a
/// scaled or skewed view would change the distances lighting measures in
/// view space, a mirrored one the winding.
fn check_view_matrix(view: glam::DMat4) -> Result<(), SceneError> {
    let object: &dyn std::fmt::Display = &"camera";
    if !view.is_finite() {
        return Err(invalid(object, "view", "must be finite".into()));
    }
    let r = view.transpose();
    if r.w_axis != glam::DVec4::W {
        return Err(invalid(object, "view", format!("its last row must be (0, 0, 0, 1), got {}", r.w_axis)));
    }
    let m = glam::DMat3::from_mat4(view);
    let off = (m.transpose() * m - glam::DMat3::IDENTITY).to_cols_array().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if off > 1e-5 {
        return Err(invalid(
            object,
            "view",
            format!(
                "must be a rotation and a translation (lighting measures distances in view space): its 3×3 part \
                 is {off:.1e} from orthonormal"
            ),
        ));
    }
    if m.determinant() < 0.0 {
        return Err(invalid(object, "view", "is mirrored (determinant < 0): mirror the scene, not the view".into()));
    }
    if view.w_axis.truncate().abs().max_element() > F32_MAX {
        return Err(invalid(object, "view", "its translation does not fit in f32".into()));
    }
    Ok(())
}

/// The host's projection matrix has a shape tilelight renders (see
/// [`Projection::Matrix`]); its depth range is checked by the caller.
fn check_projection_matrix(m: &glam::DMat4) -> Result<(), SceneError> {
    let object: &dyn std::fmt::Display = &"camera";
    let bad = |why: String| Err(invalid(object, "projection", why));
    if !m.is_finite() {
        return bad("must be finite".into());
    }
    // The GPU reads it in f32: every entry must survive the rounding (not become 0, a subnormal or ∞).
    if let Some(v) = m.to_cols_array().into_iter().find(|v| *v != 0.0 && !(F32_MIN_NORMAL..=F32_MAX).contains(&v.abs()))
    {
        return bad(format!("its entry {v:e} does not fit in f32"));
    }
    // Rows: clip = row · (x, y, z, 1).
    let r = m.transpose();
    let (x, y, z, w) = (r.x_axis, r.y_axis, r.z_axis, r.w_axis);
    let ortho = w == glam::DVec4::W;
    if !(ortho || w == glam::DVec4::new(0.0, 0.0, -1.0, 0.0)) {
        return bad(format!(
            "clip w must be −z (perspective, row 3 = (0, 0, −1, 0)) or 1 (orthographic, (0, 0, 0, 1)), got row 3 = {w}"
        ));
    }
    if z.x != 0.0 || z.y != 0.0 {
        return bad(format!("an oblique near plane (depth row {z} reads x or y) is not supported"));
    }
    if x.y != 0.0 || y.x != 0.0 {
        return bad(format!("a skewed projection (x row {x}, y row {y}: x reads y or y reads x) is not supported"));
    }
    if !(x.x > 0.0 && y.y > 0.0) {
        return bad(format!(
            "x and y scales must be > 0 (a mirrored projection flips the winding), got {} and {}",
            x.x, y.y
        ));
    }
    if ortho && (x.z != 0.0 || y.z != 0.0) {
        return bad(format!("an orthographic projection whose x or y reads depth (x row {x}, y row {y}) is oblique"));
    }
    if !ortho && (x.w != 0.0 || y.w != 0.0) {
        return bad(format!(
            "a perspective whose x or y is translated (x row {x}, y row {y}) moves the eye: put that in the view matrix"
        ));
    }
    Ok(())
}

impl Scene {
    /// Checks everything; the first problem found is returned, naming the
    /// object and the field. Nothing is rendered from a scene that fails.
    pub fn validate(&self) -> Result<(), SceneError> {
        for (i, m) in self.meshes.iter().enumerate() {
            m.validate(i)?;
        }
        for (i, img) in self.images.iter().enumerate() {
            img.validate(i, None)?;
        }
        self.validate_frame()
    }

    /// Everything but the mesh contents (checked once, when meshes are
    /// loaded): what can change from frame to frame.
    pub fn validate_frame(&self) -> Result<(), SceneError> {
        self.validate_globals()?;
        for (i, l) in self.lights.iter().enumerate() {
            l.validate(i)?;
        }
        self.validate_light_distances()?;
        self.validate_instance_ranges()?;
        self.validate_pixel_sum()?;
        self.validate_instances()
    }

    /// The first checks of [`Self::validate_frame`]: ambient, background,
    /// camera, materials. The renderer runs the pieces of `validate_frame` in
    /// its order, with the per-light checks made where a light comes in (the
    /// light set validates the lights that changed: `crate::light_set`).
    pub(crate) fn validate_globals(&self) -> Result<(), SceneError> {
        check_rgb(&"scene", "ambient", self.ambient)?;
        check_rgb(&"scene", "background", self.background)?;
        self.camera.validate()?;
        for (i, m) in self.materials.iter().enumerate() {
            m.validate(i, self.images.len())?;
        }
        Ok(())
    }

    /// The instances' own checks, last in [`Self::validate_frame`].
    pub(crate) fn validate_instances(&self) -> Result<(), SceneError> {
        for (i, inst) in self.instances.iter().enumerate() {
            let object = label("instance", i, "");
            if inst.mesh >= self.meshes.len() {
                return Err(invalid(
                    &object,
                    "mesh",
                    format!("mesh {} does not exist ({} meshes)", inst.mesh, self.meshes.len()),
                ));
            }
            if inst.material >= self.materials.len() {
                return Err(invalid(
                    &object,
                    "material",
                    format!("material {} does not exist ({} materials)", inst.material, self.materials.len()),
                ));
            }
            let material = &self.materials[inst.material];
            for t in [&material.base_color_texture, &material.emissive_texture].into_iter().flatten() {
                let set = t.texcoord as usize;
                if self.meshes[inst.mesh].texcoords.len() <= set {
                    return Err(invalid(
                        &object,
                        "material",
                        format!(
                            "{} samples texture coordinate set {set}, which mesh {} lacks",
                            label("material", inst.material, &material.name),
                            inst.mesh
                        ),
                    ));
                }
            }
            if !inst.transform.is_finite() {
                return Err(invalid(&object, "transform", "must be finite".into()));
            }
            let det = inst.transform.determinant();
            if !(det.abs() > 0.0) || !det.is_finite() {
                return Err(invalid(&object, "transform", format!("must be invertible (determinant {det})")));
            }
        }
        Ok(())
    }

    // Values each field's own check lets through but f32 cannot hold once
    // combined: a light too far from the camera (distances are squared in
    // f32), an instance whose model-view or normal matrix overflows f32, and
    // intensities whose largest possible sum at one pixel overflows f32
    // (rejected, not clamped: a clamped sum would be a wrong picture).

    /// Every point and spot light (on or off) within [`MAX_LIGHT_DISTANCE`] of the camera.
    pub(crate) fn validate_light_distances(&self) -> Result<(), SceneError> {
        let view = self.camera.view_matrix();
        for (i, l) in self.lights.iter().enumerate() {
            if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &l.kind {
                light_distance_ok(view.transform_point3(*position)).map_err(|d| light_too_far(i, l, d))?;
            }
        }
        Ok(())
    }

    /// Each instance's model-view and normal matrix fit in f32.
    pub(crate) fn validate_instance_ranges(&self) -> Result<(), SceneError> {
        let view = self.camera.view_matrix();
        let fits = |m: glam::DMat4| m.to_cols_array().iter().all(|v| v.abs() <= F32_MAX);
        for (i, inst) in self.instances.iter().enumerate() {
            let mv = view * inst.transform;
            let nm = glam::DMat4::from_mat3(glam::DMat3::from_mat4(mv).inverse().transpose());
            if inst.transform.is_finite() && inst.transform.determinant() != 0.0 && !(fits(mv) && fits(nm)) {
                return Err(SceneError::invalid(
                    &format!("instance {i}"),
                    "transform",
                    "its model-view or normal matrix does not fit in f32".into(),
                ));
            }
        }
        Ok(())
    }

    /// The largest material coefficients (K_a, K_d, K_s) that the pixel-sum check multiplies intensities by.
    pub(crate) fn max_coefficients(&self) -> [f64; 3] {
        let k = |f: fn(&Material) -> DVec3| self.materials.iter().map(|m| f(m).max_element()).fold(0.0, f64::max);
        [k(|m| m.ka()), k(|m| m.diffuse), k(|m| m.specular)]
    }

    /// The lights' largest possible sum at one pixel fits f32 (a quarter of its range).
    pub(crate) fn validate_pixel_sum(&self) -> Result<(), SceneError> {
        let [ka, kd, ks] = self.max_coefficients();
        let mut sum = self.ambient.max_element() * ka;
        let mut largest = (0.0, None);
        for (i, l) in self.lights.iter().enumerate().filter(|(_, l)| l.on) {
            let term = l.pixel_term(ka, kd, ks);
            sum += term;
            if term > largest.0 {
                largest = (term, Some(i));
            }
        }
        if !(sum <= MAX_PIXEL_SUM) {
            let who = largest
                .1
                .map_or(String::from("the scene ambient"), |i| label("light", i, &self.lights[i].name).to_string());
            return Err(SceneError::invalid(
                "scene",
                "lights",
                format!(
                    "the intensities times the largest material coefficients can sum to {sum:e} at one pixel, beyond \
                     {MAX_PIXEL_SUM:e} (f32's range / 4): the pixel would overflow to Inf (largest term: {who})"
                ),
            ));
        }
        Ok(())
    }
}
