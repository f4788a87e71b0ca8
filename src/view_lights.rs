//! The f64 view-space light model: what a scene light becomes once the camera
//! is applied, before anything is rounded to f32. The GPU records are made
//! from it (`frame`), and the f64 reference, the binning radii, the dump and
//! the probe shade or cull with it, so it sits below all of them.

use glam::{DMat3, DMat4, DVec3};

use crate::gpu::types::*;
use crate::scene::{Attenuation, Light, LightKind, Scene};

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
        self.directional.clear();
        self.local.clear();
        for (i, l) in scene.lights.iter().enumerate().filter(|(_, l)| l.on) {
            let v = ViewLight::from_light(i, l, view, &rot);
            if v.kind == ViewLightKind::Directional {
                self.directional.push(v);
            } else {
                self.local.push(v);
            }
        }
    }

    pub fn has_spot(&self) -> bool {
        self.local.iter().any(|l| l.kind == ViewLightKind::Spot)
    }
}

pub(crate) fn f3(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

impl ViewLight {
    /// Scene light `index` in view space (`rot`: the view matrix's rotation).
    #[inline]
    pub fn from_light(index: usize, l: &Light, view: &DMat4, rot: &DMat3) -> ViewLight {
        let base = |kind, position, to_light, attenuation, range, cos_inner, cos_outer| ViewLight {
            kind,
            source: index,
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
            LightKind::Directional { direction } => base(
                ViewLightKind::Directional,
                DVec3::ZERO,
                (*rot * -*direction).normalize(),
                Attenuation::NONE,
                None,
                0.0,
                0.0,
            ),
            LightKind::Point { position, attenuation, range } => base(
                ViewLightKind::Point,
                view.transform_point3(*position),
                DVec3::ZERO,
                *attenuation,
                *range,
                0.0,
                0.0,
            ),
            LightKind::Spot { position, direction, attenuation, range, inner, outer } => base(
                ViewLightKind::Spot,
                view.transform_point3(*position),
                (*rot * -*direction).normalize(),
                *attenuation,
                *range,
                inner.cos(),
                outer.cos(),
            ),
        }
    }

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

/// Distance attenuation f(d) = min(1, 1/(c0 + c1·d + c2·d²)) in f64, written
/// with the same Horner form and comparison as shaders/shared/lighting.wgsl.
pub fn attenuation(c0: f64, c1: f64, c2: f64, d: f64) -> f64 {
    let denom = c0 + d * (c1 + d * c2);
    if denom > 1.0 {
        1.0 / denom
    } else {
        1.0
    }
}
