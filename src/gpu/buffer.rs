//! Buffers that grow with the frame's needs.

use super::budget::{Budget, Charge};
use crate::error::Result;

/// A buffer that grows (doubling, capped at the device's storage-binding
/// limit so the whole buffer stays bindable) when a frame needs more room.
pub struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    pub buffer: wgpu::Buffer,
    /// Its bytes on the renderer's budget while it lives.
    _charge: Charge,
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
        GrowBuffer { label, usage, buffer, _charge: budget.charge(size) }
    }

    /// Makes room for `size` bytes (contents are lost when it grows); returns
    /// true when replaced. Past the budget it is an error and the buffer stays.
    pub fn reserve(&mut self, device: &wgpu::Device, budget: &Budget, size: u64) -> Result<bool> {
        if size <= self.buffer.size() {
            return Ok(false);
        }
        let cap = device.limits().max_storage_buffer_binding_size;
        let size = size.next_power_of_two().min(cap).max(size);
        budget.check(self.label, self.buffer.size(), size.max(256).next_multiple_of(4))?;
        *self = GrowBuffer::new(device, budget, self.label, self.usage, size);
        Ok(true)
    }

    pub fn size(&self) -> u64 {
        self.buffer.size()
    }
}
