//! glTF 2.0 files (`.gltf` with external or embedded buffers, `.glb`) → [`Scene`].
//!
//! 1. Parse: the `gltf` crate reads the JSON (or the GLB container) and checks
//!    every index in it; required extensions other than `KHR_lights_punctual`
//!    are refused first, by name.
//! 2. Buffers: GLB chunk, `data:` URIs and relative paths, read here (not by the
//!    crate's importer, which would also decode every image we do not use).
//! 3. Accessors: read here with every byte range checked against its buffer
//!    view and buffer, all component types, normalized integers, strides and
//!    sparse substitution; a bad range is an error naming the accessor.
//! 4. Nodes: the default scene's hierarchy, matrix or TRS, composed in f64.
//!    Each triangle primitive becomes one [`Mesh`]; each node × primitive one
//!    [`Instance`]. Strips and fans become lists; points and lines are skipped.
//! 5. Materials, lights and cameras are mapped as the README's glTF section
//!    documents (`metallic_roughness_to_blinn_phong`, [`PHOTOMETRIC_SCALE`]).
//!    Base colour and emissive textures: their images are decoded (PNG, JPEG)
//!    once each, on first use; samplers, texture coordinate sets 0 and 1 and
//!    KHR_texture_transform are kept. An image that is missing, undecodable or
//!    larger than [`LoadOptions::max_texture_size`] is a warning, and the
//!    material keeps its factor.
//! 6. The result passes [`Scene::validate`], or loading fails naming the object.
//!
//! Whatever is skipped or substituted is reported in [`Loaded::warnings`]; a
//! malformed file is an [`Error::Gltf`], never a panic.

// `!(x > 0.0)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;

use ::gltf as gl;
use glam::{DMat3, DMat4, DQuat, DVec3};
use serde_json::Value;

use crate::builtin::{hue, Rng};
use crate::error::{Error, Result};
use crate::scene::*;

/// The extensions a file may require and still be loaded.
pub const SUPPORTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_emissive_strength"];

/// glTF light intensity (candela for point and spot lights, lux for
/// directional ones) → the model's unitless D_l = S_l, per unit of `color`.
///
/// A Lambertian surface of albedo K_d at distance d from I candela has
/// luminance K_d/π · I/d² · cos θ; the model gives K_d · D_l · f(d) · cos θ
/// with f ≈ 1/d² (attenuation (1, 0, 1)). D_l = I/(4π) therefore renders a
/// quarter of the physical luminance in cd/m² (the same holds for lux and
/// directional lights): a fixed exposure of −2 EV against nits. The spots of
/// LightsSpot.gltf (a Blender 3.2 export: 450 cd, 5 m above a plane of
/// K_d = 0.8) give 0.8·450/(4π)·0.8/26 ≈ 0.88 of diffuse at the red spot's
/// centre; with ambient and specular the GPU renders 0.948 there
/// (`tests/gltf.rs`), inside ACES's range at the default exposure.
pub const PHOTOMETRIC_SCALE: f64 = 1.0 / (4.0 * std::f64::consts::PI);

/// Largest element count read from an accessor that has no buffer view (its
/// zeros would otherwise be allocated from a number in the JSON alone).
const MAX_VIRTUAL_ELEMENTS: usize = 1 << 22;

/// Scene ambient I_a of a loaded file (glTF has none).
pub const DEFAULT_AMBIENT: f64 = 0.03;

/// How to turn a file into a scene.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Index in the file's `cameras` to view through; `None`: the first camera
    /// that a node of the scene places, or automatic framing when there is none.
    pub camera: Option<usize>,
    /// Width / height of the target, for automatic framing (a file's own
    /// cameras always get the target's aspect ratio at render time).
    pub aspect: f64,
    /// Largest image side kept (the device's `max_texture_dimension_2d`); a
    /// larger image is a warning and its material keeps the factor.
    pub max_texture_size: u32,
}

/// WebGPU's default `max_texture_dimension_2d` (desktop GPUs and lavapipe
/// allow more; a device below it makes `Renderer::load_scene` name the image).
pub const DEFAULT_MAX_TEXTURE_SIZE: u32 = 8192;

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { camera: None, aspect: 16.0 / 9.0, max_texture_size: DEFAULT_MAX_TEXTURE_SIZE }
    }
}

/// What a file holds, one line per object, for `tilelight info FILE`.
#[derive(Clone, Debug, Default)]
pub struct Contents {
    pub meshes: Vec<String>,
    pub materials: Vec<String>,
    pub textures: Vec<String>,
    pub lights: Vec<String>,
    pub cameras: Vec<String>,
    /// Scenes, nodes, skins, animations, extensions.
    pub other: Vec<String>,
}

/// A loaded file.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub scene: Scene,
    /// What was skipped or approximated, one line each (the CLI prints them to stderr).
    pub warnings: Vec<String>,
    /// What was chosen: camera, framing, default light (the CLI prints them to stderr too).
    pub notes: Vec<String>,
    /// World-space bounds (min, max) of the drawn geometry; `None` when nothing is drawn.
    pub bounds: Option<(DVec3, DVec3)>,
    pub contents: Contents,
}

/// Loads a `.gltf` or `.glb` file; external buffers are read relative to it.
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Loaded> {
    let path = path.as_ref();
    let fail = |message: String| Error::Gltf { file: path.display().to_string(), message };
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    load_bytes(&bytes, path.parent(), options).map_err(fail)
}

/// Loads glTF or GLB bytes held in memory. `base` is the directory relative
/// URIs are resolved against (`None`: only embedded buffers can be read).
pub fn load_slice(bytes: &[u8], base: Option<&Path>, name: &str, options: &LoadOptions) -> Result<Loaded> {
    load_bytes(bytes, base, options).map_err(|message| Error::Gltf { file: name.to_string(), message })
}

type R<T> = std::result::Result<T, String>;

fn named(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) if !n.is_empty() => format!("{kind} {index} \"{n}\""),
        _ => format!("{kind} {index}"),
    }
}

