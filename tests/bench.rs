//! `tilelight bench`: the scenes' densities, the report formats, and one tiny
//! run of the command end to end (its JSON, CSV, plots and skipped cases).
//! Timings are never asserted: they belong to BENCHMARKS.md.

mod common;

use std::process::Command;

use serde_json::Value;
use tilelight::low_level::bench::report::{to_csv, to_json, Row, PASSES};
use tilelight::low_level::bench::scenes::{build, light_range, BenchScene, Density, Motion};
use tilelight::scene::LightKind;

/// (height above the floor, range) of a point or spot light.
fn height_and_range(l: &tilelight::Light) -> (f64, Option<f64>) {
    match &l.kind {
        LightKind::Point { position, range, .. } | LightKind::Spot { position, range, .. } => (position.y, *range),
        LightKind::Directional { .. } => (f64::NAN, None),
    }
}

#[test]
fn fixed_density_shrinks_the_range_and_the_heights_with_it() {
    for n in [64, 4096, 262_144] {
        let r = light_range(BenchScene::Stress, Density::Fixed, n);
        let expect = (tilelight::low_level::bench::scenes::STRESS_DENSITY_C / n as f64).sqrt();
        assert!((r - expect).abs() < 1e-12, "{n} lights: range {r}");
        assert_eq!(light_range(BenchScene::Stress, Density::Radius, n), 3.0);
    }
    let s = build(BenchScene::Stress, Density::Fixed, 4096, 1);
    let r = light_range(BenchScene::Stress, Density::Fixed, 4096);
    for l in &s.scene.lights {
        let (h, range) = height_and_range(l);
        assert!(h >= 0.1 * r - 1e-12 && h <= r, "a light at height {h} cannot reach the floor with range {r}");
        assert!(range.is_some_and(|lr| (lr - r).abs() < 1e-12));
    }
}

fn light_position(l: &tilelight::Light) -> [f64; 3] {
    match &l.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => position.to_array(),
        LightKind::Directional { .. } => [f64::NAN; 3],
    }
}

#[test]
fn moving_lights_move_and_the_sphere_camera_turns() {
    let mut s = build(BenchScene::Stress, Density::Fixed, 100, 1);
    let positions = |s: &tilelight::low_level::bench::scenes::BenchFrameScene| -> Vec<[f64; 3]> {
        s.scene.lights.iter().map(light_position).collect()
    };
    let before = positions(&s);
    let eye = s.scene.camera.eye;
    s.set_frame(7, Motion::None, None);
    assert_eq!(positions(&s), before, "still lights moved");
    assert_eq!(s.scene.camera.eye, eye, "the stress camera stays without camera motion");
    s.set_frame(7, Motion::Camera, None);
    assert_eq!(positions(&s), before, "camera motion moved lights");
    assert_ne!(s.scene.camera.eye, eye, "the camera orbits");
    s.set_frame(7, Motion::All, None);
    let moved = positions(&s).iter().zip(&before).filter(|(a, b)| a != b).count();
    assert_eq!(moved, 100, "every light moves");
    s.scene.validate().expect("a moved scene stays valid");
    let mut many = build(BenchScene::Stress, Density::Fixed, 5000, 1);
    let before = positions(&many);
    many.set_frame(3, Motion::Some, None);
    let moved = positions(&many).iter().zip(&before).filter(|(a, b)| a != b).count();
    assert_eq!(moved, 1000, "some: 1,000 lights move");
    let mut sphere = build(BenchScene::Sphere, Density::Radius, 10, 1);
    let cam = sphere.scene.camera;
    sphere.set_frame(60, Motion::None, None);
    assert_ne!(sphere.scene.camera.target, cam.target, "the sphere's camera turns");
}

