//! The host's camera as matrices: off-centre projections (a TAA jitter, an
//! asymmetric VR eye, an off-centre orthographic view) render within the f64
//! reference's bound with lists that pass `check_dump`, in both G-buffer
//! layouts; a look-at camera handed over as its own matrices renders bit for
//! bit the same frame; and matrices tilelight cannot render are refused by name.

mod common;

use common::{assert_matches, gpu, render};
use glam::{DMat4, DVec4};
use tilelight::builtin;
use tilelight::export::{write_dump, TiledDump};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::{check_dump, cpu_binning};
use tilelight::settings::GBufferPrecision;
use tilelight::{Attenuation, Camera, DepthConvention, Light, Projection, RenderSettings, Renderer, Scene};

const W: u32 = 96;
const H: u32 = 64;

/// An off-centre perspective (glFrustum's l, r, b, t at the near plane) in
/// wgpu's standard depth (near 0, far 1), rows written out by hand.
fn frustum_standard(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
        DVec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
        DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    )
}

/// A sub-pixel jitter of (jx, jy) pixels applied after `proj`, as TAA does.
fn jittered(proj: DMat4, jx: f64, jy: f64) -> DMat4 {
    let shift = DMat4::from_translation(glam::DVec3::new(2.0 * jx / W as f64, -2.0 * jy / H as f64, 0.0));
    shift * proj
}

/// The lab seen through host matrices (its own view matrix and `proj`), with
/// 48 short-range point lights over the floor so that each tile's list is
/// its own (a frustum or rectangle off by the projection's offset drops lights).
fn lab_with(proj: DMat4, depth: DepthConvention) -> Scene {
    let mut scene = builtin::lab();
    scene.camera = Camera::from_matrices(scene.camera.view_matrix(), proj, depth);
    let mut rng = builtin::Rng::new(16);
    for i in 0..48 {
        let p = glam::DVec3::new(rng.range(-6.0, 6.0), rng.range(0.1, 1.5), rng.range(-5.0, 5.0));
        let c = glam::DVec3::new(rng.range(0.2, 1.5), rng.range(0.2, 1.5), rng.range(0.2, 1.5));
        let light = Light::point(&format!("short {i}"), p, c, Attenuation::new(1.0, 0.5, 1.0));
        scene.lights.push(light.with_range(Some(rng.range(0.8, 2.0))));
    }
    scene
}

fn cameras() -> Vec<(&'static str, Scene)> {
    let aspect = W as f64 / H as f64;
    let lab = builtin::lab();
    let Projection::Perspective { fovy, near, far } = lab.camera.projection else { panic!("the lab is perspective") };
    let t = near * (fovy / 2.0).tan();
    let symmetric = frustum_standard(-t * aspect, t * aspect, -t, t, near, far);
    // An orthographic view shifted right and down, reversed Z (near 1, far 0).
    let (l, r, b, top, n, f) = (-4.0, 8.0, -5.0, 3.0, 0.5, 60.0);
    let ortho = DMat4::from_cols(
        DVec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 / (top - b), 0.0, 0.0),
        DVec4::new(0.0, 0.0, 1.0 / (f - n), 0.0),
        DVec4::new(-(r + l) / (r - l), -(top + b) / (top - b), f / (f - n), 1.0),
    );
    vec![
        ("jittered", lab_with(jittered(symmetric, 0.37, -0.41), DepthConvention::Standard)),
        (
            "asymmetric eye",
            lab_with(
                frustum_standard(-0.4 * t * aspect, 1.3 * t * aspect, -0.8 * t, 1.1 * t, near, far),
                DepthConvention::Standard,
            ),
        ),
        ("off-centre orthographic", lab_with(ortho, DepthConvention::Reversed)),
    ]
}

