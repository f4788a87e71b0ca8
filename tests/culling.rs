//! The culling strategies (`RenderSettings::culling`) beside the depth mask
//! that tests/binning.rs covers: tiles bounded by depth alone, and clusters
//! (tiles × depth slices over the whole view volume). Each lists every light of
//! its exact set (for clusters, every light reaching the cluster's volume,
//! computed in f64 from the slice table and the frustum), ascending, equal to
//! the CPU mirror, and renders brute force's image within the cutoff's bound;
//! at ε = 0 the same bits, and the same frame twice bit for bit (the depth mask's too).

mod common;

use common::binning_check::{awkward_scene, brute, check, render};
use common::gpu;
use glam::DVec3;
use tilelight::builtin::{self, StressParams};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::{Culling, SliceTable, CLUSTER_SLICES, SLICE_INFINITY};
use tilelight::scene::*;
use tilelight::{RenderSettings, Renderer};

const STRATEGIES: [Culling; 2] = [Culling::Tiles, Culling::Clusters];

#[test]
fn awkward_lights_are_listed_by_every_strategy() {
    for culling in STRATEGIES {
        for (seed, ortho, tile) in [(1, false, 16), (2, false, 8), (3, true, 32)] {
            let settings = RenderSettings { culling, tile_size: tile, ..Default::default() };
            let name = format!("{} awkward seed {seed} ortho {ortho} tile {tile}", culling.name());
            check(&name, &awkward_scene(seed, ortho), settings, 160, 96);
        }
    }
}

/// An infinite far plane: the clusters' last slice goes to infinity, and lights far
/// past every finite slice are listed there.
#[test]
fn an_infinite_far_plane_gets_a_last_slice_to_infinity() {
    let mut scene = awkward_scene(6, false);
    // Wide (|x/−z| up to 1.7 at the edges): the last slice's box would pass f32 there unclamped.
    scene.camera.projection = Projection::Perspective { fovy: 1.6, near: 0.1, far: f64::INFINITY };
    // Far out along the view: past the last finite slice (4,096 × near = 410 units).
    let eye = scene.camera.eye;
    let forward = (scene.camera.target - eye).normalize();
    let far = Light::point("far away", eye + forward * 600.0, DVec3::splat(50.0), Attenuation::new(1.0, 0.0, 0.0));
    scene.lights.push(far.with_range(Some(30.0)));
    let settings = RenderSettings { culling: Culling::Clusters, ..Default::default() };
    check("clusters, infinite far plane", &scene, settings, 160, 96);
    let f = render(&scene, settings, 160, 96);
    let lists = f.lists.unwrap();
    assert_eq!(*lists.slices.bounds.last().unwrap(), SLICE_INFINITY);
    let last = lists.slices.slices() - 1;
    assert!(lists.slices.range(last).0 < 600.0 - 30.0, "{:?}", lists.slices.bounds);
    // The centre tile's last cluster lists the far light (it is the scene's last light).
    let cell = last as usize * lists.grid.n_tiles() + lists.grid.tile_of(80, 48);
    let index = (f.renderer.last_view_lights().local.len() - 1) as u32;
    assert!(lists.list(cell).contains(&index), "the last slice lacks the far light: {:?}", lists.list(cell));
}

/// The host's own matrices: off-centre perspective and orthographic frusta.
#[test]
fn clusters_under_off_centre_host_matrices() {
    use glam::{DMat4, DVec4};
    let mut scene = awkward_scene(4, false);
    let view = scene.camera.view_matrix();
    let (l, r, b, t, n, f) = (-0.04, 0.12, -0.05, 0.07, 0.1, 100.0);
    let proj = DMat4::from_cols(
        DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
        DVec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
        DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    );
    scene.camera = Camera::from_matrices(view, proj, DepthConvention::Standard);
    let settings = RenderSettings { culling: Culling::Clusters, ..Default::default() };
    check("clusters, off-centre host perspective", &scene, settings, 160, 96);
}

