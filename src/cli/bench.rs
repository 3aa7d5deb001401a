//! `wishbone bench`: built-in benchmarks of every plant (runs from an installed binary).

use std::process::ExitCode;

use wishbone::experiment::{bench, simulate};
use wishbone::output::rerun::{Sink, Target, VISUAL_DT};
use wishbone::scene::ModelSpec;
use wishbone::{Error, Result};

/// Built-in benchmarks of every plant.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  wishbone bench --reps 3 --json")]
pub struct Args {
    /// Print JSON keyed by plant name.
    #[arg(long)]
    json: bool,
    /// Repetitions per benchmark (best is kept).
    #[arg(long, default_value_t = 5)]
    reps: usize,
    /// Only the design benchmarks (sensitivity table, a hardpoint study), not the plants.
    #[arg(long)]
    design_only: bool,
    /// Only `compare` and `compare --explain` on seed 002's scene (built in).
    #[arg(long, conflicts_with = "design_only")]
    explain_only: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let explain = bench::explain(a.reps.clamp(1, 3))?;
    if a.explain_only {
        if a.json {
            super::print_json(&serde_json::json!({ "explain": explain }));
        } else {
            print_explain(&explain);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let design = bench::design(a.reps.max(1))?;
    if a.design_only {
        if a.json {
            super::print_json(&serde_json::json!({ "design": design }));
        } else {
            print_design(&design);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let mut res = bench::run(a.reps.max(1))?;
    // Recording overhead: 100 Hz frames of the multibody logged to an .rrd.
    let dir = tempfile::tempdir().map_err(|e| Error::usage(e.to_string()))?;
    res.push(bench::recording_overhead(|case| {
        let sink = Sink::open("wishbone", &Target::Save(dir.path().join("b.rrd")))?;
        let r = simulate::run_case_with_frames(case, Some(VISUAL_DT))?;
        if let ModelSpec::Multibody(m) = &case.model {
            sink.mechanism("bench", &m.mechanism, std::path::Path::new("."))?;
        }
        sink.frames("bench", &r.frames)?;
        sink.plots("bench", &r.record)
    })?);
    // MuJoCo on the same corner and the same car in this run, for the ratios (skipped
    // without it): the car rows against the car, the corner rows against the corner.
    let engines = [
        ("mujoco_corner", bench::mujoco_corner(a.reps.min(3))?),
        ("mujoco_full_car", bench::mujoco_full_car(a.reps.min(2))?),
    ];
    let mut ratios: Vec<(String, &str, f64)> = Vec::new();
    for r in res
        .iter()
        .filter(|r| r.name.starts_with("multibody_") && r.name != "multibody_recorded_rrd")
    {
        let against = if r.name.starts_with("multibody_full_car") {
            "mujoco_full_car"
        } else {
            "mujoco_corner"
        };
        if let Some((_, Ok(m))) = engines.iter().find(|(n, _)| *n == against) {
            ratios.push((r.name.clone(), against, r.steps_per_s / m.steps_per_s));
        }
    }
    for (name, e) in engines {
        match e {
            Ok(m) => res.push(m),
            Err(why) => eprintln!("bench: {name} skipped: {why}"),
        }
    }
    if a.json {
        let mut m: serde_json::Map<String, serde_json::Value> = res
            .iter()
            .map(|r| (r.name.clone(), serde_json::to_value(r).unwrap_or_default()))
            .collect();
        let r: serde_json::Map<String, serde_json::Value> = ratios
            .iter()
            .map(|(k, _, v)| (k.clone(), serde_json::json!(v)))
            .collect();
        m.insert("ratio_to_mujoco".into(), r.into());
        m.insert(
            "design".into(),
            serde_json::to_value(&design).unwrap_or_default(),
        );
        m.insert(
            "explain".into(),
            serde_json::to_value(&explain).unwrap_or_default(),
        );
        super::print_json(&m.into());
        return Ok(ExitCode::SUCCESS);
    }
    say!(
        "{:<26} {:>14} {:>12} {:>14} {:>10}",
        "plant",
        "steps_per_s",
        "run_10s_us",
        "s_per_sim_s",
        "ratio"
    );
    for r in &res {
        say!(
            "{:<26} {:>14.0} {:>12.1} {:>14.3e} {:>10.2}",
            r.name,
            r.steps_per_s,
            r.run_10s_s * 1e6,
            r.s_per_sim_s,
            r.ratio_to_quarter_car_rk4
        );
    }
    for (name, against, ratio) in &ratios {
        say!("{name} / {against} steps per second: {ratio:.3}");
    }
    print_design(&design);
    print_explain(&explain);
    Ok(ExitCode::SUCCESS)
}

fn print_explain(e: &[bench::ExplainBench]) {
    say!("{:<28} {:>12} {:>10}", "explain", "seconds", "ratio");
    for r in e {
        say!(
            "{:<28} {:>12.3} {:>10.2}",
            r.name,
            r.seconds,
            r.ratio_to_compare
        );
    }
}

fn print_design(d: &[bench::DesignBench]) {
    say!("{:<28} {:>12} {:>10}  what", "design", "seconds", "ratio");
    for r in d {
        say!(
            "{:<28} {:>12.4} {:>10.2}  {}",
            r.name,
            r.seconds,
            r.ratio_to_kinematics_sweep,
            r.detail
        );
    }
}
