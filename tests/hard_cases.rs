//! The hard-case suite: each test renders one numerically hard scene, checks
//! that every output pixel is finite and that the frame matches the f64
//! reference (src/reference.rs, shading the G-buffer the GPU wrote) under
//! the bound stated on the test; "bound: reference" is docs/lighting.md's
//! per-pixel bound (rounding, pow, cone width, branch terms, cutoff).
//! Measured figures are in docs/hard-cases.md's table. The last tests are
//! the cases users of other engines reported (playcanvas#4861, #7923,
//! Castor3D#633).

mod common;

use common::{assert_matches, gpu, render, Rendered};
use glam::{DMat4, DVec3};
use tilelight::builtin::{self, Rng};
use tilelight::headless::Offscreen;
use tilelight::low_level::reference::{compare, shade_gbuffer};
use tilelight::scene::*;
use tilelight::settings::LightTransform;
use tilelight::{Error, LightingMode, RenderSettings, Renderer};

fn settings() -> RenderSettings {
    RenderSettings::default()
}

fn brute() -> RenderSettings {
    RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() }
}

/// Renders and asserts finite + within the reference bound; `min_covered` pixels of geometry at least.
fn case(name: &str, scene: &Scene, s: RenderSettings, w: u32, h: u32, min_covered: usize) -> Rendered {
    let r = render(scene, s, w, h);
    assert!(r.hdr.pixels.iter().all(|p| p.iter().all(|c| c.is_finite())), "{name}: a pixel is not finite");
    assert_matches(&format!("hard case: {name} ({w}×{h})"), &r, min_covered);
    r
}

/// The lab moved by `o` (instances, lights, camera): the same picture, in other coordinates.
fn translated(mut s: Scene, o: DVec3) -> Scene {
    for inst in &mut s.instances {
        inst.transform = DMat4::from_translation(o) * inst.transform;
    }
    for l in &mut s.lights {
        if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &mut l.kind {
            *position += o;
        }
    }
    s.camera.eye += o;
    s.camera.target += o;
    s
}

fn max_abs_diff(a: &tilelight::HdrImage, b: &tilelight::HdrImage) -> f64 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() as f64))
        .fold(0.0, f64::max)
}

fn top_down(height: f64) -> Camera {
    Camera {
        eye: DVec3::new(0.0, 10.0, 0.0),
        target: DVec3::ZERO,
        up: DVec3::NEG_Z,
        projection: Projection::Orthographic { height, near: 0.1, far: 100.0 },
        view: None,
    }
}

fn set_spots(scene: &mut Scene, inner: f64, outer: f64) {
    for l in &mut scene.lights {
        if let LightKind::Spot { inner: i, outer: o, .. } = &mut l.kind {
            *i = inner;
            *o = outer;
        }
    }
}

fn set_shininess(scene: &mut Scene, n: f64) {
    for m in &mut scene.materials {
        m.shininess = n;
    }
}

// ---- position and depth precision ----

/// Bound: reference; and the HDR image within 1e-5 of the lab at the origin
/// (the lights turned into view space on the GPU relative to the camera —
/// in f64, or in f32 pairs as a device without SHADER_F64 does — and the
/// instances in f64 on the CPU: the f32 view-space values barely change).
#[test]
fn scene_a_million_units_from_the_origin() {
    let (w, h) = (160, 90);
    let pairs = RenderSettings { light_transform: LightTransform::F32Pairs, ..settings() };
    for s in [settings(), pairs] {
        let near = case("lab at the origin", &builtin::lab(), s, w, h, w as usize * h as usize / 2);
        for o in [DVec3::new(1e6, 0.0, 0.0), DVec3::new(-6e5, 3e5, 7.4e5), DVec3::splat(1e7)] {
            let name = format!("lab moved by {o:?}, {:?} transform", s.light_transform);
            let far = case(&name, &translated(builtin::lab(), o), s, w, h, 7000);
            let diff = max_abs_diff(&far.hdr, &near.hdr);
            println!("hard case: {name}: max |far − origin| = {diff:.2e}");
            assert!(diff <= 1e-5, "{name}: differs from the lab at the origin by {diff:.2e}");
        }
    }
}

