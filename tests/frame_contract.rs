//! The frame contract: tilelight records into the host's encoder and submits
//! nothing; several frames and all batches may share one submit; a lost
//! device is an error, never a panic. Each test checks what the host sees
//! (its target's pixels, the HDR image), not the renderer's own counters.

mod common;

use common::gpu;
use tilelight::builtin::{self, StressParams};
use tilelight::headless::Offscreen;
use tilelight::{AdapterRequest, Error, GpuContext, RenderSettings, Renderer};

const CLEAR: [u8; 4] = [255, 0, 255, 255];

/// A host pass after tilelight's: clears nothing, draws a 8×8 scissored quad of
/// magenta via a clear of its own attachment region (load + scissor draw is
/// not available without a pipeline, so the host clears a second texture and
/// copies it into a corner of the target).
fn host_corner(encoder: &mut wgpu::CommandEncoder, device: &wgpu::Device, target: &wgpu::Texture) -> wgpu::Texture {
    let corner = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host corner"),
        size: wgpu::Extent3d { width: 8, height: 8, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: target.format(),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = corner.create_view(&Default::default());
    let c = |v: u8| v as f64 / 255.0;
    drop(encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("host pass"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color { r: c(CLEAR[0]), g: c(CLEAR[1]), b: c(CLEAR[2]), a: 1.0 }),
                store: wgpu::StoreOp::Store,
            },
        })],
        ..Default::default()
    }));
    encoder.copy_texture_to_texture(corner.as_image_copy(), target.as_image_copy(), corner.size());
    corner
}

#[test]
fn the_host_submits_tilelight_and_its_own_pass_in_one_encoder() {
    let ctx = gpu();
    let scene = builtin::lab();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8Unorm);
    // The target starts black (a fresh texture): nothing of tilelight's may land before the submit.
    let before = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    r.prepare(&scene, &target.target()).unwrap();
    r.encode(&mut encoder, &target.target()).unwrap();
    let _corner = host_corner(&mut encoder, &ctx.device, &target.texture);
    let unsubmitted = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    assert_eq!(unsubmitted, before, "the target changed before the host submitted");
    ctx.queue.submit([encoder.finish()]);
    let after = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    assert_eq!(after.get_pixel(3, 3).0, CLEAR, "the host's pass is missing");
    // Outside the corner: tilelight's frame, the same as render() gives.
    let mut alone = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    alone.load_scene(&scene).unwrap();
    let other = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8Unorm);
    alone.render(&scene, &other.target()).unwrap();
    let reference = other.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let lit = (0..64).flat_map(|x| (8..36).map(move |y| (x, y))).filter(|&(x, y)| after.get_pixel(x, y).0[0] > 0);
    assert!(lit.count() > 100, "tilelight's frame is missing from the target");
    for (x, y) in (0..64).flat_map(|x| (8..36).map(move |y| (x, y))) {
        assert_eq!(after.get_pixel(x, y), reference.get_pixel(x, y), "pixel ({x}, {y})");
    }
}

