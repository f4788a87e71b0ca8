//! The dump reader (`check_dump`'s bytes entry point) on arbitrary files: the
//! input is split into scene.json, position.exr, tile_offsets.bin and
//! tile_lights.bin by three little-endian u32 lengths at its start (the format
//! fuzz/seed_corpus.py writes from a real dump). A parsed dump is checked only
//! when its exact test is small (covered pixels × lights ≤ 2²⁰), so that an input
//! describing a big legitimate dump does not count as slow.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tilelight::low_level::binning::{DumpFiles, ParsedDump};

fn split(data: &[u8]) -> Option<[&[u8]; 4]> {
    let len = |i: usize| data.get(4 * i..4 * i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let (a, b, c) = (len(0)?, len(1)?, len(2)?);
    let rest = data.get(12..)?;
    let (json, rest) = rest.split_at_checked(a)?;
    let (exr, rest) = rest.split_at_checked(b)?;
    let (offsets, lights) = rest.split_at_checked(c)?;
    Some([json, exr, offsets, lights])
}

fuzz_target!(|data: &[u8]| {
    let Some([scene_json, position_exr, tile_offsets, tile_lights]) = split(data) else { return };
    let files = DumpFiles { scene_json, position_exr, tile_offsets, tile_lights };
    if let Ok(parsed) = ParsedDump::parse(&files, std::path::Path::new("fuzz")) {
        if std::env::var_os("FUZZ_TRACE").is_some() {
            eprintln!("parsed: work {}", parsed.work());
        }
        if parsed.work() <= 1 << 20 {
            let check = parsed.check();
            assert!(check.missing.iter().all(|&(t, _)| t < check.tiles), "a missing entry names no tile");
            assert!(check.malformed.iter().all(|&t| t < check.tiles), "a malformed list names no tile");
            assert!(check.entries >= check.exact_entries - check.missing.len() as u64 || !check.malformed.is_empty());
        }
    }
});
