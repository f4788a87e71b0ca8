#!/usr/bin/env bash
# tilelight beside bevy's many_lights, on this machine, in one sitting (method:
# ../shared/PEER-BEVY.md beside the repository; BENCHMARKS.md holds the last output).
#
#   bash benches/peer/run.sh [OUT_DIR]     (default target/peer; SECONDS_EACH=40, LIGHTS="0 1000 10000 100000")
#
# Builds bevy 0.19.1's example as PEER-BEVY.md says (about 15 minutes the first time on
# 2 cores), runs it under Xvfb at 1280×720 for each light count (the median frame after the
# first 10 s, and p5/p95), then `tilelight bench` on the sphere scene at the same size, and
# prints both side by side with the ratios (whole frame; the cost the lights add).
set -euo pipefail
out="$(realpath -m "${1:-target/peer}")"  # relative to the caller's directory
cd "$(dirname "$0")/../.."
mkdir -p "$out"
seconds="${SECONDS_EACH:-40}"
counts="$(echo ${LIGHTS:-0 1000 10000 100000})"  # words, single spaces

need=()
for p in xvfb libx11-dev libxkbcommon-dev libxkbcommon-x11-0 libwayland-dev libasound2-dev libudev-dev pkg-config mesa-vulkan-drivers; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
    echo "== installing ${need[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi

echo "== building bevy's many_lights (release; target/peer-bevy)"
(cd benches/peer/bevy && cargo fetch -q && python3 ../prepare.py \
    && cargo build -q --release --target-dir ../../../target/peer-bevy)
bevy=target/peer-bevy/release/bevy-many-lights-peer
echo "== building tilelight (release)"
cargo build -q --release
tilelight=target/release/tilelight

export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && { chmod 700 "$XDG_RUNTIME_DIR" 2>/dev/null || true; }
Xvfb :99 -screen 0 1280x720x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 2
kill -0 $xvfb 2>/dev/null || { echo "Xvfb :99 did not start (is display 99 taken?)"; exit 1; }

for n in $counts; do
    echo "== bevy many_lights, $n lights, ${seconds} s"
    DISPLAY=:99 WGPU_BACKEND=vulkan PEER_LIGHTS=$n PEER_SECONDS=$seconds PEER_CSV="$out/bevy-$n.csv" \
        "$bevy" > "$out/bevy-$n.log" 2>&1 || { echo "bevy failed at $n lights: see $out/bevy-$n.log"; exit 1; }
done

tl_counts=$(echo "$counts" | sed 's/\b0\b/1/' | tr ' ' ',')
echo "== tilelight bench --scene sphere --lights $tl_counts"
"$tilelight" bench --scene sphere --lights "$tl_counts" --width 1280 --height 720 --frames 9 \
    --json "$out/tilelight.json" | tee "$out/tilelight.txt" | grep -E '^adapter'

python3 benches/peer/table.py "$out" "$seconds" $counts | tee "$out/table.md"
