//! Batch and capacity planning for a tiled frame: pure functions of the light
//! count, the tile grid, the device's binding limit and the list totals that
//! earlier frames read back, so they are tested without a GPU.
//!
//! The fine list buffer holds, after the fine lists, what the lighting pass's
//! overflow path reads ([`ListLayout`](crate::gpu::tiles::ListLayout)): every fine tile's bounds, the coarse
//! masks and the batch's culling records. Its size is known on the CPU from
//! the light count alone, so a frame whose lists outgrow their capacity is
//! still shaded exactly; the capacities grow for later frames from the
//! totals that come back a frame or more late, and shrink back under the
//! renderer's one headroom rule ([`shrink`]).

use crate::binning::TileGrid;
pub use crate::gpu::tiles::overflow_words;
#[cfg(test)]
use crate::gpu::tiles::ListLayout;
use crate::passes::lighting::MAX_LIGHTS_PER_PASS;

/// First capacities: a frame that needs more takes the overflow path once and the lists grow.
pub const INITIAL_COARSE_ENTRIES: u32 = 4096;
pub const INITIAL_FINE_ENTRIES: u32 = 16384;

/// Sizes the tiled path keeps between frames: they grow at once and shrink slowly ([`shrink`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TilePlan {
    pub batches: u32,
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
}

impl Default for TilePlan {
    fn default() -> Self {
        TilePlan { batches: 1, coarse_capacity: INITIAL_COARSE_ENTRIES, fine_capacity: INITIAL_FINE_ENTRIES }
    }
}

/// How a frame's lights are split into batches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Batches {
    pub batches: u32,
    pub per_batch: u32,
}

/// What limits a batch, besides the plan's wish.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchLimits {
    /// Lights per window of the light buffers (None: bound whole).
    pub window: Option<u32>,
    /// Window offsets stay aligned: whole steps of this many lights per batch.
    pub light_step: u32,
    /// Words one list binding may hold (the binding limit or `max_list_bytes`).
    pub list_words: u64,
}

/// The most entries the coarse lists may hold: the binding less their header.
pub fn max_coarse_entries(grid: &TileGrid, limits: &BatchLimits) -> u64 {
    limits.list_words.saturating_sub(grid.n_coarse() as u64 + 1).min(u32::MAX as u64)
}

/// The most entries the fine lists may hold beside the overflow data of a batch.
pub fn max_fine_entries(grid: &TileGrid, per_batch: u32, limits: &BatchLimits) -> u64 {
    let fixed = grid.n_cells() as u64 + 1 + overflow_words(grid, per_batch);
    limits.list_words.saturating_sub(fixed).min(u32::MAX as u64)
}

