//! `encode`: records a prepared frame into the host's command encoder. Every
//! upload is a copy from staging recorded here, in order with the passes
//! that read it (batch constants included), so all batches of a frame and
//! several frames may sit in one encoder before the host submits it.

use std::mem::size_of;

use super::prepare::{Prepared, TiledPrep};
use super::totals::{SlotLayout, LAYER_COUNTER_BYTES};
use super::{FrameInfo, RenderTarget, Renderer};
use crate::error::{Error, Result};
use crate::gpu::tiles::AUTO_STATS_BYTES;
use crate::gpu::timer::{PassKind, Timer};
use crate::gpu::types::*;
use crate::light_set::record::PRECISE_BYTES;
use crate::passes::gbuffer::Draws;
use crate::shader::LightingKey;

const LIGHT_RECORD: u64 = size_of::<GpuLight>() as u64;
const CULL_RECORD: u64 = size_of::<GpuCullLight>() as u64;

// Each pass is labelled "tilelight …", and wgpu wraps a labelled pass in a
// debug group of its label (what a GPU capture shows). Encoder-level groups
// (`push_debug_group`) around the frame's parts crash lavapipe (Mesa 22.3)
// inside `CommandEncoder::finish` (2026-12-17), so there are none; the
// comments name the parts instead.

impl Renderer {
    /// Records the frame [`Self::prepare`] made into the host's `encoder`,
    /// ending with the output pass into `target` and the HDR and depth
    /// handoffs it asks for (the target `prepare` was given, or one of the
    /// same size, origin, formats and keep-background setting). Submits nothing and waits
    /// for nothing; the host submits when it likes. The frame's staging
    /// buffers are mapped again once that submission is done.
    pub fn encode(&mut self, encoder: &mut wgpu::CommandEncoder, target: &RenderTarget) -> Result<FrameInfo> {
        self.check_lost("Renderer::encode")?;
        let Some(p) = self.prepared.take() else {
            return Err(Error::Target("encode needs a prepared frame: call Renderer::prepare first".into()));
        };
        if p.shape != target.shape() {
            return Err(Error::Target(format!(
                "encode got a target of {:?}, but the frame was prepared for {:?}",
                target.shape(),
                p.shape
            )));
        }
        self.check_target(target)?;
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.record_frame(encoder, &p, target);
        if let Some(e) = crate::gpu::scope::pop_now(validation) {
            return Err(Error::Gpu { context: "Renderer::encode", message: e.to_string() });
        }
        // The changed lights' copies are recorded: nothing staged is left behind.
        self.transform_staged = false;
        self.stats.frames += 1;
        self.last_info = Some(p.info);
        self.last_caps = p.tiled.as_ref().map(|t| t.caps);
        self.last_auto = p.tiled.as_ref().is_some_and(|t| t.auto);
        self.last_gpu_capacity = self.transform.gpu.map(|g| g.capacity);
        self.timing.mark_submitted(&mut self.last_timing);
        Ok(p.info)
    }

