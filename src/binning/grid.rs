//! The fine and coarse tile grids of a frame.

/// At most this many coarse tiles: the coarse masks hold one word per
/// (coarse tile, 32 lights), 8 bytes per light at 64 tiles.
pub const MAX_COARSE_TILES: u32 = 64;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileGrid {
    pub width: u32,
    pub height: u32,
    /// Fine tile side in pixels.
    pub tile_size: u32,
    pub tiles_x: u32,
    pub tiles_y: u32,
    /// Coarse tile side: the smallest power-of-two multiple of the fine side
    /// that leaves at most [`MAX_COARSE_TILES`] coarse tiles.
    pub coarse_size: u32,
    pub coarse_x: u32,
    pub coarse_y: u32,
}

impl TileGrid {
    pub fn new(width: u32, height: u32, tile_size: u32) -> Self {
        let mut coarse_size = tile_size;
        while width.div_ceil(coarse_size) * height.div_ceil(coarse_size) > MAX_COARSE_TILES {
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
        }
    }

    pub fn n_tiles(&self) -> usize {
        (self.tiles_x * self.tiles_y) as usize
    }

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
