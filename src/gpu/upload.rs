//! Staging memory for the per-frame uploads that lives across frames.
//!
//! `queue.write_buffer` (and `write_buffer_with`) stage every call in a new
//! allocation that is freed once the GPU has copied it: at a million lights
//! that is 144 MB of fresh pages a frame, and on lavapipe (where staging is
//! ordinary host memory) the kernel faults and zeroes each page on first
//! touch. A plain C probe on this machine (2026-12-14) wrote 144 MB in 70–87 ms
//! into a fresh mapping against 18–21 ms into pages already touched. And a
//! `write_buffer` lands at the start of the host's next submit, so two frames
//! recorded before one submit would both see the second's data. So a frame
//! writes into one of a few mapped `MAP_WRITE` buffers that it keeps, its
//! commands copy from there in the host's encoder, and the encoder maps the
//! buffer again once the host submits it (`map_buffer_on_submit`): the ring
//! learns that the GPU is done with a buffer without ever waiting for it.
//! Where every buffer is still in flight the ring makes another rather than
//! wait (at most `MAX_SLOTS`; past that the smallest is dropped, and wgpu
//! keeps it alive until the GPU is done with it).

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

use super::budget::{Budget, Charge};
use super::target::SHRINK_AFTER_FRAMES;
use crate::error::{Error, Result};

const IDLE: u8 = 0;
const PENDING: u8 = 1;
const READY: u8 = 2;

/// Buffers a ring holds at most: frames in flight, one being written, and a
/// spare for a host that records two frames before one submit.
const MAX_SLOTS: usize = 4;

struct Slot {
    buffer: wgpu::Buffer,
    state: Arc<AtomicU8>,
    /// Its bytes on the renderer's budget while it lives.
    _charge: Charge,
}

impl Slot {
    fn state(&self) -> u8 {
        self.state.load(Ordering::Acquire)
    }

    /// Asks for the buffer mapped again (it is unmapped and may still be read by the GPU).
    fn request_map(&self) {
        self.state.store(PENDING, Ordering::Release);
        let state = self.state.clone();
        self.buffer.map_async(wgpu::MapMode::Write, .., move |r| {
            state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
        });
    }
}

/// A ring of persistently reused staging buffers (see the module docs).
pub struct UploadRing {
    label: &'static str,
    slots: Vec<Slot>,
    /// The slot this frame wrote (unmapped, the source of its copies).
    current: Option<usize>,
    /// Frames in a row with a slot over four times the need ([`Self::trim`]).
    small: u32,
}

impl UploadRing {
    /// Once a frame, with what it stages (0: nothing): the renderer's one
    /// headroom rule (`gpu::target`) — slots over four times the need
    /// [`SHRINK_AFTER_FRAMES`] frames in a row are dropped once the GPU is done
    /// with them; a slot still in flight goes on a later frame. A need under
    /// 4 KiB (nothing staged included) counts as 4 KiB, so slots of 16 KiB or
    /// less stay: a small frame's next change, or the resend after a buffer
    /// shrank, then needs no new slot under a budget. (With a 64 KiB floor the
    /// soak ended with four slots of 57–165 KB kept, 0.39 MiB against a
    /// 2.3 MiB baseline.) Before this frame's `acquire`.
    pub fn trim(&mut self, need: u64) {
        let big = |s: &Slot| s.buffer.size() > 4 * need.max(1 << 12);
        self.small = if self.slots.iter().any(big) { self.small + 1 } else { 0 };
        if self.small >= SHRINK_AFTER_FRAMES {
            let before = self.slots.len();
            // READY: mapped again after the GPU read it; IDLE: staged by a frame never encoded.
            self.slots.retain(|s| !(big(s) && matches!(s.state(), READY | IDLE)));
            if self.slots.len() != before {
                // The indices moved; this frame has not acquired yet.
                self.current = None;
            }
        }
    }

    pub fn new(label: &'static str) -> Self {
        UploadRing { label, slots: Vec::new(), current: None, small: 0 }
    }

