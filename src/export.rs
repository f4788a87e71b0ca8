//! Files out: the PNG, the linear HDR EXR, and the G-buffer dump (EXR files
//! plus `scene.json`) from which anyone can recompute the lighting. docs/dump.md
//! documents every file and field.

use std::path::Path;

use serde_json::{json, Value};

use crate::binning::{LightRadii, TileLists};
use crate::error::{Error, Result};
use crate::images::{GBufferImage, HdrImage};
use crate::scene::{Projection, Scene};
use crate::settings::RenderSettings;
use crate::view_lights::{ViewLight, ViewLightKind, ViewLights};

fn out_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.display().to_string(), message: e.to_string() }
}

/// Writes an 8-bit RGBA image as PNG, or [`Error::Output`] naming the path.
pub fn write_png(path: &Path, img: &image::RgbaImage) -> Result<()> {
    img.save_with_format(path, image::ImageFormat::Png).map_err(|e| out_err(path, e))
}

fn write_exr_rgb(path: &Path, w: u32, h: u32, rgb: Vec<f32>) -> Result<()> {
    let img = image::Rgb32FImage::from_raw(w, h, rgb).ok_or_else(|| out_err(path, "size mismatch"))?;
    image::DynamicImage::ImageRgb32F(img)
        .save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|e| out_err(path, e))
}

fn write_exr_rgba(path: &Path, w: u32, h: u32, rgba: Vec<f32>) -> Result<()> {
    let img = image::Rgba32FImage::from_raw(w, h, rgba).ok_or_else(|| out_err(path, "size mismatch"))?;
    image::DynamicImage::ImageRgba32F(img)
        .save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|e| out_err(path, e))
}

/// Linear HDR radiance (before exposure and tonemapping) as 32-bit float RGB OpenEXR.
pub fn write_hdr_exr(path: &Path, hdr: &HdrImage) -> Result<()> {
    let rgb = hdr.pixels.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    write_exr_rgb(path, hdr.width, hdr.height, rgb)
}

fn v3(v: glam::DVec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn light_json(l: &ViewLight, scene: &Scene) -> Value {
    let kind = match l.kind {
        ViewLightKind::Directional => "directional",
        ViewLightKind::Point => "point",
        ViewLightKind::Spot => "spot",
    };
    // An empty place of a light set (a removed or switched-off light's slot) has no source.
    let name = scene.lights.get(l.source).map_or("", |s| s.name.as_str());
    let index = if l.source == usize::MAX { Value::Null } else { json!(l.source) };
    let mut o = json!({
        "name": name,
        "index": index,
        "kind": kind,
        "ambient": v3(l.ambient),
        "diffuse": v3(l.diffuse),
        "specular": v3(l.specular),
    });
    let m = o.as_object_mut().expect("object");
    match l.kind {
        ViewLightKind::Directional => {
            m.insert("to_light".into(), v3(l.to_light));
        }
        ViewLightKind::Point | ViewLightKind::Spot => {
            m.insert("position".into(), v3(l.position));
            m.insert("attenuation".into(), json!([l.attenuation.c0, l.attenuation.c1, l.attenuation.c2]));
            m.insert("range".into(), json!(l.range));
            if l.kind == ViewLightKind::Spot {
                m.insert("to_light".into(), v3(l.to_light));
                m.insert("cos_inner".into(), json!(l.cos_inner));
                m.insert("cos_outer".into(), json!(l.cos_outer));
                if let Some(crate::scene::LightKind::Spot { inner, outer, .. }) =
                    scene.lights.get(l.source).map(|s| &s.kind)
                {
                    m.insert("inner".into(), json!(inner));
                    m.insert("outer".into(), json!(outer));
                }
            }
        }
    }
    o
}

/// What a tiled frame adds to the dump: its lists, the radii binning used, and its cutoff.
pub struct TiledDump<'a> {
    /// The frame's per-tile lists as read back.
    pub lists: &'a TileLists,
    /// One per point/spot light, in `ViewLights::local` order.
    pub radii: &'a [LightRadii],
    /// The cutoff the radii were computed for.
    pub cutoff: f64,
}