fn parse(bytes: &[u8]) -> R<(gl::Document, Option<Vec<u8>>)> {
    let binary = bytes.starts_with(b"glTF");
    let raw = gl::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gl::Error::Binary(e) => format!("invalid GLB container: {e}"),
        gl::Error::Deserialize(e) if binary => format!("invalid JSON chunk in the GLB: {e}"),
        gl::Error::Deserialize(e) => {
            if bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{') {
                format!("invalid glTF JSON: {e}")
            } else {
                format!("not a glTF file (neither GLB nor JSON): {e}")
            }
        }
        e => format!("cannot parse: {e}"),
    })?;
    let gl::Gltf { document, blob } = raw;
    let json = document.into_json();
    for (i, ext) in json.extensions_required.iter().enumerate() {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            return Err(format!(
                "extensionsRequired[{i}]: the file requires extension \"{ext}\", which tilelight does not \
                 support (supported: {})",
                SUPPORTED_EXTENSIONS.join(", ")
            ));
        }
    }
    // gltf-json's validation indexes the POSITION accessor unchecked (a panic on
    // an out-of-range index in 1.4.1): check that one first.
    for (mi, mesh) in json.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.get(&gl::json::validation::Checked::Valid(gl::Semantic::Positions)) {
                if i.value() >= json.accessors.len() {
                    return Err(format!(
                        "invalid glTF: meshes[{mi}].primitives[{pi}].attributes.POSITION: accessor {} does not \
                         exist ({} accessors)",
                        i.value(),
                        json.accessors.len()
                    ));
                }
            }
        }
    }
    // Backstop for other such bugs in the parser: an error, not a crashed host.
    let validated = std::panic::catch_unwind(move || gl::Document::from_json(json))
        .map_err(|_| "the glTF parser failed on this file (a bug in the gltf crate; please report it)".to_string())?;
    let document = validated.map_err(|e| match e {
        gl::Error::Validation(list) => {
            let shown: Vec<String> =
                list.iter().take(8).map(|(path, err)| format!("{}: {err}", path.as_str())).collect();
            let more = if list.len() > 8 { format!(" (and {} more)", list.len() - 8) } else { String::new() };
            format!("invalid glTF: {}{more}", shown.join("; "))
        }
        e => format!("invalid glTF: {e}"),
    })?;
    Ok((document, blob))
}

fn percent_decode(uri: &str) -> R<String> {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = uri.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(h, 16).ok());
            out.push(hex.ok_or_else(|| format!("bad percent-encoding in URI \"{uri}\""))?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI \"{uri}\" does not decode to UTF-8"))
}

fn read_uri(uri: &str, base: Option<&Path>) -> R<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest.split_once(";base64,").ok_or("a data: URI that is not base64")?;
        return base64::decode(payload).map_err(|e| format!("bad base64 in its data: URI: {e}"));
    }
    if uri.contains(':') {
        return Err(format!("URI \"{uri}\": only data: URIs and relative paths are read"));
    }
    let rel = percent_decode(uri)?;
    let base = base.ok_or_else(|| format!("external file \"{uri}\", but the glTF was loaded from memory"))?;
    let path = base.join(rel);
    std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

fn load_buffers(doc: &gl::Document, mut blob: Option<Vec<u8>>, base: Option<&Path>) -> R<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let label = named("buffer", buffer.index(), buffer.name());
        let data = match buffer.source() {
            gl::buffer::Source::Bin => {
                blob.take().ok_or_else(|| format!("{label}: refers to the GLB binary chunk, which the file lacks"))?
            }
            gl::buffer::Source::Uri(uri) => read_uri(uri, base).map_err(|m| format!("{label}: {m}"))?,
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "{label}: byteLength is {} but only {} bytes could be read (truncated?)",
                buffer.length(),
                data.len()
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes of a buffer view, checked against its buffer.
fn view_bytes<'b>(view: &gl::buffer::View, buffers: &'b [Vec<u8>]) -> R<&'b [u8]> {
    let b = view.buffer();
    let data =
        buffers.get(b.index()).ok_or_else(|| format!("buffer view {}: no buffer {}", view.index(), b.index()))?;
    let start = view.offset();
    let end = start.checked_add(view.length());
    // Beyond the declared byteLength is padding at best: refuse it too.
    let limit = b.length().min(data.len());
    end.filter(|&e| e <= limit).map(|e| &data[start..e]).ok_or_else(|| {
        format!(
            "buffer view {}: bytes {start}..{} overrun buffer {} ({limit} bytes)",
            view.index(),
            start as u128 + view.length() as u128,
            b.index()
        )
    })
}

/// Checks that `count` elements of `size` bytes, `stride` apart from `offset`,
/// lie inside a view of `len` bytes.
fn check_range(label: &str, view: usize, len: usize, offset: usize, count: usize, size: usize, stride: usize) -> R<()> {
    if count == 0 {
        return Ok(());
    }
    let end = (count - 1).checked_mul(stride).and_then(|x| x.checked_add(offset)).and_then(|x| x.checked_add(size));
    match end {
        Some(e) if e <= len => Ok(()),
        _ => Err(format!(
            "{label}: {count} elements of {size} bytes (stride {stride}) from byte {offset} overrun buffer view \
             {view} ({len} bytes)"
        )),
    }
}

