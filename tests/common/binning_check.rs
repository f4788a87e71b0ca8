//! The binning checks the tiled tests share (tests/binning.rs, tests/culling.rs):
//! a frame's lists against the f64 exact sets (point-based for tiles, volume-based
//! for clusters), the CPU mirror and brute force within the cutoff's bound.

use glam::DVec3;
use tilelight::builtin::{self, Rng};
use tilelight::headless::Offscreen;
use tilelight::low_level::binning::{
    cpu_binning, exact_cluster_sets, exact_tile_sets, Culling, ExactLight, LightingMode, TileLists,
};
use tilelight::scene::*;
use tilelight::{FrameInfo, GBufferImage, HdrImage, RenderSettings, Renderer};

use super::{assert_records_match, gpu};

pub struct Frame {
    pub hdr: HdrImage,
    pub gbuffer: GBufferImage,
    pub info: FrameInfo,
    pub lists: Option<TileLists>,
    pub renderer: Renderer,
}

pub fn render(scene: &Scene, settings: RenderSettings, w: u32, h: u32) -> Frame {
    let ctx = gpu();
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, settings).expect("renderer");
    renderer.load_scene(scene).expect("load");
    // The lists are read back whole: a frame whose lists overflowed is rendered again.
    renderer.redo_overflow = true;
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba8UnormSrgb);
    let info = renderer.render(scene, &target.target()).expect("render");
    let lists = (info.grid.is_some() && info.batches == 1).then(|| renderer.read_tile_lists().expect("lists"));
    Frame { hdr: renderer.read_hdr().unwrap(), gbuffer: renderer.read_gbuffer().unwrap(), info, lists, renderer }
}

pub fn brute(settings: RenderSettings) -> RenderSettings {
    RenderSettings { lighting: LightingMode::BruteForce, ..settings }
}

/// What one scene's binning check found.
pub struct Report {
    pub entries: u64,
    pub exact: u64,
    pub mirror_diffs: usize,
}

/// Checks a tiled frame's lists (conservative, ascending, mirror) and image
/// (against brute force within the cutoff bound); returns the figures.
pub fn check(name: &str, scene: &Scene, settings: RenderSettings, w: u32, h: u32) -> Report {
    check_against(name, scene, settings, w, h, None)
}

/// [`check`] with the brute-force image already rendered (it does not depend
/// on the tile size, and at thousands of lights it is most of the check's time).
pub fn check_against(
    name: &str,
    scene: &Scene,
    settings: RenderSettings,
    w: u32,
    h: u32,
    brute_image: Option<&HdrImage>,
) -> Report {
    let mut tiled = render(scene, settings, w, h);
    // What the light transform made on the GPU, and the CPU twin's records from the f64 lights.
    let (mgrid, params, cull) = tiled.renderer.read_binning_inputs().unwrap().expect("binning inputs");
    assert_records_match(name, &cull, tiled.renderer.last_cpu_culling(), tiled.renderer.lights_are_f64());
    let lists = tiled.lists.as_ref().unwrap_or_else(|| panic!("{name}: not a single-batch tiled frame"));
    let grid = lists.grid;
    let gb = &tiled.gbuffer;
    let positions: Vec<Option<DVec3>> =
        (0..gb.position.len()).map(|i| gb.material(i).map(|_| glam::Vec3::from(gb.position(i)).as_dvec3())).collect();
    let view = tiled.renderer.last_view_lights();
    let exact_lights: Vec<ExactLight> = view.local.iter().map(|l| ExactLight::from_view(l, settings.cutoff)).collect();
    assert_eq!(lists.culling, settings.culling, "{name}: the lists' strategy");
    // Tiles: the lights reaching a covered pixel; clusters: those reaching the cluster's volume.
    let exact = if settings.culling == Culling::Clusters {
        assert_eq!(grid.slices, lists.slices.slices(), "{name}: slices");
        let frustum = scene.camera.frustum(w as f64 / h as f64);
        exact_cluster_sets(&grid, &lists.slices, &frustum, &exact_lights)
    } else {
        assert_eq!(grid.slices, 1, "{name}: tiles have one slice");
        exact_tile_sets(&grid, &positions, &exact_lights)
    };
    for t in 0..grid.n_cells() {
        let list = lists.list(t);
        assert!(list.windows(2).all(|w| w[0] < w[1]), "{name}: cell {t}'s list is not strictly ascending: {list:?}");
        for j in &exact.sets[t] {
            let tile = grid.tile_of_cell(t);
            assert!(
                list.binary_search(j).is_ok(),
                "{name}: cell {t} (tile {}, {}, slice {}) misses light {j} (\"{}\"), which reaches it",
                tile as u32 % grid.tiles_x,
                tile as u32 / grid.tiles_x,
                t / grid.n_tiles(),
                scene.lights[view.local[*j as usize].source].name
            );
        }
    }
    // The CPU mirror repeats the binning in f32 from the same G-buffer.
    assert_eq!(mgrid, grid);
    let mirror = cpu_binning(&grid, &params, &cull, gb);
    let mut mirror_diffs = 0;
    assert_eq!(mirror.fine.offsets.len(), lists.offsets.len(), "{name}: the mirror's cells");
    for t in 0..grid.n_cells() {
        let (g, c) = (lists.list(t), mirror.fine.list(t));
        if g != c {
            let extra: Vec<_> = g.iter().filter(|j| !c.contains(j)).collect();
            let lacking: Vec<_> = c.iter().filter(|j| !g.contains(j)).collect();
            println!("{name}: borderline tile {t}: GPU-only {extra:?}, mirror-only {lacking:?}");
            mirror_diffs += extra.len() + lacking.len();
        }
    }
    assert!(
        mirror_diffs as u64 <= 1 + lists.entries.len() as u64 / 1000,
        "{name}: {mirror_diffs} entries differ from the CPU mirror"
    );
    // The image: tiled = brute force, up to ε · K for every light a tile left out, plus f32 summation order.
    let rendered;
    let reference = match brute_image {
        Some(image) => image,
        None => {
            rendered = render(scene, brute(settings), w, h).hdr;
            &rendered
        }
    };
    let n_local = view.local.len();
    let mut worst = 0.0f64;
    for (i, (a, b)) in tiled.hdr.pixels.iter().zip(&reference.pixels).enumerate() {
        assert!(a.iter().all(|c| c.is_finite()), "{name}: pixel {i} is not finite");
        let Some(mi) = gb.material(i) else {
            assert_eq!(a, b, "{name}: background pixel {i}");
            continue;
        };
        let m = &scene.materials[mi];
        let k = (m.ka() + m.diffuse + m.specular).max_element();
        let (x, y) = (i as u32 % w, i as u32 / w);
        // The lights the cutoff may take from this pixel: all but those whose influence reaches it
        // (which the tile's exact set, and so its list, holds).
        let p = positions[i].expect("covered");
        // (A pixel on a slice edge may have been shaded with the neighbouring cluster's list:
        // both hold its lights up to the edge's rounding.)
        let cell = lists.cell_of(x, y, gb.position(i)[2]);
        let reaching = exact.sets[cell].iter().filter(|j| exact_lights[**j as usize].reaches(p)).count();
        let cut = n_local - reaching;
        for c in 0..3 {
            let allowed = settings.cutoff * k * cut as f64 + 1e-5 * (b[c] as f64).abs() + 1e-7;
            let err = (a[c] as f64 - b[c] as f64).abs();
            worst = worst.max(err / allowed);
            assert!(
                err <= allowed,
                "{name}: pixel ({x}, {y}) channel {c}: tiled {} vs brute {} (allowed {allowed:.3e})",
                a[c],
                b[c]
            );
        }
    }
    let (mean, max) = lists.lights_per_tile();
    println!(
        "{name}: {}×{}×{} cells of {}, {} entries vs {} exact ({:.3}×), lights/cell mean {mean:.1} max {max}, \
         mirror diffs {mirror_diffs}, image error/bound {worst:.3}",
        grid.tiles_x,
        grid.tiles_y,
        grid.slices,
        grid.tile_size,
        lists.entries.len(),
        exact.total,
        lists.entries.len() as f64 / exact.total.max(1) as f64,
    );
    Report { entries: lists.entries.len() as u64, exact: exact.total, mirror_diffs }
}

