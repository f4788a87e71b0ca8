//! Tiled light binning against its slow twins: every GPU tile list holds the
//! f64 exact set of DESIGN.md's "Influence radius" (conservative), is close
//! to it (tight), equals the CPU mirror's list, and the tiled image equals
//! brute force within the cutoff's stated bound (and within 1e-5 relative
//! without a cutoff). Also: 10,000 lights in one tile, bit-identical frames,
//! a list overflow and a batch split.

mod common;

use common::binning_check::{awkward_scene, brute, check, check_against, render, Frame};
use common::gpu;
use glam::DVec3;
use tilelight::builtin::{self, Rng, SphereParams, StressParams};
use tilelight::headless::Offscreen;
use tilelight::scene::*;
use tilelight::settings::GBufferPrecision;
use tilelight::{HdrImage, RenderSettings, Renderer};

#[test]
fn awkward_lights_are_binned_conservatively() {
    for (seed, ortho) in [(1, false), (2, false), (3, true)] {
        let scene = awkward_scene(seed, ortho);
        for tile in [8, 16, 32] {
            let settings = RenderSettings { tile_size: tile, ..Default::default() };
            check(&format!("awkward seed {seed} ortho {ortho} tile {tile}"), &scene, settings, 160, 96);
        }
    }
}

/// The awkward lights through the host's own matrices: an asymmetric, jittered
/// perspective (lights behind the eye and across the near plane meet the
/// off-centre frusta) and an off-centre orthographic view.
#[test]
fn awkward_lights_under_off_centre_host_matrices() {
    use glam::{DMat4, DVec4};
    for (seed, ortho) in [(4, false), (5, true)] {
        let mut scene = awkward_scene(seed, ortho);
        let view = scene.camera.view_matrix();
        let proj = if ortho {
            let (l, r, b, t, n, f) = (-3.0, 9.0, -5.0, 2.0, 0.1, 100.0);
            DMat4::from_cols(
                DVec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
                DVec4::new(0.0, 2.0 / (t - b), 0.0, 0.0),
                DVec4::new(0.0, 0.0, 1.0 / (f - n), 0.0),
                DVec4::new(-(r + l) / (r - l), -(t + b) / (t - b), f / (f - n), 1.0),
            )
        } else {
            // Standard depth (near 0), the frustum leaning right and up, a sub-pixel jitter.
            let (l, r, b, t, n, f) = (-0.04, 0.12, -0.05, 0.07, 0.1, 100.0);
            let frustum = DMat4::from_cols(
                DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
                DVec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
                DVec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
                DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
            );
            DMat4::from_translation(DVec3::new(0.7 / 160.0, -0.4 / 96.0, 0.0)) * frustum
        };
        let depth = if ortho { DepthConvention::Reversed } else { DepthConvention::Standard };
        scene.camera = Camera::from_matrices(view, proj, depth);
        check(
            &format!("awkward seed {seed}, host matrices, ortho {ortho}"),
            &scene,
            RenderSettings::default(),
            160,
            96,
        );
    }
}

/// Lights whose centres project onto tile corners and edges of a top-down view.
#[test]
fn lights_on_tile_corners_leave_no_gaps() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let (w, h) = (128u32, 96u32);
    scene.camera = Camera {
        eye: DVec3::new(0.0, 10.0, 0.0),
        target: DVec3::ZERO,
        up: DVec3::NEG_Z,
        projection: Projection::Orthographic { height: 12.0, near: 0.1, far: 100.0 },
        view: None,
    };
    // Orthographic, looking down: pixel (x, y) sees world (x, z) linearly.
    let px_size = 12.0 / h as f64;
    for ty in 0..=h / 16 {
        for tx in 0..=w / 16 {
            let wx = (tx * 16) as f64 * px_size - 0.5 * w as f64 * px_size;
            let wz = (ty * 16) as f64 * px_size - 0.5 * h as f64 * px_size;
            let i = scene.lights.len();
            let l = Light::point(
                &format!("corner {tx},{ty}"),
                DVec3::new(wx, 0.02, wz),
                DVec3::splat(0.8),
                Attenuation::new(1.0, 0.0, 4.0),
            );
            scene.lights.push(l.with_range(Some(if i.is_multiple_of(2) { 0.3 } else { 0.05 })));
        }
    }
    check("tile corners", &scene, RenderSettings::default(), w, h);
    check("tile corners, no cutoff", &scene, RenderSettings { cutoff: 0.0, ..Default::default() }, w, h);
}

