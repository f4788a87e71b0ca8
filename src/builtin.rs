//! Built-in scenes and mesh primitives.
//!
//! - [`lab`]: the seed's experiment — one directional light, six point lights
//!   of different colours, one spot light with a soft edge — over a floor with
//!   boxes and spheres of several materials.
//! - [`stress`]: N point and spot lights of a given radius over a floor and a
//!   grid of objects, from a seeded RNG (same N and seed, same scene).
//! - [`scatter_lights`]: seeded point and spot lights added to any scene's bounds
//!   (`tilelight render FILE --add-lights`, the glTF benchmarks).

use glam::{DMat4, DQuat, DVec3};

use crate::scene::*;

/// SplitMix64: tiny, fast, and the same on every platform.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (the same sequence on every machine).
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }
}

/// A unit square in the XZ plane facing +Y, centred at the origin.
pub fn plane() -> Mesh {
    Mesh {
        name: "plane".into(),
        positions: vec![[-0.5, 0.0, -0.5], [-0.5, 0.0, 0.5], [0.5, 0.0, 0.5], [0.5, 0.0, -0.5]],
        normals: Some(vec![[0.0, 1.0, 0.0]; 4]),
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    }
}

/// A unit cube centred at the origin, flat-shaded (24 vertices).
pub fn cube() -> Mesh {
    let mut m = Mesh { name: "cube".into(), ..Default::default() };
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ];
    let mut normals = Vec::new();
    for (n, u, v) in faces {
        let base = m.positions.len() as u32;
        for (su, sv) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.positions.push(std::array::from_fn(|k| 0.5 * (n[k] + su * u[k] + sv * v[k])));
            normals.push(n);
        }
        // u × v = n for every face above, so this winding is counter-clockwise seen from outside.
        m.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    m.normals = Some(normals);
    m
}

