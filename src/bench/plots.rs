//! PNG charts of a benchmark run (plotters, bitmap backend): time per pass
//! against the light count (log-log), and the speed-up over brute force.
//!
//! Text is drawn with ab_glyph from a TrueType file found at run time, so no
//! system font library is linked; without one the charts cannot be labelled
//! and are not written (the error says which fonts were looked for).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;

use super::report::{Row, PASSES};

const FONT_DIRS: [&str; 3] = ["/usr/share/fonts", "/usr/local/share/fonts", "/Library/Fonts"];
const PREFERRED: [&str; 3] = ["DejaVuSans.ttf", "LiberationSans-Regular.ttf", "Arial.ttf"];

fn find_font() -> Option<PathBuf> {
    let mut found = Vec::new();
    let mut stack: Vec<PathBuf> = FONT_DIRS.iter().map(PathBuf::from).collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("ttf")) {
                found.push(p);
            }
        }
    }
    found.sort();
    PREFERRED
        .iter()
        .find_map(|name| found.iter().find(|p| p.file_name().is_some_and(|f| f == *name)).cloned())
        .or_else(|| found.into_iter().next())
}

/// Registers a font for plotters once per process (the accuracy frontier and `tilelight view`'s help use it too).
pub fn ensure_font() -> Result<()> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let path = find_font().ok_or_else(|| {
            format!("no TrueType font under {FONT_DIRS:?} to label the plots (e.g. apt-get install fonts-dejavu-core)")
        })?;
        let bytes: &'static [u8] = Box::leak(std::fs::read(&path).map_err(|e| e.to_string())?.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{} is not a usable font", path.display()))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

const W: u32 = 960;
const H: u32 = 600;

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(0, 0, 0),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// A named series of (lights, value) points; values ≤ 0 are left out (log axes).
struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    dashed: bool,
}

fn log_chart(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<()> {
    let pts = || series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts() {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        bail!("nothing to plot for {title}");
    }
    let (x0, x1) = (x0 / 1.5, x1 * 1.5);
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|x| format_count(*x))
            .y_label_formatter(&|y| format_value(*y))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        for (i, s) in series.iter().enumerate() {
            if s.points.is_empty() {
                continue;
            }
            let color = COLORS[i % COLORS.len()];
            let style = ShapeStyle { color: color.to_rgba(), filled: false, stroke_width: 2 };
            let line: Vec<(f64, f64)> = s.points.clone();
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(line.clone(), 8, 5, style))
                    .map_err(|e| anyhow!("{e:?}"))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            } else {
                chart
                    .draw_series(LineSeries::new(line.clone(), style))
                    .map_err(|e| anyhow!("{e:?}"))?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            }
            chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(|e| anyhow!("{e:?}"))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    save_rgb(path, W, H, buf)
}

/// Writes a plot's RGB bitmap as a PNG (every chart of the CLI ends so).
pub(crate) fn save_rgb(path: &Path, width: u32, height: u32, buf: Vec<u8>) -> Result<()> {
    let img = image::RgbImage::from_raw(width, height, buf).context("plot buffer size")?;
    img.save(path).with_context(|| format!("writing {}", path.display()))
}

fn format_count(x: f64) -> String {
    if x >= 1e6 {
        format!("{}M", x / 1e6)
    } else if x >= 1e3 {
        format!("{}k", x / 1e3)
    } else {
        format!("{x}")
    }
}

fn format_value(y: f64) -> String {
    if y >= 1.0 {
        format!("{y:.0}")
    } else {
        format!("{y:.2}")
    }
}

/// Writes the charts for `rows` into `dir`; returns the files written.
pub fn write_plots(dir: &Path, adapter: &str, width: u32, height: u32, rows: &[Row]) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let measured: Vec<&Row> = rows.iter().filter(|r| r.skipped.is_none()).collect();
    let mut written = Vec::new();
    let motion = |m: &str| format!("motion-{m}");
    // Time per pass against lights: one chart per scene, density, motion and tile size.
    let mut groups: BTreeMap<(String, String, String, u32), Vec<&Row>> = BTreeMap::new();
    for r in measured.iter().filter(|r| r.tile.is_some()) {
        groups.entry((r.scene.clone(), r.density.clone(), r.motion.clone(), r.tile.unwrap_or(0))).or_default().push(r);
    }
    for ((scene, density, moving, tile), mut g) in groups {
        g.sort_by_key(|r| r.lights);
        let mut series: Vec<Series> = PASSES
            .iter()
            .map(|p| Series {
                name: format!("{p} (GPU)"),
                points: g.iter().map(|r| (r.lights as f64, r.pass(p))).filter(|p| p.1 > 0.0).collect(),
                dashed: false,
            })
            .collect();
        series.push(Series {
            name: "whole frame (wall)".into(),
            points: g.iter().map(|r| (r.lights as f64, r.wall_ms)).collect(),
            dashed: true,
        });
        series.push(Series {
            name: "CPU to submit".into(),
            points: g.iter().map(|r| (r.lights as f64, r.cpu_ms)).filter(|p| p.1 > 0.0).collect(),
            dashed: true,
        });
        let path = dir.join(format!("passes_{scene}_{density}_t{tile}_{}.png", motion(&moving)));
        let title = format!("{scene}, {density} density, tile {tile}, lights {}: {width}×{height}", motion(&moving));
        log_chart(&path, &title, &format!("point/spot lights — {adapter}"), "median ms", &series)?;
        written.push(path);
    }
    // Speed-up of tiled over brute force (wall time), one line per tile size.
    let mut cases: BTreeMap<(String, String, String), Vec<&Row>> = BTreeMap::new();
    for r in &measured {
        cases.entry((r.scene.clone(), r.density.clone(), r.motion.clone())).or_default().push(r);
    }
    for ((scene, density, moving), g) in cases {
        let brute: BTreeMap<usize, f64> =
            g.iter().filter(|r| r.tile.is_none()).map(|r| (r.lights, r.wall_ms)).collect();
        if brute.is_empty() {
            continue;
        }
        let mut tiles: Vec<u32> = g.iter().filter_map(|r| r.tile).collect();
        tiles.sort();
        tiles.dedup();
        let series: Vec<Series> = tiles
            .iter()
            .map(|&t| {
                let mut points: Vec<(f64, f64)> = g
                    .iter()
                    .filter(|r| r.tile == Some(t) && r.wall_ms > 0.0)
                    .filter_map(|r| brute.get(&r.lights).map(|b| (r.lights as f64, b / r.wall_ms)))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series { name: format!("tile {t}"), points, dashed: false }
            })
            .collect();
        if series.iter().all(|s| s.points.is_empty()) {
            continue;
        }
        let path = dir.join(format!("speedup_{scene}_{density}_{}.png", motion(&moving)));
        let title = format!("tiled over brute force (wall), {scene}, {density} density, {width}×{height}");
        log_chart(&path, &title, &format!("point/spot lights — {adapter}"), "speed-up ×", &series)?;
        written.push(path);
    }
    Ok(written)
}
