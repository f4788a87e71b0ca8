//! The textures that follow the target's size (G-buffer, HDR ping-pong pair),
//! the check of the host's target, and the bind groups that name them.

use super::{RenderTarget, Renderer};
use crate::error::{Error, Result};
use crate::gpu::target::{target_capacity, uses_under_a_quarter};
use crate::gpu::types::*;
use crate::passes::gbuffer::GBufferTargets;
use crate::passes::gouraud::GouraudResources;
use crate::passes::gpu_lights::GpuLightsResources;
use crate::passes::handoff::{DEPTH_FORMATS, HDR_FORMATS};
use crate::passes::light_transform::LightTransformResources;
use crate::passes::lighting::{LightingResources, HDR_FORMAT};
use crate::passes::tile_bounds::TileBoundsResources;
use crate::settings::GBufferPrecision;

/// Textures that depend on the target size, made with headroom once it changes
/// ([`target_capacity`]): a frame uses their top-left pixels, the G-buffer's
/// `width`×`height`; all share the G-buffer's `capacity()`.
pub(super) struct SizedTargets {
    pub gbuffer: GBufferTargets,
    /// Two HDR images: batches of lights alternate, each adding to the other's result.
    pub hdr: [wgpu::Texture; 2],
    pub hdr_views: [wgpu::TextureView; 2],
    /// Their bytes on the renderer's budget (the G-buffer's full-size emission apart).
    _charge: crate::gpu::budget::Charge,
}

impl SizedTargets {
    /// Bytes charged for them (the full-size emission apart).
    fn bytes(&self) -> u64 {
        let t = &self.hdr[0];
        2 * t.width() as u64 * t.height() as u64 * HDR_FORMAT.block_copy_size(None).unwrap_or(16) as u64
            + self.gbuffer.bytes()
    }
}

impl Renderer {
    /// Whether clusters can bin a `w`×`h` frame: every cluster has bounds (the tiles'
    /// times the slices), bound at once. `Culling::Auto` runs the depth mask where not.
    pub(super) fn clusters_fit(&self, w: u32, h: u32) -> Result<()> {
        let limit = self.device.limits().max_storage_buffer_binding_size;
        let grid = crate::binning::TileGrid::new(w, h, self.settings.tile_size);
        let cells = grid.with_slices(crate::binning::CLUSTER_SLICES).n_cells() as u64;
        let bytes = cells * std::mem::size_of::<crate::gpu::types::GpuTileBounds>() as u64;
        if bytes > limit {
            return Err(Error::Target(format!(
                "size {w}×{h} with {}-pixel tiles: the {cells} clusters' bounds take {bytes} bytes, beyond the \
                 device's max_storage_buffer_binding_size {limit} (use larger tiles)",
                self.settings.tile_size
            )));
        }
        Ok(())
    }

