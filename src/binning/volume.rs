//! A cluster's volume in f64 — the frustum of a tile's pixel rectangle between
//! two slice depths — and the exact test of whether a light's influence reaches
//! any point of it: the slow, obvious twin of the GPU's box-and-planes test for
//! clusters (src/binning/exact.rs uses it).
//!
//! The volume is the intersection of half-spaces a·x ≤ b (four side planes,
//! the near slice plane, and the far one unless the slice goes to infinity).
//! The distance from a point to it is found by trying every face, edge and
//! vertex: the projection onto each set of one, two or three planes, kept
//! where it satisfies every half-space, the nearest kept one winning (exact
//! for a convex polyhedron, bounded or not).

use glam::DVec3;

use super::{TileGrid, SLICE_INFINITY};

pub use crate::scene::Frustum;

/// Half-spaces a·x ≤ b (a unit) and the box around them.
#[derive(Clone, Debug)]
pub struct Volume {
    planes: Vec<(DVec3, f64)>,
    pub lo: DVec3,
    pub hi: DVec3,
}

fn inside(planes: &[(DVec3, f64)], x: DVec3) -> bool {
    planes.iter().all(|(a, b)| a.dot(x) <= b + 1e-12 * (1.0 + b.abs() + x.length()))
}

impl Volume {
    /// Tile `tile`'s frustum (its pixel edges, not widened) between depths `w0 < w1`
    /// along −Z; `w1` = [`SLICE_INFINITY`] is unbounded.
    pub fn cluster(grid: &TileGrid, f: &Frustum, tile: usize, w0: f64, w1: f64) -> Volume {
        let (tx, ty) = (tile as u32 % grid.tiles_x, tile as u32 / grid.tiles_x);
        let (x0, y0) = (tx * grid.tile_size, ty * grid.tile_size);
        let (x1, y1) = ((x0 + grid.tile_size).min(grid.width), (y0 + grid.tile_size).min(grid.height));
        let (w, h) = (grid.width as f64, grid.height as f64);
        let ndc_x = |px: u32| px as f64 / w * 2.0 - 1.0;
        let ndc_y = |py: u32| 1.0 - py as f64 / h * 2.0;
        let sx0 = (ndc_x(x0) - f.offset[0]) / f.scale[0];
        let sx1 = (ndc_x(x1) - f.offset[0]) / f.scale[0];
        let sy0 = (ndc_y(y1) - f.offset[1]) / f.scale[1];
        let sy1 = (ndc_y(y0) - f.offset[1]) / f.scale[1];
        let (sx0, sx1) = (sx0.min(sx1), sx0.max(sx1));
        let (sy0, sy1) = (sy0.min(sy1), sy0.max(sy1));
        let infinite = w1 >= SLICE_INFINITY as f64;
        let mut planes = Vec::with_capacity(6);
        let (lo, hi);
        if f.orthographic {
            planes.extend([
                (DVec3::new(-1.0, 0.0, 0.0), -sx0),
                (DVec3::new(1.0, 0.0, 0.0), sx1),
                (DVec3::new(0.0, -1.0, 0.0), -sy0),
                (DVec3::new(0.0, 1.0, 0.0), sy1),
            ]);
            lo = DVec3::new(sx0, sy0, if infinite { f64::NEG_INFINITY } else { -w1 });
            hi = DVec3::new(sx1, sy1, -w0);
        } else {
            // x ≥ sx0·w with w = −z: −x − sx0·z ≤ 0, and so on.
            for (a, b) in [
                (DVec3::new(-1.0, 0.0, -sx0), 0.0),
                (DVec3::new(1.0, 0.0, sx1), 0.0),
                (DVec3::new(0.0, -1.0, -sy0), 0.0),
                (DVec3::new(0.0, 1.0, sy1), 0.0),
            ] {
                let n = a.length();
                planes.push((a / n, b / n));
            }
            let far = |s: f64, hi: bool| {
                if !infinite {
                    s * w1
                } else if (s > 0.0) == hi && s != 0.0 {
                    if hi {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    }
                } else {
                    s * w0
                }
            };
            lo = DVec3::new(
                (sx0 * w0).min(far(sx0, false)),
                (sy0 * w0).min(far(sy0, false)),
                if infinite { f64::NEG_INFINITY } else { -w1 },
            );
            hi = DVec3::new((sx1 * w0).max(far(sx1, true)), (sy1 * w0).max(far(sy1, true)), -w0);
        }
        planes.push((DVec3::Z, -w0));
        if !infinite {
            planes.push((DVec3::NEG_Z, w1));
        }
        Volume { planes, lo, hi }
    }

