//! WGSL sources, a tiny preprocessor, and the specialization keys.
//!
//! Every shader lives once in `shaders/`; a variant is a set of defines, not a
//! copy of a file. The preprocessor understands, each on its own line:
//!
//! - `#include "shared/x.wgsl"` — pasted once per file (later includes of the
//!   same file are dropped);
//! - `#if NAME`, `#if !NAME`, `#else`, `#endif` — nested as deep as needed.
//!
//! [`LightingKey`] and [`OutputKey`] are derived from the scene, the settings and
//! the target; pipelines are compiled on first use and cached by key
//! (see `passes/`). `tests/shaders.rs` composes and validates every file under
//! every define permutation with naga, without a GPU.

use std::collections::HashSet;

use crate::error::Error;

/// Every WGSL file, by its path under `shaders/`.
pub const SOURCES: &[(&str, &str)] = &[
    ("shared/types.wgsl", include_str!("../shaders/shared/types.wgsl")),
    ("shared/lighting.wgsl", include_str!("../shaders/shared/lighting.wgsl")),
    ("shared/cull.wgsl", include_str!("../shaders/shared/cull.wgsl")),
    ("shared/srgb.wgsl", include_str!("../shaders/shared/srgb.wgsl")),
    ("tile_bounds.wgsl", include_str!("../shaders/tile_bounds.wgsl")),
    ("scan.wgsl", include_str!("../shaders/scan.wgsl")),
    ("bin_coarse.wgsl", include_str!("../shaders/bin_coarse.wgsl")),
    ("bin_fine.wgsl", include_str!("../shaders/bin_fine.wgsl")),
    ("gbuffer.wgsl", include_str!("../shaders/gbuffer.wgsl")),
    ("lighting.wgsl", include_str!("../shaders/lighting.wgsl")),
    ("output.wgsl", include_str!("../shaders/output.wgsl")),
    ("probe.wgsl", include_str!("../shaders/probe.wgsl")),
    ("shared/lighting_f16.wgsl", include_str!("../shaders/shared/lighting_f16.wgsl")),
    ("gouraud.wgsl", include_str!("../shaders/gouraud.wgsl")),
    ("shared/gbuffer_compact.wgsl", include_str!("../shaders/shared/gbuffer_compact.wgsl")),
    ("shared/light_loops.wgsl", include_str!("../shaders/shared/light_loops.wgsl")),
    ("handoff.wgsl", include_str!("../shaders/handoff.wgsl")),
    ("shared/fullscreen.wgsl", include_str!("../shaders/shared/fullscreen.wgsl")),
    ("light_transform.wgsl", include_str!("../shaders/light_transform.wgsl")),
    ("shared/world_light.wgsl", include_str!("../shaders/shared/world_light.wgsl")),
    ("gpu_lights.wgsl", include_str!("../shaders/gpu_lights.wgsl")),
    ("shared/gpu_light_record.wgsl", include_str!("../shaders/shared/gpu_light_record.wgsl")),
    ("heatmap_longest.wgsl", include_str!("../shaders/heatmap_longest.wgsl")),
    ("heatmap.wgsl", include_str!("../shaders/heatmap.wgsl")),
    ("shared/surface.wgsl", include_str!("../shaders/shared/surface.wgsl")),
    ("shared/layers.wgsl", include_str!("../shaders/shared/layers.wgsl")),
    ("shared/colored.wgsl", include_str!("../shaders/shared/colored.wgsl")),
    ("layers.wgsl", include_str!("../shaders/layers.wgsl")),
    ("layer_lighting.wgsl", include_str!("../shaders/layer_lighting.wgsl")),
    ("layer_composite.wgsl", include_str!("../shaders/layer_composite.wgsl")),
    ("host_lights.wgsl", include_str!("../shaders/host_lights.wgsl")),
    ("layer_args.wgsl", include_str!("../shaders/layer_args.wgsl")),
    ("bare.wgsl", include_str!("../shaders/bare.wgsl")),
    ("shared/terms.wgsl", include_str!("../shaders/shared/terms.wgsl")),
    ("shared/list_loop.wgsl", include_str!("../shaders/shared/list_loop.wgsl")),
    ("shared/batch_slice.wgsl", include_str!("../shaders/shared/batch_slice.wgsl")),
];

