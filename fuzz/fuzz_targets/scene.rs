//! Scene validation on arbitrary scenes: lights, materials, meshes, instances
//! and cameras with arbitrary numbers (NaN, infinities, zeros, huge values).
//! `Scene::validate` and `validate_frame` must never panic, and a scene they
//! accept must give finite view-space lights, influence radii that are not NaN,
//! and a finite f64 reference colour at a point in front of the camera: what
//! validation promises the GPU (never a NaN pixel).
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use glam::{DMat4, DQuat, DVec3};
use libfuzzer_sys::fuzz_target;
use tilelight::low_level::binning::ExactLight;
use tilelight::low_level::reference::{shade, SurfaceMaterial};
use tilelight::low_level::view_lights::ViewLights;
use tilelight::scene::*;

/// Mostly ordinary numbers, sometimes the ones that break arithmetic.
fn num(u: &mut Unstructured) -> Result<f64> {
    // One in eight a value that breaks arithmetic: a scene needs dozens of numbers, and one bad one
    // is refused at once, so most inputs must be valid to reach what a valid scene computes. An
    // input that runs out of bytes reads zeros: they pick small non-negative values.
    Ok(match u.int_in_range(0..=63)? {
        0..=47 => u.int_in_range(0..=1000)? as f64 / 10.0,
        48..=54 => -(u.int_in_range(0..=1000)? as f64) / 10.0,
        55 => f64::arbitrary(u)?,
        56 => f64::NAN,
        57 => f64::INFINITY,
        58 => f64::NEG_INFINITY,
        59 => -0.0,
        60 => f64::MAX,
        61 => f64::MIN_POSITIVE,
        62 => 1e30,
        _ => 1e-30,
    })
}

fn vec3(u: &mut Unstructured) -> Result<DVec3> {
    Ok(DVec3::new(num(u)?, num(u)?, num(u)?))
}

fn light(u: &mut Unstructured) -> Result<Light> {
    let att = Attenuation::new(num(u)?, num(u)?, num(u)?);
    let range = if bool::arbitrary(u)? { Some(num(u)?) } else { None };
    let kind = match u.int_in_range(0..=2)? {
        0 => LightKind::Directional { direction: vec3(u)? },
        1 => LightKind::Point { position: vec3(u)?, attenuation: att, range },
        _ => LightKind::Spot {
            position: vec3(u)?,
            direction: vec3(u)?,
            attenuation: att,
            range,
            inner: num(u)?,
            outer: num(u)?,
        },
    };
    Ok(Light {
        name: "fuzz".into(),
        kind,
        ambient: vec3(u)?,
        diffuse: vec3(u)?,
        specular: vec3(u)?,
        on: bool::arbitrary(u)?,
    })
}

fn scene(u: &mut Unstructured) -> Result<Scene> {
    let mut s = tilelight::builtin::lab();
    s.lights = (0..u.int_in_range(0..=12)?).map(|_| light(u)).collect::<Result<_>>()?;
    for m in &mut s.materials {
        if bool::arbitrary(u)? {
            m.diffuse = vec3(u)?;
            m.specular = vec3(u)?;
            m.shininess = num(u)?;
            m.ambient = if bool::arbitrary(u)? { Some(vec3(u)?) } else { None };
            m.emissive = vec3(u)?;
            m.specular_tint = vec3(u)?;
            m.alpha = num(u)?;
        }
    }
    if bool::arbitrary(u)? {
        let mesh = Mesh {
            positions: (0..u.int_in_range(0..=6)?)
                .map(|_| Ok([num(u)? as f32, num(u)? as f32, num(u)? as f32]))
                .collect::<Result<_>>()?,
            normals: if bool::arbitrary(u)? {
                Some(
                    (0..u.int_in_range(0..=6)?)
                        .map(|_| Ok([num(u)? as f32, num(u)? as f32, num(u)? as f32]))
                        .collect::<Result<_>>()?,
                )
            } else {
                None
            },
            indices: (0..u.int_in_range(0..=9)?).map(|_| u32::arbitrary(u).map(|i| i % 8)).collect::<Result<_>>()?,
            ..Default::default()
        };
        s.meshes.push(mesh);
    }
    for inst in &mut s.instances {
        if bool::arbitrary(u)? {
            inst.mesh = u.int_in_range(0..=s.meshes.len())?;
            inst.material = u.int_in_range(0..=s.materials.len())?;
            inst.transform = DMat4::from_scale_rotation_translation(
                vec3(u)?,
                DQuat::from_xyzw(num(u)?, num(u)?, num(u)?, num(u)?),
                vec3(u)?,
            );
        }
    }
    if bool::arbitrary(u)? {
        s.camera.eye = vec3(u)?;
        s.camera.target = vec3(u)?;
        s.camera.up = vec3(u)?;
        s.camera.projection = if bool::arbitrary(u)? {
            Projection::Perspective { fovy: num(u)?, near: num(u)?, far: num(u)? }
        } else {
            Projection::Orthographic { height: num(u)?, near: num(u)?, far: num(u)? }
        };
    }
    s.ambient = vec3(u)?;
    s.background = vec3(u)?;
    Ok(s)
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(s) = scene(&mut u) else { return };
    if s.validate().is_err() || s.validate_frame().is_err() {
        return;
    }
    if std::env::var_os("FUZZ_TRACE").is_some() {
        eprintln!("valid: {} lights", s.lights.len());
    }
    let view = s.camera.view_matrix();
    let lights = ViewLights::new(&s, &view);
    for l in lights.local.iter().chain(&lights.directional) {
        assert!(l.position.is_finite() && l.to_light.is_finite(), "a valid scene gave a non-finite view light: {l:?}");
    }
    for l in &lights.local {
        let e = ExactLight::from_view(l, 1.0 / 4096.0);
        assert!(!e.radius.is_nan(), "a valid scene gave a NaN influence radius: {l:?}");
    }
    // A point 1 in front of the eye, facing it, with each material.
    let p = DVec3::new(0.0, 0.0, -1.0);
    for m in &s.materials {
        let mat = SurfaceMaterial::at_pixel(m, DVec3::ONE);
        let c = shade(
            s.ambient,
            &lights,
            p,
            DVec3::Z,
            s.camera.is_orthographic(),
            &mat,
            tilelight::SpecularModel::BlinnPhong,
        );
        assert!(c.color.is_finite(), "a valid scene shaded to {:?} with material {m:?}", c.color);
    }
});
