#!/usr/bin/env bash
# Builds the browser page into web/dist: serve that folder with any static server on
# localhost (WebGPU needs a secure context), e.g. `python3 -m http.server -d web/dist 8000`.
# Needs the wasm32 target and wasm-bindgen-cli at the crate's wasm-bindgen version (below).
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(sed -n 's/^wasm-bindgen = "=\([0-9.]*\)"/\1/p' web/Cargo.toml)
if [ -z "$version" ]; then
    echo "web/build.sh: no wasm-bindgen = \"=X.Y.Z\" line in web/Cargo.toml" >&2
    exit 1
fi
# The list captured first: grep -q stopping early would fail rustup's write under pipefail.
targets=$(rustup target list --installed 2>/dev/null || true)
if ! grep -qx 'wasm32-unknown-unknown' <<<"$targets"; then
    echo "web/build.sh: the wasm32 target is missing: rustup target add wasm32-unknown-unknown" >&2
    exit 1
fi
if [ "$(wasm-bindgen --version 2>/dev/null | cut -d' ' -f2)" != "$version" ]; then
    echo "web/build.sh: wasm-bindgen $version is missing: cargo install wasm-bindgen-cli --version $version" >&2
    exit 1
fi
# Its own target folder: tests/browser.rs runs this inside `cargo test`, which holds target/'s lock.
target="${TILELIGHT_WEB_TARGET:-target/web}"
cargo build -p tilelight-web --target wasm32-unknown-unknown --release --target-dir "$target"
# Built beside and swapped in, so that a page being served never sees half a folder.
rm -rf web/dist.new
wasm-bindgen --target web --no-typescript --out-dir web/dist.new "$target/wasm32-unknown-unknown/release/tilelight_web.wasm"
cp web/index.html web/main.js web/dist.new/
rm -rf web/dist
mv web/dist.new web/dist
echo "web/build.sh: built web/dist ($(du -sh web/dist | cut -f1))"
