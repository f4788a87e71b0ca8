//! The command line end to end: the render command writes the PNG,
//! the HDR EXR and the dump, and the dump alone is enough to recompute the
//! lighting. Also: clear errors for bad arguments and a missing adapter.

use std::path::Path;
use std::process::Command;

use glam::DVec3;
use serde_json::Value;
use tilelight::low_level::frame::{ViewLight, ViewLightKind, ViewLights};
use tilelight::low_level::reference::{add_emission, shade, SurfaceMaterial};
use tilelight::scene::Attenuation;
use tilelight::SpecularModel;

fn tilelight() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tilelight"))
}

fn exr(path: &Path) -> image::Rgba32FImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba32f()
}

fn v3(v: &Value) -> DVec3 {
    DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
}

fn light_from_json(l: &Value) -> ViewLight {
    let kind = match l["kind"].as_str().unwrap() {
        "directional" => ViewLightKind::Directional,
        "point" => ViewLightKind::Point,
        "spot" => ViewLightKind::Spot,
        k => panic!("kind {k}"),
    };
    let att = l
        .get("attenuation")
        .map(|a| Attenuation::new(a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap()));
    ViewLight {
        kind,
        source: l["index"].as_u64().unwrap() as usize,
        position: l.get("position").map(v3).unwrap_or_default(),
        to_light: l.get("to_light").map(v3).unwrap_or_default(),
        ambient: v3(&l["ambient"]),
        diffuse: v3(&l["diffuse"]),
        specular: v3(&l["specular"]),
        attenuation: att.unwrap_or(Attenuation::NONE),
        range: l.get("range").and_then(Value::as_f64),
        cos_inner: l.get("cos_inner").and_then(Value::as_f64).unwrap_or(0.0),
        cos_outer: l.get("cos_outer").and_then(Value::as_f64).unwrap_or(0.0),
    }
}

#[test]
fn render_writes_png_hdr_and_a_dump_that_recomputes_the_image() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_render");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (png, hdr, dump) = (dir.join("lab.png"), dir.join("lab.exr"), dir.join("d"));
    let out = tilelight()
        .args(["render", "--scene", "lab", "--width", "640", "--height", "360", "--out"])
        .arg(&png)
        .arg("--hdr")
        .arg(&hdr)
        .arg("--dump")
        .arg(&dump)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success());
    assert!(stdout.contains("adapter:") && stdout.contains("1 directional + 7 point/spot lights"));

    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (640, 360));
    let radiance = exr(&hdr);
    assert_eq!(radiance.dimensions(), (640, 360));

    // Recompute the lighting from the dump alone and compare with the HDR EXR.
    let (covered, lights) = recompute_from_dump(&dump, &radiance, 7);
    assert_eq!(lights, (1, 7));
    assert!(covered > 1500);
}

/// Shades every `step`-th pixel from the dump's EXRs and scene.json alone (the
/// emission added after the lights) and checks it against the HDR EXR within
/// the stated bound; returns the pixels checked and the (directional, point/spot) light counts.
fn recompute_from_dump(dump: &Path, radiance: &image::Rgba32FImage, step: usize) -> (usize, (usize, usize)) {
    let (w, h) = radiance.dimensions();
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dump.join("scene.json")).unwrap()).unwrap();
    assert_eq!(json["format"], "tilelight-dump");
    assert_eq!(json["version"], 3);
    assert_eq!(json["settings"]["specular"], "blinn-phong");
    let mut lights = ViewLights::default();
    for l in json["lights"].as_array().unwrap() {
        let vl = light_from_json(l);
        if vl.kind == ViewLightKind::Directional {
            lights.directional.push(vl);
        } else {
            lights.local.push(vl);
        }
    }
    let ambient = v3(&json["ambient"]);
    let (pos, nrm, ka, kd, ks, shin, emissive) = (
        exr(&dump.join("position.exr")),
        exr(&dump.join("normal.exr")),
        exr(&dump.join("ka.exr")),
        exr(&dump.join("kd.exr")),
        exr(&dump.join("ks.exr")),
        exr(&dump.join("shininess.exr")),
        exr(&dump.join("emissive.exr")),
    );
    let rgb = |img: &image::Rgba32FImage, x, y| {
        let p = img.get_pixel(x, y);
        DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    };
    let mut covered = 0;
    let mut worst: f64 = 0.0;
    for y in (0..h).step_by(step) {
        for x in (0..w).step_by(step) {
            if pos.get_pixel(x, y)[3] == 0.0 {
                assert_eq!(nrm.get_pixel(x, y)[3], -1.0, "background pixels have material -1");
                continue;
            }
            covered += 1;
            let m = SurfaceMaterial {
                ka: rgb(&ka, x, y),
                kd: rgb(&kd, x, y),
                ks: rgb(&ks, x, y),
                shininess: shin.get_pixel(x, y)[0] as f64,
            };
            let mut s = shade(ambient, &lights, rgb(&pos, x, y), rgb(&nrm, x, y), false, &m, SpecularModel::BlinnPhong);
            add_emission(&mut s, rgb(&emissive, x, y));
            let err = (s.color - rgb(radiance, x, y)).abs().max_element();
            worst = worst.max(err / s.bound);
            assert!(
                err <= s.bound,
                "{}: pixel ({x}, {y}): dump recomputes {:?}, EXR has {:?}",
                dump.display(),
                s.color,
                rgb(radiance, x, y)
            );
        }
    }
    println!("{}: {covered} sampled pixels recomputed from the dump, max error/bound {worst:.3}", dump.display());
    (covered, (lights.directional.len(), lights.local.len()))
}