    fn record_frame(&mut self, encoder: &mut wgpu::CommandEncoder, p: &Prepared, target: &RenderTarget) {
        // The uploads.
        {
            if let Some(src) = self.upload_staging.current() {
                for c in &p.copies {
                    encoder.copy_buffer_to_buffer(src, c.src_offset, &c.dst, 0, c.size);
                }
            }
            // The changed lights, for the scatter.
            let t = self.transform;
            let world = t.updates as u64 * size_of::<GpuWorldLight>() as u64;
            let precise = t.updates as u64 * PRECISE_BYTES as u64;
            if let (Some(src), true) = (self.light_staging.current(), world > 0) {
                encoder.copy_buffer_to_buffer(src, 0, &self.updates.buffer, 0, world);
            }
            if let (Some(src), true) = (self.light_staging.current(), precise > 0) {
                encoder.copy_buffer_to_buffer(src, world, &self.update_precise.buffer, 0, precise);
            }
        }
        if let Some(t) = self.timer.as_mut() {
            t.begin_frame();
        }
        // The GPU-written lights, validated into their places.
        if let (Some(g), Some(_)) = (self.gpu_lights.as_ref(), self.transform.gpu) {
            encoder.clear_buffer(&g.report, 0, None);
            let writes = self.timer.as_mut().and_then(|t| t.compute_writes(PassKind::GpuLights));
            self.gpu_lights_pass.record(encoder, self.transform.precision, g.capacity, writes);
        }
        // World-space lights → this frame's view-space records.
        {
            let t = self.transform;
            let writes = self.timer.as_mut().and_then(|t| t.compute_writes(PassKind::LightTransform));
            self.transform_pass.record(encoder, t.precision, t.updates, t.places, writes);
        }
        // The frame's readback: the batches' list totals, then the GPU-written lights' report.
        let report = self.transform.gpu.map(|g| g.capacity);
        let caps = p.tiled.as_ref().map(|t| t.caps);
        let auto = p.tiled.as_ref().is_some_and(|t| t.auto);
        let totals_slot = (caps.is_some() || report.is_some() || p.layers.is_some())
            .then(|| self.totals.slot(&self.device, p.info.frame, caps.unwrap_or_default(), report, auto, p.layers));
        if let (Some(g), Some(_), Some(slot)) = (self.gpu_lights.as_ref(), report, totals_slot) {
            let batches = caps.map_or(0, |c| c.batches) as u64;
            let size = crate::light_set::gpu::REPORT_WORDS as u64 * 4;
            encoder.copy_buffer_to_buffer(&g.report, 0, self.totals.buffer(slot), batches * 8, size);
        }
        match &p.tiled {
            None => self.record_brute(encoder, p.first_key, p.layers),
            Some(t) => self.record_tiled(
                encoder,
                t,
                totals_slot.expect("a tiled frame reads its totals back"),
                p.first_key,
                p.later_key,
                p.layers,
            ),
        }
        // The transparent layers over the lit image, and their counters into the readback.
        if let Some(nodes) = p.layers {
            let t = self.targets.as_ref().expect("sized");
            let out = 1 - self.last_hdr;
            let writes = self.timer.as_mut().and_then(|t| t.compute_writes(PassKind::Layers));
            self.layers_pass.record_composite(encoder, out, t.gbuffer.width, t.gbuffer.height, writes);
            self.last_hdr = out;
            if let Some(slot) = totals_slot {
                let at = SlotLayout::new(&caps.unwrap_or_default(), report, auto, true).layers_offset;
                let dst = self.totals.buffer(slot);
                encoder.copy_buffer_to_buffer(&self.layer_buffer.buffer, 0, dst, at, LAYER_COUNTER_BYTES);
            }
            self.last_layers = Some(nodes);
        } else {
            self.last_layers = None;
        }
        let mut timer = self.timer.as_mut();
        let hdr = self.last_hdr;
        let rect = [target.origin[0], target.origin[1], target.width, target.height];
        // The output.
        if let (Some(key), Some(view)) = (p.out_key, target.view) {
            let writes = timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::Output));
            let whole = (view.texture().width(), view.texture().height()) == (target.width, target.height);
            // A frame over the whole view without a host-drawn background clears it (cheaper on tilers).
            let clear = whole && !key.keep_background;
            self.output_pass.record(encoder, key, hdr, view, rect, clear, writes);
        }
        // What the host asked to get back.
        for (key, view) in [(p.hdr_key, target.hdr), (p.depth_key, target.depth)] {
            if let (Some(key), Some(view)) = (key, view) {
                self.handoff_pass.record(encoder, key, hdr, view, rect);
            }
        }
        if let Some(t) = timer {
            t.resolve(&self.device, encoder, p.info.frame);
        }
        // The staging buffers go back to be mapped once the host's submission is done.
        self.light_staging.recall_on_submit(encoder);
        self.upload_staging.recall_on_submit(encoder);
        if let Some(slot) = totals_slot {
            self.totals.map_on_submit(slot, encoder);
        }
    }

    fn record_brute(&mut self, encoder: &mut wgpu::CommandEncoder, key: LightingKey, layers: Option<u64>) {
        let t = self.targets.as_ref().expect("sized");
        let geometry = self.geometry.as_ref().expect("loaded");
        let draws =
            Draws { meshes: &self.instance_meshes, groups: &self.instance_groups, layers: &self.instance_layers };
        let mut timer = self.timer.as_mut();
        // A Gouraud frame lights per vertex in place of the G-buffer pass (timed as it).
        // The G-buffer.
        {
            let writes = timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::GBuffer));
            if key.gouraud {
                self.gouraud_pass.record(encoder, key, &t.gbuffer, geometry, draws, writes);
            } else {
                self.gbuffer_pass.record(
                    encoder,
                    self.gbuffer_key,
                    &t.gbuffer,
                    geometry,
                    draws,
                    layers.is_some(),
                    writes,
                );
            }
        }
        // The lighting.
        {
            let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Lighting));
            self.lighting_pass.record(encoder, key, 0, 0, t.gbuffer.width, t.gbuffer.height, writes);
        }
        if layers.is_some() {
            layer_raster!(self, key).record(encoder, draws, timer.as_deref_mut());
        }
        if let (Some(_), true) = (layers, key.has_local) {
            let writes = timer.and_then(|t| t.compute_writes(PassKind::Layers));
            self.layers_pass.record_lighting(encoder, key, self.gbuffer_key.textured, 0, writes);
        }
        self.last_hdr = 0;
    }

    /// Records the batches, their list totals into readback slot `slot`.
    fn record_tiled(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &TiledPrep,
        slot: usize,
        first: LightingKey,
        later: LightingKey,
        layers: Option<u64>,
    ) {
        let t = self.targets.as_ref().expect("sized");
        let geometry = self.geometry.as_ref().expect("loaded");
        let draws =
            Draws { meshes: &self.instance_meshes, groups: &self.instance_groups, layers: &self.instance_layers };
        let grid = plan.grid;
        let tiles = &self.tiles;
        let layout = tiles.layout;
        let staging = self.upload_staging.current().expect("a tiled frame stages its batch constants");
        let mut timer = self.timer.as_mut();
        let totals = self.totals.buffer(slot);
        for (b, batch) in plan.batches.iter().enumerate() {
            let params_size = size_of::<GpuBinParams>() as u64;
            encoder.copy_buffer_to_buffer(staging, batch.params_offset, &tiles.params, 0, params_size);
            if b == 0 {
                // The G-buffer.
                {
                    let writes = timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::GBuffer));
                    self.gbuffer_pass.record(
                        encoder,
                        self.gbuffer_key,
                        &t.gbuffer,
                        geometry,
                        draws,
                        layers.is_some(),
                        writes,
                    );
                }
                // The tile bounds (and auto culling's statistic, into the readback after the report).
                {
                    if plan.auto {
                        encoder.clear_buffer(&tiles.auto_stats, 0, None);
                    }
                    let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::TileBounds));
                    self.bounds_pass.record(encoder, &grid, self.gbuffer_key.compact, writes);
                    if plan.auto {
                        let report = self.transform.gpu.map(|g| g.capacity);
                        let at = SlotLayout::new(&plan.caps, report, true, layers.is_some()).auto_offset;
                        encoder.copy_buffer_to_buffer(&tiles.auto_stats, 0, totals, at, AUTO_STATS_BYTES);
                    }
                }
            }
            // The binning.
            {
                let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Binning));
                let cull_offset = batch.light_base * CULL_RECORD as u32;
                self.binning_pass.record(encoder, plan.bin_key, tiles, batch.count, cull_offset, writes);
                // What the lighting pass's overflow path reads, into the fine list buffer after the lists.
                let lists = &tiles.fine_lists.buffer;
                let bounds_bytes = grid.n_cells() as u64 * size_of::<GpuTileBounds>() as u64;
                encoder.copy_buffer_to_buffer(
                    &tiles.fine_bounds.buffer,
                    0,
                    lists,
                    layout.bounds_base as u64 * 4,
                    bounds_bytes,
                );
                let mask_bytes = tiles.mask_words() * 4;
                encoder.copy_buffer_to_buffer(&tiles.masks.buffer, 0, lists, layout.mask_base as u64 * 4, mask_bytes);
                if batch.count > 0 {
                    encoder.copy_buffer_to_buffer(
                        &tiles.cull.buffer,
                        batch.begin as u64 * CULL_RECORD,
                        lists,
                        layout.cull_base as u64 * 4,
                        batch.count as u64 * CULL_RECORD,
                    );
                }
            }
            let out = b % 2;
            // The lighting.
            {
                let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Lighting));
                let key = if b == 0 { first } else { later };
                let light_offset = batch.light_base * LIGHT_RECORD as u32;
                self.lighting_pass.record(encoder, key, out, light_offset, t.gbuffer.width, t.gbuffer.height, writes);
                // Timed as lighting: it is the lighting of a batch whose lists overflowed (else an early return).
                let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Lighting));
                self.lighting_pass.record_overflow(encoder, key, out, light_offset, &tiles.overflow_args, writes);
                // The batch's lights into the layers, from the same lists (the layers drawn
                // after the first batch's lighting; see LayerRaster).
                if layers.is_some() {
                    if b == 0 {
                        layer_raster!(self, first).record(encoder, draws, timer.as_deref_mut());
                    }
                    let writes = timer.as_deref_mut().and_then(|t| t.compute_writes(PassKind::Layers));
                    let textured = self.gbuffer_key.textured;
                    self.layers_pass.record_lighting(encoder, key, textured, light_offset, writes);
                }
            }
            // What the batch's lists needed (saturated at u32::MAX: "more than that"), read back later.
            encoder.copy_buffer_to_buffer(
                &tiles.block_offsets.buffer,
                tiles.coarse_blocks() * 4,
                totals,
                b as u64 * 8,
                4,
            );
            encoder.copy_buffer_to_buffer(
                &tiles.fine_lists.buffer,
                grid.n_cells() as u64 * 4,
                totals,
                b as u64 * 8 + 4,
                4,
            );
            self.last_hdr = out;
        }
    }
}

