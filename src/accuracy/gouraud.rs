//! The f64 reference of Gouraud shading: the same vertices the GPU lit, lit
//! in f64, and interpolated with each pixel's own barycentrics.
//!
//! The Gouraud pass leaves, per pixel, the interpolated view-space position P
//! and the instance index (shaders/gouraud.wgsl). The rasterizer interpolates
//! P and the colour with the same perspective-correct barycentrics, and P is
//! linear in them, so solving P = Σ bᵢ·Vᵢ in the triangle's plane recovers
//! them. Which triangle: the nearest of the instance's mesh that the pixel
//! centre's ray meets (candidates from each triangle's screen box). Where P
//! fits it badly — nearly edge-on triangles, whose steep gradients llvmpipe's
//! plane equations (evaluated from the framebuffer's origin in f32) round
//! coarsely — the ray's barycentrics stand in, and the bound takes the gap
//! between the two (stress scene, 64 lights, 48-segment spheres: P lay up to
//! 4·10⁻³ of a triangle's size off every triangle's plane at 3 pixels of
//! 160×90, which the old P-only fit matched to the wrong triangle). On an edge
//! between faces of different normals (the lab's cubes at 1280×720) P fits
//! both faces and the fill rule chose one: the bound takes the other's colour
//! as well. Vertices are transformed
//! in f32 with the f32 matrices the GPU got, then lit in f64 on both sides,
//! and a back face (seen from the eye, swapped for mirrored instances) takes
//! the flipped normal's colour, as the shader does.

use glam::{DMat3, DVec3, Mat3, Mat4, Vec3, Vec4};

use crate::images::GBufferImage;
use crate::reference::{shade_with, view_vector, Model, ReferenceImage, Shaded, SurfaceMaterial, U32};
use crate::scene::Scene;
use crate::settings::Viewer;
use crate::view_lights::ViewLights;

/// The rasterizer's attribute interpolation, relative to the largest vertex
/// colour. Vulkan leaves interpolation precision to the implementation;
/// llvmpipe evaluates each attribute's plane equation from the framebuffer's
/// origin (a0 + x·da/dx + y·da/dy, then the perspective divide) and was
/// measured 3.1e-5 relative off the exactly interpolated colour on the lab
/// (2026-12-14, Vulkan), so this allows 2⁻¹⁴ = 6.1e-5.
pub const INTERPOLATION_TOL: f64 = 1.0 / 16384.0;

/// How far (pixels) llvmpipe's interpolation of one attribute may be from
/// another's in the same triangle, as a shift of the pixel: on the stress
/// scene (64 lights, 24² floor, 160×90, 2026-12-14) the colour's barycentrics
/// were 0.03 from P's in a 3-pixel floor triangle, i.e. about 0.09 px.
const ATTRIBUTE_PX: f64 = 1.0 / 8.0;

/// How well P must fit a triangle (distance from its plane plus how far
/// outside, relative to its size) to pin it: right fits measured ≤ 2·10⁻⁶,
/// P off every plane by 4.6·10⁻⁴ and more at sliver triangles (stress scene,
/// 2026-12-14).
const FIT_TOL: f64 = 1e-4;

/// How far (pixels) the rasterizer may move a vertex: llvmpipe snaps them to
/// 1/256 pixel; twice that for the edge functions' own rounding.
const SNAP_PX: f64 = 2.0 / 256.0;

#[derive(Clone, Copy)]
struct Lit {
    front: Shaded,
    back: Shaded,
}

struct InstanceCache {
    positions: Vec<Option<DVec3>>,
    lit: Vec<Option<Lit>>,
    last_triangle: usize,
    /// Candidate triangles per pixel (CSR over the pixels, from each
    /// triangle's screen bounding box), built on the instance's first pixel.
    buckets: Option<(Vec<u32>, Vec<u32>)>,
    /// Triangles with a vertex at or behind the eye plane: tested everywhere.
    unbounded: Vec<u32>,
}

