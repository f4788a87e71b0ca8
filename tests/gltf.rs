//! glTF loading: files the tests write themselves (mappings, lights at known
//! positions, .gltf = .glb, mirrored nodes, every kind of broken file, mutated
//! files), and every file in the samples directory ($TILELIGHT_GLTF_SAMPLES,
//! default ../shared/gltf-samples next to the crate).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::gltf_writer::Doc;
use glam::{DVec3, DVec4};
use serde_json::{json, Value};
use tilelight::gltf::{load, load_slice, metallic_roughness_to_blinn_phong, LoadOptions, PHOTOMETRIC_SCALE};
use tilelight::scene::*;
use tilelight::{Error, RenderSettings};

fn tmp(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn sample(name: &str) -> PathBuf {
    let p = common::samples_dir().join(name);
    assert!(p.exists(), "{} is missing: set TILELIGHT_GLTF_SAMPLES to the samples directory", p.display());
    p
}

/// Quaternion [x, y, z, w] turning −Z (where glTF lights and cameras point) towards `dir`.
fn aim(dir: DVec3) -> [f64; 4] {
    glam::DQuat::from_rotation_arc(DVec3::NEG_Z, dir.normalize()).to_array()
}

/// The pixel that world point `p` projects to.
fn project(scene: &Scene, p: DVec3, w: u32, h: u32) -> (u32, u32) {
    let clip = scene.camera.projection_matrix(w as f64 / h as f64) * scene.camera.view_matrix() * DVec4::from((p, 1.0));
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x + 1.0) * 0.5 * w as f64).floor().clamp(0.0, w as f64 - 1.0) as u32;
    let y = ((1.0 - ndc.y) * 0.5 * h as f64).floor().clamp(0.0, h as f64 - 1.0) as u32;
    (x, y)
}

