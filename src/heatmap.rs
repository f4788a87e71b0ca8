//! Lights-per-tile heatmap: each tile of the rendered image tinted by how
//! many lights its list holds (a colour ramp, linear from 0 to the maximum), with a
//! colour bar and its numbers underneath, so a glance shows where the
//! lighting cost of a frame goes. Empty tiles (no geometry) stay grey.

use crate::binning::TileLists;

/// A 3×5 pixel font for the colour bar's numbers.
const DIGITS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
];

/// Control points of a dark-blue → teal → yellow → red ramp (close to "turbo").
const RAMP: [[f32; 3]; 6] = [
    [0.19, 0.07, 0.23],
    [0.16, 0.45, 0.89],
    [0.10, 0.81, 0.66],
    [0.64, 0.99, 0.24],
    [0.98, 0.73, 0.22],
    [0.80, 0.11, 0.04],
];

/// The ramp's sRGB colour at `t` ∈ [0, 1] (shaders/heatmap.wgsl has the GPU overlay's copy).
pub fn ramp(t: f32) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * (RAMP.len() - 1) as f32;
    let i = (x as usize).min(RAMP.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| ((RAMP[i][k] * (1.0 - f) + RAMP[i + 1][k] * f) * 255.0).round() as u8;
    [c(0), c(1), c(2)]
}

/// Where a count sits on the scale from 0 to `max`.
fn scale(count: u32, max: u32) -> f32 {
    if max == 0 {
        return 0.0;
    }
    (count as f32 / max as f32).clamp(0.0, 1.0)
}

fn draw_number(img: &mut image::RgbaImage, mut x: u32, y: u32, n: u32, zoom: u32) {
    for ch in n.to_string().bytes() {
        let glyph = DIGITS[(ch - b'0') as usize];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3u32 {
                if bits & (0b100 >> col) != 0 {
                    for dy in 0..zoom {
                        for dx in 0..zoom {
                            let (px, py) = (x + col * zoom + dx, y + row as u32 * zoom + dy);
                            if px < img.width() && py < img.height() {
                                img.put_pixel(px, py, image::Rgba([255, 255, 255, 255]));
                            }
                        }
                    }
                }
            }
        }
        x += 4 * zoom;
    }
}

/// The heatmap of `lists` over `frame` (the frame's PNG, same size), with a
/// colour bar below labelled 0, the middle count and the maximum. Clusters
/// need the frame's G-buffer (`gbuffer`): a pixel shows the list of the
/// cluster holding its depth (without it, uncovered, as a background pixel).
pub fn heatmap(
    lists: &TileLists,
    frame: &image::RgbaImage,
    gbuffer: Option<&crate::images::GBufferImage>,
) -> image::RgbaImage {
    let g = &lists.grid;
    let (w, h) = (g.width, g.height);
    // The cell a pixel is shaded with (None: no geometry there).
    let cell = |x: u32, y: u32| -> Option<usize> {
        let t = g.tile_of(x, y);
        if g.slices <= 1 {
            return (lists.covered[t] != 0).then_some(t);
        }
        let gb = gbuffer?;
        let i = (y * w + x) as usize;
        gb.material(i).map(|_| lists.cell_of(x, y, gb.position(i)[2]))
    };
    let len = |c: usize| lists.offsets[c + 1] - lists.offsets[c];
    let max =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter_map(|(x, y)| cell(x, y)).map(len).max().unwrap_or(0);
    let zoom = (w / 320).clamp(1, 4);
    let bar = 14 * zoom;
    let mut img = image::RgbaImage::from_pixel(w, h + bar, image::Rgba([24, 24, 28, 255]));
    for y in 0..h {
        for x in 0..w {
            let p = frame.get_pixel(x, y);
            let grey = (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0;
            let edge = x % g.tile_size == 0 || y % g.tile_size == 0;
            let out = if let Some(t) = cell(x, y) {
                let c = ramp(scale(len(t), max));
                // Mostly the colour, a little of the picture so the scene stays readable.
                let mix = |k: usize| (c[k] as f32 * (0.75 + 0.25 * grey) * if edge { 0.8 } else { 1.0 }) as u8;
                [mix(0), mix(1), mix(2)]
            } else {
                let v = (40.0 + 60.0 * grey) as u8;
                [v, v, v]
            };
            img.put_pixel(x, y, image::Rgba([out[0], out[1], out[2], 255]));
        }
    }
    colour_bar(&mut img, h, max, zoom);
    img
}

/// The colour bar under an image `h` pixels high: a ramp across the width
/// with 0, the middle count and `max` written under it.
fn colour_bar(img: &mut image::RgbaImage, h: u32, max: u32, zoom: u32) {
    let w = img.width();
    let (x0, x1) = (4 * zoom, w.saturating_sub(4 * zoom).max(4 * zoom + 1));
    for x in x0..x1 {
        let t = (x - x0) as f32 / (x1 - x0 - 1).max(1) as f32;
        let c = ramp(t);
        for y in h + zoom..h + 4 * zoom {
            img.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
        }
    }
    let label_y = h + 6 * zoom;
    draw_number(img, x0, label_y, 0, zoom);
    let digits = |n: u32| n.to_string().len() as u32;
    if max > 0 {
        let mid = max / 2;
        let mid_x = (x0 + x1) / 2;
        if mid > 0 && mid < max {
            draw_number(img, mid_x.saturating_sub(2 * zoom * digits(mid)), label_y, mid, zoom);
        }
        draw_number(img, x1.saturating_sub(4 * zoom * digits(max)), label_y, max, zoom);
    }
}

/// A per-pixel count map: `count(x, y)` on the ramp from 0 to `max` (None:
/// no geometry, dark grey), with the colour bar underneath; the culling
/// comparison's picture of wasted list entries.
pub fn count_map(w: u32, h: u32, max: u32, count: impl Fn(u32, u32) -> Option<u32>) -> image::RgbaImage {
    let zoom = (w / 320).clamp(1, 4);
    let mut img = image::RgbaImage::from_pixel(w, h + 14 * zoom, image::Rgba([24, 24, 28, 255]));
    for y in 0..h {
        for x in 0..w {
            let c = match count(x, y) {
                Some(n) => ramp(scale(n, max)),
                None => [40, 40, 40],
            };
            img.put_pixel(x, y, image::Rgba([c[0], c[1], c[2], 255]));
        }
    }
    colour_bar(&mut img, h, max, zoom);
    img
}