/// Lights of every awkward kind over the lab's geometry.
pub fn awkward_scene(seed: u64, ortho: bool) -> Scene {
    let mut rng = Rng::new(seed);
    let mut scene = builtin::lab();
    scene.lights.truncate(1);
    if ortho {
        scene.camera.projection = Projection::Orthographic { height: 12.0, near: 0.1, far: 100.0 };
    }
    let eye = scene.camera.eye;
    let forward = (scene.camera.target - eye).normalize();
    for i in 0..60 {
        let colour = DVec3::new(rng.range(0.1, 2.0), rng.range(0.1, 2.0), rng.range(0.1, 2.0));
        let pos = match i % 6 {
            // Behind the camera, some reaching forward past the eye.
            0 => eye - forward * rng.range(0.05, 3.0) + DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.0),
            // Straddling the near plane.
            1 => eye + forward * rng.range(0.0, 0.3) + DVec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), 0.0),
            _ => DVec3::new(rng.range(-7.0, 7.0), rng.range(0.0, 3.0), rng.range(-6.0, 5.0)),
        };
        let att = Attenuation::new(rng.range(0.0, 1.0), rng.range(0.0, 1.0), rng.range(0.0, 2.0));
        let range = match i % 5 {
            0 => None,
            1 => Some(0.01),
            2 => Some(rng.range(0.5, 3.0)),
            3 => Some(100.0),
            _ => Some(rng.range(2.0, 8.0)),
        };
        let mut l = if i % 3 == 0 {
            let (inner, outer) = match i % 4 {
                0 => (std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
                1 => (0.0, 1e-3),
                2 => (0.3, 0.3),
                _ => (rng.range(0.0, 0.6), rng.range(0.6, 1.2)),
            };
            let dir = DVec3::new(rng.range(-1.0, 1.0), -1.0, rng.range(-1.0, 1.0));
            Light::spot(&format!("spot {i}"), pos, dir, colour, att, inner, outer)
        } else {
            Light::point(&format!("point {i}"), pos, colour, att)
        };
        l.ambient = colour * if i % 2 == 0 { 0.0 } else { 0.05 };
        scene.lights.push(l.with_range(range));
    }
    // No attenuation at all and no range: reaches everywhere, whatever ε.
    scene.lights.push(Light::point("everywhere", DVec3::new(0.0, 2.0, 0.0), DVec3::splat(0.05), Attenuation::NONE));
    scene
}
