//! The camera as a JSON file: what `view` writes beside each screenshot and
//! `render --camera-file` reads, so any view of the window can be rendered
//! again offscreen. Look-at cameras keep eye, target and up; a host camera's
//! matrices are kept as they are (16 numbers each, column-major).

use std::path::Path;

use anyhow::{bail, Context, Result};
use glam::{DMat4, DVec3};
use serde_json::{json, Value};

use tilelight::scene::{Camera, DepthConvention, Projection};

/// The file's format version.
const VERSION: u64 = 1;

pub fn to_json(camera: &Camera, width: u32, height: u32) -> Value {
    let v = |d: DVec3| json!([d.x, d.y, d.z]);
    // JSON has no infinity: an infinite far plane is null.
    let far = |f: f64| if f.is_finite() { json!(f) } else { Value::Null };
    let projection = match camera.projection {
        Projection::Perspective { fovy, near, far: f } => {
            json!({"perspective": {"fovy": fovy, "near": near, "far": far(f)}})
        }
        Projection::Orthographic { height, near, far: f } => {
            json!({"orthographic": {"height": height, "near": near, "far": far(f)}})
        }
        Projection::Matrix { matrix, depth } => json!({"matrix": {
            "columns": matrix.to_cols_array().to_vec(),
            "depth": match depth { DepthConvention::Standard => "standard", DepthConvention::Reversed => "reversed" },
        }}),
    };
    let mut out = json!({
        "version": VERSION, "width": width, "height": height,
        "eye": v(camera.eye), "target": v(camera.target), "up": v(camera.up), "projection": projection,
    });
    if let Some(view) = camera.view {
        out["view"] = json!(view.to_cols_array().to_vec());
    }
    out
}

pub fn write(path: &Path, camera: &Camera, width: u32, height: u32) -> Result<()> {
    let text = serde_json::to_string_pretty(&to_json(camera, width, height))?;
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn num(v: &Value, what: &str) -> Result<f64> {
    v.as_f64().with_context(|| format!("`{what}` must be a number, got {v}"))
}

fn vec3(v: &Value, what: &str) -> Result<DVec3> {
    match v.as_array().map(|a| a.as_slice()) {
        Some([x, y, z]) => Ok(DVec3::new(num(x, what)?, num(y, what)?, num(z, what)?)),
        _ => bail!("`{what}` must be an array of 3 numbers, got {v}"),
    }
}

fn mat4(v: &Value, what: &str) -> Result<DMat4> {
    let a = v.as_array().with_context(|| format!("`{what}` must be an array of 16 numbers"))?;
    if a.len() != 16 {
        bail!("`{what}` must be an array of 16 numbers, got {}", a.len());
    }
    let mut m = [0.0; 16];
    for (o, x) in m.iter_mut().zip(a) {
        *o = num(x, what)?;
    }
    Ok(DMat4::from_cols_array(&m))
}

pub fn from_json(v: &Value) -> Result<Camera> {
    match v["version"].as_u64() {
        Some(VERSION) => {}
        other => bail!("camera file version {other:?}: this tilelight reads version {VERSION}"),
    }
    let far = |p: &Value| -> Result<f64> {
        match p.get("far") {
            None => bail!("the projection has no `far` (null for an infinite far plane)"),
            Some(Value::Null) => Ok(f64::INFINITY),
            Some(f) => num(f, "far"),
        }
    };
    let p = &v["projection"];
    let projection = if let Some(q) = p.get("perspective") {
        Projection::Perspective { fovy: num(&q["fovy"], "fovy")?, near: num(&q["near"], "near")?, far: far(q)? }
    } else if let Some(q) = p.get("orthographic") {
        Projection::Orthographic { height: num(&q["height"], "height")?, near: num(&q["near"], "near")?, far: far(q)? }
    } else if let Some(q) = p.get("matrix") {
        let depth = match q["depth"].as_str() {
            Some("standard") => DepthConvention::Standard,
            Some("reversed") => DepthConvention::Reversed,
            d => bail!("`depth` must be \"standard\" or \"reversed\", got {d:?}"),
        };
        Projection::Matrix { matrix: mat4(&q["columns"], "columns")?, depth }
    } else {
        bail!("`projection` must hold one of perspective, orthographic, matrix; got {p}");
    };
    let mut camera =
        Camera::look_at(vec3(&v["eye"], "eye")?, vec3(&v["target"], "target")?, vec3(&v["up"], "up")?, projection);
    if !v["view"].is_null() {
        camera.view = Some(mat4(&v["view"], "view")?);
    }
    camera.validate().context("the camera file's camera is invalid")?;
    Ok(camera)
}

/// The camera and the image size it was written for (None when the file has none).
pub fn read(path: &Path) -> Result<(Camera, Option<(u32, u32)>)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: Value = serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    let camera = from_json(&v).with_context(|| format!("in {}", path.display()))?;
    let size = match (v["width"].as_u64(), v["height"].as_u64()) {
        (Some(w), Some(h)) => Some((w as u32, h as u32)),
        _ => None,
    };
    Ok((camera, size))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cameras_round_trip() {
        let persp = Camera::look_at(
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::ZERO,
            DVec3::Y,
            Projection::Perspective { fovy: 0.7, near: 0.1, far: f64::INFINITY },
        );
        let ortho = Camera::look_at(
            DVec3::new(0.1, 5.0, 0.3),
            DVec3::new(0.0, 0.0, 0.2),
            DVec3::Z,
            Projection::Orthographic { height: 4.0, near: 0.5, far: 30.0 },
        );
        let host = Camera::from_matrices(persp.view_matrix(), ortho.projection_matrix(1.5), DepthConvention::Reversed);
        for c in [persp, ortho, host] {
            let back = from_json(&to_json(&c, 64, 32)).unwrap();
            assert_eq!(format!("{back:?}"), format!("{c:?}"));
        }
        assert!(from_json(&json!({"version": 2})).is_err());
        let mut bad = to_json(&persp, 8, 8);
        bad["eye"] = json!([1, 2]);
        assert!(format!("{:#}", from_json(&bad).unwrap_err()).contains("eye"));
    }
}
