//! `wishbone simulate`: every case of a scene; a metrics table or JSON, CSV, PNG, rerun.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::simulate;
use wishbone::output::{self, rerun::visual_dt};
use wishbone::scene::Scene;
use wishbone::{Error, Result};

use super::{OutputArgs, SetArgs, ViewArgs};

/// Run every case of a scene; print a metrics table (or JSON).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone simulate scenes/seed001_quarter_step.toml --csv out.csv --plot out.png\n  wishbone simulate scenes/default.toml --set model.wheel_damping_ns_per_m=2500 --json\n  wishbone simulate scenes/seed001_quarter_step.toml --csv - | head -3"
)]
pub struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// CSV: every signal of every case; plot: the main signals; JSON: metrics per case.
    #[command(flatten)]
    out: OutputArgs,
    /// Signals to plot (comma separated); default: the main ones.
    #[arg(long, value_delimiter = ',')]
    signals: Vec<String>,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    let csv = a.out.csv.or(sc.output.csv.clone());
    let plot = a.out.plot.or(sc.output.plot.clone());
    super::check_outputs(
        csv.iter().chain(plot.iter()).chain(a.view.to_stdout()),
        a.out.json,
    )?;
    if !a.signals.is_empty() {
        // Every name asked for must be a signal of some case (checked before the run).
        let mut known: Vec<String> = Vec::new();
        for c in &sc.cases {
            let p = simulate::build_plant(c)
                .map_err(|m| Error::usage(format!("case '{}': model: {m}", c.name)))?;
            known.extend(
                p.signals()
                    .iter()
                    .filter(|s| !known.contains(s))
                    .cloned()
                    .collect::<Vec<_>>(),
            );
        }
        let unknown: Vec<&String> = a.signals.iter().filter(|s| !known.contains(s)).collect();
        if !unknown.is_empty() {
            return Err(Error::usage(format!(
                "--signals: {} not a signal of this scene; its signals: {}",
                unknown
                    .iter()
                    .map(|s| format!("'{s}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
                    + if unknown.len() == 1 { " is" } else { " are" },
                known.join(", ")
            )));
        }
    }
    let (sink, sink_err) = a.view.open()?;
    // A recording receives the run as it is computed: a live viewer follows it, and an
    // interrupted run leaves everything computed until then.
    if let Some(s) = &sink {
        s.scene_before(&sc, "")?;
    }
    let live = sink.as_ref().map(|s| s.live(""));
    let results = simulate::run_scene_live(
        &sc,
        sink.as_ref().map(|_| visual_dt(&sc)),
        live.as_ref().map(|l| l as &dyn simulate::Live),
    )?;
    if let Some(s) = &sink {
        s.scene_after(&sc, "", &results)?;
    }
    drop(live);
    drop(sink);
    let recs: Vec<&wishbone::record::Record> = results.iter().map(|r| &r.record).collect();
    if let Some(p) = &csv {
        output::csv::write(p, &recs)?;
    }
    if let Some(p) = &plot {
        let sigs = output::plot::choose_signals(&recs, &a.signals);
        if sigs.is_empty() && !a.signals.is_empty() {
            return Err(Error::usage(format!(
                "--signals: none of {} is a signal of this scene",
                a.signals.join(", ")
            )));
        }
        output::plot::time_series(p, &sc.name, &recs, &sigs)?;
    }
    if a.out.json {
        super::print_json(&output::json::cases(&results));
    } else {
        say!(
            "{}  ({} cases, {})",
            sc.name,
            results.len(),
            results[0].record.model
        );
        let cases: Vec<(String, &std::collections::BTreeMap<String, Option<f64>>)> = results
            .iter()
            .map(|r| (r.record.case.clone(), &r.metrics))
            .collect();
        say_part!("{}", output::table::from_cases(&cases));
    }
    super::finish(sink_err)
}