    pub(super) fn check_target(&self, target: &RenderTarget) -> Result<()> {
        let limits = self.device.limits();
        crate::gpu::target::check_target_size(&limits, target.width, target.height, &[self.settings.tile_size])?;
        if self.settings.culling == crate::binning::Culling::Clusters {
            self.clusters_fit(target.width, target.height)?;
        }
        let [x, y] = target.origin;
        let (w, h) = (target.width, target.height);
        // The frame's rectangle lies within each view's texture.
        let fits = |what: &str, view: &wgpu::TextureView| -> Result<()> {
            let tex = view.texture();
            // Caught here: a multisampled or non-2D view would fail only inside the host's `finish`.
            if tex.sample_count() != 1 || tex.dimension() != wgpu::TextureDimension::D2 {
                return Err(Error::Target(format!(
                    "the {what} view's texture must be 2D with one sample, got {:?} with {} samples",
                    tex.dimension(),
                    tex.sample_count()
                )));
            }
            let (tw, th) = (tex.width(), tex.height());
            if x as u64 + w as u64 > tw as u64 || y as u64 + h as u64 > th as u64 {
                return Err(Error::Target(format!(
                    "the frame's {w}×{h} rectangle at ({x}, {y}) does not fit the {what} view's {tw}×{th} texture"
                )));
            }
            Ok(())
        };
        if let Some(view) = target.view {
            fits("colour", view)?;
            let tex = view.texture();
            if tex.format().remove_srgb_suffix() != target.format.remove_srgb_suffix() {
                return Err(Error::Target(format!(
                    "format {:?} given, but the view's texture is {:?}",
                    target.format,
                    tex.format()
                )));
            }
            let float_color =
                matches!(target.format.sample_type(None, None), Some(wgpu::TextureSampleType::Float { .. }));
            if target.format.is_depth_stencil_format() || !float_color {
                return Err(Error::Target(format!(
                    "format {:?} is not a colour format tilelight can write",
                    target.format
                )));
            }
        }
        if let Some(view) = target.hdr {
            fits("HDR", view)?;
            let f = view.texture().format();
            if !HDR_FORMATS.contains(&f) {
                return Err(Error::Target(format!("the HDR view is {f:?}; it must be one of {HDR_FORMATS:?}")));
            }
        }
        if let Some(view) = target.depth {
            fits("depth", view)?;
            let f = view.texture().format();
            if !DEPTH_FORMATS.contains(&f) {
                return Err(Error::Target(format!("the depth view is {f:?}; it must be one of {DEPTH_FORMATS:?}")));
            }
        }
        for (what, view) in [("HDR", target.hdr), ("depth", target.depth)] {
            if view.is_some_and(|v| !v.texture().usage().contains(wgpu::TextureUsages::RENDER_ATTACHMENT)) {
                return Err(Error::Target(format!("the {what} view's texture lacks RENDER_ATTACHMENT usage")));
            }
        }
        Ok(())
    }

