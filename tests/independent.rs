//! The independent reference (src/raytrace.rs) against the GPU: selected
//! pixels of the lab and of random scenes, computed from world-space inputs
//! only (a ray through the pixel centre, the scene's triangles and lights in
//! world space, the model written again from DESIGN.md), compared with the
//! GPU's HDR frame; and the G-buffer's view-space positions and normals
//! compared with the ray hits.
//!
//! Pixels on silhouettes and creases are skipped: where a neighbour's ray
//! meets another instance, nothing, or a normal more than 0.05 away, the
//! rasterizer's coverage may pick the other surface at the pixel centre.
//!
//! Bounds (stated, measured in docs/hard-cases.md): colour |gpu − ray| ≤ 5e-5 ·
//! (1 + |ray|) per channel; position |gbuffer − hit| ≤ 1e-5 · (1 + distance);
//! normal |gbuffer − hit| ≤ 1e-5.

mod common;

use common::gpu;
use glam::DVec3;
use tilelight::builtin::{self, Rng};
use tilelight::headless::Offscreen;
use tilelight::low_level::raytrace::{trace_pixel, Hit, Tracer};
use tilelight::scene::*;
use tilelight::{RenderSettings, Renderer, SpecularModel};

pub const COLOUR_TOL: f64 = 5e-5;
pub const POSITION_TOL: f64 = 1e-5;
pub const NORMAL_TOL: f64 = 1e-5;

#[derive(Default, Debug)]
struct Report {
    compared: usize,
    skipped: usize,
    colour: f64,
    position: f64,
    normal: f64,
}

fn same_surface(a: &Hit, b: &Option<Hit>) -> bool {
    b.as_ref().is_some_and(|b| b.instance == a.instance && (b.normal - a.normal).length() < 0.05)
}

/// Renders `scene` (tiled, no cutoff: every light everywhere) and checks every
/// `step`-th pixel in both directions against the ray tracer.
fn check(name: &str, scene: &Scene, model: SpecularModel, w: u32, h: u32, step: u32) -> Report {
    let ctx = gpu();
    let settings = RenderSettings { cutoff: 0.0, specular: model, ..Default::default() };
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(scene).unwrap();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &target.target()).unwrap();
    let hdr = r.read_hdr().unwrap();
    let gb = r.read_gbuffer().unwrap();
    let tracer = Tracer::new(scene, w, h);
    let mut rep = Report::default();
    for y in (step / 2..h).step_by(step as usize) {
        for x in (step / 2..w).step_by(step as usize) {
            let i = (y * w + x) as usize;
            let g = hdr.pixels[i];
            assert!(g.iter().all(|c| c.is_finite()), "{name}: pixel ({x}, {y}) is not finite: {g:?}");
            let Some((hit, colour)) = trace_pixel(&tracer, scene, x, y, model) else {
                if gb.material(i).is_none() {
                    let bg = scene.background.as_vec3();
                    assert_eq!([g[0], g[1], g[2]], bg.to_array(), "{name}: background pixel ({x}, {y})");
                }
                continue;
            };
            let neighbours = [(-1i32, 0i32), (1, 0), (0, -1), (0, 1), (-1, -1), (1, 1), (-1, 1), (1, -1)];
            let interior = neighbours.iter().all(|(dx, dy)| {
                let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                nx >= 0
                    && ny >= 0
                    && (nx as u32) < w
                    && (ny as u32) < h
                    && same_surface(&hit, &tracer.hit(nx as u32, ny as u32))
            });
            if !interior || gb.material(i) != Some(hit.material) {
                rep.skipped += 1;
                continue;
            }
            rep.compared += 1;
            let gv = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
            let err = ((gv - colour).abs() / (DVec3::ONE + colour.abs())).max_element();
            rep.colour = rep.colour.max(err);
            assert!(
                err <= COLOUR_TOL,
                "{name}: pixel ({x}, {y}): GPU {gv:?} vs ray-traced {colour:?} (relative {err:.2e} > {COLOUR_TOL:e})"
            );
            let p = glam::Vec3::from(gb.position(i)).as_dvec3();
            let want = tracer.view_position(&hit);
            let perr = (p - want).length() / (1.0 + want.length());
            rep.position = rep.position.max(perr);
            assert!(perr <= POSITION_TOL, "{name}: pixel ({x}, {y}): G-buffer position {p:?} vs ray hit {want:?}");
            let n = glam::Vec3::from(gb.normal(i)).as_dvec3();
            let want = tracer.view_normal(&hit);
            let nerr = (n - want).length();
            rep.normal = rep.normal.max(nerr);
            assert!(nerr <= NORMAL_TOL, "{name}: pixel ({x}, {y}): G-buffer normal {n:?} vs ray hit {want:?}");
        }
    }
    println!(
        "{name}: {} pixels compared ({} on edges skipped): colour rel err {:.2e}, position {:.2e}, normal {:.2e}",
        rep.compared, rep.skipped, rep.colour, rep.position, rep.normal
    );
    assert!(rep.compared >= 100, "{name}: only {} pixels compared", rep.compared);
    rep
}

#[test]
fn lab_matches_the_ray_tracer() {
    check("lab", &builtin::lab(), SpecularModel::BlinnPhong, 160, 90, 3);
    check("lab (Phong)", &builtin::lab(), SpecularModel::Phong, 96, 54, 2);
    let mut ortho = builtin::lab();
    ortho.camera.projection = Projection::Orthographic { height: 10.0, near: 0.1, far: 100.0 };
    check("lab orthographic", &ortho, SpecularModel::BlinnPhong, 96, 54, 2);
}