/// Bound: reference.
#[test]
fn near_far_ratio_of_a_billion() {
    let mut scene = builtin::lab();
    scene.camera.projection = Projection::Perspective { fovy: 45f64.to_radians(), near: 1e-3, far: 1e6 };
    case("near 1e-3, far 1e6", &scene, settings(), 160, 90, 7000);
    scene.camera.projection = Projection::Perspective { fovy: 45f64.to_radians(), near: 1e-3, far: f64::INFINITY };
    case("near 1e-3, infinite far", &scene, settings(), 96, 54, 2500);
}

// ---- sums and ranges ----

/// 10⁵ lights within 1 cm of each other over the floor, all summed at the
/// pixels below (one tile lists all of them). Bound: reference — its per-light
/// 2⁻¹⁶ also covers the f32 sum of 10⁵ terms here. Before the light loops
/// shaded eight lights per iteration, llvmpipe's 65,535-iteration loop limit
/// silently dropped the last 34,464 lights (33.5 instead of 51.1).
#[test]
fn a_hundred_thousand_lights_at_one_pixel() {
    let mut scene = builtin::lab();
    scene.lights.clear();
    scene.camera = top_down(2.0);
    let mut rng = Rng::new(5);
    let n = 100_000;
    for i in 0..n {
        let p = DVec3::new(rng.range(-0.005, 0.005), rng.range(0.3, 0.31), rng.range(-0.005, 0.005));
        let l = Light::point(&format!("l{i}"), p, DVec3::splat(1e-3), Attenuation::new(1.0, 0.0, 1.0));
        scene.lights.push(l.with_range(Some(1.0)));
    }
    let (w, h) = (16, 16);
    let ctx = gpu();
    let s = settings();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, s).unwrap();
    r.load_scene(&scene).unwrap();
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let info = r.render(&scene, &target.target()).unwrap();
    let hdr = r.read_hdr().unwrap();
    let gb = r.read_gbuffer().unwrap();
    let reference = shade_gbuffer(&scene, r.last_view_lights(), s.specular, &gb, s.cutoff);
    let stats = compare(&reference, &hdr, scene.background);
    let centre = hdr.pixels[(h / 2 * w + w / 2) as usize];
    // The first frame's lists overflow their initial buffers: the overflow path shades it.
    let totals = r.read_list_totals().unwrap();
    println!(
        "hard case: 10^5 lights at one pixel ({w}×{h}, {} batch(es)): {} list entries (overflowed: {}), centre \
         {centre:?}, max abs error {:.3e}, max error/bound {:.3}",
        info.batches, totals.list_entries, totals.overflowed, stats.max_abs, stats.max_bound_ratio
    );
    assert_eq!(stats.non_finite, 0);
    assert!(centre[0] > 50.0, "the 10^5 lights must all reach the centre: {centre:?}");
    assert!(stats.max_bound_ratio <= 1.0, "error/bound {:.3}", stats.max_bound_ratio);
    // The same in brute force: one loop over every light (llvmpipe's loop limit, see MAX_LIGHTS_PER_PASS).
    let b = render(&scene, brute(), w, h);
    let bc = b.hdr.pixels[(h / 2 * w + w / 2) as usize];
    assert!((bc[0] - centre[0]).abs() <= 1e-5 * centre[0], "brute force {bc:?} vs tiled {centre:?}");
}

/// Past what one pass can loop over, brute force is refused by name rather than dropping lights.
#[test]
fn too_many_lights_for_one_pass_is_a_named_error() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let n = tilelight::low_level::passes::lighting::MAX_LIGHTS_PER_PASS as usize + 1;
    let l = Light::point("many", DVec3::new(0.0, 1.0, 0.0), DVec3::splat(1e-6), Attenuation::new(1.0, 0.0, 1.0));
    scene.lights.resize(n + 1, l);
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, brute()).unwrap();
    r.load_scene(&scene).unwrap();
    let t = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba8UnormSrgb);
    let e = r.render(&scene, &t.target()).unwrap_err();
    println!("{n} lights, brute force: {e}");
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
}

