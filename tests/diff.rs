//! Headless regression tests for a user's own scenes, through the CLI the way
//! a CI step calls it: `tilelight diff` (exit 0 within, 1 outside, 2 on bad
//! input, a difference image where the change is), `tilelight render
//! --expect` against a golden (pass, mismatch with its two images, missing,
//! --bless), and determinism: two processes render the same bytes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tilelight() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tilelight"))
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn show(out: &Output) -> String {
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{text}");
    text
}

fn diff(a: &Path, b: &Path, extra: &[&str]) -> (i32, String) {
    let out = tilelight().arg("diff").arg(a).arg(b).args(extra).output().unwrap();
    let text = show(&out);
    (out.status.code().expect("an exit code"), text)
}

/// The lab at 160×90 as PNG and EXR, from the CLI.
fn render_lab(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    let (png, exr) = (dir.join(format!("{name}.png")), dir.join(format!("{name}.exr")));
    let out = tilelight()
        .args(["render", "--scene", "lab", "--width", "160", "--height", "90", "--out"])
        .arg(&png)
        .arg("--hdr")
        .arg(&exr)
        .output()
        .unwrap();
    show(&out);
    assert!(out.status.success());
    (png, exr)
}

#[test]
fn diff_exits_by_tolerance_and_names_bad_input() {
    let d = dir("diff");
    let (png, exr) = render_lab(&d, "lab");
    assert_eq!(diff(&png, &png, &[]).0, 0, "an image against itself");
    assert_eq!(diff(&exr, &exr, &[]).0, 0, "an EXR against itself");

    let img = image::open(&png).unwrap().to_rgba8();
    // One pixel nudged: below the tolerance.
    let mut nudged = img.clone();
    nudged.get_pixel_mut(80, 45)[1] ^= 4;
    let nudged_path = d.join("nudged.png");
    nudged.save(&nudged_path).unwrap();
    let (code, text) = diff(&png, &nudged_path, &[]);
    assert_eq!(code, 0, "{text}");
    // A visible change: a dark block at (20..60, 20..50); the difference image is bright there.
    let mut changed = img.clone();
    for y in 20..50 {
        for x in 20..60 {
            changed.put_pixel(x, y, image::Rgba([0, 0, 0, 255]));
        }
    }
    let changed_path = d.join("changed.png");
    changed.save(&changed_path).unwrap();
    let out_path = d.join("difference.png");
    let (code, text) = diff(&png, &changed_path, &["--out", out_path.to_str().unwrap()]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("OUTSIDE"), "{text}");
    let map = image::open(&out_path).unwrap().to_luma8();
    let mean = |x0: u32, x1: u32, y0: u32, y1: u32| {
        let mut s = 0u64;
        for y in y0..y1 {
            for x in x0..x1 {
                s += map.get_pixel(x, y)[0] as u64;
            }
        }
        s as f64 / ((x1 - x0) * (y1 - y0)) as f64
    };
    let (inside, outside) = (mean(25, 55, 25, 45), mean(100, 150, 60, 85));
    println!("difference image: {inside:.1} inside the change, {outside:.1} away from it");
    assert!(inside > outside + 30.0, "the difference image does not show the change");
    // A loosened tolerance lets it pass.
    assert_eq!(diff(&png, &changed_path, &["--flip-mean", "1", "--flip-p99", "1"]).0, 0);

    // EXR: a changed value beyond --max-abs is outside.
    let mut hdr = image::open(&exr).unwrap().to_rgba32f();
    hdr.get_pixel_mut(10, 10)[0] += 0.01;
    let hdr_path = d.join("changed.exr");
    image::DynamicImage::ImageRgba32F(hdr).to_rgb32f().save(&hdr_path).unwrap();
    let (code, text) = diff(&exr, &hdr_path, &[]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("at (10, 10)"), "{text}");
    assert_eq!(diff(&exr, &hdr_path, &["--max-rel", "0.02"]).0, 0);
    assert_eq!(diff(&exr, &hdr_path, &["--max-rel", "1", "--max-abs", "0.001"]).0, 1);
    // A NaN is outside whatever the tolerance.
    let mut nan = image::open(&exr).unwrap().to_rgb32f();
    nan.get_pixel_mut(3, 4)[2] = f32::NAN;
    let nan_path = d.join("nan.exr");
    nan.save(&nan_path).unwrap();
    let (code, text) = diff(&exr, &nan_path, &["--max-rel", "1e30"]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("1 non-finite") && text.contains("at (3, 4)"), "{text}");
    // A tolerance of the other kind, or not a number ≥ 0, is bad input.
    assert_eq!(diff(&png, &png, &["--max-abs", "0"]).0, 2);
    assert_eq!(diff(&exr, &exr, &["--flip-mean", "0.1"]).0, 2);
    assert_eq!(diff(&exr, &exr, &["--max-rel", "NaN"]).0, 2);

    // Bad input: exit 2 with a message naming the file.
    let (code, text) = diff(&png, &exr, &[]);
    assert_eq!(code, 2);
    assert!(text.contains("different kinds"), "{text}");
    let missing = d.join("missing.png");
    let (code, text) = diff(&png, &missing, &[]);
    assert_eq!(code, 2);
    assert!(text.contains("missing.png"), "{text}");
    let small = d.join("small.png");
    image::imageops::crop_imm(&img, 0, 0, 100, 50).to_image().save(&small).unwrap();
    let (code, text) = diff(&png, &small, &[]);
    assert_eq!(code, 2);
    assert!(text.contains("160×90") && text.contains("100×50"), "{text}");
}

