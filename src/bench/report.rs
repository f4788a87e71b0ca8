//! The benchmark's rows and what they are written as: a Markdown table on
//! stdout, JSON and CSV files.

use std::fmt::Write as _;

use serde_json::{json, Value};

/// Pass names, in frame order, as the JSON's `passes` keys and the CSV's columns.
pub const PASSES: [&str; 8] =
    ["gpu_lights", "transform", "gbuffer", "bounds", "binning", "lighting", "layers", "output"];

/// One measured (or skipped) case: medians over `frames` frames after warm-up.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    pub scene: String,
    pub lights: usize,
    pub lighting: String,
    /// Fine tile side; None for brute force (no tiles).
    pub tile: Option<u32>,
    /// The culling strategy of a tiled row ([`crate::binning::Culling`]'s name; empty for brute force).
    pub culling: String,
    pub density: String,
    /// The light range the case used (scene units).
    pub range: f64,
    /// What moved between frames ([`super::Motion`]'s name).
    pub motion: String,
    /// How the lights were fed ([`super::Feed`]'s name).
    pub feed: String,
    /// Where the point and spot lights come from: "cpu" (the light set) or "gpu" (records in the GPU-written buffer).
    pub light_source: String,
    /// The GPU-written lights' buffer capacity (gpu rows only).
    pub gpu_capacity: Option<u32>,
    /// Glass panes over the scene (transparent layers; 0: none).
    pub panes: usize,
    pub frames: usize,
    /// Why the case was not run (then every time is 0).
    pub skipped: Option<String>,
    /// Median GPU time of each pass, in [`PASSES`] order.
    pub passes: [f64; 8],
    /// CPU time of the frame in tilelight: the light-set calls that moved
    /// lights plus `render` up to its submit (median; [`crate::FrameTiming::cpu`] and the calls' thread time).
    pub cpu_ms: f64,
    /// Of it, the wall time of the frame's light work (median; [`crate::FrameTiming::lights`]).
    pub lights_ms: f64,
    /// Bytes the CPU wrote for the GPU in a frame (median; [`crate::FrameTiming::upload_bytes`]).
    pub upload_bytes: u64,
    /// From the scene change to finished GPU work (median).
    pub wall_ms: f64,
    /// Wall time the calling thread spends in `render` (prepare + encode +
    /// submit; [`crate::FrameTiming::to_submit`]), median: it never waits for the GPU.
    pub render_ms: f64,
    /// Time of a bare pass of the same size over the last frame's G-buffer (loads
    /// it, stores the HDR image; `Renderer::time_bare_pass`), median of 3: what the
    /// lighting pass's fixed cost is measured against.
    pub bare_pass_ms: Option<f64>,
    pub list_entries: u64,
    pub batches: u32,
    /// Lights per tile over tiles with geometry (the last frame's lists).
    pub lights_per_tile_mean: Option<f64>,
    pub lights_per_tile_max: Option<u32>,
    /// Pixels with geometry.
    pub lit_pixels: Option<u64>,
    /// List entries the lighting pass visits per lit pixel (brute force: every light).
    pub visited_per_px: Option<f64>,
    /// Light-pixel pairs per lit pixel where the light really reaches the
    /// pixel (inside its influence radius, and its cone unless its ambient reaches).
    pub contributing_per_px: Option<f64>,
}

impl Row {
    /// `gpu_ms`: the sum of the passes' medians.
    pub fn gpu_ms(&self) -> f64 {
        self.passes.iter().sum()
    }

    pub fn pass(&self, name: &str) -> f64 {
        PASSES.iter().position(|p| *p == name).map_or(0.0, |i| self.passes[i])
    }

    /// Binning with tile bounds, as a share of the lighting pass.
    pub fn binning_share(&self) -> Option<f64> {
        let l = self.pass("lighting");
        (l > 0.0 && self.tile.is_some()).then(|| (self.pass("bounds") + self.pass("binning")) / l)
    }

    pub fn to_json(&self) -> Value {
        let passes: serde_json::Map<String, Value> =
            PASSES.iter().zip(self.passes).map(|(n, ms)| (n.to_string(), json!(ms))).collect();
        json!({
            "scene": self.scene,
            "lights": self.lights,
            "lighting": self.lighting,
            "tile": self.tile,
            "culling": self.culling,
            "density": self.density,
            "range": self.range,
            "motion": self.motion,
            "feed": self.feed,
            "light_source": self.light_source,
            "gpu_capacity": self.gpu_capacity,
            "panes": self.panes,
            "frames": self.frames,
            "skipped": self.skipped,
            "gpu_ms": self.gpu_ms(),
            "cpu_ms": self.cpu_ms,
            "lights_ms": self.lights_ms,
            "upload_bytes": self.upload_bytes,
            "wall_ms": self.wall_ms,
            "render_ms": self.render_ms,
            "bare_pass_ms": self.bare_pass_ms,
            "passes": passes,
            "list_entries": self.list_entries,
            "batches": self.batches,
            "lights_per_tile_mean": self.lights_per_tile_mean,
            "lights_per_tile_max": self.lights_per_tile_max,
            "lit_pixels": self.lit_pixels,
            "visited_per_px": self.visited_per_px,
            "contributing_per_px": self.contributing_per_px,
        })
    }
}