/// The reference image of a Gouraud frame (`gbuffer` as the Gouraud pass wrote it).
pub fn shade_gouraud(scene: &Scene, lights: &ViewLights, model: &Model, gbuffer: &GBufferImage) -> ReferenceImage {
    let view = scene.camera.view_matrix();
    let (w_px, h_px) = (gbuffer.width as f64, gbuffer.height as f64);
    let proj = scene.camera.projection_matrix(w_px / h_px);
    let to_px = |q: DVec3| {
        let c = proj * q.extend(1.0);
        glam::DVec2::new((c.x / c.w + 1.0) * 0.5 * w_px, (1.0 - c.y / c.w) * 0.5 * h_px)
    };
    let ortho = scene.camera.is_orthographic();
    // NDC = scale·u + offset (an off-centre host projection has an offset).
    let f = scene.camera.frustum(w_px / h_px);
    // The view-space ray through a pixel's centre: origin, direction.
    let pixel_ray = |x: u32, y: u32| {
        let ndc_x = (x as f64 + 0.5) / w_px * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f64 + 0.5) / h_px * 2.0;
        let (ux, uy) = ((ndc_x - f.offset[0]) / f.scale[0], (ndc_y - f.offset[1]) / f.scale[1]);
        if ortho {
            (DVec3::new(ux, uy, 0.0), DVec3::NEG_Z)
        } else {
            (DVec3::ZERO, DVec3::new(ux, uy, -1.0))
        }
    };
    let geometry_normals: Vec<Vec<[f32; 3]>> = scene.meshes.iter().map(crate::geometry::repaired_normals).collect();
    let mats: Vec<(Mat4, Mat3, bool)> = scene
        .instances
        .iter()
        .map(|inst| {
            let mv = view * inst.transform;
            let m3 = DMat3::from_mat4(mv);
            (mv.as_mat4(), m3.inverse().transpose().as_mat3(), m3.determinant() < 0.0)
        })
        .collect();
    let mut caches: Vec<InstanceCache> = scene
        .instances
        .iter()
        .map(|inst| {
            let n = scene.meshes[inst.mesh].positions.len();
            InstanceCache {
                positions: vec![None; n],
                lit: std::iter::repeat_with(|| None).take(n).collect(),
                last_triangle: 0,
                buckets: None,
                unbounded: Vec::new(),
            }
        })
        .collect();
    let n_px = (gbuffer.width * gbuffer.height) as usize;
    let mut pixels = Vec::with_capacity(n_px);
    for i in 0..n_px {
        let Some(mi) = gbuffer.material(i) else {
            pixels.push(None);
            continue;
        };
        let ii = gbuffer.position[i][3] as usize;
        let p = Vec3::from(gbuffer.position(i)).as_dvec3();
        let inst = &scene.instances[ii];
        let mesh = &scene.meshes[inst.mesh];
        let (mv, _, mirrored) = mats[ii];
        let cache = &mut caches[ii];
        let tris = mesh.indices.len() / 3;
        let tri = |t: usize| [mesh.indices[3 * t], mesh.indices[3 * t + 1], mesh.indices[3 * t + 2]];
        let positions = &mut cache.positions;
        let mut vpos = |k: u32| -> DVec3 {
            let k = k as usize;
            *positions[k].get_or_insert_with(|| {
                let q = mv * Vec4::from((Vec3::from(mesh.positions[k]), 1.0));
                q.truncate().as_dvec3()
            })
        };
        if cache.buckets.is_none() {
            let (w, h) = (gbuffer.width as usize, gbuffer.height as usize);
            let mut pairs: Vec<(u32, u32)> = Vec::new();
            for t in 0..tris {
                let vs = tri(t).map(&mut vpos);
                if vs.iter().any(|q| !ortho && q.z > -1e-9) {
                    cache.unbounded.push(t as u32);
                    continue;
                }
                let px = vs.map(to_px);
                let lo = px[0].min(px[1]).min(px[2]);
                let hi = px[0].max(px[1]).max(px[2]);
                let x0 = (lo.x - 1.0).floor().max(0.0) as usize;
                let y0 = (lo.y - 1.0).floor().max(0.0) as usize;
                let x1 = ((hi.x + 1.0).ceil().max(0.0) as usize).min(w);
                let y1 = ((hi.y + 1.0).ceil().max(0.0) as usize).min(h);
                for y in y0..y1 {
                    for x in x0..x1 {
                        pairs.push(((y * w + x) as u32, t as u32));
                    }
                }
            }
            pairs.sort_unstable();
            let mut offsets = vec![0u32; w * h + 1];
            for &(p, _) in &pairs {
                offsets[p as usize + 1] += 1;
            }
            for k in 0..w * h {
                offsets[k + 1] += offsets[k];
            }
            cache.buckets = Some((offsets, pairs.into_iter().map(|(_, t)| t).collect()));
        }
        let m = &scene.materials[mi];
        let mat = SurfaceMaterial { ka: m.ka(), kd: m.diffuse, ks: m.specular, shininess: m.shininess };
        let normal_matrix = mats[ii].1;
        let normals = &geometry_normals[inst.mesh];
        // Vertex vi at view position vp lit on both sides (cached per instance).
        let lit_vertex = |lit: &mut Vec<Option<Lit>>, vi: u32, vp: DVec3| -> Lit {
            *lit[vi as usize].get_or_insert_with(|| {
                let v = view_vector(vp, ortho || model.viewer == Viewer::Infinite);
                let nn = (normal_matrix * Vec3::from(normals[vi as usize])).as_dvec3();
                let n = if nn.length_squared() > 1e-20 { nn.normalize() } else { v };
                Lit {
                    front: shade_with(scene.ambient, lights, vp, n, ortho, &mat, model),
                    back: shade_with(scene.ambient, lights, vp, -n, ortho, &mat, model),
                }
            })
        };
        let (offsets, entries) = cache.buckets.as_ref().expect("built");
        let candidates = entries[offsets[i] as usize..offsets[i + 1] as usize].iter().chain(&cache.unbounded);
        // The triangle: the nearest whose surface the pixel centre's ray meets
        // (what coverage and the depth test chose), within the rasterizer's
        // snapping of vertices to 1/256 pixel; failing that, the best fit of P.
        let (ray_origin, ray_dir) = pixel_ray(i as u32 % gbuffer.width, i as u32 / gbuffer.width);
        // (depth along the ray, how far outside, triangle); depths within 10⁻⁶ are a tie (one plane).
        let mut nearest: Option<(f64, f64, usize)> = None;
        let mut best = (f64::MAX, 0usize, [0.0; 3]);
        // Every triangle P fits: on an edge between faces of different normals
        // (a cube's), the rasterizer's fill rule picked one that P cannot tell.
        let mut fits: Vec<(usize, [f64; 3])> = Vec::new();
        let first = cache.last_triangle.min(tris.saturating_sub(1));
        for t in std::iter::once(first).chain(candidates.map(|&t| t as usize)) {
            let [a, b, c] = tri(t).map(&mut vpos);
            if let Some((depth, bary)) = ray_hit(ray_origin, ray_dir, a, b, c) {
                let h = min_height(to_px(a).extend(0.0), to_px(b).extend(0.0), to_px(c).extend(0.0));
                let slack = (SNAP_PX / h.max(1e-300)).min(0.01);
                let outside = bary.iter().fold(0.0f64, |o, &w| o.max(-w));
                let better = |(d, o, _): (f64, f64, usize)| {
                    depth < d * (1.0 - 1e-6) || (depth <= d * (1.0 + 1e-6) && outside < o)
                };
                if depth > 0.0 && outside <= slack && nearest.is_none_or(better) {
                    nearest = Some((depth, outside, t));
                }
            }
            if let Some((score, bary)) = fit(p, a, b, c) {
                if score < FIT_TOL {
                    fits.push((t, bary));
                }
                if score < best.0 {
                    best = (score, t, bary);
                }
            }
        }
        // P's best fit where the ray agrees (it meets that triangle within the
        // snapping): at an edge between faces of different normals P tells which
        // face the rasterizer drew; otherwise the ray's nearest triangle.
        let mut agrees = |t: usize| {
            let [a, b, c] = tri(t).map(&mut vpos);
            let h = min_height(to_px(a).extend(0.0), to_px(b).extend(0.0), to_px(c).extend(0.0));
            let slack = (SNAP_PX / h.max(1e-300)).min(0.01);
            ray_hit(ray_origin, ray_dir, a, b, c).is_some_and(|(_, w)| w.iter().all(|&w| w >= -slack))
        };
        let pinned = best.0 < FIT_TOL && agrees(best.1);
        let t = if pinned { best.1 } else { nearest.map_or(best.1, |(_, _, t)| t) };
        // P fits no triangle closely or the ray disagrees (sub-pixel and sliver
        // triangles, whose coverage and attributes the snapping decides): the
        // colour may be any the neighbourhood's vertices give, so the bound
        // takes their spread.
        let unpinned_spread = if pinned {
            0.0
        } else {
            // Plus the largest vertex bound there: the GPU's vertex colours are each off by theirs.
            let (mut lo, mut hi, mut vertex_bound) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN), 0.0f64);
            for &c in entries[offsets[i] as usize..offsets[i + 1] as usize].iter().chain(&cache.unbounded) {
                let corners = tri(c as usize);
                let vps = corners.map(&mut vpos);
                for (k, &vi) in corners.iter().enumerate() {
                    let s = lit_vertex(&mut cache.lit, vi, vps[k]);
                    lo = lo.min(s.front.color.min(s.back.color));
                    hi = hi.max(s.front.color.max(s.back.color));
                    vertex_bound = vertex_bound.max(s.front.bound.max(s.back.bound));
                }
            }
            (hi - lo).max_element().max(0.0) + vertex_bound
        };
        let idx = tri(t);
        let [a, b, c] = idx.map(&mut vpos);
        // The barycentrics: P's in the triangle's plane (P went through the
        // rasterizer with the colour, so this cancels the vertex snapping) where
        // P fits; the pixel centre's otherwise. Their difference is in the bound.
        let ray_bary = ray_hit(ray_origin, ray_dir, a, b, c).map(|(_, w)| w);
        let p_bary = fit(p, a, b, c).map(|(_, w)| w);
        let bary = p_bary.or(ray_bary).unwrap_or([1.0 / 3.0; 3]);
        let bary_gap = match (p_bary, ray_bary) {
            (Some(x), Some(y)) => (0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max),
            _ => 1.0,
        };
        cache.last_triangle = t;
        // The colour triangle `tri_idx` interpolates with `w` (its vertices lit
        // on the side it shows), and its vertices' largest bound.
        let mut interpolate = |tri_idx: [u32; 3], w: [f64; 3]| -> (DVec3, f64) {
            let [a, b, c] = tri_idx.map(&mut vpos);
            let face = (b - a).cross(c - a);
            let front = if ortho { face.z > 0.0 } else { face.dot(-a) > 0.0 };
            let back = front == mirrored;
            let (mut color, mut vertex_bound) = (DVec3::ZERO, 0.0f64);
            for (k, &vi) in tri_idx.iter().enumerate() {
                let lit = lit_vertex(&mut cache.lit, vi, [a, b, c][k]);
                let s = if back { lit.back } else { lit.front };
                color += s.color * w[k];
                vertex_bound = vertex_bound.max(s.bound);
            }
            (color, vertex_bound)
        };
        let (mine, _) = interpolate(idx, bary);
        let mut ambiguity = 0.0f64;
        for &(other, w) in &fits {
            if other != t && w.iter().all(|&x| x >= -1e-3) {
                let (theirs, vertex_bound) = interpolate(tri(other), w);
                ambiguity = ambiguity.max((theirs - mine).abs().max_element() + vertex_bound);
            }
        }
        let face = (b - a).cross(c - a);
        let front = if ortho { face.z > 0.0 } else { face.dot(-a) > 0.0 };
        let back = front == mirrored;
        let mut color = DVec3::ZERO;
        let mut bound = 0.0;
        let mut lo = DVec3::splat(f64::MAX);
        let mut hi = DVec3::splat(f64::MIN);
        for (k, &vi) in idx.iter().enumerate() {
            let vp = [a, b, c][k];
            let lit = lit_vertex(&mut cache.lit, vi, vp);
            let s = if back { lit.back } else { lit.front };
            let w = bary[k].max(0.0);
            color += s.color * bary[k];
            bound += w * s.bound;
            lo = lo.min(s.color);
            hi = hi.max(s.color);
        }
        // Interpolation rounding: the rasterizer evaluates each attribute's
        // plane equation at the pixel in f32, so colour and P are off by u
        // times the gradient × the pixel coordinates (spread/height in pixels ×
        // (W + H)); P's error moves the recovered barycentrics by |ΔP|/height.
        let spread = (hi - lo).max_element();
        let h_view = min_height(a, b, c);
        let [pa, pb, pc] = [a, b, c].map(|q| to_px(q).extend(0.0));
        let h_screen = min_height(pa, pb, pc);
        bound += INTERPOLATION_TOL * hi.abs().max_element().max(lo.abs().max_element())
            + spread * bary_gap
            + unpinned_spread
            + ambiguity
            + spread * 16.0 * U32 * p.length().max(a.length()) / h_view.max(1e-300)
            + spread * 16.0 * U32 * (w_px + h_px) / h_screen.max(1e-300)
            + spread * (ATTRIBUTE_PX / h_screen.max(1e-300)).min(1.0);
        pixels.push(Some(Shaded { color, bound }));
    }
    ReferenceImage { width: gbuffer.width, height: gbuffer.height, pixels }
}

