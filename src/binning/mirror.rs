//! The binning passes in f32 on the CPU, written to read line by line like
//! shaders/shared/cull.wgsl, tile_bounds.wgsl, bin_coarse.wgsl and
//! bin_fine.wgsl, so a test can say exactly which tile missed which light.

use glam::Vec3;

use super::{TileGrid, TileLists};
use crate::gpu::types::{GpuBinParams, GpuCullLight, GpuTileBounds, LIGHT_SPOT};
use crate::images::GBufferImage;

const BIG: f32 = 3.0e38;
const BIG_RADIUS: f32 = 1.0e30;

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn sphere_meets_box(c: Vec3, r: f32, lo: Vec3, hi: Vec3) -> bool {
    if r < 0.0 {
        return false;
    }
    let d = (lo - c).max(c - hi).max(Vec3::ZERO);
    d.dot(d) <= r * r
}

fn depth_slice(z: f32, z0: f32, z1: f32) -> i32 {
    let scale = 32.0 / (z1 - z0).max(1e-30);
    (((z - z0) * scale).floor() as i32).clamp(0, 31)
}

fn depth_mask_meets(cz: f32, r: f32, b: &GpuTileBounds) -> bool {
    if b.depth_mask == u32::MAX || r >= BIG_RADIUS {
        return true;
    }
    let s0 = (depth_slice(cz - r, b.lo[2], b.hi[2]) - 1).max(0);
    let s1 = (depth_slice(cz + r, b.lo[2], b.hi[2]) + 1).min(31);
    let width = (s1 - s0 + 1) as u32;
    let range = if width < 32 { ((1u32 << width) - 1) << s0 as u32 } else { u32::MAX };
    b.depth_mask & range != 0
}

fn cone_meets_box(apex: Vec3, axis: Vec3, cos_a: f32, sin_a: f32, len: f32, lo: Vec3, hi: Vec3) -> bool {
    let e = 0.5 * (hi - lo);
    let c = 0.5 * (lo + hi);
    let v = c - apex;
    let v1 = v.dot(axis);
    let margin = 1e-5 * (v.length() + e.length()) + 4e-6 * (apex.length() + c.length());
    let along = axis.abs().dot(e);
    if v1 + along < -margin || v1 - along > len + margin {
        return false;
    }
    let p1 = v - v1 * axis;
    let perp = p1 - p1.dot(axis) * axis;
    let pl = perp.length();
    if pl <= margin {
        return true;
    }
    let n = (cos_a / pl) * perp - sin_a * axis;
    v.dot(n) - n.abs().dot(e) <= margin
}

/// shared/cull.wgsl `light_meets_tile` (with HAS_SPOT).
pub fn light_meets_tile(light: &GpuCullLight, b: &GpuTileBounds) -> bool {
    if b.covered == 0 {
        return false;
    }
    let (lo, hi, c) = (v3(b.lo), v3(b.hi), v3(light.center));
    if !sphere_meets_box(c, light.radius, lo, hi) {
        return false;
    }
    let dc = c.dot(v3(b.axis));
    let tol = 4e-6 * (c.length() + light.radius + lo.abs().max(hi.abs()).length());
    if dc - light.radius > b.slab_hi + tol || dc + light.radius < b.slab_lo - tol {
        return false;
    }
    if !depth_mask_meets(c.z, light.radius, b) {
        return false;
    }
    if light.kind == LIGHT_SPOT && !sphere_meets_box(c, light.ambient_radius, lo, hi) {
        return cone_meets_box(c, v3(light.axis), light.cos_outer, light.sin_outer, light.radius, lo, hi);
    }
    true
}

fn perspective_extent(ca: f32, cw: f32, r: f32, near: f32) -> [f32; 2] {
    if cw + r < near {
        return [1.0, -1.0];
    }
    let d2 = ca * ca + cw * cw;
    if r >= BIG_RADIUS || d2 <= r * r {
        return [-BIG_RADIUS, BIG_RADIUS];
    }
    let (mut lo, mut hi) = (BIG_RADIUS, -BIG_RADIUS);
    let t = (d2 - r * r).sqrt();
    let dn = near - cw;
    let no_chord = dn * dn >= r * r;
    for s in [-1.0f32, 1.0] {
        let pa = t * (t * ca - s * r * cw) / d2;
        let pw = t * (t * cw + s * r * ca) / d2;
        if pw > 0.0 && (pw >= near || no_chord) {
            lo = lo.min(pa / pw);
            hi = hi.max(pa / pw);
        }
    }
    if !no_chord {
        let h = (r * r - dn * dn).sqrt();
        lo = lo.min((ca - h) / near);
        hi = hi.max((ca + h) / near);
    }
    [lo, hi]
}

