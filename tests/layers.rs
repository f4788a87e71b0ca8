//! Transparent layers (BLEND materials): the GPU's per-pixel lists, lit from
//! the cluster lists and composited in f32, against the layered ray tracer
//! (`raytrace::trace_layered`, f64), and the cases the issue names: a pane over
//! the lab and over the background, overlapping panes in either order, a light
//! only the pane sees, alpha 0 and alpha 1, intersecting panes, more layers
//! than a pixel keeps and more fragments than the buffer holds.
//!
//! Bound: |gpu − ray| ≤ LAYER_TOL · (1 + |ray|) per channel with ε = 0 (the
//! ray tracer shades every light everywhere), at pixels away from every
//! silhouette (each neighbour's ray meets the same surfaces).

mod common;

use common::gpu;
use glam::{DMat4, DQuat, DVec3};
use tilelight::builtin;
use tilelight::headless::Offscreen;
use tilelight::low_level::raytrace::{trace_layered, Tracer};
use tilelight::scene::*;
use tilelight::{LightingMode, RenderSettings, Renderer, SpecularModel};

/// Twice the opaque bound of tests/independent.rs: each layer is shaded within
/// it and the composite's weights sum to at most 1; the rest is f32 blending.
const LAYER_TOL: f64 = 1e-4;
const W: u32 = 160;
const H: u32 = 90;

/// A `width`×`height` pane facing the camera, `distance` in front of the eye, offset
/// (right, up) in the camera's plane.
fn pane(scene: &Scene, distance: f64, offset: (f64, f64), size: (f64, f64)) -> DMat4 {
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let centre = c.eye + forward * distance + right * offset.0 + up * offset.1;
    // The plane mesh faces +Y, spans X and Z: +Y to the camera, X along right.
    let rot = glam::DMat3::from_cols(right, -forward, -up);
    DMat4::from_scale_rotation_translation(DVec3::new(size.0, 1.0, size.1), DQuat::from_mat3(&rot), centre)
}

/// Adds a BLEND material and a pane instance of it; returns the material's index.
fn add_pane(scene: &mut Scene, name: &str, diffuse: DVec3, alpha: f64, transform: DMat4) -> usize {
    let mesh = scene.meshes.iter().position(|m| m.name == "plane").unwrap_or_else(|| {
        scene.meshes.push(builtin::plane());
        scene.meshes.len() - 1
    });
    let mut m = Material::new(name, diffuse, DVec3::splat(0.5), 32.0);
    m.alpha = alpha;
    m.alpha_mode = AlphaMode::Blend;
    scene.materials.push(m);
    let material = scene.materials.len() - 1;
    scene.instances.push(Instance { mesh, material, transform });
    material
}

struct Frame {
    hdr: tilelight::HdrImage,
    info: tilelight::FrameInfo,
    renderer: Renderer,
}

fn render(scene: &Scene, settings: RenderSettings, w: u32, h: u32) -> Frame {
    render_with(scene, settings, w, h, true)
}

/// `redo`: a first frame whose lists overflow is rendered again with grown ones.
fn render_with(scene: &Scene, settings: RenderSettings, w: u32, h: u32, redo: bool) -> Frame {
    let ctx = gpu();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    renderer.redo_overflow = redo;
    renderer.load_scene(scene).unwrap();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let info = renderer.render(scene, &target.target()).unwrap();
    let hdr = renderer.read_hdr().unwrap();
    assert!(hdr.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "a pixel is not finite");
    Frame { hdr, info, renderer }
}

fn exact() -> RenderSettings {
    RenderSettings { cutoff: 0.0, ..Default::default() }
}

/// The surfaces a pixel's ray meets, by instance: equal at a pixel and all its
/// neighbours means no silhouette of any layer or of the opaque surface is near.
fn surfaces(tracer: &Tracer, x: u32, y: u32) -> Vec<usize> {
    tracer.hits(x, y).iter().map(|(_, h)| h.instance).collect()
}

#[derive(Debug, Default)]
struct Report {
    compared: usize,
    layered: usize,
    worst: f64,
}

