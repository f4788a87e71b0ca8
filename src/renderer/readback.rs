//! What a host asks back of the last frame: its lights, lists, pass times,
//! images and list totals. The `read_*` calls wait for the GPU: they are the
//! host's explicit request, never part of a frame.

use super::targets::SizedTargets;
use super::{FrameInfo, LayerTotals, ListTotals, Renderer};
use crate::binning::{TileGrid, TileLists};
use crate::error::{Error, Result};
use crate::gpu::readback::{read_buffer, read_buffer_range, read_texture_region};
use crate::gpu::timer::PassTimes;
use crate::gpu::types::*;
use crate::images::{CompactDecode, GBufferImage, HdrImage};
use crate::view_lights::ViewLights;

impl Renderer {
    /// The newest list totals that have come back from the GPU (never waits);
    /// the frame they belong to is in [`ListTotals::frame`].
    pub fn list_totals(&mut self) -> Option<ListTotals> {
        self.take_totals();
        self.latest_totals
    }

    /// `Culling::Auto`'s state after the statistics that have come back (never
    /// waits): its choice for the next frame (which runs the depth mask instead where
    /// clusters cannot bin its size) and the statistic it was chosen from.
    pub fn auto_culling(&mut self) -> crate::binning::AutoCulling {
        self.take_totals();
        self.auto_culling
    }

    /// The newest transparent-layer counters that have come back (never waits).
    pub fn layer_totals(&mut self) -> Option<LayerTotals> {
        self.take_totals();
        self.latest_layers
    }

    /// The last frame's transparent-layer counters, waiting for the GPU to
    /// finish it (its commands must have been submitted); an error unless it
    /// drew layers. The layer buffer grows from them as from counters that come
    /// back by themselves.
    pub fn read_layer_totals(&mut self) -> Result<LayerTotals> {
        self.check_lost("Renderer::read_layer_totals")?;
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        let Some(capacity) = self.last_layers else {
            return Err(Error::Readback("the last frame drew no transparent layers".into()));
        };
        let _ = self.totals.wait_for(&self.device, info.frame);
        self.take_totals();
        if let Some(t) = self.latest_layers.filter(|t| t.frame == info.frame) {
            return Ok(t);
        }
        let bytes =
            read_buffer(&self.device, &self.queue, &self.layer_buffer.buffer, super::totals::LAYER_COUNTER_BYTES)?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(LayerTotals::from_words(info.frame, capacity, &words))
    }

    /// The list totals of the last tiled frame, waiting for the GPU to finish
    /// it (its commands must have been submitted).
    pub fn read_list_totals(&mut self) -> Result<ListTotals> {
        self.check_lost("Renderer::read_list_totals")?;
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        if info.grid.is_none() {
            return Err(Error::Readback("the last frame was not tiled".into()));
        }
        let waited = self.totals.wait_for(&self.device, info.frame);
        self.take_totals();
        if let Some(t) = self.latest_totals.filter(|t| t.frame == info.frame) {
            return Ok(t);
        }
        // The mapping scheduled at the submit did not come back (seen intermittently on
        // lavapipe, cause not found): a single batch's totals are still in the list
        // buffers, so read them there (this call waits anyway).
        let caps = self.last_caps.filter(|c| c.batches == 1);
        let (Some(caps), Some(grid)) = (caps, info.grid) else {
            waited?;
            return Err(Error::Readback(format!("frame {}'s list totals never came back", info.frame)));
        };
        let word = |buffer: &wgpu::Buffer, index: u64| -> Result<u64> {
            let bytes = read_buffer_range(&self.device, &self.queue, buffer, index * 4, 4)?;
            Ok(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as u64)
        };
        let batch = super::plan::BatchTotals {
            coarse: word(&self.tiles.block_offsets.buffer, self.tiles.coarse_blocks())?,
            fine: word(&self.tiles.fine_lists.buffer, grid.n_cells() as u64)?,
        };
        if self.last_auto {
            let bytes =
                read_buffer(&self.device, &self.queue, &self.tiles.auto_stats, crate::gpu::tiles::AUTO_STATS_BYTES)?;
            let w: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
            self.auto_culling.observe(crate::binning::AutoStatistic::from_words(info.frame, &w));
        }
        let overflowed = super::plan::overflowed(&caps, &[batch]);
        if overflowed {
            self.stats.list_overflows += 1;
        }
        self.plan = super::plan::grow(self.plan, &caps, &[batch]);
        let t = ListTotals {
            frame: info.frame,
            batches: 1,
            list_entries: batch.fine,
            coarse_entries: batch.coarse,
            overflowed,
        };
        self.latest_totals = Some(t);
        Ok(t)
    }

    /// The view-space lights of the last frame, in f64 (what the CPU reference
    /// shades with); empty unless [`Self::keep_lights`] was on for it.
    pub fn last_view_lights(&self) -> &ViewLights {
        &self.data.view_lights
    }

    /// What the last frame did (None before the first).
    pub fn last_frame(&self) -> Option<FrameInfo> {
        self.last_info
    }

