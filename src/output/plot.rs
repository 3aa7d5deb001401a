//! PNG plots: a grid of time-series panels, one line per case (and per model).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::record::Record;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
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

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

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

/// Draw `signals` against the records' abscissa (named `x_label`), to a PNG at `path`.
pub fn series(
    path: &Path,
    title: &str,
    x_label: &str,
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
    let size = (800 * cols as u32, 40 + 260 * rows as u32);
    draw(
        tmp.path(),
        title,
        x_label,
        records,
        signals,
        cols,
        rows,
        size,
    )
    .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

fn label(r: &Record, multi_model: bool) -> String {
    if multi_model {
        format!("{} ({})", r.case, r.model)
    } else {
        r.case.clone()
    }
}

#[allow(clippy::too_many_arguments)]
fn draw(
    file: &Path,
    title: &str,
    x_label: &str,
    records: &[&Record],
    signals: &[String],
    cols: usize,
    rows: usize,
    size: (u32, u32),
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22))?;
    let areas = body.split_evenly((rows, cols));
    let multi_model = records.iter().any(|r| r.model != records[0].model);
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
    for (area, sig) in areas.iter().zip(signals) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for r in records {
            if let Some(c) = r.get(sig) {
                for &v in c {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !lo.is_finite() {
            continue;
        }
        let pad = ((hi - lo) * 0.08)
            .max(hi.abs().max(lo.abs()) * 1e-6)
            .max(1e-12);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .caption(sig, ("sans-serif", 17))
            .x_label_area_size(32)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t_end, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .label_style(("sans-serif", 13))
            .y_label_formatter(&|v| {
                // A tick at zero computed as 1e-18 is zero.
                let v = if v.abs() < 1e-9 * (hi - lo).abs().max(1e-300) {
                    0.0
                } else {
                    *v
                };
                crate::output::fmt_num(v, 3)
            })
            .draw()?;
        for (i, r) in records.iter().enumerate() {
            let Some(c) = r.get(sig) else { continue };
            let col = COLOURS[i % COLOURS.len()];
            let style = if multi_model && r.model != records[0].model {
                ShapeStyle {
                    color: col.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                }
            } else {
                ShapeStyle {
                    color: col.to_rgba(),
                    filled: false,
                    stroke_width: 1,
                }
            };
            // Thin out to at most ~4000 points per line: enough for a 800 px panel.
            let stride = (r.time.len() / 4000).max(1);
            let pts = r.time.iter().zip(c).step_by(stride).map(|(t, v)| (*t, *v));
            chart
                .draw_series(LineSeries::new(pts, style))?
                .label(label(r, multi_model))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// One heat-map panel: a title and values over the grid (rows: y values, cols: x values).
pub struct HeatPanel {
    pub title: String,
    pub grid: Vec<Vec<Option<f64>>>,
}

fn heat_colour(t: f64) -> RGBColor {
    // Blue (low) to yellow to red (high).
    let t = t.clamp(0.0, 1.0);
    let (r, g, b) = if t < 0.5 {
        let u = t / 0.5;
        (u, u, 1.0 - u)
    } else {
        let u = (t - 0.5) / 0.5;
        (1.0, 1.0 - u, 0.0)
    };
    RGBColor((r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8)
}

/// Heat maps of a 2-D sweep, one panel per case and model, with the value in each cell.
pub fn heatmap(
    path: &Path,
    title: &str,
    xs: &[f64],
    ys: &[f64],
    x_label: &str,
    y_label: &str,
    panels: &[HeatPanel],
) -> Result<()> {
    register_font();
    let tmp = super::stage(path, ".png")?;
    let cols = panels.len().clamp(1, 2);
    let rows = panels.len().div_ceil(cols);
    let size = (700 * cols as u32, 40 + 520 * rows as u32);
    draw_heat(
        tmp.path(),
        title,
        xs,
        ys,
        x_label,
        y_label,
        panels,
        cols,
        rows,
        size,
    )
    .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

#[allow(clippy::too_many_arguments)]
fn draw_heat(
    file: &Path,
    title: &str,
    xs: &[f64],
    ys: &[f64],
    x_label: &str,
    y_label: &str,
    panels: &[HeatPanel],
    cols: usize,
    rows: usize,
    size: (u32, u32),
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22))?;
    let all: Vec<f64> = panels
        .iter()
        .flat_map(|p| p.grid.iter().flatten().flatten().copied())
        .collect();
    let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(1e-300);
    for (area, p) in body.split_evenly((rows, cols)).iter().zip(panels) {
        let nx = xs.len();
        let ny = ys.len();
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .caption(&p.title, ("sans-serif", 17))
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))?;
        let xl = |v: &f64| {
            xs.get(v.round() as usize)
                .map_or(String::new(), |x| crate::output::fmt_num(*x, 4))
        };
        let yl = |v: &f64| {
            ys.get(v.round() as usize)
                .map_or(String::new(), |y| crate::output::fmt_num(*y, 4))
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&xl)
            .y_label_formatter(&yl)
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 13))
            .draw()?;
        for (j, row) in p.grid.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                let Some(v) = v else { continue };
                let (x, y) = (i as f64, j as f64);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    heat_colour((v - lo) / span).filled(),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    crate::output::fmt_num(*v, 4),
                    (x - 0.3, y),
                    ("sans-serif", 14),
                )))?;
            }
        }
    }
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
/// panel. With `categorical`, x is the series' index and each series is one point.
pub fn spread(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Spread],
    categorical: bool,
) -> Result<()> {
    register_font();
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(Error::output(path, "nothing to plot"));
    }
    let tmp = super::stage(path, ".png")?;
    draw_spread(tmp.path(), title, x_label, y_label, series, categorical)
        .map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

fn draw_spread(
    file: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Spread],
    categorical: bool,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(44);
    top.titled(title, ("sans-serif", 19))?;
    let pts: Vec<(f64, f64, f64, f64)> = series
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            s.points.iter().map(move |p| {
                if categorical {
                    (i as f64, p.1, p.2, p.3)
                } else {
                    *p
                }
            })
        })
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
    let ypad = ((hi - lo) * 0.1).max(hi.abs() * 1e-6).max(1e-12);
    let mut chart = ChartBuilder::on(&body)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((x0 - xpad)..(x1 + xpad), (lo - ypad)..(hi + ypad))?;
    let names: Vec<String> = series.iter().map(|s| s.label.clone()).collect();
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .y_label_formatter(&|v| crate::output::fmt_num(*v, 3));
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
        mesh.x_label_formatter(&|v| crate::output::fmt_num(*v, 4));
    }
    mesh.draw()?;
    let half = if categorical {
        0.08
    } else {
        (x1 - x0).max(1e-9) * 0.01
    };
    for (i, s) in series.iter().enumerate() {
        let col = COLOURS[i % COLOURS.len()];
        let p: Vec<(f64, f64, f64, f64)> = s
            .points
            .iter()
            .map(|p| {
                if categorical {
                    (i as f64, p.1, p.2, p.3)
                } else {
                    *p
                }
            })
            .collect();
        if p.len() > 1 {
            let mut band: Vec<(f64, f64)> = p.iter().map(|q| (q.0, q.3)).collect();
            band.extend(p.iter().rev().map(|q| (q.0, q.2)));
            chart.draw_series(std::iter::once(Polygon::new(band, col.mix(0.18).filled())))?;
        }
        let line = chart.draw_series(LineSeries::new(
            p.iter().map(|q| (q.0, q.1)),
            col.stroke_width(2),
        ))?;
        line.label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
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
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}
