//! Line plots of the validation and stability reports, drawn with `plotters` into an RGB
//! image: a title, axes titled with their units, linear or logarithmic, one colour per line,
//! hollow markers on the runs at the shipped scene's setting (square) and at the paper's
//! (triangle), a cross on a failed run, and a legend below the chart that names each line.
//!
//! plotters draws the grid, lines and markers; the text (title, tick labels, axis titles,
//! legend) is drawn after it by [`crate::text`] from the committed DejaVu Sans, so that a
//! machine without system fonts draws the same image.

use std::cell::RefCell;

use anyhow::{anyhow, Result};
use image::RgbImage;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::text::{self, Align};

/// One point of a line.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    /// At the shipped scene's setting, at the paper's.
    pub default: bool,
    pub paper: bool,
    /// A run that failed (unstable): marked with a cross.
    pub failed: bool,
}

/// One line: its legend text and points (drawn in order of x).
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<Point>,
    /// A second figure of the same runs: dashed, with smaller points, so that it shows
    /// where it lies on the first.
    pub secondary: bool,
    /// A densely sampled curve (a time series): its line without a mark at each point.
    pub dense: bool,
}

/// A chart.
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    /// Axis titles, with their units.
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
    /// What a cross means (e.g. "unstable"), if any point failed.
    pub failed_label: String,
}

/// Line colours: Tableau's ten, then six more, all distinct on white (past sixteen lines
/// they repeat).
pub const PALETTE: [RGBColor; 16] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 0, 0),
    RGBColor(0, 128, 128),
    RGBColor(128, 128, 0),
    RGBColor(255, 0, 255),
    RGBColor(0, 0, 0),
];

/// A tick label: plain decimals from 0.001 to 9999, else "1e-5".
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.0e}");
        s.replace("e-0", "e-").replace("e0", "e")
    }
}

/// Whether any point is marked as `f` says.
fn any(chart: &Chart, f: fn(&Point) -> bool) -> bool {
    chart.series.iter().flat_map(|s| &s.points).any(f)
}

/// The marker keys of the legend's last row: (shown, marker kind, text).
fn keys(chart: &Chart) -> [(bool, usize, &str); 3] {
    [
        (any(chart, |p| p.default), 0, "the shipped scene's setting"),
        (any(chart, |p| p.paper), 1, "the paper's setting"),
        (any(chart, |p| p.failed), 2, chart.failed_label.as_str()),
    ]
}

/// Rows of the legend: one per line, then the marker keys.
fn legend_rows(chart: &Chart) -> usize {
    chart.series.len() + usize::from(keys(chart).iter().any(|k| k.0))
}

const ROW: i32 = 20;
/// Text sizes (px): title, axis titles, tick labels and legend.
const TITLE: f32 = 18.0;
const AXIS: f32 = 15.0;
const LABEL: f32 = 13.0;
/// Plot area margins (px): left (y labels and title), bottom (x labels and title), top, right.
const LEFT: u32 = 84;
const BOTTOM: u32 = 56;
const TOP: u32 = 40;
const RIGHT: u32 = 20;

/// Where plotters put the plot and its ticks, for the text drawn after it.
#[derive(Debug, Default)]
struct Frame {
    /// Plot area in pixels: left, top, right, bottom.
    area: (i32, i32, i32, i32),
    /// Tick values and their pixel position along the axis.
    x_ticks: Vec<(f64, i32)>,
    y_ticks: Vec<(f64, i32)>,
}

/// Draws `chart` into an image `width` px wide, the chart `chart_height` px high and the
/// legend below it.
pub fn draw(chart: &Chart, width: u32, chart_height: u32) -> Result<RgbImage> {
    text::register_with_plotters();
    let rows = legend_rows(chart) as u32;
    let height = chart_height + 16 + rows * ROW as u32;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    let frame = {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let (top, bottom) = root.split_vertically(chart_height);
        let frame = plot_area(chart, &top)?;
        legend_marks(chart, &bottom)?;
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
        frame
    };
    let mut img = RgbImage::from_raw(width, height, buf).ok_or_else(|| anyhow!("plot: buffer size"))?;
    labels(&mut img, chart, &frame);
    legend_text(&mut img, chart, chart_height as i32);
    Ok(img)
}

