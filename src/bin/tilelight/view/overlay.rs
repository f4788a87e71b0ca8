//! The help overlay: its lines drawn once into an image with plotters' text
//! (the font the bench's plots use), uploaded as a texture and blended over
//! the top-left corner of the frame after tilelight's output pass, in the
//! frame's encoder. Without a font on the machine the help goes to the
//! terminal only.

use plotters::prelude::*;

const SHADER: &str = r#"
struct Rect { origin: vec2<f32>, size: vec2<f32> }
@group(0) @binding(0) var<uniform> rect: Rect;
@group(0) @binding(1) var text: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle over the viewport (the overlay's rectangle).
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0), 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(p.xy - rect.origin);
    return textureLoad(text, texel, 0);
}
"#;

pub struct Overlay {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    /// The text's texture and bind group, made on first use (None: no font).
    text: Option<Option<(wgpu::BindGroup, u32, u32)>>,
}

impl Overlay {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Overlay {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("view overlay"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let f = wgpu::ShaderStages::FRAGMENT;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view overlay"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: f,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: f,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("view overlay"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("view overlay"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view overlay rect"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Overlay { pipeline, layout, uniform, text: None }
    }

    fn make_text(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lines: &[&str],
    ) -> Option<(wgpu::BindGroup, u32, u32)> {
        let img = text_image(lines)?;
        let (w, h) = img.dimensions();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("view help text"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            texture.as_image_copy(),
            img.as_raw(),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        let view = texture.create_view(&Default::default());
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view overlay"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
            ],
        });
        Some((group, w, h))
    }

    /// Blends the help over the frame's top-left corner (clipped to a smaller frame).
    pub fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        (fw, fh): (u32, u32),
        lines: &[&str],
    ) {
        if self.text.is_none() {
            self.text = Some(self.make_text(device, queue, lines));
        }
        let Some(Some((group, w, h))) = &self.text else { return };
        let (x, y) = (8u32.min(fw - 1), 8u32.min(fh - 1));
        let (w, h) = ((*w).min(fw - x), (*h).min(fh - y));
        queue.write_buffer(&self.uniform, 0, bytemuck::cast_slice(&[x as f32, y as f32, w as f32, h as f32]));
        let mut pass = tilelight::low_level::passes::overlay_pass(encoder, "view help overlay", view);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.draw(0..3, 0..1);
    }
}

/// White text on a translucent dark box; None without a font.
fn text_image(lines: &[&str]) -> Option<image::RgbaImage> {
    if let Err(e) = tilelight::low_level::bench::plots::ensure_font() {
        eprintln!("no help overlay: {e}");
        return None;
    }
    let (line_h, pad) = (18u32, 8u32);
    let w = 10 * lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u32 + 2 * pad;
    let h = line_h * lines.len() as u32 + 2 * pad;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let style = ("sans-serif", 15).into_font().color(&WHITE);
        for (i, line) in lines.iter().enumerate() {
            root.draw(&Text::new(line.to_string(), (pad as i32, (pad + i as u32 * line_h) as i32), style.clone()))
                .ok()?;
        }
        root.present().ok()?;
    }
    // Coverage as alpha over a box three-quarters opaque.
    let mut img = image::RgbaImage::new(w, h);
    for (p, c) in img.pixels_mut().zip(rgb.chunks_exact(3)) {
        let v = c[0].max(c[1]).max(c[2]);
        *p = image::Rgba([v, v, v, v.max(190)]);
    }
    Some(img)
}
