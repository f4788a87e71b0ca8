//! The lights-per-tile heatmap over the host's view, drawn on the GPU from the
//! last frame's lists (src/passes/heatmap.rs): what a live host shows where a
//! headless one would read the lists back (`read_tile_lists`, src/heatmap.rs).

use super::{RenderTarget, Renderer};
use crate::error::{Error, Result};
use crate::passes::heatmap::{HeatmapDraw, HeatmapPass};

impl Renderer {
    /// Records the heatmap of the last encoded frame over `target`'s view (the frame's
    /// rectangle): each covered pixel tinted by the length of its list, 0 to the frame's
    /// longest list on [`crate::low_level::heatmap::ramp`], 60 % over the image. Record it
    /// after that frame's [`Self::encode`]; nothing is read back or waited for. Returns
    /// false (and records nothing) when the last frame was not tiled (brute force, or no
    /// point or spot lights) or the target has no view. A frame of several batches of
    /// lights shows its last batch's lists.
    pub fn encode_heatmap(&mut self, encoder: &mut wgpu::CommandEncoder, target: &RenderTarget) -> Result<bool> {
        self.check_lost("Renderer::encode_heatmap")?;
        let (Some(view), Some(info), Some(targets)) = (target.view, self.last_info, self.targets.as_ref()) else {
            return Ok(false);
        };
        let Some(grid) = info.grid else { return Ok(false) };
        if (grid.width, grid.height) != (target.width, target.height) {
            return Err(Error::Target(format!(
                "encode_heatmap: the target is {}×{}, the last frame {}×{}",
                target.width, target.height, grid.width, grid.height
            )));
        }
        if self.heatmap_pass.is_none() {
            self.heatmap_pass = Some(HeatmapPass::new(&self.device)?);
        }
        let draw = HeatmapDraw {
            bin_params: &self.tiles.params,
            lists: &self.tiles.fine_lists.buffer,
            position: &targets.gbuffer.position_view,
            compact: self.gbuffer_key.compact,
            cells: grid.n_cells() as u32,
            view,
            format: target.format,
            rect: [target.origin[0], target.origin[1], target.width, target.height],
        };
        let pass = self.heatmap_pass.as_mut().expect("made above");
        pass.record(&self.device, &self.queue, encoder, &draw)?;
        Ok(true)
    }
}
