//! What `compare --explain` reports: each case's ladder from the multibody down to its lumped
//! model ([`crate::experiment::explain`]) as a text table, JSON, a markdown table for the
//! recording's NRMSE panel and a PNG.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use serde_json::{json, Value};

use super::palette;
use crate::error::{Error, Result};
use crate::experiment::explain::Ladder;

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.3} %", 100.0 * v)
    } else {
        "-".into()
    }
}

fn share(v: f64) -> String {
    if v.is_finite() {
        format!("{:.0} %", 100.0 * v)
    } else {
        "-".into()
    }
}

/// Column indices of the signals shown in the tables: body acceleration and travel (the
/// first and third of a corner's; the first two of a car's).
fn shown(l: &Ladder) -> Vec<usize> {
    let want = [
        "body_az_mps2",
        "susp_defl_m",
        "cg_az_mps2",
        "roll_acc_radps2",
    ];
    let v: Vec<usize> = l
        .signals
        .iter()
        .enumerate()
        .filter(|(_, s)| want.contains(&s.as_str()))
        .map(|(i, _)| i)
        .collect();
    if v.is_empty() {
        (0..l.signals.len().min(2)).collect()
    } else {
        v
    }
}

/// The ladders as text: per case a table of every rung's NRMSE against the multibody, its
/// step from the rung above and the step's share of the whole gap, then the sum of the
/// shares and the rungs' modes.
pub fn report(ladders: &[Ladder]) -> String {
    let mut o = String::new();
    for l in ladders {
        let cols = shown(l);
        let _ = writeln!(
            o,
            "\ncase {}: from the multibody down, one effect out per rung (NRMSE: against the multibody; step: against the rung above; share: the step's projection on the whole gap, signed)",
            l.case
        );
        let mut heads = vec!["rung".to_string()];
        for &k in &cols {
            let s = &l.signals[k];
            heads.extend([format!("{s} NRMSE"), "step".into(), "share".into()]);
        }
        let mut rows: Vec<Vec<String>> = Vec::new();
        let mut first = vec![if l.half_step_case == l.case {
            format!("multibody (dt {} s; its change at dt/2)", l.multibody_dt_s)
        } else {
            format!(
                "multibody (dt {} s; its change at dt/2 on case {})",
                l.multibody_dt_s, l.half_step_case
            )
        }];
        for &k in &cols {
            first.extend([pct(l.multibody_half_step[k]), String::new(), String::new()]);
        }
        rows.push(first);
        for r in &l.rungs {
            let mut row = vec![format!("{}: out {}", r.key, r.effect)];
            for &k in &cols {
                row.extend([pct(r.nrmse[k]), pct(r.step[k]), share(r.share[k])]);
            }
            rows.push(row);
        }
        let mut sum = vec!["sum of the steps over the whole gap".to_string()];
        for &k in &cols {
            sum.extend([String::new(), share(l.step_sum[k]), String::new()]);
        }
        rows.push(sum);
        o.push_str(&grid(&heads, &rows));
        // Modes: the multibody's (identified) and each linear rung's.
        let mut modes = Vec::new();
        if !l.multibody_modes.is_empty() {
            modes.push(("multibody (identified)".to_string(), &l.multibody_modes));
        }
        for r in &l.rungs {
            if !r.modes.is_empty() {
                modes.push((r.key.clone(), &r.modes));
            }
        }
        let mut rows = Vec::new();
        for (name, m) in modes {
            let mut row = vec![name];
            for md in m.iter().take(3) {
                row.push(format!("{:.4} Hz, ζ {:.4}", md.freq_hz, md.damping_ratio));
            }
            rows.push(row);
        }
        let n = rows.iter().map(|r| r.len()).max().unwrap_or(1);
        for r in &mut rows {
            r.resize(n, String::new());
        }
        let mut heads = vec!["modes".to_string()];
        heads.extend((1..n).map(|i| format!("mode {i}")));
        o.push_str(&grid(&heads, &rows));
    }
    o
}

