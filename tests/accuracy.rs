//! Every accuracy switch against its own model's f64 reference, within the
//! stated bound; the references can fail (a wrong model exceeds the bound);
//! the specialized pipelines of each switch equal the general ones.

mod common;

use common::gpu;
use glam::DVec3;
use tilelight::builtin;
use tilelight::headless::Offscreen;
use tilelight::low_level::accuracy::gouraud::shade_gouraud;
use tilelight::low_level::accuracy::run::{self, Options};
use tilelight::low_level::reference::{compare, Model};
use tilelight::settings::{Arithmetic, GBufferPrecision, Shading, Viewer};
use tilelight::{RenderSettings, Renderer, SpecularModel};

fn options(label: &str) -> Options {
    Options { width: 96, height: 54, frames: 1, gouraud_segments: vec![12, 48], diff_dir: None, label: label.into() }
}

fn check_rows(label: &str, scene: &tilelight::Scene, must_differ: &[&str]) {
    let opts = options(label);
    let rows = run::run(gpu(), scene, &run::switches(&opts.gouraud_segments), &opts).unwrap();
    let f16 = gpu().device.features().contains(wgpu::Features::SHADER_F16);
    for r in &rows {
        println!(
            "{label} {}: vs exact max {:.2e} RMSE {:.2e}; own max {:.2e}, error/bound {:.3}",
            r.switch.name, r.exact.max_abs, r.exact.rmse, r.own.max_abs, r.own.max_bound_ratio
        );
        if r.switch.settings.arithmetic == Arithmetic::F16 && !f16 {
            assert!(r.unavailable.is_some(), "{}: must say it cannot run", r.switch.name);
            continue;
        }
        assert!(r.unavailable.is_none(), "{}: {:?}", r.switch.name, r.unavailable);
        assert_eq!(r.own.non_finite, 0, "{label} {}: non-finite pixels", r.switch.name);
        assert!(
            r.own.max_bound_ratio <= 1.0,
            "{label} {}: error {:.3e} is {:.3} × its own model's bound",
            r.switch.name,
            r.own.max_abs,
            r.own.max_bound_ratio
        );
    }
    // The exact row is the exact model: within f32 rounding of it; every approximation moves away.
    assert!(rows[0].exact.max_abs < 1e-4);
    for name in must_differ {
        let r = rows.iter().find(|r| r.switch.name == *name).unwrap();
        assert!(r.exact.max_abs > 1e-3, "{name} should differ from the exact model");
    }
}

#[test]
fn every_switch_within_its_own_models_bound_on_the_lab() {
    check_rows("lab", &builtin::lab(), &["blinn-phong", "infinite-viewer", "gouraud-12", "f16"]);
}

#[test]
fn every_switch_within_its_own_models_bound_on_random_materials() {
    // Shininess from 0 to 10⁴ and an orthographic camera on top of the lab's geometry.
    let mut scene = builtin::lab();
    for (i, m) in scene.materials.iter_mut().enumerate() {
        m.shininess = [0.0, 1.0, 10.0, 100.0, 1000.0, 10000.0][i % 6];
    }
    scene.camera.projection = tilelight::Projection::Orthographic { height: 10.0, near: 0.1, far: 100.0 };
    // Orthographic: V is +Z already, so the infinite viewer changes nothing.
    check_rows("lab ortho", &scene, &["blinn-phong", "gouraud-12"]);
}

/// The stress scene's sub-pixel and grazing triangles: the Gouraud reference
/// once matched P to the wrong triangle there and broke its bound 200-fold.
#[test]
fn gouraud_on_the_stress_scene_within_its_bound() {
    let scene = builtin::stress(builtin::StressParams { lights: 64, ..Default::default() });
    let opts = Options { width: 160, height: 90, ..options("stress") };
    let rows: Vec<_> =
        run::switches(&opts.gouraud_segments).into_iter().filter(|s| s.name.starts_with("gouraud")).collect();
    for r in run::run(gpu(), &scene, &rows, &opts).unwrap() {
        println!("stress {}: own max {:.2e}, error/bound {:.3}", r.switch.name, r.own.max_abs, r.own.max_bound_ratio);
        assert_eq!(r.own.non_finite, 0);
        assert!(r.own.max_bound_ratio <= 1.0, "stress {}: {:.3} × its bound", r.switch.name, r.own.max_bound_ratio);
    }
}

