//! The light pass and the frame's refill, against lights worked out by hand.

use glam::DVec3;
use wgpu::WriteOnly;

use super::lights::{CULL_BYTES, LIGHT_BYTES};
use super::*;
use crate::binning::{cull_light, influence_radius};
use crate::builtin::{stress, StressParams};
use crate::error::SceneError;
use crate::scene::Attenuation;
use crate::scene::{Light, LightKind};
use crate::settings::Shading;

/// Every kind of light, on and off, with and without a range, ambient or
/// not, in a pattern that puts gaps (directional, off) in every chunk.
fn mixed_scene(n: usize) -> Scene {
    let mut scene = stress(StressParams { lights: 0, ..Default::default() });
    let rgb = DVec3::new;
    scene.lights = (0..n)
        .map(|i| {
            let f = i as f64;
            let pos = rgb((f * 0.37).sin() * 15.0, 0.3 + (f * 0.11).cos().abs() * 3.0, (f * 0.73).cos() * 15.0);
            let color = rgb(0.2 + (f * 0.5).sin().abs(), 0.7, 0.1 + (f * 0.9).cos().abs());
            let att = Attenuation::new(1.0, 0.05 * (i % 3) as f64, 0.25 * (i % 2) as f64);
            let mut l = match i % 7 {
                0 => Light::directional("d", rgb(0.3, -1.0, 0.2 + f * 1e-3), color * 0.1, color * 0.2, color),
                1 | 3 | 5 => Light::point("p", pos, color, att),
                _ => {
                    let inner = (0.05 + (f * 0.13).sin().abs()).min(1.4);
                    let outer = (inner + 0.01 * (i % 5) as f64).min(std::f64::consts::FRAC_PI_2);
                    Light::spot("s", pos, rgb(0.1, -1.0, -0.2), color, att, inner, outer)
                }
            };
            if i % 4 == 1 {
                l.ambient = color * 0.02;
            }
            if i % 3 == 0 {
                l = l.with_range(Some(1.0 + (i % 11) as f64));
            }
            l.on = i % 5 != 3;
            l
        })
        .collect();
    scene
}

/// Runs the light pass in `chunks` chunks into plain memory and applies its copies.
fn pass(
    scene: &Scene,
    settings: &RenderSettings,
    keep: bool,
    chunks: usize,
) -> (FrameData, LightScan, Vec<u8>, Vec<u8>) {
    let culls = FrameData::culls(settings);
    let (a, b) = LightOutput::sizes(scene.lights.len(), culls);
    // A pattern no record has, so a slot left unwritten shows.
    let (mut shading, mut cull) = (vec![0xA5u8; a as usize], vec![0xA5u8; b as usize]);
    let mut data = FrameData::default();
    let out = LightOutput {
        shading: WriteOnly::from_mut(&mut shading[..]),
        cull: culls.then(|| WriteOnly::from_mut(&mut cull[..])),
    };
    let scan = data.rebuild_lights_in(scene, settings, keep, chunks, out);
    let n = data.n_local as usize;
    let (mut lights, mut culled) = (vec![0u8; n * LIGHT_BYTES], vec![0u8; if culls { n * CULL_BYTES } else { 0 }]);
    for (first, dest, count) in data.light_copies() {
        let (f, d, c) = (first as usize, dest as usize, count as usize);
        lights[d * LIGHT_BYTES..(d + c) * LIGHT_BYTES]
            .copy_from_slice(&shading[f * LIGHT_BYTES..(f + c) * LIGHT_BYTES]);
        if culls {
            culled[d * CULL_BYTES..(d + c) * CULL_BYTES].copy_from_slice(&cull[f * CULL_BYTES..(f + c) * CULL_BYTES]);
        }
    }
    (data, scan, lights, culled)
}

/// The camera every record test uses: at (5, 0, 0) looking at the origin,
/// up +Y. Worked by hand: right = forward × up = (0, 0, −1), so a world
/// point (x, y, z) is (−z, y, x − 5) in view space, and a world direction
/// (x, y, z) is (−z, y, x).
fn by_hand_camera(scene: &mut Scene) {
    scene.camera.eye = DVec3::new(5.0, 0.0, 0.0);
    scene.camera.target = DVec3::ZERO;
    scene.camera.up = DVec3::Y;
}

fn by_hand_point(p: DVec3) -> DVec3 {
    DVec3::new(-p.z, p.y, p.x - 5.0)
}

/// The unit vector towards a light whose beam points along world `d`.
fn by_hand_to_light(d: DVec3) -> DVec3 {
    let v = DVec3::new(d.z, -d.y, -d.x);
    v / (v.x * v.x + v.y * v.y + v.z * v.z).sqrt()
}

