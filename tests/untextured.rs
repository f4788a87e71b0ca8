//! Untextured scenes render bit-identically to before textures existed: the
//! G-buffer and lighting passes are specialized with the texture path left out.

mod common;

use tilelight::gltf::{load, LoadOptions};
use tilelight::{builtin, LightingMode, RenderSettings, Scene, SpecularModel};

/// FNV-1a over the HDR image's f32 bits. Alpha is hashed as 1, what every
/// pixel held when the hashes were taken: since 2026-12-17 it is coverage (0
/// where the background shows, for hosts), which leaves RGB, what this test
/// guards, as it was.
fn hash_hdr(scene: &Scene, settings: RenderSettings, w: u32, h: u32) -> u64 {
    let r = common::render(scene, settings, w, h);
    let mut hsh: u64 = 0xcbf29ce484222325;
    for px in &r.hdr.pixels {
        for c in [px[0], px[1], px[2], 1.0] {
            for b in c.to_bits().to_le_bytes() {
                hsh ^= b as u64;
                hsh = hsh.wrapping_mul(0x100000001b3);
            }
        }
    }
    hsh
}

fn cases() -> Vec<(&'static str, Scene, RenderSettings)> {
    let brute_phong =
        RenderSettings { lighting: LightingMode::BruteForce, specular: SpecularModel::Phong, ..Default::default() };
    let boxed = load(common::samples_dir().join("Box.gltf"), &LoadOptions::default()).unwrap().scene;
    vec![
        ("lab tiled", builtin::lab(), RenderSettings::default()),
        ("lab brute phong", builtin::lab(), brute_phong),
        (
            "stress 300",
            builtin::stress(builtin::StressParams { lights: 300, ..Default::default() }),
            RenderSettings::default(),
        ),
        ("Box.gltf", boxed, RenderSettings::default()),
    ]
}

/// FNV-1a of each case's 160×90 HDR image, rendered by commit 1950f5b (before
/// textures) on llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, 2026-12-14.
/// A later change that alters untextured frames on purpose (the lighting
/// model, binning) must recompute these at its own commit and say so.
const BEFORE: &[(&str, u64)] = &[
    ("lab tiled", 0x7a505e41c701ff96),
    ("lab brute phong", 0xc1b619bf8b2d2a91),
    ("stress 300", 0x3f025bbd66a47bd8),
    ("Box.gltf", 0x1c4f1fda49ffece9),
];

/// The adapter the hashes were taken on: llvmpipe's code generation follows the
/// host CPU and LLVM version, so elsewhere a frame may differ in its last bits.
const HASH_ADAPTER: &str = "llvmpipe (LLVM 15.0.6, 256 bits)";

#[test]
fn untextured_frames_are_bit_identical_to_before_textures() {
    let adapter = common::gpu().adapter_name();
    let comparable = adapter.starts_with(HASH_ADAPTER);
    let mut differ = Vec::new();
    for ((name, scene, settings), (want_name, want)) in cases().into_iter().zip(BEFORE) {
        assert_eq!(name, *want_name);
        let got = hash_hdr(&scene, settings, 160, 90);
        println!("{name}: HDR hash {got:#018x} (before textures: {want:#018x})");
        if got != *want {
            differ.push(name);
        }
    }
    if comparable {
        assert!(differ.is_empty(), "untextured frames changed: {differ:?}");
    } else {
        println!("adapter {adapter} is not {HASH_ADAPTER}: the stored hashes do not apply, only printed");
    }
}

#[test]
fn untextured_scenes_use_the_untextured_variants() {
    // The key leaves the texture path out; a scene that needs it gets it.
    let ctx = common::gpu();
    let mut scene = builtin::lab();
    let mut r = tilelight::Renderer::new(&ctx.device, &ctx.queue, RenderSettings::default()).unwrap();
    r.load_scene(&scene).unwrap();
    let target = tilelight::headless::Offscreen::new(&ctx.device, 32, 18, wgpu::TextureFormat::Rgba8UnormSrgb);
    let info = r.render(&scene, &target.target()).unwrap();
    assert!(!info.key.textured && !info.key.emissive);
    let gb = r.read_gbuffer().unwrap();
    assert!(gb.emissive.is_none());
    // Covered pixels are white in an untextured G-buffer.
    assert!(gb.position.iter().all(|p| p[3] == 0 || p[3] == u32::MAX));
    scene.materials[0].emissive = glam::DVec3::splat(0.25);
    let info = r.render(&scene, &target.target()).unwrap();
    assert!(info.key.textured && info.key.emissive);
}