    /// The point of the volume nearest `c`.
    pub fn closest(&self, c: DVec3) -> DVec3 {
        if inside(&self.planes, c) {
            return c;
        }
        let p = &self.planes;
        let n = p.len();
        let mut best = None::<(f64, DVec3)>;
        let mut keep = |x: DVec3| {
            if inside(p, x) {
                let d = (x - c).length_squared();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, x));
                }
            }
        };
        for i in 0..n {
            // A face: c projected onto plane i.
            let (a, b) = p[i];
            keep(c - a * (a.dot(c) - b));
            for j in i + 1..n {
                // An edge: c projected onto the line of planes i and j.
                let (a2, b2) = p[j];
                let g = a.dot(a2);
                let det = 1.0 - g * g;
                if det > 1e-12 {
                    let (r1, r2) = (a.dot(c) - b, a2.dot(c) - b2);
                    let l1 = (r1 - g * r2) / det;
                    let l2 = (r2 - g * r1) / det;
                    keep(c - a * l1 - a2 * l2);
                }
                for &(a3, b3) in &p[j + 1..] {
                    // A vertex: where the three planes meet.
                    let m = glam::DMat3::from_cols(a, a2, a3).transpose();
                    if m.determinant().abs() > 1e-12 {
                        keep(m.inverse() * DVec3::new(b, b2, b3));
                    }
                }
            }
        }
        // A volume is never empty (w0 < w1), so some face, edge or vertex qualifies; were
        // none found, the point at infinity keeps the light out of the exact set (a
        // smaller set: never a "missing" light that does not reach).
        best.map_or(DVec3::INFINITY, |(_, x)| x)
    }

    /// The distance from `c` to the volume (0 inside).
    pub fn distance(&self, c: DVec3) -> f64 {
        (self.closest(c) - c).length()
    }

    /// The distance from `c` to the volume's box (a lower bound of [`Self::distance`]).
    pub fn box_distance(&self, c: DVec3) -> f64 {
        let d = (self.lo - c).max(c - self.hi).max(DVec3::ZERO);
        d.length()
    }
}

/// The point of the cone ∩ ball (apex `c`, unit `axis`, half-angle with cosine
/// `cos_a` ≥ 0, radius `r`) nearest `x`: the cone's projection, then the ball's
/// (for a ball centred on a convex cone's apex the two compose).
fn project_sector(x: DVec3, c: DVec3, axis: DVec3, cos_a: f64, r: f64) -> DVec3 {
    let v = x - c;
    let v1 = v.dot(axis);
    let vp = v - axis * v1;
    let rho = vp.length();
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    // (v1 ≥ 0: a zero-width cone is the ray, not the line.)
    let onto = if v1 * sin_a >= rho * cos_a && v1 >= 0.0 {
        v
    } else if rho * sin_a <= -v1 * cos_a || rho == 0.0 {
        DVec3::ZERO
    } else {
        let d = axis * cos_a + vp / rho * sin_a;
        d * v.dot(d)
    };
    let len = onto.length();
    c + if len > r { onto * (r / len) } else { onto }
}