/// Each switched-on light of a [`by_hand_camera`] scene in view space, worked
/// out from the formulas above rather than the light pass's transforms (the
/// oracle the pass is held to): (directional, point and spot) in scene order.
fn by_hand(scene: &Scene) -> (Vec<ViewLight>, Vec<ViewLight>) {
    let (mut directional, mut local) = (Vec::new(), Vec::new());
    for (i, l) in scene.lights.iter().enumerate().filter(|(_, l)| l.on) {
        let light = |kind, position, to_light, attenuation, range, cos_inner, cos_outer| ViewLight {
            kind,
            source: i,
            position,
            to_light,
            ambient: l.ambient,
            diffuse: l.diffuse,
            specular: l.specular,
            attenuation,
            range,
            cos_inner,
            cos_outer,
        };
        match l.kind {
            LightKind::Directional { direction } => directional.push(light(
                ViewLightKind::Directional,
                DVec3::ZERO,
                by_hand_to_light(direction),
                Attenuation::NONE,
                None,
                0.0,
                0.0,
            )),
            LightKind::Point { position, attenuation, range } => local.push(light(
                ViewLightKind::Point,
                by_hand_point(position),
                DVec3::ZERO,
                attenuation,
                range,
                0.0,
                0.0,
            )),
            LightKind::Spot { position, direction, attenuation, range, inner, outer } => local.push(light(
                ViewLightKind::Spot,
                by_hand_point(position),
                by_hand_to_light(direction),
                attenuation,
                range,
                inner.cos(),
                outer.cos(),
            )),
        }
    }
    (directional, local)
}

/// `got` is `want` to within f64 rounding (relative 1e-12, or 1e-12 absolute near zero).
fn near64(got: DVec3, want: DVec3) -> bool {
    (got - want).abs().max_element() <= 1e-12 * want.abs().max_element().max(1.0)
}

/// `got` is `want` rounded to f32 (one rounding, so half an f32 ulp, plus the
/// f64 oracle's own rounding).
fn near32(got: &[f32], want: &[f64]) -> bool {
    got.len() == want.len() && got.iter().zip(want).all(|(&g, &w)| ((g as f64) - w).abs() <= w.abs() * 1.2e-7 + 1e-12)
}

fn v3(v: DVec3) -> [f64; 3] {
    v.to_array()
}

/// A shading record against its light worked by hand: every field.
fn check_record(g: &GpuLight, want: &ViewLight, case: &str) {
    let kind = match want.kind {
        ViewLightKind::Directional => LIGHT_DIRECTIONAL,
        ViewLightKind::Point => LIGHT_POINT,
        ViewLightKind::Spot => LIGHT_SPOT,
    };
    assert_eq!((g.kind, g.source), (kind, want.source as u32), "{case}: kind and source");
    assert!(near32(&g.position, &v3(want.position)), "{case}: position {:?} vs {:?}", g.position, want.position);
    assert!(near32(&g.to_light, &v3(want.to_light)), "{case}: to_light {:?} vs {:?}", g.to_light, want.to_light);
    assert!(near32(&g.ambient, &v3(want.ambient)) && near32(&g.diffuse, &v3(want.diffuse)), "{case}: colours");
    assert!(near32(&g.specular, &v3(want.specular)), "{case}: specular");
    let a = want.attenuation;
    assert!(near32(&[g.c0, g.c1, g.c2], &[a.c0, a.c1, a.c2]), "{case}: attenuation");
    assert!(near32(&[g.inv_range], &[want.range.map_or(0.0, |r| 1.0 / r)]), "{case}: 1/range");
    assert!(near32(&[g.cos_inner, g.cos_outer], &[want.cos_inner, want.cos_outer]), "{case}: cone");
}

fn check_view_light(got: &ViewLight, want: &ViewLight, case: &str) {
    assert_eq!((got.kind, got.source), (want.kind, want.source), "{case}");
    assert!(near64(got.position, want.position) && near64(got.to_light, want.to_light), "{case}: {got:?} vs {want:?}");
    assert_eq!((got.ambient, got.diffuse, got.specular), (want.ambient, want.diffuse, want.specular), "{case}");
    assert_eq!((got.attenuation, got.range), (want.attenuation, want.range), "{case}");
    assert_eq!((got.cos_inner, got.cos_outer), (want.cos_inner, want.cos_outer), "{case}");
}

