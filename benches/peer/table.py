#!/usr/bin/env python3
"""The side-by-side table of benches/peer/run.sh from its output folder:

    python3 benches/peer/table.py OUT_DIR SECONDS COUNTS...

bevy's frame: the median real delta after the first 10 s (p5, p95, frames counted);
tilelight's: `tilelight bench`'s wall ms per frame (median of 9) and GPU ms. The cost the
lights add is the frame at N less the frame at the first count (0 lights for bevy, 1 for
tilelight, whose bench needs one; run.sh's first count is 0). tilelight's frames are of a
still camera, offscreen; bevy's camera turns and its frames are presented to Xvfb."""
import json, statistics, sys
out, seconds, counts = sys.argv[1], float(sys.argv[2]), [int(c) for c in sys.argv[3:]]
def bevy(n):
    deltas = [float(l) for l in open(f"{out}/bevy-{n}.csv") if l.strip()]
    t, kept = 0.0, []
    for d in deltas:
        t += d
        if t > 10.0:
            kept.append(d * 1e3)
    kept.sort()
    q = lambda p: kept[min(len(kept) - 1, int(p * len(kept)))]
    return statistics.median(kept), q(0.05), q(0.95), len(kept)
rows = json.load(open(f"{out}/tilelight.json"))
rows = rows.get("rows", rows) if isinstance(rows, dict) else rows
def tl(n):
    r = next(r for r in rows if r["lights"] == max(n, 1))
    return r["wall_ms"], r["gpu_ms"]
b0, t0 = bevy(counts[0])[0], tl(counts[0])[0]
print(f"\n1280×720, bevy 0.19.1 many_lights (median frame after 10 s of {seconds:.0f} s, p5–p95) beside "
      "tilelight bench --scene sphere (wall ms per frame, median of 9):\n")
print("| lights | bevy frame ms (p5–p95, frames; min–max under 20 frames) | tilelight wall ms (GPU ms) | whole frame | cost lights add: bevy / tilelight |")
print("|---:|---:|---:|---:|---:|")
for n in counts:
    med, p5, p95, k = bevy(n)
    wall, gpu = tl(n)
    if n == counts[0]:
        add = "—"
    elif wall - t0 < 2.0:
        # Below 2 ms tilelight's difference is noise (one run's 1,000 row read −1 ms): no ratio.
        add = f"{med - b0:.0f} / {wall - t0:.0f} ms (tilelight's within noise)"
    else:
        add = f"{med - b0:.0f} / {wall - t0:.0f} ms = {(med - b0) / (wall - t0):.0f}×"
    print(f"| {n if n else '0 / 1'} | {med:.0f} ({p5:.0f}–{p95:.0f}, {k}) | {wall:.1f} ({gpu:.1f}) | {med / wall:.1f}× | {add} |")