#[test]
fn no_cutoff_equals_brute_force_for_every_strategy() {
    let scene = builtin::stress(StressParams { lights: 400, seed: 5, ..Default::default() });
    for culling in STRATEGIES {
        let settings = RenderSettings { cutoff: 0.0, culling, ..Default::default() };
        let tiled = render(&scene, settings, 160, 90);
        let reference = render(&scene, brute(settings), 160, 90);
        let differing = tiled.hdr.pixels.iter().zip(&reference.hdr.pixels).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{}, ε = 0: tiled differs from brute force at {differing} pixels", culling.name());
    }
}

#[test]
fn the_same_frame_twice_is_bit_identical_for_every_strategy() {
    let scene = builtin::stress(StressParams { lights: 3000, seed: 11, ..Default::default() });
    let ctx = gpu();
    for culling in [Culling::Tiles, Culling::DepthMask, Culling::Clusters] {
        let settings = RenderSettings { culling, tile_size: 8, ..Default::default() };
        let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        r.load_scene(&scene).unwrap();
        r.redo_overflow = true;
        let target = Offscreen::new(&ctx.device, 160, 90, wgpu::TextureFormat::Rgba8UnormSrgb);
        let mut frames = Vec::new();
        for _ in 0..3 {
            r.render(&scene, &target.target()).unwrap();
            frames.push((r.read_hdr().unwrap().pixels, r.read_tile_lists().unwrap()));
        }
        let slices = if culling == Culling::Clusters { CLUSTER_SLICES } else { 1 };
        assert_eq!(frames[0].1.grid.slices, slices);
        assert!(frames[1] == frames[0] && frames[2] == frames[0], "{} frames of the same scene differ", culling.name());
    }
}

/// The built-in scenes (the lab, stress, the sphere at a reduced light count) under
/// each strategy (tests/binning.rs has the depth mask's).
#[test]
fn the_built_in_scenes_under_every_strategy() {
    let lab = builtin::lab();
    let stress = builtin::stress(StressParams { lights: 500, seed: 4, ..Default::default() });
    let sphere = builtin::sphere_lights(builtin::SphereParams { lights: 2000, range: 2.0, ..Default::default() });
    for culling in STRATEGIES {
        for (name, scene) in [("lab", &lab), ("stress", &stress), ("sphere", &sphere)] {
            let settings = RenderSettings { culling, ..Default::default() };
            check(&format!("{name}, {}", culling.name()), scene, settings, 160, 96);
        }
    }
}

/// Lights centred on slice edges (the exact f32 boundaries of the table) at tile
/// corners, with radii that end on the next edge or just short of it: the lookup's
/// comparisons and the boxes' growth keep every one listed where it reaches.
#[test]
fn lights_on_slice_edges_leave_no_gaps() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let (w, h) = (128u32, 96u32);
    let (near, far) = scene.camera.depth_range();
    let table = SliceTable::new(near, far, false, CLUSTER_SLICES);
    let view = scene.camera.view_matrix();
    let world = view.inverse();
    let proj = scene.camera.projection_matrix(w as f64 / h as f64);
    let (sx, sy) = (proj.x_axis.x, proj.y_axis.y);
    for k in 1..table.slices() as usize {
        let depth = table.bounds[k] as f64;
        let next = table.bounds[(k + 1).min(table.slices() as usize)] as f64;
        for (px, py) in [(32u32, 32u32), (64, 48), (96, 64)] {
            // The view-space point at depth `depth` on the ray through pixel corner (px, py).
            let ndc = (px as f64 / w as f64 * 2.0 - 1.0, 1.0 - py as f64 / h as f64 * 2.0);
            let p = glam::DVec3::new(ndc.0 / sx * depth, ndc.1 / sy * depth, -depth);
            let at = world.transform_point3(p);
            let i = scene.lights.len();
            let r = if i.is_multiple_of(2) { (next - depth).max(1e-3) } else { 0.5 * (next - depth).max(1e-3) };
            let l = Light::point(
                &format!("edge {k} at ({px}, {py})"),
                at,
                DVec3::splat(0.6),
                Attenuation::new(1.0, 0.0, 1.0),
            );
            scene.lights.push(l.with_range(Some(r)));
        }
    }
    for culling in STRATEGIES {
        let settings = RenderSettings { culling, ..Default::default() };
        check(&format!("slice edges, {}", culling.name()), &scene, settings, w, h);
        let f = render(&scene, RenderSettings { cutoff: 0.0, ..settings }, w, h);
        let b = render(&scene, brute(RenderSettings { cutoff: 0.0, ..settings }), w, h);
        assert!(f.hdr.pixels == b.hdr.pixels, "slice edges, {}, ε = 0: tiled differs from brute force", culling.name());
    }
}