/// shared/cull.wgsl `frustum_slopes`: (sx0, sx1, sy0, sy1).
fn frustum_slopes(rect: [f32; 4], p: &GpuBinParams) -> [f32; 4] {
    let (w, h) = (p.size[0] as f32, p.size[1] as f32);
    let nx0 = (rect[0] - 0.5) / w * 2.0 - 1.0;
    let nx1 = (rect[2] + 0.5) / w * 2.0 - 1.0;
    let ny0 = 1.0 - (rect[3] + 0.5) / h * 2.0;
    let ny1 = 1.0 - (rect[1] - 0.5) / h * 2.0;
    let (ox, oy) = (p.proj_offset[0], p.proj_offset[1]);
    [
        (nx0 - ox) / p.proj_scale[0],
        (nx1 - ox) / p.proj_scale[0],
        (ny0 - oy) / p.proj_scale[1],
        (ny1 - oy) / p.proj_scale[1],
    ]
}

/// shared/cull.wgsl `sphere_meets_frustum`.
fn sphere_meets_frustum(c: [f32; 3], r: f32, rect: [f32; 4], p: &GpuBinParams) -> bool {
    if r >= BIG_RADIUS {
        return true;
    }
    let [sx0, sx1, sy0, sy1] = frustum_slopes(rect, p);
    let rm = r * 1.00001 + 1e-6 * v3(c).length();
    if p.ortho != 0 {
        return c[0] + rm >= sx0 && c[0] - rm <= sx1 && c[1] + rm >= sy0 && c[1] - rm <= sy1;
    }
    let left = c[0] + sx0 * c[2] + rm * (1.0 + sx0 * sx0).sqrt();
    let right = -c[0] - sx1 * c[2] + rm * (1.0 + sx1 * sx1).sqrt();
    let bottom = c[1] + sy0 * c[2] + rm * (1.0 + sy0 * sy0).sqrt();
    let top = -c[1] - sy1 * c[2] + rm * (1.0 + sy1 * sy1).sqrt();
    left >= 0.0 && right >= 0.0 && bottom >= 0.0 && top >= 0.0
}

/// bin_fine.wgsl `tile_rect`.
fn tile_rect(grid: &TileGrid, t: usize) -> [f32; 4] {
    let (ox, oy) = ((t as u32 % grid.tiles_x) * grid.tile_size, (t as u32 / grid.tiles_x) * grid.tile_size);
    let (ex, ey) = ((ox + grid.tile_size).min(grid.width) - 1, (oy + grid.tile_size).min(grid.height) - 1);
    [ox as f32, oy as f32, ex as f32 + 1.0, ey as f32 + 1.0]
}

/// shared/cull.wgsl `light_pixel_rect`: (x0, y0, x1, y1) in pixels; empty when x0 > x1.
pub fn light_pixel_rect(c: [f32; 3], r: f32, p: &GpuBinParams) -> [f32; 4] {
    const EMPTY: [f32; 4] = [1.0, 1.0, -1.0, -1.0];
    if r < 0.0 {
        return EMPTY;
    }
    let (ex, ey);
    if p.ortho != 0 {
        if -c[2] + r < p.near {
            return EMPTY;
        }
        ex = [c[0] - r, c[0] + r];
        ey = [c[1] - r, c[1] + r];
    } else {
        ex = perspective_extent(c[0], -c[2], r, p.near);
        ey = perspective_extent(c[1], -c[2], r, p.near);
        if ex[0] > ex[1] || ey[0] > ey[1] {
            return EMPTY;
        }
    }
    let (w, h) = (p.size[0] as f32, p.size[1] as f32);
    let ndc = |e: f32, axis: usize| (e * p.proj_scale[axis] + p.proj_offset[axis]).clamp(-4.0, 4.0);
    let sx = [ndc(ex[0], 0), ndc(ex[1], 0)];
    let sy = [ndc(ey[0], 1), ndc(ey[1], 1)];
    [
        (sx[0] + 1.0) * 0.5 * w - 1.0,
        (1.0 - sy[1]) * 0.5 * h - 1.0,
        (sx[1] + 1.0) * 0.5 * w + 1.0,
        (1.0 - sy[0]) * 0.5 * h + 1.0,
    ]
}

