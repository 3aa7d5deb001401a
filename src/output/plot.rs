//! PNG plots: a grid of time-series panels (one line per case, a second model of a case
//! dashed in its colour), sweep heat maps with a colour bar, and Monte-Carlo spreads. Every
//! axis is labelled with its quantity and unit (displacements in mm, angles in degrees), its
//! ticks share one number of decimals, and one legend above the panels names the lines.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::palette;
use crate::error::{Error, Result};
use crate::record::Record;

static FONT: Once = Once::new();

/// The plots' font: DejaVu Sans with an empty contour at each glyph's origin, so plotters'
/// text path (which drops the left side bearing) places glyphs where the font does
/// (`scripts/font/plot_font.py`).
fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/PlotSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// Signals worth a panel, in order of preference; the first six present are drawn.
const PREFERRED: [&str; 22] = [
    "road_z_m",
    "body_z_m",
    "body_az_mps2",
    "susp_defl_m",
    "tire_force_n",
    "actuator_force_n",
    "pitch_rad",
    "body_vz_mps",
    "pitch_rate_radps",
    "front_force_n",
    "rear_force_n",
    "roll_rad",
    "pitch_acc_radps2",
    "roll_acc_radps2",
    "fl_susp_defl_m",
    "rr_susp_defl_m",
    "fl_tire_force_n",
    "wheel_z_m",
    "camber_deg",
    "toe_deg",
    "spring_force_n",
    "loop_error_m",
];

pub use super::units::{axis_of, Axis};

/// Register the plots' font (for a plot drawn outside this module).
pub fn register_font_public() {
    register_font();
}

/// Tick labels for an axis spanning `lo..hi` with at most `n` ticks: every label with the
/// decimals the tick step needs, and a tick computed as 1e-18 shown as 0.
fn ticks(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let step = ((hi - lo).abs() / n.max(1) as f64).max(1e-300);
    let decimals = (-step.log10()).ceil().clamp(0.0, 9.0) as usize;
    let zero = 1e-9 * (hi - lo).abs();
    move |v: &f64| {
        let v = if v.abs() < zero { 0.0 } else { *v };
        format!("{v:.decimals$}")
    }
}

/// A value axis from the data's `lo..hi` (shown units) with `frac` of the span each side. A
/// constant (a passive corner's zero actuator force) gets ±1 shown unit, or ±5 % of its
/// value where that is larger, so its ticks read as numbers rather than nine zeros.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let size = hi.abs().max(lo.abs());
    if hi - lo <= 1e-9 * size.max(1.0) {
        let pad = (0.05 * size).max(1.0);
        return (lo - pad, hi + pad);
    }
    let pad = (hi - lo) * frac;
    (lo - pad, hi + pad)
}

/// A number as short as it reads exactly (axis values of a sweep: "30", "1500", "0.25").
fn plain(v: f64) -> String {
    let s = format!("{v}");
    if s.len() > 10 {
        super::fmt_num(v, 4)
    } else {
        s
    }
}

/// Choose the panels: `wanted` if given, else preferred signals present in the records.
pub fn choose_signals(records: &[&Record], wanted: &[String]) -> Vec<String> {
    let present = |s: &str| records.iter().any(|r| r.names.iter().any(|n| n == s));
    if !wanted.is_empty() {
        return wanted.iter().filter(|s| present(s)).cloned().collect();
    }
    let mut out: Vec<String> = PREFERRED
        .iter()
        .filter(|s| present(s))
        .map(|s| s.to_string())
        .collect();
    out.truncate(6);
    out
}

/// Draw `signals` against time, every record a line, to a PNG at `path` (atomically).
pub fn time_series(
    path: &Path,
    title: &str,
    records: &[&Record],
    signals: &[String],
) -> Result<()> {
    series(path, title, "time_s", records, signals)
}

