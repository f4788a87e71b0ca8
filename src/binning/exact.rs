//! The exact sets of DESIGN.md's "Influence radius", in f64: tile t must list
//! light j when j's influence sphere reaches the view-space position of a
//! covered pixel of t, unless j is a spot light whose outer cone excludes
//! that pixel and whose ambient there, A·f(d), is at most ε. The GPU lists
//! must hold these sets (conservative) and not many more (tight).
//!
//! For clusters a cell's exact set is volume-based instead: every light whose
//! influence reaches any point of the cluster's volume (the frustum of its
//! tile between two slice depths, [`super::volume`]), geometry or not.

use std::path::Path;

use glam::DVec3;
use serde_json::Value;

use super::volume::{sector_reaches, Frustum, Volume};
use super::{influence_radius, Culling, SliceTable, TileGrid, TileLists};
use crate::error::{Error, Result};
use crate::view_lights::attenuation;
use crate::view_lights::{ViewLight, ViewLightKind};

/// One point or spot light as the exact test sees it.
#[derive(Clone, Debug)]
pub struct ExactLight {
    pub center: DVec3,
    /// f64 influence radius; infinite or negative as in [`super::LightRadii`].
    pub radius: f64,
    /// Spot lights: (unit vector towards the light's back = −cone direction, cos φ_outer, max ambient channel, c0, c1, c2).
    pub spot: Option<(DVec3, f64, f64, [f64; 3])>,
    pub cutoff: f64,
    /// Where a spot light's ambient (which its cone does not cut) falls to ε.
    pub ambient_radius: f64,
}

impl ExactLight {
    pub fn from_view(l: &ViewLight, cutoff: f64) -> Self {
        let radii = influence_radius(l, cutoff);
        let a = &l.attenuation;
        let spot = (l.kind == ViewLightKind::Spot)
            .then(|| (l.to_light, l.cos_outer, l.ambient.max_element(), [a.c0, a.c1, a.c2]));
        ExactLight { center: l.position, radius: radii.radius, spot, cutoff, ambient_radius: radii.ambient }
    }

    /// Does this light belong in the list of a cluster of volume `v`: does its
    /// influence reach some point of it? (For a spot: its ambient ball, or its
    /// cone within the radius; see [`sector_reaches`] for cones past 90°.)
    pub fn reaches_volume(&self, v: &Volume) -> bool {
        if self.radius < 0.0 || v.box_distance(self.center) > self.radius {
            return false;
        }
        let d = v.distance(self.center);
        if d > self.radius {
            return false;
        }
        let Some((to_light, cos_outer, _, _)) = self.spot else { return true };
        d == 0.0 || d <= self.ambient_radius || sector_reaches(v, self.center, -to_light, cos_outer, self.radius)
    }

    /// Does this light belong in the list of a tile holding pixel position p?
    pub fn reaches(&self, p: DVec3) -> bool {
        let to = self.center - p;
        let d = to.length();
        if self.radius < 0.0 || d > self.radius {
            return false;
        }
        let Some((to_light, cos_outer, ambient, c)) = self.spot else { return true };
        if d == 0.0 || (to / d).dot(to_light) >= cos_outer {
            return true;
        }
        ambient * attenuation(c[0], c[1], c[2], d) > self.cutoff
    }
}

/// Exact lists per fine tile (ascending light indices) and their total.
pub struct ExactSets {
    pub sets: Vec<Vec<u32>>,
    pub total: u64,
}