#[test]
fn lists_are_tight_on_stress_and_sphere_scenes() {
    let stress = builtin::stress(StressParams { lights: 1500, seed: 3, ..Default::default() });
    let sphere = builtin::sphere_lights(SphereParams { lights: 20_000, seed: 1, frame: 400, ..Default::default() });
    for (name, scene, w, h) in [("stress", &stress, 320, 180), ("sphere", &sphere, 320, 180)] {
        // One brute-force image for both tile sizes (20,000 sphere lights take minutes on llvmpipe).
        let brute_image = render(scene, brute(RenderSettings::default()), w, h).hdr;
        for tile in [8, 16] {
            let r = check_against(
                &format!("{name} tile {tile}"),
                scene,
                RenderSettings { tile_size: tile, ..Default::default() },
                w,
                h,
                Some(&brute_image),
            );
            let ratio = r.entries as f64 / r.exact as f64;
            assert!(r.exact > 1000, "{name}: too few exact entries ({}) to measure tightness", r.exact);
            assert!(ratio <= 1.25, "{name} tile {tile}: {} entries for {} exact ({ratio:.3}×)", r.entries, r.exact);
            println!("{name} tile {tile}: {} entries differ from the CPU mirror", r.mirror_diffs);
        }
    }
}

/// The compact G-buffer: tile bounds and lighting decode the same positions,
/// so the lists stay conservative and ε = 0 still gives brute force's bits.
#[test]
fn compact_gbuffer_is_binned_conservatively() {
    let compact = RenderSettings { gbuffer: GBufferPrecision::Compact, ..Default::default() };
    for (seed, ortho) in [(1, false), (3, true)] {
        check(&format!("compact, awkward seed {seed} ortho {ortho}"), &awkward_scene(seed, ortho), compact, 160, 96);
    }
    let scene = builtin::stress(StressParams { lights: 400, seed: 5, ..Default::default() });
    let settings = RenderSettings { cutoff: 0.0, ..compact };
    let tiled = render(&scene, settings, 160, 90);
    assert!(tiled.gbuffer.compact.is_some());
    let reference = render(&scene, brute(settings), 160, 90);
    let differing = tiled.hdr.pixels.iter().zip(&reference.hdr.pixels).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "compact, ε = 0: tiled differs from brute force at {differing} pixels");
}

#[test]
fn no_cutoff_equals_brute_force() {
    let scene = builtin::stress(StressParams { lights: 400, seed: 5, ..Default::default() });
    let settings = RenderSettings { cutoff: 0.0, ..Default::default() };
    let tiled = render(&scene, settings, 160, 90);
    let reference = render(&scene, brute(settings), 160, 90);
    // A light left out beyond its range adds exactly 0 in brute force: the images are the same bits.
    let differing = tiled.hdr.pixels.iter().zip(&reference.hdr.pixels).filter(|(a, b)| a != b).count();
    println!("ε = 0: tiled vs brute force, {differing} pixels differ");
    assert_eq!(differing, 0, "tiled differs from brute force without a cutoff");
    // With lights of unbounded reach every covered tile lists every light.
    let mut lab = builtin::lab();
    lab.lights.truncate(7);
    let f = render(&lab, RenderSettings { cutoff: 0.0, ..Default::default() }, 96, 54);
    let lists = f.lists.unwrap();
    for t in 0..lists.grid.n_tiles() {
        if lists.covered[t] > 0 {
            assert_eq!(lists.list(t), &[0, 1, 2, 3, 4, 5], "tile {t}");
        }
    }
}

/// `n` dim point lights (range 0.2) crowded over the centre of the lab's floor, seen from
/// straight above: every one of them reaches the middle tile.
fn candles(n: usize, seed: u64, intensity: f64) -> Scene {
    let mut scene = builtin::lab();
    scene.lights.clear();
    scene.camera = Camera {
        eye: DVec3::new(0.0, 4.0, 0.0),
        target: DVec3::ZERO,
        up: DVec3::NEG_Z,
        projection: Projection::Perspective { fovy: 0.8, near: 0.1, far: 50.0 },
        view: None,
    };
    let mut rng = Rng::new(seed);
    for i in 0..n {
        let p = DVec3::new(rng.range(-0.01, 0.01), rng.range(0.05, 0.1), rng.range(-0.01, 0.01));
        let l = Light::point(&format!("candle {i}"), p, DVec3::splat(intensity), Attenuation::new(1.0, 0.0, 1.0));
        scene.lights.push(l.with_range(Some(0.2)));
    }
    scene
}

