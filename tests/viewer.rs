//! `tilelight view` in a real X server: each test starts its own Xvfb (the display
//! number it picks comes back through `-displayfd`), runs the viewer as a
//! subprocess with a script (an orbit, a light-count change, a resize, the fly
//! camera, the heatmap and help overlays), and checks every screenshot twice:
//! against the X server's own pixels of the window (`xwd -id`, taken while the
//! viewer waits), so presentation itself is checked and not only the swapchain
//! texture; and against `tilelight render --camera-file` of the same view and
//! size (FLIP within the golden tolerance). No X server, no xwd: the test fails
//! with the install hint, it never skips.
#![cfg(feature = "viewer")]

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

const INSTALL: &str = "apt-get install xvfb x11-apps libxkbcommon-x11-0 libxcursor1 libxrandr2 libxi6 libx11-xcb1";

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_tilelight")
}

struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "640x480x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start Xvfb ({e}): {INSTALL}"));
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).expect("Xvfb's display number");
        let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb gave no display number ({line:?})"));
        Xvfb { child, display: format!(":{n}") }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The window `id`'s pixels as the X server holds them, from `xwd` (a 24-bit ZPixmap).
fn x_grab(display: &str, id: &str) -> image::RgbaImage {
    let out = Command::new("xwd")
        .args(["-id", id, "-silent", "-display", display])
        .output()
        .unwrap_or_else(|e| panic!("cannot run xwd ({e}): {INSTALL}"));
    assert!(out.status.success(), "xwd failed: {}", String::from_utf8_lossy(&out.stderr));
    parse_xwd(&out.stdout)
}

fn parse_xwd(b: &[u8]) -> image::RgbaImage {
    let word = |i: usize| u32::from_be_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
    let (header, format, width, height) = (word(0) as usize, word(2), word(4), word(5));
    let (byte_order, bpp, row, ncolors) = (word(7), word(11), word(12) as usize, word(19) as usize);
    let masks = [word(14), word(15), word(16)];
    assert_eq!((format, bpp), (2, 32), "xwd: expected a 32-bit ZPixmap");
    let data = &b[header + 12 * ncolors..];
    let mut img = image::RgbaImage::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let p = &data[y as usize * row + 4 * x as usize..][..4];
            let v = if byte_order == 0 {
                u32::from_le_bytes([p[0], p[1], p[2], p[3]])
            } else {
                u32::from_be_bytes([p[0], p[1], p[2], p[3]])
            };
            let c = |m: u32| ((v & m) >> m.trailing_zeros()) as u8;
            img.put_pixel(x, y, image::Rgba([c(masks[0]), c(masks[1]), c(masks[2]), 255]));
        }
    }
    img
}

fn read_png(p: &Path) -> image::RgbaImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba8()
}

/// Runs the viewer on `scene_args` with `script`; grabs the window at every screenshot.
/// Returns the screenshots' paths and the grabs.
fn view(x: &Xvfb, dir: &Path, scene_args: &[&str], script: &str, frames: u32) -> Vec<(PathBuf, image::RgbaImage)> {
    std::fs::create_dir_all(dir).unwrap();
    let script_path = dir.join("script.txt");
    std::fs::write(&script_path, script).unwrap();
    let mut child = Command::new(bin())
        .arg("view")
        .args(scene_args)
        .args(["--script", script_path.to_str().unwrap(), "--shots", dir.to_str().unwrap()])
        .args(["--frames", &frames.to_string(), "--wait-on-screenshot"])
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("tilelight view");
    let mut stdin = child.stdin.take().unwrap();
    let mut grabs = Vec::new();
    let mut transcript = String::new();
    for line in BufReader::new(child.stdout.take().unwrap()).lines() {
        let line = line.unwrap();
        transcript += &line;
        transcript += "\n";
        // "wait PATH window 0xID": the frame is presented and the viewer waits for a line.
        if let Some(rest) = line.strip_prefix("wait ") {
            let (path, id) = rest.rsplit_once(" window ").expect("wait line");
            grabs.push((PathBuf::from(path), x_grab(&x.display, id)));
            writeln!(stdin).unwrap();
        }
    }
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "tilelight view failed:\n{transcript}\n{err}");
    println!("{transcript}");
    grabs
}