/// Everything but the pixels: lights in view space, camera, materials, settings.
pub fn dump_json(
    scene: &Scene,
    lights: &ViewLights,
    settings: &RenderSettings,
    width: u32,
    height: u32,
    tiled: Option<&TiledDump>,
) -> Value {
    let cam = &scene.camera;
    let aspect = width as f64 / height as f64;
    // A host's view matrix is what rendered: the pose is read from it.
    let (eye, target, up) = cam.pose();
    let projection = match cam.projection {
        Projection::Perspective { fovy, near, far } => {
            json!({"type": "perspective", "fovy": fovy, "near": near, "far": far})
        }
        Projection::Orthographic { height, near, far } => {
            json!({"type": "orthographic", "height": height, "near": near, "far": far})
        }
        Projection::Matrix { matrix, depth } => {
            let (near, far) = cam.depth_range();
            let f = cam.frustum(aspect);
            json!({"type": "matrix", "matrix": matrix.to_cols_array(), "depth": format!("{depth:?}").to_lowercase(),
                   "orthographic": f.orthographic, "near": near, "far": if far.is_finite() { json!(far) } else { Value::Null },
                   "scale": f.scale, "offset": f.offset})
        }
    };
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let tex = |t: &Option<crate::scene::TextureRef>| {
                t.map_or(Value::Null, |t| json!({"image": t.image, "texcoord": t.texcoord}))
            };
            json!({"index": i, "name": m.name, "ka": v3(m.ka()), "kd": v3(m.diffuse), "ks": v3(m.specular),
                   "shininess": m.shininess, "ks_tint": v3(m.specular_tint), "emissive": v3(m.emissive),
                   "base_color_texture": tex(&m.base_color_texture), "emissive_texture": tex(&m.emissive_texture)})
        })
        .collect();
    let mut light_values: Vec<Value> =
        lights.directional.iter().chain(lights.local.iter()).map(|l| light_json(l, scene)).collect();
    if let Some(t) = tiled {
        for (v, r) in light_values[lights.directional.len()..].iter_mut().zip(t.radii) {
            // null: infinite; negative radii (never above ε) are 0: no pixel lies within them.
            let radius = if r.radius.is_infinite() { Value::Null } else { json!(r.radius.max(0.0)) };
            v.as_object_mut().expect("object").insert("radius".into(), radius);
        }
    }
    let mut out = json!({
        "format": "tilelight-dump",
        "version": 3,
        "width": width,
        "height": height,
        "frame": "view space: right-handed, camera at the origin looking down -Z, +Y up; scene units",
        "camera": {
            "eye": v3(eye),
            "target": v3(target),
            "up": v3(up),
            "aspect": aspect,
            "projection": projection,
            "view_matrix": cam.view_matrix().to_cols_array(),
            "projection_matrix": cam.projection_matrix(aspect).to_cols_array(),
        },
        "ambient": v3(scene.ambient),
        "background": v3(scene.background),
        "settings": {
            "exposure_ev": settings.exposure_ev,
            "tonemap": settings.tonemap.name(),
            "specular": settings.specular.name(),
        },
        "materials": materials,
        "lights": light_values,
        "lights_off": scene.lights.iter().enumerate().filter(|(_, l)| !l.on).map(|(i, _)| i).collect::<Vec<_>>(),
        "lighting": if tiled.is_some() { "tiled" } else { "brute" },
    });
    if let Some(t) = tiled {
        let m = out.as_object_mut().expect("object");
        m.insert("tile_size".into(), json!(t.lists.grid.tile_size));
        m.insert("tiles_x".into(), json!(t.lists.grid.tiles_x));
        m.insert("tiles_y".into(), json!(t.lists.grid.tiles_y));
        m.insert("cutoff".into(), json!(t.cutoff));
        m.insert("culling".into(), json!(t.lists.culling.name()));
        if t.lists.culling == crate::binning::Culling::Clusters {
            m.insert("slices".into(), json!(t.lists.slices.bounds.iter().map(|b| *b as f64).collect::<Vec<f64>>()));
        }
        let f = cam.frustum(aspect);
        m.insert("frustum".into(), json!({"scale": f.scale, "offset": f.offset, "orthographic": f.orthographic}));
    }
    out
}

