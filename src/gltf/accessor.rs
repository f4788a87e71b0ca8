//! Accessors: typed vertex and index data read from buffer views, every byte range
//! checked, with normalized integers, strides and sparse substitution.

use ::gltf as gl;

use super::buffers::view_bytes;
use super::label::{named, R};

/// Largest element count read from an accessor that has no buffer view (its
/// zeros would otherwise be allocated from a number in the JSON alone).
const MAX_VIRTUAL_ELEMENTS: usize = 1 << 22;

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

/// One component of type `dt` at the start of `b`, as f64 (normalized to [0, 1] or [−1, 1] on request).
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
pub(super) fn read_accessor(acc: &gl::Accessor, buffers: &[Vec<u8>], what: &str) -> R<(Vec<f64>, usize)> {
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

pub(super) fn read_vec3s(acc: &gl::Accessor, buffers: &[Vec<u8>], what: &str) -> R<Vec<[f64; 3]>> {
    let (v, n) = read_accessor(acc, buffers, what)?;
    if n != 3 {
        return Err(format!("{}: {what} must be VEC3, got {n} components", named("accessor", acc.index(), acc.name())));
    }
    Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

pub(super) fn read_indices(acc: &gl::Accessor, buffers: &[Vec<u8>]) -> R<Vec<u32>> {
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
