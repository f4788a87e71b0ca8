//! `tilelight bench --culling tiles,depth-mask,clusters`: the culling
//! strategies side by side on the same frames. Per scene, one renderer per
//! strategy, their frames interleaved (the order rotating every round) so a
//! shared, noisy machine slows them alike; per strategy the median GPU time
//! of each pass and the wall time of the frame, then from the last frame's
//! lists: list entries against the entries of the exact sets, and entries
//! visited per lit pixel against the light-pixel pairs that contribute
//! (Olsson et al.'s metric), with a per-pixel map of the difference.
//!
//! The exact entries are counted over the lists' own entries (a list holds its
//! exact set: tests/binning.rs and tests/culling.rs check it), so the count
//! costs one f64 test per list entry and pixel, not per light and cell: a
//! million-light frame stays affordable.
//!
//! `auto` runs as a strategy of its own: its row counts which strategy each timed
//! frame ran, and every row carries the scene's depth-spread statistic (the CPU
//! twin's, [`crate::binning::auto_statistic`]) that auto chooses from.

use anyhow::{bail, Context, Result};
use glam::DVec3;

use super::report::{median, PASSES};
use crate::binning::{auto_statistic, Culling, ExactLight, LightingMode, SliceTable, TileLists, CLUSTER_SLICES};
use crate::builtin::{self, ColonnadeParams, SphereParams, StressParams};
use crate::headless::Offscreen;
use crate::images::GBufferImage;
use crate::scene::Scene;
use crate::view_lights::ViewLights;
use crate::{GpuContext, RenderSettings, Renderer};

/// A scene the comparison can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum CullingScene {
    /// The stress scene (a quarter of its lights spots; their ambient reaches their whole range).
    Stress,
    /// The stress scene with no per-light ambient: a spot reaches only inside its cone, so the cone test decides.
    StressNoAmbient,
    /// Bevy's `many_lights`: point lights on a sphere around the camera.
    Sphere,
    /// A hall seen along its length: pillars before a far wall, lights through its depth.
    Colonnade,
}

impl CullingScene {
    pub const ALL: [CullingScene; 4] =
        [CullingScene::Stress, CullingScene::StressNoAmbient, CullingScene::Sphere, CullingScene::Colonnade];

    pub fn name(&self) -> &'static str {
        match self {
            CullingScene::Stress => "stress",
            CullingScene::StressNoAmbient => "stress-no-ambient",
            CullingScene::Sphere => "sphere",
            CullingScene::Colonnade => "colonnade",
        }
    }

    /// The light count when the run names none.
    pub fn default_lights(&self) -> usize {
        match self {
            CullingScene::Stress | CullingScene::StressNoAmbient => 2048,
            CullingScene::Sphere => 100_000,
            CullingScene::Colonnade => 1024,
        }
    }

    pub fn build(&self, lights: usize, seed: u64) -> Scene {
        match self {
            CullingScene::Stress => builtin::stress(StressParams { lights, seed, ..Default::default() }),
            CullingScene::StressNoAmbient => {
                let mut s = builtin::stress(StressParams { lights, seed, ..Default::default() });
                for l in &mut s.lights {
                    l.ambient = DVec3::ZERO;
                }
                s
            }
            CullingScene::Sphere => builtin::sphere_lights(SphereParams { lights, seed, frame: 0, range: 0.3 }),
            CullingScene::Colonnade => builtin::colonnade(ColonnadeParams { lights, seed, ..Default::default() }),
        }
    }
}