/// Every `step`-th interior pixel against the layered ray tracer.
fn check(name: &str, scene: &Scene, frame: &Frame, step: u32) -> Report {
    let (w, h) = (frame.hdr.width, frame.hdr.height);
    let tracer = Tracer::new(scene, w, h);
    let mut rep = Report::default();
    for y in (1..h - 1).step_by(step as usize) {
        for x in (1..w - 1).step_by(step as usize) {
            let here = surfaces(&tracer, x, y);
            let n = [(-1i32, 0i32), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)];
            if !n.iter().all(|(dx, dy)| surfaces(&tracer, (x as i32 + dx) as u32, (y as i32 + dy) as u32) == here) {
                continue;
            }
            let (want, layers) = trace_layered(&tracer, scene, x, y, SpecularModel::BlinnPhong);
            let g = frame.hdr.pixels[(y * w + x) as usize];
            let got = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
            let err = ((got - want).abs() / (DVec3::ONE + want.abs())).max_element();
            assert!(
                err <= LAYER_TOL,
                "{name}: pixel ({x}, {y}) with {layers} layers: GPU {got:?} vs ray-traced {want:?} ({err:.2e})"
            );
            rep.compared += 1;
            rep.layered += (layers > 0) as usize;
            rep.worst = rep.worst.max(err);
        }
    }
    println!("{name}: {rep:?}");
    rep
}

#[test]
fn a_pane_over_the_lab_and_over_the_background_match_the_ray_tracer() {
    let mut scene = builtin::lab();
    // Over the lab (the spheres and cubes), and one at the top, over the background only.
    let t = pane(&scene, 4.0, (-0.4, -0.2), (1.6, 1.0));
    add_pane(&mut scene, "glass", DVec3::new(0.2, 0.5, 0.9), 0.4, t);
    let t = pane(&scene, 4.0, (1.0, 1.35), (0.9, 0.25));
    add_pane(&mut scene, "sky glass", DVec3::new(0.9, 0.6, 0.2), 0.7, t);
    scene.background = DVec3::new(0.05, 0.08, 0.12);
    let f = render(&scene, exact(), W, H);
    assert!(f.info.layers, "the frame drew layers");
    assert_eq!(f.info.lighting, LightingMode::Tiled);
    assert_eq!(f.info.culling, tilelight::Culling::Clusters, "layers run clusters under the depth mask setting");
    let rep = check("pane over the lab", &scene, &f, 2);
    assert!(rep.layered >= 150, "too few pane pixels compared: {rep:?}");
    // The sky pane's pixels: over the background alone.
    let tracer = Tracer::new(&scene, W, H);
    let sky = (0..W * H)
        .filter(|i| {
            let hits = tracer.hits(i % W, i / W);
            hits.len() == 1 && scene.materials[hits[0].1.material].name == "sky glass"
        })
        .count();
    assert!(sky >= 100, "{sky} pixels of the pane over the background");
    // Brute force shades the same layers from every light: the same image within rounding.
    let brute = render(&scene, RenderSettings { lighting: LightingMode::BruteForce, ..exact() }, W, H);
    assert!(brute.info.layers && brute.info.lighting == LightingMode::BruteForce);
    check("pane over the lab, brute force", &scene, &brute, 3);
    let totals = { f }.renderer.read_layer_totals().unwrap();
    assert!(totals.complete() && totals.max_per_pixel == 1, "{totals:?}");
}

#[test]
fn overlapping_panes_are_right_in_either_order_of_the_nodes() {
    let base = builtin::lab();
    let near = pane(&base, 3.0, (-0.2, 0.0), (1.0, 0.8));
    let far = pane(&base, 5.0, (0.2, -0.1), (1.6, 1.2));
    let mut a = base.clone();
    add_pane(&mut a, "near", DVec3::new(0.9, 0.2, 0.2), 0.5, near);
    add_pane(&mut a, "far", DVec3::new(0.2, 0.9, 0.3), 0.6, far);
    let mut b = base.clone();
    add_pane(&mut b, "far", DVec3::new(0.2, 0.9, 0.3), 0.6, far);
    add_pane(&mut b, "near", DVec3::new(0.9, 0.2, 0.2), 0.5, near);
    let fa = render(&a, exact(), W, H);
    let fb = render(&b, exact(), W, H);
    let ra = check("near drawn first", &a, &fa, 2);
    check("far drawn first", &b, &fb, 2);
    assert!(ra.layered >= 120, "{ra:?}");
    // Two layers deep where they overlap.
    let totals = { fa }.renderer.read_layer_totals().unwrap();
    assert_eq!(totals.max_per_pixel, 2, "{totals:?}");
}