/// All batches of a frame (a lowered list limit) and two frames (two views)
/// recorded before one submit: each equals the same frame rendered alone.
#[test]
fn two_frames_of_several_batches_share_one_submit() {
    let ctx = gpu();
    let mut scene = builtin::stress(StressParams { lights: 600, seed: 5, ..Default::default() });
    let settings = RenderSettings { max_list_bytes: Some(16 * 1024), tile_size: 16, ..Default::default() };
    let views = [scene.camera.eye, scene.camera.eye + glam::DVec3::new(2.0, 1.0, 0.0)];
    let (w, h) = (160, 90);
    let alone: Vec<_> = views
        .iter()
        .map(|&eye| {
            scene.camera.eye = eye;
            let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
            r.load_scene(&scene).unwrap();
            let t = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
            let info = r.render(&scene, &t.target()).unwrap();
            assert!(info.batches > 1, "the list limit should split the lights into batches");
            (t.read_rgba8(&ctx.device, &ctx.queue).unwrap(), r.read_hdr().unwrap().pixels)
        })
        .collect();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(&scene).unwrap();
    let targets = [0, 1].map(|_| Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb));
    // Warm up once so the lists fit (an overflowing frame is redone by render(), not by encode()).
    r.render(&scene, &targets[0].target()).unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    for (eye, t) in views.iter().zip(&targets) {
        scene.camera.eye = *eye;
        r.prepare(&scene, &t.target()).unwrap();
        r.encode(&mut encoder, &t.target()).unwrap();
    }
    ctx.queue.submit([encoder.finish()]);
    assert!(!r.read_list_totals().unwrap().overflowed);
    for (k, t) in targets.iter().enumerate() {
        assert!(t.read_rgba8(&ctx.device, &ctx.queue).unwrap() == alone[k].0, "view {k} differs from its frame alone");
    }
    assert!(r.read_hdr().unwrap().pixels == alone[1].1, "the last view's HDR image differs");
}

/// A host that records and submits many frames without ever waiting: the
/// staging buffers come back through the host's submits, not by blocking.
#[test]
fn frames_recorded_without_waiting_come_out_right() {
    let ctx = gpu();
    let mut scene = builtin::lab();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    for frame in 0..6 {
        scene.camera.eye.x = 0.2 * frame as f64;
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        r.prepare(&scene, &target.target()).unwrap();
        r.encode(&mut encoder, &target.target()).unwrap();
        ctx.queue.submit([encoder.finish()]);
    }
    let last = target.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let mut alone = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    alone.load_scene(&scene).unwrap();
    let other = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    alone.render(&scene, &other.target()).unwrap();
    assert!(last == other.read_rgba8(&ctx.device, &ctx.queue).unwrap(), "the sixth frame differs from itself alone");
    // encode without prepare is a named error, not a stale frame.
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    assert!(matches!(r.encode(&mut encoder, &target.target()), Err(Error::Target(_))));
}