/// The range of `v`: whole decades about it (log), or padded by a tenth of its span.
fn range(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = v.filter(|x| x.is_finite() && (!log || *x > 0.0)).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        // Whole decades, so that both ends carry a labelled power of ten, and a point near
        // a decade is not drawn on the frame.
        let (l, h) = (lo.log10() - 0.02, hi.log10() + 0.02);
        (0.999 * 10f64.powf(l.floor()), 1.001 * 10f64.powf(h.ceil().max(l.floor() + 1.0)))
    } else {
        let pad = ((hi - lo) * 0.08).max(1e-12 + lo.abs() * 0.1);
        (lo - pad, hi + pad)
    }
}

fn plot_area(chart: &Chart, area: &DrawingArea<BitMapBackend, Shift>) -> Result<Frame> {
    let pts = || chart.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = range(pts().map(|p| p.x), chart.log_x);
    let (y0, y1) = range(pts().map(|p| p.y), chart.log_y);
    let mut b = ChartBuilder::on(area);
    b.margin_top(TOP).margin_right(RIGHT).x_label_area_size(BOTTOM).y_label_area_size(LEFT);
    match (chart.log_x, chart.log_y) {
        (true, true) => lines(chart, b.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())),
        (true, false) => lines(chart, b.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
        (false, true) => lines(chart, b.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
        (false, false) => lines(chart, b.build_cartesian_2d(x0..x1, y0..y1)),
    }
}

/// A hollow square (the shipped setting) or triangle (the paper's) around a point, in
/// pixels about it.
fn marker(kind: usize) -> Vec<(i32, i32)> {
    match kind {
        0 => vec![(-7, -7), (7, -7), (7, 7), (-7, 7), (-7, -7)],
        _ => vec![(0, -10), (9, 6), (-9, 6), (0, -10)],
    }
}

const FAILED: RGBColor = RGBColor(200, 0, 0);

type Built<'a, X, Y> = Result<ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>, DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>>;

/// The grid (its tick values collected for the labels drawn later), then each line, its
/// points and their markers.
fn lines<X, Y>(chart: &Chart, built: Built<'_, X, Y>) -> Result<Frame>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: &dyn std::fmt::Display| anyhow!("plot: {e}");
    let mut c = built.map_err(|e| err(&e))?;
    let (xs, ys) = (RefCell::new(Vec::new()), RefCell::new(Vec::new()));
    let fx = |v: &f64| {
        xs.borrow_mut().push(*v);
        String::new()
    };
    let fy = |v: &f64| {
        ys.borrow_mut().push(*v);
        String::new()
    };
    c.configure_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_labels(7)
        .y_labels(7)
        .max_light_lines(0)
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(|e| err(&e))?;
    minor_lines(&mut c, chart)?;
    for (k, s) in chart.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let mut p = s.points.clone();
        p.sort_by(|a, b| a.x.total_cmp(&b.x));
        let xy: Vec<(f64, f64)> = p.iter().map(|p| (p.x, p.y)).collect();
        let style = colour.stroke_width(2);
        if s.secondary {
            c.draw_series(DashedLineSeries::new(xy.clone(), 8, 5, style)).map_err(|e| err(&e))?;
        } else {
            c.draw_series(LineSeries::new(xy.clone(), style)).map_err(|e| err(&e))?;
        }
        let radius = if s.secondary { 2 } else { 5 };
        if !s.dense {
            c.draw_series(xy.iter().map(|&q| Circle::new(q, radius, colour.filled()))).map_err(|e| err(&e))?;
        }
        for q in &p {
            let at = (q.x, q.y);
            for (on, kind) in [(q.default, 0), (q.paper, 1)] {
                if on {
                    c.draw_series(std::iter::once(EmptyElement::at(at) + PathElement::new(marker(kind), BLACK.stroke_width(2)))).map_err(|e| err(&e))?;
                }
            }
            if q.failed {
                c.draw_series(std::iter::once(Cross::new(at, 7, FAILED.stroke_width(3)))).map_err(|e| err(&e))?;
            }
        }
    }
    let (px, py) = c.plotting_area().get_pixel_range();
    let (ya, xa) = (c.as_coord_spec().y_spec().range().start, c.as_coord_spec().x_spec().range().start);
    let dedup = |v: Vec<f64>| {
        let mut v = v;
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    Ok(Frame {
        area: (px.start, py.start, px.end, py.end),
        x_ticks: dedup(xs.into_inner()).into_iter().map(|x| (x, c.backend_coord(&(x, ya)).0)).collect(),
        y_ticks: dedup(ys.into_inner()).into_iter().map(|y| (y, c.backend_coord(&(xa, y)).1)).collect(),
    })
}

/// The values 2..9 times each power of ten within `lo..hi`.
fn minor(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (a..b).flat_map(|d| (2..10).map(move |m| m as f64 * 10f64.powi(d))).filter(|v| (lo..hi).contains(v)).collect()
}

/// Light grid lines at 2..9 times each power of ten along a logarithmic axis.
fn minor_lines<X, Y>(c: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<X, Y>>, chart: &Chart) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (xr, yr) = (c.as_coord_spec().x_spec().range(), c.as_coord_spec().y_spec().range());
    let light = RGBColor(238, 238, 238);
    let mut segs = Vec::new();
    if chart.log_x {
        segs.extend(minor(xr.start, xr.end).into_iter().map(|x| vec![(x, yr.start), (x, yr.end)]));
    }
    if chart.log_y {
        segs.extend(minor(yr.start, yr.end).into_iter().map(|y| vec![(xr.start, y), (xr.end, y)]));
    }
    c.draw_series(segs.into_iter().map(|s| PathElement::new(s, light))).map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}

