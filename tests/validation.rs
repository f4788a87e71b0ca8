//! Bad input is rejected before anything reaches the GPU, with an error that
//! names the object and the field. One test per kind of mistake.

use glam::{DMat4, DVec3};
use tilelight::builtin::lab;
use tilelight::scene::*;
use tilelight::SceneError;

fn spot_index(scene: &Scene) -> usize {
    scene.lights.iter().position(|l| matches!(l.kind, LightKind::Spot { .. })).unwrap()
}

fn expect_err(scene: &Scene, object: &str, field: &str) -> SceneError {
    let e = scene.validate().expect_err("validation should fail");
    assert!(e.object.contains(object), "object: {e}");
    assert_eq!(e.field, field, "field: {e}");
    println!("{e}");
    e
}

#[test]
fn builtin_scenes_are_valid() {
    lab().validate().unwrap();
    tilelight::builtin::stress(Default::default()).validate().unwrap();
}

#[test]
fn nan_intensity() {
    let mut s = lab();
    s.lights[2].diffuse.y = f64::NAN;
    let e = expect_err(&s, "light 2 \"green\"", "diffuse");
    assert!(e.to_string().contains("finite"));
}

#[test]
fn infinite_position() {
    let mut s = lab();
    if let LightKind::Point { position, .. } = &mut s.lights[1].kind {
        position.x = f64::INFINITY;
    }
    expect_err(&s, "light 1", "position");
}

#[test]
fn negative_intensity() {
    let mut s = lab();
    s.lights[3].specular.z = -0.1;
    let e = expect_err(&s, "light 3", "specular");
    assert!(e.to_string().contains("≥ 0"));
}

#[test]
fn negative_ambient_intensity() {
    let mut s = lab();
    s.lights[0].ambient.x = -1.0;
    expect_err(&s, "light 0 \"sun\"", "ambient");
}

#[test]
fn inner_greater_than_outer() {
    let mut s = lab();
    let i = spot_index(&s);
    if let LightKind::Spot { inner, outer, .. } = &mut s.lights[i].kind {
        *inner = 0.5;
        *outer = 0.4;
    }
    let e = expect_err(&s, "\"spot\"", "inner");
    assert!(e.to_string().contains("greater than outer"));
}

#[test]
fn cone_angle_out_of_range() {
    let mut s = lab();
    let i = spot_index(&s);
    if let LightKind::Spot { outer, .. } = &mut s.lights[i].kind {
        *outer = 2.0;
    }
    expect_err(&s, "\"spot\"", "outer");
    if let LightKind::Spot { inner, .. } = &mut s.lights[i].kind {
        *inner = -0.1;
    }
    expect_err(&s, "\"spot\"", "inner");
}

#[test]
fn negative_attenuation() {
    let mut s = lab();
    if let LightKind::Point { attenuation, .. } = &mut s.lights[4].kind {
        attenuation.c2 = -0.5;
    }
    expect_err(&s, "light 4", "c2");
}

#[test]
fn zero_direction() {
    let mut s = lab();
    s.lights[0].kind = LightKind::Directional { direction: DVec3::ZERO };
    expect_err(&s, "light 0", "direction");
}

#[test]
fn non_positive_range() {
    let mut s = lab();
    s.lights[1] = s.lights[1].clone().with_range(Some(0.0));
    expect_err(&s, "light 1", "range");
}

#[test]
fn bad_material() {
    let mut s = lab();
    s.materials[1].shininess = -1.0;
    expect_err(&s, "material 1 \"red plastic\"", "shininess");
    let mut s = lab();
    s.materials[2].diffuse.x = f64::NAN;
    expect_err(&s, "material 2", "diffuse");
    let mut s = lab();
    s.materials[0].ambient = Some(DVec3::new(0.1, -0.1, 0.1));
    expect_err(&s, "material 0 \"floor\"", "ambient");
}

#[test]
fn value_too_large_for_f32() {
    let mut s = lab();
    s.lights[1].diffuse.x = 1e300;
    expect_err(&s, "light 1", "diffuse");
}

#[test]
fn bad_mesh() {
    let mut s = lab();
    s.meshes[1].indices.push(10_000);
    s.meshes[1].indices.extend([0, 1]);
    expect_err(&s, "mesh 1 \"cube\"", "indices");
    let mut s = lab();
    s.meshes[0].positions[0][1] = f32::NAN;
    expect_err(&s, "mesh 0", "positions");
    let mut s = lab();
    s.meshes[0].normals.as_mut().unwrap().pop();
    expect_err(&s, "mesh 0", "normals");
}

#[test]
fn bad_instance() {
    let mut s = lab();
    s.instances[0].material = 99;
    expect_err(&s, "instance 0", "material");
    let mut s = lab();
    s.instances[1].transform = DMat4::ZERO;
    expect_err(&s, "instance 1", "transform");
}

#[test]
fn bad_camera() {
    let mut s = lab();
    s.camera.projection = Projection::Perspective { fovy: 0.8, near: 0.0, far: 10.0 };
    expect_err(&s, "camera", "near");
    let mut s = lab();
    s.camera.target = s.camera.eye;
    expect_err(&s, "camera", "target");
    let mut s = lab();
    s.camera.projection = Projection::Perspective { fovy: f64::NAN, near: 0.1, far: 10.0 };
    expect_err(&s, "camera", "fovy");
}

#[test]
fn scene_ambient() {
    let mut s = lab();
    s.ambient.y = f64::NEG_INFINITY;
    expect_err(&s, "scene", "ambient");
}
