//! The buffers of the tiled path: tile bounds, coarse masks and lists, fine
//! counts and lists, the culling records, and the totals read back to catch
//! an overflow. Sized for a tile grid, a batch size and two list capacities;
//! they only grow, so a steady frame reuses them as they are.

use super::buffer::GrowBuffer;
use crate::binning::TileGrid;
use crate::gpu::types::*;

/// Totals per batch in the readback: coarse entries, fine entries.
pub const TOTALS_PER_BATCH: u64 = 2;

pub struct TileBuffers {
    pub grid: TileGrid,
    /// Mask words per coarse tile: ceil(lights per batch / 32).
    pub n_chunks: u32,
    /// Entries the coarse and fine lists hold after their headers.
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
    pub params: wgpu::Buffer,
    pub cull: GrowBuffer,
    /// Bytes of `cull` bound at a time (None: all of it).
    pub cull_window: Option<u64>,
    pub fine_bounds: GrowBuffer,
    pub coarse_bounds: GrowBuffer,
    pub masks: GrowBuffer,
    pub mask_offsets: GrowBuffer,
    pub coarse_lists: GrowBuffer,
    pub fine_counts: GrowBuffer,
    pub fine_lists: GrowBuffer,
    pub totals: wgpu::Buffer,
    pub max_batches: u32,
}

/// What a frame needs of the tile buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileNeeds {
    pub grid: TileGrid,
    pub lights: u32,
    pub n_chunks: u32,
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
    /// The most entries a list may hold (the binding limit or `max_list_bytes`):
    /// a buffer that grew past it by doubling is not used beyond it.
    pub coarse_limit: u32,
    pub fine_limit: u32,
    pub batches: u32,
}

fn totals_buffer(device: &wgpu::Device, batches: u32) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("binning totals readback"),
        size: batches as u64 * TOTALS_PER_BATCH * 4,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

impl TileBuffers {
    pub fn new(device: &wgpu::Device) -> Self {
        let s = wgpu::BufferUsages::STORAGE;
        let src = s | wgpu::BufferUsages::COPY_SRC;
        TileBuffers {
            grid: TileGrid::default(),
            n_chunks: 0,
            coarse_capacity: 0,
            fine_capacity: 0,
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("binning params"),
                size: std::mem::size_of::<GpuBinParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            cull: GrowBuffer::new(device, "culling records", s, 256),
            cull_window: None,
            fine_bounds: GrowBuffer::new(device, "fine tile bounds", src, 256),
            coarse_bounds: GrowBuffer::new(device, "coarse tile bounds", s, 256),
            masks: GrowBuffer::new(device, "coarse masks", s, 256),
            mask_offsets: GrowBuffer::new(device, "coarse mask offsets", src, 256),
            coarse_lists: GrowBuffer::new(device, "coarse lists", src, 256),
            fine_counts: GrowBuffer::new(device, "fine counts", s, 256),
            fine_lists: GrowBuffer::new(device, "fine lists", src, 256),
            totals: totals_buffer(device, 1),
            max_batches: 1,
        }
    }

    /// Grows what `needs` asks for; returns true when a buffer was replaced
    /// (bind groups that name them must be remade).
    pub fn ensure(&mut self, device: &wgpu::Device, needs: &TileNeeds) -> bool {
        let g = &needs.grid;
        let mut changed = self.grid != *g || self.n_chunks != needs.n_chunks;
        self.grid = *g;
        self.n_chunks = needs.n_chunks;
        let words = g.n_coarse() as u64 * needs.n_chunks as u64;
        let bounds = std::mem::size_of::<GpuTileBounds>() as u64;
        changed |= self.cull.reserve(device, needs.lights as u64 * std::mem::size_of::<GpuCullLight>() as u64);
        changed |= self.fine_bounds.reserve(device, g.n_tiles() as u64 * bounds);
        changed |= self.coarse_bounds.reserve(device, g.n_coarse() as u64 * bounds);
        changed |= self.masks.reserve(device, words.max(1) * 4);
        changed |= self.mask_offsets.reserve(device, (words + 1) * 4);
        changed |= self.fine_counts.reserve(device, g.n_tiles() as u64 * 4);
        let coarse_bytes = (g.n_coarse() as u64 + 1 + needs.coarse_capacity as u64) * 4;
        let fine_bytes = (g.n_tiles() as u64 + 1 + needs.fine_capacity as u64) * 4;
        changed |= self.coarse_lists.reserve(device, coarse_bytes);
        changed |= self.fine_lists.reserve(device, fine_bytes);
        // What the buffers hold after growth (doubling may give more room than asked).
        self.coarse_capacity =
            (self.coarse_lists.size() / 4 - g.n_coarse() as u64 - 1).min(needs.coarse_limit as u64) as u32;
        self.fine_capacity = (self.fine_lists.size() / 4 - g.n_tiles() as u64 - 1).min(needs.fine_limit as u64) as u32;
        if needs.batches > self.max_batches {
            self.max_batches = needs.batches.next_power_of_two();
            self.totals = totals_buffer(device, self.max_batches);
        }
        changed
    }

    /// Bytes of GPU memory the tiled path holds (lists, masks, bounds, records).
    pub fn bytes(&self) -> u64 {
        [
            &self.cull,
            &self.fine_bounds,
            &self.coarse_bounds,
            &self.masks,
            &self.mask_offsets,
            &self.coarse_lists,
            &self.fine_counts,
            &self.fine_lists,
        ]
        .iter()
        .map(|b| b.size())
        .sum()
    }
}
