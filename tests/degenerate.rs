//! DESIGN.md's degenerate values, each finite and matching the f64 model:
//! d = 0, L = −V, 0⁰, inner = outer, c0 = c1 = c2 = 0 — first on exact inputs
//! through the WGSL functions themselves (shaders/probe.wgsl), then in whole
//! frames of the lab scene.

mod common;

use common::{assert_matches, gpu, render};
use glam::DVec3;
use tilelight::builtin;
use tilelight::low_level::frame::{ViewLight, ViewLightKind};
use tilelight::low_level::probe::{self, ProbeCase};
use tilelight::low_level::reference::{shade_light, view_vector, SurfaceMaterial};
use tilelight::scene::*;
use tilelight::{RenderSettings, SpecularModel};

fn light(kind: ViewLightKind, position: DVec3, to_light: DVec3) -> ViewLight {
    ViewLight {
        kind,
        source: 0,
        position,
        to_light: to_light.normalize_or_zero(),
        ambient: DVec3::new(0.05, 0.04, 0.03),
        diffuse: DVec3::new(0.9, 0.8, 0.7),
        specular: DVec3::new(0.6, 0.7, 0.8),
        attenuation: Attenuation::new(1.0, 0.2, 0.1),
        range: None,
        cos_inner: 0.0,
        cos_outer: 0.0,
    }
}

fn material(shininess: f64) -> SurfaceMaterial {
    SurfaceMaterial {
        ka: DVec3::new(0.3, 0.2, 0.1),
        kd: DVec3::new(0.5, 0.6, 0.7),
        ks: DVec3::new(0.8, 0.9, 1.0),
        shininess,
    }
}

fn case(p: DVec3, n: DVec3, light: ViewLight, shininess: f64) -> ProbeCase {
    ProbeCase { p, n, ortho: false, light, material: material(shininess) }
}

/// Runs the cases on the GPU and in f64 on the same (f32-rounded) inputs;
/// returns both, after checking they agree to 1e-5 relative and are finite.
fn probe_all(name: &str, cases: &[ProbeCase], model: SpecularModel) -> Vec<([f32; 3], DVec3)> {
    let ctx = gpu();
    let gpu_out = probe::run(&ctx.device, &ctx.queue, cases, model).expect("probe");
    let mut out = Vec::new();
    for (i, (c, g)) in cases.iter().zip(gpu_out).enumerate() {
        let c = c.rounded();
        let v = view_vector(c.p, c.ortho);
        let (r, _) = shade_light(&c.light, c.p, c.n, v, &c.material, model);
        let gv = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        assert!(gv.is_finite(), "{name} case {i}: GPU gave {g:?}");
        let err = (gv - r).abs().max_element();
        println!("{name} case {i}: gpu {g:?} ref {r:?} err {err:.2e}");
        assert!(err <= 1e-5 * (1.0 + r.abs().max_element()), "{name} case {i}: gpu {g:?} vs ref {r:?}");
        out.push((g, r));
    }
    out
}

#[test]
fn light_on_the_surface() {
    // d = 0 exactly: L = N, so N·L = 1, and f(0) = min(1, 1/c0).
    let p = DVec3::new(0.25, -0.5, -3.0);
    let n = DVec3::new(0.0, 1.0, 0.0);
    let mut spot = light(ViewLightKind::Spot, p, DVec3::new(0.0, 1.0, 0.0));
    spot.cos_inner = 0.9;
    spot.cos_outer = 0.8;
    let cases = [case(p, n, light(ViewLightKind::Point, p, DVec3::ZERO), 32.0), case(p, n, spot, 32.0)];
    let out = probe_all("d = 0", &cases, SpecularModel::BlinnPhong);
    let m = material(32.0);
    let l = &cases[0].light;
    // Diffuse with N·L = 1 at least (plus ambient and specular, all ≥ 0).
    let floor = l.diffuse * m.kd + l.ambient * m.ka;
    for k in 0..3 {
        assert!(out[0].0[k] as f64 >= floor[k] - 1e-6, "d = 0 must light the point fully");
    }
}

