//! Property tests over random scenes, lights and cameras (proptest): no NaN
//! or Inf reaches the output, the frame stays within the f64 reference's
//! bound, and tiled lighting equals brute force within the cutoff's bound
//! (ε · max(K_a + K_d + K_s) per point/spot light, plus 1e-5 relative for
//! the f32 sums). Values are drawn from ranges that include the degenerate
//! ones (c = 0, zero-width and 90° cones, shininess 0 and 10⁶, tiny ranges,
//! lights on the surface). Failing cases are kept by proptest in
//! tests/properties.proptest-regressions and replayed first.

mod common;

use std::sync::{Mutex, OnceLock};

use common::gpu;
use glam::DVec3;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};
use tilelight::headless::Offscreen;
use tilelight::low_level::reference::{compare, shade_gbuffer};
use tilelight::scene::*;
use tilelight::{builtin, HdrImage, LightingMode, RenderSettings, Renderer};

const W: u32 = 48;
const H: u32 = 27;

#[derive(Clone, Debug)]
struct LightSpec {
    kind: u8,
    position: (f64, f64, f64),
    colour: (f64, f64, f64),
    ambient: f64,
    attenuation: (f64, f64, f64),
    range: Option<f64>,
    cone: (f64, f64),
    aim: (f64, f64),
}

#[derive(Clone, Debug)]
struct SceneSpec {
    lights: Vec<LightSpec>,
    shininess: Vec<f64>,
    eye: (f64, f64, f64),
    target: (f64, f64, f64),
    ortho: bool,
    near: f64,
    tile: u32,
}

fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.0..2.0, Just(1e-6)]
}

fn light() -> impl Strategy<Value = LightSpec> {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let cone = prop_oneof![
        Just((0.0, 0.0)),
        Just((half_pi, half_pi)),
        (0.0..half_pi).prop_map(|a| (a, a)),
        (0.0..1.2f64, 0.0..0.4f64).prop_map(move |(a, b)| (a, (a + b).min(half_pi))),
        Just((0.0, 1e-3)),
    ];
    (
        0u8..3,
        (-7.0..7.0, prop_oneof![Just(0.0), -0.5..5.0], -6.0..6.0),
        (0.0..2.0, 0.0..2.0, 0.0..2.0),
        prop_oneof![Just(0.0), 0.0..0.1],
        (coefficient(), coefficient(), coefficient()),
        prop_oneof![Just(None), (1e-3..10.0).prop_map(Some)],
        cone,
        (-1.0..1.0, -1.0..1.0),
    )
        .prop_map(|(kind, position, colour, ambient, attenuation, range, cone, aim)| LightSpec {
            kind,
            position,
            colour,
            ambient,
            attenuation,
            range,
            cone,
            aim,
        })
}

fn scene_spec() -> impl Strategy<Value = SceneSpec> {
    (
        prop::collection::vec(light(), 0..12),
        prop::collection::vec(prop_oneof![Just(0.0), Just(1e-6), 1.0..200.0, Just(1e4), Just(1e6)], 6),
        (-14.0..14.0, 0.3..12.0, -14.0..14.0),
        (-2.0..2.0, 0.0..1.5, -2.0..2.0),
        any::<bool>(),
        prop_oneof![Just(1e-3), 0.01..0.5],
        prop_oneof![Just(8u32), Just(16), Just(32)],
    )
        .prop_map(|(lights, shininess, eye, target, ortho, near, tile)| SceneSpec {
            lights,
            shininess,
            eye,
            target,
            ortho,
            near,
            tile,
        })
}

fn v3(t: (f64, f64, f64)) -> DVec3 {
    DVec3::new(t.0, t.1, t.2)
}

