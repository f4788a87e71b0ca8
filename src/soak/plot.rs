//! A soak run's memory over its frames as a PNG (plotters, bitmap backend):
//! the renderer's own GPU bytes, wgpu's device-wide buffer + texture bytes
//! (where counted) and the process's RSS, in MiB on a log axis (the big
//! frames are two to three orders above the small ones), with the big
//! frames marked and the baseline drawn across.

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use super::Report;
use crate::bench::plots::{ensure_font, save_rgb};

const MIB: f64 = 1024.0 * 1024.0;

/// Writes the memory plot of `report` to `path`.
pub fn memory(path: &Path, report: &Report) -> Result<()> {
    ensure_font()?;
    const W: u32 = 1200;
    const H: u32 = 640;
    let frames = &report.frames;
    let gpu: Vec<(f64, f64)> = frames.iter().map(|f| (f.frame as f64, f.gpu_bytes as f64 / MIB)).collect();
    let wgpu: Vec<(f64, f64)> = frames
        .iter()
        .filter_map(|f| Some((f.frame as f64, (f.wgpu_bytes?.0 + f.wgpu_bytes?.1) as f64 / MIB)))
        // GL's hal counts nothing: zeros have no place on the log axis.
        .filter(|p| p.1 > 0.0)
        .collect();
    let rss: Vec<(f64, f64)> =
        frames.iter().filter_map(|f| Some((f.frame as f64, f.rss_bytes? as f64 / MIB))).collect();
    let all = || gpu.iter().chain(&wgpu).chain(&rss).map(|p| p.1).filter(|v| *v > 0.0);
    let y0 = all().fold(f64::MAX, f64::min) / 1.5;
    let y1 = all().fold(f64::MIN, f64::max) * 1.5;
    let x1 = frames.len().max(2) as f64;
    if !(y0 > 0.0 && y1 > y0) {
        return Err(anyhow!("nothing to plot"));
    }
    let s = &report.summary;
    let title = format!(
        "tilelight soak, seed {}: {} random frames ({} big); {}",
        s.seed, s.soak_frames, s.big_frames, s.adapter
    );
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x1, (y0..y1).log_scale())
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc("frame (warm-up, settle, random frames, settle)")
            .y_desc("MiB")
            .y_label_formatter(&|y| if *y >= 10.0 { format!("{y:.0}") } else { format!("{y:.1}") })
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        let series = [
            ("renderer GPU bytes (Renderer::gpu_bytes)", &gpu, RGBColor(31, 119, 180)),
            ("wgpu buffers + textures, whole device (counters)", &wgpu, RGBColor(44, 160, 44)),
            ("process RSS", &rss, RGBColor(214, 39, 40)),
        ];
        for (name, points, color) in series {
            if points.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(1)))
                .map_err(|e| anyhow!("{e:?}"))?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        let base = s.baseline_gpu_bytes as f64 / MIB;
        if base > 0.0 {
            chart
                .draw_series(DashedLineSeries::new([(0.0, base), (x1, base)], 6, 4, BLACK.stroke_width(1)))
                .map_err(|e| anyhow!("{e:?}"))?
                .label("renderer baseline (small scene, warmed)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        chart
            .draw_series(
                frames
                    .iter()
                    .filter(|f| f.big)
                    .map(|f| Circle::new((f.frame as f64, f.gpu_bytes as f64 / MIB), 3, BLACK.filled())),
            )
            .map_err(|e| anyhow!("{e:?}"))?
            .label("big frames")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    save_rgb(path, W, H, buf)
}