#[test]
fn light_opposite_the_view() {
    // L = −V exactly: H is undefined, and H = N is used. With N·L > 0 that gives (N·N)^n = 1.
    let p = DVec3::new(0.0, 0.0, -2.0); // V = +Z
    let n = DVec3::new(0.6, 0.0, -0.8); // N·L = 0.8 > 0 for L = −Z
    let dir = light(ViewLightKind::Directional, DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0));
    let point = light(ViewLightKind::Point, DVec3::new(0.0, 0.0, -4.0), DVec3::ZERO);
    let cases = [case(p, n, dir.clone(), 16.0), case(p, n, point, 16.0)];
    let out = probe_all("L = -V", &cases, SpecularModel::BlinnPhong);
    let m = material(16.0);
    let expect = dir.ambient * m.ka + dir.diffuse * m.kd * 0.8 + dir.specular * m.ks;
    for k in 0..3 {
        assert!((out[0].0[k] as f64 - expect[k]).abs() < 1e-5, "H = N rule: {:?} vs {expect:?}", out[0].0);
    }
    // Front-lit normal: L = −V gates the highlight (N·L ≤ 0).
    let front = case(p, DVec3::Z, dir, 16.0);
    let out = probe_all("L = -V back-lit", &[front], SpecularModel::BlinnPhong);
    let amb = cases[0].light.ambient * m.ka;
    for k in 0..3 {
        assert!((out[0].0[k] as f64 - amb[k]).abs() < 1e-6, "only the ambient term remains");
    }
}

#[test]
fn shininess_zero_is_one() {
    // 0⁰ = 1: with n = 0 the specular factor is 1 wherever N·L > 0, including N·H = 0 cases.
    let p = DVec3::new(1.0, 0.5, -3.0);
    let n = DVec3::new(0.0, 1.0, 0.0);
    let dir = light(ViewLightKind::Directional, DVec3::ZERO, DVec3::new(0.3, 1.0, 0.2));
    let point = light(ViewLightKind::Point, DVec3::new(1.0, 2.0, -3.0), DVec3::ZERO);
    for model in [SpecularModel::BlinnPhong, SpecularModel::Phong] {
        let cases = [case(p, n, dir.clone(), 0.0), case(p, n, point.clone(), 0.0)];
        let out = probe_all("0^0", &cases, model);
        let m = material(0.0);
        let l = &cases[0].light;
        let nl = n.dot(l.to_light);
        let expect = l.ambient * m.ka + l.diffuse * m.kd * nl + l.specular * m.ks;
        for k in 0..3 {
            assert!((out[0].0[k] as f64 - expect[k]).abs() < 1e-5);
        }
    }
}

#[test]
fn hard_cone_edge_is_a_step() {
    // inner = outer: s is 1 inside the cone, 0 outside, never 0/0.
    let n = DVec3::new(0.0, 1.0, 0.0);
    let mut spot = light(ViewLightKind::Spot, DVec3::new(0.0, 2.0, -3.0), DVec3::new(0.0, 1.0, 0.0));
    let c = 20f64.to_radians().cos();
    spot.cos_inner = c;
    spot.cos_outer = c;
    let inside = DVec3::new(0.1, 0.0, -3.0);
    let outside = DVec3::new(1.5, 0.0, -3.0);
    let cases = [case(inside, n, spot.clone(), 8.0), case(outside, n, spot.clone(), 8.0)];
    let out = probe_all("inner = outer", &cases, SpecularModel::BlinnPhong);
    assert!(out[0].0[0] > out[1].0[0] * 10.0, "inside must be lit");
    // Outside only the ambient term, attenuated, remains (a spot's ambient is not limited by its cone).
    let d = (spot.position - outside).length();
    let f = 1.0 / (1.0 + 0.2 * d + 0.1 * d * d);
    let amb = spot.ambient * material(8.0).ka * f;
    for k in 0..3 {
        assert!((out[1].0[k] as f64 - amb[k]).abs() < 1e-6);
    }
    // Outer cone at 90° and near 0°.
    let mut wide = spot.clone();
    wide.cos_inner = 45f64.to_radians().cos();
    wide.cos_outer = std::f64::consts::FRAC_PI_2.cos();
    let mut narrow = spot;
    narrow.cos_inner = 1.0;
    narrow.cos_outer = 1e-4f64.cos();
    probe_all(
        "cone 90°",
        &[case(outside, n, wide.clone(), 8.0), case(inside, n, wide, 8.0)],
        SpecularModel::BlinnPhong,
    );
    probe_all(
        "cone ~0°",
        &[case(DVec3::new(0.0, 0.0, -3.0), n, narrow.clone(), 8.0), case(inside, n, narrow, 8.0)],
        SpecularModel::BlinnPhong,
    );
}