/// The title, the tick labels and the axis titles.
fn labels(img: &mut RgbImage, chart: &Chart, f: &Frame) {
    let (l, t, r, b) = f.area;
    let black = [0, 0, 0];
    text::draw(img, &chart.title, TITLE, ((l + r) / 2, t / 2), Align::Centre, black, false);
    for &(v, x) in &f.x_ticks {
        text::draw(img, &tick(v), LABEL, (x, b + 14), Align::Centre, black, false);
    }
    for &(v, y) in &f.y_ticks {
        text::draw(img, &tick(v), LABEL, (l - 8, y), Align::Right, black, false);
    }
    text::draw(img, &chart.x_label, AXIS, ((l + r) / 2, b + 40), Align::Centre, black, false);
    let widest = f.y_ticks.iter().map(|(v, _)| text::width(&tick(*v), LABEL)).fold(0.0, f32::max) as i32;
    text::draw(img, &chart.y_label, AXIS, (l - 24 - widest, (t + b) / 2), Align::Centre, black, true);
}

/// The line samples and marker keys of the legend (its text is drawn after).
fn legend_marks(chart: &Chart, area: &DrawingArea<BitMapBackend, Shift>) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("plot: {e}");
    for (k, s) in chart.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let y = row_y(k);
        let line: Vec<(i32, i32)> = vec![(24, y), (64, y)];
        if s.secondary {
            area.draw(&DashedPathElement::new(line, 8, 5, colour.stroke_width(2))).map_err(|e| err(&e))?;
        } else {
            area.draw(&PathElement::new(line, colour.stroke_width(2))).map_err(|e| err(&e))?;
        }
        if !s.dense {
            area.draw(&Circle::new((44, y), if s.secondary { 2 } else { 5 }, colour.filled())).map_err(|e| err(&e))?;
        }
    }
    let y = row_y(chart.series.len());
    for (x, (_, kind, _)) in key_positions(chart) {
        if kind == 2 {
            area.draw(&Cross::new((x, y), 7, FAILED.stroke_width(3))).map_err(|e| err(&e))?;
        } else {
            area.draw(&(EmptyElement::at((x, y)) + PathElement::new(marker(kind), BLACK.stroke_width(2)))).map_err(|e| err(&e))?;
        }
    }
    Ok(())
}

/// The y (px, from the legend's top) of legend row `k`.
fn row_y(k: usize) -> i32 {
    8 + k as i32 * ROW + ROW / 2
}

/// The x (px) of each marker key shown in the legend's last row.
fn key_positions(chart: &Chart) -> Vec<(i32, (bool, usize, &str))> {
    let mut x = 44;
    let mut out = Vec::new();
    for k in keys(chart).into_iter().filter(|k| k.0) {
        out.push((x, k));
        x += 56 + text::width(k.2, LABEL) as i32;
    }
    out
}

/// The legend's text, beside its marks.
fn legend_text(img: &mut RgbImage, chart: &Chart, top: i32) {
    for (k, s) in chart.series.iter().enumerate() {
        text::draw(img, &s.label, LABEL + 1.0, (76, top + row_y(k)), Align::Left, [0, 0, 0], false);
    }
    for (x, (_, _, what)) in key_positions(chart) {
        text::draw(img, what, LABEL + 1.0, (x + 16, top + row_y(chart.series.len())), Align::Left, [0, 0, 0], false);
    }
}

