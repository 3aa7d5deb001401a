//! `wishbone bench`: built-in benchmarks of every plant (runs from an installed binary).

use std::process::ExitCode;

use wishbone::experiment::{bench, simulate};
use wishbone::output::rerun::{Sink, Target, VISUAL_DT};
use wishbone::scene::ModelSpec;
use wishbone::{Error, Result};

/// Built-in benchmarks of every plant.
#[derive(clap::Args)]
#[command(
    after_help = "Examples (the whole bench, `wishbone bench`, takes minutes):\n  wishbone bench --design-only --json\n  wishbone bench --bushings-only --reps 1"
)]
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
    /// Only the bushings' benchmarks (the K&C rig, the bushed corner against the rigid one).
    #[arg(long)]
    bushings_only: bool,
    /// Only the FMU rows: the corner as an FMU steps it (in process and through the FMI 3.0
    /// functions of the built library) against the library loop's step in this run.
    #[arg(long, conflicts_with = "design_only")]
    fmu_only: bool,
    /// Only `compare` and `compare --explain` on seed 002's scene (built in).
    #[arg(long, conflicts_with = "design_only")]
    explain_only: bool,
    /// Only the work-precision studies of the corner and the car: each accuracy level at
    /// several steps, and MuJoCo's Euler, implicitfast and RK4 (when it is installed), error
    /// against each engine's converged answer against simulated seconds per wall second, and
    /// the two compared at equal error (the corner's wheel travel; the car's largest of heave
    /// and the tyre forces). The JSON is the corner's study with the car's in its `car` field.
    #[arg(long, conflicts_with_all = ["design_only", "bushings_only", "fmu_only", "explain_only"])]
    work_precision: bool,
    /// With --work-precision: the log-log PNG of error against cost here.
    #[arg(long, value_name = "FILE.png", requires = "work_precision")]
    plot: Option<std::path::PathBuf>,
    /// With --work-precision: simulated seconds of every run (the post steps at 1 s).
    #[arg(long, default_value_t = 3.0, requires = "work_precision")]
    duration: f64,
    /// With --work-precision: which study (`car`: the car's alone, its JSON at the top).
    #[arg(long, value_enum, default_value = "both", requires = "work_precision")]
    study: Study,
}

/// The work-precision studies to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Study {
    Corner,
    Car,
    Both,
}

/// The FMU rows: the corner stepped as an FMU steps it, in process and through the built
/// library's FMI 3.0 functions, each against the library loop's step of the same corner at the
/// same level, the three measured in turn `reps` times (at most 5; best of each) so that the
/// machine's load falls on all alike. Returns the library loop's step (s) and the rows.
fn fmu_rows(reps: usize) -> Result<(f64, Vec<bench::BenchResult>)> {
    let lib = super::fmu::find_library();
    if lib.is_none() {
        eprintln!(
            "bench: fmu_corner_reference skipped: no {} beside wishbone (cargo build --release)",
            super::fmu::LIBRARY
        );
    }
    let (mut step, mut rows): (f64, Vec<bench::BenchResult>) = (f64::INFINITY, Vec::new());
    for _ in 0..reps.clamp(1, 5) {
        step = step.min(bench::library_step_s(1)?);
        let mut these = vec![bench::cosim_corner(1, 1.0)?];
        if let Some(l) = &lib {
            these.push(super::fmu::bench_library(l, 1, 1.0)?);
        }
        for r in these {
            match rows.iter_mut().find(|x| x.name == r.name) {
                Some(x) if x.run_10s_s <= r.run_10s_s => {}
                Some(x) => *x = r,
                None => rows.push(r),
            }
        }
    }
    // The ratio column is the quarter car's (set by the whole bench); the ratio to the
    // library loop is the rows' own (`ratio_to_library_step`).
    for r in &mut rows {
        r.ratio_to_quarter_car_rk4 = f64::NAN;
    }
    Ok((step, rows))
}

/// Each FMU row's time per step against the library loop's `step` (s).
fn library_ratios(step: f64, rows: &[bench::BenchResult]) -> Vec<(String, f64)> {
    rows.iter()
        .map(|r| (r.name.clone(), (1.0 / r.steps_per_s) / step))
        .collect()
}

