//! The culling strategies (`RenderSettings::culling`) beside the depth mask
//! that tests/binning.rs covers: tiles bounded by depth alone, and clusters
//! (tiles × depth slices over the whole view volume). Each lists every light of
//! its exact set (for clusters, every light reaching the cluster's volume,
//! computed in f64 from the slice table and the frustum), ascending, equal to
//! the CPU mirror, and renders brute force's image within the cutoff's bound;
//! at ε = 0 the same bits, and the same frame twice bit for bit.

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
    scene.camera.projection = Projection::Perspective { fovy: 0.9, near: 0.1, far: f64::INFINITY };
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
fn the_same_cluster_frame_twice_is_bit_identical() {
    let scene = builtin::stress(StressParams { lights: 3000, seed: 11, ..Default::default() });
    let ctx = gpu();
    let settings = RenderSettings { culling: Culling::Clusters, tile_size: 8, ..Default::default() };
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(&scene).unwrap();
    r.redo_overflow = true;
    let target = Offscreen::new(&ctx.device, 160, 90, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut frames = Vec::new();
    for _ in 0..3 {
        r.render(&scene, &target.target()).unwrap();
        frames.push((r.read_hdr().unwrap().pixels, r.read_tile_lists().unwrap()));
    }
    assert_eq!(frames[0].1.grid.slices, CLUSTER_SLICES);
    assert!(frames[1] == frames[0] && frames[2] == frames[0], "cluster frames of the same scene differ");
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
