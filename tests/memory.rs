//! The renderer's GPU memory (src/gpu/budget.rs): it comes back after big
//! frames under the one headroom rule (60 frames in a row under a quarter),
//! and allocation failures can be injected: under
//! `RenderSettings::memory_budget` a frame that would grow the renderer's GPU
//! memory past it fails with `Error::OutOfMemory` naming what would have
//! grown, nothing is half-replaced, and the next, smaller frame renders as a
//! fresh renderer renders it, bit for bit.

mod common;

use common::gpu;
use tilelight::builtin::{self, StressParams};
use tilelight::headless::Offscreen;
use tilelight::{Error, RenderSettings, Renderer, Scene};

fn stress(lights: usize) -> Scene {
    builtin::stress(StressParams { lights, radius: 3.0, ..Default::default() })
}

fn render(r: &mut Renderer, scene: &Scene, w: u32, h: u32) -> tilelight::Result<Vec<[u32; 4]>> {
    let t = Offscreen::new(&gpu().device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &t.target())?;
    Ok(r.read_hdr()?.pixels.iter().map(|p| p.map(f32::to_bits)).collect())
}

fn fresh(scene: &Scene, w: u32, h: u32) -> Vec<[u32; 4]> {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(scene).unwrap();
    render(&mut r, scene, w, h).unwrap()
}

#[test]
fn frames_past_the_budget_fail_by_name_and_smaller_frames_go_on() {
    let ctx = gpu();
    let small = stress(64);
    let want = fresh(&small, 96, 54);
    // What the small frame holds, without a budget.
    let mut probe = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    probe.load_scene(&small).unwrap();
    render(&mut probe, &small, 96, 54).unwrap();
    let held = probe.gpu_bytes();
    assert!(held > 96 * 54 * 64, "the small frame's targets alone are {} bytes", 96 * 54 * 100);

    let budget = held + held / 2;
    let settings = RenderSettings { memory_budget: Some(budget), ..Default::default() };
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(&small).unwrap();
    assert_eq!(render(&mut r, &small, 96, 54).unwrap(), want, "the small frame within the budget");

    // Many more lights: their buffers are refused.
    let big = stress(50_000);
    r.load_scene(&big).unwrap();
    match render(&mut r, &big, 96, 54) {
        Err(Error::OutOfMemory { resource, bytes, budget: b, .. }) => {
            println!("refused: {resource}, {bytes} bytes (budget {b})");
            assert_eq!(b, budget);
            assert!(!resource.is_empty());
        }
        other => panic!("50,000 lights within {budget} bytes: {:?}", other.map(|p| p.len())),
    }
    assert!(r.gpu_bytes() <= budget, "{} held past the budget {budget}", r.gpu_bytes());
    r.load_scene(&small).unwrap();
    assert_eq!(render(&mut r, &small, 96, 54).unwrap(), want, "the small frame after the refused one");

    // A larger target: the G-buffer and HDR images are refused, the old ones kept.
    let e = render(&mut r, &small, 960, 540).unwrap_err();
    assert!(
        matches!(&e, Error::OutOfMemory { resource, .. } if resource.contains("targets")),
        "a 960×540 frame within {budget} bytes: {e}"
    );
    assert!(e.to_string().contains("memory_budget"), "{e}");
    assert_eq!(render(&mut r, &small, 96, 54).unwrap(), want, "the small frame after the refused size");
    assert!(r.gpu_bytes() <= budget);

    // No budget again: the big frame renders, as a fresh renderer's.
    r.settings.memory_budget = None;
    r.load_scene(&big).unwrap();
    let big_want = fresh(&big, 96, 54);
    assert_eq!(render(&mut r, &big, 96, 54).unwrap(), big_want, "the big frame once the budget is lifted");
    assert!(r.gpu_bytes() > budget);
}