fn component(dt: gl::accessor::DataType, b: &[u8], normalized: bool) -> f64 {
    use gl::accessor::DataType as D;
    // Normalized signed integers: max(c / (2ⁿ⁻¹ − 1), −1), as glTF specifies.
    match dt {
        D::I8 => {
            let v = b[0] as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        D::U8 => {
            let v = b[0] as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        D::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        D::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        D::U32 => {
            let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
            if normalized {
                v / u32::MAX as f64
            } else {
                v
            }
        }
        D::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// Reads a scalar or vector accessor into `count × n` values (n its
/// component count), with sparse substitution; every range is checked.
fn read_accessor(acc: &gl::Accessor, buffers: &[Vec<u8>], what: &str) -> R<(Vec<f64>, usize)> {
    use gl::accessor::Dimensions as Dim;
    let label = format!("{} ({what})", named("accessor", acc.index(), acc.name()));
    let n = match acc.dimensions() {
        Dim::Scalar => 1,
        Dim::Vec2 => 2,
        Dim::Vec3 => 3,
        Dim::Vec4 => 4,
        d => return Err(format!("{label}: type {d:?} is not vertex data")),
    };
    let dt = acc.data_type();
    let csize = dt.size();
    let elem = csize * n;
    let count = acc.count();
    let norm = acc.normalized();
    if acc.view().is_none() && count > MAX_VIRTUAL_ELEMENTS {
        return Err(format!("{label}: count {count} without a buffer view exceeds {MAX_VIRTUAL_ELEMENTS}"));
    }
    let mut out = Vec::new();
    if let Some(view) = acc.view() {
        let bytes = view_bytes(&view, buffers).map_err(|m| format!("{label}: {m}"))?;
        let stride = view.stride().unwrap_or(elem);
        if stride < elem {
            return Err(format!(
                "{label}: byteStride {stride} of buffer view {} is less than an element ({elem} bytes)",
                view.index()
            ));
        }
        check_range(&label, view.index(), bytes.len(), acc.offset(), count, elem, stride)?;
        out.reserve_exact(count * n);
        for i in 0..count {
            let at = acc.offset() + i * stride;
            out.extend((0..n).map(|c| component(dt, &bytes[at + c * csize..], norm)));
        }
    } else {
        out.resize(count * n, 0.0);
    }
    if let Some(sparse) = acc.sparse() {
        let k = sparse.count();
        if k > count {
            return Err(format!("{label}: {k} sparse values for {count} elements"));
        }
        let idx = sparse.indices();
        let iview = idx.view();
        let ibytes = view_bytes(&iview, buffers).map_err(|m| format!("{label}: sparse indices: {m}"))?;
        let isize = idx.index_type().size();
        check_range(&format!("{label}: sparse indices"), iview.index(), ibytes.len(), idx.offset(), k, isize, isize)?;
        let vals = sparse.values();
        let vview = vals.view();
        let vbytes = view_bytes(&vview, buffers).map_err(|m| format!("{label}: sparse values: {m}"))?;
        check_range(&format!("{label}: sparse values"), vview.index(), vbytes.len(), vals.offset(), k, elem, elem)?;
        for j in 0..k {
            let at = idx.offset() + j * isize;
            let b = &ibytes[at..];
            let target = match isize {
                1 => b[0] as usize,
                2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
            };
            if target >= count {
                return Err(format!("{label}: sparse index {target} is out of range for {count} elements"));
            }
            let at = vals.offset() + j * elem;
            for c in 0..n {
                out[target * n + c] = component(dt, &vbytes[at + c * csize..], norm);
            }
        }
    }
    Ok((out, n))
}

fn read_vec3s(acc: &gl::Accessor, buffers: &[Vec<u8>], what: &str) -> R<Vec<[f64; 3]>> {
    let (v, n) = read_accessor(acc, buffers, what)?;
    if n != 3 {
        return Err(format!("{}: {what} must be VEC3, got {n} components", named("accessor", acc.index(), acc.name())));
    }
    Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn read_indices(acc: &gl::Accessor, buffers: &[Vec<u8>]) -> R<Vec<u32>> {
    use gl::accessor::DataType as D;
    let label = named("accessor", acc.index(), acc.name());
    if !matches!(acc.data_type(), D::U8 | D::U16 | D::U32) || acc.normalized() {
        return Err(format!("{label} (indices): must be unsigned integers, got {:?}", acc.data_type()));
    }
    let (v, n) = read_accessor(acc, buffers, "indices")?;
    if n != 1 {
        return Err(format!("{label} (indices): must be SCALAR, got {n} components"));
    }
    Ok(v.into_iter().map(|x| x as u32).collect())
}

/// A triangle list from a primitive's index sequence, or `None` for points and lines.
fn triangulate(mode: gl::mesh::Mode, seq: &[u32]) -> Option<Vec<u32>> {
    use gl::mesh::Mode as M;
    let mut tris = Vec::new();
    match mode {
        M::Triangles => tris.extend_from_slice(&seq[..seq.len() / 3 * 3]),
        // Every other triangle of a strip is reversed to keep one winding.
        M::TriangleStrip => {
            for i in 0..seq.len().saturating_sub(2) {
                let (a, b, c) = (seq[i], seq[i + 1], seq[i + 2]);
                tris.extend_from_slice(&if i % 2 == 0 { [a, b, c] } else { [b, a, c] });
            }
        }
        M::TriangleFan => {
            for i in 1..seq.len().saturating_sub(1) {
                tris.extend_from_slice(&[seq[0], seq[i], seq[i + 1]]);
            }
        }
        M::Points | M::Lines | M::LineLoop | M::LineStrip => return None,
    }
    Some(tris)
}

fn load_primitive(
    mesh: &gl::Mesh,
    prim: &gl::Primitive,
    buffers: &[Vec<u8>],
    warnings: &mut Vec<String>,
) -> R<Option<Mesh>> {
    let label = format!("{} primitive {}", named("mesh", mesh.index(), mesh.name()), prim.index());
    let mode = prim.mode();
    if matches!(
        mode,
        gl::mesh::Mode::Points | gl::mesh::Mode::Lines | gl::mesh::Mode::LineLoop | gl::mesh::Mode::LineStrip
    ) {
        warnings.push(format!("{label}: mode {mode:?} skipped (only triangles are drawn)"));
        return Ok(None);
    }
    let Some(pos_acc) = prim.get(&gl::Semantic::Positions) else {
        warnings.push(format!("{label}: no POSITION attribute, skipped"));
        return Ok(None);
    };
    let positions = read_vec3s(&pos_acc, buffers, "POSITION").map_err(|m| format!("{label}: {m}"))?;
    if positions.len() > u32::MAX as usize {
        return Err(format!("{label}: too many vertices ({})", positions.len()));
    }
    let mut pos32 = Vec::with_capacity(positions.len());
    for (i, p) in positions.iter().enumerate() {
        let q = p.map(|c| c as f32);
        if !q.iter().all(|c| c.is_finite()) {
            return Err(format!("{label}: POSITION of vertex {i} is not finite: {p:?}"));
        }
        pos32.push(q);
    }
    let normals = match prim.get(&gl::Semantic::Normals) {
        None => None,
        Some(acc) => {
            let n = read_vec3s(&acc, buffers, "NORMAL").map_err(|m| format!("{label}: {m}"))?;
            if n.len() != positions.len() {
                return Err(format!("{label}: {} normals for {} vertices", n.len(), positions.len()));
            }
            let mut bad = 0;
            let n: Vec<[f32; 3]> = n
                .iter()
                .map(|v| {
                    let q = v.map(|c| c as f32);
                    if q.iter().all(|c| c.is_finite()) {
                        q
                    } else {
                        bad += 1;
                        [0.0; 3]
                    }
                })
                .collect();
            if bad > 0 {
                warnings.push(format!("{label}: {bad} non-finite normals rebuilt from the faces"));
            }
            Some(n)
        }
    };
    let seq: Vec<u32> = match prim.indices() {
        Some(acc) => {
            let idx = read_indices(&acc, buffers).map_err(|m| format!("{label}: {m}"))?;
            if let Some(k) = idx.iter().position(|&i| i as usize >= positions.len()) {
                return Err(format!(
                    "{label}: index {} at position {k} of {} is out of range for {} vertices",
                    idx[k],
                    named("accessor", acc.index(), acc.name()),
                    positions.len()
                ));
            }
            idx
        }
        None => (0..positions.len() as u32).collect(),
    };
    if mode == gl::mesh::Mode::Triangles && !seq.len().is_multiple_of(3) {
        warnings.push(format!(
            "{label}: {} indices is not a multiple of 3; the last {} dropped",
            seq.len(),
            seq.len() % 3
        ));
    }
    let indices = triangulate(mode, &seq).unwrap_or_default();
    let mut texcoords = Vec::new();
    for set in 0..2 {
        let Some(acc) = prim.get(&gl::Semantic::TexCoords(set)) else { break };
        let what = format!("TEXCOORD_{set}");
        let (v, n) = read_accessor(&acc, buffers, &what).map_err(|m| format!("{label}: {m}"))?;
        if n != 2 || v.len() != positions.len() * 2 {
            return Err(format!(
                "{label}: {} ({what}) must be VEC2 with one element per vertex, got {n} components × {}",
                named("accessor", acc.index(), acc.name()),
                v.len() / n.max(1)
            ));
        }
        let uv: Vec<[f32; 2]> = v.chunks_exact(2).map(|c| [c[0] as f32, c[1] as f32]).collect();
        if let Some(i) = uv.iter().position(|t| !t.iter().all(|c| c.is_finite())) {
            return Err(format!("{label}: {what} of vertex {i} is not finite"));
        }
        texcoords.push(uv);
    }
    let colors = match prim.get(&gl::Semantic::Colors(0)) {
        None => None,
        Some(acc) => {
            let (v, n) = read_accessor(&acc, buffers, "COLOR_0").map_err(|m| format!("{label}: {m}"))?;
            if !(n == 3 || n == 4) || v.len() != positions.len() * n {
                return Err(format!(
                    "{label}: {} (COLOR_0) must be VEC3 or VEC4 with one element per vertex",
                    named("accessor", acc.index(), acc.name())
                ));
            }
            let mut clamped = 0;
            let c: Vec<[f32; 4]> = v
                .chunks_exact(n)
                .map(|c| {
                    let mut rgba = [c[0], c[1], c[2], if n == 4 { c[3] } else { 1.0 }];
                    for x in &mut rgba {
                        // NaN too: `clamp` keeps it, so test the range instead.
                        if !(0.0..=1.0).contains(x) {
                            clamped += 1;
                            *x = if *x > 1.0 { 1.0 } else { 0.0 };
                        }
                    }
                    rgba.map(|x| x as f32)
                })
                .collect();
            if clamped > 0 {
                warnings.push(format!("{label}: {clamped} COLOR_0 components outside [0, 1] clamped"));
            }
            Some(c)
        }
    };
    // Tangents, joints and weights need no warning of their own: the normal
    // maps and skins they serve are reported where they are skipped.
    let mut skipped: Vec<String> = Vec::new();
    if prim.morph_targets().len() > 0 {
        skipped.push(format!("{} morph targets (the base shape is drawn)", prim.morph_targets().len()));
    }
    if !skipped.is_empty() {
        warnings.push(format!("{label}: skipped {} (until the next issue)", skipped.join(", ")));
    }
    Ok(Some(Mesh { name: label, positions: pos32, normals, indices, texcoords, colors }))
}

/// The documented mapping of glTF's metallic-roughness to Blinn-Phong:
/// K_d = base·(1 − metallic), K_s = mix(0.04, base, metallic),
/// n = 2/α² − 2 with α = roughness², clamped to [1, 10⁴]. K_a is left to K_d.
pub fn metallic_roughness_to_blinn_phong(base: DVec3, metallic: f64, roughness: f64) -> (DVec3, DVec3, f64) {
    let m = metallic.clamp(0.0, 1.0);
    let r = roughness.clamp(0.0, 1.0);
    let kd = base * (1.0 - m);
    let ks = DVec3::splat(0.04).lerp(base, m);
    let alpha = r * r;
    // α = 0 gives 2/0 = ∞, which the clamp turns into the sharpest highlight.
    let n = (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 1e4);
    (kd, ks, n)
}

fn extras_object(
    extras: &Option<Box<serde_json::value::RawValue>>,
    label: &str,
) -> R<Option<serde_json::Map<String, Value>>> {
    let Some(raw) = extras else { return Ok(None) };
    match serde_json::from_str::<Value>(raw.get()) {
        Ok(Value::Object(map)) => Ok(Some(map)),
        Ok(_) => Ok(None),
        Err(e) => Err(format!("{label}: extras are not JSON: {e}")),
    }
}

/// An RGB from `[r, g, b]` or one number (grey).
fn extras_rgb(v: &Value, label: &str, key: &str) -> R<DVec3> {
    let bad = || format!("{label}: extras.{key} must be a number or an [r, g, b] array of numbers, got {v}");
    match v {
        Value::Number(x) => Ok(DVec3::splat(x.as_f64().ok_or_else(bad)?)),
        Value::Array(a) if a.len() == 3 => {
            let c: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            if c.len() == 3 {
                Ok(DVec3::new(c[0], c[1], c[2]))
            } else {
                Err(bad())
            }
        }
        _ => Err(bad()),
    }
}

/// Decodes each image a used texture names, once; remembers failures.
struct ImageLoader<'a> {
    buffers: &'a [Vec<u8>],
    base: Option<&'a Path>,
    max_size: u32,
    images: Vec<Image>,
    /// glTF image index → index in `images`, or why it cannot be used.
    done: std::collections::HashMap<usize, std::result::Result<usize, String>>,
}

impl ImageLoader<'_> {
    fn image(&mut self, img: &gl::image::Image) -> std::result::Result<usize, String> {
        if let Some(r) = self.done.get(&img.index()) {
            return r.clone();
        }
        let r = self.decode(img);
        self.done.insert(img.index(), r.clone());
        r
    }

    fn decode(&mut self, img: &gl::image::Image) -> std::result::Result<usize, String> {
        let label = named("image", img.index(), img.name());
        let bytes: std::borrow::Cow<[u8]> = match img.source() {
            gl::image::Source::View { view, .. } => {
                view_bytes(&view, self.buffers).map_err(|m| format!("{label}: {m}"))?.into()
            }
            gl::image::Source::Uri { uri, .. } => read_uri(uri, self.base).map_err(|m| format!("{label}: {m}"))?.into(),
        };
        let format = image::guess_format(&bytes).map_err(|e| format!("{label}: not a PNG or JPEG image ({e})"))?;
        if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
            return Err(format!("{label}: {format:?} images are not read (only PNG and JPEG)"));
        }
        let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes[..]), format);
        // Refuse a huge image before allocating it.
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(self.max_size);
        limits.max_image_height = Some(self.max_size);
        reader.limits(limits);
        let decoded = reader.decode().map_err(|e| match e {
            image::ImageError::Limits(_) => {
                format!("{label}: larger than the device's largest texture ({0}×{0})", self.max_size)
            }
            e => format!("{label}: cannot decode it as {format:?}: {e}"),
        })?;
        let rgba = decoded.to_rgba8();
        let (w, h) = rgba.dimensions();
        self.images.push(Image::new(img.name().unwrap_or(""), w, h, rgba.into_raw()));
        Ok(self.images.len() - 1)
    }

    /// A material's texture, or `None` with a warning when it cannot be used.
    fn texture(
        &mut self,
        texture: gl::Texture,
        tex_coord: u32,
        transform: Option<gl::texture::TextureTransform>,
        what: &str,
        label: &str,
        warnings: &mut Vec<String>,
    ) -> Option<TextureRef> {
        let image = match self.image(&texture.source()) {
            Ok(i) => i,
            Err(why) => {
                warnings.push(format!("{label}: {what} skipped: {why}; its factor is used"));
                return None;
            }
        };
        let s = texture.sampler();
        let wrap = |w: gl::texture::WrappingMode| match w {
            gl::texture::WrappingMode::Repeat => Wrap::Repeat,
            gl::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            gl::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        };
        use gl::texture::{MagFilter as Mag, MinFilter as Min};
        let (min, mipmap) = match s.min_filter() {
            None | Some(Min::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
            Some(Min::Nearest) => (Filter::Nearest, None),
            Some(Min::Linear) => (Filter::Linear, None),
            Some(Min::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
            Some(Min::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
            Some(Min::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        };
        let sampler = Sampler {
            wrap_u: wrap(s.wrap_s()),
            wrap_v: wrap(s.wrap_t()),
            mag: if s.mag_filter() == Some(Mag::Nearest) { Filter::Nearest } else { Filter::Linear },
            min,
            mipmap,
        };
        let mut t = TextureRef { image, sampler, texcoord: tex_coord, transform: UvTransform::default() };
        if let Some(x) = transform {
            t.transform = UvTransform {
                offset: glam::DVec2::from_array(x.offset().map(|c| c as f64)),
                rotation: x.rotation() as f64,
                scale: glam::DVec2::from_array(x.scale().map(|c| c as f64)),
            };
            if let Some(set) = x.tex_coord() {
                t.texcoord = set;
            }
        }
        if t.texcoord > 1 {
            warnings.push(format!(
                "{label}: {what} skipped: it samples TEXCOORD_{} (only sets 0 and 1 are read); its factor is used",
                t.texcoord
            ));
            return None;
        }
        Some(t)
    }
}

fn map_material(m: &gl::Material, index: usize, warnings: &mut Vec<String>, images: &mut ImageLoader) -> R<Material> {
    let label = named("material", index, m.name());
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor().map(|c| c as f64);
    let base = DVec3::new(r, g, b).max(DVec3::ZERO);
    let metallic = (pbr.metallic_factor() as f64).clamp(0.0, 1.0);
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(base, metallic, pbr.roughness_factor() as f64);
    let mut mat = Material::new(m.name().unwrap_or(""), kd, ks, n);
    // A metal's highlight takes the base colour: the texture tints that part of K_s.
    mat.specular_tint = (base * metallic).min(ks);
    mat.alpha = a.clamp(0.0, 1.0);
    mat.base_color_texture = pbr.base_color_texture().and_then(|info| {
        images.texture(
            info.texture(),
            info.tex_coord(),
            info.texture_transform(),
            "base colour texture",
            &label,
            warnings,
        )
    });
    let strength = m.emissive_strength().unwrap_or(1.0) as f64;
    mat.emissive = DVec3::from_array(m.emissive_factor().map(|c| c as f64)).max(DVec3::ZERO) * strength;
    if mat.emits() {
        mat.emissive_texture = m.emissive_texture().and_then(|info| {
            images.texture(
                info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                "emissive texture",
                &label,
                warnings,
            )
        });
    }
    if let Some(x) = extras_object(m.extras(), &label)? {
        for (key, v) in &x {
            match key.as_str() {
                "ka" => mat.ambient = Some(extras_rgb(v, &label, key)?),
                "kd" => mat.diffuse = extras_rgb(v, &label, key)?,
                "ks" => {
                    mat.specular = extras_rgb(v, &label, key)?;
                    // The author's K_s is what the highlight is, texture or not.
                    mat.specular_tint = DVec3::ZERO;
                }
                "shininess" => {
                    mat.shininess = v.as_f64().ok_or_else(|| format!("{label}: extras.shininess must be a number"))?
                }
                _ => {}
            }
        }
    }
    let mut skipped = Vec::new();
    if pbr.metallic_roughness_texture().is_some() {
        skipped.push("metallic-roughness texture");
    }
    if m.normal_texture().is_some() {
        skipped.push("normal texture");
    }
    if m.occlusion_texture().is_some() {
        skipped.push("occlusion texture");
    }
    if !skipped.is_empty() {
        warnings.push(format!("{label}: skipped {}", skipped.join(", ")));
    }
    match m.alpha_mode() {
        gl::material::AlphaMode::Opaque => {}
        gl::material::AlphaMode::Mask => {
            mat.alpha_mode = AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) as f64 }
        }
        gl::material::AlphaMode::Blend => {
            mat.alpha_mode = AlphaMode::Blend;
            warnings.push(format!("{label}: alphaMode BLEND drawn opaque (the pipeline is deferred)"));
        }
    }
    Ok(mat)
}

/// glTF's default material (white, metallic 1, roughness 1), for primitives without one.
fn default_material() -> Material {
    let (kd, ks, n) = metallic_roughness_to_blinn_phong(DVec3::ONE, 1.0, 1.0);
    Material::new("glTF default material", kd, ks, n)
}

fn local_transform(node: &gl::Node) -> DMat4 {
    match node.transform() {
        gl::scene::Transform::Matrix { matrix } => DMat4::from_cols_array_2d(&matrix.map(|c| c.map(|x| x as f64))),
        gl::scene::Transform::Decomposed { translation, rotation, scale } => {
            let q = DQuat::from_array(rotation.map(|x| x as f64));
            // A zero quaternion cannot be normalized: it stays non-finite and is refused by the caller.
            let q = if q.length_squared() > 0.0 { q.normalize() } else { DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0) };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(|x| x as f64)),
                q,
                DVec3::from_array(translation.map(|x| x as f64)),
            )
        }
    }
}

