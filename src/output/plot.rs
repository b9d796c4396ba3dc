//! Line and scatter charts written as PNG, with no system dependencies: a
//! small raster canvas, the public-domain 8×8 bitmap font of `font8x8`, and
//! the `png` encoder. Enough for the paper's figures: axes with ticks and
//! numbers, several series (lines or markers), dashed reference lines, a
//! legend and a title.

use font8x8::UnicodeFonts;
use std::path::Path;

pub type Rgb = [u8; 3];

pub const BLACK: Rgb = [0, 0, 0];
pub const GREY: Rgb = [160, 160, 160];
/// Distinguishable series colours.
pub const PALETTE: [Rgb; 8] = [
    [0, 90, 181],
    [220, 50, 32],
    [0, 150, 60],
    [240, 150, 0],
    [130, 60, 170],
    [0, 170, 190],
    [120, 80, 40],
    [230, 80, 160],
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Line,
    Dashed,
    Markers,
}

#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub colour: Rgb,
    pub style: Style,
}

/// A chart: title, axis labels, series.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Canvas {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }
    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }
    fn dot(&mut self, x: i64, y: i64, r: i64, c: Rgb) {
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }
    /// A line of width ~2 px; `dash` > 0 draws dashes of that length.
    fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb, dash: f64) {
        let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
        let n = (len.ceil() as usize).max(1);
        for s in 0..=n {
            let f = s as f64 / n as f64;
            if dash > 0.0 && ((f * len / dash) as usize).is_multiple_of(2) {
                continue;
            }
            let (x, y) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
            self.set(x.round() as i64, y.round() as i64, c);
            self.set(x.round() as i64 + 1, y.round() as i64, c);
            self.set(x.round() as i64, y.round() as i64 + 1, c);
        }
    }
    /// Text with its top-left corner at (x, y), glyphs scaled by `s`;
    /// `vertical` turns it 90° anticlockwise (reading upwards).
    fn text(&mut self, x: i64, y: i64, t: &str, s: i64, c: Rgb, vertical: bool) {
        for (k, ch) in t.chars().enumerate() {
            let g = font8x8::BASIC_FONTS
                .get(ch)
                .or_else(|| font8x8::BASIC_FONTS.get('?'))
                .unwrap_or([0; 8]);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        for a in 0..s {
                            for b in 0..s {
                                let (gx, gy) = (k as i64 * 8 * s + col * s + a, row as i64 * s + b);
                                if vertical {
                                    self.set(x + gy, y - gx, c);
                                } else {
                                    self.set(x + gx, y + gy, c);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    fn save(&self, path: &Path) -> std::io::Result<()> {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, self.w as u32, self.h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut wr = enc.write_header().map_err(std::io::Error::other)?;
            wr.write_image_data(&self.px)
                .map_err(std::io::Error::other)?;
        }
        crate::output::atomic::write_atomic(path, &bytes)
    }
}

/// About 5 "nice" tick values covering lo..hi.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * span {
        out.push(if t.abs() < 1e-12 * span { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s.is_empty() || s == "-" {
            "0".into()
        } else {
            s.to_string()
        }
    }
}

impl Chart {
    /// Renders the chart (900 × 600 px) to a PNG file.
    pub fn save_png(&self, path: &Path) -> std::io::Result<()> {
        let (w, h) = (900usize, 600usize);
        let (left, right, top, bottom) = (90.0, 30.0, 50.0, 70.0);
        let mut c = Canvas::new(w, h);
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in pts {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = |a: f64, b: f64| {
            let d = if b > a {
                0.05 * (b - a)
            } else {
                0.5 * a.abs().max(1.0)
            };
            (a - d, b + d)
        };
        let (x0, x1) = pad(x0, x1);
        let (y0, y1) = pad(y0, y1);
        let (pw, ph) = (w as f64 - left - right, h as f64 - top - bottom);
        let sx = |x: f64| left + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| top + ph - (y - y0) / (y1 - y0) * ph;
        // frame, grid, ticks
        for t in ticks(x0, x1) {
            let x = sx(t);
            c.line(x, top, x, top + ph, [230, 230, 230], 0.0);
            let s = fmt_tick(t);
            c.text(
                x as i64 - 4 * s.len() as i64,
                (top + ph + 8.0) as i64,
                &s,
                1,
                BLACK,
                false,
            );
        }
        for t in ticks(y0, y1) {
            let y = sy(t);
            c.line(left, y, left + pw, y, [230, 230, 230], 0.0);
            let s = fmt_tick(t);
            c.text(
                (left - 8.0) as i64 - 8 * s.len() as i64,
                y as i64 - 4,
                &s,
                1,
                BLACK,
                false,
            );
        }
        c.line(left, top, left + pw, top, BLACK, 0.0);
        c.line(left, top + ph, left + pw, top + ph, BLACK, 0.0);
        c.line(left, top, left, top + ph, BLACK, 0.0);
        c.line(left + pw, top, left + pw, top + ph, BLACK, 0.0);
        // series
        for s in &self.series {
            let p: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|p| (sx(p.0), sy(p.1)))
                .collect();
            match s.style {
                Style::Markers => {
                    for q in &p {
                        c.dot(q.0.round() as i64, q.1.round() as i64, 4, s.colour);
                    }
                }
                Style::Line | Style::Dashed => {
                    let dash = if s.style == Style::Dashed { 8.0 } else { 0.0 };
                    for q in p.windows(2) {
                        c.line(q[0].0, q[0].1, q[1].0, q[1].1, s.colour, dash);
                    }
                }
            }
        }
        // legend
        for (k, s) in self.series.iter().enumerate() {
            let (lx, ly) = (left + 14.0, top + 12.0 + 18.0 * k as f64);
            match s.style {
                Style::Markers => c.dot(lx as i64 + 10, ly as i64 + 4, 4, s.colour),
                Style::Line => c.line(lx, ly + 4.0, lx + 22.0, ly + 4.0, s.colour, 0.0),
                Style::Dashed => c.line(lx, ly + 4.0, lx + 22.0, ly + 4.0, s.colour, 5.0),
            }
            c.text(lx as i64 + 30, ly as i64, &s.label, 1, BLACK, false);
        }
        // labels
        let tw = |t: &str, s: i64| t.chars().count() as i64 * 8 * s;
        c.text(
            w as i64 / 2 - tw(&self.title, 2) / 2,
            14,
            &self.title,
            2,
            BLACK,
            false,
        );
        c.text(
            (left + pw / 2.0) as i64 - tw(&self.x_label, 1) / 2,
            h as i64 - 30,
            &self.x_label,
            1,
            BLACK,
            false,
        );
        c.text(
            16,
            (top + ph / 2.0) as i64 + tw(&self.y_label, 1) / 2,
            &self.y_label,
            1,
            BLACK,
            true,
        );
        c.save(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6, "{t:?}");
        for (k, v) in t.iter().enumerate() {
            assert!((v - 0.2 * k as f64).abs() < 1e-12, "{t:?}");
        }
        let t = ticks(-3.7, 12.2);
        assert!(t.first().unwrap() >= &-3.7 && t.last().unwrap() <= &12.2);
        assert!(t.len() >= 3 && t.len() <= 8, "{t:?}");
    }

    #[test]
    fn chart_writes_a_png_with_the_series_colour() {
        let dir = std::env::temp_dir().join(format!("dropsph_plot_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.png");
        Chart {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "line".into(),
                points: (0..50)
                    .map(|i| (i as f64, (i as f64 * 0.2).sin()))
                    .collect(),
                colour: PALETTE[1],
                style: Style::Line,
            }],
        }
        .save_png(&path)
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (900, 600));
        let red = buf.chunks(3).filter(|p| *p == PALETTE[1]).count();
        assert!(red > 200, "{red} pixels of the series colour");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
