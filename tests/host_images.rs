//! What a renderer hands back into the host's own views: the HDR image (f32
//! exactly, f16 within its precision, alpha = coverage), the depth (a host
//! pass drawn after tilelight with depth testing is hidden behind the
//! scene's surfaces), a viewport (pixels outside untouched), keep-background
//! (the host's pixels where no geometry covers), and no colour view at all.

mod common;

use common::gpu;
use glam::{DMat4, DVec4};
use tilelight::builtin;
use tilelight::headless::Offscreen;
use tilelight::low_level::gpu::readback::read_texture;
use tilelight::{Camera, DepthConvention, RenderSettings, RenderTarget, Renderer, Scene};

const W: u32 = 80;
const H: u32 = 48;
const MAGENTA: wgpu::Color = wgpu::Color { r: 1.0, g: 0.0, b: 1.0, a: 1.0 };

fn renderer(scene: &Scene) -> Renderer {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(scene).unwrap();
    r
}

/// The texture's f32 values: `channels` of 4 bytes (f32) or 2 (f16) a pixel.
fn floats(t: &Offscreen, channels: u32, bytes_per_channel: u32) -> Vec<f32> {
    let ctx = gpu();
    let bytes = read_texture(&ctx.device, &ctx.queue, &t.texture, channels * bytes_per_channel).unwrap();
    match bytes_per_channel {
        4 => bytemuck::pod_collect_to_vec(&bytes),
        _ => bytemuck::pod_collect_to_vec::<u8, u16>(&bytes).iter().map(|&h| half_to_f32(h)).collect(),
    }
}

/// IEEE binary16 → f32 (normal, subnormal, zero, infinity).
fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let (e, m) = (((h >> 10) & 0x1f) as i32, (h & 0x3ff) as f32);
    sign * match e {
        0 => m * 2f32.powi(-24),
        31 => f32::INFINITY,
        _ => (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

/// Fills a colour texture with `colour` (what a host drew before tilelight).
fn fill(t: &Offscreen, colour: wgpu::Color) {
    let ctx = gpu();
    let mut e = ctx.device.create_command_encoder(&Default::default());
    drop(e.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("host fill"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &t.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(colour), store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    }));
    ctx.queue.submit([e.finish()]);
}

#[test]
fn hdr_is_handed_back_in_f32_exactly_and_in_f16_within_its_precision() {
    let ctx = gpu();
    let scene = builtin::lab();
    let mut r = renderer(&scene);
    let colour = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let f32s = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba32Float);
    let f16s = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba16Float);
    r.render(&scene, &colour.target().with_hdr(&f32s.view)).unwrap();
    let want = r.read_hdr().unwrap();
    let gb = r.read_gbuffer().unwrap();
    let got = floats(&f32s, 4, 4);
    for (i, px) in want.pixels.iter().enumerate() {
        assert_eq!(&got[4 * i..4 * i + 3], &px[..3], "pixel {i}: f32 HDR differs from the readback");
        let coverage = if gb.material(i).is_some() { 1.0 } else { 0.0 };
        assert_eq!(got[4 * i + 3], coverage, "pixel {i}: alpha is coverage");
    }
    r.render(&scene, &colour.target().with_hdr(&f16s.view)).unwrap();
    let got = floats(&f16s, 4, 2);
    let mut worst = 0.0f32;
    for (i, px) in want.pixels.iter().enumerate() {
        for c in 0..3 {
            let err = (got[4 * i + c] - px[c]).abs();
            // Round to nearest: half a unit in the last of 11 bits, or the subnormal step.
            // One unit in the last of 11 bits (llvmpipe truncates; GPUs round to nearest, half that), or the subnormal step.
            let allowed = px[c].abs() * 2f32.powi(-10) + 2f32.powi(-24);
            worst = worst.max(err / allowed);
            assert!(err <= allowed, "pixel {i} channel {c}: f16 {} vs f32 {}", got[4 * i + c], px[c]);
        }
    }
    println!("f16 HDR: worst error {worst:.3} of its bound");
}

