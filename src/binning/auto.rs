//! `Culling::Auto`: the depth mask or clusters, chosen frame by frame from what
//! earlier frames measured.
//!
//! A depth-mask pixel visits every light of its tile that reaches one of the
//! tile's occupied depth bins; a cluster pixel only those of its own slice's
//! cluster, but each cluster list holds every light reaching the cluster's whole
//! frustum slab (not only the covered pixels' box). Clusters pay off where a
//! tile's pixels lie in several slices, so that a pixel skips the lights of the
//! others; where a tile's pixels share one or two slices the slab's looser volume
//! costs more than the split saves, and the cluster pass's binning (24 cells a
//! tile) is the dearer one besides. The statistic is that spread, weighted by
//! pixels: the mean over lit pixels of how many of the cluster grid's slices its
//! tile's covered pixels occupy ([`AutoStatistic::slices_per_px`]). The tile-bounds
//! pass sums it on the GPU in integers (the same total whatever the order), it
//! comes back with the frame's list totals a frame or more late, and
//! [`AutoCulling`] switches with hysteresis between two thresholds measured on the
//! bench scenes (BENCHMARKS.md, "culling = auto"); until a statistic has come back
//! a renderer runs the depth mask.

use super::{Culling, SliceTable, TileGrid};
use crate::images::GBufferImage;

/// Switch to clusters when the slices per lit pixel reach this.
pub const AUTO_CLUSTERS_AT: f64 = 3.0;
/// Switch back to the depth mask when the slices per lit pixel fall to this.
pub const AUTO_DEPTH_MASK_AT: f64 = 2.5;

/// One frame's depth-spread statistic, as the tile-bounds pass summed it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AutoStatistic {
    /// The frame it was measured on ([`crate::renderer::FrameInfo::frame`]; 0 from the CPU twin).
    pub frame: u64,
    /// Σ over tiles of covered pixels × slices those pixels occupy.
    pub occupied: u64,
    /// Σ over tiles of covered pixels: the lit pixels.
    pub covered: u64,
}

impl AutoStatistic {
    /// Frame `frame`'s statistic from the tile-bounds pass's three words (src/gpu/tiles.rs
    /// `auto_stats`: the 64-bit sum low and high, then the covered pixels).
    pub fn from_words(frame: u64, w: &[u32]) -> AutoStatistic {
        AutoStatistic { frame, occupied: w[0] as u64 | (w[1] as u64) << 32, covered: w[2] as u64 }
    }

    /// The mean over lit pixels of the cluster slices their tile's pixels occupy
    /// (None on a frame without geometry).
    pub fn slices_per_px(&self) -> Option<f64> {
        (self.covered > 0).then(|| self.occupied as f64 / self.covered as f64)
    }
}

/// The CPU twin of the tile-bounds pass's sum (shaders/tile_bounds.wgsl `add_auto_statistic`):
/// the same slice comparisons on the same f32 depths, so the totals are equal.
pub fn auto_statistic(gb: &GBufferImage, grid: &TileGrid, slices: &SliceTable) -> AutoStatistic {
    let n = grid.n_tiles();
    let mut covered = vec![0u64; n];
    let mut masks = vec![0u64; n];
    for y in 0..gb.height {
        for x in 0..gb.width {
            let i = (y * gb.width + x) as usize;
            if gb.material(i).is_none() {
                continue;
            }
            let t = grid.tile_of(x, y);
            covered[t] += 1;
            masks[t] |= 1 << slices.slice_of(-gb.position(i)[2]);
        }
    }
    let occupied = covered.iter().zip(&masks).map(|(c, m)| c * m.count_ones() as u64).sum();
    AutoStatistic { frame: 0, occupied, covered: covered.iter().sum() }
}

/// The choice `Culling::Auto` makes, frame after frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoCulling {
    choice: Culling,
    latest: Option<AutoStatistic>,
}

impl Default for AutoCulling {
    fn default() -> Self {
        AutoCulling { choice: Culling::DepthMask, latest: None }
    }
}

impl AutoCulling {
    /// The strategy the next frame runs.
    pub fn choice(&self) -> Culling {
        self.choice
    }

    /// The newest statistic taken in.
    pub fn latest(&self) -> Option<AutoStatistic> {
        self.latest
    }

    /// Takes in a frame's statistic (an older frame's than the newest seen is ignored):
    /// clusters from [`AUTO_CLUSTERS_AT`] slices per lit pixel, the depth mask again at
    /// [`AUTO_DEPTH_MASK_AT`] or below; between the two, and on a frame with nothing lit,
    /// the choice stays.
    pub fn observe(&mut self, s: AutoStatistic) {
        if self.latest.is_some_and(|l| l.frame >= s.frame) {
            return;
        }
        self.latest = Some(s);
        match s.slices_per_px() {
            Some(v) if v >= AUTO_CLUSTERS_AT => self.choice = Culling::Clusters,
            Some(v) if v <= AUTO_DEPTH_MASK_AT => self.choice = Culling::DepthMask,
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stat(frame: u64, per_px: f64) -> AutoStatistic {
        AutoStatistic { frame, occupied: (per_px * 1000.0) as u64, covered: 1000 }
    }

    #[test]
    fn switches_with_hysteresis_and_ignores_late_frames() {
        let mut a = AutoCulling::default();
        assert_eq!(a.choice(), Culling::DepthMask);
        a.observe(stat(1, AUTO_CLUSTERS_AT - 0.01));
        assert_eq!(a.choice(), Culling::DepthMask);
        a.observe(stat(2, AUTO_CLUSTERS_AT));
        assert_eq!(a.choice(), Culling::Clusters);
        // Between the thresholds: stays.
        a.observe(stat(3, (AUTO_CLUSTERS_AT + AUTO_DEPTH_MASK_AT) / 2.0));
        assert_eq!(a.choice(), Culling::Clusters);
        // Nothing lit: stays.
        a.observe(AutoStatistic { frame: 4, occupied: 0, covered: 0 });
        assert_eq!(a.choice(), Culling::Clusters);
        a.observe(stat(5, AUTO_DEPTH_MASK_AT));
        assert_eq!(a.choice(), Culling::DepthMask);
        // A statistic arriving after a newer one's is not taken.
        a.observe(stat(4, 30.0));
        assert_eq!(a.choice(), Culling::DepthMask);
        assert_eq!(a.latest().map(|l| l.frame), Some(5));
    }
}