/// shared/cull.wgsl `rect_tiles`: inclusive (tx0, ty0, tx1, ty1), or None.
fn rect_tiles(rect: [f32; 4], tile: u32, grid: [u32; 2], size: [u32; 2]) -> Option<[u32; 4]> {
    let (sw, sh) = (size[0] as f32, size[1] as f32);
    if rect[0] > rect[2] || rect[2] < 0.0 || rect[3] < 0.0 || rect[0] >= sw || rect[1] >= sh {
        return None;
    }
    let lo = [rect[0].max(0.0) as u32 / tile, rect[1].max(0.0) as u32 / tile];
    let hi = [
        (rect[2].min(sw - 1.0) as u32 / tile).min(grid[0] - 1),
        (rect[3].min(sh - 1.0) as u32 / tile).min(grid[1] - 1),
    ];
    Some([lo[0], lo[1], hi[0], hi[1]])
}

fn empty_bounds() -> GpuTileBounds {
    GpuTileBounds {
        lo: [BIG; 3],
        covered: 0,
        hi: [-BIG; 3],
        slab_lo: 0.0,
        axis: [0.0; 3],
        slab_hi: 0.0,
        depth_mask: u32::MAX,
        ..Default::default()
    }
}

fn fold(b: &mut GpuTileBounds, lo: [f32; 3], hi: [f32; 3], covered: u32) {
    for k in 0..3 {
        b.lo[k] = b.lo[k].min(lo[k]);
        b.hi[k] = b.hi[k].max(hi[k]);
    }
    b.covered += covered;
}

const GROW_UP: f32 = 1.0 + 1.0 / 1048576.0;
/// tile_bounds.wgsl `BOX_LIMIT`.
const BOX_LIMIT: f32 = 4.0e18;
const GROW_DOWN: f32 = 1.0 - 1.0 / 1048576.0;

/// tile_bounds.wgsl `grow_lo`.
fn grow_lo(v: f32) -> f32 {
    v * if v > 0.0 { GROW_DOWN } else { GROW_UP }
}

/// tile_bounds.wgsl `grow_hi`.
fn grow_hi(v: f32) -> f32 {
    v * if v > 0.0 { GROW_UP } else { GROW_DOWN }
}

/// tile_bounds.wgsl `frustum_box`: tile t's frustum between depths w0 ≤ w1.
fn frustum_box(grid: &TileGrid, p: &GpuBinParams, t: usize, w0: f32, w1: f32) -> GpuTileBounds {
    let [sx0, sx1, sy0, sy1] = frustum_slopes(tile_rect(grid, t), p);
    let (lo, hi) = if p.ortho != 0 {
        ([sx0, sy0, -w1], [sx1, sy1, -w0])
    } else {
        (
            [(sx0 * w0).min(sx0 * w1), (sy0 * w0).min(sy0 * w1), -w1],
            [(sx1 * w0).max(sx1 * w1), (sy1 * w0).max(sy1 * w1), -w0],
        )
    };
    GpuTileBounds {
        lo: lo.map(|v| grow_lo(v).clamp(-BOX_LIMIT, BOX_LIMIT)),
        covered: 1,
        hi: hi.map(|v| grow_hi(v).clamp(-BOX_LIMIT, BOX_LIMIT)),
        slab_lo: 0.0,
        axis: [0.0; 3],
        slab_hi: 0.0,
        depth_mask: u32::MAX,
        ..Default::default()
    }
}