fn write_u32s(path: &Path, values: impl Iterator<Item = u32>) -> Result<()> {
    let bytes: Vec<u8> = values.flat_map(u32::to_le_bytes).collect();
    std::fs::write(path, bytes).map_err(|e| out_err(path, e))
}

/// Writes the dump into `dir` (created if missing); returns the files written.
pub fn write_dump(
    dir: &Path,
    scene: &Scene,
    lights: &ViewLights,
    settings: &RenderSettings,
    gbuffer: &GBufferImage,
    tiled: Option<&TiledDump>,
) -> Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
    let (w, h) = (gbuffer.width, gbuffer.height);
    let n = (w * h) as usize;
    let mut position = Vec::with_capacity(n * 4);
    let mut normal = Vec::with_capacity(n * 4);
    let (mut ka, mut kd, mut ks, mut shin) =
        (Vec::with_capacity(n * 3), Vec::with_capacity(n * 3), Vec::with_capacity(n * 3), Vec::with_capacity(n * 3));
    let mut emissive = Vec::with_capacity(n * 3);
    for i in 0..n {
        match gbuffer.material(i) {
            Some(m) => {
                let p = gbuffer.position(i);
                position.extend_from_slice(&[p[0], p[1], p[2], 1.0]);
                let nn = gbuffer.normal(i);
                normal.extend_from_slice(&[nn[0], nn[1], nn[2], m as f32]);
                // The texture and vertex colour already applied: the K's the pixel was lit with.
                let mat = crate::reference::SurfaceMaterial::at_pixel(&scene.materials[m], gbuffer.color(i));
                ka.extend(mat.ka.as_vec3().to_array());
                kd.extend(mat.kd.as_vec3().to_array());
                ks.extend(mat.ks.as_vec3().to_array());
                shin.extend([mat.shininess as f32; 3]);
                emissive.extend(gbuffer.emission(i).as_vec3().to_array());
            }
            None => {
                position.extend_from_slice(&[0.0; 4]);
                normal.extend_from_slice(&[0.0, 0.0, 0.0, -1.0]);
                for v in [&mut ka, &mut kd, &mut ks, &mut shin, &mut emissive] {
                    v.extend_from_slice(&[0.0; 3]);
                }
            }
        }
    }
    let mut written = Vec::new();
    let mut file = |name: &str| {
        let p = dir.join(name);
        written.push(p.clone());
        p
    };
    write_exr_rgba(&file("position.exr"), w, h, position)?;
    write_exr_rgba(&file("normal.exr"), w, h, normal)?;
    write_exr_rgb(&file("ka.exr"), w, h, ka)?;
    write_exr_rgb(&file("kd.exr"), w, h, kd)?;
    write_exr_rgb(&file("ks.exr"), w, h, ks)?;
    write_exr_rgb(&file("shininess.exr"), w, h, shin)?;
    write_exr_rgb(&file("emissive.exr"), w, h, emissive)?;
    if let Some(t) = tiled {
        // The lists index the frame's point/spot lights; scene.json lists directional lights first.
        let n_dir = lights.directional.len() as u32;
        write_u32s(&file("tile_offsets.bin"), t.lists.offsets.iter().copied())?;
        write_u32s(&file("tile_lights.bin"), t.lists.entries.iter().map(|i| i + n_dir))?;
    }
    let json_path = file("scene.json");
    let text = serde_json::to_string_pretty(&dump_json(scene, lights, settings, w, h, tiled))
        .map_err(|e| out_err(&json_path, e))?;
    std::fs::write(&json_path, text).map_err(|e| out_err(&json_path, e))?;
    Ok(written)
}
