//! The list totals of each tiled frame, read back without waiting: a frame's
//! commands copy its per-batch totals (coarse entries, fine entries) into a
//! small `MAP_READ` buffer that the host's submit maps
//! (`map_buffer_on_submit`); a later frame's `prepare` polls without
//! blocking and takes whatever has arrived. So the capacities grow a frame
//! or more after the frame that needed them (that frame is still exact: the
//! lighting pass's overflow path), and nothing ever waits for the GPU except
//! an explicit [`Totals::wait_for`] (the host's request, like a readback).
//! A frame with GPU-written lights appends their validation report to its
//! slot (after the batches; a brute-force frame has no batches, only it), and
//! a `Culling::Auto` frame its depth-spread statistic after that, and a frame
//! with transparent layers the layer buffer's counters last.

use super::plan::{BatchTotals, FrameCapacities};
use crate::binning::AutoStatistic;
use crate::error::{Error, Result};
use crate::gpu::readback::MapState;
use crate::gpu::tiles::AUTO_STATS_BYTES;
use crate::light_set::gpu::{GpuLightReport, REPORT_WORDS};

/// Readbacks kept at most: frames in flight. A slot whose encoder was dropped
/// unsubmitted stays pending and is replaced once this many are.
const MAX_SLOTS: usize = 8;

struct Slot {
    buffer: wgpu::Buffer,
    state: MapState,
    frame: u64,
    caps: FrameCapacities,
    /// The GPU-written lights' capacity, when the slot carries their report.
    report: Option<u32>,
    /// The slot carries the auto culling statistic.
    auto: bool,
    /// The layer buffer's capacity (nodes), when the slot carries its counters.
    layers: Option<u64>,
}

/// Where a slot's parts lie: the batches' totals from 0, the report, the statistic,
/// the transparent layers' counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotLayout {
    pub report_offset: u64,
    pub auto_offset: u64,
    pub layers_offset: u64,
    pub bytes: u64,
}

/// Bytes of the layer buffer's header a slot carries (shaders/shared/layers.wgsl's words 0–3).
pub const LAYER_COUNTER_BYTES: u64 = crate::passes::layers::LAYER_HEADER as u64 * 4;

impl SlotLayout {
    pub fn new(caps: &FrameCapacities, report: Option<u32>, auto: bool, layers: bool) -> SlotLayout {
        let report_offset = caps.batches as u64 * 8;
        let auto_offset = report_offset + if report.is_some() { REPORT_WORDS as u64 * 4 } else { 0 };
        let layers_offset = auto_offset + if auto { AUTO_STATS_BYTES } else { 0 };
        let bytes = layers_offset + if layers { LAYER_COUNTER_BYTES } else { 0 };
        SlotLayout { report_offset, auto_offset, layers_offset, bytes: bytes.max(8) }
    }
}

/// One frame's totals as they came back.
#[derive(Clone, Debug, PartialEq)]
pub struct ArrivedTotals {
    pub frame: u64,
    pub caps: FrameCapacities,
    pub batches: Vec<BatchTotals>,
    pub report: Option<GpuLightReport>,
    pub auto: Option<AutoStatistic>,
    pub layers: Option<super::LayerTotals>,
}

#[derive(Default)]
pub struct Totals {
    slots: Vec<Slot>,
}

