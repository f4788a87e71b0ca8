//! Without a GPU: every WGSL entry file composes and validates with naga
//! under every permutation of its defines, the preprocessor rejects broken
//! input, and the WGSL structs match their Rust `#[repr(C)]` mirrors.

use std::mem::{offset_of, size_of};

use tilelight::low_level::gpu::types::*;
use tilelight::low_level::probe::GpuProbeCase;
use tilelight::low_level::shader::{compose, ENTRY_FILES, SOURCES};

fn parse_and_validate(label: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    // F16 variants need what SHADER_F16 devices have.
    let caps = naga::valid::Capabilities::default()
        | naga::valid::Capabilities::SHADER_FLOAT16
        | naga::valid::Capabilities::FLOAT64;
    let mut validator = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps);
    if let Err(e) = validator.validate(&module) {
        panic!("{label}: {}", e.emit_to_string(src));
    }
    module
}

/// Every set of every file but lighting.wgsl, whose sets are cut to those a
/// key can have (`shader::lighting_variant_reachable`, which the lighting pass
/// asserts in debug builds), unless `TILELIGHT_ALL_VARIANTS=1`.
fn reachable(file: &str, set: &[&str]) -> bool {
    file != "lighting.wgsl"
        || std::env::var("TILELIGHT_ALL_VARIANTS").is_ok_and(|v| v == "1")
        || tilelight::low_level::shader::lighting_variant_reachable(set)
}

/// Every reachable combination of every entry file's defines, split across
/// the machine's threads.
#[test]
fn every_variant_validates() {
    let jobs: Vec<(&str, Vec<&str>)> = ENTRY_FILES
        .iter()
        .flat_map(|(file, defines)| {
            (0..(1u32 << defines.len())).map(move |mask| {
                let set = defines.iter().enumerate().filter(|(i, _)| mask & (1 << i) != 0).map(|(_, d)| *d);
                (*file, set.collect::<Vec<_>>())
            })
        })
        .filter(|(file, set)| reachable(file, set))
        .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        for t in 0..threads {
            let jobs = &jobs;
            s.spawn(move || {
                for (file, set) in jobs.iter().skip(t).step_by(threads) {
                    let label = format!("{file} {set:?}");
                    let src = compose(file, set).unwrap_or_else(|e| panic!("{label}: {e}"));
                    parse_and_validate(&label, &src);
                }
            });
        }
    });
    println!("{} shader variants validated", jobs.len());
    let lighting = jobs.iter().filter(|(f, _)| *f == "lighting.wgsl").count();
    assert!(lighting >= 3456, "{lighting} lighting variants");
    assert!(jobs.len() >= lighting + 8 + 2 + 4 + 2 + 2 + 4 + 4 + 4 + 128);
}

#[test]
fn every_source_is_used_and_opens_with_a_purpose_line() {
    for (path, src) in SOURCES {
        let first = src.lines().next().unwrap_or("");
        assert!(first.starts_with("// ") && first.len() > 20, "{path} must open with a one-line purpose comment");
        let used = ENTRY_FILES.iter().any(|(f, _)| f == path)
            || SOURCES.iter().any(|(_, s)| s.contains(&format!("#include \"{path}\"")));
        assert!(used, "{path} is neither an entry file nor included");
    }
    // Every file on disk is registered.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders");
    let mut on_disk = Vec::new();
    for entry in walk(std::path::Path::new(dir)) {
        on_disk.push(entry.strip_prefix(dir).unwrap().to_string_lossy().trim_start_matches('/').to_string());
    }
    for f in &on_disk {
        assert!(SOURCES.iter().any(|(p, _)| p == f), "shaders/{f} is not in shader::SOURCES");
    }
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else if p.extension().is_some_and(|x| x == "wgsl") {
            out.push(p);
        }
    }
    out
}

#[test]
fn preprocessor_rejects_broken_input() {
    assert!(compose("no_such.wgsl", &[]).is_err());
    // The conditionals select code: the Phong branch only appears with PHONG.
    let blinn = compose("lighting.wgsl", &["HAS_LOCAL"]).unwrap();
    let phong = compose("lighting.wgsl", &["HAS_LOCAL", "PHONG"]).unwrap();
    assert!(blinn.contains("inverseSqrt(len2)") && !blinn.contains("2.0 * n_dot_l * n - l"));
    assert!(phong.contains("2.0 * n_dot_l * n - l"));
    // Specialization removes code: no spot test without HAS_SPOT.
    assert!(!blinn.contains("LIGHT_SPOT) {"));
    assert!(compose("lighting.wgsl", &["HAS_LOCAL", "HAS_SPOT"]).unwrap().contains("LIGHT_SPOT) {"));
    // Includes are pasted once.
    assert_eq!(blinn.matches("struct Frame {").count(), 1);
}

/// (WGSL struct, Rust size, Rust member offsets in declaration order).
type Layout = (&'static str, usize, Vec<(&'static str, usize)>);