#[test]
fn records_equal_the_lights_worked_by_hand() {
    for n in [0, 1, 6, 7, 50, 1000] {
        let mut scene = mixed_scene(n);
        by_hand_camera(&mut scene);
        let (want_dir, want) = by_hand(&scene);
        for shading in [Shading::PerPixel, Shading::Gouraud] {
            for lighting in [LightingMode::Tiled, LightingMode::BruteForce] {
                let settings = RenderSettings { shading, lighting, ..Default::default() };
                let culls = FrameData::culls(&settings);
                // One chunk, the lights kept: the bytes the other ways of running must give.
                let (_, _, lights_1, culled_1) = pass(&scene, &settings, true, 1);
                for chunks in [1, 2, 3, 5] {
                    for keep in [false, true] {
                        let case = format!("{n} lights, {shading:?}, {lighting:?}, {chunks} chunks, keep {keep}");
                        let (data, scan, lights, culled) = pass(&scene, &settings, keep, chunks);
                        assert!(scan.error.is_none() && scan.sum_fits, "{case}");
                        assert_eq!(data.n_local as usize, want.len(), "{case}");
                        let records: Vec<GpuLight> = bytemuck::pod_collect_to_vec(&lights);
                        for (k, (g, w)) in records.iter().zip(&want).enumerate() {
                            check_record(g, w, &format!("{case}, local light {k}"));
                        }
                        assert_eq!(data.dir_lights.len(), want_dir.len(), "{case}");
                        for (k, (g, w)) in data.dir_lights.iter().zip(&want_dir).enumerate() {
                            check_record(g, w, &format!("{case}, directional light {k}"));
                        }
                        // Chunking and keeping change nothing, bit for bit.
                        assert!(lights == lights_1 && culled == culled_1, "{case}: differs from one chunk");
                        if culls {
                            // The culling record of each light is binning's, made from the light worked by hand.
                            let got: Vec<GpuCullLight> = bytemuck::pod_collect_to_vec(&culled);
                            assert_eq!(got.len(), want.len(), "{case}");
                            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                                let c = cull_light(w, influence_radius(w, settings.cutoff));
                                let f = |c: &GpuCullLight| {
                                    [c.center.to_vec(), c.axis.to_vec(), vec![c.radius, c.cos_outer, c.sin_outer]]
                                        .concat()
                                };
                                let want: Vec<f64> = f(&c).iter().map(|&x| x as f64).collect();
                                assert!(near32(&f(g), &want), "{case}, light {k}: {g:?} vs {c:?}");
                                assert_eq!(g.kind, c.kind, "{case}, light {k}");
                                // The ambient radius is only needed (and only made) for spot lights.
                                if w.kind == ViewLightKind::Spot {
                                    assert!(near32(&[g.ambient_radius], &[c.ambient_radius as f64]), "{case}");
                                }
                            }
                        } else {
                            assert!(culled.is_empty(), "{case}");
                        }
                        if keep {
                            assert_eq!(data.view_lights.local.len(), want.len(), "{case}");
                            assert_eq!(data.view_lights.directional.len(), want_dir.len(), "{case}");
                            for (g, w) in data.view_lights.local.iter().zip(&want) {
                                check_view_light(g, w, &case);
                            }
                            for (g, w) in data.view_lights.directional.iter().zip(&want_dir) {
                                check_view_light(g, w, &case);
                            }
                            let got: &[u8] = bytemuck::cast_slice(&data.cull_lights);
                            assert_eq!(got, &culled[..], "{case}: kept culling records");
                            assert_eq!(data.radii.len(), if culls { want.len() } else { 0 }, "{case}");
                        } else {
                            assert!(data.view_lights.local.is_empty() && data.cull_lights.is_empty(), "{case}");
                        }
                        // The frame's key from the pass's flags, against the scene's lights read directly.
                        let mut data = data;
                        data.rebuild(&scene, &settings, 64, 36);
                        let key = data.key();
                        let on = || scene.lights.iter().filter(|l| l.on);
                        let is = |f: fn(&LightKind) -> bool| on().any(|l| f(&l.kind));
                        let specular = scene.materials.iter().any(|m| m.specular.max_element() > 0.0)
                            && on().any(|l| l.specular.max_element() > 0.0);
                        assert_eq!(key.has_spot, is(|k| matches!(k, LightKind::Spot { .. })), "{case}");
                        assert_eq!(key.has_specular, specular, "{case}");
                        assert_eq!(key.has_light_ambient, on().any(|l| l.ambient.max_element() > 0.0), "{case}");
                        let local = is(|k| !matches!(k, LightKind::Directional { .. }));
                        assert_eq!(key.has_local, local, "{case}");
                        assert_eq!(key.has_directional, is(|k| matches!(k, LightKind::Directional { .. })), "{case}");
                        assert_eq!(key.tiled, culls && local, "{case}");
                    }
                }
            }
        }
    }
}

