//! The sweep's CSV: one row per point × case × model (`point`, the swept keys' last parts,
//! `case`, `model`, then the metrics; an empty cell is a metric that is not available), and
//! the Monte-Carlo summary CSV. Numbers are written in their shortest round-trip form, so a
//! CSV read back and written again is byte-identical.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::experiment::sweep::{self, Row, Summary};
use crate::scene::SweepSpec;

/// The last part of a dotted key, for column and axis names.
pub fn short(k: &str) -> String {
    k.rsplit('.').next().unwrap_or(k).to_string()
}

/// The header of a sweep CSV.
pub fn header(spec: &SweepSpec) -> Vec<String> {
    let mut head: Vec<String> = vec!["point".into()];
    head.extend(spec.axes.iter().map(|a| short(&a.key)));
    head.extend(["case".into(), "model".into()]);
    head.extend(spec.metrics.iter().cloned());
    head
}

/// Write rows as a sweep CSV to `w`.
pub fn write_to(w: &mut dyn Write, spec: &SweepSpec, rows: &[Row]) -> std::io::Result<()> {
    writeln!(w, "{}", header(spec).join(","))?;
    for r in rows {
        let mut cells: Vec<String> = vec![r.point.to_string()];
        cells.extend(r.values.iter().map(|v| v.to_string()));
        cells.extend([r.case.clone(), r.model.clone()]);
        cells.extend(
            r.metrics
                .iter()
                .map(|m| m.map_or(String::new(), |v| v.to_string())),
        );
        writeln!(w, "{}", cells.join(","))?;
    }
    Ok(())
}

/// Write rows as a sweep CSV file (atomically).
pub fn write(path: &Path, spec: &SweepSpec, rows: &[Row]) -> Result<()> {
    super::write_atomic(path, |w| write_to(w, spec, rows))
}

/// The rows of a sweep CSV's `text` as [`write`] wrote it for `spec` (read from `path`, which
/// errors name with the line).
pub fn parse(path: &Path, text: &str, spec: &SweepSpec) -> Result<Vec<Row>> {
    let bad = |line: usize, m: String| Error::usage(format!("{}:{line}: {m}", path.display()));
    let mut lines = text.lines();
    let head = lines.next().ok_or_else(|| bad(1, "empty file".into()))?;
    if head != header(spec).join(",") {
        return Err(bad(1, "the columns are not this sweep's".into()));
    }
    let na = spec.axes.len();
    let width = 3 + na + spec.metrics.len();
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate() {
        let n = i + 2;
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != width {
            return Err(bad(n, format!("{} cells, expected {width}", cells.len())));
        }
        let num = |s: &str| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(n, format!("'{s}' is not a finite number"))),
        };
        let point = cells[0]
            .parse::<usize>()
            .map_err(|_| bad(n, format!("'{}' is not a point index", cells[0])))?;
        let values = cells[1..=na]
            .iter()
            .map(|c| num(c))
            .collect::<Result<Vec<f64>>>()?;
        let metrics = cells[3 + na..]
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Ok(None)
                } else {
                    num(c).map(Some)
                }
            })
            .collect::<Result<Vec<Option<f64>>>>()?;
        rows.push(Row {
            point,
            values,
            case: cells[1 + na].to_string(),
            model: cells[2 + na].to_string(),
            metrics,
        });
    }
    Ok(rows)
}

/// Write the Monte-Carlo summary: one row per grid point (less the seed axis) × case × model
/// × metric, with the number of seeds, mean, sample standard deviation and the 5th and 95th
/// percentiles.
pub fn write_summary(path: &Path, spec: &SweepSpec, summary: &[Summary]) -> Result<()> {
    super::write_atomic(path, |w| {
        let seed = spec.seed_axis();
        let mut head: Vec<String> = spec
            .axes
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != seed)
            .map(|(_, a)| short(&a.key))
            .collect();
        head.extend(
            [
                "case", "model", "metric", "seeds", "mean", "std", "p5", "p95",
            ]
            .map(String::from),
        );
        writeln!(w, "{}", head.join(","))?;
        for s in summary {
            let mut cells: Vec<String> = s.values.iter().map(|v| v.to_string()).collect();
            cells.extend([s.case.clone(), s.model.clone(), s.metric.clone()]);
            cells.push(s.n.to_string());
            cells.extend([s.mean, s.std, s.p5, s.p95].iter().map(|v| v.to_string()));
            writeln!(w, "{}", cells.join(","))?;
        }
        Ok(())
    })
}

/// The sweep's plot: a heat map of the first metric per case and model over the grid, or,
/// with a `road.seed` axis, its mean and 5th–95th percentile band across seeds.
pub fn plot(
    path: &Path,
    scene: &str,
    spec: &SweepSpec,
    rows: &[Row],
    summary: &[Summary],
) -> Result<()> {
    if spec.seed_axis().is_some() {
        return plot_summary(path, scene, spec, summary);
    }
    let (xs, ys) = sweep::grid_axes(spec);
    let panels: Vec<super::plot::HeatPanel> = sweep::groups(rows)
        .iter()
        .map(|(c, m)| super::plot::HeatPanel {
            title: format!("{c}, {m}"),
            grid: sweep::grid(spec, rows, c, m, 0),
        })
        .collect();
    let (xl, yl) = match spec.axes.len() {
        1 => (short(&spec.axes[0].key), String::new()),
        _ => (short(&spec.axes[1].key), short(&spec.axes[0].key)),
    };
    super::plot::heatmap(
        path,
        &format!("{scene}: {}", super::plot::axis_of(&spec.metrics[0]).name),
        &xs,
        &ys,
        &xl,
        &yl,
        &spec.metrics[0],
        &panels,
    )
}