/// tile_bounds.wgsl `from_pixels` and `merge`: fine boxes (and, for the depth mask, slabs
/// and masks; for tiles, the frustum boxes between the pixels' depths; for clusters,
/// every cell's frustum slab), coarse boxes.
pub fn tile_bounds(grid: &TileGrid, p: &GpuBinParams, gb: &GBufferImage) -> (Vec<GpuTileBounds>, Vec<GpuTileBounds>) {
    if p.culling == super::Culling::Clusters.code() {
        let table = super::SliceTable::from_gpu(&p.slice_table, p.slices);
        let n = grid.n_tiles();
        let fine: Vec<GpuTileBounds> = (0..grid.n_cells())
            .map(|c| {
                let (w0, w1) = table.range((c / n) as u32);
                frustum_box(grid, p, c % n, w0, w1)
            })
            .collect();
        let mut coarse = vec![empty_bounds(); grid.n_coarse()];
        for (c, b) in fine.iter().enumerate() {
            fold(&mut coarse[grid.parent(c % n)], b.lo, b.hi, b.covered);
        }
        return (fine, coarse);
    }
    let mut fine = vec![empty_bounds(); grid.n_tiles()];
    let mut slabs = vec![[BIG, -BIG]; grid.n_tiles()];
    for (t, b) in fine.iter_mut().enumerate() {
        let (tx, ty) = (t as u32 % grid.tiles_x, t as u32 / grid.tiles_x);
        let cx = (tx * grid.tile_size + grid.tile_size / 2).min(grid.width - 1);
        let cy = (ty * grid.tile_size + grid.tile_size / 2).min(grid.height - 1);
        let c = (cy * grid.width + cx) as usize;
        if gb.material(c).is_some() {
            b.axis = gb.normal(c);
        }
    }
    for y in 0..grid.height {
        for x in 0..grid.width {
            let i = (y * grid.width + x) as usize;
            if gb.position[i][3] != 0 {
                let p = gb.position(i);
                let t = grid.tile_of(x, y);
                fold(&mut fine[t], p, p, 1);
                let d = v3(p).dot(v3(fine[t].axis));
                slabs[t] = [slabs[t][0].min(d), slabs[t][1].max(d)];
            }
        }
    }
    for (b, s) in fine.iter_mut().zip(&slabs) {
        if b.covered != 0 && b.axis != [0.0; 3] {
            (b.slab_lo, b.slab_hi) = (s[0], s[1]);
        } else {
            b.axis = [0.0; 3];
        }
        if b.covered != 0 {
            b.depth_mask = 0;
        }
    }
    for y in 0..grid.height {
        for x in 0..grid.width {
            let i = (y * grid.width + x) as usize;
            if gb.position[i][3] != 0 {
                let b = &mut fine[grid.tile_of(x, y)];
                b.depth_mask |= 1 << depth_slice(gb.position(i)[2], b.lo[2], b.hi[2]);
            }
        }
    }
    if p.culling == super::Culling::Tiles.code() {
        for (t, b) in fine.iter_mut().enumerate() {
            if b.covered != 0 {
                let mut f = frustum_box(grid, p, t, -b.hi[2], -b.lo[2]);
                (f.lo[2], f.hi[2], f.covered) = (b.lo[2], b.hi[2], b.covered);
                *b = f;
            } else {
                b.axis = [0.0; 3];
            }
        }
    }
    let mut coarse = vec![empty_bounds(); grid.n_coarse()];
    for (t, b) in fine.iter().enumerate() {
        if b.covered != 0 {
            fold(&mut coarse[grid.parent(t)], b.lo, b.hi, b.covered);
        }
    }
    // Empty tiles are reset whole, as write_bounds does.
    for b in fine.iter_mut().chain(coarse.iter_mut()) {
        if b.covered == 0 {
            *b = empty_bounds();
        }
    }
    (fine, coarse)
}

/// The CPU mirror's result: coarse and fine lists of one batch.
pub struct CpuBinning {
    pub coarse: Vec<Vec<u32>>,
    pub fine: TileLists,
}

