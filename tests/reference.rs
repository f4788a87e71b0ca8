//! The f64 reference against hand-computed values (no GPU): the formulas of
//! DESIGN.md, the degenerate rules, and the tonemap mirror.

use glam::DVec3;
use tilelight::low_level::frame::{ViewLight, ViewLightKind, ViewLights};
use tilelight::low_level::reference::*;
use tilelight::scene::Attenuation;
use tilelight::{SpecularModel, Tonemap};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn attenuation_formula() {
    assert!(close(attenuation(1.0, 0.5, 0.25, 2.0), 1.0 / (1.0 + 1.0 + 1.0)));
    // min(1, ·): a denominator below 1 does not amplify.
    assert_eq!(attenuation(0.2, 0.0, 0.0, 5.0), 1.0);
    assert_eq!(attenuation(0.0, 0.0, 0.0, 1e9), 1.0);
}

#[test]
fn range_window_is_smooth_and_zero_beyond() {
    assert_eq!(range_window(0.0, 1e9), 1.0);
    assert_eq!(range_window(0.5, 2.0), 0.0);
    assert_eq!(range_window(0.5, 3.0), 0.0);
    assert!(close(range_window(0.5, 1.0), (1.0f64 - 0.0625).powi(2)));
}

#[test]
fn spot_factor_rules() {
    assert_eq!(spot_factor(0.95, 0.9, 0.8), 1.0);
    assert!(close(spot_factor(0.85, 0.9, 0.8), 0.5));
    assert_eq!(spot_factor(0.7, 0.9, 0.8), 0.0);
    // inner = outer: a step.
    assert_eq!(spot_factor(0.8, 0.8, 0.8), 1.0);
    assert_eq!(spot_factor(0.79, 0.8, 0.8), 0.0);
}

#[test]
fn specular_rules() {
    let n = DVec3::Z;
    let l = DVec3::new(0.6, 0.0, 0.8);
    let v = DVec3::new(-0.6, 0.0, 0.8);
    // Mirror configuration: H = N and R = V, so both models give 1.
    assert!(close(specular_factor(n, l, v, n.dot(l), 50.0, SpecularModel::BlinnPhong), 1.0));
    assert!(close(specular_factor(n, l, v, n.dot(l), 50.0, SpecularModel::Phong), 1.0));
    // 0⁰ = 1, and gated where N·L ≤ 0.
    assert_eq!(spec_power(0.0, 0.0), 1.0);
    assert_eq!(specular_factor(n, -l, v, n.dot(-l), 0.0, SpecularModel::BlinnPhong), 0.0);
    // L = −V: H = N.
    let l2 = DVec3::new(0.0, 0.6, 0.8);
    assert!(close(specular_factor(n, l2, -l2, n.dot(l2), 7.0, SpecularModel::BlinnPhong), 1.0));
    // A known Blinn-Phong value: L = V = (0.6, 0, 0.8) → H = L, N·H = 0.8.
    assert!(close(specular_factor(n, l, l, 0.8, 2.0, SpecularModel::BlinnPhong), 0.64));
}

#[test]
fn point_light_by_hand() {
    let light = ViewLight {
        kind: ViewLightKind::Point,
        source: 0,
        position: DVec3::new(0.0, 2.0, -5.0),
        to_light: DVec3::ZERO,
        ambient: DVec3::splat(0.1),
        diffuse: DVec3::new(1.0, 0.5, 0.25),
        specular: DVec3::ZERO,
        attenuation: Attenuation::new(1.0, 0.5, 0.0),
        range: None,
        cos_inner: 0.0,
        cos_outer: 0.0,
    };
    let m = SurfaceMaterial { ka: DVec3::splat(0.5), kd: DVec3::splat(0.8), ks: DVec3::ZERO, shininess: 1.0 };
    let p = DVec3::new(0.0, 0.0, -5.0);
    let lights = ViewLights { directional: vec![], local: vec![light] };
    let s = shade(DVec3::splat(0.2), &lights, p, DVec3::Y, false, &m, SpecularModel::BlinnPhong);
    // d = 2, f = 1/(1 + 1) = 0.5, N·L = 1.
    let want = DVec3::splat(0.2 * 0.5) + (DVec3::splat(0.1 * 0.5) + DVec3::new(1.0, 0.5, 0.25) * 0.8) * 0.5;
    assert!((s.color - want).abs().max_element() < 1e-12, "{:?} vs {want:?}", s.color);
    assert!(s.bound > 0.0 && s.bound < 1e-4);
}

#[test]
fn tonemap_mirror() {
    assert_eq!(Tonemap::Clamp.apply(2.0), 1.0);
    assert!(close(Tonemap::Reinhard.apply(1.0), 0.5));
    assert_eq!(Tonemap::Aces.apply(0.0), 0.0);
    assert!(Tonemap::Aces.apply(100.0) <= 1.0);
    assert_eq!(tilelight::tonemap::to_srgb8(1e9, 0.0, Tonemap::Clamp), 255);
    assert_eq!(tilelight::tonemap::to_srgb8(0.0, 0.0, Tonemap::Aces), 0);
    // sRGB of linear 0.5 is 0.7354 → 188.
    assert_eq!(tilelight::tonemap::to_srgb8(0.5, 0.0, Tonemap::Clamp), 188);
}
