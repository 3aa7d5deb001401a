//! `wishbone sweep`: a scene's grid × cases × models (or one shard of it); table, CSV, heat
//! map, JSON, and for a `road.seed` axis the Monte-Carlo summary. `report` is shared with
//! `wishbone merge`, so a merged run prints and writes exactly what the unsharded one does.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{simulate, sweep};
use wishbone::output::shard;
use wishbone::output::{self, sweep::short};
use wishbone::scene::{Scene, SweepSpec};
use wishbone::{Error, Result};

use super::{OutputArgs, SetArgs};

/// Run a scene's [sweep] grid × cases × models in parallel, or one shard of it.
///
/// A table, a CSV row per point, case and model, and a heat map. With `--shard I/N` only the
/// points whose index is I modulo N run, and `--csv` receives the part with a manifest beside
/// it (`PART.csv.manifest.json`) for `wishbone merge`. A `road.seed` axis makes a Monte-Carlo
/// study: `--summary` writes mean, standard deviation and 5th/95th percentiles across seeds.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone sweep scenes/seed002_sweep.toml --csv sweep.csv --plot sweep.png\n  wishbone sweep scenes/seed002_sweep.toml --shard 0/2 --csv part-0.csv\n  wishbone sweep scenes/seed002_sweep.toml --shard 1/2 --csv part-1.csv\n  wishbone merge part-*.csv --csv merged.csv"
)]
pub struct Args {
    /// Scene file (TOML) with a [sweep] table.
    scene: PathBuf,
    #[command(flatten)]
    out: Outputs,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard I of N (points with index I modulo N); needs --csv for the part.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    #[command(flatten)]
    set: SetArgs,
}