#[test]
fn a_lost_device_is_an_error_and_a_new_device_works() {
    let ctx = GpuContext::new(&AdapterRequest::from_env()).expect("adapter");
    let scene = builtin::lab();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 32, 18, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    ctx.device.destroy();
    // wgpu reports the loss when the device is next polled (a host's event loop does).
    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
    let lost = |e: Error, call: &str| match e {
        Error::DeviceLost { call: c, .. } => assert_eq!(c, call),
        e => panic!("{call}: expected DeviceLost, got {e}"),
    };
    lost(r.render(&scene, &target.target()).unwrap_err(), "Renderer::prepare");
    lost(r.load_scene(&scene).unwrap_err(), "Renderer::load_scene");
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    lost(r.encode(&mut encoder, &target.target()).unwrap_err(), "Renderer::encode");
    lost(r.read_list_totals().unwrap_err(), "Renderer::read_list_totals");
    assert!(r.device_lost().is_some());
    drop(r);
    let fresh = GpuContext::new(&AdapterRequest::from_env()).expect("adapter");
    let mut r = Renderer::new(&fresh.device, &fresh.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&fresh.device, 32, 18, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap();
    assert!(target.read_rgba8(&fresh.device, &fresh.queue).unwrap().pixels().any(|p| p.0[0] > 0));
}

/// The sphere scene jumps from 8 lights to 100,000 in one frame: that frame
/// overflows every list and is shaded through the overflow path, and it and the
/// next frames equal, bit for bit, the frames of a renderer whose buffers were
/// already sized for 100,000 lights. The overflow is reported a frame late.
#[test]
fn a_jump_to_100k_lights_is_exact_from_its_first_frame() {
    use tilelight::builtin::SphereParams;
    let ctx = gpu();
    let few = builtin::sphere_lights(SphereParams { lights: 8, ..Default::default() });
    let many = builtin::sphere_lights(SphereParams { lights: 100_000, ..Default::default() });
    let (w, h) = (320, 180);
    let mut sized = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    sized.load_scene(&many).unwrap();
    let t_sized = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    // Sized: render until the lists fit.
    for _ in 0..6 {
        sized.render(&many, &t_sized.target()).unwrap();
        if !sized.read_list_totals().unwrap().overflowed {
            break;
        }
    }
    assert!(!sized.read_list_totals().unwrap().overflowed, "the sized renderer's lists never fit");
    let reference = sized.read_hdr().unwrap().pixels;

    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&few).unwrap();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&few, &target.target()).unwrap();
    r.read_list_totals().unwrap();
    let overflows_before = r.stats().list_overflows;
    r.load_scene(&many).unwrap();
    for k in 0..3 {
        r.render(&many, &target.target()).unwrap();
        let img = r.read_hdr().unwrap().pixels;
        let differing = img.iter().zip(&reference).filter(|(a, b)| a != b).count();
        let totals = r.read_list_totals().unwrap();
        println!("frame {k} after the jump: overflowed {}, {differing} pixels differ", totals.overflowed);
        if k == 0 {
            assert!(totals.overflowed, "the jump's first frame should overflow the lists sized for 8 lights");
        }
        assert_eq!(differing, 0, "frame {k} after the jump differs from the sized renderer's");
    }
    assert!(r.stats().list_overflows > overflows_before, "the overflow was not reported");

    // A host that reserves from the estimate before the jump's first frame: it fits, and the
    // estimate (an upper bound of tile lists) is not wildly above the need.
    let mut reserved = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    reserved.load_scene(&few).unwrap();
    reserved.render(&few, &target.target()).unwrap();
    reserved.load_scene(&many).unwrap();
    let (coarse, fine) = reserved.reserve_lists_for(&many, &target.target());
    reserved.render(&many, &target.target()).unwrap();
    let totals = reserved.read_list_totals().unwrap();
    println!(
        "reserved {coarse} coarse / {fine} fine entries for a first frame of {} / {}",
        totals.coarse_entries, totals.list_entries
    );
    assert!(!totals.overflowed, "the first frame after a reserve from the estimate overflowed");
    // Once the renderer's light set holds the scene's lights, the estimate counts them once.
    assert_eq!(reserved.reserve_lists_for(&many, &target.target()), (coarse, fine));
    assert!(fine as u64 >= totals.list_entries && coarse as u64 >= totals.coarse_entries);
    assert!(fine as u64 <= 3 * totals.list_entries.max(1), "the estimate is far above the need");
    assert_eq!(reserved.read_hdr().unwrap().pixels, reference, "the reserved first frame differs");
}