/// The test tile lists fail: a light hanging between the camera and the floor,
/// too small to reach it, lights no covered pixel, so no tile lists it; the
/// cluster around it has no geometry, but a transparent surface or a host's
/// forward pass there needs it, and the cluster lists it.
#[test]
fn an_empty_cluster_in_front_of_the_wall_lists_the_light_in_it() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let eye = scene.camera.eye;
    let forward = (scene.camera.target - eye).normalize();
    let at = eye + forward * 3.0;
    let l = Light::point("hanging", at, DVec3::splat(0.8), Attenuation::new(1.0, 0.0, 1.0));
    scene.lights.push(l.with_range(Some(0.25)));
    let (w, h) = (96, 64);
    let tiles = render(&scene, RenderSettings::default(), w, h).lists.unwrap();
    let t = tiles.grid.tile_of(w / 2, h / 2);
    assert!(tiles.covered[t] > 0 && tiles.list(t).is_empty(), "the depth mask lists {:?}", tiles.list(t));
    let settings = RenderSettings { culling: Culling::Clusters, ..Default::default() };
    let f = render(&scene, settings, w, h);
    let lists = f.lists.unwrap();
    // The light's depth along −Z: 3 (it is on the view axis).
    let slice = lists.slices.slice_of(3.0) as usize;
    let cell = slice * lists.grid.n_tiles() + t;
    assert_eq!(lists.list(cell), &[0], "cluster {cell} (slice {slice}) around the light");
    // And a cluster farther along the view (its slice starts past the light's reach) does not.
    let behind = lists.slices.slice_of(5.0) as usize;
    assert!(behind > slice && lists.list(behind * lists.grid.n_tiles() + t).is_empty());
    check("clusters, a light in empty space", &scene, settings, w, h);
}

/// The slice table the GPU reads is the CPU's, and its edges are where the lighting
/// pass looks pixels up: the clusters' lists at every pixel hold what the pixel's
/// own point needs (the check's image bound), for a camera whose near and far planes
/// are far apart.
#[test]
fn slices_span_a_deep_view() {
    let mut scene = builtin::stress(StressParams { lights: 600, seed: 2, ..Default::default() });
    scene.camera.projection = Projection::Perspective { fovy: 0.8, near: 0.01, far: 10_000.0 };
    let table = SliceTable::new(0.01, 10_000.0, false, CLUSTER_SLICES);
    let settings = RenderSettings { culling: Culling::Clusters, ..Default::default() };
    let f = render(&scene, settings, 128, 72);
    assert_eq!(f.lists.as_ref().unwrap().slices, table);
    check("clusters, near 0.01, far 10,000", &scene, settings, 128, 72);
}