fn build(spec: &SceneSpec) -> Scene {
    let mut scene = builtin::lab();
    for (m, n) in scene.materials.iter_mut().zip(&spec.shininess) {
        m.shininess = *n;
    }
    scene.lights.truncate(1);
    for (i, l) in spec.lights.iter().enumerate() {
        let pos = v3(l.position);
        let colour = v3(l.colour);
        let att = Attenuation::new(l.attenuation.0, l.attenuation.1, l.attenuation.2);
        let mut light = match l.kind {
            0 => Light::directional(
                &format!("d{i}"),
                DVec3::new(l.aim.0, -1.0, l.aim.1),
                colour * 0.02,
                colour * 0.2,
                colour * 0.2,
            ),
            1 => Light::point(&format!("p{i}"), pos, colour, att).with_range(l.range),
            _ => {
                Light::spot(&format!("s{i}"), pos, DVec3::new(l.aim.0, -1.0, l.aim.1), colour, att, l.cone.0, l.cone.1)
                    .with_range(l.range)
            }
        };
        light.ambient = DVec3::splat(l.ambient);
        scene.lights.push(light);
    }
    scene.camera.eye = v3(spec.eye);
    scene.camera.target = v3(spec.target);
    scene.camera.projection = if spec.ortho {
        Projection::Orthographic { height: 12.0, near: spec.near, far: 100.0 }
    } else {
        Projection::Perspective { fovy: 0.8, near: spec.near, far: 100.0 }
    };
    scene
}

/// One tiled and one brute-force renderer for the whole run (pipelines compiled once).
fn renderers() -> &'static Mutex<(Renderer, Renderer, Offscreen)> {
    static R: OnceLock<Mutex<(Renderer, Renderer, Offscreen)>> = OnceLock::new();
    R.get_or_init(|| {
        let ctx = gpu();
        let brute = RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() };
        Mutex::new((
            Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap(),
            Renderer::new(&ctx.device, &ctx.queue, brute).unwrap(),
            Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb),
        ))
    })
}

fn frame(r: &mut Renderer, scene: &Scene, target: &Offscreen) -> HdrImage {
    r.load_scene(scene).unwrap();
    r.render(scene, &target.target()).unwrap();
    r.read_hdr().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 48,
        max_shrink_iters: 64,
        // The same 48 cases on every run, so CI cannot turn red by chance; set
        // PROPTEST_RNG_SEED=N to explore others (failures land in the regressions file).
        rng_seed: RngSeed::Fixed(
            std::env::var("PROPTEST_RNG_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(20_261_214),
        ),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/properties.proptest-regressions"
        )))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_scenes_stay_finite_bounded_and_tiled_equals_brute(spec in scene_spec()) {
        let scene = build(&spec);
        prop_assume!(scene.validate().is_ok());
        let mut guard = renderers().lock().unwrap_or_else(|e| e.into_inner());
        let (tiled, brute, target) = &mut *guard;
        tiled.settings.tile_size = spec.tile;
        let t = frame(tiled, &scene, target);
        let png = target.read_rgba8(&gpu().device, &gpu().queue).unwrap();
        prop_assert!(t.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "a non-finite HDR pixel");
        prop_assert!(png.pixels().all(|p| p[3] == 255), "the PNG has holes");
        let gb = tiled.read_gbuffer().unwrap();
        let cutoff = if tiled.last_frame().unwrap().lighting == LightingMode::Tiled { tiled.settings.cutoff } else { 0.0 };
        let reference = shade_gbuffer(&scene, tiled.last_view_lights(), tiled.settings.specular, &gb, cutoff);
        let stats = compare(&reference, &t, scene.background);
        prop_assert_eq!(stats.non_finite, 0);
        prop_assert_eq!(stats.background_mismatch, 0);
        prop_assert!(stats.max_bound_ratio <= 1.0, "error/bound {:.3} at pixel {}", stats.max_bound_ratio, stats.worst_pixel);
        let b = frame(brute, &scene, target);
        let n_local = tiled.last_view_lights().local.len() as f64;
        for (i, (p, q)) in t.pixels.iter().zip(&b.pixels).enumerate() {
            let Some(mi) = gb.material(i) else { continue };
            let m = &scene.materials[mi];
            let k = (m.ka() + m.diffuse + m.specular).max_element();
            for c in 0..3 {
                let allowed = cutoff * k * n_local + 1e-5 * (q[c] as f64).abs() + 1e-7;
                let err = (p[c] as f64 - q[c] as f64).abs();
                prop_assert!(err <= allowed, "pixel {}: tiled {} vs brute {} (allowed {:.3e})", i, p[c], q[c], allowed);
            }
        }
    }
}
