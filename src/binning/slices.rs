//! The clusters' depth slices: one f32 table a frame, computed here and read
//! as it is by the GPU (`BinParams::slice_table`), the CPU mirror and the dump's
//! checker, so that all three put a depth at a slice edge on the same side
//! (comparisons only; no log2 on either side).
//!
//! Exponential, as Olsson et al. (2012) and bevy: a slice's depth is a fixed
//! ratio of its distance, so clusters stay about as deep as they are wide on
//! screen at every distance, where linear slices would spend most of them on
//! the far field and leave one slice for everything near the camera. A
//! perspective camera's slices run from the near plane to the far plane; an
//! infinite far plane gets `slices − 1` of them up to [`INFINITE_FAR_RATIO`] ×
//! near and a last slice to infinity. Orthographic cameras get linear slices
//! (their pixels do not grow with depth).

/// Slices per tile by default: bevy's 24 z-slices (`ClusterConfig::default`).
pub const CLUSTER_SLICES: u32 = 24;
/// The most slices a table holds (`BinParams::slice_table`: 36 floats for up to 33 boundaries).
pub const MAX_SLICES: u32 = 32;
/// The boundary that stands for an infinite depth (as the tile bounds' BIG: finite,
/// so that 0 × it stays 0 where a frustum side plane passes through the axis).
pub const SLICE_INFINITY: f32 = 3.0e38;
/// An infinite far plane: the exponential slices end at this multiple of the
/// near distance (4,096 × 0.1 = 410 units for the built-in cameras), the last slice
/// goes on to infinity.
pub const INFINITE_FAR_RATIO: f64 = 4096.0;
/// An orthographic camera with an infinite far plane: linear slices over this many
/// scene units past the near plane, then the last slice to infinity.
pub const INFINITE_ORTHO_DEPTH: f64 = 1000.0;

/// Ascending slice boundaries, depths along −Z: slice k is `[bounds[k], bounds[k + 1])`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SliceTable {
    pub bounds: Vec<f32>,
}

impl SliceTable {
    /// The table for a camera with planes at `near` and `far` (+∞ allowed) along −Z.
    /// The first boundary sits 2⁻²⁰ (relative) before the near plane and a finite far
    /// one as far past the far plane, so a G-buffer depth rounded just outside the
    /// view volume still lies inside the volume of the slice it is shaded with.
    pub fn new(near: f64, far: f64, orthographic: bool, slices: u32) -> SliceTable {
        let mut t = SliceTable::default();
        t.rebuild(near, far, orthographic, slices);
        t
    }

    /// [`Self::new`] into this table's own storage (once a frame: no allocation after the first).
    pub fn rebuild(&mut self, near: f64, far: f64, orthographic: bool, slices: u32) {
        let slices = slices.clamp(1, MAX_SLICES);
        let pad = 1.0 / 1048576.0;
        let infinite = !far.is_finite();
        // Slices that grow with depth, and where they stop.
        let grown = if infinite && slices > 1 { slices - 1 } else { slices };
        let end = match (orthographic, infinite) {
            (true, true) => near + INFINITE_ORTHO_DEPTH,
            (false, true) => near * INFINITE_FAR_RATIO,
            _ => far,
        };
        let boundary = |k: u32| -> f64 {
            if k == 0 {
                near - near.abs() * pad
            } else if k == slices && infinite {
                f64::INFINITY
            } else if k == slices {
                far + far.abs() * pad
            } else if orthographic {
                near + (end - near) * k as f64 / grown as f64
            } else {
                near * (end / near).powf(k as f64 / grown as f64)
            }
        };
        self.bounds.clear();
        for k in 0..=slices {
            let b = boundary(k);
            let v = if b.is_finite() { (b as f32).min(SLICE_INFINITY) } else { SLICE_INFINITY };
            // Strictly ascending in f32 (a very thin range would otherwise repeat a value).
            let v = match self.bounds.last() {
                Some(&prev) if v <= prev => prev.next_up(),
                _ => v,
            };
            self.bounds.push(v);
        }
    }

    /// Slices in the table.
    pub fn slices(&self) -> u32 {
        self.bounds.len().saturating_sub(1) as u32
    }

    /// shared/cull.wgsl `slice_of`: the slice of depth w, clamped to the first and last.
    pub fn slice_of(&self, w: f32) -> u32 {
        let (mut lo, mut hi) = (0u32, self.slices());
        for _ in 0..6 {
            if hi - lo > 1 {
                let mid = (lo + hi) / 2;
                if w >= self.bounds[mid as usize] {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        lo
    }

    /// Slice k's depth range.
    pub fn range(&self, k: u32) -> (f32, f32) {
        (self.bounds[k as usize], self.bounds[k as usize + 1])
    }

    /// `BinParams::slice_table`.
    pub fn to_gpu(&self) -> [[f32; 4]; 9] {
        let mut t = [[0.0f32; 4]; 9];
        for (k, b) in self.bounds.iter().enumerate() {
            t[k / 4][k % 4] = *b;
        }
        t
    }

    /// The table `BinParams::slice_table` holds for `slices` slices.
    pub fn from_gpu(table: &[[f32; 4]; 9], slices: u32) -> SliceTable {
        SliceTable { bounds: (0..=slices.min(MAX_SLICES) as usize).map(|k| table[k / 4][k % 4]).collect() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_ascend_and_cover_the_view_volume() {
        for (near, far, ortho) in [
            (0.1, 100.0, false),
            (0.1, f64::INFINITY, false),
            (0.5, 0.5000001, false),
            (-5.0, 5.0, true),
            (0.0, f64::INFINITY, true),
        ] {
            for slices in [1, 2, 24, 32] {
                let t = SliceTable::new(near, far, ortho, slices);
                assert_eq!(t.slices(), slices, "{near} {far} {ortho}");
                assert!(t.bounds.windows(2).all(|w| w[0] < w[1]), "{:?}", t.bounds);
                assert!((t.bounds[0] as f64) < near || near == 0.0 && t.bounds[0] == 0.0);
                let last = *t.bounds.last().unwrap();
                assert!(if far.is_finite() { last as f64 > far } else { last == SLICE_INFINITY });
            }
        }
    }

    #[test]
    fn a_depth_on_an_edge_belongs_to_the_slice_above_it() {
        let t = SliceTable::new(0.1, 1000.0, false, 24);
        for k in 0..24 {
            let (lo, hi) = t.range(k);
            assert_eq!(t.slice_of(lo), k);
            assert_eq!(t.slice_of(hi.next_down()), k);
        }
        assert_eq!(t.slice_of(0.0), 0);
        assert_eq!(t.slice_of(1e30), 23);
        // Exponential: each slice ends a fixed ratio past its start.
        let r = |k: u32| t.range(k).1 / t.range(k).0;
        assert!((r(5) - r(15)).abs() < 1e-4 * r(5), "{} {}", r(5), r(15));
    }
}
