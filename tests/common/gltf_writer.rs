//! A glTF writer for the loader's tests (tests/gltf.rs, tests/textures.rs): JSON
//! plus one binary buffer, written embedded, as .gltf + .bin, or as GLB.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use tilelight::scene::Mesh;

/// A `data:` URI of `bytes`, base64.
pub fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64::encode(bytes))
}

/// A glTF document under construction: JSON plus one binary buffer.
#[derive(Clone)]
pub struct Doc {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Default for Doc {
    fn default() -> Self {
        Doc::new()
    }
}

impl Doc {
    /// An empty scene 0 with empty arrays for what the tests add.
    pub fn new() -> Self {
        Doc {
            json: json!({
                "asset": {"version": "2.0", "generator": "tilelight tests"},
                "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "materials": [],
                "accessors": [], "bufferViews": [], "buffers": [],
            }),
            bin: Vec::new(),
        }
    }

    /// A document of the test's own JSON and an empty buffer.
    pub fn from_json(json: Value) -> Self {
        Doc { json, bin: Vec::new() }
    }

    pub fn push(&mut self, key: &str, v: Value) -> usize {
        if self.json[key].is_null() {
            self.json[key] = json!([]);
        }
        let a = self.json[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}))
    }

    /// A float VEC3 accessor with the min and max glTF requires of POSITION
    /// ([0, 0, 0] where they are not finite or there is no element).
    pub fn vec3(&mut self, data: &[[f32; 3]]) -> usize {
        self.floats(data, "VEC3")
    }

    /// A float accessor of `ty` (VEC2, VEC3, VEC4); VEC3 gets its min and max.
    pub fn floats<const N: usize>(&mut self, data: &[[f32; N]], ty: &str) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let v = self.view(&bytes);
        let mut acc = json!({"bufferView": v, "componentType": 5126, "count": data.len(), "type": ty});
        if ty == "VEC3" && N == 3 {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for p in data {
                for k in 0..N {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            let (lo, hi) = if data.is_empty() { ([0.0; N], [0.0; N]) } else { (lo, hi) };
            let mm = |a: [f32; N]| -> Value {
                if a.iter().all(|x| x.is_finite()) {
                    json!(a.to_vec())
                } else {
                    json!([0, 0, 0])
                }
            };
            acc["min"] = mm(lo);
            acc["max"] = mm(hi);
        }
        self.push("accessors", acc)
    }

    /// Indices as u8 (5121), u16 (5123) or u32 (5125).
    pub fn indices(&mut self, idx: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            5121 => idx.iter().map(|&i| i as u8).collect(),
            5123 => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let v = self.view(&bytes);
        self.push(
            "accessors",
            json!({"bufferView": v, "componentType": component, "count": idx.len(), "type": "SCALAR"}),
        )
    }

    /// Normalized unsigned integers (5121 u8, 5123 u16) of `ty`.
    pub fn normalized(&mut self, data: &[Vec<f32>], component: u32, ty: &str) -> usize {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|&f| match component {
                5121 => vec![(f * 255.0).round() as u8],
                _ => ((f * 65535.0).round() as u16).to_le_bytes().to_vec(),
            })
            .collect();
        let mut bytes = bytes;
        // Vertex attribute elements are 4-byte aligned.
        let elem = data[0].len() * if component == 5121 { 1 } else { 2 };
        let stride = elem.next_multiple_of(4);
        if stride != elem {
            let mut padded = Vec::new();
            for c in bytes.chunks(elem) {
                padded.extend_from_slice(c);
                padded.resize(padded.len() + stride - elem, 0);
            }
            bytes = padded;
        }
        let v = self.view(&bytes);
        self.json["bufferViews"][v]["byteStride"] = json!(stride);
        self.push(
            "accessors",
            json!({"bufferView": v, "componentType": component, "normalized": true, "count": data.len(), "type": ty}),
        )
    }

    /// A mesh from a tilelight mesh (positions, normals, u16 indices).
    pub fn mesh(&mut self, m: &Mesh, material: Option<usize>) -> usize {
        let pos = self.vec3(&m.positions);
        let mut attributes = json!({"POSITION": pos});
        if let Some(n) = &m.normals {
            attributes["NORMAL"] = json!(self.vec3(n));
        }
        let idx = self.indices(&m.indices, 5123);
        let mut prim = json!({"attributes": attributes, "indices": idx});
        if let Some(mat) = material {
            prim["material"] = json!(mat);
        }
        self.push("meshes", json!({"name": m.name, "primitives": [prim]}))
    }

    /// A node placed at the scene's root.
    pub fn root(&mut self, node: Value) -> usize {
        let i = self.push("nodes", node);
        self.json["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(i));
        i
    }

    pub fn light(&mut self, light: Value) -> usize {
        let ext = &mut self.json["extensions"];
        if ext.is_null() {
            *ext = json!({"KHR_lights_punctual": {"lights": []}});
            self.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        }
        let a = self.json["extensions"]["KHR_lights_punctual"]["lights"].as_array_mut().unwrap();
        a.push(light);
        a.len() - 1
    }

    pub fn with_buffer(&self, uri: Option<String>) -> Value {
        let mut j = self.json.clone();
        let mut b = json!({"byteLength": self.bin.len()});
        if let Some(u) = uri {
            b["uri"] = json!(u);
        }
        j["buffers"] = json!([b]);
        j
    }

    pub fn embedded(&self) -> Vec<u8> {
        let uri = data_uri("application/octet-stream", &self.bin);
        serde_json::to_vec_pretty(&self.with_buffer(Some(uri))).unwrap()
    }

    /// Writes NAME.gltf and NAME.bin into `dir`; returns the .gltf's path.
    pub fn external(&self, dir: &Path, name: &str) -> PathBuf {
        std::fs::write(dir.join(format!("{name}.bin")), &self.bin).unwrap();
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec_pretty(&self.with_buffer(Some(format!("{name}.bin")))).unwrap())
            .unwrap();
        path
    }

    pub fn glb(&self) -> Vec<u8> {
        let mut js = serde_json::to_vec(&self.with_buffer(None)).unwrap();
        while !js.len().is_multiple_of(4) {
            js.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + js.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(js.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&js);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }
}