/// `render --camera-file` of a screenshot's view, at its size.
fn render_again(shot: &Path, scene_args: &[&str]) -> image::RgbaImage {
    let camera: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shot.with_extension("json")).unwrap()).unwrap();
    let out = shot.with_file_name(format!("{}-render.png", shot.file_stem().unwrap().to_str().unwrap()));
    let status = Command::new(bin())
        .arg("render")
        .args(scene_args)
        .args(["--width", &camera["width"].to_string(), "--height", &camera["height"].to_string()])
        .args(["--camera-file", shot.with_extension("json").to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .status()
        .expect("tilelight render");
    assert!(status.success(), "render --camera-file {}", shot.display());
    read_png(&out)
}

fn assert_same_as_x(shot: &Path, grab: &image::RgbaImage) {
    let png = read_png(shot);
    assert_eq!(png.dimensions(), grab.dimensions(), "{}: the window's size on the X server", shot.display());
    let worst =
        png.pixels().zip(grab.pixels()).map(|(a, b)| (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap()).max().unwrap();
    assert_eq!(worst, 0, "{}: the X server shows other pixels than the screenshot", shot.display());
}

#[test]
fn scripted_views_are_presented_and_render_again_offscreen() {
    let x = Xvfb::start();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    let _ = std::fs::remove_dir_all(&dir);
    // Stress at 64 lights, doubled to 128 by the script before any screenshot.
    let scene = ["--scene", "stress", "--lights", "64"];
    let after = ["--scene", "stress", "--lights", "128"];
    let script = "2 drag 80 -30\n3 wheel 1\n4 key plus\n5 screenshot orbit\n6 resize 200 120\n\
                  9 screenshot resized\n10 key tab\n11 hold w 3\n12 drag 40 0\n15 screenshot fly\n";
    let grabs = view(&x, &dir, &[&scene[..], &["--width", "160", "--height", "96"]].concat(), script, 16);
    let names: Vec<String> = grabs.iter().map(|(p, _)| p.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["orbit", "resized", "fly"]);
    let sizes: Vec<(u32, u32)> = grabs.iter().map(|(_, g)| g.dimensions()).collect();
    assert_eq!(sizes, [(160, 96), (200, 120), (200, 120)], "the resize reached the window");
    let mut cameras = Vec::new();
    for (shot, grab) in &grabs {
        assert_same_as_x(shot, grab);
        let again = render_again(shot, &after);
        let (stats, _) = tilelight::golden::flip(&read_png(shot), &again);
        println!("{}: FLIP mean {:.5}, p99 {:.5}", shot.display(), stats.mean, stats.p99);
        assert!(
            stats.within(&Default::default()),
            "{}: the window's frame differs from render's: {stats:?}",
            shot.display()
        );
        cameras.push(std::fs::read_to_string(shot.with_extension("json")).unwrap());
    }
    // The drag and the wheel moved the camera off the scene's; the flight moved it again.
    let eye = |text: &str| serde_json::from_str::<serde_json::Value>(text).unwrap()["eye"].clone();
    let start =
        tilelight::builtin::stress(tilelight::builtin::StressParams { lights: 64, ..Default::default() }).camera.eye;
    assert_ne!(eye(&cameras[0]), serde_json::json!([start.x, start.y, start.z]), "the orbit moved");
    assert_eq!(eye(&cameras[0]), eye(&cameras[1]), "a resize keeps the camera");
    assert_ne!(eye(&cameras[1]), eye(&cameras[2]), "the fly camera moved");
}

#[test]
fn the_overlays_are_drawn_over_the_frame() {
    let x = Xvfb::start();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-overlays");
    let _ = std::fs::remove_dir_all(&dir);
    let scene = ["--scene", "colonnade", "--lights", "200", "--width", "640", "--height", "360"];
    let script = "2 screenshot plain\n3 key m\n4 screenshot heat\n5 key m\n6 key h\n7 screenshot help\n";
    let grabs = view(&x, &dir, &scene, script, 8);
    for (shot, grab) in &grabs {
        assert_same_as_x(shot, grab);
    }
    let img = |n: &str| read_png(&dir.join(format!("{n}.png")));
    let (plain, heat, help) = (img("plain"), img("heat"), img("help"));
    let changed =
        |a: &image::RgbaImage, b: &image::RgbaImage| a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    let n = (plain.width() * plain.height()) as usize;
    // The heatmap tints the covered pixels (floor, pillars, far wall: 43 % of this frame)
    // and leaves the background above the hall as it was.
    assert!(changed(&plain, &heat) > n / 3, "the heatmap changed {} of {n} pixels", changed(&plain, &heat));
    let sky = |img: &image::RgbaImage| image::imageops::crop_imm(img, 0, 0, 640, 40).to_image();
    assert_eq!(changed(&sky(&plain), &sky(&heat)), 0, "the heatmap tinted the background");
    // The help sits in the top-left corner only.
    // The help is 15 lines at the top left; the frame right of x = 500 is left alone.
    let corner = |img: &image::RgbaImage| image::imageops::crop_imm(img, 500, 0, 140, 360).to_image();
    assert!(changed(&plain, &help) > 0);
    assert_eq!(changed(&corner(&plain), &corner(&help)), 0, "the help spilled beyond its corner");
}

#[test]
fn without_a_display_the_viewer_says_so() {
    let out = Command::new(bin())
        .args(["view", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("X server") || err.contains("display"), "{err}");
}