/// Nodes of the scene in depth-first order with their world transforms.
fn traverse<'a>(doc: &'a gl::Document, roots: Vec<gl::Node<'a>>) -> R<Vec<(gl::Node<'a>, DMat4)>> {
    let mut seen = vec![false; doc.nodes().len()];
    let mut out = Vec::new();
    let mut stack: Vec<(gl::Node, DMat4)> = roots.into_iter().rev().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let label = named("node", node.index(), node.name());
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(format!("{label} is reached twice: the node hierarchy is not a tree"));
        }
        let world = parent * local_transform(&node);
        if !world.is_finite() {
            return Err(format!("{label}: its transform is not finite"));
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
        out.push((node, world));
    }
    Ok(out)
}

fn map_light(
    light: &gl::khr_lights_punctual::Light,
    node_label: &str,
    world: DMat4,
    warnings: &mut Vec<String>,
) -> R<Light> {
    use gl::khr_lights_punctual::Kind;
    let label = format!("{} (on {node_label})", named("light", light.index(), light.name()));
    let color = DVec3::from_array(light.color().map(|c| c as f64));
    let intensity = light.intensity() as f64;
    let value = color * intensity * PHOTOMETRIC_SCALE;
    let position = world.transform_point3(DVec3::ZERO);
    let direction = world.transform_vector3(DVec3::NEG_Z);
    if !(direction.length_squared() > 0.0) {
        return Err(format!("{label}: its node's transform has no −Z direction (scale 0?)"));
    }
    let attenuation = Attenuation::new(1.0, 0.0, 1.0);
    let range = light.range().map(|r| r as f64);
    let name = light.name().unwrap_or(node_label);
    let mut l = match light.kind() {
        Kind::Directional => {
            if range.is_some() {
                warnings.push(format!("{label}: range ignored on a directional light"));
            }
            Light::directional(name, direction, DVec3::ZERO, value, value)
        }
        Kind::Point => Light::point(name, position, value, attenuation).with_range(range),
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            Light::spot(name, position, direction, value, attenuation, inner_cone_angle as f64, outer_cone_angle as f64)
                .with_range(range)
        }
    };
    if let Some(x) = extras_object(light.extras(), &label)? {
        for (key, v) in &x {
            match key.as_str() {
                "ambient" => l.ambient = extras_rgb(v, &label, key)?,
                "diffuse" => l.diffuse = extras_rgb(v, &label, key)?,
                "specular" => l.specular = extras_rgb(v, &label, key)?,
                "attenuation" => {
                    let c: Vec<f64> =
                        v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default();
                    if c.len() != 3 || v.as_array().is_some_and(|a| a.len() != 3) {
                        return Err(format!("{label}: extras.attenuation must be [c0, c1, c2], got {v}"));
                    }
                    match &mut l.kind {
                        LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                            *attenuation = Attenuation::new(c[0], c[1], c[2])
                        }
                        LightKind::Directional { .. } => {
                            warnings.push(format!("{label}: extras.attenuation ignored on a directional light"))
                        }
                    }
                }
                _ => {}
            }
        }
    }
    Ok(l)
}

