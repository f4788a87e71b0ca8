//! The lists for the host's own shaders: examples/forward.rs (compiled in here)
//! draws a pane in its own pass with `light_lists_wgsl` and the bind group
//! tilelight hands it; each of its pixels is checked against the ray tracer
//! (the pane as an ordinary surface of the scene), with ε = 0 and ranged lights. And the
//! accessor refuses lists that are not valid at every depth.

mod common;
#[allow(dead_code)]
#[path = "../examples/forward.rs"]
mod forward;

use common::gpu;
use glam::DVec3;
use tilelight::low_level::raytrace::{trace_pixel, Tracer};
use tilelight::{builtin, Culling, RenderSettings, Renderer, SpecularModel};

#[test]
fn the_host_pass_shades_with_tilelights_lists_as_the_ray_tracer_does() {
    let (w, h) = (160, 90);
    // Ranges on the point and spot lights, so that clusters list different lights (with ε = 0
    // and no range every cluster would list them all, and a wrong cell could not show).
    let mut lab = builtin::lab();
    for l in lab.lights.iter_mut().filter(|l| !matches!(l.kind, tilelight::LightKind::Directional { .. })) {
        *l = l.clone().with_range(Some(4.0));
    }
    let out = forward::run(gpu(), RenderSettings { cutoff: 0.0, ..Default::default() }, &lab, w, h).unwrap();
    let scene = forward::scene_with_pane(&lab);
    let pane = scene.instances.len() - 1;
    let tracer = Tracer::new(&scene, w, h);
    let (mut compared, mut worst) = (0, 0.0f64);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let hit_pane = |x: u32, y: u32| tracer.hit(x, y).is_some_and(|h| h.instance == pane);
            let interior =
                (-1i32..=1).all(|dy| (-1i32..=1).all(|dx| hit_pane((x as i32 + dx) as u32, (y as i32 + dy) as u32)));
            let lit = out.lit[(y * w + x) as usize];
            if !interior {
                continue;
            }
            let lit = lit.unwrap_or_else(|| panic!("pixel ({x}, {y}) of the pane was not drawn"));
            let (_, want) = trace_pixel(&tracer, &scene, x, y, SpecularModel::BlinnPhong).unwrap();
            let got = DVec3::new(lit[0] as f64, lit[1] as f64, lit[2] as f64);
            let err = ((got - want).abs() / (DVec3::ONE + want.abs())).max_element();
            assert!(err <= 1e-4, "pixel ({x}, {y}): host pass {got:?} vs ray-traced {want:?} ({err:.2e})");
            worst = worst.max(err);
            compared += 1;
        }
    }
    println!("host pass: {compared} pane pixels, worst relative error {worst:.2e}");
    assert!(compared >= 300, "{compared} pixels compared");
}

#[test]
fn the_lists_are_refused_where_they_hold_only_the_opaque_depths() {
    let ctx = gpu();
    let scene = builtin::lab();
    let target = tilelight::headless::Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    for (culling, ok) in [(Culling::DepthMask, false), (Culling::Tiles, false), (Culling::Clusters, true)] {
        let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings { culling, ..Default::default() }).unwrap();
        assert!(r.light_lists_bind_group().is_err(), "nothing encoded yet");
        r.load_scene(&scene).unwrap();
        r.render(&scene, &target.target()).unwrap();
        let got = r.light_lists_bind_group().map(|_| ());
        assert_eq!(got.is_ok(), ok, "{culling:?}: {got:?}");
    }
}
