//! The scene graph: the default scene's nodes with their world transforms (matrix
//! or TRS, composed in f64), and what each places: instances, lights, cameras.

use ::gltf as gl;
use glam::{DMat4, DQuat, DVec3};

use super::label::{named, R};
use super::light::map_light;
use super::mesh::Meshes;
use crate::scene::*;

/// What the placed nodes put into the scene.
pub(super) struct Placed {
    pub instances: Vec<Instance>,
    pub lights: Vec<Light>,
    /// glTF camera index, the label of the node that places it, its world transform.
    pub cameras: Vec<(usize, String, DMat4)>,
    /// The drawn vertices in world space (bounds and automatic framing).
    pub points: Vec<DVec3>,
    /// How many nodes the scene reaches.
    pub nodes: usize,
}

/// The nodes the file's default scene (or first scene, or else every root node) reaches,
/// placed: one instance per node × primitive, its light, its camera.
pub(super) fn place(
    doc: &gl::Document,
    meshes: &Meshes,
    warnings: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> R<Placed> {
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
    let placed = traverse(doc, roots)?;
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
                for (mi, material) in meshes.primitives[mesh.index()].iter().flatten() {
                    instances.push(Instance { mesh: *mi, material: *material, transform: *world });
                    points.extend(
                        meshes.meshes[*mi]
                            .positions
                            .iter()
                            .map(|p| world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))),
                    );
                }
            }
        }
        if let Some(light) = node.light() {
            lights.push(map_light(&light, &label, *world, warnings)?);
        }
        if let Some(cam) = node.camera() {
            cameras.push((cam.index(), label.clone(), *world));
        }
    }
    Ok(Placed { instances, lights, cameras, points, nodes: placed.len() })
}

/// A node's own transform; a zero rotation quaternion makes it non-finite (refused by [`traverse`]).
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