fn hdr_at(r: &common::Rendered, (x, y): (u32, u32)) -> DVec3 {
    let p = r.hdr.pixels[(y * r.hdr.width + x) as usize];
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn gltf_err(r: tilelight::Result<tilelight::gltf::Loaded>) -> (String, String) {
    match r {
        Err(Error::Gltf { file, message }) => (file, message),
        Err(e) => panic!("expected Error::Gltf, got {e}"),
        Ok(_) => panic!("expected an error, the file loaded"),
    }
}

// ---------------------------------------------------------------- scenes

/// A 20 × 20 floor seen from straight above by the file's camera (no zfar:
/// infinite far plane), three coloured point lights close to it, a spot light
/// aimed at it; materials through metallic-roughness and through extras.
fn lit_floor() -> (Doc, Vec<(DVec3, usize)>) {
    let mut d = Doc::new();
    let floor_mat = d.push(
        "materials",
        json!({"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1], "metallicFactor": 0.0, "roughnessFactor": 0.6}}),
    );
    let box_mat = d.push(
        "materials",
        json!({"name": "lab blue", "extras": {"kd": [0.15, 0.25, 0.7], "ks": [0.1, 0.1, 0.1], "shininess": 8}}),
    );
    let plane = d.mesh(&tilelight::builtin::plane(), Some(floor_mat));
    let cube = d.mesh(&tilelight::builtin::cube(), Some(box_mat));
    d.root(json!({"name": "floor", "mesh": plane, "scale": [20, 1, 20]}));
    d.root(
        json!({"name": "box", "mesh": cube, "translation": [-6, 0.5, 3], "rotation": aim(DVec3::new(1.0, 0.0, -1.0))}),
    );
    let cam = d.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}}));
    d.root(json!({"name": "camera", "camera": cam, "translation": [0, 12, 0], "rotation": aim(DVec3::NEG_Y)}));
    let mut expect = Vec::new();
    for (i, (pos, colour)) in
        [([-4.0, 0.3, -2.0], [1, 0, 0]), ([3.0, 0.3, 1.0], [0, 1, 0]), ([0.0, 0.3, 3.5], [0, 0, 1])]
            .into_iter()
            .enumerate()
    {
        let l =
            d.light(json!({"type": "point", "color": colour, "intensity": 40, "range": 1.5, "name": format!("p{i}")}));
        d.root(json!({"name": format!("p{i} node"), "translation": pos, "extensions": {"KHR_lights_punctual": {"light": l}}}));
        expect.push((DVec3::new(pos[0], 0.0, pos[2]), colour.iter().position(|&c| c == 1).unwrap()));
    }
    // A spot deep in the hierarchy: parent translated, child rotated to point down.
    let spot = d.light(json!({"type": "spot", "color": [1, 1, 0.2], "intensity": 300, "range": 8,
        "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.25}}));
    let child = d.push(
        "nodes",
        json!({"name": "spot", "rotation": aim(DVec3::NEG_Y), "extensions": {"KHR_lights_punctual": {"light": spot}}}),
    );
    d.root(json!({"name": "rig", "translation": [5, 4, -3], "children": [child]}));
    (d, expect)
}

// ---------------------------------------------------------------- mappings (no GPU)

#[test]
fn metallic_roughness_maps_as_documented() {
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(DVec3::new(0.5, 0.2, 0.1), 0.0, 0.5);
    assert_eq!(kd, DVec3::new(0.5, 0.2, 0.1));
    assert_eq!(ks, DVec3::splat(0.04));
    assert!((n - 30.0).abs() < 1e-12, "α = 0.25 gives n = 2/α² − 2 = 30, got {n}");
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(DVec3::new(1.0, 0.8, 0.4), 1.0, 0.0);
    assert_eq!(kd, DVec3::ZERO);
    assert_eq!(ks, DVec3::new(1.0, 0.8, 0.4));
    assert_eq!(n, 1e4, "roughness 0 is clamped to the sharpest highlight");
    let (_, _, n) = metallic_roughness_to_blinn_phong(DVec3::ONE, 0.0, 1.0);
    assert_eq!(n, 1.0, "roughness 1 is clamped to n = 1");
}

#[test]
fn materials_lights_and_hierarchy_map_as_documented() {
    let (mut d, _) = lit_floor();
    // Our own Blinn-Phong numbers and the lecture's per-light terms in extras.
    let l = d.light(json!({"type": "point", "intensity": 5, "extras": {"ambient": 0.01, "diffuse": [0.5, 0.6, 0.7],
        "specular": [0.1, 0.2, 0.3], "attenuation": [1, 0.5, 0.25]}}));
    d.root(
        json!({"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 7,8,9,1], "extensions": {"KHR_lights_punctual": {"light": l}}}),
    );
    let dir = DVec3::new(0.3, -1.0, 0.2);
    let sun = d.light(json!({"type": "directional", "intensity": 2, "color": [1, 0.9, 0.8]}));
    d.root(json!({"rotation": aim(dir), "extensions": {"KHR_lights_punctual": {"light": sun}}}));
    let loaded = load_slice(&d.embedded(), None, "mem.gltf", &LoadOptions::default()).unwrap();
    let s = &loaded.scene;
    let floor = &s.materials[0];
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(DVec3::splat(0.8), 0.0, 0.6);
    assert!((floor.diffuse - kd).abs().max_element() < 1e-7 && (floor.specular - ks).abs().max_element() < 1e-7);
    assert!((floor.shininess - n).abs() < 1e-4 && floor.ambient.is_none());
    let blue = &s.materials[1];
    assert!((blue.diffuse - DVec3::new(0.15, 0.25, 0.7)).abs().max_element() < 1e-12);
    assert_eq!(blue.shininess, 8.0);

    assert_eq!(s.lights.len(), 6);
    let p0 = &s.lights[0];
    assert!((p0.diffuse - DVec3::new(40.0, 0.0, 0.0) * PHOTOMETRIC_SCALE).abs().max_element() < 1e-9);
    assert_eq!(p0.diffuse, p0.specular);
    assert_eq!(p0.ambient, DVec3::ZERO);
    match &p0.kind {
        LightKind::Point { position, attenuation, range } => {
            assert!((*position - DVec3::new(-4.0, 0.3, -2.0)).length() < 1e-6);
            assert_eq!(*attenuation, Attenuation::new(1.0, 0.0, 1.0));
            assert_eq!(*range, Some(1.5));
        }
        k => panic!("{k:?}"),
    }
    match &s.lights[3].kind {
        LightKind::Spot { position, direction, inner, outer, range, .. } => {
            assert!((*position - DVec3::new(5.0, 4.0, -3.0)).length() < 1e-6, "{position:?}");
            assert!((direction.normalize() - DVec3::NEG_Y).length() < 1e-6, "{direction:?}");
            assert!((*inner - 0.1).abs() < 1e-7 && (*outer - 0.25).abs() < 1e-7 && *range == Some(8.0));
        }
        k => panic!("{k:?}"),
    }
    let own = &s.lights[4];
    assert_eq!(
        (own.ambient, own.diffuse, own.specular),
        (DVec3::splat(0.01), DVec3::new(0.5, 0.6, 0.7), DVec3::new(0.1, 0.2, 0.3))
    );
    match &own.kind {
        LightKind::Point { position, attenuation, .. } => {
            assert_eq!(*position, DVec3::new(7.0, 8.0, 9.0));
            assert_eq!(*attenuation, Attenuation::new(1.0, 0.5, 0.25));
        }
        k => panic!("{k:?}"),
    }
    match &s.lights[5].kind {
        LightKind::Directional { direction } => assert!((direction.normalize() - dir.normalize()).length() < 1e-6),
        k => panic!("{k:?}"),
    }
    assert!((s.lights[5].diffuse - DVec3::new(2.0, 1.8, 1.6) * PHOTOMETRIC_SCALE).abs().max_element() < 1e-6);
    // The file's camera, without zfar: an infinite far plane the scene accepts.
    assert!(matches!(s.camera.projection, Projection::Perspective { far, .. } if far == f64::INFINITY));
    assert!(s.camera.projection_matrix(16.0 / 9.0).is_finite());
    assert!((s.camera.eye - DVec3::new(0.0, 12.0, 0.0)).length() < 1e-9);
}

#[test]
fn index_widths_absent_indices_and_normalized_attributes() {
    let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut results = Vec::new();
    for comp in [5121, 5123, 5125, 0] {
        let mut d = Doc::new();
        let pos = d.vec3(&tri);
        let mut prim = json!({"attributes": {"POSITION": pos}});
        if comp != 0 {
            prim["indices"] = json!(d.indices(&[0, 1, 2], comp));
        }
        let m = d.push("meshes", json!({"primitives": [prim]}));
        d.root(json!({"mesh": m}));
        let s = load_slice(&d.embedded(), None, "t.gltf", &LoadOptions::default()).unwrap().scene;
        results.push((s.meshes[0].indices.clone(), s.meshes[0].positions.clone()));
    }
    assert!(results.iter().all(|r| r == &results[0]), "{results:?}");
    assert_eq!(results[0].0, vec![0, 1, 2]);

    // Normals as normalized i8 and positions as normalized u16 (quantized data).
    let mut d = Doc::new();
    let pos: Vec<u8> =
        [[0u16, 0, 0], [65535, 0, 0], [0, 65535, 0]].iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    let mut pos = pos;
    pos.extend_from_slice(&[0, 0]); // 6-byte elements: stride 6, view padded
    let pv = d.view(&pos);
    let pa = d.push("accessors", json!({"bufferView": pv, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}));
    let nv = d.view(&[0, 0, 127, 0, 0, 0, 0x81, 0, 0, 0, 127, 0]);
    d.json["bufferViews"][nv]["byteStride"] = json!(4);
    let na = d.push(
        "accessors",
        json!({"bufferView": nv, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"}),
    );
    let m = d.push("meshes", json!({"primitives": [{"attributes": {"POSITION": pa, "NORMAL": na}}]}));
    d.root(json!({"mesh": m}));
    let s = load_slice(&d.embedded(), None, "q.gltf", &LoadOptions::default()).unwrap().scene;
    assert_eq!(s.meshes[0].positions, tri.to_vec());
    assert_eq!(s.meshes[0].normals.as_ref().unwrap(), &vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]);
}

#[test]
fn missing_and_zero_normals_are_generated() {
    let mut d = Doc::new();
    let mut plane = tilelight::builtin::plane();
    plane.normals = Some(vec![[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let m = d.mesh(&plane, None);
    plane.normals = None;
    let m2 = d.mesh(&plane, None);
    d.root(json!({"mesh": m}));
    d.root(json!({"mesh": m2, "translation": [2, 0, 0]}));
    let s = load_slice(&d.embedded(), None, "n.gltf", &LoadOptions::default()).unwrap().scene;
    assert!(s.meshes[1].normals.is_none());
    for mesh in &s.meshes {
        for n in tilelight::low_level::geometry::repaired_normals(mesh) {
            assert!((glam::Vec3::from(n) - glam::Vec3::Y).length() < 1e-6, "{n:?}");
        }
    }
}

#[test]
fn strips_and_fans_become_lists_and_points_and_lines_are_skipped() {
    let loaded = load(sample("MeshPrimitiveModes.gltf"), &LoadOptions::default()).unwrap();
    let s = &loaded.scene;
    assert_eq!(s.meshes.len(), 3, "triangles, strip and fan");
    let area_and_winding = |m: &Mesh| {
        let p = |i: u32| glam::Vec3::from(m.positions[i as usize]).as_dvec3();
        m.indices.chunks(3).map(|t| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).z * 0.5).collect::<Vec<f64>>()
    };
    let areas: Vec<Vec<f64>> = s.meshes.iter().map(area_and_winding).collect();
    let total: Vec<f64> = areas.iter().map(|a| a.iter().sum()).collect();
    println!("triangle counts {:?}, signed areas {total:?}", areas.iter().map(Vec::len).collect::<Vec<_>>());
    for a in &areas {
        assert!(a.iter().all(|&x| x > 0.0), "every triangle keeps the list's counter-clockwise winding: {a:?}");
    }
    assert!((total[0] - total[1]).abs() < 1e-9 && (total[0] - total[2]).abs() < 1e-9);
    for mode in ["Points", "Lines", "LineLoop", "LineStrip"] {
        assert!(
            loaded.warnings.iter().any(|w| w.contains(&format!("mode {mode} skipped"))),
            "{mode}: {:?}",
            loaded.warnings
        );
    }
}

#[test]
fn sparse_accessor_is_applied() {
    let s = load(sample("SimpleSparseAccessor.gltf"), &LoadOptions::default()).unwrap().scene;
    let p = &s.meshes[0].positions;
    let max_y = p.iter().map(|v| v[1]).fold(f32::MIN, f32::max);
    let lifted = p.iter().filter(|v| v[1] > 1.5).count();
    println!("sparse: {} vertices, max y {max_y}, {lifted} lifted", p.len());
    // The accessor's max (which glTF defines after substitution) is y = 4; the base grid has y ≤ 1.
    assert_eq!(max_y, 4.0);
    assert_eq!(lifted, 3, "the three sparse values");
}

#[test]
fn cameras_are_chosen_and_reported() {
    let path = sample("Cameras.gltf");
    let first = load(&path, &LoadOptions::default()).unwrap();
    assert!(
        matches!(first.scene.camera.projection, Projection::Perspective { fovy, far, .. } if (fovy - 0.7).abs() < 1e-6 && far == 100.0)
    );
    assert!(first.notes.iter().any(|n| n.contains("aspect ratio 1")), "{:?}", first.notes);
    let ortho = load(&path, &LoadOptions { camera: Some(1), ..Default::default() }).unwrap();
    assert!(matches!(ortho.scene.camera.projection, Projection::Orthographic { height, .. } if height == 2.0));
    let (file, message) = gltf_err(load(&path, &LoadOptions { camera: Some(5), ..Default::default() }));
    assert!(
        file.ends_with("Cameras.gltf") && message.contains("camera 5") && message.contains("2 cameras"),
        "{message}"
    );
}

#[test]
fn files_without_camera_lights_or_geometry_get_defaults() {
    // Flat scenes in each axis plane are never seen edge-on by the automatic camera.
    for (name, normal) in [("Triangle.gltf", DVec3::Z), ("LightsSpot.gltf", DVec3::Y)] {
        let l = load(sample(name), &LoadOptions::default()).unwrap();
        let c = &l.scene.camera;
        let view = (c.target - c.eye).normalize();
        println!("{name}: auto camera at {:?}, |view·normal| = {:.3}", c.eye, view.dot(normal).abs());
        assert!(view.dot(normal).abs() > 0.8, "{name} is seen at a grazing angle");
        assert!(l.notes.iter().any(|n| n.contains("framed automatically")));
    }
    let mut d = Doc::new();
    let m = d.mesh(&tilelight::builtin::plane(), None);
    let y_to_z = glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2).to_array();
    d.root(json!({"mesh": m, "rotation": y_to_z, "scale": [3, 3, 3]}));
    let l = load_slice(&d.embedded(), None, "wall.gltf", &LoadOptions::default()).unwrap();
    let c = &l.scene.camera;
    assert!((c.target - c.eye).normalize().dot(DVec3::Z).abs() > 0.8, "a plane rotated to face +Z is seen face-on");
    assert!(l.notes.iter().any(|n| n.contains("headlight")), "{:?}", l.notes);
    assert_eq!(l.scene.lights.len(), 1);

    let mut empty = Doc::new();
    empty.root(json!({"name": "nothing here"}));
    let l = load_slice(&empty.embedded(), None, "empty.gltf", &LoadOptions::default()).unwrap();
    assert!(l.bounds.is_none() && l.scene.instances.is_empty());
    assert!(l.notes.iter().any(|n| n.contains("no geometry")), "{:?}", l.notes);
    l.scene.validate().unwrap();
}

#[test]
fn infinite_far_plane_is_valid_for_perspective_cameras_only() {
    let mut c = tilelight::builtin::lab().camera;
    c.projection = Projection::Perspective { fovy: 0.8, near: 0.5, far: f64::INFINITY };
    c.validate().unwrap();
    let p = c.projection_matrix(2.0);
    assert!(p.is_finite());
    let depth = |z: f64| {
        let v = p * DVec4::new(0.0, 0.0, z, 1.0);
        v.z / v.w
    };
    assert_eq!(depth(-0.5), 1.0, "reversed Z: the near plane is at depth 1");
    assert!(depth(-1e12) > 0.0 && depth(-1e12) < 1e-12, "depth tends to 0 at infinity");
    c.projection = Projection::Orthographic { height: 2.0, near: 0.5, far: f64::INFINITY };
    assert_eq!(c.validate().unwrap_err().field, "far");
    c.projection = Projection::Perspective { fovy: 0.8, near: 0.5, far: f64::NAN };
    assert_eq!(c.validate().unwrap_err().field, "far");
}

// ---------------------------------------------------------------- bad files (no GPU)

#[test]
fn bad_files_are_named_errors() {
    let dir = tmp("bad");
    let (good, _) = lit_floor();
    let text = good.embedded();
    let check = |name: &str, bytes: &[u8], want: &[&str]| {
        let path = write(&dir, name, bytes);
        let (file, message) = gltf_err(load(&path, &LoadOptions::default()));
        println!("{name}: {message}");
        assert!(file.ends_with(name), "{file}");
        for w in want {
            assert!(message.contains(w), "{name}: {message:?} lacks {w:?}");
        }
    };
    check("truncated.gltf", &text[..text.len() / 2], &["invalid glTF JSON", "EOF"]);
    let glb = good.glb();
    check("truncated.glb", &glb[..glb.len() * 2 / 3], &["GLB"]);
    check("not_gltf.gltf", b"\x89PNG\r\n\x1a\n this is an image", &["not a glTF file"]);
    check("empty.glb", b"", &["not a glTF file"]);

    // A missing external buffer.
    let path = good.external(&dir, "missing_bin");
    std::fs::remove_file(dir.join("missing_bin.bin")).unwrap();
    let (_, message) = gltf_err(load(&path, &LoadOptions::default()));
    assert!(message.contains("buffer 0") && message.contains("missing_bin.bin"), "{message}");

    // An index beyond the vertices.
    let mut d = Doc::new();
    let pos = d.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let idx = d.indices(&[0, 1, 99], 5123);
    let m = d.push("meshes", json!({"name": "tri", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}));
    d.root(json!({"mesh": m}));
    check(
        "index_range.gltf",
        &d.embedded(),
        &["mesh 0 \"tri\" primitive 0", "index 99", "out of range for 3 vertices"],
    );

    // An accessor index beyond the accessors.
    let mut bad = d.clone();
    bad.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(42);
    check("accessor_index.gltf", &bad.embedded(), &["meshes[0].primitives[0].attributes.POSITION", "accessor 42"]);
    let mut bad = d.clone();
    bad.json["meshes"][0]["primitives"][0]["indices"] = json!(7);
    check("indices_index.gltf", &bad.embedded(), &["meshes[0].primitives[0].indices", "Index out of bounds"]);

    // An accessor longer than its buffer view.
    let mut bad = d.clone();
    bad.json["accessors"][pos]["count"] = json!(10);
    check("accessor_overrun.gltf", &bad.embedded(), &["accessor 0 (POSITION)", "overrun buffer view 0"]);

    // A buffer view longer than its buffer.
    let mut bad = d.clone();
    bad.json["bufferViews"][0]["byteLength"] = json!(4096);
    check("view_overrun.glb", &bad.glb(), &["buffer view 0", "overrun buffer 0"]);

    // NaN positions.
    let mut nan = Doc::new();
    let pos = nan.vec3(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let m = nan.push("meshes", json!({"primitives": [{"attributes": {"POSITION": pos}}]}));
    nan.root(json!({"mesh": m}));
    check("nan.glb", &nan.glb(), &["mesh 0 primitive 0", "POSITION of vertex 1 is not finite"]);

    // An extension we do not have, required.
    let mut ext = d.clone();
    ext.json["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    ext.json["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    check("draco.gltf", &ext.embedded(), &["extensionsRequired[0]", "KHR_draco_mesh_compression", "not"]);

    // A node hierarchy that is not a tree.
    let mut cyc = Doc::new();
    cyc.root(json!({"name": "a", "children": [1]}));
    cyc.push("nodes", json!({"name": "b", "children": [0]}));
    check("cycle.gltf", &cyc.embedded(), &["node 0 \"a\" is reached twice"]);

    // Invalid light values reach Scene::validate through the loader, named.
    let (mut l, _) = lit_floor();
    let li = l.light(json!({"type": "spot", "spot": {"innerConeAngle": 0.9, "outerConeAngle": 0.5}}));
    l.root(json!({"extensions": {"KHR_lights_punctual": {"light": li}}}));
    check("cone.gltf", &l.embedded(), &["light 4", "field `inner`", "greater than outer"]);
}

/// Mutated files (truncated, bytes flipped, JSON fields changed) never panic;
/// what loads passes validation.
mod mutations {
    use super::*;
    use proptest::prelude::*;

    fn base() -> (Vec<u8>, Vec<u8>, Value) {
        let (d, _) = lit_floor();
        (d.embedded(), d.glb(), d.with_buffer(Some(format!("data:;base64,{}", base64::encode(&d.bin)))))
    }

    fn try_load(bytes: &[u8]) {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        if let Ok(l) = load_slice(bytes, Some(dir), "mutant", &LoadOptions::default()) {
            l.scene.validate().expect("a loaded scene validates");
        }
    }

    fn leaves(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    path.push(json!(k));
                    out.push(path.clone());
                    leaves(x, path, out);
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    path.push(json!(i));
                    out.push(path.clone());
                    leaves(x, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }

    fn replacement(k: usize) -> Value {
        [
            json!(-1),
            json!(0),
            json!(1),
            json!(3),
            json!(7),
            json!(255),
            json!(65536),
            json!(4294967296u64),
            json!(1e30),
            json!(-0.5),
            json!("x"),
            json!(null),
            json!([]),
            json!({}),
            json!(true),
            json!([0, 0, 0, 0]),
        ][k % 16]
            .clone()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn truncation_never_panics(glb in any::<bool>(), frac in 0.0f64..1.0) {
            let (gltf, glb_bytes, _) = base();
            let b = if glb { glb_bytes } else { gltf };
            try_load(&b[..(b.len() as f64 * frac) as usize]);
        }

        #[test]
        fn byte_flips_never_panic(glb in any::<bool>(), flips in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..8)) {
            let (gltf, glb_bytes, _) = base();
            let mut b = if glb { glb_bytes } else { gltf };
            for (at, x) in flips {
                let i = at.index(b.len());
                b[i] ^= x;
            }
            try_load(&b);
        }

        #[test]
        fn json_field_changes_never_panic(edits in prop::collection::vec((any::<prop::sample::Index>(), 0usize..16), 1..4)) {
            let (_, _, mut j) = base();
            for (at, k) in edits {
                let mut paths = Vec::new();
                leaves(&j, &mut Vec::new(), &mut paths);
                // Skip the big base64 string's path more often than not: edit structure.
                let path = &paths[at.index(paths.len())];
                let mut target = &mut j;
                for p in path {
                    target = match p {
                        Value::String(s) => &mut target[s.as_str()],
                        Value::Number(n) => &mut target[n.as_u64().unwrap() as usize],
                        _ => unreachable!(),
                    };
                }
                *target = replacement(k);
            }
            try_load(&serde_json::to_vec(&j).unwrap());
        }
    }
}

// ---------------------------------------------------------------- rendering (GPU)

#[test]
fn lights_light_the_pixels_they_project_to_and_match_the_reference() {
    let (d, expect) = lit_floor();
    let (w, h) = (160, 90);
    let loaded = load_slice(&d.glb(), None, "lit_floor.glb", &LoadOptions::default()).unwrap();
    let scene = &loaded.scene;
    let r = common::render(scene, RenderSettings::default(), w, h);
    common::assert_matches("glTF lit floor (infinite far plane)", &r, w as usize * h as usize / 2);
    let dark = hdr_at(&r, project(scene, DVec3::new(-8.0, 0.0, -5.0), w, h));
    for (p, channel) in &expect {
        let px = project(scene, *p, w, h);
        let c = hdr_at(&r, px);
        println!("light over {p:?} → pixel {px:?}: {c:?} (unlit floor {dark:?})");
        assert!(c[*channel] > 0.5 && c[*channel] > 20.0 * dark[*channel], "channel {channel} not lit at {px:?}: {c:?}");
        for other in (0..3).filter(|k| k != channel) {
            assert!(c[*channel] > 5.0 * c[other], "pixel {px:?} is not the light's colour: {c:?}");
        }
    }
    // The spot under its rig points straight down at (5, 0, −3).
    let c = hdr_at(&r, project(scene, DVec3::new(5.0, 0.0, -3.0), w, h));
    assert!(c.x > 0.5 && c.y > 0.5 && c.x > 20.0 * dark.x, "spot centre {c:?}");
    let edge = hdr_at(&r, project(scene, DVec3::new(5.0 + 4.0 * 0.3f64.tan(), 0.0, -3.0), w, h));
    assert!(edge.x < 0.2 * c.x, "outside the outer cone the spot's diffuse is gone: {edge:?} vs {c:?}");
}

#[test]
fn gltf_external_bin_and_glb_give_the_same_image() {
    let dir = tmp("same_image");
    let (d, _) = lit_floor();
    let paths = [
        write(&dir, "floor_embedded.gltf", &d.embedded()),
        d.external(&dir, "floor_external"),
        write(&dir, "floor.glb", &d.glb()),
    ];
    let images: Vec<_> = paths
        .iter()
        .map(|p| {
            let s = load(p, &LoadOptions::default()).unwrap().scene;
            common::render(&s, RenderSettings::default(), 96, 54).hdr.pixels
        })
        .collect();
    assert!(images[0].iter().any(|p| p[0] > 0.1), "the image is not black");
    assert!(images[0] == images[1] && images[0] == images[2], "the three encodings render differently");
}

#[test]
fn mirrored_node_is_lit_on_its_outside() {
    let mut d = Doc::new();
    let mat = d.push("materials", json!({"extras": {"kd": [0.8, 0.8, 0.8], "ks": [0, 0, 0]}}));
    let cube = d.mesh(&tilelight::builtin::cube(), Some(mat));
    d.root(json!({"name": "plain", "mesh": cube, "translation": [-1.2, 0, 0]}));
    // Mirrored in X by a parent (negative determinant), as exporters write it.
    let child = d.push("nodes", json!({"name": "mirrored", "mesh": cube}));
    d.root(json!({"name": "mirror", "scale": [-1, 1, 1], "translation": [1.2, 0, 0], "children": [child]}));
    let cam = d.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.1, "zfar": 50}}));
    d.root(json!({"camera": cam, "translation": [0, 0, 8]}));
    let sun = d.light(json!({"type": "directional", "intensity": 10}));
    d.root(json!({"rotation": aim(DVec3::new(0.0, 0.0, -1.0)), "extensions": {"KHR_lights_punctual": {"light": sun}}}));
    let s = load_slice(&d.embedded(), None, "mirror.gltf", &LoadOptions::default()).unwrap().scene;
    assert!(s.instances[1].transform.determinant() < 0.0);
    let (w, h) = (128, 72);
    let r = common::render(&s, RenderSettings::default(), w, h);
    common::assert_matches("glTF mirrored node", &r, 500);
    for (name, x) in [("plain", -1.2), ("mirrored", 1.2)] {
        let (px, py) = project(&s, DVec3::new(x, 0.0, 0.5), w, h);
        let i = (py * w + px) as usize;
        let n = r.gbuffer.normal(i);
        let c = hdr_at(&r, (px, py));
        println!("{name} cube, front face at pixel ({px}, {py}): view-space normal {n:?}, radiance {c:?}");
        assert!(n[2] > 0.99, "{name}: the front face's normal points away from the viewer: {n:?}");
        let lit = 0.8 * 10.0 * PHOTOMETRIC_SCALE;
        assert!((c.x - lit - 0.8 * 0.03).abs() < 1e-3, "{name}: front face radiance {c:?}, expected {lit}");
    }
}

#[test]
fn every_sample_renders_finite_and_reports_what_it_skips() {
    let dir = common::samples_dir();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("samples directory {}: {e} (set TILELIGHT_GLTF_SAMPLES)", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "gltf" || x == "glb"))
        .collect();
    files.sort();
    assert!(files.len() >= 13, "only {} glTF files in {}", files.len(), dir.display());
    let (w, h) = (96, 64);
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let loaded = load(f, &LoadOptions { aspect: w as f64 / h as f64, ..Default::default() })
            .unwrap_or_else(|e| panic!("{e}"));
        println!(
            "{name}: {} meshes, {} instances, {} lights",
            loaded.scene.meshes.len(),
            loaded.scene.instances.len(),
            loaded.scene.lights.len()
        );
        for n in &loaded.notes {
            println!("  note: {n}");
        }
        for wn in &loaded.warnings {
            println!("  skipped: {wn}");
        }
        let r = common::render(&loaded.scene, RenderSettings::default(), w, h);
        assert!(r.hdr.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "{name}: non-finite output");
        common::assert_matches(&name, &r, 20);
        let expect_warning = match name.as_str() {
            "MeshPrimitiveModes.gltf" => Some("mode Points skipped"),
            "SimpleSkin.gltf" => Some("rest pose"),
            "BoxAnimated.gltf" => Some("animations skipped"),
            _ => None,
        };
        if let Some(wn) = expect_warning {
            assert!(loaded.warnings.iter().any(|x| x.contains(wn)), "{name}: no warning about {wn:?}");
        }
        // Nothing is skipped but animations, skins (the rest pose) and point and line primitives.
        for wn in &loaded.warnings {
            let allowed = ["animations skipped", "rest pose", "mode Points", "mode Line"];
            assert!(allowed.iter().any(|a| wn.contains(a)), "{name}: unexpected warning {wn:?}");
        }
        let textured = !loaded.scene.images.is_empty();
        assert_eq!(textured, name == "Duck.gltf" || name == "BoxTextured.gltf", "{name}: images");
        if name == "BoxVertexColors.gltf" {
            assert!(loaded.scene.meshes.iter().any(|m| m.colors.is_some()), "{name}: vertex colours");
        }
    }
}

/// Linear HDR colours of the covered pixels of a sample rendered at 160×90.
fn covered_colours(file: &str) -> Vec<DVec3> {
    let loaded = load(sample(file), &LoadOptions::default()).unwrap();
    let r = common::render(&loaded.scene, RenderSettings::default(), 160, 90);
    common::assert_matches(file, &r, 400);
    (0..r.hdr.pixels.len())
        .filter(|&i| r.gbuffer.material(i).is_some())
        .map(|i| DVec3::from_array(std::array::from_fn(|c| r.hdr.pixels[i][c] as f64)))
        .collect()
}

#[test]
fn duck_is_yellow_and_box_textured_shows_its_logo() {
    // The Duck's texture is yellow: most covered pixels have red and green well above blue.
    let duck = covered_colours("Duck.gltf");
    let yellow = duck.iter().filter(|c| c.x > 2.0 * c.z && c.y > 2.0 * c.z && c.y > 0.4 * c.x).count();
    println!("Duck.gltf: {yellow} of {} covered pixels yellow", duck.len());
    assert!(yellow * 10 > duck.len() * 8, "Duck.gltf: only {yellow} of {} pixels yellow", duck.len());
    // BoxTextured's Cesium logo: blue, green and white regions on every visible face
    // (without the texture its white metal would have no blue or green pixel).
    let boxed = covered_colours("BoxTextured.gltf");
    let blue = boxed.iter().filter(|c| c.z > 1.3 * c.x && c.z > 1.1 * c.y).count();
    let green = boxed.iter().filter(|c| c.y > 1.3 * c.x && c.y > 1.3 * c.z).count();
    let white = boxed.iter().filter(|c| c.min_element() > 0.7 * c.max_element()).count();
    println!("BoxTextured.gltf: {blue} blue, {green} green, {white} white of {} covered pixels", boxed.len());
    for (what, n) in [("blue", blue), ("green", green), ("white", white)] {
        assert!(n * 10 > boxed.len(), "BoxTextured.gltf: only {n} {what} pixels of {}", boxed.len());
    }
}

#[test]
fn lights_spot_red_green_and_blue_each_light_the_plane() {
    let loaded = load(sample("LightsSpot.gltf"), &LoadOptions::default()).unwrap();
    let s = &loaded.scene;
    assert_eq!(s.lights.len(), 3);
    let (w, h) = (160, 90);
    let r = common::render(s, RenderSettings::default(), w, h);
    common::assert_matches("LightsSpot.gltf", &r, w as usize * h as usize / 8);
    for (light, channel) in s.lights.iter().zip(0..3) {
        let LightKind::Spot { position, direction, .. } = light.kind else { panic!("{light:?}") };
        let hit = position + direction * (-position.y / direction.y);
        let px = project(s, hit, w, h);
        let c = hdr_at(&r, px);
        println!("{}: cone axis meets the plane at {hit:.2?}, pixel {px:?}: {c:.3?}", light.name);
        assert!(c[channel] > 0.3, "{}: the plane is not lit: {c:?}", light.name);
        assert!(c[channel] < 4.0, "{}: blown out at the default exposure: {c:?}", light.name);
        for other in (0..3).filter(|&k| k != channel) {
            assert!(c[channel] > 3.0 * c[other], "{}: wrong colour {c:?}", light.name);
        }
    }
}

#[test]
fn empty_file_renders_the_background() {
    let mut empty = Doc::new();
    empty.root(json!({"name": "nothing here"}));
    let s = load_slice(&empty.glb(), None, "empty.glb", &LoadOptions::default()).unwrap().scene;
    let r = common::render(&s, RenderSettings::default(), 32, 18);
    assert_eq!(r.stats.background_mismatch, 0);
    assert!(r.hdr.pixels.iter().all(|p| (p[0] as f64 - s.background.x).abs() < 1e-6));
}

// ---------------------------------------------------------------- command line

fn tilelight() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tilelight"))
}

#[test]
fn cli_renders_files_lists_them_and_refuses_bad_ones() {
    let dir = tmp("cli");
    let png = dir.join("spot.png");
    let out = tilelight()
        .arg("render")
        .arg(sample("LightsSpot.gltf"))
        .args(["--width", "96", "--height", "54", "--add-lights", "20", "--seed", "3", "--exposure", "0.5", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{stdout}{stderr}");
    assert!(out.status.success());
    assert!(stdout.contains("0 directional + 23 point/spot lights"), "{stdout}");
    assert!(stderr.contains("framed automatically") && stderr.contains("added 20 point/spot lights"));
    assert_eq!(image::open(&png).unwrap().width(), 96);

    let out = tilelight()
        .arg("render")
        .arg(sample("MeshPrimitiveModes.gltf"))
        .args(["--width", "64", "--height", "36", "--out"])
        .arg(dir.join("m.png"))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("warning: mesh 0 \"mesh with POINTS\" primitive 0: mode Points skipped"));

    let out = tilelight().arg("info").arg(sample("Duck.gltf")).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    assert!(out.status.success());
    for want in [
        "meshes: 1",
        "materials (as Blinn-Phong): 1",
        "textures: 1",
        "texture 0 (image 0: 512×512",
        "lights: 0",
        "cameras: 1",
        "skipped or substituted: nothing",
    ] {
        assert!(stdout.contains(want), "info lacks {want:?}");
    }

    let bad = write(&dir, "broken.gltf", b"{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
    let bad_png = dir.join("broken.png");
    let out = tilelight().arg("render").arg(&bad).arg("--out").arg(&bad_png).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("broken.gltf") && stderr.contains("invalid glTF JSON"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked") && !bad_png.exists());
    let out = tilelight().args(["render", "--scene", "stress", "--out", "x.png"]).arg(&bad).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("cannot be used with"));
}

/// Found by the gltf fuzz target (fuzz/, docs/robustness.md): gltf 1.4.1's
/// validation accepts an image with neither `uri` nor `bufferView`, or a
/// `bufferView` image without `mimeType`, and `Image::source` then unwraps a
/// None (the fuzzer's input was BoxTextured.gltf's GLB twin with `"uri"`
/// mutated to `"u=i"`). Both are named errors before the crate sees them.
#[test]
fn images_without_a_source_or_a_mime_type_are_errors_not_panics() {
    let cases = [
        (r#"{"asset":{"version":"2.0"},"images":[{"name":"no source"}]}"#, "images[0]: neither `uri` nor `bufferView`"),
        (
            r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],
               "bufferViews":[{"buffer":0,"byteLength":4}],"images":[{"bufferView":0}]}"#,
            "images[0]: a `bufferView` image needs a `mimeType`",
        ),
    ];
    for (json, want) in cases {
        let (file, message) = gltf_err(load_slice(json.as_bytes(), None, "fuzzed.gltf", &LoadOptions::default()));
        assert_eq!(file, "fuzzed.gltf");
        assert!(message.contains(want), "{message}");
    }
}