fn rust_layouts() -> Vec<Layout> {
    macro_rules! layout {
        ($wgsl:literal, $t:ty, [$($f:ident),*]) => {
            ($wgsl, size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
        };
    }
    vec![
        layout!(
            "Frame",
            GpuFrame,
            [
                proj, ambient, ortho, background, n_dir, size, n_local, exposure, tonemap, tile_size, tiles_x, tiles_y,
                origin, far_depth, _pad0, depth_rows
            ]
        ),
        layout!("Material", GpuMaterial, [ka, shininess, kd, alpha, ks, _pad1, ks_tint, _pad2]),
        layout!(
            "Surface",
            GpuSurface,
            [
                base_uv0,
                base_uv1,
                emissive_uv0,
                emissive_uv1,
                emissive,
                alpha,
                alpha_cutoff,
                base_set,
                emissive_set,
                _pad0
            ]
        ),
        layout!(
            "Light",
            GpuLight,
            [
                position, kind, to_light, inv_range, ambient, c0, diffuse, c1, specular, c2, cos_inner, cos_outer,
                source, _pad0
            ]
        ),
        layout!("Instance", GpuInstance, [model_view, normal_matrix, material, mirrored, _pad1, _pad2]),
        layout!("ProbeCase", GpuProbeCase, [p, ortho, n, _pad0, light, material]),
        layout!(
            "BinParams",
            GpuBinParams,
            [
                proj_scale,
                proj_offset,
                near,
                ortho,
                size,
                tile_size,
                coarse_size,
                tiles,
                coarse,
                light_begin,
                light_count,
                n_chunks,
                coarse_capacity,
                fine_capacity,
                light_base,
                bounds_base,
                mask_base,
                cull_base,
                culling,
                slices,
                auto_slices,
                _pad3,
                _pad4,
                slice_table
            ]
        ),
        layout!("CullLight", GpuCullLight, [center, radius, axis, ambient_radius, cos_outer, sin_outer, kind, _pad0]),
        layout!(
            "TileBounds",
            GpuTileBounds,
            [lo, covered, hi, slab_lo, axis, slab_hi, depth_mask, _pad0, _pad1, _pad2]
        ),
        layout!("ScanParams", GpuScanParams, [n, in_offset, out_offset, sum_offset]),
        layout!(
            "WorldLight",
            GpuWorldLight,
            [
                ambient,
                c0,
                diffuse,
                c1,
                specular,
                c2,
                cos_inner,
                cos_outer,
                inv_range,
                kind,
                cull_cos_outer,
                cull_sin_outer,
                source,
                slot
            ]
        ),
        layout!(
            "TransformParams",
            GpuTransformParams,
            [rot_x, rot_y, rot_z, eye_hi, count, eye_lo, write_cull, updates, _pad0, _pad1, _pad2]
        ),
        layout!(
            "TilelightLight",
            GpuLightRecord,
            [
                position, kind, direction, range, ambient, c0, diffuse, c1, specular, c2, cos_inner, cos_outer, _pad0,
                _pad1
            ]
        ),
        layout!(
            "GpuLightParams",
            GpuLightParams,
            [eye_hi, capacity, eye_lo, base, cutoff, cap, source_base, _pad1, cutoff64, _pad0]
        ),
    ]
}

#[test]
fn wgsl_structs_match_rust_mirrors() {
    // Every struct appears in at least one of these modules.
    let modules: Vec<(naga::Module, naga::proc::Layouter)> =
        ["probe.wgsl", "bin_fine.wgsl", "scan.wgsl", "light_transform.wgsl", "gpu_lights.wgsl"]
            .iter()
            .map(|file| {
                let src = compose(file, &["HAS_SPOT"]).unwrap();
                let module = parse_and_validate(file, &src);
                let mut layouter = naga::proc::Layouter::default();
                layouter.update(module.to_ctx()).unwrap();
                (module, layouter)
            })
            .collect();
    for (name, rust_size, rust_members) in rust_layouts() {
        let (module, layouter) = modules
            .iter()
            .find(|(m, _)| m.types.iter().any(|(_, t)| t.name.as_deref() == Some(name)))
            .unwrap_or_else(|| panic!("WGSL struct {name} not found"));
        let (handle, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap();
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("{name} is not a struct") };
        assert_eq!(*span as usize, rust_size, "{name}: WGSL size {span} vs Rust {rust_size}");
        assert_eq!(layouter[handle].size as usize, rust_size, "{name}: layouter size");
        assert_eq!(members.len(), rust_members.len(), "{name}: member count");
        for (m, (rname, roff)) in members.iter().zip(&rust_members) {
            assert_eq!(m.name.as_deref(), Some(*rname), "{name}: member order");
            assert_eq!(m.offset as usize, *roff, "{name}.{rname}: WGSL offset {} vs Rust {roff}", m.offset);
        }
    }
}

#[test]
fn rust_constants_match_wgsl() {
    use tilelight::low_level::passes::layers;
    let types = compose("shared/types.wgsl", &[]).unwrap();
    let layer_words = compose("shared/layers.wgsl", &[]).unwrap();
    for (src, name, value) in [
        (&types, "LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
        (&types, "LIGHT_POINT", LIGHT_POINT),
        (&types, "LIGHT_SPOT", LIGHT_SPOT),
        (&types, "BACKGROUND", BACKGROUND),
        (&types, "SHORT_LIST_LIGHTS", tilelight::low_level::passes::lighting::SHORT_LIST_LIGHTS),
        (&types, "COARSE_BLOCK", tilelight::low_level::gpu::tiles::COARSE_BLOCK),
        (&types, "FLAT_WALK", tilelight::low_level::passes::binning::FLAT_WALK),
        (&layer_words, "LAYER_HEADER", layers::LAYER_HEADER),
        (&layer_words, "LAYER_WORDS", layers::LAYER_WORDS),
        (&layer_words, "MAX_LAYERS", layers::MAX_LAYERS),
        (&layer_words, "MAX_WALK", layers::MAX_WALK),
    ] {
        let line = src.lines().find(|l| l.starts_with(&format!("const {name}:"))).unwrap_or_else(|| panic!("{name}"));
        let lit = line.split('=').nth(1).unwrap().trim().trim_end_matches(';').trim_end_matches('u');
        let parsed =
            if let Some(hex) = lit.strip_prefix("0x") { u32::from_str_radix(hex, 16) } else { lit.parse() }.unwrap();
        assert_eq!(parsed, value, "{name}");
    }
}
