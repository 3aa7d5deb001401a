//! Tidy (long) CSV: `case`, optionally `model`, then `time_s`, then one column per signal.

use std::io::Write;
use std::path::Path;

use crate::error::Result;
use crate::record::Record;

/// The union of signal names in order of first appearance.
pub fn columns(records: &[&Record]) -> Vec<String> {
    let mut cols: Vec<String> = Vec::new();
    for r in records {
        for n in &r.names {
            if !cols.contains(n) {
                cols.push(n.clone());
            }
        }
    }
    cols
}

/// Write records as one tidy CSV. A `model` column appears when the records come from more
/// than one model. Missing signals are empty cells. Numbers are written in their shortest
/// round-trip form.
pub fn write_to(w: &mut dyn Write, records: &[&Record]) -> std::io::Result<()> {
    let cols = columns(records);
    let with_model = records.iter().any(|r| r.model != records[0].model);
    let mut head = vec!["case".to_string()];
    if with_model {
        head.push("model".into());
    }
    head.push("time_s".into());
    head.extend(cols.iter().cloned());
    writeln!(w, "{}", head.join(","))?;
    let mut buf = ryu::Buffer::new();
    let mut line: Vec<u8> = Vec::with_capacity(64 * head.len());
    for r in records {
        // Case and model names are plain identifiers (checked when the scene is loaded).
        let idx: Vec<Option<usize>> = cols
            .iter()
            .map(|c| r.names.iter().position(|n| n == c))
            .collect();
        for (k, t) in r.time.iter().enumerate() {
            line.clear();
            line.extend_from_slice(r.case.as_bytes());
            if with_model {
                line.push(b',');
                line.extend_from_slice(r.model.as_bytes());
            }
            line.push(b',');
            line.extend_from_slice(buf.format(*t).as_bytes());
            for i in &idx {
                line.push(b',');
                if let Some(i) = i {
                    let v = r.columns[*i][k];
                    if v.is_finite() {
                        line.extend_from_slice(buf.format_finite(v).as_bytes());
                    } else {
                        line.extend_from_slice(format!("{v}").as_bytes());
                    }
                }
            }
            line.push(b'\n');
            w.write_all(&line)?;
        }
    }
    Ok(())
}

/// Write a tidy CSV file atomically.
pub fn write(path: &Path, records: &[&Record]) -> Result<()> {
    super::write_atomic(path, |w| write_to(w, records))
}

/// Write a plain table (a header and rows of cells) as a CSV file atomically.
pub fn write_table(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    super::write_atomic(path, |w| {
        let mut c = ::csv::Writer::from_writer(w);
        c.write_record(header).map_err(std::io::Error::other)?;
        for r in rows {
            c.write_record(r).map_err(std::io::Error::other)?;
        }
        c.flush()
    })
}