/// The lab through a host projection in `depth`'s convention, and the NDC
/// depth that convention gives view-space z.
fn host_camera(depth: DepthConvention) -> (Scene, impl Fn(f64) -> f64) {
    let mut scene = builtin::lab();
    let aspect = W as f64 / H as f64;
    let (fovy, n, f) = (0.9f64, 0.1, 60.0);
    // glam's perspective_rh (depth 0 at `a`, 1 at `b`); swapping near and far gives reversed Z.
    let perspective = |a: f64, b: f64| {
        let s = 1.0 / (fovy / 2.0).tan();
        DMat4::from_cols(
            DVec4::new(s / aspect, 0.0, 0.0, 0.0),
            DVec4::new(0.0, s, 0.0, 0.0),
            DVec4::new(0.0, 0.0, b / (a - b), -1.0),
            DVec4::new(0.0, 0.0, a * b / (a - b), 0.0),
        )
    };
    let proj = match depth {
        DepthConvention::Standard => perspective(n, f),
        DepthConvention::Reversed => perspective(f, n),
    };
    scene.camera = Camera::from_matrices(scene.camera.view_matrix(), proj, depth);
    let ndc = move |z: f64| {
        let c = proj * DVec4::new(0.0, 0.0, z, 1.0);
        c.z / c.w
    };
    (scene, ndc)
}

/// A host pipeline drawing one red full-screen triangle at NDC depth `z`, depth-tested with `compare`.
fn host_pass(colour: &Offscreen, depth: &Offscreen, z: f64, compare: wgpu::CompareFunction) {
    let ctx = gpu();
    let src = format!(
        "@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{
            let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
            return vec4<f32>(uv * 2.0 - 1.0, {z:.9}, 1.0);
        }}
        @fragment fn fs() -> @location(0) vec4<f32> {{ return vec4<f32>(1.0, 0.0, 0.0, 1.0); }}"
    );
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host pass"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host pass"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(false),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(colour.format.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let mut e = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = e.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &colour.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth.view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    }
    ctx.queue.submit([e.finish()]);
}

#[test]
fn a_host_pass_after_tilelight_is_hidden_behind_the_scene_in_either_convention() {
    let ctx = gpu();
    use tilelight::settings::{GBufferPrecision, Shading};
    let layouts = [
        ("full", RenderSettings::default()),
        ("compact", RenderSettings { gbuffer: GBufferPrecision::Compact, ..Default::default() }),
        // A Gouraud frame's position w holds the instance: coverage comes from the material slot.
        ("gouraud", RenderSettings { shading: Shading::Gouraud, ..Default::default() }),
    ];
    let cases = [
        (DepthConvention::Standard, wgpu::CompareFunction::Less, layouts[0]),
        (DepthConvention::Reversed, wgpu::CompareFunction::Greater, layouts[0]),
        (DepthConvention::Standard, wgpu::CompareFunction::Less, layouts[1]),
        (DepthConvention::Reversed, wgpu::CompareFunction::Greater, layouts[2]),
    ];
    for (convention, compare, (layout, settings)) in cases {
        let (scene, ndc) = host_camera(convention);
        let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        r.load_scene(&scene).unwrap();
        let convention = format!("{convention:?}, {layout}");
        let far = if convention.starts_with("Standard") { 1.0 } else { 0.0 };
        let colour = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
        let depth = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Depth32Float);
        r.render(&scene, &colour.target().with_depth(&depth.view)).unwrap();
        let before = colour.read_rgba8(&ctx.device, &ctx.queue).unwrap();
        let gb = r.read_gbuffer().unwrap();
        // The depth written is the host projection's at the G-buffer's z, the far plane's elsewhere.
        let written = floats(&depth, 1, 4);
        for (i, &d) in written.iter().enumerate() {
            let want = if gb.material(i).is_some() { ndc(gb.position(i)[2] as f64) } else { far };
            assert!((d as f64 - want).abs() < 1e-6, "{convention:?}: pixel {i}: depth {d} vs {want}");
        }
        // A wall at z = −9 in front of the far part of the scene: red where nothing of the scene is nearer.
        let wall = -9.0;
        host_pass(&colour, &depth, ndc(wall), compare);
        let after = colour.read_rgba8(&ctx.device, &ctx.queue).unwrap();
        let (mut hidden, mut shown) = (0, 0);
        for i in 0..(W * H) as usize {
            let (x, y) = (i as u32 % W, i as u32 / W);
            let red = after.get_pixel(x, y).0 == [255, 0, 0, 255];
            let z = gb.material(i).map(|_| gb.position(i)[2] as f64);
            match z {
                Some(z) if (z - wall).abs() < 1e-3 => {}
                Some(z) if z > wall => {
                    assert!(!red, "{convention:?}: ({x}, {y}) at z {z} is in front of the wall but the wall shows");
                    assert_eq!(after.get_pixel(x, y), before.get_pixel(x, y));
                    hidden += 1;
                }
                _ => {
                    assert!(red, "{convention:?}: ({x}, {y}) (z {z:?}) is behind the wall but the wall is hidden");
                    shown += 1;
                }
            }
        }
        println!("{convention:?}: wall hidden at {hidden} pixels, shown at {shown}");
        assert!(
            hidden > 200 && shown > 200,
            "{convention:?}: the wall cuts the scene ({hidden} hidden, {shown} shown)"
        );
    }
}