/// One strategy on one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct CullingRow {
    /// The scene's name (a glTF file's path for a file).
    pub scene: String,
    /// Point and spot lights (the binned ones).
    pub lights: usize,
    pub culling: Culling,
    /// Timed frames that ran the depth mask and clusters (under `auto`: its choices;
    /// under a fixed strategy all or none of them; `tiles` rows count neither).
    pub ran: [usize; 2],
    /// The last frame's depth spread: cluster slices occupied per lit pixel's tile
    /// ([`crate::binning::AutoStatistic::slices_per_px`]), what `auto` chooses from.
    pub slices_per_px: f64,
    pub tile: u32,
    pub frames: usize,
    /// Lists of the frame: tiles, or clusters.
    pub cells: usize,
    pub list_entries: u64,
    /// Entries of the strategy's exact sets (a tile: the lights reaching one
    /// of its covered pixels; a cluster: those reaching its volume).
    pub exact_entries: u64,
    pub lit_pixels: u64,
    /// List entries the lighting pass visits per lit pixel.
    pub visited_per_px: f64,
    /// Of them, the lights that reach the pixel (f64, [`ExactLight::reaches`]).
    pub contributing_per_px: f64,
    /// What a lit pixel would visit were each list only the lights reaching a
    /// covered pixel of its cell ([`ListStats::fitted_visited`]): the cells'
    /// shape's bound, which no tighter test can pass.
    pub fitted_per_px: f64,
    /// Median GPU ms of each pass, in [`PASSES`] order.
    pub passes: [f64; 8],
    /// Median wall time from the call to `render` to finished GPU work.
    pub wall_ms: f64,
    /// The fastest and slowest timed frame's GPU ms (all passes): the run's noise.
    pub gpu_ms_range: [f64; 2],
}

impl CullingRow {
    pub fn pass(&self, name: &str) -> f64 {
        PASSES.iter().position(|p| *p == name).map_or(0.0, |i| self.passes[i])
    }

    /// What the timed frames ran: the strategy, or for `auto` e.g. "auto: clusters 5/5".
    pub fn ran_name(&self) -> String {
        if self.culling != Culling::Auto {
            return self.culling.name().into();
        }
        match self.ran {
            [d, 0] => format!("auto: depth-mask {d}/{}", self.frames),
            [0, c] => format!("auto: clusters {c}/{}", self.frames),
            [d, c] => format!("auto: depth-mask {d}, clusters {c}"),
        }
    }

    pub fn gpu_ms(&self) -> f64 {
        self.passes.iter().sum()
    }

    /// List entries per exact entry (1 = exact).
    pub fn tightness(&self) -> f64 {
        if self.exact_entries == 0 {
            return if self.list_entries == 0 { 1.0 } else { f64::INFINITY };
        }
        self.list_entries as f64 / self.exact_entries as f64
    }

    pub fn to_json(&self) -> serde_json::Value {
        let passes: serde_json::Map<String, serde_json::Value> =
            PASSES.iter().zip(self.passes).map(|(n, ms)| (n.to_string(), serde_json::json!(ms))).collect();
        serde_json::json!({
            "scene": self.scene, "lights": self.lights, "culling": self.culling.name(), "tile": self.tile,
            "ran": self.ran_name(), "ran_depth_mask": self.ran[0], "ran_clusters": self.ran[1],
            "slices_per_px": self.slices_per_px,
            "frames": self.frames, "cells": self.cells, "list_entries": self.list_entries,
            "exact_entries": self.exact_entries, "tightness": self.tightness(), "lit_pixels": self.lit_pixels,
            "visited_per_px": self.visited_per_px, "contributing_per_px": self.contributing_per_px, "fitted_per_px": self.fitted_per_px,
            "passes": passes, "gpu_ms": self.gpu_ms(), "gpu_ms_range": self.gpu_ms_range, "wall_ms": self.wall_ms,
        })
    }
}

/// Per pixel of one strategy's last frame: entries visited minus entries that
/// contribute (None: no geometry). What [`waste_picture`] draws.
pub struct WasteMap {
    pub scene: String,
    pub culling: Culling,
    pub width: u32,
    pub height: u32,
    pub waste: Vec<Option<u32>>,
}

/// What a comparison measures.
pub struct CullingOptions {
    pub scenes: Vec<(String, Scene)>,
    pub strategies: Vec<Culling>,
    pub width: u32,
    pub height: u32,
    pub tile: u32,
    /// Timed frames per strategy.
    pub frames: usize,
    /// Untimed frames per strategy before them (pipelines compile, lists grow to fit).
    pub warmup: usize,
}