/// Intensities near f32's limit: a single light of 10³⁷ renders finite and
/// within the (relative) reference bound, and its PNG is white, not NaN's
/// black; lights whose sum could pass f32::MAX / 4 are rejected by
/// validation (not clamped), naming the field.
#[test]
fn intensities_near_the_f32_limit() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let mut l = Light::point("huge", DVec3::new(0.0, 2.0, 2.0), DVec3::splat(1e37), Attenuation::new(1.0, 0.0, 0.1));
    l.specular = DVec3::splat(1e37);
    scene.lights.push(l);
    let r = case("one light of 1e37", &scene, settings(), 96, 54, 2500);
    let brightest = (0..r.hdr.pixels.len()).max_by(|&a, &b| r.hdr.pixels[a][0].total_cmp(&r.hdr.pixels[b][0])).unwrap();
    assert!(r.hdr.pixels[brightest][0] > 1e35);
    assert_eq!(r.png.as_raw()[brightest * 4..brightest * 4 + 3], [255, 255, 255], "a huge value must tonemap to white");
    for i in 0..5 {
        let mut l = scene.lights[1].clone();
        l.name = format!("huge {i}");
        scene.lights.push(l);
    }
    let err = scene.validate().unwrap_err();
    println!("six lights of 1e37: {err}");
    assert_eq!((err.object.as_str(), err.field), ("scene", "lights"));
    let ctx = gpu();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings()).unwrap();
    assert!(matches!(renderer.load_scene(&scene), Err(Error::Scene(_))));
}

/// A range below f32's smallest normal would upload 1/R = ∞: rejected, naming the light and field.
#[test]
fn range_below_the_smallest_f32_normal_is_rejected() {
    let mut scene = builtin::lab();
    scene.lights[1] = scene.lights[1].clone().with_range(Some(1e-39));
    let err = scene.validate().unwrap_err();
    println!("range 1e-39: {err}");
    assert_eq!((err.object.as_str(), err.field), ("light 1 \"red\"", "range"));
    // The smallest normal itself is fine (the light then reaches nothing visible).
    scene.lights[1] = scene.lights[1].clone().with_range(Some(f32::MIN_POSITIVE as f64));
    case("range = f32::MIN_POSITIVE", &scene, settings(), 64, 36, 1000);
    // A light beyond 1e18 from the camera (f32 squares its distance) is rejected.
    let mut far = builtin::lab();
    if let LightKind::Point { position, .. } = &mut far.lights[2].kind {
        *position = DVec3::new(3e19, 0.0, 0.0);
    }
    assert_eq!(far.validate().unwrap_err().field, "position");
}

// ---- specular exponents and grazing angles ----

/// Bound: reference (n·2⁻²⁰ covers pow's error at n = 10⁶).
#[test]
fn shininess_zero() {
    let mut scene = builtin::lab();
    set_shininess(&mut scene, 0.0);
    case("shininess 0", &scene, settings(), 96, 54, 2500);
}

#[test]
fn shininess_one_millionth() {
    let mut scene = builtin::lab();
    set_shininess(&mut scene, 1e-6);
    case("shininess 1e-6", &scene, settings(), 96, 54, 2500);
}

#[test]
fn shininess_a_million() {
    let mut scene = builtin::lab();
    set_shininess(&mut scene, 1e6);
    case("shininess 1e6", &scene, settings(), 96, 54, 2500);
}