#[test]
fn a_viewport_leaves_the_rest_untouched_and_equals_a_frame_of_its_size() {
    let ctx = gpu();
    let scene = builtin::lab();
    let (vw, vh, vx, vy) = (48, 32, 23, 9);
    let mut r = renderer(&scene);
    let alone = Offscreen::new(&ctx.device, vw, vh, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &alone.target()).unwrap();
    let alone = alone.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let big = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let hdr = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba32Float);
    fill(&big, MAGENTA);
    r.render(&scene, &big.target().viewport(vx, vy, vw, vh).with_hdr(&hdr.view)).unwrap();
    let want_hdr = r.read_hdr().unwrap();
    let got = big.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let got_hdr = floats(&hdr, 4, 4);
    for (x, y, p) in got.enumerate_pixels() {
        let inside = (vx..vx + vw).contains(&x) && (vy..vy + vh).contains(&y);
        if inside {
            assert_eq!(p, alone.get_pixel(x - vx, y - vy), "({x}, {y}) differs from the frame of the viewport's size");
            let i = ((y - vy) * vw + (x - vx)) as usize;
            let j = (y * W + x) as usize;
            assert_eq!(&got_hdr[4 * j..4 * j + 4], &want_hdr.pixels[i][..], "({x}, {y}): HDR at the viewport");
        } else {
            assert_eq!(p.0, [255, 0, 255, 255], "({x}, {y}) outside the viewport was written");
            assert_eq!(&got_hdr[4 * (y * W + x) as usize..][..4], &[0.0; 4], "({x}, {y}): HDR outside the viewport");
        }
    }
    // A viewport past the view's edge is refused by name.
    let e = r.render(&scene, &big.target().viewport(40, 20, vw, vh)).unwrap_err().to_string();
    assert!(e.contains("does not fit"), "{e}");
}

#[test]
fn keep_background_leaves_the_hosts_pixels_and_no_view_skips_the_output() {
    let ctx = gpu();
    let mut scene = builtin::lab();
    // Look up so that some of the frame is sky.
    scene.camera.target.y += 3.0;
    let mut r = renderer(&scene);
    let plain = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(&scene, &plain.target()).unwrap();
    let plain = plain.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let gb = r.read_gbuffer().unwrap();
    let sky = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    fill(&sky, MAGENTA);
    r.render(&scene, &sky.target().keeping_background()).unwrap();
    let got = sky.read_rgba8(&ctx.device, &ctx.queue).unwrap();
    let mut kept = 0;
    for (i, (x, y, p)) in got.enumerate_pixels().enumerate() {
        if gb.material(i).is_some() {
            assert_eq!(p, plain.get_pixel(x, y), "({x}, {y}): a covered pixel differs");
        } else {
            assert_eq!(p.0, [255, 0, 255, 255], "({x}, {y}): the host's background was overwritten");
            kept += 1;
        }
    }
    assert!(kept > 100, "only {kept} sky pixels");
    // No colour view: the HDR alone, no output pass.
    let hdr = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba32Float);
    r.render(&scene, &RenderTarget::without_view(W, H).with_hdr(&hdr.view)).unwrap();
    let want = r.read_hdr().unwrap();
    let got = floats(&hdr, 4, 4);
    assert!(want.pixels.iter().enumerate().all(|(i, p)| got[4 * i..4 * i + 4] == p[..]));
    // A view of a format the handoff cannot write is refused.
    let wrong = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8Unorm);
    let e = r.render(&scene, &RenderTarget::without_view(W, H).with_hdr(&wrong.view)).unwrap_err().to_string();
    assert!(e.contains("HDR view is Rgba8Unorm"), "{e}");
}