fn map_camera(cam: &gl::Camera, node_label: &str, world: DMat4) -> R<(Camera, String)> {
    let label = format!("{} (on {node_label})", named("camera", cam.index(), cam.name()));
    let eye = world.transform_point3(DVec3::ZERO);
    let forward = world.transform_vector3(DVec3::NEG_Z);
    let up = world.transform_vector3(DVec3::Y);
    if !(forward.length_squared() > 0.0 && up.length_squared() > 0.0) {
        return Err(format!("{label}: its node's transform is singular"));
    }
    let (projection, note) = match cam.projection() {
        gl::camera::Projection::Perspective(p) => {
            let far = p.zfar().map_or(f64::INFINITY, |f| f as f64);
            let aspect = p.aspect_ratio().map_or("none".to_string(), |a| format!("{a}"));
            (
                Projection::Perspective { fovy: p.yfov() as f64, near: p.znear() as f64, far },
                format!(
                    "perspective, yfov {:.1}°, near {}, far {}, the file's aspect ratio {aspect} (the target's is used)",
                    (p.yfov() as f64).to_degrees(),
                    p.znear(),
                    p.zfar().map_or("∞ (no zfar)".to_string(), |f| f.to_string())
                ),
            )
        }
        gl::camera::Projection::Orthographic(o) => (
            Projection::Orthographic { height: 2.0 * o.ymag() as f64, near: o.znear() as f64, far: o.zfar() as f64 },
            format!(
                "orthographic, xmag {} ymag {}, the file's aspect ratio {} (the target's is used)",
                o.xmag(),
                o.ymag(),
                o.xmag() / o.ymag()
            ),
        ),
    };
    let camera = Camera { eye, target: eye + forward.normalize(), up: up.normalize(), projection };
    camera.validate().map_err(|e| format!("{label}: {e}"))?;
    Ok((camera, format!("{label}: {note}")))
}

