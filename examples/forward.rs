//! A host's own forward pass shaded with tilelight's lights: after tilelight's
//! frame (cluster lists) the host draws a pane of its own — its shader pastes
//! `tilelight::light_lists_wgsl` and calls `tl_shade` per fragment, its pipeline
//! binds `Renderer::light_lists_bind_group` — depth-tested against the depth
//! tilelight handed back, in the same encoder. The pane's lit colour goes into
//! a target of f32 bits (exact, for tests/host_lights.rs, which checks it
//! against the ray tracer); `main` blends it over the HDR image on the CPU and
//! writes a PNG.
//!
//!     cargo run --release --example forward -- [out.png]

use anyhow::{Context, Result};
use glam::{DMat4, DVec3};
use tilelight::scene::{Instance, Material, Scene};
use tilelight::{builtin, Culling, GpuContext, RenderSettings, RenderTarget, Renderer, SpecularModel};

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The pane's lit colour as f32 bits, alpha 1 where drawn.
const LIT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;

/// What the host's pass draws and reads: the world → view and view → clip matrices
/// (tilelight's reversed Z), the pane's material (shared/types.wgsl's Material), its normal.
const HOST_WGSL: &str = "
struct Host { view: mat4x4<f32>, proj: mat4x4<f32>, normal: vec4<f32>, material: Material }
@group(0) @binding(0) var<uniform> host: Host;
struct Out { @builtin(position) clip: vec4<f32>, @location(0) view_pos: vec3<f32> }
@vertex fn vs(@location(0) world: vec3<f32>) -> Out {
    let v = host.view * vec4<f32>(world, 1.0);
    return Out(host.proj * v, v.xyz);
}
@fragment fn fs(in: Out) -> @location(0) vec4<u32> {
    var n = normalize((host.view * vec4<f32>(host.normal.xyz, 0.0)).xyz);
    if (dot(n, tl_view(in.view_pos)) < 0.0) { n = -n; }
    let c = tl_shade(vec2<u32>(in.clip.xy), in.view_pos, n, host.material);
    return vec4<u32>(bitcast<vec3<u32>>(c), 1u);
}";

/// The pane: a quad in world space between the camera and the lab, and its material.
pub fn pane() -> (Vec<[f32; 3]>, Material) {
    let corners = vec![[-1.6, 0.3, 3.0], [1.6, 0.3, 3.0], [1.6, 2.5, 4.2], [-1.6, 2.5, 4.2]];
    let mut m = Material::new("host glass", DVec3::new(0.25, 0.55, 0.85), DVec3::splat(0.6), 48.0);
    m.alpha = 0.45;
    (corners, m)
}

/// `scene` with the pane as an ordinary instance: what the ray tracer checks the host's pass against.
pub fn scene_with_pane(scene: &Scene) -> Scene {
    let mut scene = scene.clone();
    let (corners, m) = pane();
    let mesh = tilelight::scene::Mesh {
        name: "host pane".into(),
        positions: corners,
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    };
    scene.meshes.push(mesh);
    scene.materials.push(m);
    scene.instances.push(Instance {
        mesh: scene.meshes.len() - 1,
        material: scene.materials.len() - 1,
        transform: DMat4::IDENTITY,
    });
    scene
}

/// What the example made.
pub struct Output {
    pub hdr: tilelight::HdrImage,
    /// The host pass's lit colour per pixel (None where it drew nothing).
    pub lit: Vec<Option<[f32; 3]>>,
}

