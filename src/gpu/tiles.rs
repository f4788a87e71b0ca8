//! The buffers of the tiled path: tile bounds, coarse masks and lists, fine
//! counts and lists, the culling records, and the totals read back to catch
//! an overflow. Sized for a tile grid, a batch size and two list capacities;
//! they grow at once and shrink by the renderer's one headroom rule
//! (`GrowBuffer::reserve`), so a steady frame reuses them as they are. The fine list
//! buffer also holds the lighting pass's overflow data after the lists
//! ([`ListLayout`]).

use super::budget::Budget;
use super::buffer::GrowBuffer;
use crate::error::Result;
use crate::gpu::types::*;
use crate::tile_grid::TileGrid;

/// Words of a fine tile's bounds (`GpuTileBounds`) and of a culling record (`GpuCullLight`).
pub const BOUNDS_WORDS: u64 = 16;
pub const CULL_WORDS: u64 = 12;

/// Where each part of the fine list buffer starts (u32 indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ListLayout {
    /// The fine lists: `n_tiles + 1` offsets, then `fine_capacity` entries.
    pub fine_capacity: u32,
    pub bounds_base: u32,
    pub mask_base: u32,
    pub cull_base: u32,
    /// Words in all.
    pub words: u64,
}

/// Words the overflow path needs for a batch of `per_batch` lights.
pub fn overflow_words(grid: &TileGrid, per_batch: u32) -> u64 {
    grid.n_cells() as u64 * BOUNDS_WORDS
        + grid.n_coarse() as u64 * per_batch.div_ceil(32) as u64
        + per_batch as u64 * CULL_WORDS
}

impl ListLayout {
    pub fn new(grid: &TileGrid, per_batch: u32, fine_capacity: u32) -> Self {
        let bounds_base = grid.n_cells() as u64 + 1 + fine_capacity as u64;
        let mask_base = bounds_base + grid.n_cells() as u64 * BOUNDS_WORDS;
        let cull_base = mask_base + grid.n_coarse() as u64 * per_batch.div_ceil(32) as u64;
        let words = cull_base + per_batch as u64 * CULL_WORDS;
        ListLayout {
            fine_capacity,
            bounds_base: bounds_base as u32,
            mask_base: mask_base as u32,
            cull_base: cull_base as u32,
            words,
        }
    }
}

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
    /// Set bits per block of [`COARSE_BLOCK`] mask words, and their exclusive scan
    /// (one more word: the coarse lists' total, which the CPU reads back).
    pub block_counts: GrowBuffer,
    pub block_offsets: GrowBuffer,
    pub coarse_lists: GrowBuffer,
    pub fine_counts: GrowBuffer,
    pub fine_lists: GrowBuffer,
    /// Where the fine lists' buffer holds what (for the batch size of `ensure`).
    pub layout: ListLayout,
    /// The lighting overflow fix-up's indirect dispatch size, written by binning.
    pub overflow_args: wgpu::Buffer,
    /// `Culling::Auto`'s statistic, summed by the tile-bounds pass: occupied slices ×
    /// pixels as a 64-bit sum (low word, high word), then the covered pixels.
    pub auto_stats: wgpu::Buffer,
}

/// Bytes of [`TileBuffers::auto_stats`].
pub const AUTO_STATS_BYTES: u64 = 12;

/// Mask words a thread of coarse binning's `block_sums` and `fill` walks
/// (shaders/bin_coarse.wgsl; `COARSE_BLOCK` in shared/types.wgsl, tests/shaders.rs
/// checks the two agree).
pub const COARSE_BLOCK: u32 = 1024;

/// What a frame needs of the tile buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileNeeds {
    pub grid: TileGrid,
    pub lights: u32,
    /// Lights per batch: the masks hold ceil(per_batch / 32) words a coarse tile.
    pub per_batch: u32,
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
    /// The most entries a list may hold (the binding limit or `max_list_bytes`):
    /// a buffer that grew past it by doubling is not used beyond it.
    pub coarse_limit: u32,
    pub fine_limit: u32,
    /// The plan's capacities just shrank (`renderer::plan::shrink`, itself
    /// after 60 frames under a quarter): the list buffers follow at once.
    pub shrink_lists: bool,
}

