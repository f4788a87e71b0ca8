//! Runs the WGSL lighting functions on explicit inputs (shaders/probe.wgsl):
//! test support, so degenerate values (d = 0, L = −V, 0⁰, inner = outer,
//! c = 0) are checked on exactly the inputs the CPU reference sees.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::gpu::readback::map_read;
use crate::gpu::types::{GpuLight, GpuMaterial};
use crate::reference::SurfaceMaterial;
use crate::shader::SpecularModel;
use crate::view_lights::ViewLight;

/// Keep in sync with `ProbeCase` in shaders/probe.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuProbeCase {
    pub p: [f32; 3],
    pub ortho: u32,
    pub n: [f32; 3],
    pub _pad0: u32,
    pub light: GpuLight,
    pub material: GpuMaterial,
}

const _: () = assert!(std::mem::size_of::<GpuProbeCase>() == 192);

/// One light at one surface point, in view space.
#[derive(Clone, Debug)]
pub struct ProbeCase {
    pub p: DVec3,
    pub n: DVec3,
    pub ortho: bool,
    pub light: ViewLight,
    pub material: SurfaceMaterial,
}

fn round3(v: DVec3) -> DVec3 {
    v.as_vec3().as_dvec3()
}

impl ProbeCase {
    /// The case with every input rounded to f32, as the GPU sees it: give
    /// this to the CPU reference so both evaluate the same numbers.
    pub fn rounded(&self) -> ProbeCase {
        let mut c = self.clone();
        c.p = round3(c.p);
        c.n = round3(c.n);
        let g = self.light.to_gpu();
        c.light.position = Vec3::from(g.position).as_dvec3();
        c.light.to_light = Vec3::from(g.to_light).as_dvec3();
        c.light.ambient = Vec3::from(g.ambient).as_dvec3();
        c.light.diffuse = Vec3::from(g.diffuse).as_dvec3();
        c.light.specular = Vec3::from(g.specular).as_dvec3();
        c.light.attenuation = crate::scene::Attenuation::new(g.c0 as f64, g.c1 as f64, g.c2 as f64);
        c.light.range = (g.inv_range > 0.0).then(|| 1.0 / g.inv_range as f64);
        c.light.cos_inner = g.cos_inner as f64;
        c.light.cos_outer = g.cos_outer as f64;
        c.material = SurfaceMaterial {
            ka: round3(c.material.ka),
            kd: round3(c.material.kd),
            ks: round3(c.material.ks),
            shininess: c.material.shininess as f32 as f64,
        };
        c
    }

    fn to_gpu(&self) -> GpuProbeCase {
        let f3 = |v: DVec3| v.as_vec3().to_array();
        GpuProbeCase {
            p: f3(self.p),
            ortho: self.ortho as u32,
            n: f3(self.n),
            _pad0: 0,
            light: self.light.to_gpu(),
            material: GpuMaterial {
                ka: f3(self.material.ka),
                shininess: self.material.shininess as f32,
                kd: f3(self.material.kd),
                alpha: 1.0,
                ks: f3(self.material.ks),
                _pad1: 0.0,
                ks_tint: [0.0; 3],
                _pad2: 0.0,
            },
        }
    }
}

/// Evaluates every case on the GPU; returns each light's contribution.
pub fn run(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    cases: &[ProbeCase],
    model: SpecularModel,
) -> Result<Vec<[f32; 3]>> {
    if cases.is_empty() {
        return Ok(Vec::new());
    }
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let mut defines = vec!["HAS_SPOT"];
    if model == SpecularModel::Phong {
        defines.push("PHONG");
    }
    let module = crate::passes::shader_module(device, "probe.wgsl", &defines)?;
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("probe pipeline"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let gpu_cases: Vec<GpuProbeCase> = cases.iter().map(ProbeCase::to_gpu).collect();
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("probe cases"),
        contents: bytemuck::cast_slice(&gpu_cases),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = cases.len() as u64 * 16;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe results"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe bind group"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("probe") });
    {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("probe pass"), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
    queue.submit([encoder.finish()]);
    if let Some(e) = crate::gpu::scope::pop_now(scope) {
        return Err(Error::Gpu { context: "probe", message: e.to_string() });
    }
    let bytes = map_read(device, &readback)?;
    let v: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes);
    Ok(v.into_iter().map(|c| [c[0], c[1], c[2]]).collect())
}