/// The 256 most frequent colours of `img` and each pixel's index into them: a colour outside
/// them (an anti-aliased edge over a line) takes the nearest.
fn quantise(img: &RgbImage) -> (Vec<u8>, Vec<u8>) {
    let mut count: std::collections::HashMap<[u8; 3], usize> = std::collections::HashMap::new();
    for p in img.pixels() {
        *count.entry(p.0).or_default() += 1;
    }
    let mut by_count: Vec<([u8; 3], usize)> = count.into_iter().collect();
    by_count.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let palette: Vec<[u8; 3]> = by_count.iter().take(256).map(|c| c.0).collect();
    let mut index: std::collections::HashMap<[u8; 3], u8> = palette.iter().enumerate().map(|(k, c)| (*c, k as u8)).collect();
    let nearest = |c: [u8; 3]| {
        let d = |q: &[u8; 3]| (0..3).map(|i| (c[i] as i32 - q[i] as i32).pow(2)).sum::<i32>();
        (0..palette.len()).min_by_key(|&k| d(&palette[k])).unwrap_or(0) as u8
    };
    let indices = img.pixels().map(|p| *index.entry(p.0).or_insert_with(|| nearest(p.0))).collect();
    (palette.concat(), indices)
}

/// The PNG file of `img`, with `title` as its tEXt `Title`: indexed colour (the 256 most
/// frequent colours; a chart is white, greys and its lines' colours, with a few blends at
/// edges), best compression, so that the committed plots stay small.
pub fn png_bytes(img: &RgbImage, title: &str) -> Result<Vec<u8>> {
    let (palette, indices) = quantise(img);
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, img.width(), img.height());
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_color(png::ColorType::Indexed);
        enc.set_palette(palette);
        enc.add_text_chunk("Title".into(), title.into()).map_err(|e| anyhow!("png: {e}"))?;
        let mut w = enc.write_header().map_err(|e| anyhow!("png: {e}"))?;
        w.write_image_data(&indices).map_err(|e| anyhow!("png: {e}"))?;
        w.finish().map_err(|e| anyhow!("png: {e}"))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(log: bool) -> Chart {
        let p = |x: f64, y: f64| Point { x, y, default: x == 1.0, paper: x == 10.0, failed: x == 100.0 };
        Chart {
            title: "t".into(),
            x_label: "x (s)".into(),
            y_label: "y".into(),
            log_x: log,
            log_y: log,
            series: vec![Series { label: "a".into(), points: vec![p(1.0, 1.0), p(10.0, 0.1), p(100.0, 0.01)], secondary: false, dense: false }],
            failed_label: "unstable".into(),
        }
    }

    #[test]
    fn draws_lines_markers_and_text() {
        for log in [true, false] {
            let img = draw(&chart(log), 400, 300).unwrap();
            assert_eq!(img.dimensions(), (400, 300 + 16 + 2 * ROW as u32));
            let has = |c: [u8; 3]| img.pixels().any(|p| p.0 == c);
            let RGBColor(r, g, b) = PALETTE[0];
            assert!(has([r, g, b]), "the line's colour");
            assert!(has([200, 0, 0]), "the failed run's cross");
            assert!(img.pixels().filter(|p| p.0 == [0, 0, 0]).count() > 200, "text and markers in black");
        }
    }

    #[test]
    fn a_chart_is_written_as_an_indexed_png_that_reads_back() {
        let img = draw(&chart(true), 400, 300).unwrap();
        let bytes = png_bytes(&img, "t").unwrap();
        let mut r = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        assert_eq!(r.info().color_type, png::ColorType::Indexed);
        let mut buf = vec![0; r.output_buffer_size()];
        r.next_frame(&mut buf).unwrap();
        let palette = r.info().palette.as_ref().unwrap().to_vec();
        let back: Vec<u8> = buf[..(400 * img.height()) as usize].iter().flat_map(|&i| palette[3 * i as usize..3 * i as usize + 3].to_vec()).collect();
        let same = back.chunks(3).zip(img.as_raw().chunks(3)).filter(|(a, b)| a == b).count();
        assert!(same as f64 > 0.99 * (400 * img.height()) as f64, "{same} pixels kept");
    }

    #[test]
    fn ticks_read_as_numbers() {
        assert_eq!(tick(0.01), "0.01");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(1e-5), "1e-5");
        assert_eq!(tick(3e5), "3e5");
    }
}
