//! What a frame's checks need of all lights, kept up to date light by light:
//! counts (which lighting variant), the three intensity sums of the pixel-sum
//! check, and a box around every point and spot light (the distance check).
//! A frame whose lights did not change reads these, not the lights.

use glam::{DMat4, DVec3};

use crate::scene::{Light, LightKind, MAX_LIGHT_DISTANCE};

#[derive(Clone, Debug, Default)]
pub(crate) struct Totals {
    /// Switched-on point and spot lights; of them, spot lights.
    pub local: u32,
    pub spot: u32,
    /// Switched-on lights with a specular or an ambient intensity.
    pub specular: u32,
    pub ambient: u32,
    /// Σ max(A), Σ max(D), Σ max(S) over switched-on lights, kept by adding
    /// and subtracting; `ops` and `peak` bound their rounding (see [`Self::sum_bound`]).
    sums: [f64; 3],
    peak: [f64; 3],
    ops: u64,
    /// Every point and spot light's position (on or off) lies in it; it only
    /// grows, so after removals it may be larger than needed (until a recount).
    bounds: Option<(DVec3, DVec3)>,
}

fn position(l: &Light) -> Option<DVec3> {
    match &l.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => Some(*position),
        LightKind::Directional { .. } => None,
    }
}

impl Totals {
    /// Adds (`sign` 1) or takes away (−1) one light.
    pub fn account(&mut self, l: &Light, sign: i32) {
        if sign > 0 {
            if let Some(p) = position(l) {
                self.grow_bounds(p);
            }
        }
        if !l.on {
            return;
        }
        let d = sign as i64;
        let add = |n: &mut u32, yes: bool| {
            if yes {
                *n = (*n as i64 + d) as u32;
            }
        };
        let local = position(l).is_some();
        add(&mut self.local, local);
        add(&mut self.spot, matches!(l.kind, LightKind::Spot { .. }));
        add(&mut self.specular, l.specular.max_element() > 0.0);
        add(&mut self.ambient, l.ambient.max_element() > 0.0);
        let terms = [l.ambient.max_element(), l.diffuse.max_element(), l.specular.max_element()];
        for ((sum, peak), term) in self.sums.iter_mut().zip(&mut self.peak).zip(terms) {
            *sum += sign as f64 * term;
            *peak = peak.max(*sum).max(term);
        }
        self.ops += 1;
    }

    /// Grows the box around the point and spot lights to hold `p`.
    pub fn grow_bounds(&mut self, p: DVec3) {
        self.bounds = Some(match self.bounds {
            None => (p, p),
            Some((lo, hi)) => (lo.min(p), hi.max(p)),
        });
    }

    /// Recounts from every light (when the running sums have taken many steps).
    pub fn recount<'a>(&mut self, lights: impl Iterator<Item = &'a Light>) {
        *self = Totals::default();
        for l in lights {
            self.account(l, 1);
        }
        // The recount's own additions are `ops` rounded steps (left as counted).
    }

    /// Steps since the last recount.
    pub fn ops(&self) -> u64 {
        self.ops
    }

    /// An upper bound on the largest sum at one pixel (the pixel-sum check's
    /// value) given the scene ambient's term and the largest material
    /// coefficients: each running sum is within `ops`·2⁻⁵²·peak of the exact one.
    pub fn sum_bound(&self, ambient_term: f64, k: [f64; 3]) -> f64 {
        let sum: f64 = ambient_term + (0..3).map(|i| self.sums[i] * k[i]).sum::<f64>();
        let slack: f64 = (0..3).map(|i| self.peak[i] * k[i]).sum::<f64>() * (self.ops as f64 + 4.0) * f64::EPSILON;
        sum * (1.0 + 8.0 * f64::EPSILON) + slack
    }

    /// Whether every point and spot light is surely within
    /// [`MAX_LIGHT_DISTANCE`] of the camera of `view` (false: check them one by one).
    pub fn surely_near(&self, view: &DMat4) -> bool {
        let Some((lo, hi)) = self.bounds else { return true };
        let eye = view.inverse().w_axis.truncate();
        let far = (eye - lo).abs().max((eye - hi).abs()).length();
        // The view matrix is orthonormal to 1e-5 (Camera::validate): lengths change by less than 1e-4.
        far.is_finite() && far * (1.0 + 1e-3) <= MAX_LIGHT_DISTANCE
    }
}
