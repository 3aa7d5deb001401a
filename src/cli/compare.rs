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
/// kinetic energy, rates through the motion ratio with the preload, gravity and tyre-load
/// terms); `--explain` walks the ladder from the one to the other.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone compare scenes/seed002_wishbone_bump.toml --plot cmp.png --csv cmp.csv\n  wishbone compare scenes/seed002_wishbone_bump.toml --explain ladder.png"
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
    /// Explain the gap: a ladder of models from the multibody down to the lumped one, one
    /// effect taken out per rung (kinematic nonlinearity, tyre lift-off, stops, element laws,
    /// the tyre's contact point, the coupling mass), each rung's NRMSE against the multibody
    /// and its share of the whole gap, with the modes of each; in the table, the JSON (under
    /// `explain`), the CSV (every rung, column `model`) and the recording's NRMSE panel; with a
    /// file name, a PNG of the ladder too.
    #[arg(long, num_args = 0..=1, value_name = "LADDER.png")]
    explain: Option<Option<PathBuf>>,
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
        let explain = |cmp: &[compare::CarComparison]| match a.explain {
            None => Ok(None),
            Some(_) => wishbone::experiment::explain::car(cmp, &sc.cases).map(Some),
        };
        let (cmp, ladders) = match &sink {
            Some(s) => {
                let (mb, fc) = s.comparison_before(&sc)?;
                let cmp = compare::run_car(&sc, Some(visual_dt(&sc)), Some((&mb, &fc)))?;
                for (c, r) in sc.cases.iter().zip(&cmp) {
                    s.road_strips(c, &c.name, &r.multibody.frames)?;
                }
                let ladders = explain(&cmp)?;
                let appendix = ladders
                    .as_deref()
                    .map(output::explain::markdown)
                    .unwrap_or_default();
                s.car_comparison_after(&cmp, &appendix)?;
                (cmp, ladders)
            }
            None => {
                let cmp = compare::run_car(&sc, None, None)?;
                let ladders = explain(&cmp)?;
                (cmp, ladders)
            }
        };
        drop(sink);
        car_report(&a, &sc, &cmp, ladders.as_deref())?;
        return super::finish(sink_err);
    }
    // With a viewer, both models stream into it while they run.
    let (cmp, ladders) = match &sink {
        Some(s) => {
            let (mb, qc) = s.comparison_before(&sc)?;
            let cmp = compare::run_live(&sc, Some(visual_dt(&sc)), Some((&mb, &qc)))?;
            for (c, r) in sc.cases.iter().zip(&cmp) {
                s.road_strips(c, &c.name, &r.multibody.frames)?;
            }
            let ladders = ladders(&a, &sc, &cmp)?;
            let appendix = ladders
                .as_deref()
                .map(output::explain::markdown)
                .unwrap_or_default();
            s.comparison_after(&cmp, &appendix)?;
            (cmp, ladders)
        }
        None => {
            let cmp = compare::run(&sc, None)?;
            let ladders = ladders(&a, &sc, &cmp)?;
            (cmp, ladders)
        }
    };
    drop(sink);
    let mut recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.multibody.record, &c.quarter_car.record])
        .collect();
    if let Some(ls) = &ladders {
        // Every rung in the CSV (the classic 2-DOF is the quarter car already there).
        recs = cmp.iter().map(|c| &c.multibody.record).collect();
        for l in ls {
            recs.extend(l.rungs.iter().map(|r| &r.result.record));
        }
    }
    let plot_recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.multibody.record, &c.quarter_car.record])
        .collect();
    if let Some(p) = &a.out.csv {
        output::csv::write(p, &recs)?;
    }
    write_plot(
        &a.out,
        &format!("{}: multibody vs 2-DOF", sc.name),
        &plot_recs,
    )?;
    if let (Some(ls), Some(Some(p))) = (&ladders, &a.explain) {
        output::explain::plot(
            p,
            &format!("{}: why the multibody and its 2-DOF part", sc.name),
            ls,
        )?;
    }
    if a.out.json {
        let mut v = output::compare::json(&cmp);
        if let (Some(ls), Some(o)) = (&ladders, v.as_object_mut()) {
            o.insert("explain".into(), output::explain::json(ls));
        }
        super::print_json(&v);
    } else {
        say_part!("{}", output::compare::report(&sc.name, &cmp));
        if let Some(ls) = &ladders {
            say_part!("{}", output::explain::report(ls));
        }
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
    if let Some(p) = &a.out.csv {
        output::csv::write(p, &recs)?;
    }
    write_plot(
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

/// The ladders of `compare --explain`, when asked for.
fn ladders(
    a: &Args,
    sc: &Scene,
    cmp: &[compare::CaseComparison],
) -> Result<Option<Vec<wishbone::experiment::explain::Ladder>>> {
    match a.explain {
        None => Ok(None),
        Some(_) => Ok(Some(wishbone::experiment::explain::corner(cmp, &sc.cases)?)),
    }
}

fn car_report(
    a: &Args,
    sc: &Scene,
    cmp: &[compare::CarComparison],
    ladders: Option<&[wishbone::experiment::explain::Ladder]>,
) -> Result<()> {
    let recs: Vec<&wishbone::record::Record> = cmp
        .iter()
        .flat_map(|c| [&c.multibody.record, &c.full_car.record])
        .collect();
    let mut csv = recs.clone();
    if let Some(ls) = ladders {
        // The car's own linear response beside the two (the 7-DOF under its own names).
        for l in ls {
            csv.extend(
                l.rungs
                    .iter()
                    .filter(|r| r.key != "seven_dof")
                    .map(|r| &r.result.record),
            );
        }
    }
    if let Some(p) = &a.out.csv {
        output::csv::write(p, &csv)?;
    }
    write_plot(
        &a.out,
        &format!("{}: multibody car vs 7-DOF", sc.name),
        &recs,
    )?;
    if let (Some(ls), Some(Some(p))) = (ladders, &a.explain) {
        output::explain::plot(
            p,
            &format!("{}: why the multibody car and its 7-DOF part", sc.name),
            ls,
        )?;
    }
    if a.out.json {
        let mut v = output::compare::car_json(cmp);
        if let (Some(ls), Some(o)) = (ladders, v.as_object_mut()) {
            o.insert("explain".into(), output::explain::json(ls));
        }
        super::print_json(&v);
    } else {
        say_part!("{}", output::compare::car_report(&sc.name, cmp));
        if let Some(ls) = ladders {
            say_part!("{}", output::explain::report(ls));
        }
    }
    Ok(())
}

/// Both models' records as a plot of the preferred panels (as for simulate: road, body,
/// acceleration, deflection, tyre, actuator), when asked for.
fn write_plot(out: &OutputArgs, title: &str, recs: &[&wishbone::record::Record]) -> Result<()> {
    if let Some(p) = &out.plot {
        let sigs = output::plot::choose_signals(recs, &[]);
        output::plot::time_series(p, title, recs, &sigs)?;
    }
    Ok(())
}