/// Runs the comparison; `progress` hears each scene as it starts (name, index, count).
pub fn run(
    ctx: &GpuContext,
    opts: &CullingOptions,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<(Vec<CullingRow>, Vec<WasteMap>)> {
    if opts.frames == 0 {
        bail!("--frames must be at least 1");
    }
    if opts.strategies.is_empty() {
        bail!("--culling needs at least one strategy");
    }
    let target = Offscreen::try_new(&ctx.device, opts.width, opts.height, wgpu::TextureFormat::Rgba8UnormSrgb)?;
    let (mut rows, mut maps) = (Vec::new(), Vec::new());
    for (si, (name, scene)) in opts.scenes.iter().enumerate() {
        progress(name, si, opts.scenes.len());
        let local =
            scene.lights.iter().filter(|l| !matches!(l.kind, crate::scene::LightKind::Directional { .. })).count();
        if local == 0 {
            bail!("{name}: no point or spot lights, so nothing to cull (a glTF file: --add-lights N scatters some)");
        }
        let mut renderers = Vec::new();
        for &culling in &opts.strategies {
            let settings =
                RenderSettings { culling, tile_size: opts.tile, lighting: LightingMode::Tiled, ..Default::default() };
            let mut r = Renderer::new(&ctx.device, &ctx.queue, settings)?;
            if !r.has_timestamps() {
                bail!("the adapter {} has no TIMESTAMP_QUERY: GPU pass times cannot be measured", ctx.adapter_name());
            }
            // The lists are read back whole after the timed frames.
            r.redo_overflow = true;
            r.load_scene(scene).with_context(|| name.clone())?;
            renderers.push(r);
        }
        let n = renderers.len();
        let mut samples = vec![(vec![Vec::new(); PASSES.len()], Vec::new()); n];
        let mut infos = vec![None; n];
        let mut ran = vec![[0usize; 2]; n];
        for round in 0..opts.warmup + opts.frames {
            for k in 0..n {
                // The order rotates every round, so no strategy always follows the same one.
                let i = (k + round) % n;
                let t0 = std::time::Instant::now();
                infos[i] = Some(renderers[i].render(scene, &target.target()).with_context(|| name.clone())?);
                ctx.device.poll(wgpu::PollType::wait_indefinitely()).context("waiting for the GPU")?;
                let wall = t0.elapsed().as_secs_f64() * 1e3;
                let t = renderers[i].read_pass_times()?.context("timestamps")?;
                if round < opts.warmup {
                    continue;
                }
                match infos[i].map(|f| f.culling) {
                    Some(Culling::Clusters) => ran[i][1] += 1,
                    Some(Culling::DepthMask) => ran[i][0] += 1,
                    _ => {}
                }
                for (v, ms) in samples[i].0.iter_mut().zip(t.by_pass()) {
                    v.push(ms);
                }
                samples[i].1.push(wall);
            }
        }
        let (near, far) = scene.camera.depth_range();
        let slices = SliceTable::new(near, far, scene.camera.is_orthographic(), CLUSTER_SLICES);
        for (((r, (passes, wall)), info), ran) in renderers.iter_mut().zip(samples.iter_mut()).zip(infos).zip(ran) {
            let culling = r.settings.culling;
            let info = info.context("rendered")?;
            if info.batches != 1 {
                bail!("{name}: {} batches of lights; the list statistics need one", info.batches);
            }
            let lists = r.read_tile_lists()?;
            let gb = r.read_gbuffer()?;
            let stats = list_stats(&lists, &gb, scene, r.settings.cutoff);
            let mut row = CullingRow {
                scene: name.clone(),
                lights: local,
                culling,
                ran,
                slices_per_px: auto_statistic(&gb, &lists.grid, &slices).slices_per_px().unwrap_or(0.0),
                tile: opts.tile,
                frames: opts.frames,
                cells: lists.grid.n_cells(),
                list_entries: lists.entries.len() as u64,
                exact_entries: stats.exact_entries,
                lit_pixels: stats.lit,
                visited_per_px: stats.visited as f64 / stats.lit.max(1) as f64,
                contributing_per_px: stats.contributing as f64 / stats.lit.max(1) as f64,
                fitted_per_px: stats.fitted_visited as f64 / stats.lit.max(1) as f64,
                passes: [0.0; 8],
                wall_ms: median(wall),
                gpu_ms_range: frame_range(passes),
            };
            for (out, v) in row.passes.iter_mut().zip(passes.iter_mut()) {
                *out = median(v);
            }
            rows.push(row);
            maps.push(WasteMap {
                scene: name.clone(),
                culling,
                width: gb.width,
                height: gb.height,
                waste: stats.waste,
            });
        }
    }
    Ok((rows, maps))
}

/// The least and greatest per-frame sum of the passes' samples.
fn frame_range(passes: &[Vec<f64>]) -> [f64; 2] {
    let frames = passes.iter().map(Vec::len).min().unwrap_or(0);
    let totals = (0..frames).map(|f| passes.iter().map(|p| p[f]).sum::<f64>());
    totals.fold([f64::INFINITY, 0.0], |[lo, hi], t| [lo.min(t), hi.max(t)])
}

/// `auto` against the best fixed strategy of each scene it ran on, as the issue judges it:
/// its entries visited per lit pixel within 10 % of the fewest, and its median GPU time no
/// more than the fastest fixed strategy's slowest frame (the noise of that strategy's run).
pub fn auto_verdicts(rows: &[CullingRow]) -> Vec<String> {
    let mut out = Vec::new();
    for auto in rows.iter().filter(|r| r.culling == Culling::Auto) {
        let fixed: Vec<&CullingRow> =
            rows.iter().filter(|r| r.scene == auto.scene && r.culling != Culling::Auto).collect();
        let (Some(fewest), Some(fastest)) = (
            fixed.iter().min_by(|a, b| a.visited_per_px.total_cmp(&b.visited_per_px)),
            fixed.iter().min_by(|a, b| a.gpu_ms().total_cmp(&b.gpu_ms())),
        ) else {
            continue;
        };
        let visited = auto.visited_per_px / fewest.visited_per_px.max(f64::MIN_POSITIVE);
        let (ok_visited, ok_time) = (visited <= 1.10, auto.gpu_ms() <= fastest.gpu_ms_range[1]);
        out.push(format!(
            "{}: {} — visited {:.2} per lit px, ×{visited:.2} the fewest ({}: {}); GPU {:.1} ms against the fastest \
             fixed ({}) {:.1} ms, its frames {:.1}–{:.1}: {}",
            auto.scene,
            auto.ran_name(),
            auto.visited_per_px,
            fewest.culling.name(),
            if ok_visited { "within 10 %" } else { "MORE than 10 % over" },
            auto.gpu_ms(),
            fastest.culling.name(),
            fastest.gpu_ms(),
            fastest.gpu_ms_range[0],
            fastest.gpu_ms_range[1],
            if ok_time { "within its noise" } else { "SLOWER than its noise" },
        ));
    }
    out
}

/// A frame's list statistics against the f64 lights.
pub struct ListStats {
    pub lit: u64,
    pub visited: u64,
    pub contributing: u64,
    pub exact_entries: u64,
    /// Entries the lit pixels would visit were each list only the lights reaching
    /// one of its cell's covered pixels: what the cells' shape allows, whatever the test.
    pub fitted_visited: u64,
    /// Per pixel: visited − contributing (None: no geometry).
    pub waste: Vec<Option<u32>>,
}

/// The scene's point and spot lights in view space as the f64 exact test sees them (scene order less directional lights: list indices).
fn exact_lights(scene: &Scene, cutoff: f64) -> Vec<ExactLight> {
    let view = ViewLights::new(scene, &scene.camera.view_matrix());
    view.local.iter().map(|l| ExactLight::from_view(l, cutoff)).collect()
}

/// One walk over the lit pixels: each looks up its cell's list and counts what it visits and
/// which of those lights reach it (f64); the covered positions are gathered per cell.
pub struct PixelPass {
    pub lit: u64,
    pub visited: u64,
    pub contributing: u64,
    /// Per pixel: visited − contributing (None: no geometry).
    pub waste: Vec<Option<u32>>,
    /// Per cell, its covered view-space positions.
    pub pixels: Vec<Vec<DVec3>>,
}

fn pixel_pass(lists: &TileLists, gb: &GBufferImage, exact: &[ExactLight]) -> PixelPass {
    let mut out = PixelPass {
        lit: 0,
        visited: 0,
        contributing: 0,
        waste: vec![None; (gb.width * gb.height) as usize],
        pixels: vec![Vec::new(); lists.grid.n_cells()],
    };
    for y in 0..gb.height {
        for x in 0..gb.width {
            let i = (y * gb.width + x) as usize;
            if gb.material(i).is_none() {
                continue;
            }
            let pos = gb.position(i);
            let p = glam::Vec3::from(pos).as_dvec3();
            let cell = lists.cell_of(x, y, pos[2]);
            let list = lists.list(cell);
            let reach = list.iter().filter(|&&j| exact[j as usize].reaches(p)).count() as u64;
            out.lit += 1;
            out.visited += list.len() as u64;
            out.contributing += reach;
            out.waste[i] = Some((list.len() as u64 - reach) as u32);
            out.pixels[cell].push(p);
        }
    }
    out
}

/// The [`PixelPass`] counts alone (the bench sweep's list statistics): lit pixels, entries visited, pairs contributing.
pub fn pixel_counts(lists: &TileLists, gb: &GBufferImage, scene: &Scene, cutoff: f64) -> (u64, u64, u64) {
    let px = pixel_pass(lists, gb, &exact_lights(scene, cutoff));
    (px.lit, px.visited, px.contributing)
}

/// Entries visited and contributing per pixel, and the exact entries of
/// `lists` (each list entry whose light reaches the tile's covered pixels, or
/// the cluster's volume), for the frame whose G-buffer is `gb`.
pub fn list_stats(lists: &TileLists, gb: &GBufferImage, scene: &Scene, cutoff: f64) -> ListStats {
    let exact = exact_lights(scene, cutoff);
    let g = lists.grid;
    let px = pixel_pass(lists, gb, &exact);
    let (lit, visited, contributing, waste, pixels) = (px.lit, px.visited, px.contributing, px.waste, px.pixels);
    // The lights of each list reaching one of its cell's covered pixels: a list fitted
    // exactly to the cell's geometry, what the pixels would visit with it.
    let fitted: Vec<u64> = (0..g.n_cells())
        .map(|c| {
            lists.list(c).iter().filter(|&&j| pixels[c].iter().any(|p| exact[j as usize].reaches(*p))).count() as u64
        })
        .collect();
    let fitted_visited: u64 = fitted.iter().zip(&pixels).map(|(n, ps)| n * ps.len() as u64).sum();
    let exact_entries = if g.slices > 1 {
        let frustum = scene.camera.frustum(gb.width as f64 / gb.height as f64);
        let n = g.n_tiles();
        (0..g.n_cells())
            .map(|c| {
                let list = lists.list(c);
                if list.is_empty() {
                    return 0;
                }
                let (w0, w1) = lists.slices.range((c / n) as u32);
                let v = crate::binning::volume::Volume::cluster(&g, &frustum, c % n, w0 as f64, w1 as f64);
                list.iter().filter(|&&j| exact[j as usize].reaches_volume(&v)).count() as u64
            })
            .sum()
    } else {
        fitted.iter().sum()
    };
    ListStats { lit, visited, contributing, exact_entries, fitted_visited, waste }
}

/// Widest panel of [`waste_picture`]: a 1280×720 frame's three maps stay under 2,000 pixels across.
pub const PANEL_MAX_WIDTH: u32 = 640;

/// The waste maps of one scene side by side (in the order given), on one
/// colour scale from 0 to the largest waste of any of them, so the strategies
/// compare at a glance; a colour bar with its numbers underneath. A frame wider
/// than [`PANEL_MAX_WIDTH`] is shown at 1/k of its size, each panel pixel the mean
/// over the covered pixels of its k × k block.
pub fn waste_picture(maps: &[&WasteMap]) -> Option<image::RgbaImage> {
    let first = maps.first()?;
    let (w, h) = (first.width, first.height);
    let k = w.div_ceil(PANEL_MAX_WIDTH).max(1);
    let (pw, ph) = (w.div_ceil(k), h.div_ceil(k));
    let block = |m: &WasteMap, px: u32, py: u32| -> Option<u32> {
        let (mut sum, mut n) = (0u64, 0u64);
        for y in py * k..((py + 1) * k).min(h) {
            for x in px * k..((px + 1) * k).min(w) {
                if let Some(v) = m.waste[(y * w + x) as usize] {
                    sum += v as u64;
                    n += 1;
                }
            }
        }
        (n > 0).then(|| ((sum + n / 2) / n) as u32)
    };
    let max = maps
        .iter()
        .flat_map(|m| (0..ph).flat_map(move |y| (0..pw).map(move |x| (x, y))).filter_map(|(x, y)| block(m, x, y)))
        .max()
        .unwrap_or(0);
    let gap = 6;
    let panels: Vec<image::RgbaImage> =
        maps.iter().map(|m| crate::low_level::heatmap::count_map(pw, ph, max, |x, y| block(m, x, y))).collect();
    let total_w = panels.len() as u32 * pw + (panels.len() as u32 - 1) * gap;
    let mut out = image::RgbaImage::from_pixel(total_w, panels[0].height(), image::Rgba([16, 16, 18, 255]));
    for (i, p) in panels.iter().enumerate() {
        image::imageops::replace(&mut out, p, (i as u32 * (pw + gap)) as i64, 0);
    }
    let names: Vec<&str> = maps.iter().map(|m| m.culling.name()).collect();
    // Without a font the panels stay unnamed; the CLI prints their order either way.
    let _ = name_panels(&mut out, &names, pw + gap);
    Some(out)
}

/// Writes each panel's strategy in its top-left corner, white on a dark box (plotters'
/// text, with the font the bench's plots use).
fn name_panels(img: &mut image::RgbaImage, names: &[&str], stride: u32) -> Result<()> {
    use plotters::prelude::*;
    super::plots::ensure_font()?;
    let (w, h) = img.dimensions();
    let mut rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let style = ("sans-serif", 16).into_font().color(&WHITE);
        for (i, name) in names.iter().enumerate() {
            let x = (i as u32 * stride) as i32 + 6;
            let width = 9 * name.chars().count() as i32 + 8;
            root.draw(&Rectangle::new([(x - 4, 4), (x + width, 26)], RGBColor(16, 16, 18).mix(0.8).filled()))?;
            root.draw(&Text::new(name.to_string(), (x, 7), style.clone()))?;
        }
        root.present()?;
    }
    for (p, c) in img.pixels_mut().zip(rgb.chunks_exact(3)) {
        *p = image::Rgba([c[0], c[1], c[2], 255]);
    }
    Ok(())
}

/// The comparison as a Markdown table.
pub fn table(rows: &[CullingRow]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| scene | lights | culling | slices / lit px | cells | list entries | exact entries | ratio | visited / lit px | fitted / lit px | contributing / lit px | bounds ms | binning ms | lighting ms | GPU ms | wall ms |\n\
         |---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            r.scene,
            r.lights,
            r.ran_name(),
            r.slices_per_px,
            r.cells,
            r.list_entries,
            r.exact_entries,
            r.tightness(),
            r.visited_per_px,
            r.fitted_per_px,
            r.contributing_per_px,
            r.pass("bounds"),
            r.pass("binning"),
            r.pass("lighting"),
            r.gpu_ms(),
            r.wall_ms
        );
    }
    s
}