/// With the GPU kept busy by a host compute dispatch submitted just before,
/// preparing and encoding a tiled frame returns long before that work is done.
#[test]
fn prepare_and_encode_do_not_wait_for_a_busy_gpu() {
    let ctx = gpu();
    let scene = builtin::stress(StressParams { lights: 2000, seed: 3, ..Default::default() });
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, 160, 90, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &target.target()).unwrap(); // pipelines compiled, lists grown
    r.render(&scene, &target.target()).unwrap();
    let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
    // The host's busy work: every invocation spins 60,000 iterations.
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("busy"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var<storage, read_write> out: array<f32>;
             @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) g: vec3<u32>) {
                 var x = f32(g.x);
                 for (var i = 0u; i < 60000u; i++) { x = sin(x) * 1.0001 + 0.5; }
                 out[g.x] = x;
             }"
            .into(),
        ),
    });
    let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("busy"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    const MAX_GROUPS: u32 = 1024;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("busy out"),
        size: MAX_GROUPS as u64 * 64 * 4,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
    });
    let busy_work = |groups: u32| {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(groups, 1, 1);
        }
        encoder.finish()
    };
    // The busy work's length alone, measured first and doubled until it passes half a second
    // (machines differ: 64 workgroups took 0.46 s on one where they had taken more, 2026-12-18).
    // Measuring it together with our frame (until 2026-12-18) let a short dispatch behind a slow
    // frame pass for long, and one ended inside prepare + encode by chance (CI, 2026-12-18).
    let run_alone = |groups: u32| {
        let start = std::time::Instant::now();
        let index = ctx.queue.submit([busy_work(groups)]);
        let _ = ctx.device.poll(wgpu::PollType::Wait { submission_index: Some(index), timeout: None });
        start.elapsed()
    };
    let mut groups = 64u32;
    let alone = loop {
        let took = run_alone(groups);
        println!("{groups} workgroups of busy work alone: {took:.2?}");
        if took.as_secs_f64() > 0.5 {
            // The shorter of two: a first run's one-time costs would overstate it.
            break took.min(run_alone(groups));
        }
        assert!(groups < MAX_GROUPS, "{MAX_GROUPS} workgroups of busy work took only {took:.2?}");
        groups *= 2;
    };
    // lavapipe sometimes runs a submission inside `queue.submit` itself: the GPU is then idle
    // before prepare starts, which says nothing about waiting, so such a try is made again.
    // Tries where the GPU went idle inside prepare + encode, and they lasted about what the
    // busy work had left: what waiting looks like, or a prepare slowed by load that once.
    let mut outlasted = Vec::new();
    for attempt in 0..6 {
        let command_buffer = busy_work(groups);
        let busy_start = std::time::Instant::now();
        ctx.queue.submit([command_buffer]);
        let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = done.clone();
        ctx.queue.on_submitted_work_done(move || flag.store(true, std::sync::atomic::Ordering::Release));
        let _ = ctx.device.poll(wgpu::PollType::Poll);
        let busy_before_we_began = !done.load(std::sync::atomic::Ordering::Acquire);
        let t0 = std::time::Instant::now();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        r.prepare(&scene, &target.target()).unwrap();
        r.encode(&mut encoder, &target.target()).unwrap();
        let ours = t0.elapsed();
        // prepare polls the device (without waiting), so a finished busy dispatch would show here.
        let _ = ctx.device.poll(wgpu::PollType::Poll);
        let busy_when_we_returned = !done.load(std::sync::atomic::Ordering::Acquire);
        ctx.queue.submit([encoder.finish()]);
        let _ = ctx.device.poll(wgpu::PollType::wait_indefinitely());
        let began_after = t0 - busy_start;
        println!(
            "try {attempt}: prepare + encode {ours:.2?}, begun {began_after:.2?} after the busy work; \
             busy then: {busy_before_we_began}, after: {busy_when_we_returned}"
        );
        if !busy_before_we_began {
            continue;
        }
        if busy_when_we_returned {
            // No wall-clock bound on `ours` (one failed under load, 2026-12-17): that the busy work
            // was still running when encode returned shows that nothing in prepare or encode waited.
            return;
        }
        let left = alone.saturating_sub(began_after);
        if left < alone / 4 {
            continue; // most of it ran before prepare began (inside `queue.submit`, say)
        }
        // The busy work ended inside prepare + encode. Had they waited for it they would have
        // lasted about what its measured length leaves; far shorter means it ended there by
        // chance (or ran faster this time), which tests nothing: try again.
        if ours * 2 >= left {
            outlasted.push(format!("try {attempt}: {ours:.2?} with {left:.2?} of busy work left"));
        }
    }
    // Waiting makes every try outlast the busy work; load, one now and then.
    assert!(
        outlasted.len() < 2,
        "the GPU went idle inside prepare + encode, about when the busy work ({alone:.2?} alone) would end, \
         in {} of 6 tries: something waited ({})",
        outlasted.len(),
        outlasted.join("; ")
    );
    panic!(
        "in six tries the busy work always finished inside queue.submit, before prepare began, or inside \
         prepare + encode: nothing was tested"
    );
}
