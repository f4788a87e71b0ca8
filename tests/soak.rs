//! A CI-sized soak (`tilelight soak`, src/soak/mod.rs): a few hundred random
//! small frames with two big ones, glTF files loaded and reloaded, settings
//! and sizes changing; every frame finite, every checked frame within the f64
//! reference's bound, and the renderer's GPU memory (its own account and
//! wgpu's counters for the device) back within 10 % of the baseline at the end.

mod common;

use common::{gpu, samples_dir};
use tilelight::low_level::soak::{self, Options};
use tilelight::{AdapterRequest, GpuContext, SpecularModel};

#[test]
fn a_short_soak_stays_finite_exact_and_gives_its_memory_back() {
    // A device of its own: wgpu's counters are the device's, and other tests share `gpu()`'s.
    let _ = gpu();
    let ctx = GpuContext::new(&AdapterRequest::from_env()).expect("a second device");
    let options = Options {
        frames: 150,
        seed: 7,
        check_every: 20,
        big_every: 75,
        big_lights: 20_000,
        big_size: (640, 360),
        gltf_dir: Some(samples_dir()),
        tile_sizes: vec![16],
        speculars: vec![SpecularModel::BlinnPhong, SpecularModel::Phong],
    };
    let report = soak::run(&ctx, &options, &mut |_| {}).expect("the soak runs");
    let s = &report.summary;
    println!(
        "{} frames: baseline {} B, peak {} B, final {} B ({:.3}×); wgpu {:?} → {:?}; RSS {:?} → {:?}; \
         {} checks (worst {:.3}), {} glTF loads, {} big frames, {:.0} s",
        report.frames.len(),
        s.baseline_gpu_bytes,
        s.peak_gpu_bytes,
        s.final_gpu_bytes,
        s.final_over_baseline(),
        s.baseline_wgpu_bytes,
        s.final_wgpu_bytes,
        s.baseline_rss_bytes,
        s.final_rss_bytes,
        s.reference_checks,
        s.worst_bound_ratio,
        s.gltf_loads,
        s.big_frames,
        s.wall_s
    );
    let errors: Vec<_> = report.frames.iter().filter_map(|f| f.error.as_ref().map(|e| (f.frame, e))).collect();
    assert!(errors.is_empty(), "frames failed: {errors:?}");
    assert!(s.failures().is_empty(), "{:?}", s.failures());
    assert_eq!(s.nonfinite_frames, 0);
    assert!(s.reference_checks >= 7, "{} reference checks", s.reference_checks);
    assert_eq!(s.big_frames, 2);
    let files = std::fs::read_dir(samples_dir())
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "gltf" || x == "glb"));
    // Seed 7 loads glTF files in its random frames too (a fixed seed: the same run every time).
    assert!(s.gltf_loads > files.count(), "{} glTF loads: the warm-up's and none in the random frames", s.gltf_loads);
    assert!(s.peak_gpu_bytes > 4 * s.baseline_gpu_bytes, "the big frames held {} bytes", s.peak_gpu_bytes);
    assert!(s.final_over_baseline() <= 1.1);
    // wgpu's own count of the device's memory (the scene's meshes and images, the host's target
    // included) comes back as the renderer's does.
    let (base, end) = (s.baseline_wgpu_bytes.expect("counters"), s.final_wgpu_bytes.expect("counters"));
    // The renderer never counts more than the device holds.
    assert!(
        base > s.baseline_gpu_bytes,
        "wgpu counts {base} bytes on the device, the renderer {}",
        s.baseline_gpu_bytes
    );
    assert!(end as f64 <= base as f64 * 1.1, "wgpu's device bytes: {base} at the baseline, {end} at the end");
    // The JSON has what the issue names.
    let json = report.to_json();
    for key in [
        "baseline_gpu_bytes",
        "peak_gpu_bytes",
        "final_gpu_bytes",
        "baseline_rss_bytes",
        "peak_rss_bytes",
        "final_rss_bytes",
        "nonfinite_frames",
        "reference_failures",
    ] {
        assert!(!json["summary"][key].is_null(), "summary.{key} missing");
    }
    let frames = json["frames"].as_array().unwrap();
    assert_eq!(frames.len(), report.frames.len());
    assert!(frames.iter().all(|f| f["gpu_bytes"].is_u64() && f["frame"].is_u64() && !f["rss_bytes"].is_null()));
}