#[test]
fn render_expect_passes_fails_and_blesses() {
    let d = dir("expect");
    let golden = d.join("lab.png");
    let expect = |extra: &[&str]| {
        let out = tilelight()
            .args(["render", "--scene", "lab", "--width", "160", "--height", "90", "--expect"])
            .arg(&golden)
            .args(extra)
            // `TILELIGHT_BLESS=1 cargo test` blesses the project's goldens, not this test's cases.
            .env_remove("TILELIGHT_BLESS")
            .output()
            .unwrap();
        let text = show(&out);
        (out.status.code().expect("an exit code"), text)
    };
    let (code, text) = expect(&[]);
    assert_eq!(code, 1, "no golden yet: {text}");
    assert!(text.contains("missing") && text.contains("--bless"), "{text}");
    let (code, text) = expect(&["--bless"]);
    assert_eq!(code, 0, "{text}");
    assert!(golden.exists());
    let (code, text) = expect(&[]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("matches"), "{text}");
    // A perturbed golden: the render no longer matches; the two images appear beside it.
    let mut img = image::open(&golden).unwrap().to_rgba8();
    for p in img.pixels_mut() {
        p[2] = p[2].saturating_add(40);
    }
    img.save(&golden).unwrap();
    let (code, text) = expect(&[]);
    assert_eq!(code, 1, "{text}");
    assert!(d.join("lab-actual.png").exists() && d.join("lab-difference.png").exists(), "{text}");
    // Blessed again: the mismatch's two images go.
    assert_eq!(expect(&["--bless"]).0, 0);
    assert!(!d.join("lab-actual.png").exists() && !d.join("lab-difference.png").exists());
    // A failed render is 2, not a mismatch.
    let out = tilelight()
        .args(["render", "--scene", "lab", "--width", "0", "--height", "90", "--expect"])
        .arg(&golden)
        .output()
        .unwrap();
    show(&out);
    assert_eq!(out.status.code(), Some(2));

    // The project's own golden: the CLI's lab at 320×180 matches it.
    let project = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/lab_320x180.png");
    let out = tilelight()
        .args(["render", "--scene", "lab", "--width", "320", "--height", "180", "--expect"])
        .arg(&project)
        .output()
        .unwrap();
    let text = show(&out);
    assert!(out.status.success(), "{text}");
}

#[test]
fn two_processes_render_the_same_bytes() {
    let d = dir("determinism");
    let (png_a, exr_a) = render_lab(&d, "a");
    let (png_b, exr_b) = render_lab(&d, "b");
    assert_eq!(std::fs::read(&png_a).unwrap(), std::fs::read(&png_b).unwrap(), "PNGs differ between runs");
    let (a, b) = (image::open(&exr_a).unwrap().to_rgba32f(), image::open(&exr_b).unwrap().to_rgba32f());
    assert_eq!((a.dimensions(), a.as_raw().len()), (b.dimensions(), b.as_raw().len()));
    assert!(a.as_raw().iter().zip(b.as_raw()).all(|(x, y)| x.to_bits() == y.to_bits()), "EXRs differ between runs");
}