/// Draw `signals` against the records' abscissa (a quantity named with its unit suffix,
/// `x_name`), to a PNG at `path`.
pub fn series(
    path: &Path,
    title: &str,
    x_name: &str,
    records: &[&Record],
    signals: &[String],
) -> Result<()> {
    register_font();
    if signals.is_empty() {
        return Err(Error::output(path, "no signal to plot"));
    }
    let tmp = super::stage(path, ".png")?;
    let cols = if signals.len() > 3 { 2 } else { 1 };
    let rows = signals.len().div_ceil(cols);
    let lines = Lines::of(records);
    let legend = if lines.entries.len() > 1 { 30 } else { 0 };
    let size = (800 * cols as u32, 44 + legend + 270 * rows as u32);
    draw(
        tmp.path(),
        title,
        &axis_of(x_name),
        records,
        signals,
        &lines,
        (cols, rows, legend),
        size,
    )
    .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

/// What each record is drawn as: its case's colour, dashed when it is a second model of the
/// case (the 2-DOF beside the multibody), and the legend's entries in order.
struct Lines {
    /// Per record: (colour, dashed).
    style: Vec<(RGBColor, bool)>,
    /// (label, colour, dashed).
    entries: Vec<(String, RGBColor, bool)>,
}

impl Lines {
    fn of(records: &[&Record]) -> Lines {
        let multi_model = records.iter().any(|r| r.model != records[0].model);
        let mut cases: Vec<(&str, &str)> = Vec::new();
        let mut style = Vec::new();
        let mut entries: Vec<(String, RGBColor, bool)> = Vec::new();
        for r in records {
            let k = match cases.iter().position(|(c, _)| *c == r.case) {
                Some(k) => k,
                None => {
                    cases.push((&r.case, &r.model));
                    cases.len() - 1
                }
            };
            let [cr, cg, cb] = palette::case(k);
            let colour = RGBColor(cr, cg, cb);
            let dashed = r.model != cases[k].1;
            style.push((colour, dashed));
            let label = if multi_model {
                format!("{} ({})", r.case, r.model)
            } else {
                r.case.clone()
            };
            if !entries.iter().any(|(l, ..)| *l == label) {
                entries.push((label, colour, dashed));
            }
        }
        Lines { style, entries }
    }
}

/// One legend for the figure, in a strip of its own: a line (dashed where the panels' is)
/// and the name of each.
pub(super) fn legend(
    strip: &DrawingArea<BitMapBackend, Shift>,
    entries: &[(String, RGBColor, bool)],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(l, ..)| {
            strip
                .estimate_text_size(l, &font)
                .map_or(80, |s| s.0 as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|w| w + 34 + 24).sum::<i32>() - 24;
    let (w, h) = strip.dim_in_pixel();
    let mut x = ((w as i32 - total) / 2).max(10);
    let y = h as i32 / 2;
    for ((label, colour, dashed), tw) in entries.iter().zip(widths) {
        let style = colour.stroke_width(2);
        if *dashed {
            for s in (0..28).step_by(8) {
                strip.draw(&PathElement::new(vec![(x + s, y), (x + s + 5, y)], style))?;
            }
        } else {
            strip.draw(&PathElement::new(vec![(x, y), (x + 28, y)], style))?;
        }
        strip.draw(&Text::new(label.clone(), (x + 34, y - 8), font.clone()))?;
        x += 34 + tw + 24;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn draw(
    file: &Path,
    title: &str,
    x_axis: &Axis,
    records: &[&Record],
    signals: &[String],
    lines: &Lines,
    (cols, rows, legend_h): (usize, usize, u32),
    size: (u32, u32),
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 22))?;
    let body = if legend_h > 0 {
        let (strip, rest) = body.split_vertically(legend_h);
        legend(&strip, &lines.entries)?;
        rest
    } else {
        body
    };
    let areas = body.split_evenly((rows, cols));
    let xs = x_axis.scale;
    let t0 = records
        .iter()
        .filter_map(|r| r.time.first().copied())
        .fold(f64::INFINITY, f64::min);
    let t0 = if t0.is_finite() { t0.min(0.0) } else { 0.0 };
    let t_end = records
        .iter()
        .filter_map(|r| r.time.last().copied())
        .fold(t0, f64::max)
        .max(t0 + 1e-9);
    let (x0, x1) = (t0 * xs, t_end * xs);
    for (area, sig) in areas.iter().zip(signals) {
        let axis = axis_of(sig);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for r in records {
            if let Some(c) = r.get(sig) {
                for &v in c {
                    lo = lo.min(v * axis.scale);
                    hi = hi.max(v * axis.scale);
                }
            }
        }
        if !lo.is_finite() {
            continue;
        }
        let (lo, hi) = padded(lo, hi, 0.08);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .margin_right(34)
            .caption(&axis.name, ("sans-serif", 17))
            .x_label_area_size(40)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, lo..hi)?;
        let (xf, yf) = (ticks(x0, x1, 10), ticks(lo, hi, 7));
        chart
            .configure_mesh()
            .x_labels(10)
            .y_labels(7)
            .x_desc(x_axis.label())
            .y_desc(if axis.unit.is_empty() {
                String::new()
            } else {
                format!("[{}]", axis.unit)
            })
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (r, (colour, dashed)) in records.iter().zip(&lines.style) {
            let Some(c) = r.get(sig) else { continue };
            // Thin out to at most ~4000 points per line: enough for a 800 px panel.
            let stride = (r.time.len() / 4000).max(1);
            let pts = r
                .time
                .iter()
                .zip(c)
                .step_by(stride)
                .map(|(t, v)| (*t * xs, *v * axis.scale));
            let style = colour.stroke_width(if *dashed { 2 } else { 1 });
            if *dashed {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, style))?;
            } else {
                chart.draw_series(LineSeries::new(pts, style))?;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// One heat-map panel: a title and values over the grid (rows: y values, cols: x values).
pub struct HeatPanel {
    pub title: String,
    pub grid: Vec<Vec<Option<f64>>>,
}

/// Heat maps of a 2-D sweep of one metric (`value`, a name with its unit suffix), one panel
/// per case and model on one colour scale, each cell with its value, and the colour bar.
#[allow(clippy::too_many_arguments)]
pub fn heatmap(
    path: &Path,
    title: &str,
    xs: &[f64],
    ys: &[f64],
    x_name: &str,
    y_name: &str,
    value: &str,
    panels: &[HeatPanel],
) -> Result<()> {
    register_font();
    let tmp = super::stage(path, ".png")?;
    let cols = panels.len().clamp(1, 2);
    let rows = panels.len().div_ceil(cols);
    let size = (700 * cols as u32 + 160, 44 + 520 * rows as u32);
    let axes = (axis_of(x_name), axis_of(y_name), axis_of(value));
    draw_heat(tmp.path(), title, xs, ys, &axes, panels, (cols, rows), size)
        .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

#[allow(clippy::too_many_arguments)]
fn draw_heat(
    file: &Path,
    title: &str,
    xs: &[f64],
    ys: &[f64],
    (xa, ya, va): &(Axis, Axis, Axis),
    panels: &[HeatPanel],
    (cols, rows): (usize, usize),
    size: (u32, u32),
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 22))?;
    let (maps, bar) = body.split_horizontally(size.0 - 160);
    let all: Vec<f64> = panels
        .iter()
        .flat_map(|p| p.grid.iter().flatten().flatten().map(|v| v * va.scale))
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (lo.min(0.0), lo.max(0.0) + 1.0)
    };
    let cell = ticks(lo, hi, 40);
    for (area, p) in maps.split_evenly((rows, cols)).iter().zip(panels) {
        let nx = xs.len();
        let ny = ys.len().max(1);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .caption(&p.title, ("sans-serif", 17))
            .x_label_area_size(44)
            .y_label_area_size(if ya.name.is_empty() { 20 } else { 70 })
            .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))?;
        let at = |vals: &[f64], v: &f64, scale: f64| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 {
                vals.get(i as usize)
                    .map_or(String::new(), |x| plain(x * scale))
            } else {
                String::new()
            }
        };
        let xl = |v: &f64| at(xs, v, xa.scale);
        let yl = |v: &f64| at(ys, v, ya.scale);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(2 * nx + 1)
            .y_labels(2 * ny + 1)
            .x_label_formatter(&xl)
            .y_label_formatter(&yl)
            .x_desc(xa.label())
            .y_desc(ya.label())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .draw()?;
        for (j, row) in p.grid.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                let Some(v) = v else { continue };
                let v = v * va.scale;
                let t = (v - lo) / (hi - lo);
                let (x, y) = (i as f64, j as f64);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    rgb(palette::sequential(t)).filled(),
                )))?;
                let ink = if t < 0.6 { WHITE } else { BLACK };
                chart.draw_series(std::iter::once(Text::new(
                    cell(&v),
                    (x, y),
                    ("sans-serif", 14)
                        .into_font()
                        .color(&ink)
                        .pos(Pos::new(HPos::Center, VPos::Center)),
                )))?;
            }
        }
    }
    // The colour bar: the map from low to high, its ticks in the metric's unit.
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(8)
        .caption(va.label(), ("sans-serif", 13))
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let yf = ticks(lo, hi, 8);
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", 13))
        .draw()?;
    let n = 120;
    scale.draw_series((0..n).map(|k| {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        Rectangle::new(
            [(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))],
            rgb(palette::sequential(0.5 * (a + b))).filled(),
        )
    }))?;
    root.present()?;
    Ok(())
}

