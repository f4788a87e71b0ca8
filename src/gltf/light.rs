//! Lights: KHR_lights_punctual placed by their nodes, photometric units to the
//! model's intensities, and authors' Blinn-Phong `extras`.

use ::gltf as gl;
use glam::{DMat4, DVec3};
use serde_json::Value;

use super::extras::{extras_object, extras_rgb};
use super::label::{named, R};
use crate::scene::*;

/// glTF light intensity (candela for point and spot lights, lux for
/// directional ones) → the model's unitless D_l = S_l, per unit of `color`.
///
/// A Lambertian surface of albedo K_d at distance d from I candela has
/// luminance K_d/π · I/d² · cos θ; the model gives K_d · D_l · f(d) · cos θ
/// with f ≈ 1/d² (attenuation (1, 0, 1)). D_l = I/(4π) therefore renders a
/// quarter of the physical luminance in cd/m² (the same holds for lux and
/// directional lights): a fixed exposure of −2 EV against nits. The spots of
/// LightsSpot.gltf (a Blender 3.2 export: 450 cd, 5 m above a plane of
/// K_d = 0.8) give 0.8·450/(4π)·0.8/26 ≈ 0.88 of diffuse at the red spot's
/// centre; with ambient and specular the GPU renders 0.948 there
/// (`tests/gltf.rs`), inside ACES's range at the default exposure.
pub const PHOTOMETRIC_SCALE: f64 = 1.0 / (4.0 * std::f64::consts::PI);

/// A light placed by a node (its position and −Z axis), with the file's `extras` applied.
pub(super) fn map_light(
    light: &gl::khr_lights_punctual::Light,
    node_label: &str,
    world: DMat4,
    warnings: &mut Vec<String>,
) -> R<Light> {
    use gl::khr_lights_punctual::Kind;
    let label = format!("{} (on {node_label})", named("light", light.index(), light.name()));
    let color = DVec3::from_array(light.color().map(|c| c as f64));
    let intensity = light.intensity() as f64;
    let value = color * intensity * PHOTOMETRIC_SCALE;
    let position = world.transform_point3(DVec3::ZERO);
    let direction = world.transform_vector3(DVec3::NEG_Z);
    if !(direction.length_squared() > 0.0) {
        return Err(format!("{label}: its node's transform has no −Z direction (scale 0?)"));
    }
    let attenuation = Attenuation::new(1.0, 0.0, 1.0);
    let range = light.range().map(|r| r as f64);
    let name = light.name().unwrap_or(node_label);
    let mut l = match light.kind() {
        Kind::Directional => {
            if range.is_some() {
                warnings.push(format!("{label}: range ignored on a directional light"));
            }
            Light::directional(name, direction, DVec3::ZERO, value, value)
        }
        Kind::Point => Light::point(name, position, value, attenuation).with_range(range),
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            Light::spot(name, position, direction, value, attenuation, inner_cone_angle as f64, outer_cone_angle as f64)
                .with_range(range)
        }
    };
    if let Some(x) = extras_object(light.extras(), &label)? {
        for (key, v) in &x {
            match key.as_str() {
                "ambient" => l.ambient = extras_rgb(v, &label, key)?,
                "diffuse" => l.diffuse = extras_rgb(v, &label, key)?,
                "specular" => l.specular = extras_rgb(v, &label, key)?,
                "attenuation" => {
                    let c: Vec<f64> =
                        v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default();
                    if c.len() != 3 || v.as_array().is_some_and(|a| a.len() != 3) {
                        return Err(format!("{label}: extras.attenuation must be [c0, c1, c2], got {v}"));
                    }
                    match &mut l.kind {
                        LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                            *attenuation = Attenuation::new(c[0], c[1], c[2])
                        }
                        LightKind::Directional { .. } => {
                            warnings.push(format!("{label}: extras.attenuation ignored on a directional light"))
                        }
                    }
                }
                _ => {}
            }
        }
    }
    Ok(l)
}

/// One line per light the file defines, placed or not, for [`super::Contents`].
pub(super) fn light_lines(doc: &gl::Document) -> Vec<String> {
    let Some(ls) = doc.lights() else { return Vec::new() };
    ls.map(|l| {
        format!(
            "{}: {}, colour {:?}, intensity {}{}",
            named("light", l.index(), l.name()),
            match l.kind() {
                gl::khr_lights_punctual::Kind::Directional => "directional".to_string(),
                gl::khr_lights_punctual::Kind::Point => "point".to_string(),
                gl::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                    format!("spot (cone {inner_cone_angle}..{outer_cone_angle} rad)")
                }
            },
            l.color(),
            l.intensity(),
            l.range().map_or(String::new(), |r| format!(", range {r}"))
        )
    })
    .collect()
}
