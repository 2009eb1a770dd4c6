//! Figures as SVG, in the style of the paper's: line charts stacked in
//! panels, and the path in 3-D (orthographic view) or in the plane with the
//! safety sphere. Plain text output, no dependencies.

use std::fmt::Write;

/// One curve of a chart.
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// SVG colour.
    pub color: &'static str,
    /// Drawn dashed.
    pub dashed: bool,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A solid series.
    pub fn new(label: &str, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.to_owned(),
            color,
            dashed: false,
            points,
        }
    }
    /// The same series, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One panel: axes, labels and curves.
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The series drawn.
    pub series: Vec<Series>,
    /// Horizontal reference lines (value, label).
    pub levels: Vec<(f64, String)>,
}

/// Colours for series in order.
pub const COLORS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#555555",
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(raw);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-12 && out.len() < 12 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

fn polyline(out: &mut String, pts: &[(f64, f64)], color: &str, dashed: bool, width: f64) {
    // Thin the curve to at most ~2000 points: figures of 12,000-sample runs stay small.
    let stride = (pts.len() / 2000).max(1);
    let mut d = String::new();
    for (i, (x, y)) in pts
        .iter()
        .enumerate()
        .filter(|(i, _)| i % stride == 0 || *i + 1 == pts.len())
    {
        let _ = write!(d, "{}{:.2},{:.2}", if i == 0 { "" } else { " " }, x, y);
    }
    let dash = if dashed {
        " stroke-dasharray=\"6,4\""
    } else {
        ""
    };
    let _ = writeln!(out, "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"{width}\"{dash} points=\"{d}\"/>");
}

/// The opening of a document: size, white background, title at `title_y`.
fn svg_open(w: f64, h: f64, title: &str, title_y: f64) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">");
    let _ = writeln!(out, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{title_y}\" text-anchor=\"middle\" font-size=\"15\">{}</text>",
        w / 2.0,
        escape(title)
    );
    out
}