impl Totals {
    /// A readback buffer for frame `frame`'s totals (8 bytes a batch: coarse,
    /// fine; then the GPU-written lights' report when `report` gives their
    /// capacity, then the auto culling statistic when `auto`), which the frame's commands
    /// copy into ([`SlotLayout`]); [`Self::map_on_submit`] then schedules its mapping.
    pub fn slot(
        &mut self,
        device: &wgpu::Device,
        frame: u64,
        caps: FrameCapacities,
        report: Option<u32>,
        auto: bool,
        layers: Option<u64>,
    ) -> usize {
        let size = SlotLayout::new(&caps, report, auto, layers.is_some()).bytes;
        let free = self.slots.iter().position(|s| s.state.is_free() && s.buffer.size() >= size);
        let index = match free {
            Some(i) => i,
            None => {
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("list totals readback"),
                    size: size.next_power_of_two().max(64),
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                let slot = Slot { buffer, state: MapState::default(), frame, caps, report, auto, layers };
                if self.slots.len() < MAX_SLOTS {
                    self.slots.push(slot);
                    self.slots.len() - 1
                } else {
                    let oldest = (0..self.slots.len())
                        .filter(|&i| !self.slots[i].state.is_ready())
                        .min_by_key(|&i| self.slots[i].frame)
                        .unwrap_or(0);
                    self.slots[oldest] = slot;
                    oldest
                }
            }
        };
        let slot = &mut self.slots[index];
        slot.frame = frame;
        slot.caps = caps;
        slot.report = report;
        slot.auto = auto;
        slot.layers = layers;
        // Taken: not free until its mapping comes back.
        slot.state.take();
        index
    }

    pub fn buffer(&self, slot: usize) -> &wgpu::Buffer {
        &self.slots[slot].buffer
    }

    /// The slot is mapped once the host submits `encoder` and the GPU is done.
    pub fn map_on_submit(&self, slot: usize, encoder: &wgpu::CommandEncoder) {
        let s = &self.slots[slot];
        s.state.map_on_submit(encoder, &s.buffer, SlotLayout::new(&s.caps, s.report, s.auto, s.layers.is_some()).bytes);
    }

    /// The totals that have arrived since the last call, oldest frame first (never waits).
    pub fn collect(&mut self, device: &wgpu::Device) -> Vec<ArrivedTotals> {
        if self.slots.iter().any(|s| s.state.is_pending()) {
            let _ = device.poll(wgpu::PollType::Poll);
        }
        let mut out = Vec::new();
        for s in &mut self.slots {
            let layout = SlotLayout::new(&s.caps, s.report, s.auto, s.layers.is_some());
            if let Some(bytes) = s.state.take_mapped(&s.buffer, layout.bytes) {
                let n = s.caps.batches as usize;
                let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
                let batches = (0..n)
                    .map(|b| BatchTotals { coarse: words[2 * b] as u64, fine: words[2 * b + 1] as u64 })
                    .collect();
                let report = s.report.and_then(|capacity| {
                    let at = layout.report_offset as usize / 4;
                    let w = words.get(at..at + REPORT_WORDS)?;
                    Some(GpuLightReport::from_words(s.frame, capacity, w))
                });
                let auto =
                    s.auto.then(|| AutoStatistic::from_words(s.frame, &words[layout.auto_offset as usize / 4..]));
                let layers = s.layers.map(|capacity| {
                    super::LayerTotals::from_words(s.frame, capacity, &words[layout.layers_offset as usize / 4..])
                });
                out.push(ArrivedTotals { frame: s.frame, caps: s.caps, batches, report, auto, layers });
            }
        }
        out.sort_by_key(|t| t.frame);
        out
    }

    /// Whether frame `frame`'s totals are still on their way.
    pub fn pending(&self, frame: u64) -> bool {
        self.slots.iter().any(|s| s.frame == frame && s.state.is_pending())
    }

    /// Waits (blocking: the host asked) until frame `frame`'s totals can be
    /// collected; an error when its commands were never submitted.
    pub fn wait_for(&self, device: &wgpu::Device, frame: u64) -> Result<()> {
        if !self.pending(frame) {
            return Ok(());
        }
        // A mapping asked for at the submit may only be handled by the maintain after the one
        // that saw the submission finish: poll a second time before giving up.
        for _ in 0..2 {
            crate::gpu::readback::wait_for_gpu(device)?;
            if !self.pending(frame) {
                return Ok(());
            }
        }
        if self.pending(frame) {
            return Err(Error::Readback(format!(
                "frame {frame}'s list totals never came back: were its commands submitted?"
            )));
        }
        Ok(())
    }
}