/// The renderer's [`LayerRaster`], borrowed field by field (its timer stays free to borrow).
macro_rules! layer_raster {
    ($s:ident, $key:expr) => {
        LayerRaster {
            pass: &$s.layers_pass,
            gbuffer_pass: &$s.gbuffer_pass,
            buffer: &$s.layer_buffer.buffer,
            targets: &$s.targets.as_ref().expect("sized").gbuffer,
            geometry: $s.geometry.as_ref().expect("loaded"),
            key: $key,
            gbuffer_key: $s.gbuffer_key,
        }
    };
}
use layer_raster;

/// What the layers' raster pass needs of the renderer, borrowed apart from its timer.
/// It is recorded after the first batch's lighting, not after the G-buffer: on lavapipe
/// (Vulkan) a raster pass ahead of the compute passes ran beside them on the rasterizer
/// threads, and their timestamps lost the lighting (stress + 4 panes, 640×360: the
/// passes summed to 200 ms of a 368 ms frame); after it, they sum to the frame (379 of 386).
struct LayerRaster<'a> {
    pass: &'a crate::passes::layers::LayersPass,
    gbuffer_pass: &'a crate::passes::gbuffer::GBufferPass,
    buffer: &'a wgpu::Buffer,
    targets: &'a crate::passes::gbuffer::GBufferTargets,
    geometry: &'a crate::geometry::Geometry,
    key: LightingKey,
    gbuffer_key: crate::shader::GBufferKey,
}

impl LayerRaster<'_> {
    /// Empties the layer lists (header and heads) and draws the BLEND instances into them.
    fn record(&self, encoder: &mut wgpu::CommandEncoder, draws: Draws<'_>, mut timer: Option<&mut Timer>) {
        let heads = crate::passes::layers::buffer_bytes(self.targets.width, self.targets.height, 0);
        encoder.clear_buffer(self.buffer, 0, Some(heads));
        let writes = timer.as_deref_mut().and_then(|t| t.render_writes(PassKind::Layers));
        self.pass.record_raster(
            encoder,
            self.key,
            self.gbuffer_key,
            self.targets,
            self.geometry,
            draws,
            self.gbuffer_pass,
            writes,
        );
        let writes = timer.and_then(|t| t.compute_writes(PassKind::Layers));
        self.pass.record_args(encoder, writes);
    }
}
