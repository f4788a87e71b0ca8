//! Cameras: the file's own (placed by a node), or automatic framing of the drawn
//! geometry from above at an angle, its plane found by the covariance's eigenvectors.

use ::gltf as gl;
use glam::{DMat3, DMat4, DVec3};

use super::label::{named, R};
use crate::scene::*;

/// The camera asked for (`want`), else the first one a node places, else framing of `points`.
pub(super) fn choose(
    doc: &gl::Document,
    want: Option<usize>,
    cameras: &[(usize, String, DMat4)],
    points: &[DVec3],
    aspect: f64,
    notes: &mut Vec<String>,
) -> R<Camera> {
    Ok(match want {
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
                frame_points(&[DVec3::ZERO], aspect)
            }
            None => {
                notes.push("no camera in the file: framed automatically from above at an angle".into());
                frame_points(points, aspect)
            }
        },
    })
}

/// One line per camera the file defines and the nodes that place it, for [`super::Contents`].
pub(super) fn camera_lines(doc: &gl::Document, cameras: &[(usize, String, DMat4)]) -> Vec<String> {
    doc.cameras()
        .map(|c| {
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
            format!("{}: {kind}, {on}", named("camera", c.index(), c.name()))
        })
        .collect()
}

/// A camera placed by a node, and a note of what the file asked for.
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
    let camera = Camera { eye, target: eye + forward.normalize(), up: up.normalize(), projection, view: None };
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
        view: None,
    }
}