/// N·L ≈ 0: a sun 10⁻⁷ rad above the floor's horizon and a point light lying
/// in the floor's plane. Bound: reference, whose branch term covers the
/// specular gate where f32 and f64 disagree on the sign of N·L.
#[test]
fn grazing_light() {
    let mut scene = builtin::lab();
    scene.lights[0] = Light::directional(
        "grazing sun",
        DVec3::new(1.0, -1e-7, 0.3),
        DVec3::splat(0.02),
        DVec3::splat(0.8),
        DVec3::splat(0.8),
    );
    scene.lights.push(Light::point(
        "in the floor",
        DVec3::new(0.3, 0.0, 3.0),
        DVec3::splat(2.0),
        Attenuation::new(1.0, 0.5, 0.5),
    ));
    case("grazing light (N·L ≈ 0)", &scene, settings(), 96, 54, 2500);
}

/// The eye 5 cm above an 18 m floor, looking along it: V·N ≈ 0 over most of the floor.
#[test]
fn grazing_view() {
    let mut scene = builtin::lab();
    scene.camera.eye = DVec3::new(0.0, 0.05, 11.0);
    scene.camera.target = DVec3::new(0.0, 0.05, 0.0);
    case("grazing view (N·V ≈ 0)", &scene, settings(), 160, 90, 1000);
}

// ---- where lights sit ----

/// Point lights on every tile corner of a top-down orthographic view (centres
/// project exactly onto corners). Bound: reference; and tiled = brute force
/// within ε · K per light cut at the pixel (the cutoff's stated bound).
#[test]
fn lights_exactly_on_tile_corners() {
    let (w, h) = (128u32, 96u32);
    let scene = corner_scene(w, h);
    let tiled = case("lights on tile corners", &scene, settings(), w, h, w as usize * h as usize / 2);
    let b = case("lights on tile corners, brute force", &scene, brute(), w, h, w as usize * h as usize / 2);
    let k = scene.materials.iter().map(|m| (m.ka() + m.diffuse + m.specular).max_element()).fold(0.0, f64::max);
    let allowed = settings().cutoff * k * scene.lights.len() as f64 + 1e-6;
    let diff = max_abs_diff(&tiled.hdr, &b.hdr);
    println!("hard case: tile corners: max |tiled − brute| {diff:.2e} (allowed {allowed:.2e})");
    assert!(diff <= allowed);
}

fn corner_scene(w: u32, h: u32) -> Scene {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    scene.camera = top_down(12.0);
    let px = 12.0 / h as f64;
    for ty in 0..=h / 16 {
        for tx in 0..=w / 16 {
            let x = (tx * 16) as f64 * px - 0.5 * w as f64 * px;
            let z = (ty * 16) as f64 * px - 0.5 * h as f64 * px;
            let l = Light::point(
                &format!("corner {tx},{ty}"),
                DVec3::new(x, 0.05, z),
                DVec3::splat(0.8),
                Attenuation::new(1.0, 0.0, 4.0),
            );
            scene.lights.push(l.with_range(Some(0.4)));
        }
    }
    scene
}

/// A light exactly on the near plane (and one straddling it with its range), and lights behind the camera.
#[test]
fn light_on_the_near_plane_and_behind_the_camera() {
    let mut scene = builtin::lab();
    let cam = scene.camera;
    let forward = (cam.target - cam.eye).normalize();
    let near = 0.1;
    scene.lights.push(Light::point(
        "on the near plane",
        cam.eye + forward * near,
        DVec3::splat(1.5),
        Attenuation::new(1.0, 0.1, 0.05),
    ));
    scene.lights.push(
        Light::point(
            "straddling",
            cam.eye + forward * near + DVec3::X * 0.5,
            DVec3::splat(1.0),
            Attenuation::new(1.0, 0.0, 0.2),
        )
        .with_range(Some(6.0)),
    );
    scene.lights.push(Light::point(
        "behind",
        cam.eye - forward * 2.0,
        DVec3::splat(1.0),
        Attenuation::new(1.0, 0.05, 0.01),
    ));
    case("light on the near plane / behind the camera", &scene, settings(), 96, 54, 2500);
}

