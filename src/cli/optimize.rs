//! `wishbone optimize`: the GA over a scene's passive parameters at each speed.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{optimize, simulate};
use wishbone::output;
use wishbone::record::Record;
use wishbone::scene::Scene;
use wishbone::{Error, Result};

use super::{OutputArgs, SetArgs};

/// Optimise passive parameters with a genetic algorithm at each speed of [optimize].
///
/// Every case of the scene is optimised (or the one given by --case); a table (and JSON)
/// against the baseline and a convergence plot. JSON is keyed by speed for one case, by case
/// and then speed for several. Failed evaluations are counted; more than half failing is an
/// error.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone optimize scenes/seed000_optimize.toml --population 50 --generations 100 --plot ga.png\n  wishbone optimize scenes/seed000_optimize.toml --population 20 --generations 10 --csv out/ga.csv"
)]
pub struct Args {
    /// Scene file (TOML) with an [optimize] table.
    scene: PathBuf,
    /// Optimise only this case (default: every case of the scene).
    #[arg(long)]
    case: Option<String>,
    /// Individuals per generation.
    #[arg(long, default_value_t = 50)]
    population: usize,
    /// Generations.
    #[arg(long, default_value_t = 100)]
    generations: usize,
    /// Random seed (results are identical for a seed, whatever the thread count).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    set: SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if a.population < 2 {
        return Err(Error::usage(format!(
            "--population {}: at least 2",
            a.population
        )));
    }
    if a.generations < 1 {
        return Err(Error::usage("--generations: at least 1"));
    }
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    super::check_outputs(a.out.csv.iter().chain(a.out.plot.iter()), a.out.json)?;
    let params = wishbone::ga::Params {
        population: a.population,
        generations: a.generations,
        seed: a.seed,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let res = optimize::run(
        &sc,
        &a.set.sets,
        a.case.as_deref(),
        &params,
        super::progress(),
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let several = res.iter().any(|r| r.case != res[0].case);
    let label = |r: &optimize::SpeedResult| {
        if several {
            format!("{} {} km/h", r.case, r.speed_kmh)
        } else {
            format!("{} km/h", r.speed_kmh)
        }
    };
    if let Some(p) = &a.out.csv {
        // One row per case and speed: the objective before and after, the limits' values at
        // the best point and the best parameters.
        let mut header: Vec<String> = [
            "case",
            "speed_kmh",
            "baseline_objective",
            "best_objective",
            "best_peak_susp_defl_m",
            "best_dyn_tire_ratio",
            "evaluations",
            "failed_evaluations",
        ]
        .map(String::from)
        .to_vec();
        for (k, _) in res.first().map(|r| r.best.as_slice()).unwrap_or(&[]) {
            header.push(k.clone());
        }
        let rows: Vec<Vec<String>> = res
            .iter()
            .map(|r| {
                let mut row = vec![
                    r.case.clone(),
                    r.speed_kmh.to_string(),
                    r.baseline_objective.to_string(),
                    r.best_objective.to_string(),
                    r.best_peak_susp_defl_m.to_string(),
                    r.best_dyn_tire_ratio.to_string(),
                    r.evaluations.to_string(),
                    r.failed_evaluations.to_string(),
                ];
                row.extend(r.best.iter().map(|(_, v)| v.to_string()));
                row
            })
            .collect();
        output::csv::write_table(p, &header, &rows)?;
    }
    if let Some(p) = &a.out.plot {
        // The GA's cost is the objective, raised by the limits' penalty where one is missed.
        let cost = format!(
            "best {}",
            sc.optimize
                .as_ref()
                .map_or("cost", |o| o.objective.as_str())
        );
        let recs: Vec<Record> = res
            .iter()
            .map(|r| {
                let mut rec = Record::new(&label(r), "ga", vec![cost.clone()]);
                for (g, c) in r.history.iter().enumerate() {
                    rec.push(g as f64, &[*c]);
                }
                rec
            })
            .collect();
        let refs: Vec<&Record> = recs.iter().collect();
        output::plot::series(
            p,
            &format!("{}: GA convergence", sc.name),
            "generation",
            &refs,
            std::slice::from_ref(&cost),
        )?;
    }
    if a.out.json {
        super::print_json(&json(&res, several));
        return verdict(&res);
    }
    say!(
        "{}: population {} × {} generations, seed {}, {:.1} s wall",
        sc.name,
        a.population,
        a.generations,
        a.seed,
        wall
    );
    for r in &res {
        say!(
            "\n{}: objective {:.4} → {:.4} ({:+.1} %), peak deflection {:.4} m, dynamic tyre load ratio {:.3}",
            label(r),
            r.baseline_objective,
            r.best_objective,
            100.0 * (r.best_objective / r.baseline_objective - 1.0),
            r.best_peak_susp_defl_m,
            r.best_dyn_tire_ratio
        );
        if r.failed_evaluations > 0 {
            say!(
                "  {} of {} evaluations failed (cost ∞); the first: {}",
                r.failed_evaluations,
                r.evaluations,
                r.first_failure.as_deref().unwrap_or("?")
            );
        }
        for (k, v) in &r.best {
            say!("  {k:<28} {}", output::fmt_num(*v, 5));
        }
        for c in &r.constraints {
            say!("  limit {}", c.describe());
        }
        if !r.improved() {
            say!("  the best point found is no better than the scene's own values");
        }
    }
    verdict(&res)
}

/// Exit 0 when every limit holds at each best point, else exit 1 naming what misses.
fn verdict(res: &[optimize::SpeedResult]) -> Result<ExitCode> {
    let missed: Vec<String> = res
        .iter()
        .filter_map(|r| {
            wishbone::experiment::constraint::misses(&r.constraints)
                .map(|m| format!("case {} at {} km/h: {m}", r.case, r.speed_kmh))
        })
        .collect();
    if missed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(wishbone::Error::Expectation(format!(
            "no point found within the limits: {}",
            missed.join("; ")
        )))
    }
}

fn json(res: &[optimize::SpeedResult], several: bool) -> serde_json::Value {
    use serde_json::{json, Map, Value};
    let one = |r: &optimize::SpeedResult| -> Value {
        let best: Map<String, Value> = r.best.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
        json!({
            "baseline_objective": r.baseline_objective,
            "best_objective": r.best_objective,
            "best": best,
            "best_peak_susp_defl_m": r.best_peak_susp_defl_m,
            "best_dyn_tire_ratio": r.best_dyn_tire_ratio,
            "evaluations": r.evaluations,
            "failed_evaluations": r.failed_evaluations,
            "constraints": r.constraints,
            "feasible": r.feasible(),
            "improved": r.improved(),
        })
    };
    let mut top = Map::new();
    for r in res {
        let speed = format!("{}", r.speed_kmh);
        if several {
            let entry = top
                .entry(r.case.clone())
                .or_insert_with(|| Value::Object(Map::new()));
            if let Value::Object(m) = entry {
                m.insert(speed, one(r));
            }
        } else {
            top.insert(speed, one(r));
        }
    }
    top.into()
}
