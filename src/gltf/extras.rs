//! Authors' Blinn-Phong values in glTF `extras` (materials' `ka`/`kd`/`ks`/`shininess`,
//! lights' `ambient`/`diffuse`/`specular`/`attenuation`): reading the JSON.

use glam::DVec3;
use serde_json::Value;

use super::label::R;

/// An object's `extras` as a JSON object; `None` when it has none or they are not an object.
pub(super) fn extras_object(
    extras: &Option<Box<serde_json::value::RawValue>>,
    label: &str,
) -> R<Option<serde_json::Map<String, Value>>> {
    let Some(raw) = extras else { return Ok(None) };
    match serde_json::from_str::<Value>(raw.get()) {
        Ok(Value::Object(map)) => Ok(Some(map)),
        Ok(_) => Ok(None),
        Err(e) => Err(format!("{label}: extras are not JSON: {e}")),
    }
}

/// An RGB from `[r, g, b]` or one number (grey).
pub(super) fn extras_rgb(v: &Value, label: &str, key: &str) -> R<DVec3> {
    let bad = || format!("{label}: extras.{key} must be a number or an [r, g, b] array of numbers, got {v}");
    match v {
        Value::Number(x) => Ok(DVec3::splat(x.as_f64().ok_or_else(bad)?)),
        Value::Array(a) if a.len() == 3 => {
            let c: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            if c.len() == 3 {
                Ok(DVec3::new(c[0], c[1], c[2]))
            } else {
                Err(bad())
            }
        }
        _ => Err(bad()),
    }
}
