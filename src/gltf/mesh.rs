//! Meshes: each triangle primitive becomes one [`Mesh`] (strips and fans as lists;
//! points and lines skipped), with the material it is drawn with.

use ::gltf as gl;

use super::accessor::{read_accessor, read_indices, read_vec3s};
use super::label::{named, R};
use super::material::default_material;
use crate::scene::*;

/// The file's meshes as the scene's.
pub(super) struct Meshes {
    pub meshes: Vec<Mesh>,
    /// glTF mesh → primitive → (index in `meshes`, material), `None` for a skipped primitive.
    pub primitives: Vec<Vec<Option<(usize, usize)>>>,
    /// A primitive without a material got glTF's default one (appended to the materials).
    pub default_material: bool,
}

/// Every primitive of every mesh. `materials` gains glTF's default material when a
/// primitive has none, and a copy without a texture whose coordinates a primitive lacks.
pub(super) fn load_meshes(
    doc: &gl::Document,
    buffers: &[Vec<u8>],
    materials: &mut Vec<Material>,
    warnings: &mut Vec<String>,
    lines: &mut Vec<String>,
) -> R<Meshes> {
    let mut default_material_index = None;
    let mut prim_meshes: Vec<Vec<Option<(usize, usize)>>> = Vec::new();
    let mut meshes = Vec::new();
    for mesh in doc.meshes() {
        let mut per_prim = Vec::new();
        let mut line = Vec::new();
        for prim in mesh.primitives() {
            line.push(format!("{:?}", prim.mode()));
            let Some(m) = load_primitive(&mesh, &prim, buffers, warnings)? else {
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
        lines.push(format!("{}: primitives {}", named("mesh", mesh.index(), mesh.name()), line.join(", ")));
        prim_meshes.push(per_prim);
    }
    Ok(Meshes { meshes, primitives: prim_meshes, default_material: default_material_index.is_some() })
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
