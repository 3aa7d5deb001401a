//! `wishbone compare`: the multibody against the 2-DOF derived from it, case by case.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{compare, simulate};
use wishbone::output::{self, rerun::visual_dt};
use wishbone::scene::Scene;
use wishbone::Result;

use super::{OutputArgs, SetArgs, ViewArgs};

/// Run a multibody scene on the multibody and on its equivalent 2-DOF; report how far they part.
///
/// Each case is compared with the 2-DOF derived from its own URDF and overrides (masses by
/// kinetic energy, rates through the motion ratio with the preload and gravity terms).
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone compare scenes/seed002_wishbone_bump.toml --plot cmp.png --csv cmp.csv"
)]
pub struct Args {
    /// Scene file (TOML) with a multibody model.
    scene: PathBuf,
    /// CSV: both models' signals (column `model`); plot: both models; JSON: per case its
    /// equivalent, the NRMSE and both models' metrics (`equivalent` at the top too when every
    /// case has the same one).
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    set: SetArgs,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    a.out.check(&a.view)?;
    // A car that handles: against its single-track models.
    if sc
        .cases
        .iter()
        .any(|c| matches!(&c.model, wishbone::scene::ModelSpec::Car(m) if m.tire.is_some()))
    {
        return handling(&a, &sc);
    }
    let (sink, sink_err) = a.view.open()?;
    if sc
        .cases
        .iter()
        .any(|c| matches!(c.model, wishbone::scene::ModelSpec::Car(_)))
    {
        let cmp = match &sink {
            Some(s) => {
                let (mb, fc) = s.comparison_before(&sc)?;
                let cmp = compare::run_car(&sc, Some(visual_dt(&sc)), Some((&mb, &fc)))?;
                for (c, r) in sc.cases.iter().zip(&cmp) {
                    s.road_strips(c, &c.name, &r.multibody.frames)?;
                }
                s.car_comparison_after(&cmp)?;
                cmp
            }
            None => compare::run_car(&sc, None, None)?,
        };
        drop(sink);
        car_report(&a, &sc, &cmp)?;
        return super::finish(sink_err);
    }
    // With a viewer, both models stream into it while they run.
    let cmp = match &sink {
        Some(s) => {
            let (mb, qc) = s.comparison_before(&sc)?;
            let cmp = compare::run_live(&sc, Some(visual_dt(&sc)), Some((&mb, &qc)))?;
            for (c, r) in sc.cases.iter().zip(&cmp) {
                s.road_strips(c, &c.name, &r.multibody.frames)?;
            }
            s.comparison_after(&cmp)?;
            cmp
        }
        None => compare::run(&sc, None)?,
    };
    drop(sink);
    let recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.multibody.record, &c.quarter_car.record])
        .collect();
    write_files(&a.out, &format!("{}: multibody vs 2-DOF", sc.name), &recs)?;
    if a.out.json {
        super::print_json(&output::compare::json(&cmp));
    } else {
        say_part!("{}", output::compare::report(&sc.name, &cmp));
    }
    super::finish(sink_err)
}

/// A car that handles against its bicycle models, case by case (the cases in parallel).
fn handling(a: &Args, sc: &Scene) -> Result<ExitCode> {
    use rayon::prelude::*;
    let cmp: Vec<wishbone::experiment::handling::HandlingComparison> = sc
        .cases
        .par_iter()
        .map(wishbone::experiment::handling::compare)
        .collect::<Result<_>>()?;
    let recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.car.record, &c.plain.record, &c.with_roll.record])
        .collect();
    write_files(
        &a.out,
        &format!("{}: the car vs its bicycle models", sc.name),
        &recs,
    )?;
    if a.out.json {
        super::print_json(&output::handling::json(&cmp));
    } else {
        say_part!("{}", output::handling::report(&sc.name, &cmp));
    }
    Ok(ExitCode::SUCCESS)
}

fn car_report(a: &Args, sc: &Scene, cmp: &[compare::CarComparison]) -> Result<()> {
    let recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.multibody.record, &c.full_car.record])
        .collect();
    write_files(
        &a.out,
        &format!("{}: multibody car vs 7-DOF", sc.name),
        &recs,
    )?;
    if a.out.json {
        super::print_json(&output::compare::car_json(cmp));
    } else {
        say_part!("{}", output::compare::car_report(&sc.name, cmp));
    }
    Ok(())
}

/// Both models' records as tidy CSV (column `model`) and as a plot of the preferred panels
/// (as for simulate: road, body, acceleration, deflection, tyre, actuator), when asked for.
fn write_files(out: &OutputArgs, title: &str, recs: &[&wishbone::record::Record]) -> Result<()> {
    if let Some(p) = &out.csv {
        output::csv::write(p, recs)?;
    }
    if let Some(p) = &out.plot {
        let sigs = output::plot::choose_signals(recs, &[]);
        output::plot::time_series(p, title, recs, &sigs)?;
    }
    Ok(())
}