#[test]
fn off_centre_projections_match_the_reference_and_their_lists_pass_check_dump() {
    let ctx = gpu();
    for (name, scene) in cameras() {
        scene.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        for gbuffer in [GBufferPrecision::Full, GBufferPrecision::Compact] {
            let name = format!("{name}, {gbuffer:?} G-buffer");
            let settings = RenderSettings { gbuffer, ..Default::default() };
            let r = render(&scene, settings, W, H);
            assert_matches(&name, &r, 600);
            // The lists, through the dump, against the exact sets of the dumped positions.
            let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
            renderer.load_scene(&scene).unwrap();
            renderer.redo_overflow = true;
            let target = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
            let info = renderer.render(&scene, &target.target()).unwrap();
            assert!(info.grid.is_some(), "{name}: a tiled frame");
            let lists = renderer.read_tile_lists().unwrap();
            let gb = renderer.read_gbuffer().unwrap();
            let dir = std::env::temp_dir().join(format!("tilelight-host-camera-{}", name.replace([' ', ','], "-")));
            let tiled = TiledDump { lists: &lists, radii: renderer.last_radii(), cutoff: settings.cutoff };
            write_dump(&dir, &scene, renderer.last_view_lights(), &renderer.settings, &gb, Some(&tiled)).unwrap();
            // The CPU mirror repeats the binning in f32 from the same G-buffer, offsets included.
            let (grid, params, cull) = renderer.read_binning_inputs().unwrap().expect("binning inputs");
            let mirror = cpu_binning(&grid, &params, &cull, &gb);
            let diffs: usize = (0..grid.n_tiles())
                .map(|t| {
                    let (g, c) = (lists.list(t), mirror.fine.list(t));
                    g.iter().filter(|j| !c.contains(j)).count() + c.iter().filter(|j| !g.contains(j)).count()
                })
                .sum();
            assert!(diffs <= 1 + lists.entries.len() / 1000, "{name}: {diffs} entries differ from the CPU mirror");
            let check = check_dump(&dir).unwrap();
            println!("{name}: check_dump {} entries vs {} exact", check.entries, check.exact_entries);
            assert!(check.missing.is_empty() && check.malformed.is_empty(), "{name}: {:?}", check.missing);
            assert!(check.exact_entries > 0, "{name}: some light reaches some tile");
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

#[test]
fn a_look_at_camera_given_as_matrices_renders_bit_identically() {
    let aspect = W as f64 / H as f64;
    for ortho in [false, true] {
        let mut scene = lab_with(DMat4::IDENTITY, DepthConvention::Reversed);
        scene.camera = builtin::lab().camera;
        if ortho {
            scene.camera.projection = Projection::Orthographic { height: 9.0, near: 0.1, far: 80.0 };
        }
        let cam = scene.camera;
        let as_matrices = Scene {
            camera: Camera::from_matrices(cam.view_matrix(), cam.projection_matrix(aspect), DepthConvention::Reversed),
            ..scene.clone()
        };
        for gbuffer in [GBufferPrecision::Full, GBufferPrecision::Compact] {
            let settings = RenderSettings { gbuffer, ..Default::default() };
            let a = render(&scene, settings, W, H);
            let b = render(&as_matrices, settings, W, H);
            assert!(a.hdr.pixels == b.hdr.pixels, "ortho {ortho}, {gbuffer:?}: HDR images differ");
            assert!(a.png == b.png, "ortho {ortho}, {gbuffer:?}: PNGs differ");
        }
    }
}

/// What `validate` says of a camera with this projection (and the lab's view).
fn refusal(proj: DMat4, depth: DepthConvention) -> String {
    let scene = lab_with(proj, depth);
    scene.camera.validate().expect_err("refused").to_string()
}

#[test]
fn matrices_tilelight_cannot_render_are_refused_by_name() {
    let base = frustum_standard(-0.1, 0.1, -0.07, 0.07, 0.1, 50.0);
    let mut oblique = base;
    oblique.x_axis.z = 0.3; // depth reads x: an oblique near plane
    assert!(refusal(oblique, DepthConvention::Standard).contains("oblique near plane"));
    let mut skewed = base;
    skewed.y_axis.x = 0.2;
    assert!(refusal(skewed, DepthConvention::Standard).contains("skewed"));
    let mut mirrored = base;
    mirrored.y_axis.y = -mirrored.y_axis.y;
    assert!(refusal(mirrored, DepthConvention::Standard).contains("mirrored"));
    let mut moved = base;
    moved.w_axis.x = 0.5;
    assert!(refusal(moved, DepthConvention::Standard).contains("moves the eye"));
    let mut affine_w = base;
    affine_w.w_axis.w = 0.5;
    assert!(refusal(affine_w, DepthConvention::Standard).contains("clip w"));
    // A standard-depth matrix said to be reversed puts the far plane before the near one.
    assert!(refusal(base, DepthConvention::Reversed).contains("Reversed convention"));
    let mut tiny = base;
    tiny.x_axis.x = 1e-50; // 0 in f32
    assert!(refusal(tiny, DepthConvention::Standard).contains("does not fit in f32"));
    let mut huge = base;
    huge.y_axis.y = 1e300; // ∞ in f32
    assert!(refusal(huge, DepthConvention::Standard).contains("does not fit in f32"));
    let mut scene = lab_with(base, DepthConvention::Standard);
    // A view built in f32 (orthonormal to about 1e-7) is accepted; a mirrored one is not.
    let lab = builtin::lab().camera;
    let f32_view = lab.view_matrix().as_mat4().as_dmat4();
    Camera { view: Some(f32_view), ..scene.camera }.validate().expect("a view built in f32");
    let mirrored_view = DMat4::from_scale(glam::DVec3::new(-1.0, 1.0, 1.0)) * scene.camera.view_matrix();
    let e = Camera { view: Some(mirrored_view), ..scene.camera }.validate().expect_err("mirrored").to_string();
    assert!(e.contains("mirrored"), "{e}");
    scene.camera.view = Some(DMat4::from_scale(glam::DVec3::splat(2.0)) * scene.camera.view_matrix());
    let e = scene.camera.validate().expect_err("a scaled view").to_string();
    assert!(e.contains("rotation and a translation"), "{e}");
    // And the frame says so too, before any GPU work.
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&builtin::lab()).unwrap();
    let target = Offscreen::new(&ctx.device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let e = r.render(&scene, &target.target()).expect_err("refused").to_string();
    assert!(e.contains("view"), "{e}");
}

#[test]
fn depth_range_is_read_from_the_matrix_in_either_convention() {
    let p = frustum_standard(-0.1, 0.2, -0.1, 0.1, 0.25, 40.0);
    let cam = lab_with(p, DepthConvention::Standard).camera;
    let (n, f) = cam.depth_range();
    assert!((n - 0.25).abs() < 1e-12 && (f - 40.0).abs() < 1e-9, "{n} {f}");
    let fr = cam.frustum(1.5);
    assert!((fr.offset[0] - (-(0.2 - 0.1) / 0.3)).abs() < 1e-12, "NDC offset {:?}", fr.offset);
    // The same camera in reversed Z, far plane at infinity.
    let lab = builtin::lab();
    let inf = Camera { projection: Projection::Perspective { fovy: 0.9, near: 0.3, far: f64::INFINITY }, ..lab.camera };
    let m = Camera::from_matrices(inf.view_matrix(), inf.projection_matrix(1.5), DepthConvention::Reversed);
    m.validate().unwrap();
    assert_eq!(m.depth_range(), (0.3, f64::INFINITY));
}