/// The exact sets from per-pixel view-space positions (None where uncovered).
/// Boxes per tile reject most (tile, light) pairs before the pixel loop.
pub fn exact_tile_sets(grid: &TileGrid, positions: &[Option<DVec3>], lights: &[ExactLight]) -> ExactSets {
    let n = grid.n_tiles();
    let mut pixels: Vec<Vec<DVec3>> = vec![Vec::new(); n];
    for y in 0..grid.height {
        for x in 0..grid.width {
            if let Some(p) = positions[(y * grid.width + x) as usize] {
                pixels[grid.tile_of(x, y)].push(p);
            }
        }
    }
    let boxes: Vec<(DVec3, DVec3)> = pixels
        .iter()
        .map(|ps| ps.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
        .collect();
    let mut sets = vec![Vec::new(); n];
    let mut total = 0;
    for (j, l) in lights.iter().enumerate() {
        if l.radius < 0.0 {
            continue;
        }
        for t in 0..n {
            if pixels[t].is_empty() {
                continue;
            }
            let (lo, hi) = boxes[t];
            let d = (lo - l.center).max(l.center - hi).max(DVec3::ZERO);
            if d.length() > l.radius {
                continue;
            }
            if pixels[t].iter().any(|p| l.reaches(*p)) {
                sets[t].push(j as u32);
                total += 1;
            }
        }
    }
    ExactSets { sets, total }
}

/// The clusters' exact sets: cell c (slice c / tiles of tile c % tiles) lists
/// every light reaching its volume. Boxes reject most (cell, light) pairs first.
pub fn exact_cluster_sets(grid: &TileGrid, slices: &SliceTable, frustum: &Frustum, lights: &[ExactLight]) -> ExactSets {
    let n = grid.n_tiles();
    let volumes: Vec<Volume> = (0..grid.n_cells())
        .map(|c| {
            let (w0, w1) = slices.range((c / n) as u32);
            Volume::cluster(grid, frustum, c % n, w0 as f64, w1 as f64)
        })
        .collect();
    let mut sets = vec![Vec::new(); volumes.len()];
    let mut total = 0;
    for (j, l) in lights.iter().enumerate() {
        if l.radius < 0.0 {
            continue;
        }
        for (c, v) in volumes.iter().enumerate() {
            if l.reaches_volume(v) {
                sets[c].push(j as u32);
                total += 1;
            }
        }
    }
    ExactSets { sets, total }
}

/// What [`check_dump`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpCheck {
    /// Cells checked: tiles, or clusters.
    pub tiles: usize,
    /// Entries in the dumped lists.
    pub entries: u64,
    /// Entries of the exact sets.
    pub exact_entries: u64,
    /// (tile, light index in scene.json's `lights`) pairs the lists miss.
    pub missing: Vec<(usize, u32)>,
    /// Lists that are not strictly ascending, or name a light that is not point or spot.
    pub malformed: Vec<usize>,
}

impl DumpCheck {
    /// One line: cells, entries against exact entries, missing and malformed counts.
    pub fn summary(&self) -> String {
        format!(
            "{} cells: {} list entries against {} exact entries ({:.3}×); {} missing, {} malformed lists",
            self.tiles,
            self.entries,
            self.exact_entries,
            self.tightness(),
            self.missing.len(),
            self.malformed.len()
        )
    }

    /// List entries per exact entry (1 = exact).
    pub fn tightness(&self) -> f64 {
        if self.exact_entries == 0 {
            if self.entries == 0 {
                1.0
            } else {
                f64::INFINITY
            }
        } else {
            self.entries as f64 / self.exact_entries as f64
        }
    }
}

fn dump_err(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::Output { path: path.display().to_string(), message: message.to_string() }
}

fn num(v: &Value, path: &Path, what: &str) -> Result<f64> {
    v.as_f64().ok_or_else(|| dump_err(path, format!("`{what}` is not a number")))
}

fn vec3(v: &Value, path: &Path, what: &str) -> Result<DVec3> {
    let a =
        v.as_array().filter(|a| a.len() == 3).ok_or_else(|| dump_err(path, format!("`{what}` is not [x, y, z]")))?;
    Ok(DVec3::new(num(&a[0], path, what)?, num(&a[1], path, what)?, num(&a[2], path, what)?))
}

/// A dump's four files as bytes (`check_dump` reads them from its folder; a
/// fuzzer or a host that holds them in memory passes them straight).
#[derive(Clone, Copy, Debug)]
pub struct DumpFiles<'a> {
    pub scene_json: &'a [u8],
    pub position_exr: &'a [u8],
    pub tile_offsets: &'a [u8],
    pub tile_lights: &'a [u8],
}

/// A dump read and checked for consistency, before its exact sets are computed.
pub struct ParsedDump {
    grid: TileGrid,
    culling: Culling,
    slices: SliceTable,
    frustum: Frustum,
    lights: Vec<ExactLight>,
    local_index: Vec<u32>,
    positions: Vec<Option<DVec3>>,
    lists: TileLists,
}

/// The largest position.exr a dump may hold: 16384² pixels (an rgba32f image of 4 GiB
/// would be decoded before its size could be compared with scene.json's).
const MAX_DUMP_PIXELS: u64 = 16384 * 16384;

