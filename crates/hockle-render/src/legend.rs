//! A colour bar with its range, drawn straight into a frame's pixels (headless frames have
//! no egui to draw it); a 3×5 pixel font covers the digits of the range labels.

use super::color::{ColorBy, ColorScale, linear_to_srgb};
use image::{Rgba, RgbaImage};

/// Draws the colour bar of `scale` at the right edge of `img` with its max at the top and
/// its min at the bottom. Does nothing for [`ColorBy::Plain`] or a tiny image.
pub fn draw_color_bar(img: &mut RgbaImage, scale: &ColorScale) {
    if scale.mode == ColorBy::Plain || img.width() < 80 || img.height() < 60 {
        return;
    }
    let (w, h) = img.dimensions();
    let bar_w = (w / 60).max(8);
    let x0 = w - bar_w - (w / 40).max(8);
    let y0 = h / 8;
    let y1 = h - h / 8;
    for y in y0..y1 {
        let t = 1.0 - (y - y0) as f32 / (y1 - y0 - 1).max(1) as f32;
        let c = scale
            .color_at(t)
            .map(|c| (linear_to_srgb(c) * 255.0).round() as u8);
        for x in x0..x0 + bar_w {
            img.put_pixel(x, y, Rgba([c[0], c[1], c[2], 255]));
        }
    }
    let scale_px = (h / 200).clamp(1, 4);
    let white = Rgba([235, 235, 235, 255]);
    for (value, y) in [(scale.max, y0), (scale.min, y1 + 2)] {
        let text = format!("{value:.2e}");
        let text_w = text.len() as u32 * 4 * scale_px;
        let x = (x0 + bar_w).saturating_sub(text_w);
        let y = if y == y0 {
            y.saturating_sub(7 * scale_px)
        } else {
            y
        };
        draw_text(img, &text, x, y, scale_px, white);
    }
}

/// 3×5 glyphs, one row per u8 (3 low bits, MSB left).
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '.' => [0, 0, 0, 0, 2],
        'e' => [0, 7, 7, 4, 7],
        _ => return None,
    })
}

/// Writes `text` with its top-left corner at (x, y), each font pixel `scale` pixels wide.
pub fn draw_text(img: &mut RgbaImage, text: &str, x: u32, y: u32, scale: u32, color: Rgba<u8>) {
    for (k, c) in text.chars().enumerate() {
        let Some(rows) = glyph(c) else { continue };
        let gx = x + k as u32 * 4 * scale;
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..3u32 {
                if bits & (4 >> col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = gx + col * scale + dx;
                        let py = y + r as u32 * scale + dy;
                        if px < img.width() && py < img.height() {
                            img.put_pixel(px, py, color);
                        }
                    }
                }
            }
        }
    }
}
