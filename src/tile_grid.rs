//! The fine and coarse tile grids of a frame.

/// At most this many coarse tiles: the coarse masks hold one word per
/// (coarse tile, 32 lights), 8 bytes per light at 64 tiles.
pub const MAX_COARSE_TILES: u32 = 64;

/// A frame's coarse masks may take this many words (16 MiB) before its
/// coarse tiles grow: more, smaller coarse tiles shorten the lists that
/// every fine tile walks, fewer keep the masks small.
pub const MASK_WORDS_BUDGET: u64 = 1 << 22;

/// Never more coarse tiles than this, however few the lights: a light then
/// tests at most the coarse tiles its sphere covers, not fine-tile counts of them.
pub const MAX_COARSE_TILES_FEW_LIGHTS: u64 = 1024;

/// The screen cut into fine tiles (whose lists the lighting pass reads)
/// and coarse tiles (which the binning tests lights against first).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileGrid {
    /// The frame's pixels per row.
    pub width: u32,
    /// The frame's rows.
    pub height: u32,
    /// Fine tile side in pixels.
    pub tile_size: u32,
    /// Fine tiles per row (the last may be partial).
    pub tiles_x: u32,
    /// Fine tile rows.
    pub tiles_y: u32,
    /// Coarse tile side: the smallest power-of-two multiple of the fine side
    /// that leaves at most `MAX_COARSE_TILES` coarse tiles ([`TileGrid::new`]),
    /// or as many as the frame's lights allow ([`TileGrid::for_lights`]).
    pub coarse_size: u32,
    /// Coarse tiles per row.
    pub coarse_x: u32,
    /// Coarse tile rows.
    pub coarse_y: u32,
    /// Depth slices per tile: 1, or the clusters' slice count. Fine cell c (the
    /// lists, their bounds and counts) is slice `c / n_tiles()` of tile `c % n_tiles()`.
    pub slices: u32,
}

impl TileGrid {
    /// The grid of `tile_size` fine tiles with at most `MAX_COARSE_TILES` coarse ones.
    pub fn new(width: u32, height: u32, tile_size: u32) -> Self {
        Self::with_max_coarse(width, height, tile_size, MAX_COARSE_TILES as u64, 1)
    }

    /// The grid binning uses for `lights` point/spot lights: as many coarse
    /// tiles as `MASK_WORDS_BUDGET` allows (at least `MAX_COARSE_TILES`,
    /// at most `MAX_COARSE_TILES_FEW_LIGHTS`), each at least twice the fine side.
    /// Measured on llvmpipe, 1280×720, 65,536 lights at fixed density (BENCHMARKS.md):
    /// 128-pixel coarse tiles made the fine pass walk lists of a 128×128 region per 16-pixel tile.
    pub fn for_lights(width: u32, height: u32, tile_size: u32, lights: u32) -> Self {
        let chunks = lights.div_ceil(32).max(1) as u64;
        let max = (MASK_WORDS_BUDGET / chunks).clamp(MAX_COARSE_TILES as u64, MAX_COARSE_TILES_FEW_LIGHTS);
        Self::with_max_coarse(width, height, tile_size, max, 2)
    }

    fn with_max_coarse(width: u32, height: u32, tile_size: u32, max_coarse: u64, min_ratio: u32) -> Self {
        let mut coarse_size = tile_size * min_ratio;
        while width.div_ceil(coarse_size) as u64 * height.div_ceil(coarse_size) as u64 > max_coarse {
            coarse_size *= 2;
        }
        TileGrid {
            width,
            height,
            tile_size,
            tiles_x: width.div_ceil(tile_size),
            tiles_y: height.div_ceil(tile_size),
            coarse_size,
            coarse_x: width.div_ceil(coarse_size),
            coarse_y: height.div_ceil(coarse_size),
            slices: 1,
        }
    }

    /// The grid with `slices` depth slices per tile (clusters).
    pub fn with_slices(self, slices: u32) -> Self {
        TileGrid { slices: slices.max(1), ..self }
    }

    /// Fine cells: tiles × slices (the lists' count).
    pub fn n_cells(&self) -> usize {
        self.n_tiles() * self.slices.max(1) as usize
    }

    /// The tile of fine cell c.
    pub fn tile_of_cell(&self, c: usize) -> usize {
        c % self.n_tiles()
    }

    /// Fine tiles.
    pub fn n_tiles(&self) -> usize {
        (self.tiles_x * self.tiles_y) as usize
    }

    /// Coarse tiles.
    pub fn n_coarse(&self) -> usize {
        (self.coarse_x * self.coarse_y) as usize
    }

    /// The fine tile holding pixel (x, y).
    pub fn tile_of(&self, x: u32, y: u32) -> usize {
        ((y / self.tile_size) * self.tiles_x + x / self.tile_size) as usize
    }

    /// The coarse tile holding fine tile t.
    pub fn parent(&self, t: usize) -> usize {
        let ratio = self.coarse_size / self.tile_size;
        let (tx, ty) = (t as u32 % self.tiles_x, t as u32 / self.tiles_x);
        ((ty / ratio) * self.coarse_x + tx / ratio) as usize
    }
}
