//! Reading the file: the JSON or GLB container into a checked document, and the
//! buffers it names (GLB chunk, `data:` URIs, relative paths).

use std::path::Path;

use ::gltf as gl;

use super::label::{named, R};

/// The extensions a file may require and still be loaded.
pub const SUPPORTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_emissive_strength"];

/// The checked document and the GLB binary chunk; a required extension we lack is refused first, by name.
pub(super) fn parse(bytes: &[u8]) -> R<(gl::Document, Option<Vec<u8>>)> {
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
    // gltf 1.4.1's `Image::source` unwraps the uri of an image without a bufferView and the
    // mimeType of one with a bufferView; its validation lets both through (found by fuzz/,
    // docs/robustness.md).
    for (i, img) in json.images.iter().enumerate() {
        match (&img.buffer_view, &img.uri, &img.mime_type) {
            (None, None, _) => {
                return Err(format!("invalid glTF: images[{i}]: neither `uri` nor `bufferView`"));
            }
            (Some(_), _, None) => {
                return Err(format!("invalid glTF: images[{i}]: a `bufferView` image needs a `mimeType`"));
            }
            _ => {}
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

/// Our own decoder: gltf's importer unwraps a failed percent-decoding.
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

/// The bytes a buffer or image URI names: a base64 `data:` URI or a path relative to `base`.
pub(super) fn read_uri(uri: &str, base: Option<&Path>) -> R<Vec<u8>> {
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

/// Every buffer of the file, each at least as long as its declared `byteLength`.
pub(super) fn load_buffers(doc: &gl::Document, mut blob: Option<Vec<u8>>, base: Option<&Path>) -> R<Vec<Vec<u8>>> {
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
pub(super) fn view_bytes<'b>(view: &gl::buffer::View, buffers: &'b [Vec<u8>]) -> R<&'b [u8]> {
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