/// Bins lights `p.light_begin .. p.light_begin + p.light_count` of `lights`
/// exactly as the GPU passes do (in f32), from the G-buffer the GPU wrote.
pub fn cpu_binning(grid: &TileGrid, p: &GpuBinParams, lights: &[GpuCullLight], gb: &GBufferImage) -> CpuBinning {
    let (fine_bounds, coarse_bounds) = tile_bounds(grid, p, gb);
    // bin_coarse.wgsl: lights in ascending order, so each coarse list comes out ascending.
    let mut coarse = vec![Vec::new(); grid.n_coarse()];
    for i in 0..p.light_count {
        let index = p.light_begin + i;
        let light = &lights[index as usize];
        let rect = light_pixel_rect(light.center, light.radius, p);
        let Some(t) = rect_tiles(rect, p.coarse_size, p.coarse, p.size) else { continue };
        for ty in t[1]..=t[3] {
            for tx in t[0]..=t[2] {
                let ct = (ty * p.coarse[0] + tx) as usize;
                if light_meets_tile(light, &coarse_bounds[ct]) {
                    coarse[ct].push(index);
                }
            }
        }
    }
    // bin_fine.wgsl: each fine tile filters its parent's list in order.
    let mut offsets = vec![0u32];
    let mut entries = Vec::new();
    for (c, b) in fine_bounds.iter().enumerate() {
        if b.covered != 0 {
            let t = grid.tile_of_cell(c);
            let rect = tile_rect(grid, t);
            for &index in &coarse[grid.parent(t)] {
                let l = &lights[index as usize];
                if light_meets_tile(l, b) && sphere_meets_frustum(l.center, l.radius, rect, p) {
                    entries.push(index);
                }
            }
        }
        offsets.push(entries.len() as u32);
    }
    let covered = fine_bounds.iter().map(|b| b.covered).collect();
    let culling = super::Culling::from_code(p.culling);
    let slices = if p.slices > 1 { super::SliceTable::from_gpu(&p.slice_table, p.slices) } else { Default::default() };
    CpuBinning { coarse, fine: TileLists { grid: *grid, culling, slices, offsets, entries, covered } }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spot looking down −Z (outer cone 20°) beside a box long in z and thin in x: the
    /// cone passes 0.6 beyond the box's nearest corner, though it reaches the box's
    /// bounding sphere (Wronski's test alone would list it); the same box moved into the cone is met.
    #[test]
    fn a_cone_passing_a_long_boxs_corner_is_culled_by_the_boxs_support() {
        let a = 20f32.to_radians();
        let spot = GpuCullLight {
            center: [0.0; 3],
            radius: 20.0,
            axis: [0.0, 0.0, -1.0],
            ambient_radius: -1.0,
            cos_outer: a.cos(),
            sin_outer: a.sin(),
            kind: LIGHT_SPOT,
            _pad0: 0,
        };
        let tile = |x0: f32| GpuTileBounds {
            lo: [x0, -0.1, -12.0],
            covered: 1,
            hi: [x0 + 0.4, 0.1, -2.0],
            slab_lo: -1e30,
            axis: [0.0; 3],
            slab_hi: 1e30,
            depth_mask: u32::MAX,
            ..Default::default()
        };
        let (lo, hi) = (v3(tile(5.0).lo), v3(tile(5.0).hi));
        let (s, r) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
        // The bounding sphere is within the cone's reach: the old test kept the light.
        let dist = a.cos() * s.x - (-s.z) * a.sin();
        assert!(dist < r, "the setup must fool the sphere test: {dist} vs {r}");
        assert!(!light_meets_tile(&spot, &tile(5.0)));
        // At z = −12 the cone is 4.37 wide: a box from x = 4 reaches into it.
        assert!(light_meets_tile(&spot, &tile(4.0)));
        // The mirror image, on the −x side.
        assert!(!light_meets_tile(&spot, &tile(-5.4)));
        let boxed = |c: [f32; 3], e: [f32; 3]| GpuTileBounds {
            lo: [c[0] - e[0], c[1] - e[1], c[2] - e[2]],
            hi: [c[0] + e[0], c[1] + e[1], c[2] + e[2]],
            ..tile(0.0)
        };
        // Wide in x, on the −x side: its corner at (−2.7, z = −8) is inside the cone (2.91 wide
        // there), which the support's |n| finds (n's x is negative there: without |·|, culled).
        assert!(light_meets_tile(&spot, &boxed([-5.2, 0.0, -7.0], [2.5, 0.1, 1.0])));
        // Behind the apex but reaching past it along −z, close to the axis (|axis|'s job).
        assert!(light_meets_tile(&spot, &boxed([0.0, 0.0, 1.0], [0.2, 0.2, 2.0])));
        // Wholly behind the apex (the apex's plane decides); past the cone's length (the ball's test
        // does, before the cone's); holding the apex.
        assert!(!light_meets_tile(&spot, &boxed([0.0, 0.0, 2.0], [1.0, 1.0, 0.5])));
        assert!(!light_meets_tile(&spot, &boxed([0.0, 0.0, -27.5], [1.0, 1.0, 2.5])));
        assert!(light_meets_tile(&spot, &boxed([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])));
        // A tilted cone (45° between −z and +x): a box 74° off its axis is culled, one on it is met.
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let tilted = GpuCullLight { axis: [h, 0.0, -h], ..spot };
        assert!(!light_meets_tile(&tilted, &boxed([-5.5, 0.0, -10.0], [0.5, 0.5, 1.0])));
        assert!(light_meets_tile(&tilted, &boxed([7.0, 0.0, -7.0], [0.5, 0.5, 0.5])));
    }
}