pub fn run(a: Args) -> Result<ExitCode> {
    if a.work_precision {
        return work_precision(&a);
    }
    if a.fmu_only {
        let (step, rows) = fmu_rows(a.reps)?;
        if a.json {
            let mut m = serde_json::Map::new();
            m.insert("multibody_reference_step_s".into(), serde_json::json!(step));
            for r in &rows {
                m.insert(r.name.clone(), serde_json::to_value(r).unwrap_or_default());
            }
            let f: serde_json::Map<String, serde_json::Value> = library_ratios(step, &rows)
                .into_iter()
                .map(|(k, v)| (k, serde_json::json!(v)))
                .collect();
            m.insert("ratio_to_library_step".into(), f.into());
            super::print_json(&m.into());
        } else {
            say!(
                "multibody_reference (the library loop): {:.2} us per step",
                step * 1e6
            );
            for (r, (_, ratio)) in rows.iter().zip(library_ratios(step, &rows)) {
                say!(
                    "{}: {:.2} us per step, {ratio:.3}× the library loop's (goal ≤ 1.1)",
                    r.name,
                    1e6 / r.steps_per_s,
                );
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.bushings_only {
        let bushings = bench::bushings(a.reps.max(1))?;
        if a.json {
            super::print_json(&serde_json::json!({ "bushings": bushings }));
        } else {
            print_bushings(&bushings);
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.explain_only {
        let explain = bench::explain(a.reps.clamp(1, 3))?;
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
    let bushings = bench::bushings(a.reps.max(1))?;
    let explain = bench::explain(a.reps.clamp(1, 3))?;
    let mut res = bench::run(a.reps.max(1))?;
    // The corner as an FMU steps it, against the library loop's step of the same corner at the
    // same level measured beside it: the co-simulation core in process, and the FMU library
    // through its FMI 3.0 functions (when it is built: cargo build --release).
    let (step, mut fmu_rows) = fmu_rows(a.reps.min(3))?;
    let base = res.first().map_or(f64::NAN, |b| b.run_10s_s);
    for r in &mut fmu_rows {
        r.ratio_to_quarter_car_rk4 = r.run_10s_s / base;
    }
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
    let fmu_ratios = library_ratios(step, &fmu_rows);
    res.extend(fmu_rows);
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
        let f: serde_json::Map<String, serde_json::Value> = fmu_ratios
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::json!(v)))
            .collect();
        m.insert("ratio_to_library_step".into(), f.into());
        m.insert(
            "design".into(),
            serde_json::to_value(&design).unwrap_or_default(),
        );
        m.insert(
            "bushings".into(),
            serde_json::to_value(&bushings).unwrap_or_default(),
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
    for (name, ratio) in &fmu_ratios {
        say!("{name} / multibody_reference time per step: {ratio:.3} (goal ≤ 1.1)");
    }
    print_design(&design);
    print_bushings(&bushings);
    print_explain(&explain);
    Ok(ExitCode::SUCCESS)
}

/// `bench --work-precision`.
fn work_precision(a: &Args) -> Result<ExitCode> {
    use wishbone::experiment::work_precision as wp;
    if !(a.duration.is_finite() && a.duration > 1.0) {
        return Err(Error::usage(format!(
            "--duration {}: must be longer than 1 s (the post steps at 1 s)",
            a.duration
        )));
    }
    let set = wp::Settings {
        duration_s: a.duration,
        reps: a.reps.clamp(1, 5),
        ..wp::Settings::default()
    };
    let car = (a.study != Study::Corner)
        .then(|| {
            let set = wp::Settings {
                duration_s: a.duration,
                reps: a.reps.clamp(1, 5),
                ..wishbone::experiment::work_precision_car::settings()
            };
            wishbone::experiment::work_precision_car::run(&set, |what| {
                note!("work-precision, car: {what}")
            })
        })
        .transpose()?;
    let r = match (a.study, car) {
        (Study::Car, Some(car)) => car,
        (_, car) => {
            let mut r = wp::run(&set, |what| note!("work-precision: {what}"))?;
            r.car = car.map(Box::new);
            r
        }
    };
    if let Some(why) = &r.mujoco_skipped {
        eprintln!("bench: the MuJoCo rows skipped: {why}");
    }
    if let Some(p) = &a.plot {
        wishbone::output::work_precision::plot(p, &r)?;
    }
    if a.json {
        super::print_json(&serde_json::to_value(&r).unwrap_or_default());
    } else {
        say_part!("{}", wishbone::output::work_precision::table(&r));
    }
    Ok(ExitCode::SUCCESS)
}

fn print_bushings(b: &[bench::BushingBench]) {
    say!(
        "{:<28} {:>12} {:>8} {:>10}  what",
        "bushings",
        "value",
        "unit",
        "to rigid"
    );
    for r in b {
        say!(
            "{:<28} {:>12.4} {:>8} {:>10.3}  {}",
            r.name,
            r.value,
            r.unit,
            r.ratio_to_rigid,
            r.detail
        );
    }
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