    /// The influence radii (f64) binning used for each point/spot light of the
    /// last tiled frame; empty unless [`Self::keep_lights`] was on for it.
    pub fn last_radii(&self) -> &[crate::binning::LightRadii] {
        &self.data.radii
    }

    /// The CPU twin's culling records of the last tiled frame (one per place,
    /// made in f64 from the lights as binning/radius.rs says); empty unless
    /// [`Self::keep_lights`] was on for it. The GPU's own are
    /// [`Self::read_light_records`]'s; tests hold one to the other.
    pub fn last_cpu_culling(&self) -> &[GpuCullLight] {
        &self.data.cull_lights
    }

    /// The view-space shading records (one per place of the light arrays)
    /// and, on a tiled frame, the culling records the light transform wrote
    /// for the last frame, read back from the GPU (waits for it).
    pub fn read_light_records(&mut self) -> Result<(Vec<GpuLight>, Vec<GpuCullLight>)> {
        self.check_lost("Renderer::read_light_records")?;
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        let n = self.data.n_local as u64;
        let read = |buffer: &wgpu::Buffer, record: u64| -> Result<Vec<u8>> {
            if n == 0 {
                return Ok(Vec::new());
            }
            read_buffer(&self.device, &self.queue, buffer, n * record)
        };
        let lights = read(&self.local_lights.buffer, std::mem::size_of::<GpuLight>() as u64)?;
        let cull = if info.grid.is_some() {
            read(&self.tiles.cull.buffer, std::mem::size_of::<GpuCullLight>() as u64)?
        } else {
            Vec::new()
        };
        Ok((bytemuck::pod_collect_to_vec(&lights), bytemuck::pod_collect_to_vec(&cull)))
    }

    /// The culling records the GPU made and the binning constants of the last
    /// tiled frame's single batch: what the CPU mirror needs to repeat the
    /// binning (reads back from the GPU, so it waits for it). None for a
    /// frame not tiled or of several batches.
    pub fn read_binning_inputs(&mut self) -> Result<Option<(TileGrid, GpuBinParams, Vec<GpuCullLight>)>> {
        let Some(info) = self.last_info.filter(|i| i.batches == 1) else { return Ok(None) };
        let Some(grid) = info.grid else { return Ok(None) };
        let (_, cull) = self.read_light_records()?;
        let params = GpuBinParams {
            proj_scale: self.data.frame.proj_scale(),
            proj_offset: self.data.frame.proj_offset(),
            near: self.data.bin_near(),
            ortho: self.data.frame.ortho,
            size: [grid.width, grid.height],
            tile_size: grid.tile_size,
            coarse_size: grid.coarse_size,
            tiles: [grid.tiles_x, grid.tiles_y],
            coarse: [grid.coarse_x, grid.coarse_y],
            light_begin: 0,
            light_count: cull.len() as u32,
            n_chunks: self.tiles.n_chunks,
            coarse_capacity: self.tiles.coarse_capacity,
            fine_capacity: self.tiles.fine_capacity,
            bounds_base: self.tiles.layout.bounds_base,
            mask_base: self.tiles.layout.mask_base,
            cull_base: self.tiles.layout.cull_base,
            culling: self.data.culling.code(),
            slices: grid.slices,
            slice_table: self.data.slices.to_gpu(),
            ..Default::default()
        };
        Ok(Some((grid, params, cull)))
    }