/// Eigenvectors (columns) and eigenvalues of a symmetric 3×3 matrix, by Jacobi rotations.
fn symmetric_eigen(mut a: DMat3) -> (DMat3, DVec3) {
    let mut v = DMat3::IDENTITY;
    for _ in 0..32 {
        let off = a.x_axis.y.powi(2) + a.x_axis.z.powi(2) + a.y_axis.z.powi(2);
        if off < 1e-30 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a.col(q)[p];
            if apq.abs() < 1e-300 {
                continue;
            }
            let theta = (a.col(q)[q] - a.col(p)[p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut j = DMat3::IDENTITY;
            let set = |m: &mut DMat3, r: usize, col: usize, x: f64| {
                let mut cc = m.col(col);
                cc[r] = x;
                *m.col_mut(col) = cc;
            };
            set(&mut j, p, p, c);
            set(&mut j, q, q, c);
            set(&mut j, p, q, s);
            set(&mut j, q, p, -s);
            a = j.transpose() * a * j;
            v *= j;
        }
    }
    (v, DVec3::new(a.x_axis.x, a.y_axis.y, a.z_axis.z))
}

/// A camera that sees all of `points` (world space) from above at an angle.
/// A flat scene is viewed within 31° of its normal, never edge-on.
pub fn frame_points(points: &[DVec3], aspect: f64) -> Camera {
    let fovy = 45f64.to_radians();
    let (lo, hi) = points
        .iter()
        .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let centre = (lo + hi) * 0.5;
    let radius = points.iter().map(|p| p.distance(centre)).fold(0.0, f64::max);
    let radius = if radius > 0.0 { radius } else { 1.0 };
    let default_dir = DVec3::new(0.45, 0.75, 1.0).normalize();
    let mut cov = DMat3::ZERO;
    for p in points {
        let d = (*p - centre) / radius;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let (vecs, vals) = symmetric_eigen(cov);
    let (imin, imax) = {
        let v = vals.to_array();
        let imin = (0..3).min_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        let imax = (0..3).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        (imin, imax)
    };
    let flat = vals[imin].max(0.0) <= 0.04 * vals[imax].max(0.0);
    let dir = if flat {
        let mut n = vecs.col(imin).normalize_or(DVec3::Y);
        if n.dot(default_dir) < 0.0 {
            n = -n;
        }
        let tangent = (default_dir - n * n.dot(default_dir)).normalize_or_zero();
        (n + 0.6 * tangent).normalize()
    } else {
        default_dir
    };
    let fovx = 2.0 * ((fovy * 0.5).tan() * aspect.max(1e-3)).atan();
    let dist = radius / (fovy.min(fovx) * 0.5).sin() * 1.05;
    let eye = centre + dir * dist;
    let up = if dir.y.abs() > 0.99 { DVec3::NEG_Z } else { DVec3::Y };
    Camera {
        eye,
        target: centre,
        up,
        projection: Projection::Perspective { fovy, near: (dist - radius) * 0.5, far: dist + 2.0 * radius },
    }
}

fn load_bytes(bytes: &[u8], base: Option<&Path>, options: &LoadOptions) -> R<Loaded> {
    let (doc, blob) = parse(bytes)?;
    let buffers = load_buffers(&doc, blob, base)?;
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    let mut contents = Contents::default();

    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} is used but not supported: ignored"));
        }
    }

    // Materials: the file's, then glTF's default one if a primitive needs it.
    let mut images = ImageLoader {
        buffers: &buffers,
        base,
        max_size: options.max_texture_size,
        images: Vec::new(),
        done: Default::default(),
    };
    let mut materials = Vec::new();
    for (i, m) in doc.materials().enumerate() {
        let mat = map_material(&m, i, &mut warnings, &mut images)?;
        contents.materials.push(format!(
            "{}: K_d {:.3?}, K_s {:.3?}, n {:.1}",
            named("material", i, m.name()),
            mat.diffuse.to_array(),
            mat.specular.to_array(),
            mat.shininess
        ));
        materials.push(mat);
    }
    let mut default_material_index = None;

    // Meshes: one per triangle primitive.
    let mut prim_meshes: Vec<Vec<Option<(usize, usize)>>> = Vec::new();
    let mut meshes = Vec::new();
    for mesh in doc.meshes() {
        let mut per_prim = Vec::new();
        let mut line = Vec::new();
        for prim in mesh.primitives() {
            line.push(format!("{:?}", prim.mode()));
            let Some(m) = load_primitive(&mesh, &prim, &buffers, &mut warnings)? else {
                per_prim.push(None);
                continue;
            };
            let mut material = match prim.material().index() {
                Some(i) => i,
                None => *default_material_index.get_or_insert_with(|| {
                    materials.push(default_material());
                    materials.len() - 1
                }),
            };
            // A texture whose coordinates the primitive lacks: a copy of the material without it.
            let lacks = |t: &Option<TextureRef>| t.is_some_and(|t| t.texcoord as usize >= m.texcoords.len());
            let mat = &materials[material];
            if lacks(&mat.base_color_texture) || lacks(&mat.emissive_texture) {
                let mut copy = mat.clone();
                let plabel = format!("{} primitive {}", named("mesh", mesh.index(), mesh.name()), prim.index());
                for (what, t) in [
                    ("base colour texture", &mut copy.base_color_texture),
                    ("emissive texture", &mut copy.emissive_texture),
                ] {
                    if lacks(t) {
                        warnings.push(format!(
                            "{plabel}: has no TEXCOORD_{} for {}'s {what}: drawn with its factor",
                            t.map_or(0, |t| t.texcoord),
                            named("material", material, Some(&mat.name))
                        ));
                        *t = None;
                    }
                }
                materials.push(copy);
                material = materials.len() - 1;
            }
            meshes.push(m);
            per_prim.push(Some((meshes.len() - 1, material)));
        }
        contents.meshes.push(format!("{}: primitives {}", named("mesh", mesh.index(), mesh.name()), line.join(", ")));
        prim_meshes.push(per_prim);
    }
    if default_material_index.is_some() {
        notes.push("primitives without a material get glTF's default (white, metallic 1, roughness 1)".into());
    }
    for t in doc.textures() {
        let img = t.source().index();
        let state = match images.done.get(&img) {
            Some(Ok(i)) => format!("{}×{}", images.images[*i].width, images.images[*i].height),
            Some(Err(_)) => "unusable, see the warnings".into(),
            None => "not used by a base colour or emissive texture".into(),
        };
        contents.textures.push(format!("{} (image {img}: {state})", named("texture", t.index(), t.name())));
    }
    let images = images.images;

    // The scene graph.
    let scene_count = doc.scenes().len();
    let roots: Vec<gl::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => {
            if scene_count > 1 {
                notes.push(format!(
                    "{} scenes in the file; drawing {}",
                    scene_count,
                    named("scene", s.index(), s.name())
                ));
            }
            s.nodes().collect()
        }
        None => {
            let mut is_child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            if doc.nodes().len() > 0 {
                warnings.push("the file has no scene: drawing every root node".into());
            }
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    let placed = traverse(&doc, roots)?;
    contents.other.push(format!("{} scenes, {} nodes ({} placed)", scene_count, doc.nodes().len(), placed.len()));

    let mut instances = Vec::new();
    let mut lights = Vec::new();
    let mut cameras: Vec<(usize, String, DMat4)> = Vec::new();
    let mut points = Vec::new();
    for (node, world) in &placed {
        let label = named("node", node.index(), node.name());
        if let Some(skin) = node.skin() {
            warnings.push(format!(
                "{label}: {} drawn in the rest pose (its mesh as stored, placed by the node)",
                named("skin", skin.index(), skin.name())
            ));
        }
        if let Some(mesh) = node.mesh() {
            let det = world.determinant();
            if !(det.abs() > 0.0 && det.is_finite()) {
                warnings.push(format!("{label}: its transform is singular (determinant {det}): its mesh is skipped"));
            } else {
                for (mi, material) in prim_meshes[mesh.index()].iter().flatten() {
                    instances.push(Instance { mesh: *mi, material: *material, transform: *world });
                    points.extend(
                        meshes[*mi]
                            .positions
                            .iter()
                            .map(|p| world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))),
                    );
                }
            }
        }
        if let Some(light) = node.light() {
            lights.push(map_light(&light, &label, *world, &mut warnings)?);
        }
        if let Some(cam) = node.camera() {
            cameras.push((cam.index(), label.clone(), *world));
        }
    }
    if doc.animations().len() > 0 {
        warnings.push(format!(
            "{} animations skipped: the rest pose (node transforms as stored) is drawn",
            doc.animations().len()
        ));
    }
    contents.other.push(format!("{} skins, {} animations", doc.skins().len(), doc.animations().len()));
    if doc.extensions_used().count() > 0 {
        contents.other.push(format!("extensions used: {}", doc.extensions_used().collect::<Vec<_>>().join(", ")));
    }
    if let Some(ls) = doc.lights() {
        for l in ls {
            contents.lights.push(format!(
                "{}: {}, colour {:?}, intensity {}{}",
                named("light", l.index(), l.name()),
                match l.kind() {
                    gl::khr_lights_punctual::Kind::Directional => "directional".to_string(),
                    gl::khr_lights_punctual::Kind::Point => "point".to_string(),
                    gl::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                        format!("spot (cone {inner_cone_angle}..{outer_cone_angle} rad)")
                    }
                },
                l.color(),
                l.intensity(),
                l.range().map_or(String::new(), |r| format!(", range {r}"))
            ));
        }
    }
    for c in doc.cameras() {
        let placed_by: Vec<&str> =
            cameras.iter().filter(|(i, _, _)| *i == c.index()).map(|(_, l, _)| l.as_str()).collect();
        let kind = match c.projection() {
            gl::camera::Projection::Perspective(_) => "perspective",
            gl::camera::Projection::Orthographic(_) => "orthographic",
        };
        let on = if placed_by.is_empty() {
            "not placed by any node".to_string()
        } else {
            format!("on {}", placed_by.join(", "))
        };
        contents.cameras.push(format!("{}: {kind}, {on}", named("camera", c.index(), c.name())));
    }

    let bounds = points.iter().fold(None, |acc: Option<(DVec3, DVec3)>, p| match acc {
        None => Some((*p, *p)),
        Some((lo, hi)) => Some((lo.min(*p), hi.max(*p))),
    });

    // The camera.
    let camera = match options.camera {
        Some(want) => {
            if want >= doc.cameras().len() {
                return Err(format!("camera {want} was asked for; the file has {} cameras", doc.cameras().len()));
            }
            let Some((_, label, world)) = cameras.iter().find(|(i, _, _)| *i == want) else {
                return Err(format!("camera {want} is not placed by any node of the scene"));
            };
            let (cam, note) = map_camera(&doc.cameras().nth(want).ok_or("camera index")?, label, *world)?;
            notes.push(note);
            cam
        }
        None => match cameras.first() {
            Some((i, label, world)) => {
                let (cam, note) = map_camera(&doc.cameras().nth(*i).ok_or("camera index")?, label, *world)?;
                notes.push(note);
                cam
            }
            None if points.is_empty() => {
                notes.push("no geometry: only the background is drawn".into());
                frame_points(&[DVec3::ZERO], options.aspect)
            }
            None => {
                notes.push("no camera in the file: framed automatically from above at an angle".into());
                frame_points(&points, options.aspect)
            }
        },
    };
    if points.is_empty() && !notes.iter().any(|n| n.starts_with("no geometry")) {
        notes.push("no geometry: only the background is drawn".into());
    }

    if lights.is_empty() {
        let forward = (camera.target - camera.eye).normalize();
        lights.push(Light::directional("headlight", forward, DVec3::ZERO, DVec3::splat(0.9), DVec3::splat(0.5)));
        notes.push("no lights in the file: added a directional headlight along the camera's view".into());
    }

    let scene = Scene {
        meshes,
        materials,
        instances,
        lights,
        images,
        ambient: DVec3::splat(DEFAULT_AMBIENT),
        background: DVec3::new(0.02, 0.02, 0.03),
        camera,
    };
    scene.validate().map_err(|e| format!("the loaded scene is invalid: {e}"))?;
    Ok(Loaded { scene, warnings, notes, bounds, contents })
}