/// A list longer than the short loop walks (`SHORT_LIST_LIGHTS`, 60,000): 61,000 lights in
/// one tile. The batch goes to the overflow fix-up, which shades it whole: the frame
/// equals brute force wherever the lights reach (ε = 0).
#[test]
fn a_list_longer_than_the_short_loop_is_shaded_whole() {
    use tilelight::low_level::passes::lighting::SHORT_LIST_LIGHTS;
    let n = SHORT_LIST_LIGHTS as usize + 1000;
    let scene = candles(n, 10, 1e-5);
    let settings = RenderSettings { cutoff: 0.0, tile_size: 32, ..Default::default() };
    // 32×32: one tile. 96×32: three, in 64-pixel coarse tiles: the left one's coarse list is
    // the centre's (61,000 entries, walked eight an iteration: the batch has more than
    // FLAT_WALK lights) but its own list is empty; the right one's coarse list is empty.
    for (w, h) in [(32, 32), (96, 32)] {
        let f = render(&scene, settings, w, h);
        assert!(f.info.key.short_lists && f.info.batches == 1, "{:?}, {} batches", f.info.key, f.info.batches);
        let lists = f.lists.as_ref().unwrap();
        if w == 96 {
            assert_eq!(lists.grid.coarse_size, 64, "the left tile shares the centre's coarse tile, the right not");
        }
        let centre = lists.grid.tile_of(w / 2, h / 2);
        assert!(lists.list(centre).iter().copied().eq(0..n as u32), "{w}×{h}: the centre lists every light");
        for t in (0..lists.grid.n_cells()).filter(|&t| t != centre) {
            assert!(lists.list(t).is_empty(), "{w}×{h}: tile {t} lists {} lights", lists.list(t).len());
        }
        let reference = render(&scene, brute(settings), w, h);
        let c = (h / 2 * w + w / 2) as usize;
        let worst = worst_relative(&f.hdr, &reference.hdr);
        println!(
            "{w}×{h}, {n} lights: centre {:?} vs brute {:?}, worst {worst:.2e}",
            f.hdr.pixels[c], reference.hdr.pixels[c]
        );
        assert!(f.hdr.pixels[c][0] > 0.1, "the lights do reach the centre");
        assert!(worst <= 1e-5, "{w}×{h}: differs from brute force by {worst:.2e}");
    }
}

/// The most lights a batch may have for fine binning's flat walk (`FLAT_WALK`, one coarse
/// entry a loop iteration), all in one tile: llvmpipe's 65,535-iteration budget must hold
/// the whole walk, or the list would silently stop short.
#[test]
fn a_flat_walk_batch_in_one_tile_is_listed_whole() {
    use tilelight::low_level::passes::binning::FLAT_WALK;
    let n = FLAT_WALK as usize;
    let scene = candles(n, 11, 1e-5);
    let settings = RenderSettings { cutoff: 0.0, tile_size: 32, ..Default::default() };
    let f = render(&scene, settings, 32, 32);
    assert_eq!(f.info.batches, 1);
    let lists = f.lists.as_ref().unwrap();
    assert!(lists.list(0).iter().copied().eq(0..n as u32), "the tile lists {} of {n} lights", lists.list(0).len());
}

/// Ten thousand lights overlapping one tile: no cap, nothing dropped.
#[test]
fn ten_thousand_lights_in_one_tile() {
    let scene = candles(10_000, 9, 1e-4);
    let settings = RenderSettings { cutoff: 0.0, tile_size: 32, ..Default::default() };
    let f = render(&scene, settings, 64, 64);
    let lists = f.lists.as_ref().unwrap();
    let centre = lists.grid.tile_of(32, 32);
    assert_eq!(lists.list(centre).len(), 10_000, "the centre tile must list all 10,000 lights");
    assert!(lists.list(centre).iter().copied().eq(0..10_000));
    let reference = render(&scene, brute(settings), 64, 64);
    let c = 32 * 64 + 32;
    let (a, b) = (f.hdr.pixels[c], reference.hdr.pixels[c]);
    println!("10,000 lights at one pixel: tiled {:?}, brute {:?}", a, b);
    for k in 0..3 {
        assert!(a[k].is_finite() && a[k] > 0.1, "the sum of 10,000 lights is {}", a[k]);
        assert!((a[k] - b[k]).abs() <= 1e-5 * b[k], "tiled {} vs brute {}", a[k], b[k]);
    }
}