/// Small frames, one big frame (50,000 lights: buffers, lists and staging grow),
/// then small frames again: after 60 of them the memory is back within 10 % of
/// what the small frames held before, a second cycle ends no higher than the
/// first (the second under a budget lowered below what the big frame held), and
/// the small frame is still a fresh renderer's.
#[test]
fn memory_comes_back_after_big_frames() {
    let ctx = gpu();
    let (small, big) = (stress(64), stress(50_000));
    let want = fresh(&small, 96, 54);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&small).unwrap();
    for _ in 0..3 {
        render(&mut r, &small, 96, 54).unwrap();
    }
    let baseline = r.gpu_bytes();
    let mut ends = Vec::new();
    for cycle in 0..2 {
        r.load_scene(&big).unwrap();
        render(&mut r, &big, 96, 54).unwrap();
        let peak = r.gpu_bytes();
        assert!(peak > 4 * baseline, "cycle {cycle}: the big frame held {peak} bytes against {baseline}");
        r.load_scene(&small).unwrap();
        let mut last = Vec::new();
        for k in 0..64 {
            if cycle == 1 && k == 5 {
                // A budget lowered below what is held, once the big frame's late list totals have
                // grown the plan: the small frames need no growth, and the shrinks that bring the
                // memory back are never refused.
                r.settings.memory_budget = Some(2 * baseline);
            }
            last = render(&mut r, &small, 96, 54).unwrap();
        }
        let end = r.gpu_bytes();
        println!("cycle {cycle}: baseline {baseline}, peak {peak}, after 64 small frames {end} bytes");
        assert!(
            end as f64 <= baseline as f64 * 1.1,
            "cycle {cycle}: {end} bytes held against a baseline of {baseline}"
        );
        assert_eq!(last, want, "cycle {cycle}: the small frame after the memory came back");
        ends.push(end);
    }
    assert!(ends[1] <= ends[0], "the second cycle ends higher: {ends:?}");
}

/// `Renderer::gpu_bytes` against wgpu's own counters (its `counters` feature:
/// wgpu-hal's buffer and texture allocation sizes, device-wide): on a device of
/// its own, what a big frame adds and what the small frames after it give back
/// are the renderer's account to within the allocator's alignment (measured:
/// 100 bytes in 42.5 MB), and dropping the renderer gives back all of it.
#[test]
fn gpu_bytes_follows_wgpus_own_counters() {
    let _ = gpu();
    let ctx = tilelight::GpuContext::new(&tilelight::AdapterRequest::from_env()).unwrap();
    let device_bytes = |ctx: &tilelight::GpuContext| {
        let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
        let (b, t) = tilelight::low_level::gpu::context::wgpu_memory(&ctx.device).expect("the counters feature");
        b + t
    };
    let (small, big) = (stress(64), stress(50_000));
    let target = Offscreen::new(&ctx.device, 96, 54, wgpu::TextureFormat::Rgba8UnormSrgb);
    let c0 = device_bytes(&ctx);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&small).unwrap();
    let frame = |r: &mut Renderer, scene: &Scene| {
        r.render(scene, &target.target()).unwrap();
    };
    for _ in 0..3 {
        frame(&mut r, &small);
    }
    let (c1, g1) = (device_bytes(&ctx), r.gpu_bytes());
    println!("small: device {c1} B ({} B before the renderer), renderer {g1} B", c0);
    assert!(c1 - c0 >= g1, "the renderer counts {g1} bytes, wgpu {} on the device", c1 - c0);
    r.load_scene(&big).unwrap();
    frame(&mut r, &big);
    frame(&mut r, &big);
    let (c2, g2) = (device_bytes(&ctx), r.gpu_bytes());
    let (dc, dg) = ((c2 - c1) as f64, (g2 - g1) as f64);
    println!("big: device +{dc} B, renderer +{dg} B");
    // Each allocation rounds up to the allocator's alignment; a few dozen buffers grew (measured: 100 bytes).
    assert!(dc >= dg && dc - dg <= 16384.0, "a big frame grew the device by {dc} B, the renderer's account by {dg} B");
    r.load_scene(&small).unwrap();
    for _ in 0..64 {
        frame(&mut r, &small);
    }
    let (c3, g3) = (device_bytes(&ctx), r.gpu_bytes());
    println!("small again: device {c3} B, renderer {g3} B");
    let (dc, dg) = (c3 as f64 - c1 as f64, g3 as f64 - g1 as f64);
    assert!((dc - dg).abs() <= 16384.0, "after the small frames the device holds {dc} B more, the renderer {dg} B");
    drop(r);
    let c4 = device_bytes(&ctx);
    // wgpu's own staging for the target's creation may go in between: a few hundred bytes.
    assert!(c4.abs_diff(c0) <= 4096, "the device holds {c4} B after the renderer was dropped, {c0} B before it");
}