/// The scene as a glTF file: a glTF mesh per (mesh, material) the instances use,
/// nodes with the instances' matrices, materials and lights with the lecture's
/// terms in `extras` (docs/gltf.md), the camera on a node. The scene's ambient and
/// background are not glTF's: the caller copies them.
fn write_gltf(scene: &Scene) -> common::gltf_writer::Doc {
    use serde_json::json;
    let mut d = common::gltf_writer::Doc::new();
    let v = |c: DVec3| json!([c.x, c.y, c.z]);
    let materials: Vec<usize> = scene
        .materials
        .iter()
        .map(|m| {
            d.push(
                "materials",
                json!({"name": m.name, "extras": {"ka": v(m.ka()), "kd": v(m.diffuse), "ks": v(m.specular), "shininess": m.shininess}}),
            )
        })
        .collect();
    let mut meshes = std::collections::HashMap::new();
    for inst in &scene.instances {
        let mesh = *meshes
            .entry((inst.mesh, inst.material))
            .or_insert_with(|| d.mesh(&scene.meshes[inst.mesh], Some(materials[inst.material])));
        d.root(json!({"mesh": mesh, "matrix": inst.transform.to_cols_array()}));
    }
    for l in &scene.lights {
        let aim = |dir: DVec3| glam::DQuat::from_rotation_arc(DVec3::NEG_Z, dir.normalize()).to_array();
        let (pos, att, range, spot) = match l.kind {
            LightKind::Point { position, attenuation, range } => (position, attenuation, range, None),
            LightKind::Spot { position, direction, attenuation, range, inner, outer } => {
                (position, attenuation, range, Some((direction, inner, outer)))
            }
            LightKind::Directional { .. } => unreachable!("the colonnade has no directional light"),
        };
        let mut light = json!({"type": "point", "name": l.name, "color": [1, 1, 1], "intensity": 1,
            "extras": {"ambient": v(l.ambient), "diffuse": v(l.diffuse), "specular": v(l.specular),
                       "attenuation": [att.c0, att.c1, att.c2]}});
        if let Some(r) = range {
            light["range"] = json!(r);
        }
        let mut node = json!({"translation": v(pos)});
        if let Some((dir, inner, outer)) = spot {
            light["type"] = json!("spot");
            light["spot"] = json!({"innerConeAngle": inner, "outerConeAngle": outer});
            node["rotation"] = json!(aim(dir));
        }
        let index = d.light(light);
        node["extensions"] = json!({"KHR_lights_punctual": {"light": index}});
        d.root(node);
    }
    let Projection::Perspective { fovy, near, far } = scene.camera.projection else { unreachable!() };
    let cam =
        d.push("cameras", json!({"type": "perspective", "perspective": {"yfov": fovy, "znear": near, "zfar": far}}));
    let world = scene.camera.view_matrix().inverse();
    let (_, rotation, translation) = world.to_scale_rotation_translation();
    d.root(json!({"camera": cam, "translation": v(translation), "rotation": rotation.to_array()}));
    d
}

/// The colonnade and its glTF twin (written by this test, loaded by the glTF path)
/// under each strategy: the lists hold their exact sets, and the twin renders the
/// built-in scene's image.
#[test]
fn the_colonnade_and_its_gltf_twin_under_every_strategy() {
    let scene = builtin::colonnade(builtin::ColonnadeParams { lights: 400, ..Default::default() });
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("colonnade");
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_gltf(&scene).external(&dir, "colonnade");
    let options = tilelight::gltf::LoadOptions { aspect: 160.0 / 96.0, ..Default::default() };
    let mut twin = tilelight::gltf::load(&path, &options).unwrap().scene;
    (twin.ambient, twin.background) = (scene.ambient, scene.background);
    assert_eq!((twin.lights.len(), twin.instances.len()), (scene.lights.len(), scene.instances.len()));
    let mut pairs = Vec::new();
    for culling in [Culling::Tiles, Culling::DepthMask, Culling::Clusters] {
        let settings = RenderSettings { culling, ..Default::default() };
        check(&format!("colonnade, {}", culling.name()), &scene, settings, 160, 96);
        check(&format!("colonnade glTF twin, {}", culling.name()), &twin, settings, 160, 96);
        let (a, b) = (render(&scene, settings, 160, 96), render(&twin, settings, 160, 96));
        let worst = a
            .hdr
            .pixels
            .iter()
            .zip(&b.hdr.pixels)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / (1.0 + p[c].abs())))
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-4, "{}: the glTF twin's image differs by {worst} (relative)", culling.name());
        let lists = a.lists.unwrap();
        pairs.push(lists.pairs_evaluated());
        println!("colonnade, {}: {} light-pixel pairs, twin {worst:.2e} off", culling.name(), pairs.last().unwrap());
    }
    // Which strategy evaluates fewer light-pixel pairs depends on the size (the tiles' world
    // extent against the lights' radii): issue 21's comparison, not a property to hold here.
    println!("colonnade at 160×96, light-pixel pairs (tiles, depth-mask, clusters): {pairs:?}");
}