/// The entry files (the others are only included) and the defines each reads.
pub const ENTRY_FILES: &[(&str, &[&str])] = &[
    ("gbuffer.wgsl", &["TEXTURED", "EMISSIVE", "COMPACT"]),
    (
        "lighting.wgsl",
        &[
            "HAS_DIRECTIONAL",
            "HAS_LOCAL",
            "HAS_SPOT",
            "PHONG",
            "TILED",
            "ACCUMULATE",
            "NO_SPECULAR",
            "NO_LIGHT_AMBIENT",
            "INFINITE_VIEWER",
            "F16",
            "GOURAUD",
            "TEXTURED",
            "EMISSIVE",
            "COMPACT",
            "OVERFLOW",
            "SHORT_LISTS",
        ],
    ),
    ("tile_bounds.wgsl", &["COMPACT"]),
    ("scan.wgsl", &["SUMS"]),
    ("bin_coarse.wgsl", &["HAS_SPOT"]),
    ("bin_fine.wgsl", &["HAS_SPOT"]),
    ("output.wgsl", &["ENCODE_SRGB", "KEEP_BACKGROUND"]),
    ("handoff.wgsl", &["HDR_F16", "COMPACT"]),
    ("probe.wgsl", &["HAS_SPOT", "PHONG"]),
    ("light_transform.wgsl", &["F64"]),
    ("gpu_lights.wgsl", &["F64"]),
    ("heatmap_longest.wgsl", &[]),
    ("heatmap.wgsl", &["COMPACT", "SRGB"]),
    (
        "layers.wgsl",
        &[
            "HAS_DIRECTIONAL",
            "PHONG",
            "NO_SPECULAR",
            "NO_LIGHT_AMBIENT",
            "INFINITE_VIEWER",
            "F16",
            "TEXTURED",
            "EMISSIVE",
            "COMPACT",
        ],
    ),
    (
        "layer_lighting.wgsl",
        &[
            "HAS_SPOT",
            "PHONG",
            "NO_SPECULAR",
            "NO_LIGHT_AMBIENT",
            "INFINITE_VIEWER",
            "F16",
            "TEXTURED",
            "TILED",
            "SHORT_LISTS",
        ],
    ),
    ("layer_composite.wgsl", &[]),
    ("layer_args.wgsl", &[]),
    ("bare.wgsl", &[]),
    ("host_lights.wgsl", &["HAS_SPOT", "PHONG"]),
    (
        "gouraud.wgsl",
        &["HAS_DIRECTIONAL", "HAS_LOCAL", "HAS_SPOT", "PHONG", "NO_SPECULAR", "NO_LIGHT_AMBIENT", "INFINITE_VIEWER"],
    ),
];

/// The defines `file` takes (its row of [`ENTRY_FILES`]): what a pass keeps of a key's
/// defines when the key also drives other shaders.
pub fn entry_defines(file: &str) -> &'static [&'static str] {
    ENTRY_FILES.iter().find(|(f, _)| *f == file).map_or(&[], |(_, d)| d)
}

fn source(path: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(p, _)| *p == path).map(|(_, s)| *s)
}

/// Composes `file` with `defines` set: resolves includes and conditionals.
pub fn compose(file: &str, defines: &[&str]) -> Result<String, Error> {
    let mut out = String::new();
    let mut included = HashSet::new();
    compose_into(file, defines, &mut out, &mut included)?;
    Ok(out)
}

