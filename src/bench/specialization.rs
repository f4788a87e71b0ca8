//! `tilelight bench --specialization`: what each specialization saves. Scenes
//! that use only some of the model (only directional lights, only point
//! lights, only spot lights, a mix, no specular, no per-light ambient) are
//! rendered with the pipelines specialized for them and with the general
//! pipelines (`RenderSettings::general_pipeline`: every light kind, the cone
//! test and every term compiled in), in one run, on the same device; per
//! scene the median of each pass's GPU time (timestamp queries).

use anyhow::{bail, Context, Result};
use glam::DVec3;

use super::report::{median, PASSES};
use crate::builtin::{self, StressParams};
use crate::headless::Offscreen;
use crate::scene::{Light, Scene};
use crate::{GpuContext, LightingKey, RenderSettings, Renderer};

/// One scene kind measured both ways.
pub struct SpecRow {
    pub scene: &'static str,
    /// The specialized key the scene derives.
    pub key: LightingKey,
    /// Median GPU ms per pass (`report::PASSES` order): specialized, general.
    pub specialized: [f64; 5],
    pub general: [f64; 5],
}

impl SpecRow {
    pub fn total(v: &[f64; 5]) -> f64 {
        v.iter().sum()
    }
}

/// The scene kinds, from the stress scene with `lights` point/spot lights.
pub fn scenes(lights: usize, seed: u64) -> Vec<(&'static str, Scene)> {
    let stress = |spot_share: f64| builtin::stress(StressParams { lights, seed, spot_share, ..Default::default() });
    let sun = || {
        Light::directional(
            "sun",
            DVec3::new(-0.3, -1.0, -0.4),
            DVec3::splat(0.02),
            DVec3::splat(0.6),
            DVec3::splat(0.4),
        )
    };
    let mut directional = stress(0.0);
    directional.lights = vec![sun(), Light { name: "fill".into(), ..sun() }];
    let points = stress(0.0);
    let spots = stress(1.0);
    let mut mix = stress(0.25);
    mix.lights.push(sun());
    let mut matte = mix.clone();
    for m in &mut matte.materials {
        m.specular = DVec3::ZERO;
    }
    let mut no_ambient = mix.clone();
    for l in &mut no_ambient.lights {
        l.ambient = DVec3::ZERO;
    }
    vec![
        ("only directional", directional),
        ("only point", points),
        ("only spot", spots),
        ("mix (point, spot, directional)", mix),
        ("mix, no specular", matte),
        ("mix, no light ambient", no_ambient),
    ]
}

/// Renders every scene kind specialized and general, `frames` timed frames each after two warm-up frames,
/// the two pipelines' frames interleaved.
pub fn run(ctx: &GpuContext, width: u32, height: u32, lights: usize, frames: usize, seed: u64) -> Result<Vec<SpecRow>> {
    if frames == 0 {
        bail!("--frames must be at least 1");
    }
    let target = Offscreen::try_new(&ctx.device, width, height, wgpu::TextureFormat::Rgba8UnormSrgb)?;
    let mut rows = Vec::new();
    for (name, scene) in scenes(lights, seed) {
        // Both pipelines alive, their frames interleaved: a shared, noisy machine slows both alike.
        let mut renderers = Vec::new();
        for general in [false, true] {
            let settings = RenderSettings { general_pipeline: general, ..Default::default() };
            let mut r = Renderer::new(&ctx.device, &ctx.queue, settings)?;
            if !r.has_timestamps() {
                bail!("the adapter has no TIMESTAMP_QUERY: GPU pass times cannot be measured");
            }
            r.load_scene(&scene)?;
            renderers.push(r);
        }
        let mut samples = vec![vec![Vec::new(); PASSES.len()]; 2];
        let mut key = None;
        for f in 0..frames + 2 {
            for (k, r) in renderers.iter_mut().enumerate() {
                let info = r.render(&scene, &target.target()).with_context(|| name.to_string())?;
                let t = r.read_pass_times()?.context("timestamps")?;
                if k == 0 {
                    key = Some(info.key);
                }
                if f >= 2 {
                    let times = [t.gbuffer_ms, t.bounds_ms, t.binning_ms, t.lighting_ms, t.output_ms];
                    for (s, ms) in samples[k].iter_mut().zip(times) {
                        s.push(ms);
                    }
                }
            }
        }
        let mut medians = [[0.0; 5]; 2];
        for (m, s) in medians.iter_mut().zip(samples.iter_mut()) {
            for (out, v) in m.iter_mut().zip(s.iter_mut()) {
                *out = median(v);
            }
        }
        rows.push(SpecRow { scene: name, key: key.expect("rendered"), specialized: medians[0], general: medians[1] });
    }
    Ok(rows)
}

/// What the key leaves out, in words.
fn left_out(k: &LightingKey) -> String {
    let mut out = Vec::new();
    if !k.has_directional {
        out.push("directional loop");
    }
    if !k.has_local {
        out.push("point/spot loop, bounds, binning");
    }
    if k.has_local && !k.has_spot {
        out.push("cone tests");
    }
    if !k.has_specular {
        out.push("specular");
    }
    if !k.has_light_ambient {
        out.push("light ambient");
    }
    if k.short_lists {
        out.push("eight-fold list loop");
    }
    if out.is_empty() {
        "nothing".into()
    } else {
        out.join(", ")
    }
}

/// The Markdown table: per scene, each pass specialized / general, and the whole frame's saving.
pub fn table(rows: &[SpecRow]) -> String {
    let mut s = String::from(
        "| scene | left out | G-buffer ms | bounds ms | binning ms | lighting ms | output ms | GPU total ms | saved |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let cells: Vec<String> = (0..5).map(|i| format!("{:.1} / {:.1}", r.specialized[i], r.general[i])).collect();
        let (a, b) = (SpecRow::total(&r.specialized), SpecRow::total(&r.general));
        s += &format!(
            "| {} | {} | {} | {:.1} / {:.1} | {:.0} % |\n",
            r.scene,
            left_out(&r.key),
            cells.join(" | "),
            a,
            b,
            100.0 * (b - a) / b.max(1e-9)
        );
    }
    s
}

/// The rows as JSON.
pub fn to_json(adapter: &str, width: u32, height: u32, lights: usize, rows: &[SpecRow]) -> serde_json::Value {
    let pass = |v: &[f64; 5]| -> serde_json::Value {
        PASSES
            .iter()
            .zip(v)
            .map(|(n, ms)| (n.to_string(), serde_json::json!(ms)))
            .collect::<serde_json::Map<_, _>>()
            .into()
    };
    serde_json::json!({
        "adapter": adapter, "width": width, "height": height, "lights": lights,
        "rows": rows.iter().map(|r| serde_json::json!({
            "scene": r.scene,
            "key": format!("{:?}", r.key),
            "specialized": pass(&r.specialized),
            "general": pass(&r.general),
            "specialized_ms": SpecRow::total(&r.specialized),
            "general_ms": SpecRow::total(&r.general),
        })).collect::<Vec<_>>(),
    })
}
