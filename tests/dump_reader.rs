//! The dump reader's bytes entry point (`ParsedDump::parse`, what `check_dump`
//! and the `dump` fuzz target call) on hand-made dumps: a consistent one is
//! checked, and each inconsistency is a named error, never a panic (a
//! `tile_size` of 0 divided by zero before the reader was split for the fuzzer).

use std::path::Path;

use serde_json::json;
use tilelight::low_level::binning::{DumpFiles, ParsedDump};

fn exr(width: u32, height: u32, covered: bool) -> Vec<u8> {
    let a = if covered { 1.0 } else { 0.0 };
    let img = image::Rgba32FImage::from_fn(width, height, |x, y| image::Rgba([x as f32, y as f32, -5.0, a]));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageRgba32F(img).write_to(&mut bytes, image::ImageFormat::OpenExr).unwrap();
    bytes.into_inner()
}

fn u32s(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn parse(json: &serde_json::Value, exr: &[u8], offsets: &[u32], lights: &[u32]) -> Result<ParsedDump, String> {
    let (json, offsets, lights) = (serde_json::to_vec(json).unwrap(), u32s(offsets), u32s(lights));
    let files = DumpFiles { scene_json: &json, position_exr: exr, tile_offsets: &offsets, tile_lights: &lights };
    ParsedDump::parse(&files, Path::new("dump")).map_err(|e| e.to_string())
}

#[test]
fn consistent_dumps_are_checked_and_inconsistent_ones_are_named_errors() {
    let light = json!({"kind": "point", "position": [0.0, 0.0, -5.0], "radius": 10.0, "attenuation": [1.0, 0.0, 0.0]});
    let scene = json!({"lighting": "tiled", "width": 4, "height": 2, "tile_size": 8, "tiles_x": 1, "tiles_y": 1,
        "cutoff": 0.00024414062, "lights": [light]});
    let image = exr(4, 2, true);
    let check = parse(&scene, &image, &[0, 1], &[0]).expect("a consistent dump").check();
    assert_eq!((check.tiles, check.entries, check.exact_entries), (1, 1, 1));
    assert!(check.missing.is_empty() && check.malformed.is_empty());
    // The light left out of the list: missing, named by tile and light.
    let check = parse(&scene, &image, &[0, 0], &[]).unwrap().check();
    assert_eq!(check.missing, vec![(0, 0)]);

    let with = |k: &str, v: serde_json::Value| {
        let mut s = scene.clone();
        s[k] = v;
        s
    };
    let cases: [(serde_json::Value, &[u32], &str); 6] = [
        (with("tile_size", json!(0)), &[0, 1], "`tile_size` 0 is not one of"),
        (with("width", json!(4294967295u64)), &[0, 1], "size differs from scene.json"),
        (with("width", json!(-1)), &[0, 1], "`width` missing or not a u32"),
        (with("tiles_x", json!(7)), &[0, 1], "tiles_x/tiles_y do not match"),
        (with("cutoff", json!(-1.0)), &[0, 1], "`cutoff` must be finite"),
        (scene.clone(), &[0, 2], "tile_offsets.bin is not an ascending prefix"),
    ];
    for (json, offsets, want) in cases {
        let err = parse(&json, &image, offsets, &[0]).err().unwrap_or_else(|| panic!("accepted: {json}"));
        assert!(err.contains(want), "{err} (expected {want:?})");
    }
    let err = parse(&scene, b"not an exr", &[0, 1], &[0]).err().expect("a bad EXR");
    assert!(err.contains("position.exr"), "{err}");
}