/// d = 0 exactly with c0 = c1 = c2 = 0: the camera's view space is the world
/// (eye at the origin looking down −Z), so a light placed at a pixel's
/// G-buffer position sits exactly on that pixel's surface point, in f32 and f64.
#[test]
fn zero_attenuation_at_zero_distance() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    scene.instances.truncate(1);
    scene.instances[0].transform =
        DMat4::from_translation(DVec3::new(0.0, -1.0, -4.0)) * DMat4::from_scale(DVec3::new(18.0, 1.0, 18.0));
    scene.camera = Camera {
        eye: DVec3::ZERO,
        target: DVec3::NEG_Z,
        up: DVec3::Y,
        projection: Projection::Perspective { fovy: 1.0, near: 0.1, far: 100.0 },
        view: None,
    };
    assert_eq!(scene.camera.view_matrix(), DMat4::IDENTITY);
    let (w, h) = (64, 36);
    let first = render(&scene, settings(), w, h);
    let i = (30 * w + 32) as usize;
    let p = glam::Vec3::from(first.gbuffer.position(i)).as_dvec3();
    scene.lights.push(Light::point("on the pixel", p, DVec3::splat(0.5), Attenuation::new(0.0, 0.0, 0.0)));
    let r = case("c0 = c1 = c2 = 0 at d = 0", &scene, settings(), w, h, 500);
    assert_eq!(r.gbuffer.position(i), first.gbuffer.position(i));
    println!("hard case: d = 0 pixel {:?}", r.hdr.pixels[i]);
}

// ---- cones ----

/// inner = outer = 90°: a hemisphere with a hard edge. Bound: reference.
#[test]
fn spot_cone_of_ninety_degrees() {
    let mut scene = builtin::lab();
    set_spots(&mut scene, std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    case("spot 90°/90°", &scene, settings(), 96, 54, 2500);
    set_spots(&mut scene, 0.2, std::f64::consts::FRAC_PI_2);
    case("spot 0.2/90°", &scene, settings(), 96, 54, 2500);
}

#[test]
fn spot_inner_equals_outer() {
    let mut scene = builtin::lab();
    set_spots(&mut scene, 0.3, 0.3);
    case("spot inner = outer = 0.3", &scene, settings(), 96, 54, 2500);
}

/// φ_outer = 2 mrad (cos φ = 1 − 2·10⁻⁶, distinct from 1 in f32), inner 1 mrad,
/// seen from close by: the spot must light a disc and nothing outside.
/// Bound: reference (its 2⁻²²/(cos φ_i − cos φ_o) term is 0.16 relative here).
#[test]
fn genuinely_narrow_cone() {
    let mut scene = builtin::lab();
    scene.lights.clear();
    let (inner, outer) = (1e-3f64, 2e-3f64);
    assert!((outer.cos() as f32) < 1.0 && (inner.cos() as f32) > (outer.cos() as f32));
    scene.lights.push(Light::spot(
        "narrow",
        DVec3::new(0.0, 2.0, 0.0),
        DVec3::NEG_Y,
        DVec3::splat(1.0),
        Attenuation::NONE,
        inner,
        outer,
    ));
    scene.camera = top_down(0.016); // 4 mm each side of the spot's 4 mm-radius disc
    let (w, h) = (64, 64);
    let r = case("narrow cone 1/2 mrad", &scene, settings(), w, h, 4000);
    let centre = r.hdr.pixels[(32 * w + 32) as usize];
    let corner = r.hdr.pixels[0];
    println!("hard case: narrow cone centre {centre:?}, corner {corner:?}");
    assert!(centre[0] > 0.3 && corner[0] < 0.05, "a 2 mrad cone must light its disc only");
}

// ---- geometry ----

/// Normals: missing, zero-length (repaired from the faces), and back-facing (two-sided shading).
#[test]
fn missing_zero_and_back_facing_normals() {
    for (name, normals) in [
        ("missing normals", None),
        ("zero normals", Some(vec![[0.0f32; 3]; 4])),
        ("back-facing normals", Some(vec![[0.0f32, -1.0, 0.0]; 4])),
    ] {
        let mut scene = builtin::lab();
        scene.meshes[0].normals = normals;
        case(name, &scene, settings(), 96, 54, 2500);
    }
}

/// Degenerate triangles (repeated indices, collinear vertices, a sliver) among
/// good ones, and a mesh of zero area: nothing drawn from them, nothing breaks.
#[test]
fn degenerate_triangles_and_zero_area_meshes() {
    let mut scene = builtin::lab();
    let plane = &mut scene.meshes[0];
    plane.positions.extend_from_slice(&[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0], [0.3, 0.0, 1e-30]]);
    plane.normals.as_mut().unwrap().extend_from_slice(&[[0.0, 0.0, 0.0]; 4]);
    plane.indices.extend_from_slice(&[4, 4, 4, 4, 5, 6, 4, 5, 7, 0, 0, 1]);
    scene.meshes.push(Mesh {
        name: "zero area".into(),
        positions: vec![[0.5, 0.5, 0.5]; 6],
        normals: None,
        indices: vec![0, 1, 2, 3, 4, 5],
        ..Default::default()
    });
    let mesh = scene.meshes.len() - 1;
    scene.instances.push(Instance { mesh, material: 1, transform: DMat4::from_translation(DVec3::new(0.0, 1.0, 3.0)) });
    case("degenerate triangles, zero-area mesh", &scene, settings(), 96, 54, 2500);
    // Only the zero-area mesh: the background everywhere.
    scene.instances = vec![scene.instances.pop().unwrap()];
    let r = render(&scene, settings(), 32, 18);
    assert_eq!(r.stats.pixels, 0, "a zero-area mesh covered pixels");
    assert_eq!(r.stats.background_mismatch + r.stats.non_finite, 0);
}