#[test]
fn textured_emissive_dump_recomputes_the_image() {
    // BoxTextured (a textured metal: K_d, K_a and the tinted K_s per pixel) made emissive by its own logo.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_textured");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let samples = std::env::var_os("TILELIGHT_GLTF_SAMPLES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples"));
    let mut j: Value =
        serde_json::from_str(&std::fs::read_to_string(samples.join("BoxTextured.gltf")).unwrap()).unwrap();
    j["materials"][0]["emissiveFactor"] = serde_json::json!([0.2, 0.1, 0.05]);
    j["materials"][0]["emissiveTexture"] = serde_json::json!({"index": 0});
    let file = dir.join("glowing.gltf");
    std::fs::write(&file, serde_json::to_vec(&j).unwrap()).unwrap();
    let (hdr, dump) = (dir.join("g.exr"), dir.join("d"));
    let out = tilelight()
        .arg("render")
        .arg(&file)
        .args(["--width", "160", "--height", "90", "--lighting", "brute", "--add-lights", "6", "--out"])
        .arg(dir.join("g.png"))
        .arg("--hdr")
        .arg(&hdr)
        .arg("--dump")
        .arg(&dump)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success());
    assert!(stdout.contains("textured: true, emissive: true"), "{stdout}");
    let emission = exr(&dump.join("emissive.exr"));
    assert!(emission.pixels().filter(|p| p[0] > 0.05).count() > 500, "the emission is in the dump");
    let (covered, _) = recompute_from_dump(&dump, &exr(&hdr), 1);
    assert!(covered > 1500);
}

