//! GPU time per pass from timestamp queries: each pass of a frame takes the
//! next pair of queries; a frame with batches of lights times every batch's
//! passes and sums them by kind.

use crate::error::Result;
use crate::gpu::readback::map_read;

/// Which sum a timed pass adds to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassKind {
    GpuLights,
    LightTransform,
    GBuffer,
    TileBounds,
    Binning,
    Lighting,
    Output,
}

/// GPU time of each pass of the last frame, in milliseconds, from timestamp
/// queries; passes that did not run are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// The GPU-written lights' validation (0 without them).
    pub gpu_lights_ms: f64,
    /// The light transform (changed lights scattered in, every light to view space).
    pub transform_ms: f64,
    /// The G-buffer pass (or the Gouraud pass, which lights the vertices).
    pub gbuffer_ms: f64,
    /// The tile bounds pass.
    pub bounds_ms: f64,
    /// Coarse and fine binning with their scans, all batches.
    pub binning_ms: f64,
    /// The lighting pass, all batches and the overflow fix-up.
    pub lighting_ms: f64,
    /// The output pass.
    pub output_ms: f64,
}

impl PassTimes {
    /// The sum of the passes.
    pub fn total_ms(&self) -> f64 {
        self.gpu_lights_ms
            + self.transform_ms
            + self.gbuffer_ms
            + self.bounds_ms
            + self.binning_ms
            + self.lighting_ms
            + self.output_ms
    }

    fn add(&mut self, kind: PassKind, ms: f64) {
        *match kind {
            PassKind::GpuLights => &mut self.gpu_lights_ms,
            PassKind::LightTransform => &mut self.transform_ms,
            PassKind::GBuffer => &mut self.gbuffer_ms,
            PassKind::TileBounds => &mut self.bounds_ms,
            PassKind::Binning => &mut self.binning_ms,
            PassKind::Lighting => &mut self.lighting_ms,
            PassKind::Output => &mut self.output_ms,
        } += ms;
    }
}

/// Query pairs per frame; passes past this are not timed (a frame of more
/// than 60 batches of lights).
const PAIRS: u32 = 128;

pub struct Timer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
    /// The kinds of this frame's timed passes, in query-pair order.
    slots: Vec<PassKind>,
    /// Those of the frame whose results sit in `readback`.
    resolved: Vec<PassKind>,
}

impl Timer {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let size = 2 * PAIRS as u64 * 8;
        Some(Timer {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * PAIRS,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period() as f64,
            slots: Vec::new(),
            resolved: Vec::new(),
        })
    }

    pub fn begin_frame(&mut self) {
        self.slots.clear();
    }

    fn next(&mut self, kind: PassKind) -> Option<u32> {
        let i = self.slots.len() as u32;
        (i < PAIRS).then(|| {
            self.slots.push(kind);
            i
        })
    }

    pub fn render_writes(&mut self, kind: PassKind) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        let i = self.next(kind)?;
        Some(wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    pub fn compute_writes(&mut self, kind: PassKind) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let i = self.next(kind)?;
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    /// Records the copy of this frame's timestamps towards the readback buffer.
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder) {
        let n = 2 * self.slots.len() as u32;
        if n > 0 {
            encoder.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
            encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, n as u64 * 8);
        }
        self.resolved.clone_from(&self.slots);
    }

    /// The pass times of the last resolved frame (blocks until it is done).
    pub fn read(&self, device: &wgpu::Device) -> Result<PassTimes> {
        let bytes = map_read(device, &self.readback)?;
        let ts: &[u64] = bytemuck::cast_slice(&bytes);
        let mut times = PassTimes::default();
        for (i, kind) in self.resolved.iter().enumerate() {
            let ms = ts[2 * i + 1].saturating_sub(ts[2 * i]) as f64 * self.period_ns * 1e-6;
            times.add(*kind, ms);
        }
        Ok(times)
    }
}
