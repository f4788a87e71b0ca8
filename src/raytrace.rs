//! An independent reference: a pixel computed from the scene's world-space
//! inputs alone, sharing none of the engine's steps.
//!
//! [`crate::reference`] shades the G-buffer the GPU wrote with the engine's own
//! view-space lights ([`crate::view_lights::ViewLights`]), so a slip in the
//! world-to-view step, in the camera matrices or in reading DESIGN.md's model
//! would pass it unseen. Here, in f64:
//! 1. the camera basis is built from eye, target and up (not `view_matrix`),
//!    or read from the rows of the host's view matrix, and a ray goes from
//!    the eye through the pixel centre (a parallel ray for an orthographic
//!    camera); a host's projection matrix is inverted in f64 to find the
//!    pixel's ray, not taken apart as the engine does;
//! 2. the ray is intersected with every triangle of every instance, placed in
//!    world space by the instance transform (Möller–Trumbore), nearest hit
//!    between the near and far planes;
//! 3. the normal is interpolated from the mesh's normals (missing or
//!    zero-length ones rebuilt here from the area-weighted faces), taken to
//!    world space by the inverse transpose, and flipped towards the eye on a
//!    back face (the face's world-space winding decides, as a rasterizer's);
//! 4. every light is shaded in world space with DESIGN.md's formulas, written
//!    again below (not calling [`crate::reference`]).
//!
//! Tests compare the GPU's frame with [`trace_pixel`] at selected pixels, and
//! the G-buffer's view-space positions and normals with [`Tracer::view_position`]
//! and [`Tracer::view_normal`].

use glam::{DMat3, DVec3};

use crate::scene::{LightKind, Projection, Scene};
use crate::shader::SpecularModel;

/// The camera as a basis and a pixel → ray map.
#[derive(Clone, Copy, Debug)]
pub struct RayCamera {
    pub eye: DVec3,
    /// Unit vectors: right, up (orthogonal to forward), forward (towards the target).
    pub right: DVec3,
    pub up: DVec3,
    pub forward: DVec3,
    pub projection: Projection,
    pub width: u32,
    pub height: u32,
    /// The inverse of a host's projection matrix (clip → view), inverted once in f64.
    clip_to_view: Option<glam::DMat4>,
}

/// A ray: origin and unit direction.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

impl RayCamera {
    pub fn new(scene: &Scene, width: u32, height: u32) -> Self {
        let c = &scene.camera;
        let (eye, right, up, forward) = Self::pose(scene);
        let clip_to_view = match c.projection {
            Projection::Matrix { matrix, .. } => Some(matrix.inverse()),
            _ => None,
        };
        RayCamera { eye, right, up, forward, projection: c.projection, width, height, clip_to_view }
    }

    /// Eye, right, up and forward in world space.
    fn pose(scene: &Scene) -> (DVec3, DVec3, DVec3, DVec3) {
        let c = &scene.camera;
        match c.view {
            // The host's view matrix, a rotation R and translation t: its rows are the basis, the eye −Rᵀt.
            Some(v) => {
                let r = v.transpose();
                let (right, up, back) = (r.x_axis.truncate(), r.y_axis.truncate(), r.z_axis.truncate());
                let t = v.w_axis.truncate();
                let eye = -(glam::DMat3::from_mat4(v).transpose() * t);
                (eye, right, up, -back)
            }
            None => {
                let forward = (c.target - c.eye).normalize();
                let right = forward.cross(c.up).normalize();
                (c.eye, right, right.cross(forward), forward)
            }
        }
    }

    /// A view-space point → world space.
    fn view_to_world(&self, p: DVec3) -> DVec3 {
        self.eye + self.right * p.x + self.up * p.y - self.forward * p.z
    }

    /// The host's matrix unprojects NDC (x, y, depth in its convention) to view space, in f64.
    fn unproject(&self, x: f64, y: f64, depth: f64) -> glam::DVec4 {
        self.clip_to_view.expect("a host projection") * glam::DVec4::new(x, y, depth, 1.0)
    }