#[test]
fn json_and_csv_carry_every_field() {
    let row = Row {
        scene: "stress".into(),
        lights: 64,
        lighting: "tiled".into(),
        tile: Some(16),
        density: "fixed".into(),
        frames: 3,
        passes: [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 0.0, 5.0],
        cpu_ms: 0.5,
        wall_ms: 20.0,
        list_entries: 99,
        ..Default::default()
    };
    let brute = Row { lighting: "brute".into(), tile: None, skipped: Some("too slow, really".into()), ..row.clone() };
    let json = to_json("llvmpipe", 160, 90, &[row.clone(), brute]);
    for key in ["adapter", "width", "height", "rows"] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    let r = &json["rows"][0];
    for key in [
        "scene",
        "lights",
        "lighting",
        "tile",
        "culling",
        "density",
        "motion",
        "light_source",
        "upload_bytes",
        "frames",
        "gpu_ms",
        "cpu_ms",
        "wall_ms",
        "passes",
        "list_entries",
    ] {
        assert!(r.get(key).is_some(), "row lacks {key}");
    }
    assert_eq!(r["gpu_ms"].as_f64(), Some(15.5), "gpu_ms is the sum of the passes");
    for p in PASSES {
        assert!(r["passes"][p].is_number(), "passes lacks {p}");
    }
    assert!(json["rows"][1]["tile"].is_null());
    let csv = to_csv(&[row]);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let values: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), values.len(), "CSV header and row differ in columns");
    let col = |name: &str| values[header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"))];
    assert_eq!(col("gpu_ms"), "15.5000");
    assert_eq!(col("lighting_ms"), "4.0000");
    assert_eq!(col("transform_ms"), "0.5000");
    assert_eq!(col("tile"), "16");
}

/// The command end to end at 160×90: two light counts, tiled and brute force
/// (the second brute-force case is skipped by its budget and says so).
#[test]
fn bench_command_writes_table_json_csv_and_plots() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_tilelight"))
        .args(["bench", "--lights", "8,2000", "--width", "160", "--height", "90", "--frames", "2", "--warmup", "1"])
        .args(["--lighting", "tiled,brute", "--tile", "8,16", "--brute-max-s", "0.1"])
        .arg("--json")
        .arg(dir.join("b.json"))
        .arg("--csv")
        .arg(dir.join("b.csv"))
        .arg("--plots")
        .arg(dir.join("plots"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "bench failed: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    println!("{stdout}");
    assert!(stdout.contains("| scene | lights |"), "no table");
    assert!(stdout.contains("skipped: brute force"), "the slow brute-force case must say it was skipped");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("b.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6, "2 light counts × (2 tiles + brute)");
    for r in rows.iter().filter(|r| r["skipped"].is_null()) {
        let sum: f64 = PASSES.iter().map(|p| r["passes"][p].as_f64().unwrap()).sum();
        assert!((r["gpu_ms"].as_f64().unwrap() - sum).abs() < 1e-9);
        assert!(r["wall_ms"].as_f64().unwrap() > 0.0 && r["cpu_ms"].as_f64().unwrap() > 0.0);
        // The bare pass of the row's size: timed, and cheaper than the lighting it is the reference of.
        let bare = r["bare_pass_ms"].as_f64().expect("bare_pass_ms");
        assert!(bare > 0.0 && bare < r["passes"]["lighting"].as_f64().unwrap() + 1.0, "bare pass {bare} ms");
        if r["lighting"] == "tiled" {
            assert!(r["passes"]["binning"].as_f64().unwrap() > 0.0, "a tiled case times its binning");
            assert!(r["contributing_per_px"].as_f64().unwrap() <= r["visited_per_px"].as_f64().unwrap());
        }
    }
    assert_eq!(std::fs::read_to_string(dir.join("b.csv")).unwrap().lines().count(), 7);
    let plots: Vec<_> = std::fs::read_dir(dir.join("plots")).unwrap().flatten().map(|e| e.file_name()).collect();
    for name in [
        "passes_stress_radius_t8_motion-none.png",
        "passes_stress_radius_t16_motion-none.png",
        "speedup_stress_radius_motion-none.png",
    ] {
        assert!(plots.iter().any(|p| p == name), "missing plot {name}: {plots:?}");
        let img = image::open(dir.join("plots").join(name)).unwrap();
        assert_eq!((img.width(), img.height()), (960, 600));
    }
}

/// `bench --culling`: every strategy on the same frames, their figures consistent with
/// one another (the same contributing pairs, every one of them, against brute force over
/// every light in `culling_counts_every_contributing_pair`; the depth mask visiting no
/// more than the 2D tiles; 24 clusters a tile), and one waste map per scene with the
/// strategies side by side.
#[test]
fn culling_comparison_runs_every_strategy_on_the_same_frames() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-culling");
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_tilelight"))
        .args(["bench", "--culling", "tiles,depth-mask,clusters", "--culling-scene", "stress-no-ambient,colonnade"])
        .args(["--lights", "96", "--width", "96", "--height", "54", "--frames", "1", "--json"])
        .arg(dir.join("c.json"))
        .arg("--plots")
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "bench --culling failed: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    println!("{stdout}");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("c.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6, "2 scenes × 3 strategies");
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap_or_else(|| panic!("no {k} in {r}"));
    for scene in rows.chunks(3) {
        let name = scene[0]["scene"].as_str().unwrap();
        let strategies: Vec<&str> = scene.iter().map(|r| r["culling"].as_str().unwrap()).collect();
        assert_eq!(strategies, ["tiles", "depth-mask", "clusters"], "{name}");
        for r in scene {
            let c = r["culling"].as_str().unwrap();
            assert!(f(r, "lit_pixels") > 0.0 && f(r, "exact_entries") > 0.0, "{name} {c}: nothing measured");
            // Every strategy's lists hold every light reaching a pixel: the same pairs contribute.
            assert_eq!(f(r, "contributing_per_px"), f(&scene[0], "contributing_per_px"), "{name} {c}");
            assert!(r["passes"]["lighting"].as_f64().unwrap() > 0.0, "{name} {c}: no lighting time");
        }
        assert!(
            f(&scene[1], "visited_per_px") <= f(&scene[0], "visited_per_px"),
            "{name}: depth mask visits more than tiles"
        );
        assert_eq!(f(&scene[2], "cells"), 24.0 * f(&scene[0], "cells"), "{name}: 24 slices a tile");
    }
    for (k, name) in ["stress-no-ambient", "colonnade"].iter().enumerate() {
        let img = image::open(dir.join(format!("culling_waste_{k}_{name}.png"))).unwrap();
        assert_eq!(img.width(), 3 * 96 + 2 * 6, "three panels side by side");
    }
}

