//! The browser page (web/) in a real headless Chromium on its WebGPU adapter
//! (SwiftShader), against `tilelight render` of the same scene on the native
//! adapter: the lab, a 10,000-light stress frame and a textured glTF file
//! dropped on the page (a DragEvent through its drop handler), each 320×180.
//!
//! The test builds the page (web/build.sh), serves it on 127.0.0.1, starts
//! Chromium on it in the page's test mode (`report=`: after a few frames the page
//! POSTs its canvas, read in the task that drew it, and its status) and compares
//! the canvas with the native PNG by FLIP. SwiftShader and llvmpipe are
//! different implementations: their sRGB encodings round about one channel in
//! seven to a neighbouring 8-bit value, and a few edge pixels are rasterized
//! differently. Measured (2026-12-18, Chromium 156, SwiftShader against lavapipe):
//! mean FLIP 0.0100 (lab), 0.0051 (stress), 0.0139 (duck); p99 0.024–0.026. The
//! bounds, [`FLIP_MEAN`] and [`FLIP_P99`], are about twice the largest: the lab
//! rendered 0.3 stops brighter is 0.198 (p99 0.273) from the canvas, and a wrong
//! light, material or camera moves whole regions.
//!
//! It fails, never skips, without Chromium, its WebGPU adapter, the wasm target or
//! wasm-bindgen: `.ci/run` installs them. `TILELIGHT_CHROMIUM` names the browser.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const FLIP_MEAN: f32 = 0.03;
const FLIP_P99: f32 = 0.06;
const WIDTH: u32 = 320;
const HEIGHT: u32 = 180;

/// Chromium's WebGPU on SwiftShader, canvas included: without the Vulkan flags
/// headless Chromium cannot make the canvas's swap-chain images and loses the device.
const CHROMIUM_FLAGS: &[&str] = &[
    "--headless=new",
    "--no-sandbox",
    "--enable-unsafe-webgpu",
    "--use-webgpu-adapter=swiftshader",
    "--enable-features=Vulkan",
    "--use-vulkan=swiftshader",
    "--use-angle=vulkan",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-gpu-watchdog",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("TILELIGHT_CHROMIUM") {
        return PathBuf::from(p);
    }
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        if let Ok(out) = Command::new("sh").args(["-c", &format!("command -v {name}")]).output() {
            let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
            if out.status.success() && !path.is_empty() {
                return PathBuf::from(path);
            }
        }
    }
    panic!(
        "no Chromium found: install it (`apt-get install -y chromium` on Debian; .ci/run does) or set \
         TILELIGHT_CHROMIUM to the browser's path"
    );
}

/// Builds web/dist once for the test binary: the tests run in parallel, and a second
/// build would replace the folder under the first one's browser.
fn build_page() {
    static BUILT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    let built = BUILT.get_or_init(|| {
        let out = Command::new("bash").arg(root().join("web/build.sh")).output().map_err(|e| e.to_string())?;
        if out.status.success() {
            return Ok(());
        }
        Err(format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
    });
    if let Err(e) = built {
        panic!("web/build.sh failed:\n{e}");
    }
}

/// A static server for web/dist and the glTF samples, and the page's reports.
struct Server {
    port: u16,
    reports: mpsc::Receiver<serde_json::Value>,
}

fn serve() -> Server {
    let listener = TcpListener::bind("127.0.0.1:0").expect("cannot listen on 127.0.0.1");
    let port = listener.local_addr().unwrap().port();
    let (tx, reports) = mpsc::channel();
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            let tx = tx.clone();
            std::thread::spawn(move || {
                let _ = answer(stream, &tx);
            });
        }
    });
    Server { port, reports }
}

fn answer(stream: TcpStream, reports: &mpsc::Sender<serde_json::Value>) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut line = String::new();
    reader.read_line(&mut line)?;
    let mut parts = line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let mut length = 0usize;
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header)? == 0 || header.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = header.split_once(':') {
            if k.eq_ignore_ascii_case("content-length") {
                length = v.trim().parse().unwrap_or(0);
            }
        }
    }
    let mut stream = stream;
    let path = target.split('?').next().unwrap_or("/");
    if method == "POST" && path == "/report" {
        let mut body = vec![0; length];
        reader.read_exact(&mut body)?;
        if let Ok(v) = serde_json::from_slice(&body) {
            let _ = reports.send(v);
        }
        return stream.write_all(b"HTTP/1.1 204 No Content\r\nConnection: close\r\n\r\n");
    }
    let file = match path.strip_prefix("/samples/") {
        Some(name) => samples().join(name),
        None => root().join("web/dist").join(if path == "/" { "index.html" } else { path.trim_start_matches('/') }),
    };
    let kind = match file.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        _ => "application/octet-stream",
    };
    // Paths stay under the two folders: a request with `..` is refused.
    match (path.contains(".."), std::fs::read(&file)) {
        (false, Ok(bytes)) => {
            let head = format!(
                "HTTP/1.1 200 OK\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                bytes.len()
            );
            stream.write_all(head.as_bytes())?;
            stream.write_all(&bytes)
        }
        _ => stream.write_all(b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"),
    }
}

fn samples() -> PathBuf {
    std::env::var_os("TILELIGHT_GLTF_SAMPLES")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/gltf-samples"))
}