    /// The ray through the centre of pixel (x, y), counted from the top-left.
    pub fn ray(&self, x: u32, y: u32) -> Ray {
        let aspect = self.width as f64 / self.height as f64;
        let sx = 2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0;
        let sy = 1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64;
        match self.projection {
            Projection::Perspective { fovy, .. } => {
                let t = (fovy / 2.0).tan();
                let dir = self.forward + self.right * (sx * t * aspect) + self.up * (sy * t);
                Ray { origin: self.eye, dir: dir.normalize() }
            }
            Projection::Orthographic { height, .. } => {
                let half = height / 2.0;
                let origin = self.eye + self.right * (sx * half * aspect) + self.up * (sy * half);
                Ray { origin, dir: self.forward }
            }
            // Two points the pixel centre unprojects to (depths 1/4 and 3/4, inside the range
            // in either convention) give the ray; it starts in the eye's plane.
            Projection::Matrix { .. } => {
                let point = |d: f64| {
                    let q = self.unproject(sx, sy, d);
                    self.view_to_world(q.truncate() / q.w)
                };
                let (q0, q1) = (point(0.25), point(0.75));
                let mut dir = (q1 - q0).normalize();
                if dir.dot(self.forward) < 0.0 {
                    dir = -dir;
                }
                let origin = q0 - dir * ((q0 - self.eye).dot(self.forward) / dir.dot(self.forward));
                Ray { origin, dir }
            }
        }
    }

    fn depth_range(&self) -> (f64, f64) {
        match self.projection {
            Projection::Perspective { near, far, .. } | Projection::Orthographic { near, far, .. } => (near, far),
            // Where the host's near and far depths unproject to (a far plane at infinity: w = 0).
            Projection::Matrix { depth, .. } => {
                let (near_d, far_d) = match depth {
                    crate::scene::DepthConvention::Standard => (0.0, 1.0),
                    crate::scene::DepthConvention::Reversed => (1.0, 0.0),
                };
                let dist = |d: f64| {
                    let q = self.unproject(0.0, 0.0, d);
                    if q.w.abs() < 1e-300 {
                        f64::INFINITY
                    } else {
                        -q.z / q.w
                    }
                };
                (dist(near_d), dist(far_d))
            }
        }
    }

    /// World → the engine's documented view space (camera at the origin, −Z forward, +Y up).
    pub fn to_view(&self, p: DVec3) -> DVec3 {
        let q = p - self.eye;
        DVec3::new(q.dot(self.right), q.dot(self.up), -q.dot(self.forward))
    }

    pub fn dir_to_view(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.right), v.dot(self.up), -v.dot(self.forward))
    }
}

/// What a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub instance: usize,
    pub triangle: usize,
    /// World-space point and unit shading normal (facing the eye side of the surface).
    pub position: DVec3,
    pub normal: DVec3,
    pub material: usize,
    /// Where the ray started (the eye, or the orthographic ray's origin).
    pub origin: DVec3,
}

/// One instance's triangles in world space, with a bounding sphere for a quick reject.
struct WorldMesh {
    instance: usize,
    material: usize,
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    indices: Vec<u32>,
    centre: DVec3,
    radius: f64,
}

/// The scene's triangles in world space, ready for rays.
pub struct Tracer {
    meshes: Vec<WorldMesh>,
    pub camera: RayCamera,
}

/// Vertex normals as given where usable, else the area-weighted sum of the
/// adjacent faces' normals (zero where those are degenerate too).
fn vertex_normals(positions: &[DVec3], given: Option<&Vec<[f32; 3]>>, indices: &[u32]) -> Vec<DVec3> {
    let mut faces = vec![DVec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let (a, b, c) = (positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            faces[i as usize] += n;
        }
    }
    (0..positions.len())
        .map(|i| {
            let g = given.map(|g| DVec3::new(g[i][0] as f64, g[i][1] as f64, g[i][2] as f64));
            match g {
                Some(g) if g.length_squared() > 1e-20 => g.normalize(),
                _ => faces[i].normalize_or_zero(),
            }
        })
        .collect()
}