/// A first frame overflows its small initial lists and is rendered again with
/// grown ones (`redo_overflow`, as the helper `render` sets it); a lowered list
/// limit splits the lights into batches; both images match brute force.
#[test]
fn overflow_is_redone_and_batches_accumulate() {
    let scene = builtin::stress(StressParams { lights: 2000, seed: 2, ..Default::default() });
    let settings = RenderSettings { cutoff: 0.0, tile_size: 8, ..Default::default() };
    let reference = render(&scene, brute(settings), 320, 180);
    let close = |name: &str, f: &Frame| {
        let worst = worst_relative(&f.hdr, &reference.hdr);
        println!("{name}: batches {}, max relative difference {worst:.2e}", f.info.batches);
        assert!(worst <= 1e-5, "{name}: differs from brute force by {worst:.2e}");
    };
    let mut first = render(&scene, settings, 320, 180);
    assert_eq!(first.renderer.stats().list_overflows, 1, "the first frame's lists should overflow the initial buffers");
    assert!(!first.renderer.read_list_totals().unwrap().overflowed, "the redone frame's lists did not fit");
    close("overflow", &first);

    // 128 KiB: the tile offsets and bounds of 920 tiles take 62 KiB of it, the rest holds lists and a batch's masks.
    let limited = RenderSettings { max_list_bytes: Some(128 * 1024), ..settings };
    let mut split = render(&scene, limited, 320, 180);
    let entries = split.renderer.read_list_totals().unwrap().list_entries;
    assert!(split.info.batches > 1, "a 128 KiB list limit must split {entries} entries");
    close("batches", &split);
    assert!(split.renderer.read_tile_lists().is_err(), "lists of a batched frame are not readable as one");
}

fn worst_relative(a: &HdrImage, b: &HdrImage) -> f64 {
    let mut worst = 0.0f64;
    for (a, b) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            worst = worst.max((a[c] - b[c]).abs() as f64 / (b[c].abs() as f64).max(1e-6));
        }
    }
    worst
}

/// Without the redo (the default), an overflowing frame is shaded through the
/// overflow path (every tile walks its coarse mask with the fine test) and is
/// bit-identical to the next, whole frame: the first frame (fine and coarse
/// lists cut) and a later one with four times the lights.
#[test]
fn overflow_frame_without_redo_is_exact() {
    let scene = builtin::stress(StressParams { lights: 2000, seed: 2, ..Default::default() });
    let settings = RenderSettings { cutoff: 0.0, tile_size: 8, ..Default::default() };
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 320, 180, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    assert!(r.read_list_totals().unwrap().overflowed, "the first frame's lists should overflow");
    let overflowed = r.read_hdr().unwrap();
    r.render(&scene, &target.target()).unwrap();
    assert!(!r.read_list_totals().unwrap().overflowed, "the lists did not grow for the next frame");
    let whole = r.read_hdr().unwrap();
    let differing = overflowed.pixels.iter().zip(&whole.pixels).filter(|(a, b)| a != b).count();
    // A later frame that overflows (four times the lights) against its own whole frame.
    let more = builtin::stress(StressParams { lights: 8000, seed: 2, ..Default::default() });
    r.load_scene(&more).unwrap();
    r.render(&more, &target.target()).unwrap();
    let later = r.read_list_totals().unwrap();
    let later_img = r.read_hdr().unwrap();
    for _ in 0..4 {
        r.render(&more, &target.target()).unwrap();
        if !r.read_list_totals().unwrap().overflowed {
            break;
        }
    }
    assert!(!r.read_list_totals().unwrap().overflowed);
    let later_whole = r.read_hdr().unwrap();
    let later_diff = later_img.pixels.iter().zip(&later_whole.pixels).filter(|(a, b)| a != b).count();
    println!("first frame: {differing} pixels differ; a later overflow frame ({later:?}): {later_diff} differ");
    assert_eq!(differing, 0, "{differing} pixels of the overflow frame differ from the whole frame");
    assert_eq!(later_diff, 0, "{later_diff} pixels of a later overflow frame differ from its whole frame");
}

