//! Log-log scatter plots with lines, drawn into an image with the label font: enough for
//! "error against run time" figures without a plotting stack.

use image::{Rgb, RgbImage};

use crate::label;

/// One line of the plot: its points `(x, y)` (both > 0) and colour.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub color: [u8; 3],
}

/// Colours for successive series.
pub const PALETTE: [[u8; 3]; 6] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [148, 103, 189], [255, 127, 14], [23, 190, 207]];

fn line(img: &mut RgbImage, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
    let n = (x1 - x0).abs().max((y1 - y0).abs()).max(1);
    for k in 0..=n {
        let (x, y) = (x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n);
        if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, Rgb(c));
        }
    }
}

/// Draws `series` on log-log axes, decades labelled as powers of ten, a legend of the
/// series' numbers (1, 2, ...) in their colours; `x_name`/`y_name` are not drawn (the
/// report names them).
pub fn loglog(series: &[Series], width: u32, height: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().copied()).filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
    if pts.is_empty() {
        return img;
    }
    let (lx0, lx1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0.log10()), b.max(p.0.log10())));
    let (ly0, ly1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1.log10()), b.max(p.1.log10())));
    let (lx0, lx1) = (lx0.floor(), lx1.ceil().max(lx0.floor() + 1.0));
    let (ly0, ly1) = (ly0.floor(), ly1.ceil().max(ly0.floor() + 1.0));
    let (left, right, top, bottom) = (60i64, width as i64 - 20, 20i64, height as i64 - 40);
    let to_px = |x: f64, y: f64| {
        let u = (x.log10() - lx0) / (lx1 - lx0);
        let v = (y.log10() - ly0) / (ly1 - ly0);
        (left + ((right - left) as f64 * u) as i64, bottom - ((bottom - top) as f64 * v) as i64)
    };
    let grey = [200, 200, 200];
    for d in lx0 as i64..=lx1 as i64 {
        let (x, _) = to_px(10f64.powi(d as i32), 10f64.powi(ly0 as i32));
        line(&mut img, (x, top), (x, bottom), grey);
        label::draw(&mut img, (x - 12).max(0) as u32, (bottom + 8) as u32, 1, [0, 0, 0], &format!("1e{d}"));
    }
    for d in ly0 as i64..=ly1 as i64 {
        let (_, y) = to_px(10f64.powi(lx0 as i32), 10f64.powi(d as i32));
        line(&mut img, (left, y), (right, y), grey);
        label::draw(&mut img, 8, (y - 3).max(0) as u32, 1, [0, 0, 0], &format!("1e{d}"));
    }
    line(&mut img, (left, bottom), (right, bottom), [0, 0, 0]);
    line(&mut img, (left, top), (left, bottom), [0, 0, 0]);
    for (n, s) in series.iter().enumerate() {
        let mut p: Vec<(i64, i64)> = s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| to_px(p.0, p.1)).collect();
        p.sort();
        for w in p.windows(2) {
            line(&mut img, w[0], w[1], s.color);
        }
        for &(x, y) in &p {
            for d in -3..=3 {
                line(&mut img, (x - 3, y + d), (x + 3, y + d), s.color);
            }
        }
        label::draw(&mut img, (right - 30) as u32, (top + 4 + 12 * n as i64) as u32, 1, s.color, &format!("{}", n + 1));
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_land_where_the_axes_put_them() {
        let s = Series { name: "a".into(), points: vec![(1.0, 1.0), (10.0, 0.1)], color: [255, 0, 0] };
        let img = loglog(&[s], 200, 140);
        // (1, 1) at the left of the x decade [0, 1] and the top of the y decade [-1, 0].
        assert_eq!(img.get_pixel(60, 20).0, [255, 0, 0]);
        assert_eq!(img.get_pixel(180, 100).0, [255, 0, 0]);
    }
}