/// Does the spot cone ∩ ball (apex `c`, unit `axis`, outer cosine `cos_outer`,
/// radius `r`) reach the volume? A cone wider than 90° is tested as its 90°
/// half-space (a subset: such a spot may be left out of an exact set it
/// belongs to, never put in one it does not). Alternating projections between
/// the two convex sets; a point of the volume inside the sector (within
/// 10⁻¹⁰ of the scale) ends it.
pub fn sector_reaches(v: &Volume, c: DVec3, axis: DVec3, cos_outer: f64, r: f64) -> bool {
    let cos_a = cos_outer.clamp(0.0, 1.0);
    let mut x = v.closest(c);
    // The scale of the question: where the light and the volume's nearest point are (finite
    // whatever r, which may be infinite).
    let tol = 1e-10 * (c.length() + x.length() + 1.0);
    if !tol.is_finite() {
        return false;
    }
    for _ in 0..400 {
        let y = project_sector(x, c, axis, cos_a, r);
        if (y - x).length() <= tol {
            return true;
        }
        let next = v.closest(y);
        if (next - y).length() <= tol {
            return true;
        }
        if (next - x).length() <= tol * 1e-3 {
            // Converged to a gap between the sets.
            return false;
        }
        x = next;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frustum() -> Frustum {
        Frustum { scale: [1.0, 1.0], offset: [0.0, 0.0], near: 0.1, far: f64::INFINITY, orthographic: false }
    }

    #[test]
    fn distances_to_a_cluster() {
        let grid = TileGrid::new(32, 32, 16);
        // Tile 0: the top-left quarter, u ∈ [−1, 0], v ∈ [0, 1], depths 1..2.
        let v = Volume::cluster(&grid, &frustum(), 0, 1.0, 2.0);
        assert_eq!(v.distance(DVec3::new(-0.5, 0.5, -1.5)), 0.0);
        // Straight in front of the near face.
        assert!((v.distance(DVec3::new(-0.5, 0.5, -0.5)) - 0.5).abs() < 1e-12);
        // Beside the right side plane x = 0 at depth 1.5 (the plane through the eye).
        assert!((v.distance(DVec3::new(0.3, 0.5, -1.5)) - 0.3).abs() < 1e-12);
        // Past the near face's corner (0, 0, −1): a vertex.
        let d = v.distance(DVec3::new(0.1, -0.1, -0.9));
        assert!((d - (0.03f64).sqrt()).abs() < 1e-12, "{d}");
        // An unbounded last slice holds everything far behind.
        let inf = Volume::cluster(&grid, &frustum(), 0, 2.0, SLICE_INFINITY as f64);
        assert_eq!(inf.distance(DVec3::new(-1e6, 1e6, -1.5e6)), 0.0);
        assert!(inf.box_distance(DVec3::new(-1e6, 1e6, -1.5e6)) == 0.0);
    }

    #[test]
    fn a_cone_reaches_what_it_points_at() {
        let grid = TileGrid::new(32, 32, 16);
        let v = Volume::cluster(&grid, &frustum(), 0, 1.0, 2.0);
        let c = DVec3::new(2.0, 0.5, -1.5);
        let cos30 = (30f64).to_radians().cos();
        // Pointing at the cluster (towards −X), and away from it.
        assert!(sector_reaches(&v, c, DVec3::NEG_X, cos30, 10.0));
        assert!(!sector_reaches(&v, c, DVec3::X, cos30, 10.0));
        // Pointing along −Z past it: the nearest direction into the cluster is towards
        // (0, 0.5, −2), atan(2) = 63.4° off the axis.
        let narrow = (60f64).to_radians().cos();
        let wide = (66f64).to_radians().cos();
        let c = DVec3::new(2.0, 0.5, -1.0);
        assert!(!sector_reaches(&v, c, DVec3::NEG_Z, narrow, 10.0));
        assert!(sector_reaches(&v, c, DVec3::NEG_Z, wide, 10.0));
        // Too short to get there; and an infinite radius facing away still misses.
        assert!(!sector_reaches(&v, DVec3::new(2.0, 0.5, -1.5), DVec3::NEG_X, cos30, 1.5));
        assert!(!sector_reaches(&v, DVec3::new(2.0, 0.5, -1.5), DVec3::X, cos30, f64::INFINITY));
        assert!(sector_reaches(&v, DVec3::new(2.0, 0.5, -1.5), DVec3::NEG_X, cos30, f64::INFINITY));
        // A zero-width cone is a ray: pointing away from the cluster it misses it.
        assert!(!sector_reaches(&v, DVec3::new(-0.5, 0.5, -3.0), DVec3::NEG_Z, 1.0, 10.0));
        assert!(sector_reaches(&v, DVec3::new(-0.5, 0.5, -3.0), DVec3::Z, 1.0, 10.0));
    }
}