fn out_dir() -> PathBuf {
    let d = root().join("target/browser");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Kills the browser however the test ends (its GPU and renderer processes end with it:
/// they exit when the browser's IPC channel closes). Not by process group: a
/// `kill -KILL -PGID` from here, in this project's sandbox, took the whole session down.
struct Browser(Child);

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The page's report for `query`, the browser's log beside it; a page that failed fails the test.
fn page_report(server: &Server, name: &str, query: &str) -> serde_json::Value {
    let report = page_report_or_error(server, name, query);
    if let Some(e) = report.get("error") {
        panic!("{name}: the page failed: {e} (Chromium's log: target/browser/{name}-chromium.log)");
    }
    report
}

/// The page's report for `query`: `{"error": …}` where it failed.
fn page_report_or_error(server: &Server, name: &str, query: &str) -> serde_json::Value {
    let dir = out_dir();
    let profile = dir.join(format!("profile-{name}"));
    let _ = std::fs::remove_dir_all(&profile);
    let log = std::fs::File::create(dir.join(format!("{name}-chromium.log"))).unwrap();
    let url = format!("http://127.0.0.1:{}/index.html?{query}&report=/report", server.port);
    // Whatever an earlier case's page posted after its report is not this case's.
    while server.reports.try_recv().is_ok() {}
    let child = Command::new(chromium())
        .args(CHROMIUM_FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--window-size={},{}", WIDTH + 400, HEIGHT + 200))
        .arg(&url)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start Chromium: {e}"));
    let _browser = Browser(child);
    server.reports.recv_timeout(Duration::from_secs(300)).unwrap_or_else(|_| {
        panic!(
            "{name}: the page sent no report within 300 s ({url}); Chromium's log is in target/browser/{name}-chromium.log"
        )
    })
}

fn canvas_png(report: &serde_json::Value, name: &str) -> image::RgbaImage {
    let url = report["png"].as_str().expect("the report has no png");
    let data = url.strip_prefix("data:image/png;base64,").expect("the canvas is not a PNG data URL");
    let bytes = base64::decode(data).expect("the canvas's data URL is not base64");
    let png = image::load_from_memory(&bytes).expect("the canvas is not a PNG").to_rgba8();
    png.save(out_dir().join(format!("{name}-web.png"))).unwrap();
    png
}

fn native_png(name: &str, args: &[&str]) -> image::RgbaImage {
    let path = out_dir().join(format!("{name}-native.png"));
    let out = Command::new(env!("CARGO_BIN_EXE_tilelight"))
        .arg("render")
        .args(args)
        .args(["--width", &WIDTH.to_string(), "--height", &HEIGHT.to_string(), "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success(), "tilelight render failed: {}", String::from_utf8_lossy(&out.stderr));
    image::open(&path).unwrap().to_rgba8()
}

fn compare(name: &str, web: &image::RgbaImage, native: &image::RgbaImage, status: &serde_json::Value) {
    assert_eq!(web.dimensions(), (WIDTH, HEIGHT), "{name}: the canvas's size");
    let (stats, map) = tilelight::golden::flip(native, web);
    map.save(out_dir().join(format!("{name}-flip.png"))).unwrap();
    println!(
        "{name}: mean FLIP {:.4}, p99 {:.4} (bounds {FLIP_MEAN}, {FLIP_P99}); page on {}: frame {} ms, GPU {} ms",
        stats.mean, stats.p99, status["adapter"], status["frame_ms"], status["gpu_ms"]
    );
    assert!(
        stats.mean <= FLIP_MEAN && stats.p99 <= FLIP_P99,
        "{name}: the canvas differs from tilelight render: mean FLIP {} (≤ {FLIP_MEAN}), p99 {} (≤ {FLIP_P99}); \
         see target/browser/{name}-{{web,native,flip}}.png",
        stats.mean,
        stats.p99
    );
}

#[test]
fn the_page_renders_what_tilelight_render_does() {
    let browser = chromium();
    assert!(Path::new(&browser).exists(), "{} does not exist", browser.display());
    build_page();
    let server = serve();
    let cases: [(&str, &str, Vec<&str>, usize); 3] = [
        ("lab", "scene=lab", vec!["--scene", "lab"], 7),
        ("stress", "scene=stress&lights=10000", vec!["--scene", "stress", "--lights", "10000"], 10_000),
        ("duck", "drop=/samples/Duck.gltf", vec![], 0),
    ];
    let duck = samples().join("Duck.gltf");
    for (name, query, args, lights) in cases {
        let query = format!("{query}&width={WIDTH}&height={HEIGHT}&frames=3");
        let report = page_report(&server, name, &query);
        let status = &report["status"];
        assert_eq!(status["width"], WIDTH, "{name}: {status}");
        assert!(status["frame"].as_u64().unwrap_or(0) >= 3, "{name}: {status}");
        if name != "duck" {
            assert_eq!(status["lights"], lights, "{name}: {status}");
            assert_eq!(status["lists"], "depth-mask culling, 16-px tiles", "{name}: {status}");
        }
        let web = canvas_png(&report, name);
        let mut args = args.clone();
        let duck_path = duck.to_string_lossy().into_owned();
        if name == "duck" {
            args.push(&duck_path);
        }
        let native = native_png(name, &args);
        compare(name, &web, &native, status);
    }
}

/// Bad input in the page is an error it reports, and nothing is drawn from it: a glTF file
/// whose buffer is a separate file (the page has no file system to read it from).
#[test]
fn a_file_the_page_cannot_read_is_a_clear_error() {
    build_page();
    let server = serve();
    let report = page_report_or_error(&server, "external", "drop=/samples/LightsSpot.gltf&width=64&height=36");
    let error = report["error"].as_str().unwrap_or_else(|| panic!("no error in {report}"));
    assert!(error.contains("LightsSpot.gltf") && error.contains("LightsSpot.bin"), "{error}");
}