#[test]
fn a_steady_frame_does_no_extra_work() {
    let scene = builtin::stress(StressParams { lights: 800, seed: 4, ..Default::default() });
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 128, 72, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    r.read_list_totals().unwrap();
    r.render(&scene, &target.target()).unwrap();
    assert!(!r.read_list_totals().unwrap().overflowed, "the second frame's lists still overflowed");
    let after_first = r.stats();
    for _ in 0..3 {
        r.render(&scene, &target.target()).unwrap();
        assert!(!r.read_list_totals().unwrap().overflowed, "a steady frame overflowed");
    }
    let s = r.stats();
    assert_eq!(s.list_overflows, after_first.list_overflows);
    assert_eq!(s.pipelines_created, after_first.pipelines_created);
    assert_eq!(s.bind_groups_created, after_first.bind_groups_created);
    assert!(s.list_bytes > 0);
    // Switching a light off removes it from every list, with no new pipeline or bind group.
    let before = r.read_tile_lists().unwrap();
    let lit: usize = (0..before.grid.n_tiles()).filter(|t| before.list(*t).contains(&0)).count();
    assert!(lit > 0, "light 0 should reach some tile");
    let mut off = scene.clone();
    off.lights[0].on = false;
    let info = r.render(&off, &target.target()).unwrap();
    assert_eq!(info.local_lights as usize, scene.lights.len() - 1);
    let after = r.read_tile_lists().unwrap();
    assert_eq!(after.entries.len(), before.entries.len() - lit, "exactly light 0's entries are gone");
    assert_eq!(r.stats().pipelines_created, s.pipelines_created);
    assert_eq!(r.stats().bind_groups_created, s.bind_groups_created);
}

/// The prefix sum on its own, at the sizes where its levels change, and saturating instead of wrapping.
#[test]
fn scan_is_exact_at_every_level() {
    use tilelight::low_level::passes::scan::{ScanInput, ScanPass};
    use wgpu::util::DeviceExt;
    let ctx = gpu();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pass = ScanPass::new(device).unwrap();
    let mut rng = Rng::new(5);
    for (n, big) in [
        (0u32, false),
        (1, false),
        (1023, false),
        (1024, false),
        (1025, false),
        (70_000, false),
        (1024 * 1024 + 1, false),
        (3000, true),
    ] {
        let input: Vec<u32> = (0..n.max(1))
            .map(|_| if big { 0x4000_0000 + (rng.next_u64() as u32 >> 4) } else { rng.next_u64() as u32 % 7 })
            .collect();
        let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&input),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: (n as u64 + 1) * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let job = pass.job(device, queue, "test scan", ScanInput { buffer: &buf, n }, &out);
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut cp = encoder.begin_compute_pass(&Default::default());
            pass.record(&mut cp, &job);
        }
        queue.submit([encoder.finish()]);
        let got = tilelight::low_level::gpu::readback::read_buffer(device, queue, &out, (n as u64 + 1) * 4).unwrap();
        let got: Vec<u32> = bytemuck::pod_collect_to_vec(&got);
        let mut acc = 0u64;
        for i in 0..=n as usize {
            let want = acc.min(u32::MAX as u64) as u32;
            assert_eq!(got[i], want, "n = {n}: element {i}");
            if i < n as usize {
                acc += input[i] as u64;
            }
        }
        if big {
            assert_eq!(got[n as usize], u32::MAX, "a total past 2³² must saturate");
        }
    }
}

/// A light whose sphere grazes the near plane far off-axis, and narrow hard-edged
/// cones without ambient (the cone test alone culls them): no cutoff, so tiled
/// must equal brute force bit for bit.
#[test]
fn grazing_and_narrow_cone_lights_match_brute_force() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let view = scene.camera.view_matrix().inverse();
    // View space → world: lights just in front of the near plane (0.1), far to the side.
    for (i, (x, y)) in [(3.0, 0.0), (-2.5, 1.2), (0.9, -1.4)].iter().enumerate() {
        let r = 0.05;
        let p = view.transform_point3(DVec3::new(*x, *y, -(0.1 + r + 1e-6)));
        let l = Light::point(&format!("grazing {i}"), p, DVec3::splat(0.5), Attenuation::new(1.0, 0.0, 0.0));
        scene.lights.push(l.with_range(Some(r)));
    }
    for (i, phi) in [1e-3f64, 5e-3, 0.02, 0.3].iter().enumerate() {
        let pos = DVec3::new(-2.0 + i as f64 * 1.3, 4.0, 0.5);
        let mut l =
            Light::spot(&format!("narrow {i}"), pos, DVec3::NEG_Y, DVec3::splat(3.0), Attenuation::NONE, *phi, *phi);
        l.ambient = DVec3::ZERO;
        scene.lights.push(l);
    }
    let settings = RenderSettings { cutoff: 0.0, ..Default::default() };
    for (w, h) in [(320, 180), (97, 61)] {
        let tiled = render(&scene, settings, w, h);
        let reference = render(&scene, brute(settings), w, h);
        let differing = tiled.hdr.pixels.iter().zip(&reference.hdr.pixels).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{w}×{h}: {differing} pixels differ from brute force");
    }
}

