//! `wishbone tune`: PID gains by Nelder–Mead within deflection and force limits.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{simulate, tune};
use wishbone::output;
use wishbone::scene::Scene;
use wishbone::Result;

use super::{OutputArgs, SetArgs};

/// Tune a case's PID gains to minimise body acceleration within limits; print before and after.
/// `--csv` and `--plot` hold the case's runs passive, at the starting gains and tuned.
///
/// The deflection limit holds at every corner of a half or full car; a model that reports no
/// suspension deflection is refused. The wheel's hop (RMS dynamic tyre load) is held to the
/// passive case's by default, and a tuned case whose wheel hops more than passive is flagged.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone tune scenes/seed002_wishbone_bump.toml --case active --max-force 500 --max-defl 0.1\n  wishbone tune scenes/seed002_wishbone_bump.toml --case active --on-equivalent --csv out/tune.csv --plot out/tune.png"
)]
pub struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Case to tune (default: the first with a controller, else the first).
    #[arg(long)]
    case: Option<String>,
    /// rms_body_az_mps2, wk_rms_body_az_mps2 or rms_dyn_tire_force_n (the wheel's hop: the
    /// largest corner's RMS dynamic tyre load).
    #[arg(long, default_value = "rms_body_az_mps2")]
    objective: String,
    /// Largest suspension deflection allowed at any corner, m.
    #[arg(long, default_value_t = 0.1)]
    max_defl: f64,
    /// Actuator force limit, N.
    #[arg(long, default_value_t = 1000.0)]
    max_force: f64,
    /// Nelder–Mead iterations.
    #[arg(long, default_value_t = 60)]
    iterations: u64,
    /// Tune a multibody case on its equivalent 2-DOF (fast), then verify on the multibody.
    #[arg(long, conflicts_with = "on_linearised")]
    on_equivalent: bool,
    /// Tune a multibody case on its exact linearisation (fast; the coupling mass and tyre
    /// geometry the 2-DOF lacks held), then verify on the multibody.
    #[arg(long)]
    on_linearised: bool,
    /// The wheel's hop allowed: the largest RMS dynamic tyre load as a multiple of the passive
    /// case's (default 1: road holding no worse than passive), or `none`.
    #[arg(long, default_value = "1", value_parser = wheel_hop)]
    max_wheel_hop: WheelHop,
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    set: SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    super::check_outputs(a.out.csv.iter().chain(a.out.plot.iter()), a.out.json)?;
    let goal = tune::Goal {
        objective: a.objective,
        max_defl_m: a.max_defl,
        max_force_n: a.max_force,
        max_iters: a.iterations,
        on_equivalent: a.on_equivalent,
        on_linearised: a.on_linearised,
        max_wheel_hop: a.max_wheel_hop.0,
    };
    let r = tune::run_scene(&sc, a.case.as_deref(), &goal)?;
    if a.out.csv.is_some() || a.out.plot.is_some() {
        let runs = tune::runs(&sc, &r, &goal)?;
        let recs: Vec<&wishbone::record::Record> = runs.iter().map(|c| &c.record).collect();
        if let Some(p) = &a.out.csv {
            output::csv::write(p, &recs)?;
        }
        if let Some(p) = &a.out.plot {
            let sigs = output::plot::choose_signals(&recs, &[]);
            output::plot::time_series(
                p,
                &format!("{}: tuned '{}'", sc.name, r.case),
                &recs,
                &sigs,
            )?;
        }
    }
    if a.out.json {
        super::print_json(&serde_json::to_value(&r).unwrap_or_default());
        return verdict(&r);
    }
    say!(
        "{}: case '{}', minimising {} with |F| <= {} N and deflection <= {} m",
        sc.name,
        r.case,
        goal.objective,
        goal.max_force_n,
        goal.max_defl_m
    );
    let (p, b, t) = (r.passive.as_ref(), &r.before, &r.after);
    let row = |k: &str, f: fn(&tune::Outcome) -> f64, passive: Option<f64>| {
        (
            k.to_string(),
            vec![passive.or(p.map(f)), Some(f(b)), Some(f(t))],
        )
    };
    let zero = p.map(|_| 0.0);
    let rows = vec![
        row("kp", |o| o.kp, zero),
        row("ki", |o| o.ki, zero),
        row("kd", |o| o.kd, zero),
        row(&goal.objective, |o| o.objective, None),
        row("peak_susp_defl_m", |o| o.peak_susp_defl_m, None),
        row("peak_actuator_force_n", |o| o.peak_actuator_force_n, None),
        row("rms_dyn_tire_force_n", |o| o.rms_dyn_tire_force_n, None),
        row("rms_susp_defl_m", |o| o.rms_susp_defl_m, None),
    ];
    say_part!(
        "{}",
        output::table::render(&["passive".into(), "before".into(), "tuned".into()], &rows)
    );
    if let Some(p) = p {
        say!(
            "tuned / passive {}: {:.3}",
            goal.objective,
            t.objective / p.objective
        );
    }
    for c in &r.constraints {
        say!("limit {}", c.describe());
    }
    if let (true, Some(p)) = (r.wheel_hop_grew, p) {
        say!(
            "FLAG: the tuned gains' wheel hops more than passive's: RMS dynamic tyre load {} N against {} N (body comfort bought with road holding)",
            output::fmt_num(t.rms_dyn_tire_force_n, 4),
            output::fmt_num(p.rms_dyn_tire_force_n, 4)
        );
    }
    if !r.improved {
        say!(
            "the tuned gains are no better than the starting ones ({} {} against {})",
            goal.objective,
            output::fmt_num(t.objective, 5),
            output::fmt_num(b.objective, 5)
        );
    }
    verdict(&r)
}

/// `--max-wheel-hop`: a multiple above zero, or `none`.
#[derive(Debug, Clone, Copy)]
pub struct WheelHop(Option<f64>);

fn wheel_hop(s: &str) -> std::result::Result<WheelHop, String> {
    if s == "none" {
        return Ok(WheelHop(None));
    }
    match s.parse::<f64>() {
        Ok(k) if k.is_finite() && k > 0.0 => Ok(WheelHop(Some(k))),
        _ => Err(format!(
            "{s}: a multiple above zero of the passive case's RMS dynamic tyre load, or none"
        )),
    }
}

/// Exit 0 when every limit holds at the tuned gains, else exit 1 naming what misses.
fn verdict(r: &tune::Report) -> Result<ExitCode> {
    match wishbone::experiment::constraint::misses(&r.constraints) {
        None => Ok(ExitCode::SUCCESS),
        Some(m) => Err(wishbone::Error::Expectation(format!(
            "case '{}': no gains found within the limits (best found: kp {}, ki {}, kd {}): {m}",
            r.case,
            output::fmt_num(r.after.kp, 4),
            output::fmt_num(r.after.ki, 4),
            output::fmt_num(r.after.kd, 4)
        ))),
    }
}