impl Tracer {
    pub fn new(scene: &Scene, width: u32, height: u32) -> Self {
        let meshes = scene
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| {
                let mesh = &scene.meshes[inst.mesh];
                let local: Vec<DVec3> =
                    mesh.positions.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
                let normals_local = vertex_normals(&local, mesh.normals.as_ref(), &mesh.indices);
                let m = inst.transform;
                let nm = DMat3::from_mat4(m).inverse().transpose();
                let positions: Vec<DVec3> = local.iter().map(|p| m.transform_point3(*p)).collect();
                let normals = normals_local.iter().map(|n| (nm * *n).normalize_or_zero()).collect();
                let lo = positions.iter().fold(DVec3::splat(f64::INFINITY), |a, p| a.min(*p));
                let hi = positions.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, p| a.max(*p));
                let centre = (lo + hi) / 2.0;
                let radius = positions.iter().map(|p| (*p - centre).length()).fold(0.0, f64::max);
                WorldMesh {
                    instance: i,
                    material: inst.material,
                    positions,
                    normals,
                    indices: mesh.indices.clone(),
                    centre,
                    radius,
                }
            })
            .collect();
        Tracer { meshes, camera: RayCamera::new(scene, width, height) }
    }

    /// The nearest surface the ray through pixel (x, y) meets within the depth range.
    pub fn hit(&self, x: u32, y: u32) -> Option<Hit> {
        let mut best: Option<(f64, Hit)> = None;
        self.each_hit(x, y, |dist, hit| {
            if best.as_ref().is_none_or(|(d, _)| dist < *d) {
                best = Some((dist, hit));
            }
        });
        best.map(|(_, h)| h)
    }

    /// Every surface the ray through pixel (x, y) meets within the depth range, with
    /// its distance along the ray, nearest first (ties in the order met).
    pub fn hits(&self, x: u32, y: u32) -> Vec<(f64, Hit)> {
        let mut all = Vec::new();
        self.each_hit(x, y, |dist, hit| all.push((dist, hit)));
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        all
    }

    fn each_hit(&self, x: u32, y: u32, mut found: impl FnMut(f64, Hit)) {
        let ray = self.camera.ray(x, y);
        let (near, far) = self.camera.depth_range();
        // Depth along the view axis is t · (dir · forward).
        let along = ray.dir.dot(self.camera.forward);
        for m in &self.meshes {
            if !m.radius.is_finite() {
                continue;
            }
            // Quick reject: the ray misses the bounding sphere.
            let oc = m.centre - ray.origin;
            let tc = oc.dot(ray.dir);
            let r = m.radius * (1.0 + 1e-9) + 1e-9;
            if oc.length_squared() - tc * tc > r * r {
                continue;
            }
            for (k, t) in m.indices.chunks_exact(3).enumerate() {
                let (i0, i1, i2) = (t[0] as usize, t[1] as usize, t[2] as usize);
                let (a, b, c) = (m.positions[i0], m.positions[i1], m.positions[i2]);
                let Some((dist, u, v)) = intersect(&ray, a, b, c) else { continue };
                let depth = dist * along;
                if depth < near || depth > far {
                    continue;
                }
                let face = (b - a).cross(c - a);
                let mut n = (m.normals[i0] * (1.0 - u - v) + m.normals[i1] * u + m.normals[i2] * v).normalize_or_zero();
                if n == DVec3::ZERO {
                    n = face.normalize();
                }
                // A back face (its world-space winding seen clockwise from the ray) shows its flipped normal.
                if face.dot(ray.dir) > 0.0 {
                    n = -n;
                }
                let hit = Hit {
                    instance: m.instance,
                    triangle: k,
                    position: ray.origin + ray.dir * dist,
                    normal: n,
                    material: m.material,
                    origin: ray.origin,
                };
                found(dist, hit);
            }
        }
    }

    /// The hit's position in the engine's documented view space.
    pub fn view_position(&self, h: &Hit) -> DVec3 {
        self.camera.to_view(h.position)
    }

    pub fn view_normal(&self, h: &Hit) -> DVec3 {
        self.camera.dir_to_view(h.normal)
    }
}

/// Möller–Trumbore: distance along the ray and barycentrics (u, v) of b and c.
fn intersect(ray: &Ray, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64, f64)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some((t, u, v))
}