/// A list limit that is not a power of two is honoured: the frame splits instead
/// of using the room a doubled buffer happens to have.
#[test]
fn an_odd_list_limit_is_honoured() {
    let scene = builtin::stress(StressParams { lights: 2000, seed: 8, ..Default::default() });
    let limit = 100_000u64;
    let settings = RenderSettings { cutoff: 0.0, tile_size: 8, max_list_bytes: Some(limit), ..Default::default() };
    let mut f = render(&scene, settings, 320, 180);
    let header = f.info.grid.unwrap().n_tiles() as u64 + 1;
    let entries = f.renderer.read_list_totals().unwrap().list_entries;
    let per_batch = entries / f.info.batches as u64;
    println!("limit {limit} B: {} batches, {entries} entries", f.info.batches);
    assert!(f.info.batches > 1);
    assert!(per_batch <= limit / 4 - header, "a batch's list passes the limit");
    let reference = render(&scene, brute(settings), 320, 180);
    let worst = f
        .hdr
        .pixels
        .iter()
        .zip(&reference.hdr.pixels)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs() as f64 / (b[c].abs() as f64).max(1e-6)))
        .fold(0.0f64, f64::max);
    assert!(worst <= 1e-5, "batched frame differs from brute force by {worst:.2e}");
}

/// Lights past the storage-binding limit are bound a window at a time, each
/// batch at its own dynamic offset: lowered to 4 KiB (at most 42 lights of
/// 96 bytes a window), 2,000 lights go in at least 48 batches and the image
/// still matches brute force.
#[test]
fn lights_past_the_binding_limit_go_in_windows() {
    let scene = builtin::stress(StressParams { lights: 2000, seed: 3, ..Default::default() });
    let settings = RenderSettings { cutoff: 0.0, tile_size: 16, max_light_bytes: Some(4096), ..Default::default() };
    let reference = render(&scene, brute(RenderSettings { max_light_bytes: None, ..settings }), 160, 90);
    let windowed = render(&scene, settings, 160, 90);
    assert!(windowed.info.batches >= 48, "{} batches for 2,000 lights in windows of ≤ 42", windowed.info.batches);
    let mut worst = 0.0f64;
    for (a, b) in windowed.hdr.pixels.iter().zip(&reference.hdr.pixels) {
        for c in 0..3 {
            worst = worst.max((a[c] - b[c]).abs() as f64 / (b[c].abs() as f64).max(1e-6));
        }
    }
    println!("light windows: {} batches, max relative difference to brute force {worst:.2e}", windowed.info.batches);
    assert!(worst <= 1e-5, "windowed lights differ from brute force by {worst:.2e}");
}

/// Coarse tiles shrink while the masks fit their budget: the fine pass walks
/// shorter lists. Never finer than twice the fine side, never coarser than `new`'s.
#[test]
fn coarse_tiles_follow_the_light_count() {
    use tilelight::low_level::binning::TileGrid;
    let coarse = |tile, lights| TileGrid::for_lights(1280, 720, tile, lights).coarse_size;
    assert_eq!(coarse(16, 65_536), 32, "65,536 lights: 920 coarse tiles × 2,048 words fit 4 Mi words");
    assert_eq!(coarse(8, 65_536), 32);
    assert_eq!(coarse(32, 100), 64, "at least twice the fine side");
    assert_eq!(coarse(16, 1_000_000), TileGrid::new(1280, 720, 16).coarse_size, "a million lights: 64 coarse tiles");
    for lights in [1, 1000, 100_000, 10_000_000] {
        let g = TileGrid::for_lights(1280, 720, 16, lights);
        let words = g.n_coarse() as u64 * lights.div_ceil(32) as u64;
        assert!(
            g.n_coarse() <= 64 || words <= tilelight::low_level::binning::MASK_WORDS_BUDGET,
            "{lights}: {words} words"
        );
    }
}
