//! The sweep's CSV: one row per point × case × model (`point`, the swept keys' last parts,
//! `case`, `model`, then the metrics; an empty cell is a metric that is not available), and
//! the Monte-Carlo summary CSV. Numbers are written in their shortest round-trip form, so a
//! CSV read back and written again is byte-identical.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::experiment::sweep::{Row, Summary};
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