/// What a sweep (or a merge) writes.
#[derive(clap::Args)]
pub struct Outputs {
    /// CSV: one row per point, case and model; plot: a heat map of the first metric per case
    /// and model (with a road.seed axis: the mean and the 5th–95th percentile band across
    /// seeds); JSON: the rows.
    #[command(flatten)]
    pub out: OutputArgs,
    /// Write the Monte-Carlo summary across road seeds (needs a road.seed axis).
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

impl Outputs {
    /// Check that each file asked for can be written, before the runs.
    pub fn check(&self) -> Result<()> {
        super::check_outputs(
            self.out
                .csv
                .iter()
                .chain(&self.out.plot)
                .chain(&self.summary),
            self.out.json,
        )
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    let part = a.shard.as_deref().map(sweep::Shard::parse).transpose()?;
    let o = &a.out;
    o.check()?;
    let progress = super::progress();
    let Some(part) = part else {
        let t0 = std::time::Instant::now();
        let (spec, rows) = sweep::run(&sc, &a.set.sets, a.threads, None, progress)?;
        return report(&sc, &spec, &rows, o, t0.elapsed().as_secs_f64());
    };
    let csv = o.out.csv.as_ref().ok_or_else(|| {
        Error::usage(
            "--shard: give --csv PART.csv for the part (merge the parts with wishbone merge)",
        )
    })?;
    if o.out.plot.is_some() || o.summary.is_some() || o.out.json {
        return Err(Error::usage(
            "--shard writes only its part (--csv); plots, summaries and JSON come from wishbone merge",
        ));
    }
    let spec = sc.sweep.clone().ok_or_else(|| {
        Error::usage(format!(
            "{}: the scene has no [sweep] table",
            sc.path.display()
        ))
    })?;
    let pts = part.points(sweep::points(&spec).len());
    note!(
        "{} shard {}/{}: points {} ({} of {})",
        sc.name,
        part.index,
        part.count,
        pts.iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        pts.len(),
        sweep::points(&spec).len()
    );
    let t0 = std::time::Instant::now();
    let (spec, rows) = sweep::run(&sc, &a.set.sets, a.threads, Some(part), progress)?;
    let m = shard::write_part(csv, &sc, &a.set.sets, &spec, part, &rows)?;
    note!(
        "{} shard {}/{}: {} rows in {:.2} s; wrote {} and {}",
        sc.name,
        part.index,
        part.count,
        m.rows,
        t0.elapsed().as_secs_f64(),
        csv.display(),
        shard::manifest_path(csv).display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Write and print a sweep's results: CSV, plot, Monte-Carlo summary, JSON or tables.
pub fn report(
    sc: &Scene,
    spec: &SweepSpec,
    rows: &[sweep::Row],
    o: &Outputs,
    wall: f64,
) -> Result<ExitCode> {
    if let Some(p) = &o.out.csv {
        output::sweep::write(p, spec, rows)?;
    }
    let summary = sweep::summary(spec, rows);
    if o.summary.is_some() && spec.seed_axis().is_none() {
        return Err(Error::usage(format!(
            "--summary: {} sweeps no road.seed axis to summarise over",
            sc.path.display()
        )));
    }
    if let Some(p) = &o.summary {
        output::sweep::write_summary(p, spec, &summary)?;
    }
    let groups = sweep::groups(rows);
    let (xs, ys) = sweep::grid_axes(spec);
    if let Some(p) = &o.out.plot {
        if spec.seed_axis().is_some() {
            plot_summary(p, sc, spec, &summary)?;
        } else {
            let panels: Vec<output::plot::HeatPanel> = groups
                .iter()
                .map(|(c, m)| output::plot::HeatPanel {
                    title: format!("{c}, {m}"),
                    grid: sweep::grid(spec, rows, c, m, 0),
                })
                .collect();
            let (xl, yl) = match spec.axes.len() {
                1 => (short(&spec.axes[0].key), String::new()),
                _ => (short(&spec.axes[1].key), short(&spec.axes[0].key)),
            };
            output::plot::heatmap(
                p,
                &format!(
                    "{}: {}",
                    sc.name,
                    output::plot::axis_of(&spec.metrics[0]).name
                ),
                &xs,
                &ys,
                &xl,
                &yl,
                &spec.metrics[0],
                &panels,
            )?;
        }
    }
    if o.out.json {
        super::print_json(&json(spec, rows));
        return Ok(ExitCode::SUCCESS);
    }
    say!(
        "{}: {} points × {} runs each, {:.2} s wall",
        sc.name,
        rows.iter().map(|r| r.point).max().map_or(0, |m| m + 1),
        groups.len(),
        wall
    );
    if spec.seed_axis().is_some() {
        print_summary(spec, &summary);
        return Ok(ExitCode::SUCCESS);
    }
    for (m, metric) in spec.metrics.iter().enumerate() {
        for (c, model) in &groups {
            say!("\n{metric} — case {c}, {model}");
            let heads: Vec<String> = xs.iter().map(|x| output::fmt_num(*x, 4)).collect();
            let label = |j: usize| {
                if spec.axes.len() == 1 {
                    short(&spec.axes[0].key)
                } else {
                    format!("{}={}", short(&spec.axes[0].key), output::fmt_num(ys[j], 4))
                }
            };
            let table: Vec<(String, Vec<Option<f64>>)> = sweep::grid(spec, rows, c, model, m)
                .into_iter()
                .enumerate()
                .map(|(j, row)| (label(j), row))
                .collect();
            say_part!("{}", output::table::render(&heads, &table));
        }
    }
    Ok(ExitCode::SUCCESS)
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

fn print_summary(spec: &SweepSpec, summary: &[sweep::Summary]) {
    let names = other_axes(spec);
    for metric in &spec.metrics {
        say!("\n{metric} across road seeds");
        let rows: Vec<(String, Vec<Option<f64>>)> = summary
            .iter()
            .filter(|s| &s.metric == metric)
            .map(|s| {
                let mut label: Vec<String> = names
                    .iter()
                    .zip(&s.values)
                    .map(|(k, v)| format!("{k}={}", output::fmt_num(*v, 4)))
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
        say_part!("{}", output::table::render(&heads, &rows));
    }
}

/// Mean and the 5th–95th percentile band of the first metric across seeds, against the first
/// other axis (or one point per case and model when the seed is the only axis).
fn plot_summary(
    p: &std::path::Path,
    sc: &Scene,
    spec: &SweepSpec,
    summary: &[sweep::Summary],
) -> Result<()> {
    let metric = &spec.metrics[0];
    let names = other_axes(spec);
    let rows: Vec<&sweep::Summary> = summary.iter().filter(|s| &s.metric == metric).collect();
    let mut series: Vec<output::plot::Spread> = Vec::new();
    for s in &rows {
        let label = format!("{}, {}", s.case, s.model);
        let x = s.values.first().copied().unwrap_or(0.0);
        match series.iter_mut().find(|g| g.label == label) {
            Some(g) => g.points.push((x, s.mean, s.p5, s.p95)),
            None => series.push(output::plot::Spread {
                label,
                points: vec![(x, s.mean, s.p5, s.p95)],
            }),
        }
    }
    let n = rows.first().map_or(0, |s| s.n);
    output::plot::spread(
        p,
        &format!(
            "{}: {} over {n} road seeds (mean, 5th–95th percentile)",
            sc.name,
            output::plot::axis_of(metric).name
        ),
        names.first().map_or("case, model", |s| s.as_str()),
        metric,
        &series,
        names.is_empty(),
    )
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