/// A left-aligned text grid.
fn grid(heads: &[String], rows: &[Vec<String>]) -> String {
    let w: Vec<usize> = (0..heads.len())
        .map(|j| {
            rows.iter()
                .map(|r| r.get(j).map_or(0, |c| c.chars().count()))
                .max()
                .unwrap_or(0)
                .max(heads[j].chars().count())
        })
        .collect();
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (j, c) in cells.iter().enumerate() {
            let pad = w[j].saturating_sub(c.chars().count());
            if j == 0 {
                s.push_str(c);
                s.push_str(&" ".repeat(pad));
            } else {
                s.push_str("  ");
                s.push_str(&" ".repeat(pad));
                s.push_str(c);
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut o = line(heads);
    for r in rows {
        o.push_str(&line(r));
    }
    o
}

/// The ladders as JSON, keyed by case.
pub fn json(ladders: &[Ladder]) -> Value {
    let mut m = serde_json::Map::new();
    for l in ladders {
        m.insert(l.case.clone(), json!(l));
    }
    m.into()
}

/// The ladders as a markdown table, for the recording's NRMSE panel.
pub fn markdown(ladders: &[Ladder]) -> String {
    let mut o = String::from(
        "\n\n**Why they part: the ladder** (each rung takes one effect out; NRMSE against the multibody, step against the rung above, share: the step's projection on the whole gap)\n\n| case | rung | effect taken out | NRMSE | step | share |\n|---|---|---|---|---|---|\n",
    );
    for l in ladders {
        let k = shown(l)[0];
        let _ = writeln!(
            o,
            "| {} | multibody | its change at dt/2 | {} | | |",
            l.case,
            pct(l.multibody_half_step[k])
        );
        for r in &l.rungs {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} |",
                l.case,
                r.key,
                r.effect,
                pct(r.nrmse[k]),
                pct(r.step[k]),
                share(r.share[k])
            );
        }
        let _ = writeln!(
            o,
            "| {} | | sum of the steps over the whole gap | | {} | |",
            l.case,
            share(l.step_sum[k])
        );
    }
    o.push_str("\n(on ");
    if let Some(l) = ladders.first() {
        o.push_str(&l.signals[shown(l)[0]]);
    }
    o.push_str(")\n");
    o
}

/// A PNG of the ladders, one panel per case on the first shown signal: each rung's NRMSE
/// against the multibody (the line down the rungs), each effect's step (bars) labelled with
/// its share of the whole gap.
pub fn plot(path: &Path, title: &str, ladders: &[Ladder]) -> Result<()> {
    if ladders.is_empty() {
        return Err(Error::output(path, "nothing to plot"));
    }
    super::plot::register_font_public();
    let tmp = super::stage(path, ".png")?;
    draw(tmp.path(), title, ladders).map_err(|e| Error::output(path, e))?;
    tmp.publish()
}

fn draw(
    file: &Path,
    title: &str,
    ladders: &[Ladder],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let cols = if ladders.len() > 1 { 2 } else { 1 };
    let rows = ladders.len().div_ceil(cols);
    let root = BitMapBackend::new(file, (600 * cols as u32 + 40, 60 + 380 * rows as u32))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let (top, body) = root.split_vertically(50);
    top.titled(title, ("sans-serif", 19))?;
    let panels = body.split_evenly((rows, cols));
    for (c, (l, area)) in ladders.iter().zip(panels).enumerate() {
        panel(&area, l, c)?;
    }
    root.present()?;
    Ok(())
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    l: &Ladder,
    colour: usize,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let k = shown(l)[0];
    let names: Vec<String> = l.rungs.iter().map(|r| r.label.clone()).collect();
    let n = names.len();
    let hi = l
        .rungs
        .iter()
        .map(|r| r.nrmse[k].max(r.step[k]))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        * 100.0
        * 1.25;
    let hi = if hi > 0.0 { hi } else { 1.0 };
    let col = palette::case(colour);
    let strong = RGBColor(col[0], col[1], col[2]);
    let light = RGBColor(
        ((col[0] as u16 + 2 * 255) / 3) as u8,
        ((col[1] as u16 + 2 * 255) / 3) as u8,
        ((col[2] as u16 + 2 * 255) / 3) as u8,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "case {}: {} (whole gap {})",
                l.case,
                l.signals[k],
                pct(l.whole[k])
            ),
            ("sans-serif", 15),
        )
        .margin(10)
        .margin_right(20)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0.0f64..hi)?;
    let fmt = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
            names[i as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_labels(2 * n + 1)
        .x_label_formatter(&fmt)
        .x_label_style(("sans-serif", 13))
        .x_desc("effect taken out (from the multibody, left, down to the classic 2-DOF)")
        .y_desc("NRMSE, %")
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .disable_x_mesh()
        .draw()?;
    chart
        .draw_series(l.rungs.iter().enumerate().map(|(i, r)| {
            let x = i as f64;
            Rectangle::new(
                [(x - 0.3, 0.0), (x + 0.3, 100.0 * r.step[k])],
                light.filled(),
            )
        }))?
        .label("step: this effect taken out, against the rung above")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], light.filled()));
    chart.draw_series(l.rungs.iter().enumerate().filter_map(|(i, r)| {
        let sh = r.share[k];
        (sh.is_finite() && sh.abs() >= 0.005).then(|| {
            Text::new(
                format!("{:+.0} %", 100.0 * sh),
                (i as f64 - 0.22, 100.0 * r.step[k] + 0.04 * hi),
                ("sans-serif", 13).into_font().color(&BLACK),
            )
        })
    }))?;
    let pts: Vec<(f64, f64)> = l
        .rungs
        .iter()
        .enumerate()
        .map(|(i, r)| (i as f64, 100.0 * r.nrmse[k]))
        .collect();
    chart
        .draw_series(LineSeries::new(pts.clone(), strong.stroke_width(2)))?
        .label("against the multibody (labels: share of the whole gap)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], strong.stroke_width(2)));
    chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, strong.filled())))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 12))
        .draw()?;
    Ok(())
}