    /// Makes the sized targets for this size and G-buffer layout unless the
    /// ones held fit it ([`target_capacity`]'s rule), and sets the size used.
    pub(super) fn ensure_size(&mut self, width: u32, height: u32) -> Result<()> {
        let compact = self.settings.gbuffer == GBufferPrecision::Compact;
        let held = self.targets.as_ref().filter(|t| t.gbuffer.compact == compact).map(|t| t.gbuffer.capacity());
        let max = self.device.limits().max_texture_dimension_2d;
        let small = held.is_some_and(|h| uses_under_a_quarter(h, [width, height]));
        self.small_frames = if small { self.small_frames + 1 } else { 0 };
        let Some(capacity) = target_capacity(held, [width, height], max, self.small_frames) else {
            let g = &mut self.targets.as_mut().expect("held").gbuffer;
            (g.width, g.height) = (width, height);
            return Ok(());
        };
        let [cw, ch] = capacity;
        let hdr = |label| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: cw, height: ch, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: HDR_FORMAT,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        };
        // Checked against the budget before anything is made (the old targets go once these are).
        let hdr_bytes = 2 * cw as u64 * ch as u64 * HDR_FORMAT.block_copy_size(None).unwrap_or(16) as u64;
        let gbuffer_bytes = cw as u64 * ch as u64 * crate::passes::gbuffer::bytes_per_pixel(compact);
        let old = self.targets.as_ref().map_or(0, |t| t.bytes());
        self.budget.check("G-buffer and HDR targets", old, hdr_bytes + gbuffer_bytes)?;
        let hdr = [hdr("hdr 0"), hdr("hdr 1")];
        let mut gbuffer = GBufferTargets::new(&self.device, capacity, compact);
        (gbuffer.width, gbuffer.height) = (width, height);
        let charge = self.budget.charge("G-buffer and HDR targets", hdr_bytes + gbuffer.bytes());
        self.targets = Some(SizedTargets {
            gbuffer,
            hdr_views: [hdr[0].create_view(&Default::default()), hdr[1].create_view(&Default::default())],
            hdr,
            _charge: charge,
        });
        self.stale = true;
        self.small_frames = 0;
        self.stats.target_resizes += 1;
        // Position, normal, depth, a 1×1 emission placeholder, and the HDR pair.
        self.stats.textures_created += 6;
        Ok(())
    }

    pub(super) fn make_bind_groups(&mut self) {
        self.light_lists_group = None;
        let t = self.targets.as_ref().expect("targets exist");
        let hdr = [&t.hdr_views[0], &t.hdr_views[1]];
        let mut n =
            self.gbuffer_pass.bind(&self.device, &self.frame_buf, &self.instances.buffer, &self.surfaces.buffer);
        n += self.gouraud_pass.bind(
            &self.device,
            &GouraudResources {
                frame: &self.frame_buf,
                instances: &self.instances.buffer,
                materials: &self.materials.buffer,
                dir_lights: &self.dir_lights.buffer,
                local_lights: &self.local_lights.buffer,
            },
        );
        // Bytes of the point/spot lights each batch binds (None: all of them), for both lighting passes.
        let local_window = self.light_window.map(|n| n as u64 * std::mem::size_of::<GpuLight>() as u64);
        n += self.lighting_pass.bind(
            &self.device,
            &LightingResources {
                frame: &self.frame_buf,
                materials: &self.materials.buffer,
                dir_lights: &self.dir_lights.buffer,
                local_lights: &self.local_lights.buffer,
                local_window,
                batch: &self.tiles.params,
                tile_lists: &self.tiles.fine_lists.buffer,
                position: &t.gbuffer.position_view,
                normal: &t.gbuffer.normal_view,
                emissive: &t.gbuffer.emissive_view,
                hdr,
            },
        );
        n += self.layers_pass.bind(
            &self.device,
            &crate::passes::layers::LayerResources {
                frame: &self.frame_buf,
                instances: &self.instances.buffer,
                surfaces: &self.surfaces.buffer,
                materials: &self.materials.buffer,
                dir_lights: &self.dir_lights.buffer,
                local_lights: &self.local_lights.buffer,
                local_window,
                batch: &self.tiles.params,
                tile_lists: &self.tiles.fine_lists.buffer,
                layers: &self.layer_buffer.buffer,
                position: &t.gbuffer.position_view,
                hdr,
                srgb_table: self.lighting_pass.srgb_table(),
            },
        );
        n += self.output_pass.bind(&self.device, &self.frame_buf, hdr);
        n += self.handoff_pass.bind(
            &self.device,
            &self.frame_buf,
            hdr,
            &t.gbuffer.position_view,
            &t.gbuffer.normal_view,
        );
        n += self.bounds_pass.bind(
            &self.device,
            &TileBoundsResources {
                params: &self.tiles.params,
                position: &t.gbuffer.position_view,
                normal: &t.gbuffer.normal_view,
                fine_bounds: &self.tiles.fine_bounds.buffer,
                coarse_bounds: &self.tiles.coarse_bounds.buffer,
                auto_stats: &self.tiles.auto_stats,
            },
        );
        n += self.transform_pass.bind(
            &self.device,
            &LightTransformResources {
                params: &self.transform_params,
                world: &self.world.buffer,
                precise: &self.precise.buffer,
                updates: &self.updates.buffer,
                update_precise: &self.update_precise.buffer,
                // Bound up to the binding limit: with windows the buffer holds a window more than the places.
                lights: &self.local_lights.buffer,
                lights_bytes: self.device.limits().max_storage_buffer_binding_size,
                cull: &self.tiles.cull.buffer,
            },
        );
        if let Some(g) = self.gpu_lights.as_ref() {
            n += self.gpu_lights_pass.bind(
                &self.device,
                &GpuLightsResources {
                    params: &g.params,
                    host: &g.host,
                    world: &self.world.buffer,
                    precise: &self.precise.buffer,
                    report: &g.report,
                },
            );
        }
        self.tiles.cull_window = self.light_window.map(|n| n as u64 * std::mem::size_of::<GpuCullLight>() as u64);
        n += self.binning_pass.bind(&self.device, &self.queue, &self.tiles);
        self.stats.bind_groups_created += n;
        self.stats.list_bytes = self.tiles.bytes() + self.binning_pass.scratch_bytes();
        self.stale = false;
    }
}