impl TileBuffers {
    pub fn new(device: &wgpu::Device, budget: &Budget) -> Self {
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
            cull: GrowBuffer::new(device, budget, "culling records", src, 256),
            cull_window: None,
            fine_bounds: GrowBuffer::new(device, budget, "fine tile bounds", src, 256),
            coarse_bounds: GrowBuffer::new(device, budget, "coarse tile bounds", s, 256),
            masks: GrowBuffer::new(device, budget, "coarse masks", src, 256),
            block_counts: GrowBuffer::new(device, budget, "coarse block counts", s, 256),
            block_offsets: GrowBuffer::new(device, budget, "coarse block offsets", src, 256),
            coarse_lists: GrowBuffer::new(device, budget, "coarse lists", src, 256),
            fine_counts: GrowBuffer::new(device, budget, "fine counts", s, 256),
            fine_lists: GrowBuffer::new(device, budget, "fine lists", src, 256),
            layout: ListLayout::new(&TileGrid::default(), 0, 0),
            overflow_args: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("lighting overflow dispatch"),
                size: 16,
                usage: s | wgpu::BufferUsages::INDIRECT,
                mapped_at_creation: false,
            }),
            auto_stats: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("auto culling statistic"),
                size: AUTO_STATS_BYTES,
                usage: src | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Grows what `needs` asks for; returns true when a buffer was replaced
    /// (bind groups that name them must be remade).
    pub fn ensure(&mut self, device: &wgpu::Device, budget: &Budget, needs: &TileNeeds) -> Result<bool> {
        let g = &needs.grid;
        let n_chunks = needs.per_batch.div_ceil(32);
        let mut changed = self.grid != *g || self.n_chunks != n_chunks;
        self.grid = *g;
        self.n_chunks = n_chunks;
        let words = self.mask_words();
        let bounds = std::mem::size_of::<GpuTileBounds>() as u64;
        changed |=
            self.cull.reserve(device, budget, needs.lights as u64 * std::mem::size_of::<GpuCullLight>() as u64)?;
        changed |= self.fine_bounds.reserve(device, budget, g.n_cells() as u64 * bounds)?;
        changed |= self.coarse_bounds.reserve(device, budget, g.n_coarse() as u64 * bounds)?;
        changed |= self.masks.reserve(device, budget, words.max(1) * 4)?;
        let blocks = self.coarse_blocks();
        changed |= self.block_counts.reserve(device, budget, blocks.max(1) * 4)?;
        changed |= self.block_offsets.reserve(device, budget, (blocks + 1) * 4)?;
        // One word past the counts: bin_fine.wgsl's flag of a list longer than SHORT_LIST_LIGHTS.
        changed |= self.fine_counts.reserve(device, budget, (g.n_cells() as u64 + 1) * 4)?;
        let coarse_bytes = (g.n_coarse() as u64 + 1 + needs.coarse_capacity as u64) * 4;
        let overflow = overflow_words(g, needs.per_batch);
        let fine_bytes = (g.n_cells() as u64 + 1 + needs.fine_capacity as u64 + overflow) * 4;
        if needs.shrink_lists {
            changed |= self.coarse_lists.shrink_to(device, budget, coarse_bytes);
            changed |= self.fine_lists.shrink_to(device, budget, fine_bytes);
        }
        changed |= self.coarse_lists.reserve(device, budget, coarse_bytes)?;
        changed |= self.fine_lists.reserve(device, budget, fine_bytes)?;
        // What the buffers hold after growth (doubling may give more room than asked).
        self.coarse_capacity =
            (self.coarse_lists.size() / 4 - g.n_coarse() as u64 - 1).min(needs.coarse_limit as u64) as u32;
        self.fine_capacity =
            (self.fine_lists.size() / 4 - g.n_cells() as u64 - 1 - overflow).min(needs.fine_limit as u64) as u32;
        self.layout = ListLayout::new(g, needs.per_batch, self.fine_capacity);
        Ok(changed)
    }

    /// The coarse masks' words, and the blocks of [`COARSE_BLOCK`] they make.
    pub fn mask_words(&self) -> u64 {
        self.grid.n_coarse() as u64 * self.n_chunks as u64
    }

    pub fn coarse_blocks(&self) -> u64 {
        self.mask_words().div_ceil(COARSE_BLOCK as u64)
    }

    /// Bytes of GPU memory the tiled path holds (lists, masks, bounds, records).
    pub fn bytes(&self) -> u64 {
        [
            &self.cull,
            &self.fine_bounds,
            &self.coarse_bounds,
            &self.masks,
            &self.block_counts,
            &self.block_offsets,
            &self.coarse_lists,
            &self.fine_counts,
            &self.fine_lists,
        ]
        .iter()
        .map(|b| b.size())
        .sum()
    }
}
