//! Renderers and threads (issue 24, part 3): `Renderer` is `Send` and `Sync`;
//! a renderer moved to another thread goes on as before; two renderers on one
//! device driven from two threads at once, and renderers on two devices, give
//! frames bit-identical to one renderer's on one thread.

mod common;

use common::gpu;
use tilelight::builtin::{self, StressParams};
use tilelight::headless::Offscreen;
use tilelight::{AdapterRequest, GpuContext, RenderSettings, Renderer, Scene};

const W: u32 = 96;
const H: u32 = 54;
const FRAMES: usize = 3;

fn assert_send_sync<T: Send + Sync>() {}

#[test]
fn a_renderer_is_send_and_sync() {
    assert_send_sync::<Renderer>();
    assert_send_sync::<Scene>();
}

/// The scenes: the lab, and stress lights with spots (tiled, lists of many lights).
fn scenes() -> [Scene; 2] {
    [builtin::lab(), builtin::stress(StressParams { lights: 512, radius: 3.0, ..Default::default() })]
}

/// Frame `k` of `scene`: the camera steps along x, so each frame differs.
fn at_frame(scene: &Scene, k: usize) -> Scene {
    let mut s = scene.clone();
    s.camera.eye.x += 0.25 * k as f64;
    s
}

fn render(r: &mut Renderer, device: &wgpu::Device, scene: &Scene) -> Vec<[u32; 4]> {
    let t = Offscreen::new(device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &t.target()).expect("render");
    r.read_hdr().expect("hdr").pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

/// `FRAMES` frames of `scene` by one renderer on `device`.
fn frames(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Vec<Vec<[u32; 4]>> {
    let mut r = Renderer::new(device, queue, RenderSettings::default()).expect("renderer");
    r.load_scene(scene).expect("load");
    (0..FRAMES).map(|k| render(&mut r, device, &at_frame(scene, k))).collect()
}

fn assert_same(name: &str, got: &[Vec<[u32; 4]>], want: &[Vec<[u32; 4]>]) {
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let differ = g.iter().zip(w).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{name}: frame {k}: {differ} pixels differ from one renderer's on one thread");
    }
}

#[test]
fn a_renderer_moved_to_another_thread_goes_on() {
    let ctx = gpu();
    let [_, scene] = scenes();
    let want = frames(&ctx.device, &ctx.queue, &scene);
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let first = render(&mut r, &ctx.device, &at_frame(&scene, 0));
    let (r, rest) = std::thread::spawn(move || {
        let rest: Vec<_> = (1..FRAMES).map(|k| render(&mut r, &ctx.device, &at_frame(&scene, k))).collect();
        (r, rest)
    })
    .join()
    .unwrap();
    let mut got = vec![first];
    got.extend(rest);
    assert_same("moved", &got, &want);
    assert_eq!(r.stats().frames, FRAMES as u64);
}

#[test]
fn two_renderers_on_one_device_from_two_threads_match_one() {
    let ctx = gpu();
    let scenes = scenes();
    let want: Vec<_> = scenes.iter().map(|s| frames(&ctx.device, &ctx.queue, s)).collect();
    // Twice each, so the two threads' frames (error scopes, polls, readbacks) overlap.
    std::thread::scope(|sc| {
        let runs: Vec<_> = (0..2)
            .flat_map(|_| scenes.iter().enumerate())
            .map(|(i, s)| (i, sc.spawn(move || frames(&ctx.device, &ctx.queue, s))))
            .collect();
        for (i, h) in runs {
            assert_same(&format!("scene {i} on a thread"), &h.join().unwrap(), &want[i]);
        }
    });
}

#[test]
fn renderers_on_two_devices_match_one() {
    let ctx = gpu();
    let other = GpuContext::new(&AdapterRequest::from_env()).expect("a second device");
    let scenes = scenes();
    let want: Vec<_> = scenes.iter().map(|s| frames(&ctx.device, &ctx.queue, s)).collect();
    std::thread::scope(|sc| {
        let a = sc.spawn(|| frames(&ctx.device, &ctx.queue, &scenes[1]));
        let b = sc.spawn(|| frames(&other.device, &other.queue, &scenes[1]));
        let c = sc.spawn(|| frames(&other.device, &other.queue, &scenes[0]));
        assert_same("device 1", &a.join().unwrap(), &want[1]);
        assert_same("device 2", &b.join().unwrap(), &want[1]);
        assert_same("device 2, the lab", &c.join().unwrap(), &want[0]);
    });
}
