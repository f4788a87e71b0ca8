//! Lights that stay on the GPU (src/light_set): a frame uploads only the
//! lights that changed, whichever way they are fed (the scene or handles); a
//! camera move uploads none; removing and re-adding lights restores the frame
//! bit for bit; the GPU's records are the CPU twin's.

mod common;

use common::{assert_records_match, frame_cutoff, gpu};
use glam::DVec3;
use tilelight::builtin::{self, StressParams};
use tilelight::export::{write_dump, TiledDump};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::check_dump;
use tilelight::low_level::reference::{compare, shade_gbuffer};
use tilelight::scene::*;
use tilelight::settings::LightTransform;
use tilelight::{LightHandle, RenderSettings, Renderer};

const W: u32 = 96;
const H: u32 = 54;

fn renderer(settings: RenderSettings, scene: &Scene) -> Renderer {
    let ctx = gpu();
    let mut r = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
    r.load_scene(scene).expect("load");
    r
}

fn frame(r: &mut Renderer, scene: &Scene) -> Vec<[f32; 4]> {
    let t = Offscreen::new(&gpu().device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &t.target()).expect("render");
    r.read_hdr().expect("hdr").pixels
}

fn ten_thousand() -> Scene {
    builtin::stress(StressParams { lights: 10_000, radius: 1.5, ..Default::default() })
}

fn moved(l: &Light, by: DVec3) -> Light {
    let mut l = l.clone();
    if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &mut l.kind {
        *position += by;
    }
    l
}

fn brighter(l: &Light) -> Light {
    Light { diffuse: l.diffuse * 4.0, ..l.clone() }
}

/// Both arithmetics of the transform (f64 where the device has it; f32 pairs everywhere).
fn transforms() -> [RenderSettings; 2] {
    [RenderSettings::default(), RenderSettings { light_transform: LightTransform::F32Pairs, ..Default::default() }]
}

fn bytes_per_light() -> u64 {
    (std::mem::size_of::<tilelight::low_level::gpu::types::GpuWorldLight>() + 64) as u64
}

/// One of 10,000 lights updated: the frame equals a fresh renderer's frame of
/// the same scene, and only that light was uploaded — light 5's GPU record,
/// overwritten behind the set's back, keeps what was written there.
#[test]
fn updating_one_light_uploads_one_light() {
    for settings in transforms() {
        let scene = ten_thousand();
        let mut updated = scene.clone();
        updated.lights[7] = moved(&scene.lights[7], DVec3::new(0.4, 0.0, -0.3));

        // Fed by the scene.
        let mut r = renderer(settings, &scene);
        r.keep_lights = false;
        frame(&mut r, &scene);
        let first = r.last_timing().upload_bytes;
        assert!(first >= 10_000 * bytes_per_light(), "the first frame uploads every light ({first} bytes)");
        // An unchanged frame uploads the frame's constants, materials, instances: no light.
        frame(&mut r, &scene);
        let base = r.last_timing().upload_bytes;
        let got = frame(&mut r, &updated);
        let one = r.last_timing().upload_bytes;
        let want = frame(&mut renderer(settings, &updated), &updated);
        assert!(got == want, "{settings:?}: the updated frame differs from a fresh renderer's");
        println!(
            "{:?}: first frame {first} bytes, unchanged {base}, one light updated {one}",
            settings.light_transform
        );
        assert_eq!(one - base, bytes_per_light(), "one light changed: one record more than an unchanged frame");

        // Fed by handles: light 5 overwritten on the GPU only, then light 7 updated.
        let mut h = renderer(settings, &scene);
        h.keep_lights = false;
        let ids: Vec<LightHandle> = scene.lights.iter().map(|l| h.lights_mut().add(l.clone()).unwrap()).collect();
        let mut empty = scene.clone();
        empty.lights.clear();
        let before = frame(&mut h, &empty);
        assert!(before == frame(&mut renderer(settings, &scene), &scene), "handles render as the scene does");
        h.overwrite_gpu_light(5, &brighter(&scene.lights[5]));
        h.lights_mut().update(ids[7], updated.lights[7].clone()).unwrap();
        let got = frame(&mut h, &empty);
        assert_eq!(h.last_timing().upload_bytes - base, bytes_per_light(), "handles: one light changed");
        let mut overwritten = updated.clone();
        overwritten.lights[5] = brighter(&scene.lights[5]);
        let want = frame(&mut renderer(settings, &overwritten), &overwritten);
        assert!(got == want, "{settings:?}: light 5 was uploaded again (or light 7 was not)");
        assert!(got != frame(&mut renderer(settings, &updated), &updated), "the overwrite must show");
    }
}