fn compose_into(file: &str, defines: &[&str], out: &mut String, included: &mut HashSet<String>) -> Result<(), Error> {
    let err = |line: usize, message: String| Error::Shader { file: format!("{file}:{line}"), message };
    let text = source(file).ok_or_else(|| Error::Shader { file: file.into(), message: "no such shader".into() })?;
    included.insert(file.to_string());
    // Stack of (this branch active, an earlier branch at this level was taken).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let active = |stack: &Vec<(bool, bool)>| stack.iter().all(|(a, _)| *a);
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("#if ") {
            let name = rest.trim();
            let (negate, name) = match name.strip_prefix('!') {
                Some(n) => (true, n.trim()),
                None => (false, name),
            };
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(err(lineno, format!("bad #if condition `{rest}`")));
            }
            let cond = defines.contains(&name) != negate;
            stack.push((cond, cond));
        } else if t == "#else" {
            let top = stack.last_mut().ok_or_else(|| err(lineno, "#else without #if".into()))?;
            top.0 = !top.1;
            top.1 = true;
        } else if t == "#endif" {
            stack.pop().ok_or_else(|| err(lineno, "#endif without #if".into()))?;
        } else if let Some(rest) = t.strip_prefix("#include ") {
            if !active(&stack) {
                continue;
            }
            let path = rest.trim().trim_matches('"');
            if !included.contains(path) {
                compose_into(path, defines, out, included)?;
            }
        } else if t.starts_with('#') {
            return Err(err(lineno, format!("unknown directive `{t}`")));
        } else if active(&stack) {
            out.push_str(line);
            out.push('\n');
        }
    }
    if !stack.is_empty() {
        return Err(err(text.lines().count(), "#if without #endif".into()));
    }
    Ok(())
}

/// Which specular term the lighting pass evaluates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum SpecularModel {
    /// max(N·H, 0)^n, H = normalize(L + V) (the default).
    #[default]
    BlinnPhong,
    /// max(N·H, 0)^(4n): Blinn-Phong with the exponent scaled by
    /// [`BLINN_MATCH_FACTOR`] so its highlight has Phong's size (see there).
    #[cfg_attr(
        feature = "cli",
        value(name = "blinn-phong-4n", help = "Blinn-Phong with the exponent × 4: Phong's highlight size")
    )]
    BlinnPhongMatched,
    /// max(R·V, 0)^n, R = reflect(−L, N).
    Phong,
}

/// The exponent factor that gives Blinn-Phong Phong's highlight. Where L, N
/// and V are coplanar the angle between R and V is twice the angle α between
/// N and H, so Phong's cos(2α)^n ≈ exp(−2nα²) and Blinn-Phong's cos(α)^m ≈
/// exp(−mα²/2): the two Gaussians agree for m = 4n. Off that plane the two
/// lobes differ in shape (Blinn-Phong's stays round in H, Phong's stretches at
/// grazing angles), which no factor removes; the accuracy report measures what is left.
pub const BLINN_MATCH_FACTOR: f64 = 4.0;

impl SpecularModel {
    /// The term the shader evaluates: the matched model is Blinn-Phong with a larger exponent.
    pub fn shader_model(self) -> SpecularModel {
        match self {
            SpecularModel::Phong => SpecularModel::Phong,
            _ => SpecularModel::BlinnPhong,
        }
    }

    /// What the material's shininess is multiplied by before upload.
    pub fn exponent_scale(self) -> f64 {
        match self {
            SpecularModel::BlinnPhongMatched => BLINN_MATCH_FACTOR,
            _ => 1.0,
        }
    }

    /// The name the CLI and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            SpecularModel::BlinnPhong => "blinn-phong",
            SpecularModel::BlinnPhongMatched => "blinn-phong-4n",
            SpecularModel::Phong => "phong",
        }
    }
}