/// Adds `n` point and spot lights (one in four a spot) at seeded random places
/// in `bounds`, grown upwards so that a flat scene gets lights above it. Each
/// has range R = a third of the bounds' diagonal and f(R/2) = 1/4 (as the stress scene).
pub fn scatter_lights(scene: &mut Scene, bounds: (DVec3, DVec3), n: usize, seed: u64) {
    let mut rng = Rng::new(seed);
    let (lo, hi) = bounds;
    let diag = (hi - lo).length().max(1e-3);
    let hi = hi + DVec3::Y * 0.25 * diag;
    let radius = diag / 3.0;
    let att = Attenuation::new(1.0, 0.0, 12.0 / (radius * radius));
    for i in 0..n {
        let pos = DVec3::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), rng.range(lo.z, hi.z));
        let color = hue(rng.f64()) * rng.range(0.6, 1.2);
        let mut l = if rng.f64() < 0.25 {
            let dir = DVec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5));
            let inner = rng.range(15.0, 35.0).to_radians();
            let outer = inner + rng.range(3.0, 15.0).to_radians();
            Light::spot(&format!("added spot {i}"), pos, dir, color * 2.0, att, inner, outer)
        } else {
            Light::point(&format!("added point {i}"), pos, color, att)
        };
        l.ambient = color * 0.01;
        scene.lights.push(l.with_range(Some(radius)));
    }
}