/// The f16, Gouraud and compact references can fail: an f16 frame exceeds the
/// f32 model's bound, a Gouraud frame lit with Phong exceeds a Blinn-Phong
/// Gouraud reference's, a compact frame exceeds the full G-buffer's.
#[test]
fn own_references_detect_a_wrong_model() {
    let ctx = gpu();
    let scene = builtin::lab();
    let t = Offscreen::new(&ctx.device, 96, 54, wgpu::TextureFormat::Rgba8UnormSrgb);
    let frame = |settings: RenderSettings| {
        let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        r.load_scene(&scene).unwrap();
        r.render(&scene, &t.target()).unwrap();
        (r.read_hdr().unwrap(), r.read_gbuffer().unwrap(), r.last_view_lights().clone())
    };
    let exact = run::exact_settings();
    let (hdr, gb, lights) = frame(RenderSettings { shading: Shading::Gouraud, ..exact });
    let wrong = shade_gouraud(&scene, &lights, &Model::of(SpecularModel::BlinnPhong), &gb);
    let s = compare(&wrong, &hdr, scene.background);
    println!("Gouraud Phong GPU vs Gouraud Blinn-Phong reference: max error/bound {:.1}", s.max_bound_ratio);
    assert!(s.max_bound_ratio > 10.0);
    let wrong_viewer = shade_gouraud(&scene, &lights, &Model { viewer: Viewer::Infinite, ..Model::EXACT }, &gb);
    assert!(compare(&wrong_viewer, &hdr, scene.background).max_bound_ratio > 10.0);
    // A compact frame is not the full G-buffer's model: its quantized normals
    // exceed the bound of the f32 positions and normals they came from.
    let (full_hdr, full_gb, lights) = frame(exact);
    let (hdr, _, _) = frame(RenderSettings { gbuffer: GBufferPrecision::Compact, ..exact });
    let full_model = tilelight::low_level::reference::shade_gbuffer_with(&scene, &lights, &Model::EXACT, &full_gb, 0.0);
    assert!(compare(&full_model, &full_hdr, scene.background).max_bound_ratio <= 1.0);
    let s = compare(&full_model, &hdr, scene.background);
    println!("compact GPU vs the full G-buffer's bound: max error/bound {:.1}", s.max_bound_ratio);
    assert!(s.max_bound_ratio > 2.0, "the compact frame should not fit the full G-buffer's bound");
    if ctx.device.features().contains(wgpu::Features::SHADER_F16) {
        let (hdr, gb, lights) = frame(RenderSettings { arithmetic: Arithmetic::F16, ..exact });
        let f32_model = tilelight::low_level::reference::shade_gbuffer_with(&scene, &lights, &Model::EXACT, &gb, 0.0);
        let s = compare(&f32_model, &hdr, scene.background);
        println!("f16 GPU vs the f32 bound: max error/bound {:.1}", s.max_bound_ratio);
        assert!(s.max_bound_ratio > 10.0, "the f16 frame should not fit f32's bound");
    }
}

/// Each switch that is a key field: the specialized pipelines equal the
/// general one (every light kind and term compiled in) on scenes that leave
/// kinds out, brute force and tiled.
#[test]
fn switch_variants_equal_the_general_pipeline() {
    let ctx = gpu();
    let full = builtin::lab();
    let mut points = full.clone();
    points.lights.retain(|l| l.kind_name() == "point");
    let mut matte = full.clone();
    for m in &mut matte.materials {
        m.specular = DVec3::ZERO;
    }
    let f16 = ctx.device.features().contains(wgpu::Features::SHADER_F16);
    let mut modes = vec![
        ("infinite viewer", RenderSettings { viewer: Viewer::Infinite, ..Default::default() }),
        ("blinn-phong 4n", RenderSettings { specular: SpecularModel::BlinnPhongMatched, ..Default::default() }),
        ("gouraud", RenderSettings { shading: Shading::Gouraud, ..Default::default() }),
        ("compact G-buffer", RenderSettings { gbuffer: GBufferPrecision::Compact, ..Default::default() }),
    ];
    if f16 {
        modes.push(("f16", RenderSettings { arithmetic: Arithmetic::F16, ..Default::default() }));
    }
    for (mode, base) in &modes {
        for (name, scene) in [("points", &points), ("matte", &matte), ("all", &full)] {
            let mut hdrs = Vec::new();
            for general in [false, true] {
                let mut r =
                    Renderer::new(&ctx.device, &ctx.queue, RenderSettings { general_pipeline: general, ..*base })
                        .unwrap();
                r.load_scene(scene).unwrap();
                let t = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
                r.render(scene, &t.target()).unwrap();
                hdrs.push(r.read_hdr().unwrap().pixels);
            }
            let worst = hdrs[0]
                .iter()
                .zip(&hdrs[1])
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs() as f64 / (b[c].abs() as f64).max(1e-30)))
                .fold(0.0f64, f64::max);
            println!("{mode}, {name}: specialized vs general max relative {worst:.2e}");
            assert!(worst <= 1e-5, "{mode}, {name}: specialized differs from general by {worst:.2e} relative");
        }
    }
}