#[test]
fn intersecting_panes_are_ordered_per_pixel() {
    let mut scene = builtin::lab();
    let base = pane(&scene, 4.0, (0.0, 0.0), (1.6, 1.0));
    // Two panes through the same centre, turned ±35° about the camera's up: each is
    // nearer on one side of their crossing line.
    let up = DMat4::from_axis_angle(scene.camera.up.normalize(), 0.6);
    let down = DMat4::from_axis_angle(scene.camera.up.normalize(), -0.6);
    let centre = base.w_axis.truncate();
    let turn = |r: DMat4| DMat4::from_translation(centre) * r * DMat4::from_translation(-centre) * base;
    add_pane(&mut scene, "left", DVec3::new(0.9, 0.3, 0.1), 0.5, turn(up));
    add_pane(&mut scene, "right", DVec3::new(0.1, 0.4, 0.9), 0.5, turn(down));
    let f = render(&scene, exact(), W, H);
    let rep = check("intersecting panes", &scene, &f, 1);
    assert!(rep.layered >= 500, "{rep:?}");
}

#[test]
fn a_light_between_pane_and_wall_lights_the_pane() {
    // A wall 6 units in front of the camera and a pane 2 units in front of it; a light
    // 0.5 behind the pane whose range (1.0) does not reach the wall: a tile list built
    // for the wall's depth has no reason to hold it.
    let mut scene = Scene {
        meshes: vec![builtin::plane()],
        materials: vec![Material::new("wall", DVec3::splat(0.6), DVec3::splat(0.2), 16.0)],
        instances: Vec::new(),
        lights: Vec::new(),
        images: Vec::new(),
        ambient: DVec3::splat(0.02),
        background: DVec3::ZERO,
        camera: builtin::lab().camera,
    };
    scene.camera.eye = DVec3::new(0.0, 0.0, 10.0);
    scene.camera.target = DVec3::ZERO;
    scene.camera.up = DVec3::Y;
    let wall = pane(&scene, 6.0, (0.0, 0.0), (20.0, 20.0));
    scene.instances.push(Instance { mesh: 0, material: 0, transform: wall });
    let t = pane(&scene, 2.0, (0.0, 0.0), (1.2, 1.2));
    add_pane(&mut scene, "pane", DVec3::new(0.3, 0.8, 0.4), 0.5, t);
    let mut light =
        Light::point("between", DVec3::new(0.0, 0.0, 7.5), DVec3::new(2.0, 1.5, 1.0), Attenuation::new(1.0, 0.0, 0.0));
    light.ambient = DVec3::splat(0.5);
    scene.lights.push(light.with_range(Some(1.0)));
    // A dim light on the wall, so that the frame is tiled either way.
    scene.lights.push(Light::point(
        "wall light",
        DVec3::new(0.0, 3.0, 4.5),
        DVec3::splat(0.5),
        Attenuation::new(1.0, 0.0, 0.0),
    ));
    for culling in [tilelight::Culling::DepthMask, tilelight::Culling::Tiles] {
        let f = render(&scene, RenderSettings { culling, ..Default::default() }, W, H);
        assert_eq!(f.info.culling, tilelight::Culling::Clusters);
        let rep = check(&format!("pane lit from behind ({culling:?})"), &scene, &f, 2);
        assert!(rep.layered >= 300, "{rep:?}");
    }
    // Without the light the pane is darker: the light did reach it.
    let centre = (H / 2 * W + W / 2) as usize;
    let lit = render(&scene, exact(), W, H).hdr.pixels[centre];
    let mut dark = scene.clone();
    dark.lights.remove(0);
    let unlit = render(&dark, exact(), W, H).hdr.pixels[centre];
    assert!(lit[1] > unlit[1] + 0.05, "lit {lit:?} vs unlit {unlit:?}");
}

/// A 2×1 texture: its left texel has alpha `left`, its right alpha `right`, both white.
fn textured_pane(scene: &mut Scene, mode: AlphaMode, left: u8, right: u8, transform: DMat4) {
    let mut mesh = builtin::plane();
    mesh.name = "textured plane".into();
    // The plane's corners in order: (−x, −z), (−x, +z), (+x, +z), (+x, −z); u along x.
    mesh.texcoords = vec![vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]];
    scene.meshes.push(mesh);
    scene.images.push(Image::new("alpha", 2, 1, vec![255, 255, 255, left, 255, 255, 255, right]));
    let mut m = Material::new("textured glass", DVec3::new(0.7, 0.4, 0.2), DVec3::splat(0.3), 16.0);
    m.alpha_mode = mode;
    let sampler = Sampler { mag: Filter::Nearest, min: Filter::Nearest, mipmap: None, ..Default::default() };
    m.base_color_texture = Some(TextureRef { sampler, ..TextureRef::new(scene.images.len() - 1) });
    scene.materials.push(m);
    scene.instances.push(Instance { mesh: scene.meshes.len() - 1, material: scene.materials.len() - 1, transform });
}