// ---- target sizes ----

#[test]
fn target_one_by_one() {
    case("1×1", &builtin::lab(), settings(), 1, 1, 1);
}

#[test]
fn target_1921_by_1081() {
    let mut scene = builtin::lab();
    scene.lights.truncate(3);
    case("1921×1081", &scene, settings(), 1921, 1081, 1921 * 1081 / 2);
}

/// Extreme aspect ratios, seen top-down and orthographic so the one row (column) lies on the floor.
#[test]
fn target_8193_by_1() {
    let mut scene = builtin::lab();
    scene.camera = top_down(0.002);
    case("8193×1", &scene, settings(), 8193, 1, 8193);
    scene.camera = top_down(16.0);
    case("1×4097", &scene, settings(), 1, 4097, 4097);
}

/// Sizes the device cannot hold are named errors before any GPU work.
#[test]
fn bad_targets_are_named_errors() {
    let ctx = gpu();
    let limits = ctx.device.limits();
    let max = limits.max_texture_dimension_2d;
    for (w, h, needle) in [
        (0, 720, "zero side"),
        (1280, 0, "zero side"),
        (max + 1, 720, "max_texture_dimension_2d"),
        (20000, 20000, "max_texture_dimension_2d"),
        (max, max, "max_buffer_size"),
    ] {
        let e = tilelight::check_target_size(&limits, w, h, &[16]).unwrap_err();
        println!("{w}×{h}: {e}");
        assert!(matches!(e, Error::Target(_)) && e.to_string().contains(needle), "{w}×{h}: {e}");
        let e = Offscreen::try_new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb).err().expect("must fail");
        assert!(e.to_string().contains(needle), "Offscreen {w}×{h}: {e}");
    }
    // The CLI: a named error and no file, not a 1-pixel PNG or a panic inside wgpu.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("hard_cases_cli");
    std::fs::create_dir_all(&dir).unwrap();
    for (w, h, needle) in [("0", "4", "zero side"), ("16385", "4", "max_texture_dimension_2d")] {
        let out = dir.join(format!("{w}x{h}.png"));
        let _ = std::fs::remove_file(&out);
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_tilelight"))
            .args(["render", "--scene", "lab", "--width", w, "--height", h, "--out"])
            .arg(&out)
            .env("RUST_BACKTRACE", "0")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && stderr.contains(needle), "render --width {w}: {stderr}");
        assert!(!stderr.contains("panicked"), "render --width {w} panicked: {stderr}");
        assert!(!out.exists(), "render --width {w} wrote a file");
    }
    // Tile bounds past the storage-binding limit: a small limit makes a legal size fail by name.
    let small = wgpu::Limits { max_storage_buffer_binding_size: 1 << 16, ..limits.clone() };
    let e = tilelight::check_target_size(&small, 1280, 720, &[8]).unwrap_err();
    assert!(e.to_string().contains("tile bounds"), "{e}");
    assert!(tilelight::check_target_size(&small, 1280, 720, &[32]).is_ok());
    // The renderer checks a host's target the same way.
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings { tile_size: 8, ..Default::default() }).unwrap();
    let scene = builtin::lab();
    r.load_scene(&scene).unwrap();
    let t = Offscreen::new(&ctx.device, 64, 36, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut target = t.target();
    target.width = 0;
    assert!(matches!(r.render(&scene, &target), Err(Error::Target(_))));
}

