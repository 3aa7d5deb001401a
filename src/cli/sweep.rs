//! `wishbone sweep`: a scene's grid × cases × models (or one shard of it); table, CSV, heat
//! map, JSON, and for a `road.seed` axis the Monte-Carlo summary. `report` is shared with
//! `wishbone merge`, so a merged run prints and writes exactly what the unsharded one does.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{simulate, sweep};
use wishbone::output;
use wishbone::output::shard;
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
    if let Some(p) = &o.out.plot {
        output::sweep::plot(p, &sc.name, spec, rows, &summary)?;
    }
    if o.out.json {
        super::print_json(&output::sweep::json(spec, rows));
        return Ok(ExitCode::SUCCESS);
    }
    say!(
        "{}: {} points × {} runs each, {:.2} s wall",
        sc.name,
        rows.iter().map(|r| r.point).max().map_or(0, |m| m + 1),
        sweep::groups(rows).len(),
        wall
    );
    if spec.seed_axis().is_some() {
        say_part!("{}", output::sweep::summary_tables(spec, &summary));
    } else {
        say_part!("{}", output::sweep::tables(spec, rows));
    }
    Ok(ExitCode::SUCCESS)
}