#[test]
fn alpha_zero_texels_change_nothing_and_alpha_one_is_an_opaque_surface() {
    let base = builtin::lab();
    let t = pane(&base, 4.0, (0.0, 0.0), (2.0, 1.2));
    // Left half alpha 0, right half alpha 1, as a layer; the same texture drawn opaque.
    let mut layer = base.clone();
    textured_pane(&mut layer, AlphaMode::Blend, 0, 255, t);
    let mut opaque = base.clone();
    textured_pane(&mut opaque, AlphaMode::Opaque, 0, 255, t);
    let fl = render(&layer, exact(), W, H);
    let fo = render(&opaque, exact(), W, H);
    let fb = render(&base, exact(), W, H);
    assert!(fl.info.layers && !fo.info.layers && !fb.info.layers);
    let tracer = Tracer::new(&layer, W, H);
    let pane_instance = layer.instances.len() - 1;
    let (mut left, mut right) = (0, 0);
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            let hits = tracer.hits(x, y);
            if hits.first().is_none_or(|(_, h)| h.instance != pane_instance) {
                continue;
            }
            // Which half: the pane's texture coordinate from the hit's world position.
            let local = t.inverse().transform_point3(hits[0].1.position);
            if local.x.abs() > 0.45 || local.x.abs() < 0.05 || local.z.abs() > 0.45 {
                continue;
            }
            if local.x < 0.0 {
                // Alpha 0: what lies behind, bit for bit.
                assert_eq!(fl.hdr.pixels[i], fb.hdr.pixels[i], "alpha 0 at ({x}, {y})");
                left += 1;
            } else {
                // Alpha 1: the opaque surface's sum, bit for bit (same position, normal, colour, light order).
                assert_eq!(fl.hdr.pixels[i], fo.hdr.pixels[i], "alpha 1 at ({x}, {y})");
                right += 1;
            }
        }
    }
    assert!(left >= 200 && right >= 200, "{left} alpha-0 and {right} alpha-1 pixels");
}

#[test]
fn layers_past_a_pixel_limit_and_the_buffer_are_counted_then_grown() {
    use tilelight::low_level::passes::layers::MAX_LAYERS;
    let mut scene = builtin::lab();
    // Ten full-screen panes: ten layers at every pixel, five times the buffer's first room.
    for k in 0..10 {
        let t = pane(&scene, 2.0 + 0.3 * k as f64, (0.0, 0.0), (8.0, 6.0));
        add_pane(&mut scene, &format!("pane {k}"), builtin::hue(k as f64 / 10.0), 0.2, t);
    }
    let (w, h) = (64, 36);
    let mut f = render(&scene, exact(), w, h);
    let first = f.renderer.read_layer_totals().unwrap();
    println!("first frame: {first:?}");
    assert_eq!(first.fragments, 10 * (w * h) as u64, "{first:?}");
    assert!(first.dropped_capacity() > 0, "the first frame's buffer should be too small: {first:?}");
    assert_eq!(f.renderer.stats().layer_overflows, 1);
    // The next frame has room: every pixel keeps its nearest MAX_LAYERS and counts the rest.
    let ctx = gpu();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    f.renderer.render(&scene, &target.target()).unwrap();
    let second = f.renderer.read_layer_totals().unwrap();
    println!("second frame: {second:?}");
    assert_eq!(second.dropped_capacity(), 0, "{second:?}");
    assert_eq!(second.max_per_pixel, 10);
    assert_eq!(second.dropped_deep, (10 - MAX_LAYERS as u64) * (w * h) as u64);
    // What the kept layers make: the nearest eight composited over the rest of the scene,
    // as the ray tracer gives it with the two farthest panes taken out.
    let hdr = f.renderer.read_hdr().unwrap();
    let mut nearest = scene.clone();
    nearest.instances.retain(|i| !["pane 8", "pane 9"].contains(&nearest_name(&scene, i)));
    let frame = Frame { hdr, info: f.info, renderer: f.renderer };
    let rep = check("nearest eight of ten", &nearest, &frame, 3);
    assert!(rep.layered >= 100, "{rep:?}");
}