/// The most lights a batch may hold so that its overflow data and 1024 fine
/// entries fit one list binding (0 when not even one light fits).
pub fn max_lights_for_lists(grid: &TileGrid, limits: &BatchLimits) -> u32 {
    let fits = |n: u32| max_fine_entries(grid, n, limits) >= 1024;
    if !fits(1) {
        return 0;
    }
    let (mut lo, mut hi) = (1u32, MAX_LIGHTS_PER_PASS);
    if fits(hi) {
        return hi;
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if fits(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Splits `n_local` lights into batches: at least `wanted`, and as many as the
/// loop limit, the light windows and the list binding require. None when one
/// light's overflow data does not fit a list binding.
pub fn plan_batches(grid: &TileGrid, n_local: u32, wanted: u32, limits: &BatchLimits) -> Option<Batches> {
    let list_max = max_lights_for_lists(grid, limits);
    if list_max == 0 {
        return None;
    }
    let mut cap = MAX_LIGHTS_PER_PASS.min(list_max);
    if let Some(w) = limits.window {
        cap = cap.min(w);
    }
    if limits.window.is_some() && cap >= limits.light_step {
        cap -= cap % limits.light_step;
    }
    let min_batches = n_local.div_ceil(cap.max(1));
    let wanted = wanted.max(min_batches).clamp(1, n_local.max(1));
    let mut per_batch = n_local.div_ceil(wanted);
    if limits.window.is_some() {
        per_batch = per_batch.next_multiple_of(limits.light_step).min(cap);
    }
    let per_batch = per_batch.max(1);
    // No empty last batch: the batch count follows from the batch size.
    Some(Batches { batches: n_local.div_ceil(per_batch).max(1), per_batch })
}

/// What one batch's lists needed, as read back (saturated at u32::MAX: "more").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchTotals {
    pub coarse: u64,
    pub fine: u64,
}

/// The capacities a frame ran with and the most it could have had (default:
/// a brute-force frame's, no batches).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCapacities {
    pub batches: u32,
    pub coarse_capacity: u32,
    pub fine_capacity: u32,
    pub max_coarse: u64,
    pub max_fine: u64,
}

/// Did a frame's lists overflow (its lighting took the overflow path somewhere)?
pub fn overflowed(caps: &FrameCapacities, totals: &[BatchTotals]) -> bool {
    totals.iter().any(|t| t.coarse > caps.coarse_capacity as u64 || t.fine > caps.fine_capacity as u64)
}

/// The plan for later frames, from what a frame needed: capacities grow to the
/// need plus a quarter (within the binding limit); where even that limit is
/// too small, there are more batches. A fine total is only trusted once the
/// frame's coarse lists were whole (a cut coarse list saturates it).
pub fn grow(plan: TilePlan, caps: &FrameCapacities, totals: &[BatchTotals]) -> TilePlan {
    let coarse_need = totals.iter().map(|t| t.coarse).max().unwrap_or(0);
    let fine_need = totals.iter().map(|t| t.fine).max().unwrap_or(0);
    let coarse_ok = coarse_need <= caps.coarse_capacity as u64;
    let mut next = plan;
    if coarse_need > caps.max_coarse || (coarse_ok && fine_need > caps.max_fine) {
        let ratio = (coarse_need as f64 / caps.max_coarse.max(1) as f64).max(if coarse_ok {
            fine_need as f64 / caps.max_fine.max(1) as f64
        } else {
            1.0
        });
        // Lists grow about linearly with the lights per batch; 10 % spare for uneven batches.
        let batches = ((caps.batches as f64 * ratio * 1.1).ceil() as u32).max(caps.batches + 1);
        next.batches = next.batches.max(batches);
    }
    let grown =
        |need: u64, max: u64, cap: u32| (need + need / 4 + 1024).max(cap as u64).min(max.max(cap as u64)) as u32;
    next.coarse_capacity = next.coarse_capacity.max(grown(coarse_need, caps.max_coarse, caps.coarse_capacity));
    if coarse_ok {
        next.fine_capacity = next.fine_capacity.max(grown(fine_need, caps.max_fine, caps.fine_capacity));
    }
    next
}

/// The plan after one more frame's totals under the headroom rule
/// (`gpu::target::SHRINK_AFTER_FRAMES` frames in a row whose coarse, or fine,
/// lists needed under a quarter of their capacity, and that capacity shrinks
/// to the need plus a quarter and 1024, never below the first capacity);
/// `small` counts those frames, coarse and fine apart.
pub fn shrink(plan: TilePlan, totals: &[BatchTotals], small: [u32; 2]) -> (TilePlan, [u32; 2]) {
    let coarse = totals.iter().map(|t| t.coarse).max().unwrap_or(0);
    let fine = totals.iter().map(|t| t.fine).max().unwrap_or(0);
    let count = |need: u64, cap: u32, first: u32, n: u32| if cap > first && need * 4 < cap as u64 { n + 1 } else { 0 };
    let mut small = [
        count(coarse, plan.coarse_capacity, INITIAL_COARSE_ENTRIES, small[0]),
        count(fine, plan.fine_capacity, INITIAL_FINE_ENTRIES, small[1]),
    ];
    let fit = |need: u64, first: u32| (need + need / 4 + 1024).max(first as u64).min(u32::MAX as u64) as u32;
    let mut next = plan;
    if small[0] >= crate::gpu::target::SHRINK_AFTER_FRAMES {
        next.coarse_capacity = fit(coarse, INITIAL_COARSE_ENTRIES);
        small[0] = 0;
    }
    if small[1] >= crate::gpu::target::SHRINK_AFTER_FRAMES {
        next.fine_capacity = fit(fine, INITIAL_FINE_ENTRIES);
        small[1] = 0;
    }
    (next, small)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(list_words: u64) -> BatchLimits {
        BatchLimits { window: None, light_step: 16, list_words }
    }

    #[test]
    fn layout_parts_follow_each_other() {
        let grid = TileGrid::for_lights(320, 180, 16, 1000);
        let l = ListLayout::new(&grid, 1000, 5000);
        assert_eq!(l.bounds_base as usize, grid.n_cells() + 1 + 5000);
        assert_eq!(l.mask_base as u64, l.bounds_base as u64 + 16 * grid.n_cells() as u64);
        assert_eq!(l.cull_base as u64, l.mask_base as u64 + 32 * grid.n_coarse() as u64);
        assert_eq!(l.words, l.cull_base as u64 + 12_000);
        assert_eq!(l.words - (grid.n_cells() as u64 + 1 + 5000), overflow_words(&grid, 1000));
    }

    #[test]
    fn one_batch_when_everything_fits() {
        let grid = TileGrid::for_lights(320, 180, 16, 100_000);
        let b = plan_batches(&grid, 100_000, 1, &limits(1 << 25)).unwrap();
        assert_eq!(b, Batches { batches: 1, per_batch: 100_000 });
    }

    #[test]
    fn the_loop_limit_splits_batches() {
        let grid = TileGrid::for_lights(320, 180, 16, 1_000_000);
        let b = plan_batches(&grid, 1_000_000, 1, &limits(1 << 30)).unwrap();
        assert_eq!(b.batches, 3);
        assert!(b.per_batch <= MAX_LIGHTS_PER_PASS && b.per_batch * 3 >= 1_000_000);
    }

    #[test]
    fn a_small_list_binding_splits_batches_so_the_overflow_data_fits() {
        let grid = TileGrid::for_lights(320, 180, 16, 10_000);
        let lim = limits(16 * 1024);
        let b = plan_batches(&grid, 10_000, 1, &lim).unwrap();
        assert!(b.batches > 1);
        assert!(max_fine_entries(&grid, b.per_batch, &lim) >= 1024);
        assert!(ListLayout::new(&grid, b.per_batch, 1024).words <= lim.list_words);
        // Too small for the tile offsets and one light's data: refused.
        assert_eq!(plan_batches(&grid, 10, 1, &limits(2000)), None);
    }

    #[test]
    fn windows_keep_batches_aligned() {
        let grid = TileGrid::for_lights(320, 180, 16, 5000);
        let lim = BatchLimits { window: Some(1024), light_step: 16, list_words: 1 << 25 };
        let b = plan_batches(&grid, 5000, 1, &lim).unwrap();
        assert_eq!(b.per_batch % 16, 0);
        assert!(b.per_batch <= 1024);
        assert_eq!(b.batches, 5000u32.div_ceil(b.per_batch));
    }

    #[test]
    fn capacities_shrink_after_sixty_frames_under_a_quarter() {
        let big = TilePlan { batches: 1, coarse_capacity: 1 << 20, fine_capacity: 1 << 22 };
        let little = [BatchTotals { coarse: 100, fine: 2000 }];
        let (mut plan, mut small) = (big, [0, 0]);
        for _ in 0..59 {
            (plan, small) = shrink(plan, &little, small);
        }
        assert_eq!((plan, small), (big, [59, 59]), "59 frames keep the capacities");
        (plan, small) = shrink(plan, &little, small);
        assert_eq!(small, [0, 0]);
        assert_eq!(plan.coarse_capacity, INITIAL_COARSE_ENTRIES, "never below the first capacity");
        assert_eq!(plan.fine_capacity, INITIAL_FINE_ENTRIES);
        // A frame that uses a quarter or more restarts its list's count, not the other's.
        let (_, s) = shrink(big, &[BatchTotals { coarse: 1 << 18, fine: 10 }], [40, 40]);
        assert_eq!(s, [0, 41]);
    }

    #[test]
    fn growth_follows_the_need() {
        let caps = FrameCapacities {
            batches: 1,
            coarse_capacity: 4096,
            fine_capacity: 16384,
            max_coarse: 1 << 20,
            max_fine: 1 << 20,
        };
        let plan = TilePlan::default();
        let need = [BatchTotals { coarse: 3000, fine: 100_000 }];
        assert!(overflowed(&caps, &need));
        let next = grow(plan, &caps, &need);
        assert!(next.fine_capacity as u64 >= 100_000 && next.batches == 1);
        assert!(next.coarse_capacity >= 4096, "capacities never shrink");
        assert_eq!(grow(next, &caps, &[BatchTotals { coarse: 10, fine: 10 }]), next);
        // A cut coarse list: its fine total is not trusted.
        let cut = [BatchTotals { coarse: 9000, fine: u32::MAX as u64 }];
        let after = grow(plan, &caps, &cut);
        assert!(after.coarse_capacity >= 9000);
        assert_eq!(after.fine_capacity, plan.fine_capacity);
        // Past the binding limit: more batches.
        let huge = [BatchTotals { coarse: 10, fine: 3 << 20 }];
        assert!(grow(plan, &caps, &huge).batches >= 4);
        assert!(!overflowed(&caps, &[BatchTotals { coarse: 4096, fine: 16384 }]));
    }
}