/// A UV sphere of radius 1 with smooth normals.
pub fn sphere(segments: u32, rings: u32) -> Mesh {
    let mut m = Mesh { name: "sphere".into(), ..Default::default() };
    let mut normals = Vec::new();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..=segments {
            let phi = std::f64::consts::TAU * s as f64 / segments as f64;
            let p = [(theta.sin() * phi.cos()) as f32, theta.cos() as f32, (-theta.sin() * phi.sin()) as f32];
            m.positions.push(p);
            normals.push(p);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + row;
            m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m.normals = Some(normals);
    m
}

/// A unit square in the XZ plane facing +Y, centred at the origin, in k × k cells.
pub fn plane_grid(k: u32) -> Mesh {
    let k = k.max(1);
    let mut m = Mesh { name: "plane".into(), ..Default::default() };
    for j in 0..=k {
        for i in 0..=k {
            m.positions.push([i as f32 / k as f32 - 0.5, 0.0, j as f32 / k as f32 - 0.5]);
        }
    }
    for j in 0..k {
        for i in 0..k {
            let a = j * (k + 1) + i;
            let b = a + k + 1;
            m.indices.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    m.normals = Some(vec![[0.0, 1.0, 0.0]; m.positions.len()]);
    m
}

/// Replaces every built-in sphere mesh of `scene` with one of `segments` ×
/// `segments`/2 cells, and every built-in plane with `segments`/2 × `segments`/2
/// cells: the subdivision knob of Gouraud shading (highlights and light pools
/// between vertices are lost, and Mach bands follow the edges, less as the mesh
/// gets finer). Per-pixel shading of a flat plane does not change with it.
pub fn set_sphere_segments(scene: &mut Scene, segments: u32) {
    let segments = segments.max(3);
    for m in scene.meshes.iter_mut() {
        if m.name == "sphere" {
            *m = sphere(segments, (segments / 2).max(2));
        } else if m.name == "plane" {
            *m = plane_grid((segments / 2).max(1));
        }
    }
}

fn place(translation: DVec3, scale: DVec3) -> DMat4 {
    DMat4::from_scale_rotation_translation(scale, DQuat::IDENTITY, translation)
}

const PLANE: usize = 0;
const CUBE: usize = 1;
const SPHERE: usize = 2;

fn meshes() -> Vec<Mesh> {
    vec![plane(), cube(), sphere(48, 24)]
}

/// The seed's lab: 1 directional + 6 coloured point lights + 1 soft-edged spot light.
pub fn lab() -> Scene {
    let rgb = DVec3::new;
    let materials = vec![
        Material::new("floor", rgb(0.5, 0.5, 0.5), rgb(0.12, 0.12, 0.12), 24.0),
        Material::new("red plastic", rgb(0.75, 0.12, 0.10), rgb(0.6, 0.6, 0.6), 64.0),
        Material::new("blue matte", rgb(0.15, 0.25, 0.70), rgb(0.1, 0.1, 0.1), 8.0),
        Material::new("white gloss", rgb(0.85, 0.85, 0.85), rgb(0.9, 0.9, 0.9), 128.0),
        Material::new("gold", rgb(0.65, 0.48, 0.15), rgb(0.8, 0.65, 0.3), 48.0),
        Material::new("green", rgb(0.2, 0.6, 0.25), rgb(0.4, 0.4, 0.4), 32.0),
    ];
    let instances = vec![
        Instance { mesh: PLANE, material: 0, transform: place(DVec3::ZERO, DVec3::new(18.0, 1.0, 18.0)) },
        Instance { mesh: SPHERE, material: 1, transform: place(rgb(-2.4, 1.0, -0.2), DVec3::splat(1.0)) },
        Instance {
            mesh: CUBE,
            material: 2,
            transform: DMat4::from_scale_rotation_translation(
                DVec3::splat(1.5),
                DQuat::from_rotation_y(0.5),
                rgb(0.4, 0.75, -1.8),
            ),
        },
        Instance { mesh: SPHERE, material: 3, transform: place(rgb(2.6, 0.8, 0.4), DVec3::splat(0.8)) },
        Instance {
            mesh: CUBE,
            material: 4,
            transform: DMat4::from_scale_rotation_translation(
                DVec3::splat(0.8),
                DQuat::from_rotation_y(-0.4),
                rgb(-0.4, 0.4, 1.9),
            ),
        },
        Instance { mesh: SPHERE, material: 5, transform: place(rgb(1.2, 0.5, 2.8), DVec3::splat(0.5)) },
    ];
    let mut lights = vec![Light::directional(
        "sun",
        rgb(-0.35, -1.0, -0.55),
        rgb(0.03, 0.03, 0.04),
        rgb(0.09, 0.09, 0.12),
        rgb(0.2, 0.2, 0.22),
    )];
    let colors = [
        ("red", rgb(1.0, 0.1, 0.1)),
        ("green", rgb(0.1, 1.0, 0.15)),
        ("blue", rgb(0.15, 0.3, 1.0)),
        ("yellow", rgb(1.0, 0.85, 0.1)),
        ("magenta", rgb(1.0, 0.15, 0.9)),
        ("cyan", rgb(0.1, 0.9, 1.0)),
    ];
    for (i, (name, c)) in colors.iter().enumerate() {
        let a = std::f64::consts::TAU * (i as f64 + 0.5) / 6.0;
        let pos = rgb(4.6 * a.cos(), 0.7, 3.6 * a.sin() - 0.3);
        let mut l = Light::point(name, pos, *c * 2.4, Attenuation::new(1.0, 0.6, 0.9));
        l.ambient = *c * 0.02;
        l.specular = *c;
        lights.push(l);
    }
    let spot_pos = rgb(-3.6, 5.5, 4.2);
    let spot_aim = rgb(-3.9, 0.0, 3.4);
    lights.push(Light::spot(
        "spot",
        spot_pos,
        spot_aim - spot_pos,
        rgb(1.0, 0.92, 0.75) * 1.3,
        Attenuation::new(1.0, 0.03, 0.006),
        11f64.to_radians(),
        17f64.to_radians(),
    ));
    Scene {
        meshes: meshes(),
        materials,
        instances,
        lights,
        images: Vec::new(),
        ambient: rgb(0.02, 0.02, 0.025),
        background: rgb(0.02, 0.02, 0.03),
        camera: Camera {
            eye: rgb(0.0, 6.0, 11.5),
            target: rgb(0.0, 0.3, 0.6),
            up: DVec3::Y,
            projection: Projection::Perspective { fovy: 45f64.to_radians(), near: 0.1, far: 100.0 },
            view: None,
        },
    }
}

/// The stress scene's fixed-density constant: range R = √(C/N). A light of
/// range R at a height uniform in [0.1 R, R] lights about 0.63·πR² of the
/// 1600-unit floor, so C = 16·1600/(0.63π) would give 16 lights a floor
/// pixel; C was then set from the measured count (the benchmark reports it
/// per row, `contributing_per_px`).
pub const STRESS_DENSITY_C: f64 = 12_934.0;

/// Parameters of the stress scene.
#[derive(Clone, Copy, Debug)]
pub struct StressParams {
    /// Point and spot lights.
    pub lights: usize,
    /// Where the lights go (the same seed gives the same scene).
    pub seed: u64,
    /// Each light's range R (its contribution is 0 beyond it).
    pub radius: f64,
    /// Share of spot lights among the lights.
    pub spot_share: f64,
}

impl Default for StressParams {
    fn default() -> Self {
        StressParams { lights: 1024, seed: 1, radius: 3.0, spot_share: 0.25 }
    }
}

/// A saturated colour of hue h ∈ [0, 1) (red → green → blue → red).
pub fn hue(h: f64) -> DVec3 {
    let k = |n: f64| {
        let k = (n + h * 6.0) % 6.0;
        1.0 - k.min(4.0 - k).clamp(0.0, 1.0)
    };
    DVec3::new(k(5.0), k(3.0), k(1.0))
}

/// One light of the stress-like scenes at `pos` (its colour, then whether it is a
/// spot, then the spot's cone, drawn from `rng` in that order: the seeds' scenes stay
/// as they were), named `{prefix}point {i}` or `{prefix}spot {i}`, with range R and
/// an ambient of 1 % of its colour.
fn random_light(
    rng: &mut Rng,
    prefix: &str,
    i: usize,
    pos: DVec3,
    att: Attenuation,
    spot_share: f64,
    range: f64,
) -> Light {
    let color = hue(rng.f64()) * rng.range(0.6, 1.2);
    let mut l = if rng.f64() < spot_share {
        let dir = DVec3::new(rng.range(-0.5, 0.5), -1.0, rng.range(-0.5, 0.5));
        let inner = rng.range(15.0, 35.0).to_radians();
        let outer = inner + rng.range(3.0, 15.0).to_radians();
        Light::spot(&format!("{prefix}spot {i}"), pos, dir, color * 2.0, att, inner, outer)
    } else {
        Light::point(&format!("{prefix}point {i}"), pos, color, att)
    };
    l.ambient = color * 0.01;
    l.with_range(Some(range))
}

/// Adds `n` tinted glass panes (BLEND, alpha 0.35) facing the camera between it
/// and its target, each half the view wide, staggered so that they overlap in
/// twos and threes: the transparent layers of `render --panes` and `bench --panes`.
pub fn add_panes(scene: &mut Scene, n: usize) {
    if n == 0 {
        return;
    }
    let c = &scene.camera;
    let to = c.target - c.eye;
    let forward = to.normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let rot = DQuat::from_mat3(&glam::DMat3::from_cols(right, -forward, -up));
    scene.meshes.push(plane());
    let mesh = scene.meshes.len() - 1;
    for k in 0..n {
        let t = (k as f64 + 0.5) / n as f64;
        let distance = to.length() * (0.35 + 0.3 * t);
        // Half the view's height at that distance, for a 60° field of view.
        let half = distance * 0.577;
        let angle = std::f64::consts::TAU * (k as f64 * 0.382);
        let offset = (right * angle.cos() * 0.9 + up * angle.sin() * 0.5) * half;
        let centre = c.eye + forward * distance + offset;
        let size = DVec3::new(half * 1.2, 1.0, half * 0.8);
        let mut m = Material::new(&format!("glass {k}"), hue(t) * 0.6 + DVec3::splat(0.2), DVec3::splat(0.5), 64.0);
        m.alpha = 0.35;
        m.alpha_mode = AlphaMode::Blend;
        scene.materials.push(m);
        let transform = DMat4::from_scale_rotation_translation(size, rot, centre);
        scene.instances.push(Instance { mesh, material: scene.materials.len() - 1, transform });
    }
}

/// N lights over a 40×40 floor and an 8×8 grid of spheres and boxes.
pub fn stress(p: StressParams) -> Scene {
    let mut rng = Rng::new(p.seed);
    let rgb = DVec3::new;
    let half = 20.0;
    let materials = vec![
        Material::new("floor", rgb(0.5, 0.5, 0.5), rgb(0.2, 0.2, 0.2), 16.0),
        Material::new("white", rgb(0.8, 0.8, 0.8), rgb(0.6, 0.6, 0.6), 64.0),
        Material::new("clay", rgb(0.7, 0.45, 0.3), rgb(0.1, 0.1, 0.1), 8.0),
    ];
    let mut instances = vec![Instance {
        mesh: PLANE,
        material: 0,
        transform: place(DVec3::ZERO, DVec3::new(2.0 * half, 1.0, 2.0 * half)),
    }];
    for gx in 0..8 {
        for gz in 0..8 {
            let c = rgb(-14.0 + 4.0 * gx as f64, 0.0, -14.0 + 4.0 * gz as f64);
            if (gx + gz) % 2 == 0 {
                instances.push(Instance {
                    mesh: SPHERE,
                    material: 1,
                    transform: place(c + rgb(0.0, 0.9, 0.0), DVec3::splat(0.9)),
                });
            } else {
                instances.push(Instance {
                    mesh: CUBE,
                    material: 2,
                    transform: place(c + rgb(0.0, 0.7, 0.0), DVec3::splat(1.4)),
                });
            }
        }
    }
    // f(R/2) = 1/4 with c2 alone: the light fades smoothly to its range.
    let c2 = 12.0 / (p.radius * p.radius);
    let lights = (0..p.lights)
        .map(|i| {
            // Heights scale with the range (0.3 to 3 at the default 3), so every light reaches the floor.
            let pos = rgb(rng.range(-half, half), rng.range(0.1, 1.0) * p.radius, rng.range(-half, half));
            random_light(&mut rng, "", i, pos, Attenuation::new(1.0, 0.0, c2), p.spot_share, p.radius)
        })
        .collect();
    Scene {
        meshes: meshes(),
        materials,
        instances,
        lights,
        images: Vec::new(),
        ambient: rgb(0.02, 0.02, 0.02),
        background: rgb(0.01, 0.01, 0.015),
        camera: Camera {
            eye: rgb(0.0, 16.0, 27.0),
            target: rgb(0.0, 0.0, 1.0),
            up: DVec3::Y,
            projection: Projection::Perspective { fovy: 50f64.to_radians(), near: 0.1, far: 200.0 },
            view: None,
        },
    }
}

/// Parameters of the `colonnade` scene.
#[derive(Clone, Copy, Debug)]
pub struct ColonnadeParams {
    /// Point and spot lights through the hall's depth.
    pub lights: usize,
    /// Where the lights go (the same seed gives the same scene).
    pub seed: u64,
    /// Each light's range R.
    pub radius: f64,
}

impl Default for ColonnadeParams {
    fn default() -> Self {
        ColonnadeParams { lights: 1024, seed: 1, radius: 2.5 }
    }
}

/// Pillars of the colonnade: two rows of this many, 5 units apart along −Z.
pub const COLONNADE_PILLARS: usize = 13;

/// A scene with depth, where the culling strategies differ: a hall 80 units
/// long seen along its length, two rows of pillars in the foreground and
/// middle distance, a wall far behind, and N lights scattered through the
/// hall's whole volume, most of them in the empty space between the pillars
/// (where a tile's covered pixels, on a pillar or the far wall, are deep
/// apart, and a cluster with no geometry still needs them).
pub fn colonnade(p: ColonnadeParams) -> Scene {
    let mut rng = Rng::new(p.seed);
    let rgb = DVec3::new;
    let materials = vec![
        Material::new("floor", rgb(0.45, 0.42, 0.38), rgb(0.15, 0.15, 0.15), 16.0),
        Material::new("marble", rgb(0.8, 0.78, 0.74), rgb(0.5, 0.5, 0.5), 48.0),
        Material::new("far wall", rgb(0.55, 0.3, 0.25), rgb(0.05, 0.05, 0.05), 4.0),
    ];
    let mut instances =
        vec![Instance { mesh: PLANE, material: 0, transform: place(rgb(0.0, 0.0, -30.0), rgb(14.0, 1.0, 84.0)) }];
    for k in 0..COLONNADE_PILLARS {
        for x in [-3.5, 3.5] {
            instances.push(Instance {
                mesh: CUBE,
                material: 1,
                transform: place(rgb(x, 3.0, -5.0 * k as f64), rgb(0.8, 6.0, 0.8)),
            });
        }
    }
    instances.push(Instance { mesh: CUBE, material: 2, transform: place(rgb(0.0, 4.0, -70.0), rgb(14.0, 8.0, 0.5)) });
    let c2 = 12.0 / (p.radius * p.radius);
    let lights = (0..p.lights)
        .map(|i| {
            let pos = rgb(rng.range(-6.5, 6.5), rng.range(0.2, 6.0), rng.range(-69.0, 8.0));
            random_light(&mut rng, "", i, pos, Attenuation::new(1.0, 0.0, c2), 0.25, p.radius)
        })
        .collect();
    Scene {
        meshes: meshes(),
        materials,
        instances,
        lights,
        images: Vec::new(),
        ambient: rgb(0.02, 0.02, 0.02),
        background: rgb(0.01, 0.01, 0.015),
        camera: Camera {
            eye: rgb(1.2, 2.2, 12.0),
            target: rgb(-0.5, 2.4, -30.0),
            up: DVec3::Y,
            projection: Projection::Perspective { fovy: 55f64.to_radians(), near: 0.1, far: 200.0 },
            view: None,
        },
    }
}

/// Parameters of the `sphere` scene.
#[derive(Clone, Copy, Debug)]
pub struct SphereParams {
    /// Point lights on the sphere.
    pub lights: usize,
    /// Their colours and jitter (the same seed gives the same scene).
    pub seed: u64,
    /// Which frame of the camera's turn to show (0 = looking down −Z).
    pub frame: u64,
    /// Each light's range (Bevy's 0.3; the benchmark's fixed density shrinks it as N grows).
    pub range: f64,
}

impl Default for SphereParams {
    fn default() -> Self {
        SphereParams { lights: 100_000, seed: 1, frame: 0, range: 0.3 }
    }
}

/// Sphere radius of the `sphere` scene; the lights sit 0.1 inside it.
pub const SPHERE_RADIUS: f64 = 50.0;

/// Bevy's `many_lights` stress test (examples/stress_tests/many_lights.rs),
/// rebuilt: the camera at the origin inside an inward-facing white matte
/// sphere of radius 50, N point lights of range 0.3 on a Fibonacci spiral
/// (Bevy's ε = 0.36 lattice) at radius 49.9, a pink 5-unit cube at (0, 50, 0),
/// a 45° vertical field of view. The camera turns about Z then X by
/// 0.15 rad/s per frame as Bevy's does, at 60 frames per second.
pub fn sphere_lights(p: SphereParams) -> Scene {
    let mut rng = Rng::new(p.seed);
    let rgb = DVec3::new;
    let golden_ratio = 0.5 * (1.0 + 5f64.sqrt());
    const EPSILON: f64 = 0.36;
    let n = p.lights;
    let lights = (0..n)
        .map(|i| {
            let theta = std::f64::consts::TAU * (i as f64 / golden_ratio);
            let denom = (n as f64 - 1.0 + 2.0 * EPSILON).max(1e-9);
            let phi = (1.0 - 2.0 * (i as f64 + EPSILON) / denom).clamp(-1.0, 1.0).acos();
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            let pos = rgb(ct * sp, st * sp, cp) * (SPHERE_RADIUS - 0.1);
            // HSL(h, 1, 0.5) is the pure hue.
            let color = hue(rng.f64());
            let mut l = Light::point(&format!("light {i}"), pos, color, Attenuation::new(1.0, 0.0, 0.0));
            l.ambient = DVec3::ZERO;
            l.with_range(Some(p.range))
        })
        .collect();
    // Deep pink (255, 20, 147) in linear RGB.
    let pink = rgb(1.0, 0.0070, 0.2918);
    let materials = vec![
        Material::new("white matte", rgb(1.0, 1.0, 1.0), rgb(0.0, 0.0, 0.0), 1.0),
        Material::new("deep pink", pink, rgb(0.2, 0.2, 0.2), 16.0),
    ];
    let instances = vec![
        Instance { mesh: SPHERE, material: 0, transform: place(DVec3::ZERO, DVec3::splat(SPHERE_RADIUS)) },
        Instance { mesh: CUBE, material: 1, transform: place(rgb(0.0, SPHERE_RADIUS, 0.0), DVec3::splat(5.0)) },
    ];
    Scene {
        // Faces within 0.03 of the radius (128 × 64 cells): the lights at 49.9 stay in front of them.
        meshes: vec![plane(), cube(), sphere(128, 64)],
        materials,
        instances,
        lights,
        images: Vec::new(),
        ambient: rgb(0.02, 0.02, 0.02),
        background: rgb(0.0, 0.0, 0.0),
        camera: sphere_camera(p.frame),
    }
}

/// The `sphere` scene's camera at `frame` of its turn (0.15 rad/s about Z then X, 60 frames a second).
pub fn sphere_camera(frame: u64) -> Camera {
    let delta = 0.15 / 60.0;
    let step = DQuat::from_rotation_x(delta) * DQuat::from_rotation_z(delta);
    let mut rot = DQuat::IDENTITY;
    for _ in 0..frame {
        rot = (step * rot).normalize();
    }
    Camera {
        eye: DVec3::ZERO,
        target: rot * DVec3::new(0.0, 0.0, -1.0),
        up: rot * DVec3::Y,
        projection: Projection::Perspective { fovy: 45f64.to_radians(), near: 0.1, far: 200.0 },
        view: None,
    }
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
        scene.lights.push(random_light(&mut rng, "added ", i, pos, att, 0.25, radius));
    }
}