/// Renders `scene` with tilelight, then the host's pane with tilelight's lights, in one encoder.
pub fn run(ctx: &GpuContext, settings: RenderSettings, scene: &Scene, width: u32, height: u32) -> Result<Output> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    // Lists valid at every depth, not only at the opaque surfaces'.
    let settings = RenderSettings { culling: Culling::Clusters, ..settings };
    let mut renderer = Renderer::new(device, queue, settings)?;
    renderer.load_scene(scene)?;
    let texture = |format, usage, label| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let depth = texture(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT, "host depth");
    let lit = texture(LIT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC, "host lit pane");
    let (depth_view, lit_view) = (depth.create_view(&Default::default()), lit.create_view(&Default::default()));
    let target = RenderTarget::without_view(width, height).with_depth(&depth_view);

    // The host's pipeline: its own bind group 0, tilelight's lists at group 1.
    let source = format!("{}\n{HOST_WGSL}", tilelight::light_lists_wgsl(1, SpecularModel::BlinnPhong));
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host pane"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let host_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("host pane layout"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("host pane"),
        bind_group_layouts: &[Some(&host_layout), Some(renderer.light_lists_layout())],
        immediate_size: 0,
    });
    let attributes = wgpu::vertex_attr_array![0 => Float32x3];
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host pane"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: Default::default(),
        // tilelight's depth is reversed Z (1 at the near plane): nearer is greater.
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(LIT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let (corners, material) = pane();
    let quad: Vec<[f32; 3]> = [0, 1, 2, 0, 2, 3].iter().map(|&i| corners[i]).collect();
    let vertices = wgpu::util::DeviceExt::create_buffer_init(
        device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("host pane"),
            contents: bytemuck::cast_slice(&quad),
            usage: wgpu::BufferUsages::VERTEX,
        },
    );
    let e = |a: [f32; 3], b: [f32; 3]| DVec3::new((b[0] - a[0]) as f64, (b[1] - a[1]) as f64, (b[2] - a[2]) as f64);
    let normal = e(corners[0], corners[1]).cross(e(corners[0], corners[3])).normalize().as_vec3();
    let view = scene.camera.view_matrix().as_mat4();
    let proj = scene.camera.projection_matrix(width as f64 / height as f64).as_mat4();
    let ka = material.ka().as_vec3();
    let (kd, ks) = (material.diffuse.as_vec3(), material.specular.as_vec3());
    // Material: ka, shininess, kd, alpha, ks, pad, ks_tint, pad.
    let mut uniform: Vec<f32> = Vec::new();
    uniform.extend(view.to_cols_array());
    uniform.extend(proj.to_cols_array());
    uniform.extend([normal.x, normal.y, normal.z, 0.0]);
    uniform.extend([ka.x, ka.y, ka.z, material.shininess as f32, kd.x, kd.y, kd.z, material.alpha as f32]);
    uniform.extend([ks.x, ks.y, ks.z, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let host_buffer = wgpu::util::DeviceExt::create_buffer_init(
        device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("host pane"),
            contents: bytemuck::cast_slice(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        },
    );
    let host_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("host pane"),
        layout: &host_layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: host_buffer.as_entire_binding() }],
    });

    // One encoder: tilelight's frame, then the host's pass reading its lists.
    let mut encoder = device.create_command_encoder(&Default::default());
    renderer.prepare(scene, &target)?;
    renderer.encode(&mut encoder, &target)?;
    {
        let lists = renderer.light_lists_bind_group()?;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host pane pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &lit_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: None,
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &host_group, &[]);
        pass.set_bind_group(1, lists, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.draw(0..6, 0..1);
    }
    queue.submit([encoder.finish()]);
    let hdr = renderer.read_hdr()?;
    let bytes = tilelight::low_level::gpu::readback::read_texture(device, queue, &lit, 16)?;
    let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
    let lit = words
        .chunks_exact(4)
        .map(|p| (p[3] == 1).then(|| [f32::from_bits(p[0]), f32::from_bits(p[1]), f32::from_bits(p[2])]))
        .collect();
    Ok(Output { hdr, lit })
}

#[allow(dead_code)]
fn main() -> Result<()> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "forward.png".into());
    let ctx = GpuContext::new(&tilelight::AdapterRequest::from_env()).context("no adapter")?;
    let (w, h) = (640, 360);
    let o = run(&ctx, RenderSettings::default(), &builtin::lab(), w, h)?;
    let alpha = pane().1.alpha as f32;
    let image = image::RgbaImage::from_fn(w, h, |x, y| {
        let i = (y * w + x) as usize;
        let b = o.hdr.pixels[i];
        let c: [f32; 3] = match o.lit[i] {
            Some(l) => std::array::from_fn(|k| alpha * l[k] + (1.0 - alpha) * b[k]),
            None => [b[0], b[1], b[2]],
        };
        let s = |v: f32| (tilelight::tonemap::srgb_encode(v.clamp(0.0, 1.0) as f64) * 255.0).round() as u8;
        image::Rgba([s(c[0]), s(c[1]), s(c[2]), 255])
    });
    image.save(&out)?;
    let drawn = o.lit.iter().filter(|l| l.is_some()).count();
    println!(
        "adapter {}: the host's pane lit at {drawn} pixels with tilelight's lists; wrote {out}",
        ctx.adapter_name()
    );
    Ok(())
}