#[test]
fn zero_attenuation_is_one() {
    // c0 = c1 = c2 = 0: f = 1 at every distance (infinite range), including d = 0.
    let n = DVec3::new(0.0, 0.0, 1.0);
    let mut l = light(ViewLightKind::Point, DVec3::new(0.0, 0.0, -1.0), DVec3::ZERO);
    l.attenuation = Attenuation::new(0.0, 0.0, 0.0);
    let m = material(4.0);
    let cases: Vec<ProbeCase> = [-1.0, -1.5, -100.0, -1e5]
        .iter()
        .map(|&z| case(DVec3::new(0.0, 0.0, z - 1.0), n, l.clone(), 4.0))
        .chain(std::iter::once(case(DVec3::new(0.0, 0.0, -1.0), n, l.clone(), 4.0)))
        .collect();
    let out = probe_all("c = 0", &cases, SpecularModel::BlinnPhong);
    // Straight on: N·L = 1, H = N, spec = 1, f = 1: the full unattenuated term.
    let full = l.ambient * m.ka + l.diffuse * m.kd + l.specular * m.ks;
    for (g, _) in &out[..4] {
        for k in 0..3 {
            assert!((g[k] as f64 - full[k]).abs() < 1e-5, "f must be 1 at every distance: {g:?} vs {full:?}");
        }
    }
}

#[test]
fn degenerate_frames_are_finite_and_match() {
    let settings = RenderSettings::default();
    let (w, h) = (96, 54);
    // A point light lying on the floor, and one behind the camera.
    let mut scene = builtin::lab();
    scene.lights.push(Light::point(
        "on floor",
        DVec3::new(0.5, 0.0, 4.0),
        DVec3::splat(2.0),
        Attenuation::new(1.0, 0.5, 0.5),
    ));
    scene.lights.push(Light::point(
        "behind",
        DVec3::new(0.0, 7.0, 14.0),
        DVec3::splat(1.0),
        Attenuation::new(1.0, 0.1, 0.01),
    ));
    assert_matches(
        "light on the floor / behind the camera",
        &render(&scene, settings, w, h),
        w as usize * h as usize / 2,
    );
    // No attenuation anywhere.
    let mut scene = builtin::lab();
    for l in &mut scene.lights {
        if let LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } = &mut l.kind {
            *attenuation = Attenuation::new(0.0, 0.0, 0.0);
        }
    }
    assert_matches("c = 0", &render(&scene, settings, w, h), w as usize * h as usize / 2);
    // Shininess 0 and very large.
    for n in [0.0, 1e4, 1e6] {
        let mut scene = builtin::lab();
        for m in &mut scene.materials {
            m.shininess = n;
        }
        assert_matches(&format!("shininess {n}"), &render(&scene, settings, w, h), w as usize * h as usize / 2);
    }
    // Hard cone edge, 90° cone.
    for (inner, outer) in [(0.3, 0.3), (0.2, std::f64::consts::FRAC_PI_2), (0.0, 1e-3)] {
        let mut scene = builtin::lab();
        for l in &mut scene.lights {
            if let LightKind::Spot { inner: i, outer: o, .. } = &mut l.kind {
                *i = inner;
                *o = outer;
            }
        }
        assert_matches(&format!("cone {inner}/{outer}"), &render(&scene, settings, w, h), w as usize * h as usize / 2);
    }
}
