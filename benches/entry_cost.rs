//! What one light costs the lighting pass at one pixel when its range cannot
//! reach it, against one whose range does (issue 25's target 2: ≤ ¼). Brute
//! force, so every pixel visits every light: a floor filling the view, `N`
//! point lights 1–2 units above it, once with a range of 1,000 (every light
//! reaches every pixel) and once with 0.5 (none reaches any), the same
//! positions, colours and attenuation; and a frame with no point lights for
//! the pass's own cost. The three frames alternate, so that the machine's
//! drift falls on each alike; the figure is the median lighting-pass time
//! (GPU timestamps) of `FRAMES` rounds. A best case for the range test: every
//! pixel of a SIMD group takes the same branch and no list entry is loaded; in a
//! tile's list, a group whose pixels disagree pays the whole term. The frame with
//! no point lights runs a pipeline without the light loop, so the loop's fixed
//! cost stays in both figures (4.6 ms against 212 at the defaults).
//!
//!     cargo bench --bench entry_cost [-- LIGHTS [WIDTH HEIGHT [FRAMES]]]   (default 128, 640×360, 9)

use glam::{DMat4, DVec3};
use tilelight::builtin::{self, hue};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::LightingMode;
use tilelight::{AdapterRequest, Attenuation, Camera, GpuContext, Instance, Light, Material, Projection};
use tilelight::{RenderSettings, Renderer, Scene};

fn scene(lights: usize, range: Option<f64>) -> Scene {
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let lights = (0..lights)
        .map(|i| {
            let p = DVec3::new(next() * 40.0 - 20.0, 1.0 + next(), next() * 24.0 - 12.0);
            let mut l = Light::point(&format!("light {i}"), p, hue(next()) * 0.05, Attenuation::new(1.0, 0.1, 0.01));
            l.ambient = DVec3::splat(0.001);
            l.with_range(range)
        })
        .collect();
    Scene {
        meshes: vec![builtin::plane()],
        materials: vec![Material::new("floor", DVec3::splat(0.6), DVec3::splat(0.3), 16.0)],
        instances: vec![Instance { mesh: 0, material: 0, transform: DMat4::from_scale(DVec3::new(200.0, 1.0, 200.0)) }],
        lights,
        images: Vec::new(),
        ambient: DVec3::splat(0.02),
        background: DVec3::ZERO,
        camera: Camera {
            eye: DVec3::new(0.0, 20.0, 0.01),
            target: DVec3::ZERO,
            up: DVec3::Z,
            projection: Projection::Perspective { fovy: 60f64.to_radians(), near: 0.1, far: 100.0 },
            view: None,
        },
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let n = args.first().copied().unwrap_or(128);
    let (w, h) = (args.get(1).copied().unwrap_or(640) as u32, args.get(2).copied().unwrap_or(360) as u32);
    let frames = args.get(3).copied().unwrap_or(9).max(1);
    let ctx = GpuContext::new(&AdapterRequest::from_env()).expect("a GPU adapter (see README: lavapipe)");
    let settings = RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() };
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let cases = [
        ("no point lights", scene(0, None)),
        ("all out of range", scene(n, Some(0.5))),
        ("all in range", scene(n, Some(1000.0))),
    ];
    let mut renderers: Vec<Renderer> = cases
        .iter()
        .map(|(_, s)| {
            let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
            r.load_scene(s).expect("load");
            r
        })
        .collect();
    let mut times = vec![Vec::new(); cases.len()];
    for round in 0..frames + 1 {
        for (k, ((_, s), r)) in cases.iter().zip(&mut renderers).enumerate() {
            r.render(s, &target.target()).expect("render");
            let t = r.read_pass_times().expect("timestamps").expect("the adapter has TIMESTAMP_QUERY");
            // Round 0 compiles the pipelines.
            if round > 0 {
                times[k].push(t.lighting_ms);
            }
        }
    }
    let ms: Vec<f64> = times.into_iter().map(median).collect();
    let entries = (w as f64) * (h as f64) * n as f64;
    let ns = |m: f64| (m - ms[0]) * 1e6 / entries;
    println!("adapter: {}; {w}×{h}, {n} point lights, brute force; median of {frames} rounds", ctx.adapter_name());
    println!("| case | lighting ms | ns per light and pixel |");
    println!("|---|---:|---:|");
    for ((name, _), m) in cases.iter().zip(&ms) {
        let per = if *name == "no point lights" { "—".to_string() } else { format!("{:.2}", ns(*m)) };
        println!("| {name} | {m:.2} | {per} |");
    }
    println!("out of range / in range: {:.2}", ns(ms[1]) / ns(ms[2]));
}