/// The camera orbits still lights: no light is uploaded, every frame is
/// within the f64 reference's bound, the GPU's culling records are the CPU
/// twin's, and the dumped tile lists pass `check_dump`.
#[test]
fn a_camera_orbit_moves_no_light() {
    for settings in transforms() {
        let mut scene = builtin::stress(StressParams { lights: 600, radius: 3.0, ..Default::default() });
        let mut r = renderer(settings, &scene);
        r.redo_overflow = true;
        let t = Offscreen::new(&gpu().device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
        // What an unchanged frame uploads (constants, materials, instances, binning constants).
        r.render(&scene, &t.target()).unwrap();
        r.render(&scene, &t.target()).unwrap();
        let base = r.last_timing().upload_bytes;
        for k in 1..5 {
            let a = 0.7 * k as f64;
            scene.camera.eye = DVec3::new(18.0 * a.cos(), 12.0, 18.0 * a.sin());
            r.render(&scene, &t.target()).unwrap();
            let uploaded = r.last_timing().upload_bytes;
            assert_eq!(uploaded, base, "frame {k}: the camera moved and a light record was uploaded");
            let gb = r.read_gbuffer().unwrap();
            let hdr = r.read_hdr().unwrap();
            let reference =
                shade_gbuffer(&scene, r.last_view_lights(), settings.specular, &gb, frame_cutoff(&r, &settings));
            let stats = compare(&reference, &hdr, scene.background);
            let name = format!("{:?}, orbit frame {k}", settings.light_transform);
            println!("{name}: max error/bound {:.3}", stats.max_bound_ratio);
            assert!(stats.max_bound_ratio <= 1.0 && stats.non_finite == 0, "{name}: {stats:?}");
            let (_, _, cull) = r.read_binning_inputs().unwrap().expect("one batch");
            assert_records_match(&name, &cull, r.last_cpu_culling(), r.lights_are_f64());
            let lists = r.read_tile_lists().unwrap();
            let dir = std::env::temp_dir().join(format!("tilelight-orbit-{:?}-{k}", settings.light_transform));
            let tiled = TiledDump { lists: &lists, radii: r.last_radii(), cutoff: r.settings.cutoff };
            write_dump(&dir, &scene, r.last_view_lights(), &r.settings, &gb, Some(&tiled)).unwrap();
            let check = check_dump(&dir).unwrap();
            assert!(check.missing.is_empty(), "{name}: the dump's lists miss {:?}", check.missing);
            assert!(check.malformed.is_empty(), "{name}: malformed lists {:?}", check.malformed);
        }
    }
}

/// Lights removed and added again in the same order take their slots back:
/// the same light set, the same frame, bit for bit; a frame with them removed
/// equals the scene without them.
#[test]
fn removing_and_re_adding_lights_restores_the_frame() {
    let scene = builtin::stress(StressParams { lights: 300, radius: 3.0, ..Default::default() });
    let mut empty = scene.clone();
    empty.lights.clear();
    let mut r = renderer(RenderSettings::default(), &scene);
    let mut ids: Vec<LightHandle> = scene.lights.iter().map(|l| r.lights_mut().add(l.clone()).unwrap()).collect();
    let whole = frame(&mut r, &empty);
    let gone = [3usize, 40, 41, 299];
    for &i in &gone {
        r.lights_mut().remove(ids[i]).unwrap();
        assert!(r.lights().get(ids[i]).is_none(), "a removed light's handle is stale");
    }
    let without = frame(&mut r, &empty);
    let mut fewer = scene.clone();
    for &i in gone.iter().rev() {
        fewer.lights.remove(i);
    }
    assert!(without == frame(&mut renderer(RenderSettings::default(), &fewer), &fewer), "removed = never there");
    assert!(without != whole);
    // The last slot was trimmed off the end: its old handle must stay stale once the slot is back.
    let old_last = ids[299];
    for &i in &gone {
        let h = r.lights_mut().add(scene.lights[i].clone()).unwrap();
        assert_eq!(h.slot() as usize, i, "the lowest free slot");
        ids[i] = h;
    }
    assert!(frame(&mut r, &empty) == whole, "the same lights in the same slots: the same frame");
    assert!(r.lights().get(old_last).is_none(), "a trimmed slot's old handle is stale");
    assert!(r.lights_mut().update(old_last, scene.lights[299].clone()).is_err());
    // Off and on again; a stale handle is refused with a named error.
    r.lights_mut().set_on(ids[10], false).unwrap();
    assert!(frame(&mut r, &empty) != whole);
    r.lights_mut().set_on(ids[10], true).unwrap();
    assert!(frame(&mut r, &empty) == whole);
    let stale = ids[3];
    r.lights_mut().remove(stale).unwrap();
    let e = r.lights_mut().update(stale, scene.lights[3].clone()).unwrap_err();
    assert!(r.lights_mut().set_position(stale, DVec3::ZERO).is_err());
    assert!(e.to_string().contains("light 3") && e.to_string().contains("handle"), "{e}");
    // The scene path renders what the set renders, with a light added switched off and a
    // directional light after it in new slots (each new place is written, whatever it held).
    r.lights_mut().add(scene.lights[3].clone()).unwrap();
    let last = r.lights_mut().remove(ids[299]).unwrap();
    frame(&mut r, &empty);
    r.lights_mut().add(Light { on: false, ..last }).unwrap();
    let sun = Light::directional("sun", DVec3::new(0.3, -1.0, 0.2), DVec3::splat(0.02), DVec3::splat(0.2), DVec3::ZERO);
    r.lights_mut().add(sun).unwrap();
    let whole = frame(&mut r, &empty);
    let as_scene = Scene { lights: r.lights().scene_lights(), ..scene.clone() };
    assert!(frame(&mut renderer(RenderSettings::default(), &as_scene), &as_scene) == whole);
    // A scene's lights beside handles are refused, not mixed.
    let e = r.render(&scene, &Offscreen::new(&gpu().device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb).target());
    assert!(e.unwrap_err().to_string().contains("handles"));
}

/// A bad light is refused by the call that brings it, with the scene's
/// message, and the set keeps what it had; a light set far from the camera
/// is named as `Scene::validate_frame` names it.
#[test]
fn bad_lights_are_refused_where_they_come_in() {
    let scene = builtin::lab();
    let mut r = renderer(RenderSettings::default(), &scene);
    let ids: Vec<LightHandle> = scene.lights.iter().map(|l| r.lights_mut().add(l.clone()).unwrap()).collect();
    let mut bad = scene.lights[2].clone();
    bad.specular.x = -1.0;
    let e = r.lights_mut().update(ids[2], bad.clone()).unwrap_err();
    let mut bad_scene = scene.clone();
    bad_scene.lights[2] = bad;
    assert_eq!(e.to_string(), bad_scene.validate_frame().unwrap_err().to_string());
    assert_eq!(r.lights().get(ids[2]), Some(&scene.lights[2]));
    // A move to a non-finite position: the message validation gives, the light where it was.
    let nan = DVec3::new(f64::NAN, 1.0, 0.0);
    let e = r.lights_mut().set_position(ids[3], nan).unwrap_err();
    let mut nan_scene = scene.clone();
    if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &mut nan_scene.lights[3].kind {
        *position = nan;
    }
    assert_eq!(e.to_string(), nan_scene.validate_frame().unwrap_err().to_string());
    assert_eq!(r.lights().get(ids[3]), Some(&scene.lights[3]));
    assert!(r.lights_mut().set_position(ids[0], DVec3::ZERO).is_err(), "the lab's light 0 is directional");
    // Too far from the camera: found at the frame, named by its slot.
    let far = moved(&scene.lights[4], DVec3::new(2e18, 0.0, 0.0));
    r.lights_mut().update(ids[4], far.clone()).unwrap();
    let mut empty = scene.clone();
    empty.lights.clear();
    let t = Offscreen::new(&gpu().device, W, H, wgpu::TextureFormat::Rgba8UnormSrgb);
    let e = r.render(&empty, &t.target()).unwrap_err();
    let mut far_scene = scene.clone();
    far_scene.lights[4] = far;
    assert_eq!(e.to_string(), tilelight::Error::from(far_scene.validate_frame().unwrap_err()).to_string());
    r.lights_mut().update(ids[4], scene.lights[4].clone()).unwrap();
    assert!(frame(&mut r, &empty) == frame(&mut renderer(RenderSettings::default(), &scene), &scene));
}

/// Lights moved by `set_position` (their records patched, not rebuilt) over
/// several frames: each frame equals a fresh renderer's frame of the scene
/// with the lights where they are, and uploads exactly the moved lights.
#[test]
fn moved_lights_equal_a_fresh_renderer() {
    for settings in transforms() {
        let mut scene = builtin::stress(StressParams { lights: 2_000, radius: 2.0, ..Default::default() });
        let mut r = renderer(settings, &scene);
        r.keep_lights = false;
        let ids: Vec<LightHandle> = scene.lights.iter().map(|l| r.lights_mut().add(l.clone()).unwrap()).collect();
        let mut empty = scene.clone();
        empty.lights.clear();
        frame(&mut r, &empty);
        frame(&mut r, &empty);
        let base = r.last_timing().upload_bytes;
        for k in 1..4 {
            let mut moved = 0;
            for i in (k..scene.lights.len()).step_by(7) {
                scene.lights[i] = moved_light(&scene.lights[i], k);
                if let LightKind::Point { position, .. } | LightKind::Spot { position, .. } = &scene.lights[i].kind {
                    r.lights_mut().set_position(ids[i], *position).unwrap();
                }
                moved += 1;
            }
            let got = frame(&mut r, &empty);
            assert_eq!(r.last_timing().upload_bytes - base, moved * bytes_per_light(), "frame {k}: the moved lights");
            let want = frame(&mut renderer(settings, &scene), &scene);
            assert!(
                got == want,
                "{:?}, frame {k}: moved lights differ from a fresh renderer's",
                settings.light_transform
            );
        }
    }
}

fn moved_light(l: &Light, k: usize) -> Light {
    moved(l, DVec3::new(0.13 * k as f64, 0.02, -0.07 * k as f64))
}