fn nearest_name<'a>(scene: &'a Scene, i: &Instance) -> &'a str {
    &scene.materials[i.material].name
}

/// A batch whose lists overflowed lights the layers from every light of the batch;
/// a frame in batches adds each batch's lights: both as brute force within rounding.
#[test]
fn overflowing_lists_and_batches_of_lights_light_the_layers() {
    let mut scene = builtin::stress(builtin::StressParams { lights: 2000, seed: 2, ..Default::default() });
    let t = pane(&scene, 8.0, (0.0, 0.0), (6.0, 3.0));
    add_pane(&mut scene, "glass", DVec3::new(0.4, 0.6, 0.9), 0.5, t);
    let (w, h) = (128, 72);
    let exact = || RenderSettings { tile_size: 8, ..exact() };
    let brute = render(&scene, RenderSettings { lighting: LightingMode::BruteForce, ..exact() }, w, h);
    let close = |name: &str, f: &Frame| {
        let worst = f
            .hdr
            .pixels
            .iter()
            .zip(&brute.hdr.pixels)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs() / (1.0 + b[c].abs())).fold(0.0, f32::max))
            .fold(0.0, f32::max);
        println!("{name}: {} batches, max relative difference from brute force {worst:.2e}", f.info.batches);
        assert!(worst <= 1e-5, "{name}: {worst:.2e}");
    };
    // With ε = 0 every cluster lists all 2,000 lights: the first frame's lists overflow.
    let mut first = render_with(&scene, exact(), w, h, false);
    assert_eq!(first.renderer.stats().list_overflows, 0);
    close("overflowing lists", &first);
    let _ = first.renderer.read_list_totals();
    assert_eq!(first.renderer.stats().list_overflows, 1, "the first frame's lists should overflow");
    // With the default ε the lists are short; a 96 KiB list limit splits them into batches,
    // whose sums must be those of one batch.
    let settings = RenderSettings { tile_size: 16, ..Default::default() };
    let one = render(&scene, settings, w, h);
    let split = render(&scene, RenderSettings { max_list_bytes: Some(96 * 1024), ..settings }, w, h);
    assert!(one.info.batches == 1 && split.info.batches > 1, "{} and {} batches", one.info.batches, split.info.batches);
    let worst = one
        .hdr
        .pixels
        .iter()
        .zip(&split.hdr.pixels)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs() / (1.0 + a[c].abs())).fold(0.0, f32::max))
        .fold(0.0, f32::max);
    println!("batches: {} vs 1, max relative difference {worst:.2e}", split.info.batches);
    assert!(worst <= 1e-6, "{worst:.2e}");
}

/// No BLEND material drawn, no layer pass: a frame without layers compiles none of its
/// pipelines and renders the bits it rendered before the renderer ever drew layers.
#[test]
fn frames_without_blend_pay_nothing_for_layers() {
    let ctx = gpu();
    let lab = builtin::lab();
    let mut with_pane = lab.clone();
    let t = pane(&lab, 4.0, (0.0, 0.0), (1.0, 0.8));
    add_pane(&mut with_pane, "glass", DVec3::new(0.3, 0.5, 0.9), 0.5, t);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&with_pane).unwrap();
    let target = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let info = r.render(&lab, &target.target()).unwrap();
    assert!(!info.layers && info.culling == tilelight::Culling::DepthMask);
    let (before, made) = (r.read_hdr().unwrap(), r.stats().pipelines_created);
    assert!(r.read_layer_totals().is_err(), "a frame without layers has no layer counters");
    let info = r.render(&with_pane, &target.target()).unwrap();
    assert!(info.layers && info.culling == tilelight::Culling::Clusters);
    let with_layers = r.stats().pipelines_created;
    // The raster, lighting, composite and dispatch-size pipelines (and the cluster binning's).
    assert!(with_layers >= made + 4, "{made} → {with_layers} pipelines");
    let info = r.render(&lab, &target.target()).unwrap();
    assert!(!info.layers);
    assert_eq!(r.stats().pipelines_created, with_layers, "nothing new for a frame without layers");
    let after = r.read_hdr().unwrap();
    assert!(before.pixels == after.pixels, "the lab's frame changed after a frame with layers");
}
