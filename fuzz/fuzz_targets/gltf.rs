//! The glTF loader on arbitrary bytes: `.gltf` JSON and `.glb` containers
//! (`load_slice` tells them apart by the GLB magic), seeded with every file in
//! ../shared/gltf-samples and their GLB twins (fuzz/seed_corpus.py). Any
//! result is fine; a panic or an input over 1 s or 1 GiB is a finding.
//!
//! The loader runs inside `catch_unwind` (a panic of the gltf crate, which
//! unwraps where its validation let a file through, becomes an error for the
//! host). libFuzzer's panic hook would abort before the unwind reached that
//! backstop, so this target's hook lets a panic raised *inside the gltf
//! crates* unwind to it, written to stderr as an upstream finding (grep the
//! log for "upstream"), and aborts on every other panic: a panic in
//! tilelight's own code is always a finding to fix.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::Once;

static HOOK: Once = Once::new();

fn install_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let upstream =
            info.location().is_some_and(|l| l.file().contains("/gltf-json-") || l.file().contains("/gltf-1."));
        if upstream {
            eprintln!("upstream (gltf crate) panic, unwinding to the loader's catch_unwind: {info}");
            return;
        }
        default(info);
        std::process::abort();
    }));
}

fuzz_target!(|data: &[u8]| {
    HOOK.call_once(install_hook);
    let options = tilelight::gltf::LoadOptions::default();
    let loaded = tilelight::gltf::load_slice(data, None, "fuzz input", &options);
    if std::env::var_os("FUZZ_TRACE").is_some() {
        eprintln!("loaded: {}", loaded.is_ok());
    }
});
