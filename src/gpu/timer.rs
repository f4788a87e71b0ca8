//! GPU time per pass from timestamp queries: each pass of a frame takes the
//! next pair of queries; a frame with batches of lights times every batch's
//! passes and sums them by kind.
//!
//! Two ways back: [`Timer::read`] maps the last frame's copy and waits (the
//! host's explicit request), and every frame also copies its timestamps into
//! one of a few ring buffers that the host's submit maps
//! (`map_buffer_on_submit`), so [`Timer::collect`] hands a live host (a
//! window's title) a recent frame's times without ever waiting.

use crate::error::Result;
use crate::gpu::readback::{map_read, MapState};

/// Which sum a timed pass adds to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassKind {
    GpuLights,
    LightTransform,
    GBuffer,
    TileBounds,
    Binning,
    Lighting,
    Layers,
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
    /// The transparent layers: raster, lighting (all batches) and composite (0 without BLEND surfaces).
    pub layers_ms: f64,
    /// The output pass.
    pub output_ms: f64,
}

impl PassTimes {
    /// Each pass in frame order (the bench's `report::PASSES`).
    pub fn by_pass(&self) -> [f64; 8] {
        [
            self.gpu_lights_ms,
            self.transform_ms,
            self.gbuffer_ms,
            self.bounds_ms,
            self.binning_ms,
            self.lighting_ms,
            self.layers_ms,
            self.output_ms,
        ]
    }

    /// The sum of the passes.
    pub fn total_ms(&self) -> f64 {
        self.gpu_lights_ms
            + self.transform_ms
            + self.gbuffer_ms
            + self.bounds_ms
            + self.binning_ms
            + self.lighting_ms
            + self.layers_ms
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
            PassKind::Layers => &mut self.layers_ms,
            PassKind::Output => &mut self.output_ms,
        } += ms;
    }
}

/// Query pairs per frame; passes past this are not timed (a frame of more
/// than 60 batches of lights).
const PAIRS: u32 = 128;

/// Ring buffers of frames in flight: a frame that finds none free is not sampled.
const RING: usize = 4;

struct RingSlot {
    buffer: wgpu::Buffer,
    state: MapState,
    frame: u64,
    kinds: Vec<PassKind>,
}

pub struct Timer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
    /// The kinds of this frame's timed passes, in query-pair order.
    slots: Vec<PassKind>,
    /// Those of the frame whose results sit in `readback`.
    resolved: Vec<PassKind>,
    ring: Vec<RingSlot>,
    /// The newest frame's times that came back through the ring.
    latest: Option<(u64, PassTimes)>,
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
            ring: Vec::new(),
            latest: None,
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

    /// Records the copy of frame `frame`'s timestamps towards the readback buffer, and
    /// into a free ring buffer mapped once the host's submission is done.
    pub fn resolve(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, frame: u64) {
        let n = 2 * self.slots.len() as u32;
        if n > 0 {
            encoder.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
            encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, n as u64 * 8);
            let free = self.ring.iter().position(|s| s.state.is_free());
            let free = free.or_else(|| {
                (self.ring.len() < RING).then(|| {
                    self.ring.push(RingSlot {
                        buffer: device.create_buffer(&wgpu::BufferDescriptor {
                            label: Some("timestamp ring readback"),
                            size: 2 * PAIRS as u64 * 8,
                            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                            mapped_at_creation: false,
                        }),
                        state: MapState::default(),
                        frame: 0,
                        kinds: Vec::new(),
                    });
                    self.ring.len() - 1
                })
            });
            if let Some(i) = free {
                let s = &mut self.ring[i];
                encoder.copy_buffer_to_buffer(&self.resolve, 0, &s.buffer, 0, n as u64 * 8);
                s.frame = frame;
                s.kinds.clone_from(&self.slots);
                s.state.take();
                s.state.map_on_submit(encoder, &s.buffer, n as u64 * 8);
            }
        }
        self.resolved.clone_from(&self.slots);
    }

    fn times(&self, ts: &[u64], kinds: &[PassKind]) -> PassTimes {
        let mut times = PassTimes::default();
        for (i, kind) in kinds.iter().enumerate() {
            let ms = ts[2 * i + 1].saturating_sub(ts[2 * i]) as f64 * self.period_ns * 1e-6;
            times.add(*kind, ms);
        }
        times
    }

    /// The newest frame's times that have come back, with its frame number (never waits).
    /// A slot whose encoder was dropped unsubmitted stays pending; the others go on.
    pub fn collect(&mut self, device: &wgpu::Device) -> Option<(u64, PassTimes)> {
        if self.ring.iter().any(|s| s.state.is_pending()) {
            let _ = device.poll(wgpu::PollType::Poll);
        }
        for s in &self.ring {
            if let Some(bytes) = s.state.take_mapped(&s.buffer, 2 * s.kinds.len() as u64 * 8) {
                let t = self.times(&bytemuck::pod_collect_to_vec(&bytes), &s.kinds);
                if self.latest.is_none_or(|(f, _)| f < s.frame) {
                    self.latest = Some((s.frame, t));
                }
            }
        }
        self.latest
    }

    /// The pass times of the last resolved frame (blocks until it is done).
    pub fn read(&self, device: &wgpu::Device) -> Result<PassTimes> {
        let bytes = map_read(device, &self.readback)?;
        let ts: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(self.times(&ts, &self.resolved))
    }
}