    /// The fine tile lists of the last frame (blocking readback), indices into
    /// the frame's point/spot lights ([`ViewLights::local`]). Only for a tiled
    /// frame of one batch: with batches, each batch's lists replace the last.
    pub fn read_tile_lists(&mut self) -> Result<TileLists> {
        self.check_lost("Renderer::read_tile_lists")?;
        let info = self.last_info.ok_or_else(|| Error::Readback("nothing rendered yet".into()))?;
        let grid = info.grid.ok_or_else(|| Error::Readback("the last frame was not tiled".into()))?;
        if info.batches != 1 {
            return Err(Error::Readback(format!(
                "the last frame ran in {} batches of lights; lists are kept only for one",
                info.batches
            )));
        }
        let totals = self.read_list_totals()?;
        if totals.overflowed {
            return Err(Error::Readback(format!(
                "the last frame's lists overflowed their buffers (shaded through the overflow path): \
                 render it again to read whole lists ({} entries needed)",
                totals.list_entries
            )));
        }
        let n = grid.n_cells();
        let total = totals.list_entries as usize;
        let words = read_buffer(&self.device, &self.queue, &self.tiles.fine_lists.buffer, (n + 1 + total) as u64 * 4)?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&words);
        let bounds_size = std::mem::size_of::<GpuTileBounds>() as u64;
        let bounds = read_buffer(&self.device, &self.queue, &self.tiles.fine_bounds.buffer, n as u64 * bounds_size)?;
        let bounds: Vec<GpuTileBounds> = bytemuck::pod_collect_to_vec(&bounds);
        let mut lists = TileLists {
            grid,
            culling: self.data.culling,
            slices: self.data.slices.clone(),
            offsets: words[..=n].to_vec(),
            entries: words[n + 1..].to_vec(),
            covered: bounds.iter().map(|b| b.covered).collect(),
        };
        if grid.slices > 1 {
            // Every cluster has a list; what each covers comes from the depths of the G-buffer.
            let gb = self.read_gbuffer()?;
            lists.covered = vec![0; n];
            for y in 0..grid.height {
                for x in 0..grid.width {
                    let i = (y * grid.width + x) as usize;
                    if gb.material(i).is_some() {
                        let cell = lists.cell_of(x, y, gb.position(i)[2]);
                        lists.covered[cell] += 1;
                    }
                }
            }
        }
        Ok(lists)
    }

    /// A recent frame's GPU time of each pass and that frame's number (never waits:
    /// the times come back a frame or more late, as the list totals do); `None`
    /// without TIMESTAMP_QUERY or before any came back.
    pub fn pass_times(&mut self) -> Option<(u64, PassTimes)> {
        self.timer.as_mut()?.collect(&self.device)
    }

    /// GPU time of each pass of the last frame (blocks until it is done);
    /// `None` without TIMESTAMP_QUERY.
    pub fn read_pass_times(&self) -> Result<Option<PassTimes>> {
        match &self.timer {
            None => Ok(None),
            Some(t) => t.read(&self.device).map(Some),
        }
    }

    /// The time (ms) of a bare pass over the last frame's G-buffer: every pixel's two
    /// targets loaded and an HDR image stored, nothing computed; the reference the
    /// lighting pass's fixed cost is measured against (the bench's `bare_pass_ms`;
    /// the wall clock of a submission of passes: see `passes::bare`). Waits for the
    /// GPU; writes the HDR image the last frame did not end in, so [`Self::read_hdr`]
    /// still reads the frame.
    pub fn time_bare_pass(&mut self) -> Result<f64> {
        self.check_lost("Renderer::time_bare_pass")?;
        self.sized()?;
        if self.bare_pass.is_none() {
            self.bare_pass = Some(crate::passes::bare::BarePass::new(&self.device)?);
        }
        let (t, [w, h]) = self.sized()?;
        let pass = self.bare_pass.as_ref().expect("made above");
        let hdr = &t.hdr_views[1 - self.last_hdr];
        let g = &t.gbuffer;
        pass.time(&self.device, &self.queue, &g.position_view, &g.normal_view, hdr, w, h)
    }

    /// The targets and the size of the last frame encoded: `last_info` says
    /// there is one (a `prepare` since ends it), and nothing but a `prepare`
    /// changes the G-buffer's size.
    fn sized(&self) -> Result<(&SizedTargets, [u32; 2])> {
        match (self.targets.as_ref(), self.last_info) {
            (Some(t), Some(_)) => Ok((t, [t.gbuffer.width, t.gbuffer.height])),
            _ => Err(Error::Readback("nothing rendered yet (or prepared since)".into())),
        }
    }

    /// The linear HDR image of the last frame (blocking readback).
    pub fn read_hdr(&self) -> Result<HdrImage> {
        let (t, size) = self.sized()?;
        let bytes = read_texture_region(&self.device, &self.queue, &t.hdr[self.last_hdr], 16, size)?;
        Ok(HdrImage { width: size[0], height: size[1], pixels: bytemuck::pod_collect_to_vec(&bytes) })
    }

    /// The G-buffer of the last frame (blocking readback).
    pub fn read_gbuffer(&self) -> Result<GBufferImage> {
        let (t, size) = self.sized()?;
        let texel = if t.gbuffer.compact { 8 } else { 16 };
        let pos = read_texture_region(&self.device, &self.queue, &t.gbuffer.position, texel, size)?;
        let nm = read_texture_region(&self.device, &self.queue, &t.gbuffer.normal, texel, size)?;
        let emissive = if self.gbuffer_key.emissive {
            let bits: Vec<[u32; 4]> = bytemuck::pod_collect_to_vec(&read_texture_region(
                &self.device,
                &self.queue,
                &t.gbuffer.emissive,
                16,
                size,
            )?);
            Some(bits.iter().map(|p| p.map(f32::from_bits)).collect())
        } else {
            None
        };
        if !t.gbuffer.compact {
            return Ok(GBufferImage {
                width: size[0],
                height: size[1],
                position: bytemuck::pod_collect_to_vec(&pos),
                normal_material: bytemuck::pod_collect_to_vec(&nm),
                emissive,
                compact: None,
            });
        }
        // The compact layout, spread into the full one's slots: see GBufferImage::compact.
        let spread = |bytes: &[u8]| -> Vec<[u32; 4]> {
            let xy: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(bytes);
            xy.iter().map(|&[x, y]| [x, 0, 0, y]).collect()
        };
        Ok(GBufferImage {
            width: size[0],
            height: size[1],
            position: spread(&pos),
            normal_material: spread(&nm),
            emissive,
            compact: Some(CompactDecode {
                proj_scale: self.data.frame.proj_scale(),
                proj_offset: self.data.frame.proj_offset(),
                ortho: self.data.frame.ortho != 0,
            }),
        })
    }
}