/// The host's matrices: an asymmetric, jittered perspective in standard depth
/// and an off-centre orthographic view in reversed Z. The ray tracer inverts
/// them in f64; the engine takes them apart into scales and offsets.
#[test]
fn off_centre_host_matrices_match_the_ray_tracer() {
    use glam::{DMat4, DVec4};
    let lab = builtin::lab();
    let view = lab.camera.view_matrix();
    let (n, f) = (0.1, 100.0);
    let (l, r, b, t) = (-0.05, 0.11, -0.06, 0.05);
    let frustum = DMat4::from_cols(
        DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
        DVec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
        DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    );
    let jitter = DMat4::from_translation(DVec3::new(0.6 / 96.0, -0.8 / 54.0, 0.0));
    let mut scene = lab.clone();
    scene.camera = Camera::from_matrices(view, jitter * frustum, DepthConvention::Standard);
    check("lab, asymmetric jittered perspective", &scene, SpecularModel::BlinnPhong, 96, 54, 2);
    let ortho = DMat4::from_cols(
        DVec4::new(2.0 / 11.0, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 / 7.0, 0.0, 0.0),
        DVec4::new(0.0, 0.0, 1.0 / (f - n), 0.0),
        DVec4::new(0.3, -0.2, f / (f - n), 1.0),
    );
    scene.camera = Camera::from_matrices(view, ortho, DepthConvention::Reversed);
    check("lab, off-centre orthographic", &scene, SpecularModel::BlinnPhong, 96, 54, 2);
}

/// Random lights (every kind, ranges, cones, ambient), materials and cameras over the lab's geometry.
pub fn random_scene(seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let mut scene = builtin::lab();
    for m in &mut scene.materials {
        m.diffuse = DVec3::new(rng.f64(), rng.f64(), rng.f64());
        m.specular = DVec3::new(rng.f64(), rng.f64(), rng.f64());
        m.ambient = (rng.f64() < 0.5).then(|| DVec3::splat(rng.f64()));
        m.shininess = [0.0, 1.0, 8.0, 64.0, 300.0][(rng.next_u64() % 5) as usize];
    }
    let mut lights = Vec::new();
    for i in 0..24 {
        let pos = DVec3::new(rng.range(-6.0, 6.0), rng.range(0.2, 4.0), rng.range(-5.0, 5.0));
        let colour = DVec3::new(rng.range(0.0, 2.0), rng.range(0.0, 2.0), rng.range(0.0, 2.0));
        let att = Attenuation::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0), rng.range(0.0, 1.0));
        let mut l = match i % 4 {
            0 => Light::directional(
                &format!("d{i}"),
                DVec3::new(rng.range(-1.0, 1.0), -1.0, rng.range(-1.0, 1.0)),
                colour * 0.02,
                colour * 0.2,
                colour * 0.2,
            ),
            1 | 2 => Light::point(&format!("p{i}"), pos, colour, att),
            _ => {
                let inner = rng.range(0.0, 1.0);
                let outer = (inner + rng.range(0.0, 0.4)).min(std::f64::consts::FRAC_PI_2);
                let dir = DVec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5));
                Light::spot(&format!("s{i}"), pos, dir, colour, att, inner, outer)
            }
        };
        l.ambient = DVec3::splat(rng.range(0.0, 0.03));
        if i % 3 == 0 {
            l = l.with_range(Some(rng.range(1.0, 8.0)));
        }
        lights.push(l);
    }
    scene.lights = lights;
    let a = rng.range(0.0, std::f64::consts::TAU);
    let r = rng.range(7.0, 13.0);
    scene.camera.eye = DVec3::new(r * a.cos(), rng.range(1.5, 8.0), r * a.sin());
    scene.camera.target = DVec3::new(rng.range(-1.0, 1.0), rng.range(0.0, 1.0), rng.range(-1.0, 1.0));
    scene
}

#[test]
fn random_scenes_match_the_ray_tracer() {
    for seed in [11, 12, 13] {
        check(&format!("random seed {seed}"), &random_scene(seed), SpecularModel::BlinnPhong, 96, 64, 2);
    }
}

/// The check can fail: a G-buffer built from a wrong camera (eye moved by
/// 1 cm, the kind of slip a world-to-view mistake makes) is caught.
#[test]
fn a_wrong_camera_is_caught() {
    let ctx = gpu();
    let scene = builtin::lab();
    let mut moved = scene.clone();
    moved.camera.eye.x += 0.01;
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&moved).unwrap();
    let target = Offscreen::new(&ctx.device, 96, 54, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&moved, &target.target()).unwrap();
    let gb = r.read_gbuffer().unwrap();
    let tracer = Tracer::new(&scene, 96, 54);
    let mut worst = 0.0f64;
    for y in (1..54).step_by(4) {
        for x in (1..96).step_by(4) {
            let i = (y * 96 + x) as usize;
            if let (Some(hit), Some(_)) = (tracer.hit(x, y), gb.material(i)) {
                let p = glam::Vec3::from(gb.position(i)).as_dvec3();
                let want = tracer.view_position(&hit);
                worst = worst.max((p - want).length() / (1.0 + want.length()));
            }
        }
    }
    println!("camera moved by 1 cm: position error {worst:.2e} (tolerance {POSITION_TOL:e})");
    assert!(worst > 10.0 * POSITION_TOL, "a 1 cm camera slip went unnoticed");
}