/// One tiled frame's lists of `scene` under `culling` (their grid and slice table).
fn culling_lists(
    scene: &tilelight::Scene,
    culling: tilelight::low_level::binning::Culling,
    w: u32,
    h: u32,
) -> tilelight::low_level::binning::TileLists {
    let ctx = common::gpu();
    let settings = tilelight::RenderSettings { culling, ..Default::default() };
    let mut r = tilelight::Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
    r.load_scene(scene).unwrap();
    r.redo_overflow = true;
    let target = tilelight::headless::Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    r.render(scene, &target.target()).unwrap();
    r.read_tile_lists().unwrap()
}

/// The comparison's counts against brute force over every light: each strategy's
/// contributing pairs are all the pairs where a light reaches a lit pixel (a list that
/// dropped one would count fewer), and its waste map sums to visited − contributing.
#[test]
fn culling_counts_every_contributing_pair() {
    use tilelight::low_level::bench::culling::{self, CullingOptions, CullingScene};
    use tilelight::low_level::binning::{exact_cluster_sets, exact_tile_sets, Culling, ExactLight, LightingMode};
    let ctx = common::gpu();
    let (w, h) = (96, 54);
    for kind in [CullingScene::StressNoAmbient, CullingScene::Colonnade] {
        let scene = kind.build(96, 3);
        let opts = CullingOptions {
            scenes: vec![(kind.name().into(), scene.clone())],
            strategies: vec![Culling::Tiles, Culling::DepthMask, Culling::Clusters],
            width: w,
            height: h,
            tile: 16,
            frames: 1,
            warmup: 0,
        };
        let (rows, maps) = culling::run(ctx, &opts, &mut |_, _, _| {}).unwrap();
        // The G-buffer does not depend on the strategy: one brute-force frame gives it.
        let settings = tilelight::RenderSettings { lighting: LightingMode::BruteForce, ..Default::default() };
        let mut r = tilelight::Renderer::new(&ctx.device, &ctx.queue, settings).unwrap();
        r.load_scene(&scene).unwrap();
        let target = tilelight::headless::Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
        r.render(&scene, &target.target()).unwrap();
        let gb = r.read_gbuffer().unwrap();
        let view = tilelight::low_level::view_lights::ViewLights::new(&scene, &scene.camera.view_matrix());
        let lights: Vec<ExactLight> = view.local.iter().map(|l| ExactLight::from_view(l, settings.cutoff)).collect();
        let (mut lit, mut pairs) = (0u64, 0u64);
        for i in 0..gb.position.len() {
            if gb.material(i).is_some() {
                let p = glam::Vec3::from(gb.position(i)).as_dvec3();
                lit += 1;
                pairs += lights.iter().filter(|l| l.reaches(p)).count() as u64;
            }
        }
        assert!(pairs > 0, "{}: no light reaches the frame", kind.name());
        for (row, map) in rows.iter().zip(&maps) {
            let c = row.culling.name();
            assert_eq!(row.lit_pixels, lit, "{} {c}", kind.name());
            assert_eq!(
                row.contributing_per_px,
                pairs as f64 / lit as f64,
                "{} {c}: a contributing pair is missing",
                kind.name()
            );
            let waste: u64 = map.waste.iter().flatten().map(|&v| v as u64).sum();
            let visited = (row.visited_per_px * lit as f64).round() as u64;
            assert_eq!(waste, visited - pairs, "{} {c}: the waste map", kind.name());
            // The exact entries, counted over the lists' own entries, equal the exact sets over every light.
            let all = match row.culling {
                Culling::Clusters => {
                    let lists = culling_lists(&scene, row.culling, w, h);
                    let frustum = scene.camera.frustum(w as f64 / h as f64);
                    exact_cluster_sets(&lists.grid, &lists.slices, &frustum, &lights).total
                }
                _ => {
                    let grid = culling_lists(&scene, row.culling, w, h).grid;
                    let positions: Vec<_> = (0..gb.position.len())
                        .map(|i| gb.material(i).map(|_| glam::Vec3::from(gb.position(i)).as_dvec3()))
                        .collect();
                    exact_tile_sets(&grid, &positions, &lights).total
                }
            };
            assert_eq!(row.exact_entries, all, "{} {c}: exact entries against the exact sets", kind.name());
        }
    }
}

