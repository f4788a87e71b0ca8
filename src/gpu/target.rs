//! Which target sizes a device can render, checked before any GPU work: a
//! texture past the device's limits would otherwise fail inside wgpu (a
//! panic in the uncaptured-error handler, or a 1-pixel image for a zero side).

use crate::error::{Error, Result};
use crate::gpu::types::GpuTileBounds;
use crate::tile_grid::TileGrid;

/// Bytes per pixel of the largest per-pixel images the renderer holds: the
/// two G-buffer targets, the emission target and the two HDR images (all rgba32uint).
pub const IMAGE_BYTES_PER_PIXEL: u64 = 16;

/// Checks that a `width`×`height` frame fits the device, for every tile size
/// in `tile_sizes` (the renderer passes its own; the CLI its option):
/// - no side is zero;
/// - no side exceeds `max_texture_dimension_2d`;
/// - each 16-byte-per-pixel image, copied row-padded into a buffer (readback,
///   the dump), fits `max_buffer_size`;
/// - the lighting pass's 8×8 workgroups fit `max_compute_workgroups_per_dimension`;
/// - the per-tile bounds and list headers fit `max_storage_buffer_binding_size`.
pub fn check_target_size(limits: &wgpu::Limits, width: u32, height: u32, tile_sizes: &[u32]) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Target(format!("size {width}×{height} has a zero side")));
    }
    let max = limits.max_texture_dimension_2d;
    if width > max || height > max {
        return Err(Error::Target(format!(
            "size {width}×{height} exceeds the device's max_texture_dimension_2d {max}"
        )));
    }
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64;
    let row = (width as u64 * IMAGE_BYTES_PER_PIXEL).div_ceil(align) * align;
    let image = row * height as u64;
    if image > limits.max_buffer_size {
        return Err(Error::Target(format!(
            "size {width}×{height}: each 16-byte-per-pixel image (G-buffer, HDR) takes {image} bytes, beyond the \
             device's max_buffer_size {}",
            limits.max_buffer_size
        )));
    }
    let groups = limits.max_compute_workgroups_per_dimension as u64;
    let wg = crate::gpu::types::LIGHTING_WORKGROUP as u64;
    if (width as u64).div_ceil(wg) > groups || (height as u64).div_ceil(wg) > groups {
        return Err(Error::Target(format!(
            "size {width}×{height} needs more than the device's {groups} workgroups per dimension"
        )));
    }
    let binding = limits.max_storage_buffer_binding_size;
    for &tile in tile_sizes {
        let tiles = TileGrid::new(width, height, tile).n_tiles() as u64;
        let bounds = tiles * std::mem::size_of::<GpuTileBounds>() as u64;
        if bounds > binding {
            return Err(Error::Target(format!(
                "size {width}×{height} with {tile}-pixel tiles: the {tiles} tile bounds take {bounds} bytes, beyond \
                 the device's max_storage_buffer_binding_size {binding} (use larger tiles)"
            )));
        }
    }
    Ok(())
}

/// Frames in a row that use less than a quarter of the images held before
/// they are made smaller: a host drawing views of different sizes (a main
/// view and a minimap, two eyes of unequal size) alternates small and large
/// frames, which must not remake the images twice a frame.
pub const SHRINK_AFTER_FRAMES: u32 = 60;

/// Whether a `need`-sized frame uses less than a quarter of the `held` pixels.
pub fn uses_under_a_quarter(held: [u32; 2], need: [u32; 2]) -> bool {
    (need[0] as u64 * need[1] as u64) * 4 < held[0] as u64 * held[1] as u64
}

/// Gives a vector's spare capacity back when it holds more than four times its
/// length (and more than 64 KiB): what a big frame's per-light CPU arrays keep
/// after the lights are gone. Called under the renderer's headroom rule (see
/// `Renderer::fit_cpu`), it keeps twice the length.
pub fn fit_vec<T>(v: &mut Vec<T>) {
    let spare = v.capacity().saturating_sub(v.len()) * std::mem::size_of::<T>();
    if v.capacity() > 4 * v.len() && spare > 64 << 10 {
        v.shrink_to(2 * v.len());
    }
}

/// The size the renderer's per-pixel images are allocated at for a
/// `need`-sized frame, given what it holds (`held`), or None to keep them.
///
/// Dragging a window sends dozens of sizes a second; remaking five
/// full-size images for each would thrash. So once the size has changed, the
/// images are made with a quarter of headroom on each side (rounded up to 64
/// pixels, as bevy rounds its view targets up) and a frame renders into
/// their top-left `need` pixels. The first images are made at the frame's
/// size exactly: a host whose size never changes would otherwise clear and
/// hold up to 1.56× the pixels every frame for nothing. One rule decides both
/// ways: the images are remade at once when a frame does not fit, and when
/// `small_frames` frames in a row (this one included) used less than a
/// quarter of the pixels held, [`SHRINK_AFTER_FRAMES`] or more (a window made
/// much smaller gives its memory back, views of mixed sizes do not thrash).
/// `max` is the device's `max_texture_dimension_2d`, which the headroom never
/// passes.
pub fn target_capacity(held: Option<[u32; 2]>, need: [u32; 2], max: u32, small_frames: u32) -> Option<[u32; 2]> {
    let Some(h) = held else { return Some(need) };
    let fits = need[0] <= h[0] && need[1] <= h[1];
    if fits && (!uses_under_a_quarter(h, need) || small_frames < SHRINK_AFTER_FRAMES) {
        return None;
    }
    let grow = |n: u32| (n as u64 + n as u64 / 4).next_multiple_of(64).min(max as u64).max(n as u64) as u32;
    Some([grow(need[0]), grow(need[1])])
}

#[cfg(test)]
mod tests {
    use super::target_capacity;

    #[test]
    fn exact_first_then_headroom_grows_at_once_and_shrinks_after_frames_under_a_quarter() {
        assert_eq!(target_capacity(None, [640, 360], 8192, 0), Some([640, 360]), "the first images: exact");
        assert_eq!(target_capacity(Some([640, 360]), [640, 360], 8192, 0), None);
        let first = target_capacity(Some([640, 360]), [641, 360], 8192, 0).unwrap();
        assert_eq!(first, [832, 512], "a size change: headroom");
        assert_eq!(target_capacity(Some(first), [800, 450], 8192, 0), None, "fits in the headroom");
        let grown = target_capacity(Some(first), [1280, 720], 8192, 0).unwrap();
        assert_eq!(grown, [1600, 960]);
        assert_eq!(target_capacity(Some(grown), [800, 500], 8192, 100), None, "a quarter or more of the pixels used");
        assert_eq!(target_capacity(Some(grown), [640, 360], 8192, 59), None, "under a quarter, not for long enough");
        assert_eq!(target_capacity(Some(grown), [640, 360], 8192, 60), Some(first), "under a quarter for 60 frames");
        assert_eq!(target_capacity(Some([64, 64]), [8000, 10], 8192, 0), Some([8192, 64]), "never past the limit");
    }
}