/// What the lighting pass is specialized for: the light kinds present and the
/// model switches. Derived from the scene and the settings each frame; two
/// frames with the same key share one pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LightingKey {
    /// Directional lights present.
    pub has_directional: bool,
    /// Point or spot lights present.
    pub has_local: bool,
    /// Spot lights present: without, the cone factor is compiled out.
    pub has_spot: bool,
    /// The specular model compiled in.
    pub specular: SpecularModel,
    /// Loop over the pixel's tile list instead of every light.
    pub tiled: bool,
    /// A later batch of lights: add to the previous batch's image.
    pub accumulate: bool,
    /// Some material has K_s > 0 and some light S > 0: without, the specular
    /// term (pow, half vector, gate) is compiled out.
    pub has_specular: bool,
    /// Some light has ambient A > 0: without, the per-light ambient term is compiled out.
    pub has_light_ambient: bool,
    /// Tile side of a tiled variant (a pipeline constant: the pixel → tile
    /// division becomes a shift); 0 for brute force.
    pub tile_size: u32,
    /// V = +Z (the camera's −forward) at every pixel instead of normalize(eye − P).
    pub infinite_viewer: bool,
    /// Evaluate each light's geometry and factors in f16 (SHADER_F16), colours and sums in f32.
    pub f16: bool,
    /// The frame was lit per vertex by the Gouraud pass: the lighting pass
    /// only copies the interpolated colour into the HDR image.
    pub gouraud: bool,
    /// The G-buffer carries a per-pixel colour that scales the material.
    pub textured: bool,
    /// Add the G-buffer's emission (first batch only).
    pub emissive: bool,
    /// The G-buffer is the compact layout (depth + octahedral normal).
    pub compact: bool,
    /// Tiled: the list loop takes one light an iteration instead of eight, up to
    /// [`crate::passes::lighting::SHORT_LIST_LIGHTS`] entries (a batch with a longer list
    /// goes to the overflow fix-up); the same sums in the same order. The eight-fold
    /// loop's code alone cost llvmpipe about half the lighting pass, run or not; the
    /// general pipeline keeps it.
    pub short_lists: bool,
}

impl LightingKey {
    /// The WGSL defines of this variant (shaders/lighting.wgsl).
    pub fn defines(&self) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.has_directional {
            d.push("HAS_DIRECTIONAL");
        }
        if self.has_local {
            d.push("HAS_LOCAL");
        }
        if self.has_spot {
            d.push("HAS_SPOT");
        }
        if self.specular.shader_model() == SpecularModel::Phong {
            d.push("PHONG");
        }
        if self.tiled {
            d.push("TILED");
        }
        if self.accumulate {
            d.push("ACCUMULATE");
        }
        if !self.has_specular {
            d.push("NO_SPECULAR");
        }
        if !self.has_light_ambient {
            d.push("NO_LIGHT_AMBIENT");
        }
        if self.infinite_viewer {
            d.push("INFINITE_VIEWER");
        }
        if self.f16 {
            d.push("F16");
        }
        if self.gouraud {
            d.push("GOURAUD");
        }
        if self.textured {
            d.push("TEXTURED");
        }
        if self.emissive {
            d.push("EMISSIVE");
        }
        if self.compact {
            d.push("COMPACT");
        }
        if self.short_lists {
            d.push("SHORT_LISTS");
        }
        d
    }

    /// Pipeline-overridable constants of the variant.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        if self.tiled {
            vec![("TILE_SIZE", self.tile_size as f64)]
        } else {
            vec![]
        }
    }

    /// The same lighting mode (specular model, tiled, batch, tile size) with
    /// every light-derived feature compiled in: the variant that handles every
    /// scene, which the specialized ones are checked against. The surface
    /// switches (`textured`, `emissive`) stay the scene's: they follow what the
    /// G-buffer holds, not which lights run.
    pub fn general(self) -> Self {
        LightingKey {
            has_directional: true,
            has_local: true,
            has_spot: true,
            has_specular: true,
            has_light_ambient: true,
            short_lists: false,
            ..self
        }
    }
}

/// What the G-buffer pass is specialized for. Without `textured` it is the
/// pass of before textures existed: one vertex stream, no bind group 1, every
/// covered pixel white; untextured scenes render bit-identically to then.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct GBufferKey {
    /// Some drawn material has a base colour texture, alpha MASK or emission,
    /// or some drawn mesh has vertex colours.
    pub textured: bool,
    /// Some drawn material emits: the emissive pass runs (implies `textured`).
    pub emissive: bool,
    /// Write the compact layout (`GBufferPrecision::Compact` of the settings).
    pub compact: bool,
}

