//! Buffers that grow with the frame's needs.

/// A buffer that grows (doubling, capped at the device's storage-binding
/// limit so the whole buffer stays bindable) when a frame needs more room.
pub struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    pub buffer: wgpu::Buffer,
}

impl GrowBuffer {
    pub fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages, size: u64) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(256).next_multiple_of(4),
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        GrowBuffer { label, usage, buffer }
    }

    /// Makes room for `size` bytes (contents are lost when it grows); returns true when replaced.
    pub fn reserve(&mut self, device: &wgpu::Device, size: u64) -> bool {
        if size <= self.buffer.size() {
            return false;
        }
        let cap = device.limits().max_storage_buffer_binding_size;
        let size = size.next_power_of_two().min(cap).max(size);
        *self = GrowBuffer::new(device, self.label, self.usage, size);
        true
    }

    /// Writes `data`; returns true when the buffer had to be replaced.
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let grown = self.reserve(device, data.len() as u64);
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, data);
        }
        grown
    }

    pub fn size(&self) -> u64 {
        self.buffer.size()
    }
}