/// Each metric's grid per case and model as text tables.
pub fn tables(spec: &SweepSpec, rows: &[Row]) -> String {
    let mut o = String::new();
    let (xs, ys) = sweep::grid_axes(spec);
    for (m, metric) in spec.metrics.iter().enumerate() {
        for (c, model) in &sweep::groups(rows) {
            o.push_str(&format!("\n{metric} — case {c}, {model}\n"));
            let heads: Vec<String> = xs.iter().map(|x| super::fmt_num(*x, 4)).collect();
            let label = |j: usize| {
                if spec.axes.len() == 1 {
                    short(&spec.axes[0].key)
                } else {
                    format!("{}={}", short(&spec.axes[0].key), super::fmt_num(ys[j], 4))
                }
            };
            let table: Vec<(String, Vec<Option<f64>>)> = sweep::grid(spec, rows, c, model, m)
                .into_iter()
                .enumerate()
                .map(|(j, row)| (label(j), row))
                .collect();
            o.push_str(&super::table::render(&heads, &table));
        }
    }
    o
}

/// The keys other than the seed, for summary labels.
fn other_axes(spec: &SweepSpec) -> Vec<String> {
    let seed = spec.seed_axis();
    spec.axes
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != seed)
        .map(|(_, a)| short(&a.key))
        .collect()
}

/// A Monte-Carlo sweep's statistics across road seeds as text tables, one per metric.
pub fn summary_tables(spec: &SweepSpec, summary: &[Summary]) -> String {
    let mut o = String::new();
    let names = other_axes(spec);
    for metric in &spec.metrics {
        o.push_str(&format!("\n{metric} across road seeds\n"));
        let rows: Vec<(String, Vec<Option<f64>>)> = summary
            .iter()
            .filter(|s| &s.metric == metric)
            .map(|s| {
                let mut label: Vec<String> = names
                    .iter()
                    .zip(&s.values)
                    .map(|(k, v)| format!("{k}={}", super::fmt_num(*v, 4)))
                    .collect();
                label.extend([s.case.clone(), s.model.clone()]);
                (
                    label.join(" "),
                    vec![
                        Some(s.n as f64),
                        Some(s.mean),
                        Some(s.std),
                        Some(s.p5),
                        Some(s.p95),
                    ],
                )
            })
            .collect();
        let heads: Vec<String> = ["seeds", "mean", "std", "p5", "p95"]
            .map(String::from)
            .to_vec();
        o.push_str(&super::table::render(&heads, &rows));
    }
    o
}

/// Mean and the 5th–95th percentile band of the first metric across seeds, against the first
/// other axis (or one point per case and model when the seed is the only axis).
fn plot_summary(path: &Path, scene: &str, spec: &SweepSpec, summary: &[Summary]) -> Result<()> {
    let metric = &spec.metrics[0];
    let names = other_axes(spec);
    let rows: Vec<&Summary> = summary.iter().filter(|s| &s.metric == metric).collect();
    let mut series: Vec<super::plot::Spread> = Vec::new();
    for s in &rows {
        let label = format!("{}, {}", s.case, s.model);
        let x = s.values.first().copied().unwrap_or(0.0);
        match series.iter_mut().find(|g| g.label == label) {
            Some(g) => g.points.push((x, s.mean, s.p5, s.p95)),
            None => series.push(super::plot::Spread {
                label,
                points: vec![(x, s.mean, s.p5, s.p95)],
            }),
        }
    }
    let n = rows.first().map_or(0, |s| s.n);
    super::plot::spread(
        path,
        &format!(
            "{scene}: {} over {n} road seeds (mean, 5th–95th percentile)",
            super::plot::axis_of(metric).name
        ),
        names.first().map_or("case, model", |s| s.as_str()),
        metric,
        &series,
        names.is_empty(),
    )
}

/// The sweep's rows as JSON: one object per row with its point, axis values, case, model and
/// metrics (null where a metric does not apply).
pub fn json(spec: &SweepSpec, rows: &[Row]) -> serde_json::Value {
    use serde_json::{json, Map, Value};
    rows.iter()
        .map(|r| {
            let mut o = Map::new();
            o.insert("point".into(), json!(r.point));
            for (a, v) in spec.axes.iter().zip(&r.values) {
                o.insert(a.key.clone(), json!(v));
            }
            o.insert("case".into(), json!(r.case));
            o.insert("model".into(), json!(r.model));
            for (m, v) in spec.metrics.iter().zip(&r.metrics) {
                o.insert(m.clone(), v.map_or(Value::Null, |x| json!(x)));
            }
            Value::Object(o)
        })
        .collect::<Vec<_>>()
        .into()
}