/// Where the ray o + t·d meets triangle abc's plane: (t, barycentrics of the
/// hit, which may be negative outside it). None when the ray runs along the plane.
fn ray_hit(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, [f64; 3])> {
    let e0 = b - a;
    let e1 = c - a;
    let pv = d.cross(e1);
    let det = e0.dot(pv);
    if det.abs() < 1e-300 {
        return None;
    }
    let q = o - a;
    let u = q.dot(pv) / det;
    let qv = q.cross(e0);
    let v = d.dot(qv) / det;
    let t = e1.dot(qv) / det;
    Some((t, [1.0 - u - v, u, v]))
}

/// How well P fits triangle abc: (distance from its plane relative to its
/// size + how far outside it is, barycentrics). None for a degenerate triangle.
fn fit(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, [f64; 3])> {
    let e0 = b - a;
    let e1 = c - a;
    let n = e0.cross(e1);
    let n2 = n.length_squared();
    if n2 == 0.0 {
        return None;
    }
    let q = p - a;
    // Barycentrics of P's projection on the plane.
    let b1 = q.cross(e1).dot(n) / n2;
    let b2 = e0.cross(q).dot(n) / n2;
    let b0 = 1.0 - b1 - b2;
    let size = e0.length().max(e1.length());
    let dist = q.dot(n).abs() / n2.sqrt() / size;
    let outside = (-b0).max(-b1).max(-b2).max(0.0);
    Some((dist + outside, [b0, b1, b2]))
}

fn min_height(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let area2 = (b - a).cross(c - a).length();
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    area2 / longest.max(1e-300)
}