/// `Culling::Auto`'s statistic, summed on the GPU by the tile-bounds pass, equals its
/// CPU twin on the frame's G-buffer: on depth-mask frames and on cluster frames, both
/// G-buffer layouts, perspective and orthographic.
#[test]
fn the_auto_statistic_equals_its_cpu_twin() {
    use tilelight::low_level::binning::auto_statistic;
    use tilelight::settings::GBufferPrecision;
    let colonnade = builtin::colonnade(builtin::ColonnadeParams { lights: 200, ..Default::default() });
    let cases = [
        ("colonnade", colonnade.clone(), GBufferPrecision::Full),
        ("colonnade, compact", colonnade, GBufferPrecision::Compact),
        ("lab", builtin::lab(), GBufferPrecision::Full),
        ("awkward, orthographic", awkward_scene(3, true), GBufferPrecision::Compact),
    ];
    let ctx = gpu();
    for (name, scene, gbuffer) in cases {
        let settings = RenderSettings { culling: Culling::Auto, gbuffer, ..Default::default() };
        let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
        r.load_scene(&scene).expect("load");
        let target = Offscreen::new(&ctx.device, 160, 96, wgpu::TextureFormat::Rgba8UnormSrgb);
        let (near, far) = scene.camera.depth_range();
        let slices = SliceTable::new(near, far, scene.camera.is_orthographic(), CLUSTER_SLICES);
        let mut ran = Vec::new();
        for _ in 0..3 {
            let info = r.render(&scene, &target.target()).expect("render");
            r.read_list_totals().expect("totals");
            let got = r.auto_culling().latest().expect("a statistic came back");
            assert_eq!(got.frame, info.frame, "{name}");
            let cpu = auto_statistic(&r.read_gbuffer().unwrap(), &info.grid.unwrap(), &slices);
            assert!(cpu.covered > 0, "{name}: nothing lit");
            assert_eq!((got.occupied, got.covered), (cpu.occupied, cpu.covered), "{name}, {}", info.culling.name());
            ran.push(info.culling);
        }
        println!(
            "{name}: ran {:?}, {:.3} slices / lit px",
            ran,
            r.auto_culling().latest().unwrap().slices_per_px().unwrap()
        );
        if name.starts_with("colonnade") {
            // 3.4 slices per lit pixel at 160×96 (BENCHMARKS.md): clusters from the second frame.
            assert_eq!(ran, [Culling::DepthMask, Culling::Clusters, Culling::Clusters], "{name}");
        }
    }
}

/// Auto's frames are the fixed strategies' frames, bit for bit: the statistic changes
/// nothing else. The colonnade at 160×96 switches to clusters once its first frame's
/// statistic is back, and back to the depth mask at 320×180 (2.0 slices per lit pixel);
/// the stress scene stays on the depth mask.
#[test]
fn auto_frames_are_the_fixed_strategies_frames() {
    let ctx = gpu();
    let colonnade = builtin::colonnade(builtin::ColonnadeParams { lights: 300, ..Default::default() });
    let stress = builtin::stress(StressParams { lights: 300, seed: 2, ..Default::default() });
    let fixed = |scene: &Scene, culling: Culling, w: u32, h: u32| {
        let f = render(scene, RenderSettings { culling, ..Default::default() }, w, h);
        (f.hdr.pixels, f.lists.expect("lists"))
    };
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings { culling: Culling::Auto, ..Default::default() })
        .expect("renderer");
    r.redo_overflow = true;
    r.load_scene(&colonnade).expect("load");
    let expect = |scene: &Scene, w: u32, h: u32, want: Culling, r: &mut Renderer| {
        let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
        let info = r.render(scene, &target.target()).expect("render");
        assert_eq!(info.culling, want, "{w}×{h}");
        let (hdr, lists) = fixed(scene, want, w, h);
        let got = r.read_tile_lists().expect("lists");
        assert_eq!(got.culling, want);
        assert!(
            got.offsets == lists.offsets && got.entries == lists.entries,
            "{w}×{h}: lists differ from {}",
            want.name()
        );
        let same =
            r.read_hdr().unwrap().pixels.iter().zip(&hdr).all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
        assert!(same, "{w}×{h}: auto's image differs from {}'s", want.name());
    };
    expect(&colonnade, 160, 96, Culling::DepthMask, &mut r);
    expect(&colonnade, 160, 96, Culling::Clusters, &mut r);
    expect(&colonnade, 320, 180, Culling::Clusters, &mut r);
    expect(&colonnade, 320, 180, Culling::DepthMask, &mut r);
    r.load_scene(&stress).expect("load");
    for _ in 0..2 {
        expect(&stress, 160, 96, Culling::DepthMask, &mut r);
    }
}

