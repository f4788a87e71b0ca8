//! Buffers that grow with the frame's needs.

use super::budget::{Budget, Charge};
use super::target::SHRINK_AFTER_FRAMES;
use crate::error::Result;

/// A buffer that grows (doubling, capped at the device's storage-binding
/// limit so the whole buffer stays bindable) when a frame needs more room.
pub struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    pub buffer: wgpu::Buffer,
    /// Its bytes on the renderer's budget while it lives.
    _charge: Charge,
    /// Calls in a row that needed under a quarter of it (the shrink rule).
    small: u32,
}

impl GrowBuffer {
    pub fn new(
        device: &wgpu::Device,
        budget: &Budget,
        label: &'static str,
        usage: wgpu::BufferUsages,
        size: u64,
    ) -> Self {
        let size = size.max(256).next_multiple_of(4);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        GrowBuffer { label, usage, buffer, _charge: budget.charge(label, size), small: 0 }
    }

    /// Makes room for `size` bytes (contents are lost when it is replaced);
    /// returns true when replaced. Past the budget it is an error and the
    /// buffer stays. Called once a frame, it also shrinks: the renderer's one
    /// headroom rule (`gpu::target`), [`SHRINK_AFTER_FRAMES`] calls in a row
    /// under a quarter of its size and it is remade at the need (doubled), so
    /// the memory a big frame took comes back.
    pub fn reserve(&mut self, device: &wgpu::Device, budget: &Budget, size: u64) -> Result<bool> {
        if size <= self.buffer.size() {
            let held = self.buffer.size();
            self.small = if size * 4 < held && held > 256 { self.small + 1 } else { 0 };
            if self.small < SHRINK_AFTER_FRAMES {
                return Ok(false);
            }
            let smaller = size.max(1).next_power_of_two().max(256);
            *self = GrowBuffer::new(device, budget, self.label, self.usage, smaller);
            return Ok(true);
        }
        let cap = device.limits().max_storage_buffer_binding_size;
        let exact = size;
        let mut size = size.next_power_of_two().min(cap).max(size);
        if budget.check(self.label, self.buffer.size(), size.max(256).next_multiple_of(4)).is_err() {
            // Without the doubling's headroom, if that fits.
            size = exact;
            budget.check(self.label, self.buffer.size(), size.max(256).next_multiple_of(4))?;
        }
        *self = GrowBuffer::new(device, budget, self.label, self.usage, size);
        Ok(true)
    }

    /// Remakes it at `size` (doubled) at once when that is under a quarter of
    /// it, for a need already known to have stayed small; returns true when replaced.
    pub fn shrink_to(&mut self, device: &wgpu::Device, budget: &Budget, size: u64) -> bool {
        let smaller = size.max(1).next_power_of_two().max(256);
        if size * 4 >= self.buffer.size() || smaller >= self.buffer.size() {
            return false;
        }
        *self = GrowBuffer::new(device, budget, self.label, self.usage, smaller);
        true
    }

    pub fn size(&self) -> u64 {
        self.buffer.size()
    }
}
