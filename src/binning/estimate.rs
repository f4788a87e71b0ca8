//! The list entries a frame's lights will take, estimated on the CPU before the
//! frame, from each light's screen rectangle: what a host reserves
//! ([`Renderer::reserve_lists_for`](crate::Renderer::reserve_lists_for)) when it
//! switches to a scene with many lights.
//!
//! The lists' buffers otherwise learn their size from the totals of frames already
//! drawn, so the first frames after such a switch overflow and are shaded through
//! the overflow path (exact, but every pixel walks its coarse tile's light mask).
//! On SwiftShader in the browser that made the first frame of the sphere scene
//! with 100,000 lights at 320×180 take about 30 s against 0.2 s for the next.

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::radius::influence_radius;
use crate::scene::{Light, LightKind, Scene};
use crate::tile_grid::TileGrid;
use crate::view_lights::ViewLight;

/// Coarse and fine tile-list entries `lights` would take in a `width`×`height`
/// frame seen by `scene`'s camera with `tile_size`-pixel tiles and cutoff ε: per
/// light that is on, the tiles its bounding sphere's screen rectangle covers,
/// with the pixel of margin the GPU's rectangle has (shaders/shared/cull.wgsl,
/// `light_pixel_rect`). An upper bound of the tile lists the depth-mask and tiles
/// culling build: the GPU tests only the tiles of its own rectangle, which lies in
/// this one, and culls them further; cluster lists, one entry per depth slice a
/// light spans, can take more. The grid is the renderer's for that many point and
/// spot lights (on or off, as the renderer counts its places).
pub fn estimate_tile_lists<'a>(
    scene: &Scene,
    lights: impl IntoIterator<Item = &'a Light>,
    width: u32,
    height: u32,
    tile_size: u32,
    cutoff: f64,
) -> (u64, u64) {
    let view = scene.camera.view_matrix();
    let rot = DMat3::from_mat4(view);
    let clip = scene.camera.projection_matrix(width as f64 / height.max(1) as f64) * view;
    if width == 0 || height == 0 {
        return (0, 0);
    }
    let lights: Vec<&Light> = lights.into_iter().filter(|l| !matches!(l.kind, LightKind::Directional { .. })).collect();
    let grid = TileGrid::for_lights(width, height, tile_size, lights.len().min(u32::MAX as usize) as u32);
    let (mut coarse, mut fine) = (0u64, 0u64);
    for (i, l) in lights.into_iter().enumerate().filter(|(_, l)| l.on) {
        let position = match &l.kind {
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => *position,
            LightKind::Directional { .. } => continue,
        };
        let v = ViewLight::from_light(i, l, &view, &rot);
        let r = influence_radius(&v, cutoff).radius;
        if r < 0.0 {
            continue;
        }
        let Some([x0, y0, x1, y1]) = pixel_rect(&clip, &position, r, width, height) else { continue };
        let tiles = |size: u32| ((x1 / size - x0 / size + 1) * (y1 / size - y0 / size + 1)) as u64;
        fine += tiles(grid.tile_size);
        coarse += tiles(grid.coarse_size);
    }
    (coarse, fine)
}

/// The pixels (inclusive) a sphere covers at most: the projection of its box's
/// corners; the whole frame where the box straddles the eye's plane; `None` where it
/// lies wholly beyond one of the frustum's side planes or behind the eye.
fn pixel_rect(clip: &DMat4, centre: &DVec3, r: f64, width: u32, height: u32) -> Option<[u32; 4]> {
    let full = Some([0, 0, width - 1, height - 1]);
    if !r.is_finite() {
        return full;
    }
    let corners: [DVec4; 8] = std::array::from_fn(|k| {
        *clip * DVec4::from((*centre + DVec3::new(sign(k & 1), sign(k & 2), sign(k & 4)) * r, 1.0))
    });
    // Off screen: every corner beyond one side plane (homogeneous tests, right behind the eye too).
    let beyond = |f: &dyn Fn(&DVec4) -> bool| corners.iter().all(f);
    if beyond(&|p| p.w <= 0.0)
        || beyond(&|p| p.x > p.w)
        || beyond(&|p| p.x < -p.w)
        || beyond(&|p| p.y > p.w)
        || beyond(&|p| p.y < -p.w)
    {
        return None;
    }
    if corners.iter().any(|p| p.w <= 1e-9) {
        return full;
    }
    let (mut lo, mut hi) = (glam::DVec2::splat(f64::INFINITY), glam::DVec2::splat(f64::NEG_INFINITY));
    for p in &corners {
        let ndc = glam::DVec2::new(p.x, p.y) / p.w;
        lo = lo.min(ndc);
        hi = hi.max(ndc);
    }
    // NDC y points up, pixel y down; a pixel of margin, as the GPU's rectangle has.
    let px = |x: f64, m: f64| (((x + 1.0) * 0.5 * width as f64 + m).floor().max(0.0) as u32).min(width - 1);
    let py = |y: f64, m: f64| (((1.0 - y) * 0.5 * height as f64 + m).floor().max(0.0) as u32).min(height - 1);
    Some([px(lo.x, -1.0), py(hi.y, -1.0), px(hi.x, 1.0), py(lo.y, 1.0)])
}

fn sign(bit: usize) -> f64 {
    if bit == 0 {
        -1.0
    } else {
        1.0
    }
}