/// `bench --specialization`: each scene kind derives the key it is meant to
/// exercise, and the general pipeline's key has everything in.
#[test]
fn specialization_scenes_derive_their_keys() {
    let ctx = common::gpu();
    let rows = tilelight::low_level::bench::specialization::run(ctx, 32, 18, 16, 1, 1).unwrap();
    let key = |name: &str| rows.iter().find(|r| r.scene.starts_with(name)).unwrap().key;
    assert!(!key("only directional").has_local && key("only directional").has_directional);
    assert!(key("only point").has_local && !key("only point").has_spot && !key("only point").has_directional);
    assert!(key("only spot").has_spot);
    let mix = key("mix (");
    assert!(mix.has_directional && mix.has_spot && mix.has_specular && mix.has_light_ambient);
    assert!(!key("mix, no specular").has_specular);
    assert!(!key("mix, no light ambient").has_light_ambient);
    for r in &rows {
        assert!(r.specialized.iter().chain(&r.general).all(|ms| ms.is_finite() && *ms >= 0.0), "{}", r.scene);
    }
    let table = tilelight::low_level::bench::specialization::table(&rows);
    assert_eq!(table.lines().count(), 2 + rows.len());
}

/// Sends SIGINT to `child` once a line of its stderr starts with `after`,
/// then drains the rest (a closed pipe would make the child's next message
/// fail); returns every stderr line.
#[cfg(unix)]
fn interrupt_after(child: &mut std::process::Child, after: &str) -> Vec<String> {
    use std::io::{BufRead, BufReader};
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let mut seen = Vec::new();
    let mut sent = false;
    for line in stderr.lines() {
        let line = line.unwrap();
        if !sent && line.starts_with(after) {
            // SAFETY: kill() with a child's pid and SIGINT has no memory effects here.
            assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
            sent = true;
        }
        seen.push(line);
    }
    assert!(sent, "no stderr line starting {after:?}: {seen:?}");
    seen
}

