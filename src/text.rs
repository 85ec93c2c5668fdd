//! Anti-aliased text in an RGB image, from DejaVu Sans (committed under `assets/fonts/` with
//! its licence, so that a machine without system fonts draws the same image). Each glyph is
//! placed at the pen position plus its own left bearing, with the font's kerning.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use image::RgbImage;

const FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the committed DejaVu Sans is a valid font"))
}

/// Hands the font to plotters under the family name `sans-serif` (it lays out and draws the
/// labels it is asked for with it; ours are left empty and drawn by [`draw`]).
pub fn register_with_plotters() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the committed DejaVu Sans is a valid font");
        }
    });
}

/// Where the anchor point lies on the text's box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Left end, vertical middle.
    Left,
    /// Centre of the box.
    Centre,
    /// Right end, vertical middle.
    Right,
}

/// Width (px) of `text` at `size` px.
pub fn width(text: &str, size: f32) -> f32 {
    let f = font().as_scaled(PxScale::from(size));
    let mut x = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, id);
        }
        x += f.h_advance(id);
        prev = Some(id);
    }
    x
}

/// The coverage (0..1) of `text` at `size` px in a box `width x height` px, by pixel.
fn raster(text: &str, size: f32) -> (u32, u32, Vec<f32>) {
    let f = font().as_scaled(PxScale::from(size));
    let (w, h) = (width(text, size).ceil() as u32 + 2, (f.ascent() - f.descent()).ceil() as u32 + 2);
    let mut cov = vec![0.0f32; (w * h) as usize];
    let mut x = 1.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(size), point(x, 1.0 + f.ascent()));
        if let Some(o) = f.outline_glyph(glyph) {
            let b = o.px_bounds();
            o.draw(|gx, gy, c| {
                let (px, py) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
                if px >= 0 && py >= 0 && (px as u32) < w && (py as u32) < h {
                    let k = (py as u32 * w + px as u32) as usize;
                    cov[k] = (cov[k] + c).min(1.0);
                }
            });
        }
        x += f.h_advance(id);
        prev = Some(id);
    }
    (w, h, cov)
}

/// Draws `text` at `size` px in `colour` with its box anchored at (`x`, `y`) as `align`
/// says; `vertical` turns it a quarter anticlockwise (reading upwards, for a y axis title).
pub fn draw(img: &mut RgbImage, text: &str, size: f32, (x, y): (i32, i32), align: Align, colour: [u8; 3], vertical: bool) {
    let (w, h, cov) = raster(text, size);
    // The box as drawn: w x h, or h x w when turned.
    let (bw, bh) = if vertical { (h, w) } else { (w, h) };
    let x0 = match (align, vertical) {
        (Align::Left, false) => x,
        (Align::Right, false) => x - bw as i32,
        _ => x - bw as i32 / 2,
    };
    let y0 = match (align, vertical) {
        (Align::Left, true) => y - bh as i32,
        (Align::Right, true) => y,
        _ => y - bh as i32 / 2,
    };
    for v in 0..bh {
        for u in 0..bw {
            // Turned: the text's column runs up the image.
            let (tu, tv) = if vertical { (bh - 1 - v, u) } else { (u, v) };
            let a = cov[(tv * w + tu) as usize];
            let (px, py) = (x0 + u as i32, y0 + v as i32);
            if a <= 0.0 || px < 0 || py < 0 || px as u32 >= img.width() || py as u32 >= img.height() {
                continue;
            }
            let p = img.get_pixel_mut(px as u32, py as u32);
            for (ch, c) in p.0.iter_mut().zip(colour) {
                *ch = (*ch as f32 * (1.0 - a) + c as f32 * a).round() as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_where_anchored_and_wider_for_more_letters() {
        assert!(width("relative error", 14.0) > width("error", 14.0));
        let mut img = RgbImage::from_pixel(200, 60, image::Rgb([255, 255, 255]));
        draw(&mut img, "lI", 20.0, (100, 30), Align::Centre, [0, 0, 0], false);
        let dark: Vec<(u32, u32)> = img.enumerate_pixels().filter(|(_, _, p)| p.0[0] < 128).map(|(x, y, _)| (x, y)).collect();
        assert!(!dark.is_empty());
        let (lo, hi) = (dark.iter().map(|d| d.0).min().unwrap(), dark.iter().map(|d| d.0).max().unwrap());
        assert!(lo > 85 && hi < 115, "centred on x = 100: {lo}..{hi}");
        let mut turned = RgbImage::from_pixel(60, 200, image::Rgb([255, 255, 255]));
        draw(&mut turned, "long text", 16.0, (30, 100), Align::Centre, [0, 0, 0], true);
        let ys: Vec<u32> = turned.enumerate_pixels().filter(|(_, _, p)| p.0[0] < 128).map(|(_, y, _)| y).collect();
        assert!(ys.iter().max().unwrap() - ys.iter().min().unwrap() > 40, "runs up the image");
    }
}