/// The renderer's order: globals, the light pass, the rest, the instances.
fn frame_validation(scene: &Scene, chunks: usize) -> Result<(), SceneError> {
    scene.validate_globals()?;
    let (_, mut scan, _, _) = pass(scene, &RenderSettings::default(), false, chunks);
    FrameData::finish_validation(scene, &mut scan)?;
    scene.validate_instances()
}

#[test]
fn errors_are_validate_frames() {
    let n = 200;
    let far = DVec3::new(0.0, 0.0, 2e18);
    let mut cases: Vec<(&str, Scene)> = vec![("valid", mixed_scene(n))];
    let mut add = |name: &'static str, f: &dyn Fn(&mut Scene)| {
        let mut s = mixed_scene(n);
        f(&mut s);
        cases.push((name, s));
    };
    add("NaN diffuse at 150", &|s| s.lights[150].diffuse.y = f64::NAN);
    add("negative specular, named", &|s| {
        s.lights[77].specular.x = -1.0;
        s.lights[77].name = "key".into();
    });
    add("a far light before a bad field", &|s| {
        s.lights[10].kind = LightKind::Point { position: far, attenuation: Attenuation::NONE, range: None };
        s.lights[190].ambient.z = f64::INFINITY;
    });
    add("far light, switched off", &|s| {
        s.lights[3].kind = LightKind::Point { position: far, attenuation: Attenuation::NONE, range: None };
        s.lights[3].on = false;
    });
    add("bad field, switched off", &|s| {
        s.lights[120].diffuse.x = f64::NAN;
        s.lights[120].on = false;
    });
    add("inner > outer", &|s| {
        let l = &mut s.lights[2];
        l.kind = LightKind::Spot {
            position: DVec3::ONE,
            direction: DVec3::NEG_Y,
            attenuation: Attenuation::NONE,
            range: None,
            inner: 0.5,
            outer: 0.4,
        };
    });
    add("zero range", &|s| s.lights[199] = s.lights[199].clone().with_range(Some(0.0)));
    add("zero direction", &|s| {
        s.lights[0].kind = LightKind::Directional { direction: DVec3::ZERO };
    });
    add("attenuation past f32", &|s| {
        s.lights[101].kind =
            LightKind::Point { position: DVec3::ONE, attenuation: Attenuation::new(1e39, 0.0, 0.0), range: None };
    });
    // Each term fits f32; their sum at one pixel does not.
    add("pixel sum overflows", &|s| {
        for l in &mut s.lights[100..] {
            l.diffuse = DVec3::splat(1e37);
        }
    });
    add("bad material before lights", &|s| {
        s.materials[0].diffuse.x = -1.0;
        s.lights[5].diffuse.x = f64::NAN;
    });
    for (name, scene) in &cases {
        let want = scene.validate_frame();
        for chunks in [1, 2, 3] {
            assert_eq!(frame_validation(scene, chunks), want, "{name}, {chunks} chunks");
        }
        if *name != "valid" {
            assert!(want.is_err(), "{name} is a bad scene");
        }
    }
}

/// A sum within rounding of the limit goes to the sequential check, which decides.
#[test]
fn pixel_sum_at_the_limit_follows_validate_frame() {
    let mut scene = mixed_scene(64);
    let [ka, kd, ks] = scene.max_coefficients();
    let terms = scene.lights.iter().filter(|l| l.on).count() as f64;
    let base = scene.ambient.max_element() * ka;
    for scale in [1.0 - 1e-15, 1.0, 1.0 + 1e-15] {
        let per_light = (crate::scene::MAX_PIXEL_SUM - base) * scale / terms;
        for l in &mut scene.lights {
            let c = per_light / (ka + kd + ks);
            (l.ambient, l.diffuse, l.specular) = (DVec3::splat(c), DVec3::splat(c), DVec3::splat(c));
        }
        let want = scene.validate_frame();
        for chunks in [1, 2, 3] {
            assert_eq!(frame_validation(&scene, chunks), want, "scale {scale}, {chunks} chunks");
        }
    }
}

#[test]
fn copies_merge_adjacent_runs_only() {
    let data = FrameData {
        light_runs: vec![
            LightRun { first: 0, count: 10, dest: 0 },
            LightRun { first: 10, count: 5, dest: 10 },
            LightRun { first: 20, count: 0, dest: 15 },
            LightRun { first: 30, count: 4, dest: 15 },
        ],
        ..Default::default()
    };
    assert_eq!(data.light_copies().collect::<Vec<_>>(), [(0, 0, 15), (30, 15, 4)]);
}
