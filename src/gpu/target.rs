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
