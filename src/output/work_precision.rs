//! The work-precision study's table and its log-log PNG (the compared error on x: the
//! corner's wheel travel, the car's largest of heave and tyre forces; simulated seconds per
//! wall second on y; one line per accuracy level or integrator, ours solid, MuJoCo's dashed).

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::palette;
use crate::error::{Error, Result};
use crate::experiment::work_precision::Report;

fn pct(v: Option<f64>) -> String {
    v.map_or("-".into(), pct1)
}

/// A fraction in per cent: four decimals, or two significant digits below 1e-4 %.
fn pct1(v: f64) -> String {
    let p = 100.0 * v;
    if p != 0.0 && p.abs() < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// A signal's short name: its name without the unit (`body_z_m` → `body_z`).
fn short(name: &str) -> &str {
    name.rsplit_once('_').map_or(name, |(a, _)| a)
}

/// The study as text: the points, the converged answers' checks, the model agreement, the
/// observed orders and the ratios at equal error (and the car's study after, when it ran).
pub fn table(r: &Report) -> String {
    let mut s = String::new();
    let names: Vec<&str> = r.signals.iter().map(|n| short(n)).collect();
    let w = names.iter().map(|n| n.len() + 2).max().unwrap_or(0).max(10);
    let listed = names.join(", ");
    let _ = writeln!(
        s,
        "work and precision: {}, {} s, errors NRMSE over the converged signal's standard deviation (%), cost simulated s per wall s (stepping only, best of {})",
        r.case, r.duration_s, r.reps
    );
    let _ = write!(s, "{:<9} {:<13} {:>9}", "engine", "method", "dt_ms");
    for n in &names {
        let _ = write!(s, " {:>w$}", format!("{n}_%"));
    }
    let _ = writeln!(s, " {:>14}", "sim_s/wall_s");
    for p in &r.points {
        let _ = write!(s, "{:<9} {:<13} {:>9.3}", p.engine, p.method, p.dt_s * 1e3);
        for e in &p.error {
            let _ = write!(s, " {:>w$}", pct(*e));
        }
        let _ = write!(
            s,
            " {:>14}",
            p.sim_s_per_wall_s.map_or("-".into(), |c| format!("{c:.2}"))
        );
        if let Some(why) = &p.stopped {
            let _ = write!(s, "  {why}");
        }
        s.push('\n');
    }
    for c in &r.converged {
        let _ = writeln!(
            s,
            "converged answer, {} {} at {:.4} ms: halving the step changes it by {} % ({listed}); the smallest errors reported against it {} %: {}",
            c.engine,
            c.method,
            c.dt_s * 1e3,
            c.change.iter().map(|v| pct1(*v)).collect::<Vec<_>>().join(" / "),
            c.smallest_error.iter().map(|v| pct(*v)).collect::<Vec<_>>().join(" / "),
            if c.converged { "below a tenth of each (converged)" } else { "NOT below a tenth of each" }
        );
    }
    match (&r.agreement, &r.mujoco_skipped) {
        (Some(a), _) => {
            let _ = writeln!(
                s,
                "model agreement (MuJoCo's converged answer against ours, each from its start): {}",
                names
                    .iter()
                    .zip(a)
                    .map(|(n, v)| format!("{n} {:.4} %", 100.0 * v))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        (None, Some(why)) => {
            let _ = writeln!(s, "MuJoCo rows skipped: {why}");
        }
        _ => {}
    }
    for o in &r.orders {
        let _ = writeln!(
            s,
            "observed order in dt, {} {}: {} ({listed}; log-log slope over its steps)",
            o.engine,
            o.method,
            o.order
                .iter()
                .map(|v| v.map_or("-".into(), |v| format!("{v:.2}")))
                .collect::<Vec<_>>()
                .join(" / ")
        );
    }
    let _ = writeln!(
        s,
        "at equal {} error (each engine's best over its methods, each interpolated in log-log along its steps): ours / MuJoCo's simulated s per wall s (goal ≥ {}):",
        r.equal_error_on, r.goal_ratio
    );
    for q in &r.equal_error {
        let _ = match (q.ours_sim_s_per_wall_s, q.mujoco_sim_s_per_wall_s) {
            (Some(o), Some(m)) => writeln!(
                s,
                "  {:>5} %: {:.3} ({:.2} against {:.2}); against each integrator alone: {}",
                100.0 * q.error,
                o / m,
                o,
                m,
                q.ratio_to_integrator
                    .iter()
                    .map(|(k, r)| format!(
                        "{k} {}",
                        r.map_or("out of range".into(), |r| format!("{r:.3}"))
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            (o, m) => writeln!(
                s,
                "  {:>5} %: out of range ({})",
                100.0 * q.error,
                match (o, m) {
                    (None, None) => "neither front reaches it",
                    (None, _) => "our front does not reach it",
                    _ => "MuJoCo's front does not reach it",
                }
            ),
        };
    }
    let _ = writeln!(
        s,
        "goal (≥ {}× at every error): {}",
        r.goal_ratio,
        if r.goal_met { "met" } else { "not met" }
    );
    if let Some(car) = &r.car {
        s.push('\n');
        s.push_str(&table(car));
    }
    s
}

/// The car's PNG beside the corner's: `wp.png` → `wp_car.png`.
pub fn car_path(path: &Path) -> std::path::PathBuf {
    let stem = path.file_stem().map_or("work_precision".into(), |s| {
        s.to_string_lossy().into_owned()
    });
    path.with_file_name(format!("{stem}_car.png"))
}

/// The log-log PNG of every method's compared error (the corner's wheel travel) against its
/// cost; the car's study, when it ran, to [`car_path`] beside it.
pub fn plot(path: &Path, r: &Report) -> Result<()> {
    super::plot::register_font_public();
    let lines = lines(r);
    if lines.iter().all(|l| l.points.is_empty()) {
        return Err(Error::output(path, "nothing to plot"));
    }
    let tmp = super::stage(path, ".png")?;
    draw(tmp.path(), r, &lines).map_err(|e| Error::output(path, e))?;
    tmp.publish()?;
    match &r.car {
        Some(car) => plot(&car_path(path), car),
        None => Ok(()),
    }
}

struct Line {
    label: String,
    colour: RGBColor,
    dashed: bool,
    /// (error %, cost, dt ms).
    points: Vec<(f64, f64, f64)>,
}

fn lines(r: &Report) -> Vec<Line> {
    let mut out: Vec<Line> = Vec::new();
    for p in &r.points {
        let label = format!(
            "{} {}",
            if p.engine == "wishbone" {
                "ours"
            } else {
                "MuJoCo"
            },
            p.method
        );
        let k = match out.iter().position(|l| l.label == label) {
            Some(k) => k,
            None => {
                let c = palette::case(out.len());
                out.push(Line {
                    label,
                    colour: RGBColor(c[0], c[1], c[2]),
                    dashed: p.engine != "wishbone",
                    points: Vec::new(),
                });
                out.len() - 1
            }
        };
        if let (Some(e), Some(c)) = (r.compared_error(p), p.sim_s_per_wall_s) {
            if e > 0.0 && c > 0.0 {
                out[k].points.push((100.0 * e, c, p.dt_s * 1e3));
            }
        }
    }
    for l in &mut out {
        l.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

fn decade_range(lo: f64, hi: f64) -> (f64, f64) {
    (
        10f64.powf(lo.log10().floor()),
        10f64.powf(hi.log10().ceil()),
    )
}

fn draw(
    file: &Path,
    r: &Report,
    lines: &[Line],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::new(file, (1000, 680)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(44);
    top.titled(
        &format!(
            "Work and precision: {} (each engine against its own converged answer)",
            r.title
        ),
        ("sans-serif", 19),
    )?;
    let (strip, body) = body.split_vertically(30);
    let entries: Vec<(String, RGBColor, bool)> = lines
        .iter()
        .map(|l| (l.label.clone(), l.colour, l.dashed))
        .collect();
    super::plot::legend(&strip, &entries)?;
    let all: Vec<&(f64, f64, f64)> = lines.iter().flat_map(|l| &l.points).collect();
    let fold = |f: fn(f64, f64) -> f64, init: f64, g: fn(&(f64, f64, f64)) -> f64| {
        all.iter().map(|p| g(p)).fold(init, f)
    };
    let (x0, x1) = decade_range(
        fold(f64::min, f64::INFINITY, |p| p.0),
        fold(f64::max, 0.0, |p| p.0),
    );
    let (y0, y1) = decade_range(
        fold(f64::min, f64::INFINITY, |p| p.1),
        fold(f64::max, 0.0, |p| p.1),
    );
    let mut chart = ChartBuilder::on(&body)
        .margin(12)
        .margin_right(30)
        .x_label_area_size(46)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    let fmt = |v: &f64| {
        let s = format!("{v}");
        if s.len() > 8 {
            format!("{v:.1e}")
        } else {
            s
        }
    };
    chart
        .configure_mesh()
        .x_desc(format!(
            "{} error, NRMSE over its standard deviation (%)",
            r.equal_error_on
        ))
        .y_desc("simulated s per wall s")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 14))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for l in lines {
        let style = l.colour.stroke_width(2);
        let pts = l.points.iter().map(|p| (p.0, p.1));
        if l.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))?;
        } else {
            chart.draw_series(LineSeries::new(pts, style))?;
        }
        // Each point a dot; the steps named beside ours at the reference level (the car's
        // one level, default) and MuJoCo's (fast and draft lie on the reference's line, a
        // step apart).
        let named = l.dashed || l.label.ends_with("reference") || l.label.ends_with("default");
        for p in &l.points {
            chart.draw_series(std::iter::once(Circle::new(
                (p.0, p.1),
                4,
                l.colour.filled(),
            )))?;
            if named {
                chart.draw_series(std::iter::once(
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            format!("{} ms", p.2),
                            (7, -3),
                            ("sans-serif", 11).into_font().color(&RGBColor(90, 90, 90)),
                        ),
                ))?;
            }
        }
    }
    // The band of the goal's errors.
    for e in [0.03, 1.0] {
        if e > x0 && e < x1 {
            chart.draw_series(DashedLineSeries::new(
                vec![(e, y0), (e, y1)],
                4,
                4,
                RGBColor(150, 150, 150).stroke_width(1),
            ))?;
        }
    }
    if let Some(a) = r.compared_agreement() {
        let e = 100.0 * a;
        if e > x0 && e < x1 {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(e, y0), (e, y1)],
                RGBColor(0, 0, 0).stroke_width(1),
            )))?;
            // Its label left of the line when the line is within a decade of the right edge.
            let at = if e * 10.0 > x1 { e / 9.0 } else { e };
            chart.draw_series(std::iter::once(Text::new(
                "engines' answers apart",
                (at, y1 * 0.8),
                ("sans-serif", 12).into_font(),
            )))?;
        }
    }
    root.present()?;
    Ok(())
}