impl GBufferKey {
    pub fn defines(&self) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.textured {
            d.push("TEXTURED");
        }
        if self.emissive {
            d.push("EMISSIVE");
        }
        if self.compact {
            d.push("COMPACT");
        }
        d
    }
}

/// What the binning passes are specialized for: without spot lights the cone
/// test is compiled out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BinningKey {
    pub has_spot: bool,
}

impl BinningKey {
    pub fn defines(&self) -> Vec<&'static str> {
        if self.has_spot {
            vec!["HAS_SPOT"]
        } else {
            vec![]
        }
    }
}

/// Whether a define set of lighting.wgsl is one the renderer can build: the
/// 3,456 of its 2¹⁵ that tests/shaders.rs validates with naga (the whole sweep
/// took 100–135 s of the suite on 2 cores; `TILELIGHT_ALL_VARIANTS=1` runs it),
/// each rule held by the code that makes the keys, and checked in debug builds
/// for every pipeline the lighting pass compiles:
/// - HAS_SPOT and TILED need HAS_LOCAL (spot lights are local lights; a frame
///   bins only when it has point or spot lights; `general` sets both);
/// - ACCUMULATE (later batches) and OVERFLOW (the fix-up) exist only on tiled keys;
/// - GOURAUD frames are never tiled, textured or emissive;
/// - EMISSIVE implies TEXTURED (the G-buffer key's rule);
/// - PHONG is chosen only with a specular term (else one Blinn-Phong key serves);
/// - SHORT_LISTS exists only on tiled keys, and not with OVERFLOW, which walks masks (its
///   key is the lighting pass's own with SHORT_LISTS left in; the define then changes
///   nothing, so one of the two sets is validated).
pub fn lighting_variant_reachable(set: &[&str]) -> bool {
    let has = |d: &str| set.contains(&d);
    !(has("HAS_SPOT") && !has("HAS_LOCAL")
        || has("SHORT_LISTS") && (!has("TILED") || has("OVERFLOW"))
        || has("TILED") && !has("HAS_LOCAL")
        || (has("ACCUMULATE") || has("OVERFLOW")) && !has("TILED")
        || has("GOURAUD") && (has("TILED") || has("TEXTURED") || has("EMISSIVE"))
        || has("EMISSIVE") && !has("TEXTURED")
        || has("PHONG") && has("NO_SPECULAR"))
}

/// What the output pass is specialized for: how the target wants its
/// values, and whether pixels without geometry keep what the host drew.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct OutputKey {
    pub format: wgpu::TextureFormat,
    pub keep_background: bool,
}

impl OutputKey {
    /// Linear unorm formats need the shader to apply the sRGB curve; sRGB
    /// formats do it in hardware; float formats take linear values.
    pub fn encode_srgb(&self) -> bool {
        use wgpu::TextureFormat as F;
        matches!(self.format, F::Rgba8Unorm | F::Bgra8Unorm | F::Rgb10a2Unorm | F::Rgba16Unorm)
    }

    pub fn defines(&self) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.encode_srgb() {
            d.push("ENCODE_SRGB");
        }
        if self.keep_background {
            d.push("KEEP_BACKGROUND");
        }
        d
    }
}

/// What a handoff pass writes (shaders/handoff.wgsl): the HDR image or the
/// depth, into a view of this format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HandoffKey {
    /// The host's view format (Rgba16Float or Rgba32Float for the HDR image; a depth format for depth).
    pub format: wgpu::TextureFormat,
    /// The frame's G-buffer is compact (depth keys only: the HDR handoff does not read it).
    pub compact: bool,
}

impl HandoffKey {
    /// Depth, not the HDR image.
    pub fn is_depth(&self) -> bool {
        self.format.is_depth_stencil_format()
    }

    pub fn defines(&self) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.format == wgpu::TextureFormat::Rgba16Float {
            d.push("HDR_F16");
        }
        if self.compact && self.is_depth() {
            d.push("COMPACT");
        }
        d
    }
}
