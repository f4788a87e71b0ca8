//! Tiled light binning, CPU side: the tile grid, each light's influence
//! radius and culling record, the f32 mirror of the GPU passes, and the f64
//! exact sets the GPU lists are checked against.
//!
//! The GPU passes (src/passes/tile_bounds.rs, src/passes/binning.rs) run, per
//! batch of lights:
//! 1. tile bounds: the view-space box of each fine tile's covered pixels, then
//!    each coarse tile's box from its fine tiles;
//! 2. coarse binning: each light tests only the coarse tiles its projected
//!    sphere covers and sets its bit in the (tile, chunk of 32 lights) mask;
//!    per block of mask words a bit count, a scan of the counts and a fill
//!    walking the block give ascending coarse lists;
//! 3. fine binning: each fine tile tests its coarse tile's list against its
//!    own box; count → scan → ordered fill into one compact index buffer.
//!
//! No pass is tiles × lights: the coarse pass costs lights plus the coarse
//! tiles they overlap, the fine pass the coarse entries times the fine tiles
//! of a coarse tile. Lists have no cap; a frame whose lists outgrow their
//! buffers is detected from the read-back totals and redone, and lists that
//! would pass the storage-binding limit are split into batches of lights.

mod auto;
pub mod estimate;
mod exact;
mod mirror;
pub(crate) mod radius;
mod slices;
pub mod volume;

pub use crate::tile_grid::{TileGrid, MASK_WORDS_BUDGET};
pub use auto::{auto_statistic, AutoCulling, AutoStatistic, AUTO_CLUSTERS_AT, AUTO_DEPTH_MASK_AT};
pub use estimate::estimate_tile_lists;
pub use exact::{
    check_dump, exact_cluster_sets, exact_tile_sets, DumpCheck, DumpFiles, ExactLight, ExactSets, ParsedDump,
};
pub use mirror::{cpu_binning, light_meets_tile, light_pixel_rect, CpuBinning};
pub use radius::{cull_light, influence_radius, LightRadii};
pub use slices::{SliceTable, CLUSTER_SLICES, MAX_SLICES, SLICE_INFINITY};

/// What a list is built for (`RenderSettings::culling`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Culling {
    /// 2D tiles bounded by their side planes and the covered pixels' depth range only
    /// (the classic tiled test: the box of that frustum slab).
    Tiles,
    /// Tiles bounded by their covered pixels: their box, a slab along the centre
    /// pixel's normal and a 32-slice depth mask (the tightest lists for opaque shading).
    #[default]
    DepthMask,
    /// Tiles × depth slices over the whole view volume ([`SliceTable`]): each cluster
    /// lists every light reaching any point of its volume, with or without geometry
    /// there, so its lists serve shading at any depth.
    Clusters,
    /// A setting, never a list's strategy: the renderer runs the depth mask or clusters,
    /// chosen each frame by [`AutoCulling`] from a statistic earlier frames' tile bounds
    /// measured (the slices of the cluster grid that each lit pixel's tile occupies).
    Auto,
}

impl Culling {
    /// The name the CLI, the reports and the dump use.
    pub fn name(&self) -> &'static str {
        match self {
            Culling::Tiles => "tiles",
            Culling::DepthMask => "depth-mask",
            Culling::Clusters => "clusters",
            Culling::Auto => "auto",
        }
    }

    /// The strategy of a `name`.
    pub fn from_name(name: &str) -> Option<Culling> {
        [Culling::Tiles, Culling::DepthMask, Culling::Clusters, Culling::Auto].into_iter().find(|c| c.name() == name)
    }

    /// The strategy of a `BinParams::culling` code (the default for an unknown one).
    pub fn from_code(code: u32) -> Culling {
        [Culling::Tiles, Culling::DepthMask, Culling::Clusters]
            .into_iter()
            .find(|c| c.code() == code)
            .unwrap_or_default()
    }

    /// `BinParams::culling` (shared/cull.wgsl's CULLING_* constants). `Auto` has the
    /// depth mask's: the strategy it runs until a statistic has come back.
    pub fn code(&self) -> u32 {
        match self {
            Culling::DepthMask | Culling::Auto => 0,
            Culling::Tiles => 1,
            Culling::Clusters => 2,
        }
    }
}

/// How the lighting pass finds its lights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LightingMode {
    /// Each pixel loops over its tile's list (the default).
    #[default]
    Tiled,
    /// Every light at every pixel: the ground truth the tiled path is tested against.
    #[cfg_attr(feature = "cli", value(name = "brute"))]
    BruteForce,
}

impl LightingMode {
    /// The name the CLI and the reports use.
    pub fn name(&self) -> &'static str {
        match self {
            LightingMode::Tiled => "tiled",
            LightingMode::BruteForce => "brute",
        }
    }
}

/// Tile sides the binning supports, in pixels.
pub const TILE_SIZES: [u32; 3] = [8, 16, 32];

/// The default cutoff ε: a light is binned only where its largest channel,
/// attenuated, exceeds it. 1/4096 of the HDR range is a sixteenth of an 8-bit
/// step at mid-grey before tonemapping.
pub const DEFAULT_CUTOFF: f64 = 1.0 / 4096.0;

/// Lists per tile, read back from the GPU (or computed by the CPU mirror):
/// `offsets` has one entry per tile plus the total, tiles row-major from the
/// top-left; `entries[offsets[t]..offsets[t + 1]]` is tile t's list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TileLists {
    /// The tiles the lists belong to (and their depth slices: `grid.slices`).
    pub grid: TileGrid,
    /// What the lists were built for.
    pub culling: Culling,
    /// The clusters' slice boundaries (empty for tiles).
    pub slices: SliceTable,
    /// Where each cell's list starts in `entries`, and the total last: cells
    /// (tiles, or clusters slice by slice) as [`TileGrid::n_cells`] orders them.
    pub offsets: Vec<u32>,
    /// Point/spot light indices (in `ViewLights::local` order), ascending within a list.
    pub entries: Vec<u32>,
    /// Covered pixels per cell (0: an empty tile, never lit). For clusters, the pixels
    /// whose depth lies in the cluster (a cluster has a list with or without them);
    /// the CPU mirror's clusters have 1 each.
    pub covered: Vec<u32>,
}

impl TileLists {
    /// Cell `t`'s lights.
    pub fn list(&self, t: usize) -> &[u32] {
        &self.entries[self.offsets[t] as usize..self.offsets[t + 1] as usize]
    }

    /// The cell whose list pixel (x, y) at view-space depth `z` is shaded with.
    pub fn cell_of(&self, x: u32, y: u32, z: f32) -> usize {
        let t = self.grid.tile_of(x, y);
        if self.grid.slices > 1 {
            self.slices.slice_of(-z) as usize * self.grid.n_tiles() + t
        } else {
            t
        }
    }

    /// Lights per cell over cells with geometry: (mean, max).
    pub fn lights_per_tile(&self) -> (f64, u32) {
        let mut sum = 0u64;
        let mut n = 0u64;
        let mut max = 0;
        for t in 0..self.grid.n_cells() {
            if self.covered[t] > 0 {
                let len = self.offsets[t + 1] - self.offsets[t];
                sum += len as u64;
                n += 1;
                max = max.max(len);
            }
        }
        (if n > 0 { sum as f64 / n as f64 } else { 0.0 }, max)
    }

    /// Light-pixel pairs the lighting pass evaluates: Σ list length × covered pixels.
    pub fn pairs_evaluated(&self) -> u64 {
        (0..self.grid.n_cells()).map(|t| (self.offsets[t + 1] - self.offsets[t]) as u64 * self.covered[t] as u64).sum()
    }
}