/// DESIGN.md's model at a world-space point, written again from its formulas:
/// I = I_a⊙K_a + Σ_dir C_l + Σ_point f·w·C_l + Σ_spot f·w·C_l^spot.
pub fn shade_world(scene: &Scene, hit: &Hit, model: SpecularModel) -> DVec3 {
    let m = &scene.materials[hit.material];
    let (ka, kd, ks, shin) = (m.ambient.unwrap_or(m.diffuse), m.diffuse, m.specular, m.shininess);
    let p = hit.position;
    let n = hit.normal;
    let (eye, _, _, forward) = RayCamera::pose(scene);
    let v = if scene.camera.is_orthographic() { -forward } else { (eye - p).normalize_or_zero() };
    // max(N·H, 0)^n or max(R·V, 0)^n, 0 where N·L ≤ 0; H = N where L + V = 0; 0⁰ = 1.
    let spec = |l: DVec3| -> f64 {
        let nl = n.dot(l);
        if nl <= 0.0 {
            return 0.0;
        }
        let x = match model {
            SpecularModel::BlinnPhong | SpecularModel::BlinnPhongMatched => {
                let lv = l + v;
                let h = if lv.length_squared() > 1e-12 { lv.normalize() } else { n };
                n.dot(h).max(0.0)
            }
            SpecularModel::Phong => {
                let r = 2.0 * nl * n - l;
                r.dot(v).max(0.0)
            }
        };
        // The matched Blinn-Phong raises to 4n (DESIGN.md: "about 4n gives a Phong-sized highlight").
        let shin = if model == SpecularModel::BlinnPhongMatched { 4.0 * shin } else { shin };
        if shin == 0.0 {
            1.0
        } else {
            x.powf(shin)
        }
    };
    let mut out = scene.ambient * ka;
    for light in scene.lights.iter().filter(|l| l.on) {
        let direct = |l: DVec3| light.diffuse * kd * n.dot(l).max(0.0) + light.specular * ks * spec(l);
        let ambient = light.ambient * ka;
        match &light.kind {
            LightKind::Directional { direction } => {
                out += ambient + direct(-direction.normalize());
            }
            LightKind::Point { position, attenuation: c, range }
            | LightKind::Spot { position, attenuation: c, range, .. } => {
                let to = *position - p;
                let d = to.length();
                let l = if d > 0.0 { to / d } else { n };
                // min(1, 1/0) = 1: c0 = c1 = c2 = 0 gives f = 1.
                let f = (1.0 / (c.c0 + c.c1 * d + c.c2 * d * d)).min(1.0);
                let w = range.map_or(1.0, |r| (1.0 - (d / r).powi(4)).clamp(0.0, 1.0).powi(2));
                let s = match &light.kind {
                    LightKind::Spot { direction, inner, outer, .. } => {
                        let cos_theta = l.dot(-direction.normalize());
                        let (ci, co) = (inner.cos(), outer.cos());
                        if ci > co {
                            ((cos_theta - co) / (ci - co)).clamp(0.0, 1.0)
                        } else if cos_theta >= co && co < 1.0 {
                            1.0
                        } else {
                            0.0
                        }
                    }
                    _ => 1.0,
                };
                out += (ambient + direct(l) * s) * f * w;
            }
        }
    }
    out
}

/// The pixel (x, y) traced and shaded: `None` where the ray meets nothing.
pub fn trace_pixel(tracer: &Tracer, scene: &Scene, x: u32, y: u32, model: SpecularModel) -> Option<(Hit, DVec3)> {
    let hit = tracer.hit(x, y)?;
    Some((hit, shade_world(scene, &hit, model)))
}

/// The pixel (x, y) with its transparent layers, in f64: the nearest opaque
/// (non-BLEND) surface shaded, or the scene's background where there is none,
/// then every BLEND surface in front of it composed over that from the farthest
/// to the nearest, C ← α·L + (1 − α)·C with α the material's alpha. Each layer
/// is shaded as [`shade_world`] shades a surface (no textures, vertex colours or
/// emission: scenes with those are checked against the opaque path instead).
/// Returns the colour and how many layers the ray met.
pub fn trace_layered(tracer: &Tracer, scene: &Scene, x: u32, y: u32, model: SpecularModel) -> (DVec3, usize) {
    let hits = tracer.hits(x, y);
    let is_layer = |h: &Hit| scene.materials[h.material].is_layer();
    let opaque = hits.iter().find(|(_, h)| !is_layer(h));
    let mut c = match opaque {
        Some((_, h)) => shade_world(scene, h, model),
        None => scene.background,
    };
    let limit = opaque.map_or(f64::INFINITY, |(d, _)| *d);
    let layers: Vec<&Hit> = hits.iter().filter(|(d, h)| is_layer(h) && *d < limit).map(|(_, h)| h).collect();
    for h in layers.iter().rev() {
        let a = scene.materials[h.material].alpha;
        c = a * shade_world(scene, h, model) + (1.0 - a) * c;
    }
    (c, layers.len())
}