/// `Renderer::encode_heatmap` (the overlay drawn on the GPU from the lists in place) against
/// its CPU twin: each covered pixel blended 60 % towards `heatmap::ramp` of its list's length
/// over the frame's longest list, in linear light, within 2 of 255 (the GPU blends the
/// unrounded ramp); uncovered pixels untouched. The depth mask (tile lists) and clusters
/// (each pixel's cluster at its depth), both G-buffer layouts.
#[test]
fn the_gpu_heatmap_overlay_equals_its_cpu_twin() {
    use tilelight::low_level::heatmap::ramp;
    use tilelight::settings::GBufferPrecision;
    let ctx = gpu();
    let scene = builtin::stress(StressParams { lights: 40, seed: 4, ..Default::default() });
    let to_lin = |b: u8| {
        let c = b as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let to_srgb = |l: f64| {
        let c = if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
        (c * 255.0).round().clamp(0.0, 255.0)
    };
    for (culling, gbuffer) in [
        (Culling::DepthMask, GBufferPrecision::Full),
        (Culling::Clusters, GBufferPrecision::Full),
        (Culling::Clusters, GBufferPrecision::Compact),
    ] {
        let name = format!("{} {gbuffer:?}", culling.name());
        let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings { culling, gbuffer, ..Default::default() })
            .expect("renderer");
        r.redo_overflow = true;
        r.load_scene(&scene).expect("load");
        // A second, larger frame of the same renderer: its targets and lists are new, and so
        // must be the overlay's bind groups.
        for (w, h) in [(160u32, 96u32), (240, 136)] {
            let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
            r.render(&scene, &target.target()).expect("render");
            let base = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
            let lists = r.read_tile_lists().unwrap();
            let gb = r.read_gbuffer().unwrap();
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            assert!(r.encode_heatmap(&mut encoder, &target.target()).expect("heatmap"), "{name}: drawn");
            ctx.queue.submit([encoder.finish()]);
            let heat = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
            let longest = (0..lists.grid.n_cells()).map(|c| lists.list(c).len()).max().unwrap().max(1);
            let (mut worst, mut tinted) = (0.0f64, 0);
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    let (b, h) = (base.get_pixel(x, y), heat.get_pixel(x, y));
                    if gb.material(i).is_none() {
                        assert_eq!(b, h, "{name}: ({x}, {y}) is uncovered but was tinted");
                        continue;
                    }
                    let n = lists.list(lists.cell_of(x, y, gb.position(i)[2])).len();
                    let c = ramp(n as f32 / longest as f32);
                    for k in 0..3 {
                        let want = to_srgb(0.6 * to_lin(c[k]) + 0.4 * to_lin(b[k]));
                        worst = worst.max((want - h[k] as f64).abs());
                    }
                    tinted += 1;
                }
            }
            println!("{name} {w}×{h}: {tinted} pixels tinted, longest list {longest}, worst {worst} of 255");
            assert!(tinted > 1000 && worst <= 2.0, "{name} {w}×{h}: the overlay is {worst} of 255 off its CPU twin");
        }
    }
}