/// A pipeline whose creation wgpu reports an error for is not cached: the
/// next prepare tries again (and succeeds with a good shader).
#[test]
fn a_failed_pipeline_is_not_cached() {
    use tilelight::low_level::passes::PipelineCache;
    let ctx = gpu();
    let device = &ctx.device;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("test"),
        bind_group_layouts: &[],
        immediate_size: 0,
    });
    let make = |src: &str| {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("test shader"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        Ok(device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("test pipeline"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        }))
    };
    let mut cache: PipelineCache<u32, wgpu::ComputePipeline> = PipelineCache::default();
    let bad = cache
        .prepare(device, "test pipeline", 7, || make("@compute @workgroup_size(1) fn main() { let x: u32 = 1.5; }"));
    println!("bad shader: {:?}", bad.as_ref().err());
    assert!(matches!(bad, Err(Error::Gpu { .. })), "a bad shader must be an error");
    assert!(!cache.contains(&7) && cache.is_empty(), "a failed pipeline was cached");
    assert!(cache.prepare(device, "test pipeline", 7, || make("@compute @workgroup_size(1) fn main() {}")).unwrap());
    assert!(cache.contains(&7));
    assert!(!cache.prepare(device, "test pipeline", 7, || unreachable!()).unwrap(), "a good pipeline is cached");
}

// ---- light counts ----

/// One light covering the whole screen (c = 0, no range: it reaches everywhere whatever ε), no lights, only directional.
#[test]
fn whole_screen_light_no_lights_only_directional() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    scene.lights.push(Light::point(
        "everywhere",
        DVec3::new(0.0, 3.0, 0.0),
        DVec3::splat(0.3),
        Attenuation::new(0.0, 0.0, 0.0),
    ));
    case("one light covering the screen", &scene, settings(), 96, 54, 2500);
    scene.lights.truncate(1);
    case("only directional", &scene, settings(), 96, 54, 2500);
    scene.lights.clear();
    case("no lights", &scene, settings(), 17, 9, 60);
}

// ---- cases users of other engines reported ----

/// playcanvas#4861: a spot of inner = outer = 0 still lit. Here it gives no
/// direct light — the frame equals the same scene with the spot's diffuse
/// and specular set to 0 — while its ambient still applies.
#[test]
fn reported_zero_degree_spot_gives_no_direct_light() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    let mut spot =
        Light::spot("0°", DVec3::new(0.0, 3.0, 0.0), DVec3::NEG_Y, DVec3::splat(5.0), Attenuation::NONE, 0.0, 0.0);
    spot.ambient = DVec3::splat(0.2);
    scene.lights.push(spot);
    scene.camera = top_down(0.5); // the cone's axis meets the floor at the centre pixel
    let (w, h) = (33, 33);
    let r = case("spot 0°/0°", &scene, settings(), w, h, 1000);
    let mut dark = scene.clone();
    dark.lights[1].diffuse = DVec3::ZERO;
    dark.lights[1].specular = DVec3::ZERO;
    let d = render(&dark, settings(), w, h);
    assert_eq!(r.hdr.pixels, d.hdr.pixels, "a 0° spot lit something");
    let mut none = scene.clone();
    none.lights.truncate(1);
    let n = render(&none, settings(), w, h);
    let c = (16 * w + 16) as usize;
    assert!(r.hdr.pixels[c][0] > n.hdr.pixels[c][0] + 0.05, "the 0° spot's ambient must still apply");
}