/// Panels stacked vertically in one SVG document.
pub fn chart(title: &str, panels: &[Panel]) -> String {
    let (w, ph) = (760.0, 260.0);
    let (ml, mr, mt, mb) = (70.0, 150.0, 34.0, 46.0);
    let h = 30.0 + panels.len() as f64 * ph;
    let mut out = svg_open(w, h, title, 20.0);
    for (k, panel) in panels.iter().enumerate() {
        let top = 30.0 + k as f64 * ph;
        let (x0, x1, y0, y1) = (ml, w - mr, top + mt, top + ph - mb);
        let (xl, xh) = range(
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let (yl, yh) = range(
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .chain(panel.levels.iter().map(|l| l.0)),
        );
        let sx = |x: f64| x0 + (x - xl) / (xh - xl) * (x1 - x0);
        let sy = |y: f64| y1 - (y - yl) / (yh - yl) * (y1 - y0);
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
            (x0 + x1) / 2.0,
            top + 20.0,
            escape(&panel.title)
        );
        let _ = writeln!(out, "<rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>", x1 - x0, y1 - y0);
        for t in ticks(xl, xh) {
            let x = sx(t);
            let _ = writeln!(out, "<line x1=\"{x:.1}\" y1=\"{y0}\" x2=\"{x:.1}\" y2=\"{y1}\" stroke=\"#e5e5e5\"/><text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>", y1 + 15.0, fmt_tick(t));
        }
        for t in ticks(yl, yh) {
            let y = sy(t);
            let _ = writeln!(out, "<line x1=\"{x0}\" y1=\"{y:.1}\" x2=\"{x1}\" y2=\"{y:.1}\" stroke=\"#e5e5e5\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>", x0 - 5.0, y + 4.0, fmt_tick(t));
        }
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            (x0 + x1) / 2.0,
            y1 + 34.0,
            escape(&panel.x_label)
        );
        let _ = writeln!(
            out,
            "<text transform=\"translate({},{}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            x0 - 50.0,
            (y0 + y1) / 2.0,
            escape(&panel.y_label)
        );
        for (v, label) in &panel.levels {
            let y = sy(*v);
            let _ = writeln!(out, "<line x1=\"{x0}\" y1=\"{y:.1}\" x2=\"{x1}\" y2=\"{y:.1}\" stroke=\"#000\" stroke-dasharray=\"2,3\"/><text x=\"{}\" y=\"{:.1}\">{}</text>", x1 + 6.0, y + 4.0, escape(label));
        }
        for (i, s) in panel.series.iter().enumerate() {
            let pts: Vec<(f64, f64)> = s.points.iter().map(|&(x, y)| (sx(x), sy(y))).collect();
            polyline(&mut out, &pts, s.color, s.dashed, 1.6);
            let ly = y0 + 14.0 + 16.0 * i as f64;
            let dash = if s.dashed {
                " stroke-dasharray=\"6,4\""
            } else {
                ""
            };
            let _ = writeln!(out, "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{}\" stroke-width=\"2\"{dash}/><text x=\"{}\" y=\"{}\">{}</text>", x1 + 8.0, x1 + 30.0, s.color, x1 + 34.0, ly + 4.0, escape(&s.label));
        }
    }
    out.push_str("</svg>\n");
    out
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A path in 3-D (orthographic view from azimuth 35 deg, elevation 25 deg)
/// with the safety spheres, or in the plane when `planar`.
pub fn path(
    title: &str,
    paths: &[(String, &'static str, bool, Vec<[f64; 3]>)],
    spheres: &[([f64; 3], f64)],
    planar: bool,
) -> String {
    let (az, el) = (35f64.to_radians(), 25f64.to_radians());
    let project = |p: &[f64; 3]| -> (f64, f64) {
        if planar {
            return (p[0], p[1]);
        }
        let x = p[0] * az.cos() + p[1] * az.sin();
        let depth = -p[0] * az.sin() + p[1] * az.cos();
        (x, p[2] * el.cos() - depth * el.sin())
    };
    let (w, h, m): (f64, f64, f64) = (640.0, 560.0, 60.0);
    let all: Vec<(f64, f64)> = paths
        .iter()
        .flat_map(|p| p.3.iter().map(project))
        .chain(spheres.iter().flat_map(|(c, r)| {
            let (cx, cy) = project(c);
            [(cx - r, cy - r), (cx + r, cy + r)]
        }))
        .collect();
    let (xl, xh) = range(all.iter().map(|p| p.0));
    let (yl, yh) = range(all.iter().map(|p| p.1));
    let span = (xh - xl).max(yh - yl);
    let (cx, cy) = ((xl + xh) / 2.0, (yl + yh) / 2.0);
    let scale = (w - 2.0 * m).min(h - 2.0 * m) / span;
    let sx = |x: f64| w / 2.0 + (x - cx) * scale;
    let sy = |y: f64| h / 2.0 + 10.0 - (y - cy) * scale;
    let mut out = svg_open(w, h, title, 22.0);
    for (c, r) in spheres {
        let (px, py) = project(c);
        let _ = writeln!(out, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" fill=\"#d62728\" fill-opacity=\"0.15\" stroke=\"#d62728\"/>", sx(px), sy(py), r * scale);
        let _ = writeln!(
            out,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2.5\" fill=\"#d62728\"/>",
            sx(px),
            sy(py)
        );
    }
    // Axis directions.
    let origin = (60.0, h - 50.0);
    let labels: &[(&str, [f64; 3])] = if planar {
        &[("x", [1.0, 0.0, 0.0]), ("y", [0.0, 1.0, 0.0])]
    } else {
        &[
            ("x", [1.0, 0.0, 0.0]),
            ("y", [0.0, 1.0, 0.0]),
            ("z", [0.0, 0.0, 1.0]),
        ]
    };
    for (name, d) in labels {
        let (dx, dy) = project(d);
        let (ex, ey) = (origin.0 + 30.0 * dx, origin.1 - 30.0 * dy);
        let _ = writeln!(out, "<line x1=\"{}\" y1=\"{}\" x2=\"{ex:.1}\" y2=\"{ey:.1}\" stroke=\"#333\"/><text x=\"{:.1}\" y=\"{:.1}\">{name}</text>", origin.0, origin.1, ex + 3.0, ey);
    }
    for (i, (label, color, dashed, pts)) in paths.iter().enumerate() {
        let projected: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| {
                let (x, y) = project(p);
                (sx(x), sy(y))
            })
            .collect();
        polyline(&mut out, &projected, color, *dashed, 2.0);
        let ly = 44.0 + 16.0 * i as f64;
        let dash = if *dashed {
            " stroke-dasharray=\"6,4\""
        } else {
            ""
        };
        let _ = writeln!(out, "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{color}\" stroke-width=\"2\"{dash}/><text x=\"{}\" y=\"{}\">{}</text>", w - 170.0, w - 148.0, w - 144.0, ly + 4.0, escape(label));
    }
    let _ = writeln!(out, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\" fill=\"#666\">scale: {:.3} m per 100 px</text>", w - 10.0, h - 10.0, 100.0 / scale);
    out.push_str("</svg>\n");
    out
}