/// The JSON document: `{"adapter", "width", "height", "rows": [...]}`.
pub fn to_json(adapter: &str, width: u32, height: u32, rows: &[Row]) -> Value {
    json!({
        "adapter": adapter,
        "width": width,
        "height": height,
        "rows": rows.iter().map(Row::to_json).collect::<Vec<_>>(),
    })
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

fn opt_f(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.digits$}"))
}

/// CSV with a header line; times in ms; empty cells where a value does not apply.
pub fn to_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "scene,lights,lighting,tile,culling,density,range,motion,feed,light_source,panes,frames,skipped,gpu_ms,cpu_ms,lights_ms,upload_bytes,wall_ms,\
         render_ms",
    );
    for p in PASSES {
        let _ = write!(s, ",{p}_ms");
    }
    s.push_str(
        ",bare_pass_ms,list_entries,batches,lights_per_tile_mean,lights_per_tile_max,lit_pixels,visited_per_px,\
         contributing_per_px\n",
    );
    for r in rows {
        let skipped = r.skipped.as_deref().unwrap_or("").replace([',', '"', '\n'], " ");
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{},{:.4},{:.4}",
            r.scene,
            r.lights,
            r.lighting,
            opt(r.tile),
            r.culling,
            r.density,
            r.range,
            r.motion,
            r.feed,
            r.light_source,
            r.panes,
            r.frames,
            skipped,
            r.gpu_ms(),
            r.cpu_ms,
            r.lights_ms,
            r.upload_bytes,
            r.wall_ms,
            r.render_ms
        );
        for ms in r.passes {
            let _ = write!(s, ",{ms:.4}");
        }
        let _ = writeln!(
            s,
            ",{},{},{},{},{},{},{},{}",
            opt_f(r.bare_pass_ms, 4),
            r.list_entries,
            r.batches,
            opt_f(r.lights_per_tile_mean, 3),
            opt(r.lights_per_tile_max),
            opt(r.lit_pixels),
            opt_f(r.visited_per_px, 3),
            opt_f(r.contributing_per_px, 3)
        );
    }
    s
}

/// The Markdown table printed on stdout.
/// What the table's columns mean, printed above it (docs/benchmark.md says more).
pub const LEGEND: &str = "\
Columns: motion: what moved between frames (none, camera, some = 1,000 lights, all), \
(GPU-written) where the lights were records a host's shader wrote; \
GPU lights: the GPU-written lights' validation; transform … output: each pass's GPU time (timestamp queries), ms, \
layers the transparent layers' passes (`--panes`); GPU ms: their sum; \
CPU ms: the calling thread's CPU time in tilelight (the light-set calls that moved lights, prepare, encode); \
upload KB: what the CPU wrote for the GPU that frame (changed lights' records, constants, instances); \
render ms: wall time the thread spends in Renderer::render (it never waits for the GPU); \
wall ms: from the scene change to finished GPU work; list entries: the fine lists' total; \
visited/px: list entries a lit pixel loops over; contributing/px: of them, the lights that \
really reach it (f64 test). Medians over the timed frames. See docs/benchmark.md.
";

/// The rows as a Markdown table (columns: [`LEGEND`]).
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scene | lights | lighting | tile | density | motion | GPU lights | transform | G-buffer | bounds | binning | lighting | \
         layers | output | GPU ms | CPU ms | upload KB | render ms | wall ms | list entries | lights/tile mean (max) | visited/px | \
         contributing/px |\n",
    );
    s.push_str(
        "|---|---:|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            if r.panes > 0 { format!("{} + {} panes", r.scene, r.panes) } else { r.scene.clone() },
            r.lights,
            r.lighting,
            r.tile.map_or("–".into(), |t| t.to_string()),
            r.density,
            match (r.light_source.as_str(), r.feed.as_str()) {
                ("gpu", _) => match r.gpu_capacity {
                    Some(c) if c as usize > r.lights => format!("{} (GPU-written, capacity {c})", r.motion),
                    _ => format!("{} (GPU-written)", r.motion),
                },
                (_, "scene") => format!("{} (scene-fed)", r.motion),
                _ => r.motion.clone(),
            }
        );
        if let Some(why) = &r.skipped {
            let _ = writeln!(s, " skipped: {why} |||||||||||||||||");
            continue;
        }
        for ms in r.passes {
            let _ = write!(s, " {ms:.2} |");
        }
        let per_tile = match (r.lights_per_tile_mean, r.lights_per_tile_max) {
            (Some(m), Some(x)) => format!("{m:.1} ({x})"),
            _ => "–".into(),
        };
        let _ = writeln!(
            s,
            " {:.2} | {:.2} | {:.1} | {:.2} | {:.2} | {}{} | {} | {} | {} |",
            r.gpu_ms(),
            r.cpu_ms,
            r.upload_bytes as f64 / 1024.0,
            r.render_ms,
            r.wall_ms,
            r.list_entries,
            if r.batches > 1 { format!(" ({} batches)", r.batches) } else { String::new() },
            per_tile,
            opt_f(r.visited_per_px, 1),
            opt_f(r.contributing_per_px, 1)
        );
    }
    s
}

/// The median of `v` (the upper one of an even count); 0 for none.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
