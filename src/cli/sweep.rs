//! `wishbone sweep`: a scene's grid × cases × models; table, CSV, heat map, JSON.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{simulate, sweep};
use wishbone::model::scene::{Scene, SweepSpec};
use wishbone::output;
use wishbone::Result;

use super::SetArgs;

/// Run a scene's [sweep] grid × cases × models in parallel.
///
/// A table, a CSV row per point, case and model, and a heat map.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone sweep scenes/seed002_sweep.toml --csv sweep.csv --plot sweep.png"
)]
pub struct Args {
    /// Scene file (TOML) with a [sweep] table.
    scene: PathBuf,
    /// Write one row per point, case and model.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write a heat map of the first metric per case and model.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the rows as JSON.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    set: SetArgs,
}

/// The last part of a dotted key, for column and axis names.
fn short(k: &str) -> String {
    k.rsplit('.').next().unwrap_or(k).to_string()
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    super::check_outputs(a.csv.iter().chain(a.plot.iter()))?;
    let t0 = std::time::Instant::now();
    let (spec, rows) = sweep::run(&sc, &a.set.sets, a.threads, std::io::stderr().is_terminal())?;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(p) = &a.csv {
        write_csv(p, &spec, &rows)?;
    }
    let groups = sweep::groups(&rows);
    let (xs, ys) = sweep::grid_axes(&spec);
    if let Some(p) = &a.plot {
        let panels: Vec<output::plot::HeatPanel> = groups
            .iter()
            .map(|(c, m)| output::plot::HeatPanel {
                title: format!("{} — {c}, {m}", spec.metrics[0]),
                grid: sweep::grid(&spec, &rows, c, m, 0),
            })
            .collect();
        let (xl, yl) = match spec.axes.len() {
            1 => (short(&spec.axes[0].key), String::new()),
            _ => (short(&spec.axes[1].key), short(&spec.axes[0].key)),
        };
        output::plot::heatmap(
            p,
            &format!("{} sweep", sc.name),
            &xs,
            &ys,
            &xl,
            &yl,
            &panels,
        )?;
    }
    if a.json {
        super::print_json(&json(&spec, &rows));
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{}: {} points × {} runs each, {:.2} s wall",
        sc.name,
        rows.iter().map(|r| r.point).max().map_or(0, |m| m + 1),
        groups.len(),
        wall
    );
    for (m, metric) in spec.metrics.iter().enumerate() {
        for (c, model) in &groups {
            println!("\n{metric} — case {c}, {model}");
            let heads: Vec<String> = xs.iter().map(|x| output::fmt_num(*x, 4)).collect();
            let label = |j: usize| {
                if spec.axes.len() == 1 {
                    short(&spec.axes[0].key)
                } else {
                    format!("{}={}", short(&spec.axes[0].key), output::fmt_num(ys[j], 4))
                }
            };
            let table: Vec<(String, Vec<Option<f64>>)> = sweep::grid(&spec, &rows, c, model, m)
                .into_iter()
                .enumerate()
                .map(|(j, row)| (label(j), row))
                .collect();
            print!("{}", output::table::render(&heads, &table));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn write_csv(p: &std::path::Path, spec: &SweepSpec, rows: &[sweep::Row]) -> Result<()> {
    output::write_atomic(p, |w| {
        let mut head: Vec<String> = vec!["point".into()];
        head.extend(spec.axes.iter().map(|a| short(&a.key)));
        head.extend(["case".into(), "model".into()]);
        head.extend(spec.metrics.iter().cloned());
        writeln!(w, "{}", head.join(","))?;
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
    })
}

fn json(spec: &SweepSpec, rows: &[sweep::Row]) -> serde_json::Value {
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