/// playcanvas#7923: square gaps at tile corners. Lights centred on tile
/// corners, tiled against brute force with no cutoff: equal within 1e-5
/// relative at every pixel (no tile loses a light it touches).
#[test]
fn reported_tile_corners_leave_no_square_gaps() {
    let (w, h) = (128, 96);
    let scene = corner_scene(w, h);
    let s = RenderSettings { cutoff: 0.0, ..Default::default() };
    for tile in [8, 16, 32] {
        let t = render(&scene, RenderSettings { tile_size: tile, ..s }, w, h);
        let b = render(&scene, RenderSettings { lighting: LightingMode::BruteForce, ..s }, w, h);
        let mut worst = 0.0f64;
        for (i, (p, q)) in t.hdr.pixels.iter().zip(&b.hdr.pixels).enumerate() {
            for c in 0..3 {
                let rel = (p[c] - q[c]).abs() as f64 / (q[c].abs() as f64).max(1e-6);
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-5,
                    "tile {tile}: gap at pixel ({}, {}): tiled {} vs brute {}",
                    i % w as usize,
                    i / w as usize,
                    p[c],
                    q[c]
                );
            }
        }
        println!("reported case: tile corners, tile {tile}: max relative |tiled − brute| {worst:.2e}");
    }
}

/// Castor3D#633: flicker with 10,000 candles. 10,000 small lights along a
/// corridor: two frames of a still camera are bit-identical, and so is a
/// frame after the camera moved by 1 µm and back.
#[test]
fn reported_ten_thousand_candles_do_not_flicker() {
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    // A corridor: two walls along Z (flattened cubes) over the floor.
    for x in [-1.5, 1.5] {
        scene.instances.push(Instance {
            mesh: 1,
            material: 0,
            transform: DMat4::from_translation(DVec3::new(x, 1.5, 0.0)) * DMat4::from_scale(DVec3::new(0.1, 3.0, 18.0)),
        });
    }
    let mut rng = Rng::new(633);
    for i in 0..10_000 {
        let p = DVec3::new(rng.range(-1.3, 1.3), rng.range(0.1, 2.8), rng.range(-9.0, 9.0));
        let mut l =
            Light::point(&format!("candle {i}"), p, builtin::hue(rng.f64()) * 0.3, Attenuation::new(1.0, 0.0, 8.0));
        l.ambient = DVec3::splat(0.002);
        scene.lights.push(l.with_range(Some(0.6)));
    }
    scene.camera.eye = DVec3::new(0.0, 1.6, 9.5);
    scene.camera.target = DVec3::new(0.0, 1.2, 0.0);
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings()).unwrap();
    r.load_scene(&scene).unwrap();
    let (w, h) = (96, 54);
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut frame = |scene: &Scene| {
        r.render(scene, &target.target()).unwrap();
        r.read_hdr().unwrap().pixels
    };
    let a = frame(&scene);
    let b = frame(&scene);
    let mut moved = scene.clone();
    moved.camera.eye.x += 1e-6;
    let m = frame(&moved);
    let back = frame(&scene);
    assert!(a.iter().all(|p| p.iter().all(|c| c.is_finite())));
    assert!(a == b, "two frames of a still camera differ");
    assert!(a == back, "the frame after a 1 µm move and back differs");
    let changed = a.iter().zip(&m).filter(|(p, q)| p != q).count();
    println!("reported case: 10,000 candles: still frames bit-identical; the 1 µm move changed {changed} pixels");
}