    /// A mapped buffer of at least `size` bytes for this frame. Never waits
    /// for the GPU: a ring whose buffers are all in flight makes another.
    pub fn acquire(&mut self, device: &wgpu::Device, budget: &Budget, size: u64) -> Result<&wgpu::Buffer> {
        let size = size.max(4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        let max = device.limits().max_buffer_size;
        if size > max {
            return Err(Error::Unsupported(format!(
                "the {} need {size} bytes of staging memory, but the device's max_buffer_size is {max}",
                self.label
            )));
        }
        // A frame that failed after writing, or was prepared again before it was
        // encoded, never used its buffer: map it again.
        self.current = None;
        for s in self.slots.iter().filter(|s| s.state() == IDLE) {
            s.request_map();
        }
        let fits = |s: &Slot| s.buffer.size() >= size;
        let ready = |slots: &[Slot]| slots.iter().position(|s| fits(s) && s.state() == READY);
        let mut found = ready(&self.slots);
        if found.is_none() && self.slots.iter().any(|s| s.state() == PENDING) {
            // Runs the callbacks of mappings the GPU has finished; does not wait.
            let _ = device.poll(wgpu::PollType::Poll);
            found = ready(&self.slots);
        }
        let index = match found {
            Some(i) => i,
            None => {
                // Room to grow by a quarter, so a slowly growing light count does not remake it every frame.
                let grown = (size + size / 4).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT).min(max);
                // A full ring replaces the smallest slot not ready (a buffer the GPU still reads stays
                // alive until it is done), else slot 0: that one's bytes come back.
                let victim = (self.slots.len() >= MAX_SLOTS).then(|| {
                    (0..self.slots.len())
                        .filter(|&i| self.slots[i].state() != READY)
                        .min_by_key(|&i| self.slots[i].buffer.size())
                        .unwrap_or(0)
                });
                budget.check(self.label, victim.map_or(0, |i| self.slots[i].buffer.size()), grown)?;
                let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(self.label),
                    size: grown,
                    usage: wgpu::BufferUsages::MAP_WRITE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: true,
                });
                let slot =
                    Slot { buffer, state: Arc::new(AtomicU8::new(READY)), _charge: budget.charge(self.label, grown) };
                match victim {
                    None => {
                        self.slots.push(slot);
                        self.slots.len() - 1
                    }
                    Some(i) => {
                        self.slots[i] = slot;
                        i
                    }
                }
            }
        };
        self.current = Some(index);
        Ok(&self.slots[index].buffer)
    }

    /// Ends the frame's writing: unmaps its buffer, which its copies then read.
    pub fn unmap(&mut self) {
        // A frame that acquired nothing leaves an earlier, unmapped buffer current: nothing to do.
        if let Some(i) = self.current.filter(|&i| self.slots[i].state() == READY) {
            self.slots[i].buffer.unmap();
            self.slots[i].state.store(IDLE, Ordering::Release);
        }
    }

    /// The buffer this frame wrote and unmapped (the source of its copies).
    pub fn current(&self) -> Option<&wgpu::Buffer> {
        self.current.map(|i| &self.slots[i].buffer)
    }

    /// After this frame's copies are recorded into the host's `encoder`: the
    /// buffer is mapped again once the host submits it and the GPU is done
    /// (an encoder dropped unsubmitted leaves it pending; it is then replaced).
    pub fn recall_on_submit(&mut self, encoder: &wgpu::CommandEncoder) {
        if let Some(i) = self.current.take() {
            let slot = &self.slots[i];
            slot.state.store(PENDING, Ordering::Release);
            let state = slot.state.clone();
            encoder.map_buffer_on_submit(&slot.buffer, wgpu::MapMode::Write, .., move |r| {
                state.store(if r.is_ok() { READY } else { IDLE }, Ordering::Release);
            });
        }
    }

    /// Staging memory held (bytes).
    pub fn bytes(&self) -> u64 {
        self.slots.iter().map(|s| s.buffer.size()).sum()
    }
}