/// One series of a spread plot: a label and, per x, the mean and the 5th and 95th
/// percentiles.
pub struct Spread {
    pub label: String,
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// Means with their 5th–95th percentile band and error bars, one colour per series, on one
/// panel; `x_name` and `y_name` are quantities named with their unit suffix. With
/// `categorical`, x is the series' index and each series is one point.
pub fn spread(
    path: &Path,
    title: &str,
    x_name: &str,
    y_name: &str,
    series: &[Spread],
    categorical: bool,
) -> Result<()> {
    register_font();
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(Error::output(path, "nothing to plot"));
    }
    let tmp = super::stage(path, ".png")?;
    let xa = if categorical {
        Axis {
            name: x_name.into(),
            unit: "",
            scale: 1.0,
            key: x_name.into(),
        }
    } else {
        axis_of(x_name)
    };
    draw_spread(
        tmp.path(),
        title,
        &xa,
        &axis_of(y_name),
        series,
        categorical,
    )
    .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

fn draw_spread(
    file: &Path,
    title: &str,
    xa: &Axis,
    ya: &Axis,
    series: &[Spread],
    categorical: bool,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, (900, 590)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 19))?;
    let colour = |i: usize| rgb(palette::case(i));
    let body = if series.len() > 1 && !categorical {
        let (strip, rest) = body.split_vertically(30);
        let entries: Vec<(String, RGBColor, bool)> = series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.label.clone(), colour(i), false))
            .collect();
        legend(&strip, &entries)?;
        rest
    } else {
        body
    };
    let scaled = |i: usize, p: &(f64, f64, f64, f64)| {
        let x = if categorical {
            i as f64
        } else {
            p.0 * xa.scale
        };
        (x, p.1 * ya.scale, p.2 * ya.scale, p.3 * ya.scale)
    };
    let pts: Vec<(f64, f64, f64, f64)> = series
        .iter()
        .enumerate()
        .flat_map(|(i, s)| s.points.iter().map(move |p| scaled(i, p)))
        .collect();
    let (mut x0, mut x1, mut lo, mut hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, m, a, b) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        lo = lo.min(a.min(m));
        hi = hi.max(b.max(m));
    }
    let xpad = ((x1 - x0) * 0.06).max(0.5);
    let (lo, hi) = padded(lo, hi, 0.1);
    let (x0, x1) = (x0 - xpad, x1 + xpad);
    let mut chart = ChartBuilder::on(&body)
        .margin(12)
        .margin_right(24)
        .x_label_area_size(44)
        .y_label_area_size(84)
        .build_cartesian_2d(x0..x1, lo..hi)?;
    let names: Vec<String> = series.iter().map(|s| s.label.clone()).collect();
    let (xf, yf) = (ticks(x0, x1, 10), ticks(lo, hi, 8));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(xa.label())
        .y_desc(ya.label())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 14))
        .y_labels(8)
        .y_label_formatter(&yf)
        .light_line_style(RGBColor(235, 235, 235));
    let cat_fmt = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
            names[i as usize].clone()
        } else {
            String::new()
        }
    };
    if categorical {
        mesh.x_labels(names.len().max(2) * 2 + 1)
            .x_label_formatter(&cat_fmt);
    } else {
        mesh.x_labels(10).x_label_formatter(&xf);
    }
    mesh.draw()?;
    let half = if categorical {
        0.08
    } else {
        (x1 - x0).max(1e-9) * 0.01
    };
    for (i, s) in series.iter().enumerate() {
        let col = colour(i);
        let p: Vec<(f64, f64, f64, f64)> = s.points.iter().map(|q| scaled(i, q)).collect();
        if p.len() > 1 {
            let mut band: Vec<(f64, f64)> = p.iter().map(|q| (q.0, q.3)).collect();
            band.extend(p.iter().rev().map(|q| (q.0, q.2)));
            chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.18).filled())))?;
        }
        chart.draw_series(LineSeries::new(
            p.iter().map(|q| (q.0, q.1)),
            col.stroke_width(2),
        ))?;
        for q in &p {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(q.0, q.2), (q.0, q.3)],
                col.stroke_width(2),
            )))?;
            for y in [q.2, q.3] {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(q.0 - half, y), (q.0 + half, y)],
                    col.stroke_width(2),
                )))?;
            }
            chart.draw_series(std::iter::once(Circle::new((q.0, q.1), 4, col.filled())))?;
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns of a text drawn at 13 px that hold ink.
    fn ink_columns(text: &str) -> Vec<bool> {
        register_font();
        let (w, h) = (120u32, 30u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw(&Text::new(text, (10, 8), ("sans-serif", 13).into_font()))
                .unwrap();
            root.present().unwrap();
        }
        (0..w)
            .map(|x| (0..h).any(|y| buf[((y * w + x) * 3) as usize] < 160))
            .collect()
    }

    /// Glyphs stand apart as the font spaces them: "el" is two runs of ink with a gap, not
    /// the "d" plotters' text path makes of DejaVu Sans (it drops each glyph's left side
    /// bearing), and "l" alone is one run.
    #[test]
    fn glyphs_keep_their_spacing() {
        let runs = |cols: Vec<bool>| cols.windows(2).filter(|p| p[1] && !p[0]).count();
        assert_eq!(runs(ink_columns("l")), 1);
        assert_eq!(runs(ink_columns("el")), 2, "e and l touch");
        assert_eq!(runs(ink_columns("ll")), 2, "l and l touch");
    }

    #[test]
    fn a_constant_gets_a_readable_axis() {
        assert_eq!(padded(0.0, 0.0, 0.08), (-1.0, 1.0));
        assert_eq!(padded(100.0, 100.0, 0.08), (95.0, 105.0));
        let (lo, hi) = padded(0.0, 1e-6, 0.1);
        assert!((lo + 1e-7).abs() < 1e-18 && (hi - 1.1e-6).abs() < 1e-18);
        let f = ticks(-1.0, 1.0, 7);
        assert_eq!(f(&0.0), "0.0");
    }

    #[test]
    fn ticks_share_their_decimals() {
        let f = ticks(-0.006, 0.012, 7);
        assert_eq!(f(&0.005), "0.005");
        assert_eq!(f(&0.010), "0.010");
        assert_eq!(f(&1e-19), "0.000");
        let g = ticks(0.0, 100.0, 10);
        assert_eq!((g(&10.0), g(&20.0)), ("10".into(), "20".into()));
    }
}
