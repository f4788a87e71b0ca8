#!/usr/bin/env python3
"""Writes bevy/src/main.rs: bevy 0.19.1's examples/stress_tests/many_lights.rs, taken from
bevy's published crate in the cargo registry (fetched by `cargo fetch` first), with the
measurement-only changes ../../../shared/PEER-BEVY.md lists:

- a 1280×720 window instead of 1920×1080 (the scale factor override kept);
- the light count read from PEER_LIGHTS instead of the constant 100,000;
- a system that records each frame's real (unclamped) delta time and, after
  PEER_SECONDS (default 40), writes them to PEER_CSV (one per line, seconds) and exits.

Scene, camera motion, rendering settings and present mode stay as shipped. Each change is
a substitution that must match once, so a different example fails here, not silently.
"""

import glob
import os
import shutil
import sys

here = os.path.dirname(os.path.abspath(__file__))
home = os.environ.get("CARGO_HOME", os.path.expanduser("~/.cargo"))
found = glob.glob(os.path.join(home, "registry/src/*/bevy-0.19.1/examples/stress_tests/many_lights.rs"))
if not found:
    sys.exit("bevy 0.19.1's many_lights.rs is not in the cargo registry: run `cargo fetch` in benches/peer/bevy")
source = found[0]
text = open(source).read()


def change(old, new, count=1):
    global text
    if text.count(old) != count:
        sys.exit(f"prepare.py: expected {count}× {old!r} in {source}")
    text = text.replace(old, new)


change("WindowResolution::new(1920, 1080)", "WindowResolution::new(1280, 720)")
change("    const N_LIGHTS: usize = 100_000;\n",
       "    let n_lights: usize = std::env::var(\"PEER_LIGHTS\").ok().and_then(|v| v.parse().ok()).unwrap_or(100_000);\n")
change("N_LIGHTS", "n_lights", count=3)
change(".add_systems(Update, (move_camera, print_light_count))",
       ".init_resource::<PeerDeltas>()\n        .add_systems(Update, (move_camera, print_light_count, record_deltas))")
text += '''
// Measurement only (benches/peer/prepare.py): each frame's real delta, written to
// PEER_CSV after PEER_SECONDS, then the app exits.
#[derive(Resource, Default)]
struct PeerDeltas(Vec<f64>);

fn record_deltas(time: Res<Time<Real>>, mut deltas: ResMut<PeerDeltas>, mut exit: MessageWriter<AppExit>) {
    deltas.0.push(time.delta_secs_f64());
    let seconds: f64 = std::env::var("PEER_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(40.0);
    if time.elapsed_secs_f64() >= seconds {
        let path = std::env::var("PEER_CSV").unwrap_or_else(|_| "deltas.csv".into());
        let lines: Vec<String> = deltas.0.iter().map(|d| format!("{d}")).collect();
        std::fs::write(&path, lines.join("\\n") + "\\n").expect("cannot write PEER_CSV");
        exit.write(AppExit::Success);
    }
}
'''
os.makedirs(os.path.join(here, "bevy/src"), exist_ok=True)
open(os.path.join(here, "bevy/src/main.rs"), "w").write(text)
shutil.copy(os.path.join(os.path.dirname(source), "warning_string.txt"), os.path.join(here, "bevy/src/"))
print(f"prepare.py: wrote bevy/src/main.rs from {source}")
