//! GPU lighting against the f64 CPU reference, which shades the G-buffer the
//! GPU wrote. Bound: `tilelight::low_level::reference::error_bound`.

mod common;

use common::{assert_matches, render};
use glam::DVec3;
use tilelight::builtin::{self, Rng, StressParams};
use tilelight::scene::*;
use tilelight::{RenderSettings, SpecularModel};

#[test]
fn lab_matches_reference() {
    let r = render(&builtin::lab(), RenderSettings::default(), 320, 180);
    assert_matches("lab", &r, 320 * 180 / 2);
}

#[test]
fn lab_phong_matches_reference() {
    let settings = RenderSettings { specular: SpecularModel::Phong, ..Default::default() };
    let r = render(&builtin::lab(), settings, 160, 90);
    assert_matches("lab (Phong)", &r, 160 * 90 / 2);
}

#[test]
fn stress_matches_reference() {
    let scene = builtin::stress(StressParams { lights: 300, seed: 7, ..Default::default() });
    let r = render(&scene, RenderSettings::default(), 160, 90);
    assert_matches("stress 300", &r, 160 * 90 / 2);
}

/// Random lights and materials over the lab geometry, several seeds.
fn random_scene(seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let mut scene = builtin::lab();
    for m in &mut scene.materials {
        m.diffuse = DVec3::new(rng.f64(), rng.f64(), rng.f64());
        m.specular = DVec3::new(rng.f64(), rng.f64(), rng.f64());
        m.ambient = if rng.f64() < 0.5 { None } else { Some(DVec3::splat(rng.f64())) };
        m.shininess = [0.0, 1.0, 8.0, 64.0, 500.0][(rng.next_u64() % 5) as usize];
    }
    let mut rand3 = |lo: f64, hi: f64| DVec3::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi));
    let mut lights = Vec::new();
    for i in 0..40 {
        let pos = rand3(-6.0, 6.0).abs() * DVec3::new(1.0, 0.5, 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 };
        let colour = rand3(0.0, 2.0);
        let att = Attenuation::new(rand3(0.0, 1.0).x, rand3(0.0, 1.0).y, rand3(0.0, 1.0).z);
        let mut l = match i % 3 {
            0 => Light::point(&format!("p{i}"), pos, colour, att),
            1 => {
                let inner = rand3(0.0, 1.2).x;
                let outer = inner + rand3(0.0, 0.3).y;
                Light::spot(
                    &format!("s{i}"),
                    pos + DVec3::Y * 3.0,
                    rand3(-1.0, 1.0) - DVec3::Y,
                    colour,
                    att,
                    inner,
                    outer,
                )
            }
            _ => Light::directional(
                &format!("d{i}"),
                rand3(-1.0, 1.0) - DVec3::Y * 0.5,
                colour * 0.05,
                colour * 0.2,
                colour * 0.2,
            ),
        };
        l.ambient = rand3(0.0, 0.05);
        l.on = i % 7 != 3;
        if i % 5 == 0 {
            l = l.with_range(Some(rand3(1.0, 8.0).x));
        }
        lights.push(l);
    }
    scene.lights = lights;
    scene.ambient = rand3(0.0, 0.1);
    scene
}

#[test]
fn random_scenes_match_reference() {
    for seed in [1, 2, 3] {
        let r = render(&random_scene(seed), RenderSettings::default(), 96, 64);
        assert_matches(&format!("random seed {seed}"), &r, 96 * 64 / 2);
    }
}

#[test]
fn orthographic_camera_matches_reference() {
    let mut scene = builtin::lab();
    scene.camera.projection = Projection::Orthographic { height: 10.0, near: 0.1, far: 100.0 };
    let r = render(&scene, RenderSettings::default(), 128, 72);
    assert_matches("lab orthographic", &r, 128 * 72 / 2);
}

/// The comparison can fail: the GPU's Blinn-Phong frame against a Phong
/// reference must exceed the bound.
#[test]
fn comparison_detects_a_wrong_model() {
    use tilelight::low_level::reference::{compare, shade_gbuffer};
    let ctx = common::gpu();
    let scene = builtin::lab();
    let mut r = tilelight::Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = tilelight::headless::Offscreen::new(&ctx.device, 96, 54, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    let gb = r.read_gbuffer().unwrap();
    let hdr = r.read_hdr().unwrap();
    let wrong = shade_gbuffer(&scene, r.last_view_lights(), SpecularModel::Phong, &gb, 0.0);
    let s = compare(&wrong, &hdr, scene.background);
    println!("Blinn-Phong GPU vs Phong reference: max error/bound {:.1}", s.max_bound_ratio);
    assert!(s.max_bound_ratio > 10.0, "a wrong specular model went unnoticed");
}
