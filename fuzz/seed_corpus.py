#!/usr/bin/env python3
"""Seed corpora for the fuzz targets (docs/robustness.md).

  python3 fuzz/seed_corpus.py SAMPLES_DIR DUMP_DIR...

corpus/gltf: every .gltf of SAMPLES_DIR as it is, and its GLB twin (the JSON
chunk, with the first buffer moved into the BIN chunk whether it was a data:
URI or a file beside it). corpus/dump: each DUMP_DIR (a `tilelight render
--dump` folder) packed as the dump target reads it: three little-endian u32
lengths, then scene.json, position.exr, tile_offsets.bin, tile_lights.bin.
corpus/scene starts empty (its inputs are choices, not a file format)."""
import base64, json, os, struct, sys

here = os.path.dirname(os.path.abspath(__file__))
samples, dumps = sys.argv[1], sys.argv[2:]
for t in ("gltf", "dump", "scene"):
    os.makedirs(os.path.join(here, "corpus", t), exist_ok=True)

def glb(doc, bin_bytes):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    out = struct.pack("<I4s", len(js), b"JSON") + js
    if bin_bytes is not None:
        bin_bytes += b"\0" * (-len(bin_bytes) % 4)
        out += struct.pack("<I4s", len(bin_bytes), b"BIN\0") + bin_bytes
    return struct.pack("<4sII", b"glTF", 2, 12 + len(out)) + out

for name in sorted(os.listdir(samples)):
    if not name.endswith(".gltf"):
        continue
    raw = open(os.path.join(samples, name), "rb").read()
    open(os.path.join(here, "corpus", "gltf", name), "wb").write(raw)
    doc = json.loads(raw)
    blob = None
    buffers = doc.get("buffers", [])
    if buffers and "uri" in buffers[0]:
        uri = buffers[0]["uri"]
        if uri.startswith("data:"):
            blob = base64.b64decode(uri.split(";base64,", 1)[1])
        else:
            blob = open(os.path.join(samples, uri), "rb").read()
        del buffers[0]["uri"]
    open(os.path.join(here, "corpus", "gltf", name[:-5] + ".glb"), "wb").write(glb(doc, blob))

for i, d in enumerate(dumps):
    parts = [open(os.path.join(d, f), "rb").read() for f in ("scene.json", "position.exr", "tile_offsets.bin", "tile_lights.bin")]
    head = struct.pack("<III", len(parts[0]), len(parts[1]), len(parts[2]))
    open(os.path.join(here, "corpus", "dump", f"dump{i}"), "wb").write(head + b"".join(parts))
print("seeds:", {t: len(os.listdir(os.path.join(here, "corpus", t))) for t in ("gltf", "dump", "scene")})