fn u32s(bytes: &[u8], path: &Path) -> Result<Vec<u32>> {
    if !bytes.len().is_multiple_of(4) {
        return Err(dump_err(path, "length is not a multiple of 4"));
    }
    Ok(bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
}

impl ParsedDump {
    /// Reads the files; `dir` names them in errors. Every inconsistency between
    /// them is an error here, so [`Self::check`] cannot fail (or panic).
    pub fn parse(files: &DumpFiles, dir: &Path) -> Result<ParsedDump> {
        let json_path = dir.join("scene.json");
        let json: Value = serde_json::from_slice(files.scene_json).map_err(|e| dump_err(&json_path, e))?;
        if json["lighting"] != "tiled" {
            return Err(dump_err(&json_path, "not a tiled frame (`lighting` is not \"tiled\")"));
        }
        let get_u32 = |k: &str| {
            json[k]
                .as_u64()
                .and_then(|v| u32::try_from(v).ok())
                .ok_or_else(|| dump_err(&json_path, format!("`{k}` missing or not a u32")))
        };
        let (width, height, tile) = (get_u32("width")?, get_u32("height")?, get_u32("tile_size")?);
        if !super::TILE_SIZES.contains(&tile) {
            return Err(dump_err(&json_path, format!("`tile_size` {tile} is not one of {:?}", super::TILE_SIZES)));
        }
        let cutoff = num(&json["cutoff"], &json_path, "cutoff")?;
        if !(cutoff.is_finite() && cutoff >= 0.0) {
            return Err(dump_err(&json_path, "`cutoff` must be finite and ≥ 0"));
        }
        let lights_json = json["lights"].as_array().ok_or_else(|| dump_err(&json_path, "`lights` missing"))?;
        let mut lights = Vec::new();
        let mut local_index = Vec::new();
        for (k, l) in lights_json.iter().enumerate() {
            let kind = l["kind"].as_str().unwrap_or("");
            if kind == "directional" {
                continue;
            }
            let radius = match &l["radius"] {
                Value::Null => f64::INFINITY,
                r => num(r, &json_path, "radius")?,
            };
            let att = l["attenuation"]
                .as_array()
                .filter(|a| a.len() == 3)
                .ok_or_else(|| dump_err(&json_path, format!("light {k}: `attenuation` is not [c0, c1, c2]")))?;
            let c = [num(&att[0], &json_path, "c0")?, num(&att[1], &json_path, "c1")?, num(&att[2], &json_path, "c2")?];
            let spot = if kind == "spot" {
                let ambient = vec3(&l["ambient"], &json_path, "ambient")?.max_element();
                Some((
                    vec3(&l["to_light"], &json_path, "to_light")?,
                    num(&l["cos_outer"], &json_path, "cos_outer")?,
                    ambient,
                    c,
                ))
            } else {
                None
            };
            let range = match &l["range"] {
                Value::Null => f64::INFINITY,
                r => num(r, &json_path, "range")?,
            };
            // Only a spot's ambient matters (its cone does not cut it); a point light's is its radius.
            let ambient_radius = match &spot {
                Some((_, _, ambient, _)) => super::radius::reach(*ambient, c[0], c[1], c[2], cutoff).min(range),
                None => radius,
            };
            let center = vec3(&l["position"], &json_path, "position")?;
            lights.push(ExactLight { center, radius, spot, cutoff, ambient_radius });
            local_index.push(k as u32);
        }
        let pos_path = dir.join("position.exr");
        let mut reader =
            image::ImageReader::with_format(std::io::Cursor::new(files.position_exr), image::ImageFormat::OpenExr);
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(16384);
        limits.max_image_height = Some(16384);
        limits.max_alloc = Some(MAX_DUMP_PIXELS * 16);
        reader.limits(limits);
        let img = reader.decode().map_err(|e| dump_err(&pos_path, e))?.to_rgba32f();
        if img.dimensions() != (width, height) {
            return Err(dump_err(&pos_path, "size differs from scene.json"));
        }
        let culling = match &json["culling"] {
            // Dumps before version 3 have no `culling`: their lists are the depth mask's.
            Value::Null => Culling::DepthMask,
            v => v
                .as_str()
                .and_then(Culling::from_name)
                // Lists are never built for `auto` (a setting): a dump names what ran.
                .filter(|c| *c != Culling::Auto)
                .ok_or_else(|| dump_err(&json_path, "`culling` is not tiles, depth-mask or clusters"))?,
        };
        let slices = if culling == Culling::Clusters {
            let bounds: Option<Vec<f32>> = json["slices"]
                .as_array()
                .map(|a| a.iter().map(|v| v.as_f64().map(|x| x as f32)).collect::<Option<Vec<f32>>>())
                .unwrap_or(None);
            let bounds = bounds.ok_or_else(|| dump_err(&json_path, "`slices` missing or not numbers"))?;
            if bounds.len() < 2
                || bounds.len() > super::MAX_SLICES as usize + 1
                || bounds.iter().any(|b| !b.is_finite())
                || bounds.windows(2).any(|w| w[0] >= w[1])
            {
                return Err(dump_err(&json_path, "`slices` must be 2 to 33 finite, strictly ascending depths"));
            }
            SliceTable { bounds }
        } else {
            SliceTable::default()
        };
        let fj = &json["frustum"];
        let frustum = if fj.is_null() {
            if culling == Culling::Clusters {
                return Err(dump_err(&json_path, "a clusters dump needs `frustum`"));
            }
            Frustum { scale: [1.0; 2], offset: [0.0; 2], near: 0.0, far: f64::INFINITY, orthographic: false }
        } else {
            let pair = |k: &str| -> Result<[f64; 2]> {
                let a = fj[k]
                    .as_array()
                    .filter(|a| a.len() == 2)
                    .ok_or_else(|| dump_err(&json_path, format!("`frustum.{k}` is not [x, y]")))?;
                Ok([num(&a[0], &json_path, k)?, num(&a[1], &json_path, k)?])
            };
            let (scale, offset) = (pair("scale")?, pair("offset")?);
            if scale.iter().chain(&offset).any(|v| !v.is_finite()) || scale.contains(&0.0) {
                return Err(dump_err(&json_path, "`frustum` scale must be finite and non-zero, offset finite"));
            }
            let orthographic = fj["orthographic"]
                .as_bool()
                .ok_or_else(|| dump_err(&json_path, "`frustum.orthographic` is not a boolean"))?;
            Frustum { scale, offset, near: 0.0, far: f64::INFINITY, orthographic }
        };
        let grid = TileGrid::new(width, height, tile).with_slices(slices.slices());
        if (grid.tiles_x, grid.tiles_y) != (get_u32("tiles_x")?, get_u32("tiles_y")?) {
            return Err(dump_err(&json_path, "tiles_x/tiles_y do not match width, height and tile_size"));
        }
        let positions: Vec<Option<DVec3>> =
            img.pixels().map(|p| (p[3] != 0.0).then(|| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))).collect();
        let offsets = u32s(files.tile_offsets, &dir.join("tile_offsets.bin"))?;
        let entries = u32s(files.tile_lights, &dir.join("tile_lights.bin"))?;
        if offsets.len() != grid.n_cells() + 1
            || offsets[0] != 0
            || offsets.windows(2).any(|w| w[0] > w[1])
            || *offsets.last().unwrap_or(&0) as usize != entries.len()
        {
            return Err(dump_err(
                dir,
                "tile_offsets.bin is not an ascending prefix of tile_lights.bin with one offset per cell plus the total",
            ));
        }
        let covered = vec![0; grid.n_cells()];
        let lists = TileLists { grid, culling, slices: slices.clone(), offsets, entries, covered };
        Ok(ParsedDump { grid, culling, slices, frustum, lights, local_index, positions, lists })
    }

    /// The exact test's work (what a fuzzer bounds): covered pixels × point and spot
    /// lights, or for clusters cells × lights in polyhedron solves (some 40 a light,
    /// up to 400 times as many for a spot's cone).
    pub fn work(&self) -> u64 {
        if self.culling == Culling::Clusters {
            let spots = self.lights.iter().filter(|l| l.spot.is_some()).count() as u64;
            return self.grid.n_cells() as u64 * (self.lights.len() as u64 + 400 * spots) * 41;
        }
        self.positions.iter().filter(|p| p.is_some()).count() as u64 * self.lights.len() as u64
    }

    /// The exact sets against the dumped lists.
    pub fn check(&self) -> DumpCheck {
        let (grid, lists, local_index) = (&self.grid, &self.lists, &self.local_index);
        let exact = if self.culling == Culling::Clusters {
            exact_cluster_sets(grid, &self.slices, &self.frustum, &self.lights)
        } else {
            exact_tile_sets(grid, &self.positions, &self.lights)
        };
        let mut check = DumpCheck {
            tiles: grid.n_cells(),
            entries: lists.entries.len() as u64,
            exact_entries: exact.total,
            missing: Vec::new(),
            malformed: Vec::new(),
        };
        for t in 0..grid.n_cells() {
            let list = lists.list(t);
            if list.windows(2).any(|w| w[0] >= w[1]) || list.iter().any(|i| local_index.binary_search(i).is_err()) {
                check.malformed.push(t);
            }
            for &j in &exact.sets[t] {
                let idx = local_index[j as usize];
                if list.binary_search(&idx).is_err() {
                    check.missing.push((t, idx));
                }
            }
        }
        check
    }
}

/// Recomputes the exact sets of a tiled frame's dump from its files alone
/// (position.exr, scene.json's lights and radii, tile_offsets.bin,
/// tile_lights.bin) and compares them with the dumped lists.
pub fn check_dump(dir: &Path) -> Result<DumpCheck> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read(&path).map_err(|e| dump_err(&path, e))
    };
    let (json, exr) = (read("scene.json")?, read("position.exr")?);
    let (offsets, lights) = (read("tile_offsets.bin")?, read("tile_lights.bin")?);
    let files = DumpFiles { scene_json: &json, position_exr: &exr, tile_offsets: &offsets, tile_lights: &lights };
    Ok(ParsedDump::parse(&files, dir)?.check())
}
