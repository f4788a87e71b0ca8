//! The renderer's side of lights written by a host's compute shaders
//! (`crate::light_set::gpu` has the record, the rules and the report): the
//! buffer, its validation constants each frame, and the report coming back.

use super::Renderer;
use crate::error::{Error, Result};
use crate::gpu::readback::read_buffer;
use crate::gpu::types::GpuLightParams;
use crate::light_set::gpu::{GpuLightReport, GPU_LIGHT_HEADER_BYTES, GPU_LIGHT_RECORD_BYTES, REPORT_WORDS};

/// The host-written records and what the validation pass needs beside them.
pub(super) struct GpuLightBuffers {
    pub host: wgpu::Buffer,
    pub capacity: u32,
    pub params: wgpu::Buffer,
    /// The validation's counts (cleared every frame, copied into the totals readback).
    pub report: wgpu::Buffer,
    /// The records' bytes on the renderer's budget.
    _charge: crate::gpu::budget::Charge,
}

impl Renderer {
    /// Lets a host's compute shaders write up to `capacity` point and spot
    /// lights straight into the GPU each frame, with no CPU round trip: the
    /// records go into [`Self::gpu_lights_buffer`] (layout in
    /// [`GPU_LIGHT_WGSL`](crate::GPU_LIGHT_WGSL) and docs/engine.md), the count
    /// in its first word. They are validated on the GPU every frame
    /// (bad records skipped and counted, intensities capped: see
    /// `crate::light_set::gpu`) and shaded after the CPU's lights. The whole
    /// frame is planned for the capacity (tile masks, batches, loops), so
    /// keep it near what the host writes. A new capacity makes a new, zeroed
    /// buffer (the host binds it again); 0 turns GPU-written lights off.
    /// A frame prepared before this call is dropped: prepare it again.
    pub fn enable_gpu_lights(&mut self, capacity: u32) -> Result<()> {
        self.check_lost("Renderer::enable_gpu_lights")?;
        // A frame prepared for the old buffer cannot be encoded with the new one: prepare it again.
        self.prepared = None;
        if capacity == 0 {
            self.gpu_lights = None;
            self.stale = true;
            return Ok(());
        }
        if self.gpu_lights.as_ref().is_some_and(|g| g.capacity == capacity) {
            return Ok(());
        }
        let limits = self.device.limits();
        let bytes = GPU_LIGHT_HEADER_BYTES + capacity as u64 * GPU_LIGHT_RECORD_BYTES;
        let most = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if bytes > most {
            return Err(Error::Unsupported(format!(
                "enable_gpu_lights({capacity}): the records need {bytes} bytes, but this device binds at most {most} \
                 bytes per storage buffer ({} lights)",
                (most - GPU_LIGHT_HEADER_BYTES) / GPU_LIGHT_RECORD_BYTES
            )));
        }
        self.budget.set_limit(self.settings.memory_budget);
        let old = self.gpu_lights.as_ref().map_or(0, |g| g.host.size());
        self.budget.check("GPU-written lights", old, bytes)?;
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let made = GpuLightBuffers {
            host: buffer("GPU-written lights", bytes, U::STORAGE | U::COPY_DST | U::COPY_SRC),
            capacity,
            params: buffer(
                "GPU-written lights' constants",
                std::mem::size_of::<GpuLightParams>() as u64,
                U::UNIFORM | U::COPY_DST,
            ),
            report: buffer(
                "GPU-written lights' report",
                REPORT_WORDS as u64 * 4,
                U::STORAGE | U::COPY_DST | U::COPY_SRC,
            ),
            _charge: self.budget.charge("GPU-written lights", bytes),
        };
        let oom = crate::gpu::scope::pop_now(oom);
        if let Some(e) = crate::gpu::scope::pop_now(validation).or(oom) {
            return Err(Error::Gpu { context: "Renderer::enable_gpu_lights", message: e.to_string() });
        }
        self.gpu_lights = Some(made);
        self.stale = true;
        Ok(())
    }

    /// The buffer a host's shaders write lights into (None until
    /// [`Self::enable_gpu_lights`]): 16 bytes whose first `u32` is the count,
    /// then the capacity's records of [`GpuLightRecord`](crate::GpuLightRecord).
    /// Usages STORAGE, COPY_DST and COPY_SRC: bind it in a compute pass, or write it with the queue.
    pub fn gpu_lights_buffer(&self) -> Option<&wgpu::Buffer> {
        self.gpu_lights.as_ref().map(|g| &g.host)
    }

    /// The GPU-written lights' capacity (0: off).
    pub fn gpu_light_capacity(&self) -> u32 {
        self.gpu_lights.as_ref().map_or(0, |g| g.capacity)
    }

    /// The newest validation report that has come back (never waits; a frame
    /// or more behind, like [`Self::list_totals`]).
    pub fn gpu_light_report(&mut self) -> Option<GpuLightReport> {
        self.take_totals();
        self.latest_gpu_report
    }

    /// The last frame's validation report, waiting for the GPU (its commands
    /// must have been submitted).
    pub fn read_gpu_light_report(&mut self) -> Result<GpuLightReport> {
        self.check_lost("Renderer::read_gpu_light_report")?;
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        let Some(capacity) = self.last_gpu_capacity else {
            return Err(Error::Readback("the last frame had no GPU-written lights".into()));
        };
        let _ = self.totals.wait_for(&self.device, info.frame);
        self.take_totals();
        if let Some(r) = self.latest_gpu_report.filter(|r| r.frame == info.frame) {
            return Ok(r);
        }
        // The mapping did not come back (see read_list_totals): the counts are still in their buffer.
        let Some(g) = self.gpu_lights.as_ref() else {
            return Err(Error::Readback("GPU-written lights were turned off since the last frame".into()));
        };
        let bytes = read_buffer(&self.device, &self.queue, &g.report, REPORT_WORDS as u64 * 4)?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        let r = GpuLightReport::from_words(info.frame, capacity, &words);
        self.latest_gpu_report = Some(r);
        Ok(r)
    }
}