#[test]
fn bad_arguments_are_clear_errors() {
    let out =
        tilelight().args(["render", "--radius", "-1", "--scene", "stress", "--out", "/dev/null"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--radius must be finite and > 0"));
    let out = tilelight().args(["render", "--scene", "nope", "--out", "x.png"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid value 'nope'"));
    let out = tilelight().args(["soak", "--frames", "1", "--tile-sizes", "16,12"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--tile-sizes: 12 is not one of [8, 16, 32]"));
    let out = tilelight().args(["soak", "--frames", "1", "--big-width", "0"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--big-width and --big-height must be > 0"));
}

#[test]
fn missing_adapter_says_how_to_install_one() {
    let out = tilelight().args(["info", "--adapter", "no-such-adapter-anywhere"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    let out = tilelight().args(["render", "--adapter", "no-such-adapter-anywhere", "--out", "x.png"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("mesa-vulkan-drivers"));
}

fn run_render(args: &[&str]) -> String {
    let out = tilelight().arg("render").args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "render {args:?} failed");
    stdout
}

/// `render --scene stress --lights 2048 --cutoff 0` equals `--lighting brute`
/// (at 320×180 here; `TILELIGHT_CLI_SIZE=1280x720` runs it at the size).
#[test]
fn stress_without_cutoff_equals_brute_force() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_brute");
    std::fs::create_dir_all(&dir).unwrap();
    let size = std::env::var("TILELIGHT_CLI_SIZE").unwrap_or_else(|_| "320x180".into());
    let (w, h) = size.split_once('x').expect("TILELIGHT_CLI_SIZE is WxH");
    let (tiled, brute) = (dir.join("tiled.exr"), dir.join("brute.exr"));
    let common = ["--scene", "stress", "--lights", "2048", "--width", w, "--height", h];
    let t = [&common[..], &["--cutoff", "0", "--out", "/dev/null", "--hdr", tiled.to_str().unwrap()]].concat();
    let b = [&common[..], &["--lighting", "brute", "--out", "/dev/null", "--hdr", brute.to_str().unwrap()]].concat();
    assert!(run_render(&t).contains("tiled lighting"));
    assert!(run_render(&b).contains("brute lighting"));
    let (a, b) = (exr(&tiled), exr(&brute));
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    println!("stress 2048 at {size}, ε = 0: tiled vs brute force, {differing} pixels differ");
    assert_eq!(differing, 0, "the tiled image must be the brute-force image, bit for bit");
}

/// The dumps of a tiled stress frame (each culling strategy) and of a
/// 100,000-light sphere frame hold lists that contain the exact sets recomputed
/// from the dumped files alone (for clusters: the lights reaching each
/// cluster's volume, from the dumped slice table and frustum).
#[test]
fn tiled_dumps_hold_the_exact_sets() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_tiles");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let stress = ["--scene", "stress", "--lights", "2048"];
    for (name, args, tightest) in [
        ("stress", stress.to_vec(), 1.25),
        ("stress_tiles", [&stress[..], &["--culling", "tiles"]].concat(), 1.4),
        ("stress_clusters", [&stress[..], &["--culling", "clusters"]].concat(), 1.25),
        ("sphere", vec!["--scene", "sphere", "--lights", "100000"], 1.25),
    ] {
        let dump = dir.join(name);
        let heat = dir.join(format!("{name}_heatmap.png"));
        let size = ["--width", "320", "--height", "180", "--out", "/dev/null", "--dump", dump.to_str().unwrap()];
        let stdout = run_render(&[&args[..], &size[..], &["--heatmap", heat.to_str().unwrap()]].concat());
        assert!(stdout.contains("lights per tile") && stdout.contains("light-pixel pairs evaluated"));
        let check = tilelight::low_level::binning::check_dump(&dump).unwrap();
        println!("{name}: {}", check.summary());
        assert!(check.missing.is_empty(), "{name}: lists miss {:?}", &check.missing[..check.missing.len().min(10)]);
        assert!(check.malformed.is_empty(), "{name}: malformed lists in tiles {:?}", check.malformed);
        assert!(
            check.exact_entries > 500 && check.tightness() <= tightest,
            "{name}: tightness {:.3}",
            check.tightness()
        );
        let status = tilelight().args(["check-dump", dump.to_str().unwrap()]).status().unwrap();
        assert_eq!(status.code(), Some(0), "{name}: `tilelight check-dump` on a good dump");
        let img = image::open(&heat).unwrap();
        assert_eq!(img.width(), 320);
        assert!(img.height() > 180, "the heatmap has its colour bar below the image");
    }
    // A dump that lost a list fails the check: empty the longest one (its cell surely has exact entries).
    for name in ["stress", "stress_clusters"] {
        let read = |file: &str| -> Vec<u32> {
            std::fs::read(dir.join(name).join(file))
                .unwrap()
                .chunks(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let (offsets, lights) = (read("tile_offsets.bin"), read("tile_lights.bin"));
        let t = (0..offsets.len() - 1).max_by_key(|t| offsets[t + 1] - offsets[*t]).unwrap();
        let (a, b) = (offsets[t] as usize, offsets[t + 1] as usize);
        let kept: Vec<u32> = lights[..a].iter().chain(&lights[b..]).copied().collect();
        let shifted: Vec<u32> =
            offsets.iter().enumerate().map(|(i, &o)| if i > t { o - (b - a) as u32 } else { o }).collect();
        let write = |file: &str, v: &[u32]| {
            std::fs::write(dir.join(name).join(file), v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())
                .unwrap()
        };
        write("tile_lights.bin", &kept);
        write("tile_offsets.bin", &shifted);
        let broken = tilelight::low_level::binning::check_dump(&dir.join(name)).unwrap();
        assert!(broken.missing.iter().any(|(cell, _)| *cell == t), "{name}: the check must notice cell {t}'s loss");
        let status = tilelight().args(["check-dump", dir.join(name).to_str().unwrap()]).status().unwrap();
        assert_eq!(status.code(), Some(1), "{name}: `tilelight check-dump` on a dump that lost a list");
    }
    let status = tilelight().args(["check-dump", dir.join("nowhere").to_str().unwrap()]).status().unwrap();
    assert_eq!(status.code(), Some(2), "`tilelight check-dump` on a folder that is not a dump");
}

/// `tilelight accuracy` prints a row for every switch, stays within each
/// switch's own bound (else it fails), and writes the JSON, the table, the
/// plot and the FLIP maps; `render` takes every switch as a flag.
#[test]
fn accuracy_prints_every_switch_and_writes_its_files() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_accuracy");
    let _ = std::fs::remove_dir_all(&dir);
    let out = tilelight()
        .args(["accuracy", "--scene", "lab", "--width", "64", "--height", "36", "--frames", "1"])
        .args(["--gouraud-segments", "12", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let names = tilelight::low_level::accuracy::run::switches(&[12]);
    for sw in &names {
        assert!(stdout.contains(&format!("| {} |", sw.name)), "no row for {} in\n{stdout}", sw.name);
    }
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("accuracy.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), names.len());
    for f in ["accuracy.md", "frontier.png", "diff/lab_exact_flip.png", "diff/lab_gouraud-12_flip.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let png = dir.join("switches.png");
    let out = tilelight()
        .args(["render", "--scene", "lab", "--width", "32", "--height", "18", "--specular", "blinn-phong-4n"])
        .args(["--viewer", "infinite", "--shading", "gouraud", "--sphere-segments", "16", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(png.is_file());
}
