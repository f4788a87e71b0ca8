//! The accuracy-cost frontier as a PNG (plotters, bitmap backend): each
//! switch's RMSE against the exact model over its median GPU frame time, log
//! scale, with the non-dominated rows joined (nothing else is both faster and
//! more accurate).
//!
//! Text is drawn with ab_glyph from a TrueType file found at run time, so no
//! system font library is linked; without one the plot is not written (the
//! error says where fonts were looked for).

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use super::run::Row;
use crate::bench::plots::{ensure_font, save_rgb};

/// RMSE below this is drawn at it (the exact row's f32 rounding is ~1e-7).
const FLOOR: f64 = 1e-9;

pub fn frontier(path: &Path, title: &str, rows: &[Row]) -> Result<()> {
    ensure_font()?;
    let pts: Vec<(f64, f64, &str)> = rows
        .iter()
        .filter_map(|r| Some((r.times?.total_ms(), r.exact.rmse.max(FLOOR), r.switch.name.as_str())))
        .filter(|(t, _, _)| *t > 0.0)
        .collect();
    if pts.is_empty() {
        return Err(anyhow!("no timed rows to plot (the adapter has no timestamps?)"));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, _) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (x0, x1) = (x0 * 0.8, x1 * 1.25);
    let (y0, y1) = (y0 / 3.0, y1 * 3.0);
    const W: u32 = 1000;
    const H: u32 = 640;
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("GPU time per frame, ms (median, sum of passes)")
            .y_desc("RMSE against the exact f64 model (linear HDR)")
            .label_style(("sans-serif", 14))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string())
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()?;
        // The frontier: sorted by time, keep each row more accurate than every faster one.
        let mut sorted = pts.clone();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut front = Vec::new();
        let mut best = f64::MAX;
        for &(x, y, _) in &sorted {
            if y < best {
                front.push((x, y));
                best = y;
            }
        }
        chart
            .draw_series(LineSeries::new(front, RGBColor(214, 39, 40).stroke_width(2)))?
            .label("frontier")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(214, 39, 40).stroke_width(2)));
        // Labels placed greedily, fastest row first: each at the first offset from its point
        // (above, below, then further out) where it overlaps no label already placed, so rows
        // of equal cost and error (the culling strategies, the small cutoffs) stay readable.
        let mut placed: Vec<[i32; 4]> = Vec::new();
        let right = chart.plotting_area().get_pixel_range().0.end;
        for &(x, y, name) in &sorted {
            let (px, py) = chart.backend_coord(&(x, y));
            let (w, h) = (7 * name.chars().count() as i32, 14);
            // Left of the point where the label would leave the plot on the right.
            let dx = if px + 6 + w > right { -6 - w } else { 6 };
            let rect = |dy: i32| [px + dx, py + dy, px + dx + w, py + dy + h];
            let free =
                |r: &[i32; 4]| placed.iter().all(|q| r[2] <= q[0] || q[2] <= r[0] || r[3] <= q[1] || q[3] <= r[1]);
            let dy =
                [-14, 2, -28, 16, -42, 30, -56, 44, -70, 58].into_iter().find(|&dy| free(&rect(dy))).unwrap_or(-14);
            placed.push(rect(dy));
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y))
                    + Circle::new((0, 0), 4, RGBColor(31, 119, 180).filled())
                    + Text::new(name.to_string(), (dx, dy), ("sans-serif", 13)),
            ))?;
        }
        chart.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
        root.present()?;
    }
    save_rgb(path, W, H, buf)?;
    Ok(())
}