/// Ctrl-C during a run: the finished cases are printed and written (table,
/// JSON, CSV), the run says how many it finished, and exits with 130. The
/// signal is sent once the first case reports done; the second case (65,536
/// lights, 40 frames) is long enough that it is nearly always cut, but the
/// checks hold for however many cases finished.
#[cfg(unix)]
#[test]
fn ctrl_c_writes_the_finished_cases() {
    use std::process::Stdio;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-ctrl-c");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tilelight"))
        .args(["bench", "--lights", "8,65536,8", "--width", "64", "--height", "36", "--frames", "40", "--warmup", "0"])
        .arg("--json")
        .arg(dir.join("b.json"))
        .arg("--csv")
        .arg(dir.join("b.csv"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let seen = interrupt_after(&mut child, "case 1/3 done");
    assert!(seen.iter().any(|l| l.starts_with("expected to take about")), "no announcement: {seen:?}");
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "exit status of an interrupted run; stdout:\n{stdout}\n{seen:?}");
    let finished: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("interrupted (Ctrl-C) after ")?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no interruption message:\n{stdout}"));
    assert!((1..3).contains(&finished), "{finished} of 3 cases finished");
    assert_eq!(stdout.lines().filter(|l| l.starts_with("| stress |")).count(), finished, "table rows:\n{stdout}");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("b.json")).unwrap()).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), finished, "the JSON holds the finished cases");
    assert_eq!(rows[0]["lights"], 8);
    assert!(rows[0]["wall_ms"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(dir.join("b.csv")).unwrap();
    assert_eq!(csv.lines().count(), finished + 1, "header and the finished rows");
}

/// `tilelight bench` with no case option is the default run (its cases and
/// its 1 + 2 frames, as announced), and the default run's cases are fixed
/// density from 8 to past 100,000 lights with brute force beside them and
/// the sphere's two Bevy-comparable rows.
#[cfg(unix)]
#[test]
fn no_case_option_is_the_default_run() {
    use std::process::Stdio;
    use tilelight::low_level::bench::{default_cases, BenchScene, Density};
    use tilelight::LightingMode;
    let mut child = Command::new(env!("CARGO_BIN_EXE_tilelight"))
        .args(["bench", "--width", "32", "--height", "18"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let seen = interrupt_after(&mut child, "the default run");
    let out = child.wait_with_output().unwrap();
    let line = seen.iter().find(|l| l.starts_with("the default run")).unwrap();
    let cases = default_cases();
    assert!(line.contains(&format!("{} cases at 32×18, 1 + 2 frames each", cases.len())), "{line}");
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stdout));
    let stress: Vec<_> = cases.iter().filter(|c| c.scene == BenchScene::Stress).collect();
    assert!(stress.iter().all(|c| c.density == Density::Fixed && c.motion == Motion::None));
    let counts = |l: LightingMode| stress.iter().filter(|c| c.lighting == l).map(|c| c.lights).collect::<Vec<_>>();
    assert!(counts(LightingMode::BruteForce).contains(&8), "brute force beside tiled where it fits");
    assert_eq!(counts(LightingMode::Tiled).first(), Some(&8));
    assert!(counts(LightingMode::Tiled).last().is_some_and(|&n| n >= 100_000));
    let sphere: Vec<_> = cases.iter().filter(|c| c.scene == BenchScene::Sphere).map(|c| c.lights).collect();
    assert_eq!(sphere, [1, 100_000]);
}

/// `--full` fixes its cases and size: a case or size option beside it is refused by
/// name before anything runs, not silently ignored.
#[test]
fn full_refuses_case_and_size_options() {
    for extra in
        [&["--width", "320"][..], &["--lights", "8"], &["--scene", "sphere"], &["--moving"], &["--motion", "camera"]]
    {
        let out = Command::new(env!("CARGO_BIN_EXE_tilelight")).args(["bench", "--full"]).args(extra).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--full {extra:?}: {err}");
        assert!(err.contains("cannot be used with") && err.contains(extra[0]), "--full {extra:?}: {err}");
    }
}
