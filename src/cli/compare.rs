//! `wishbone compare`: the multibody against the 2-DOF derived from it, case by case.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{compare, simulate};
use wishbone::output::{self, rerun_sink::VISUAL_DT};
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

/// The metrics shown side by side.
const KEYS: [&str; 6] = [
    "peak_body_az_mps2",
    "rms_body_az_mps2",
    "peak_susp_defl_m",
    "settling_time_s",
    "mode1_freq_hz",
    "mode2_freq_hz",
];

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    a.out.check(&a.view)?;
    let (sink, sink_err) = a.view.open()?;
    if sc
        .cases
        .iter()
        .any(|c| matches!(c.model, wishbone::scene::ModelSpec::Car(_)))
    {
        let cmp = match &sink {
            Some(s) => {
                let (mb, fc) = s.comparison_before(&sc)?;
                let cmp = compare::run_car(&sc, Some(VISUAL_DT), Some((&mb, &fc)))?;
                for (c, r) in sc.cases.iter().zip(&cmp) {
                    s.road_strips(c, &c.name, &r.multibody.frames)?;
                }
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
            let cmp = compare::run_live(&sc, Some(VISUAL_DT), Some((&mb, &qc)))?;
            for (c, r) in sc.cases.iter().zip(&cmp) {
                s.road_strips(c, &c.name, &r.multibody.frames)?;
            }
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
        super::print_json(&json(&cmp));
    } else {
        say!(
            "{}: multibody against the equivalent 2-DOF of each case",
            sc.name
        );
        for c in &cmp {
            let eq = &c.equivalent;
            say!(
                "\ncase {}: equivalent 2-DOF from the URDF: m_s {:.2} kg, m_u {:.2} kg (coupling {:.2} kg), k_eq {:.1} N/m (k·MR² {:.1} with preload and gravity terms), c_eq {:.2} N·s/m, k_t {:.1} N/m, c_t {:.2} N·s/m, motion ratio {:.4}",
                c.multibody.record.case,
                eq.sprung_mass_kg,
                eq.unsprung_mass_kg,
                eq.coupling_mass_kg,
                eq.effective_wheel_rate_n_per_m,
                eq.wheel_rate_n_per_m,
                eq.wheel_damping_ns_per_m,
                eq.tire_n_per_m,
                eq.tire_damping_ns_per_m,
                eq.motion_ratio
            );
            for n in &eq.notes {
                say!("  2-DOF: {n}");
            }
            say!(
                "NRMSE body_az {:.2} %, body_z {:.2} %; largest body-acceleration gap {:.4} m/s² at t = {:.3} s",
                100.0 * c.nrmse_body_az,
                100.0 * c.nrmse_body_z,
                c.worst_gap_mps2,
                c.worst_time_s
            );
            say_part!(
                "{}",
                side_by_side(
                    &KEYS,
                    [&c.multibody, &c.quarter_car],
                    ["multibody", "quarter_car"]
                )
            );
        }
    }
    super::finish(sink_err)
}

fn json(cmp: &[compare::CaseComparison]) -> serde_json::Value {
    use serde_json::{json, Map, Value};
    let mut top = Map::new();
    let eqs: Vec<Value> = cmp
        .iter()
        .map(|c| serde_json::to_value(&c.equivalent).unwrap_or_default())
        .collect();
    if eqs.windows(2).all(|w| w[0] == w[1]) {
        if let Some(e) = eqs.first() {
            top.insert("equivalent".into(), e.clone());
        }
    }
    for (c, eq) in cmp.iter().zip(eqs) {
        top.insert(
            c.multibody.record.case.clone(),
            json!({
                "equivalent": eq,
                "nrmse_body_az": c.nrmse_body_az,
                "nrmse_body_z": c.nrmse_body_z,
                "worst_gap_time_s": c.worst_time_s,
                "worst_gap_body_az_mps2": c.worst_gap_mps2,
                "multibody": metrics(&c.multibody),
                "quarter_car": metrics(&c.quarter_car),
            }),
        );
    }
    top.into()
}

/// The car's metrics shown side by side.
const CAR_KEYS: [&str; 7] = [
    "peak_roll_rad",
    "peak_pitch_rad",
    "rms_roll_acc_radps2",
    "rms_pitch_acc_radps2",
    "peak_fl_susp_defl_m",
    "peak_rl_susp_defl_m",
    "rms_dyn_fl_tire_force_n",
];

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
        use serde_json::{json, Map};
        let mut top = Map::new();
        for c in cmp {
            top.insert(
                c.multibody.record.case.clone(),
                json!({
                    "equivalent": c.equivalent,
                    "signals": c.gaps,
                    "causes": c.causes,
                    "multibody": metrics(&c.multibody),
                    "full_car": metrics(&c.full_car),
                }),
            );
        }
        super::print_json(&top.into());
        return Ok(());
    }
    say!(
        "{}: the multibody car against the 7-DOF derived from it",
        sc.name
    );
    for c in cmp {
        let f = &c.equivalent.full_car;
        say!(
            "\ncase {}: 7-DOF from the car: sprung {:.1} kg (of {:.1}), I_xx {:.1}, I_yy {:.1} kg·m², a {:.4} m, b {:.4} m, h {:.4} m, tracks {:.4}/{:.4} m; per wheel front/rear: k {:.0}/{:.0} N/m, c {:.0}/{:.0} N·s/m, m_u {:.2}/{:.2} kg, k_t {:.0}/{:.0} N/m; anti-roll {:.0}/{:.0} N·m/rad",
            c.multibody.record.case,
            f.body_mass_kg,
            c.equivalent.total_mass_kg,
            f.roll_inertia_kgm2,
            f.pitch_inertia_kgm2,
            f.front_axle_m,
            f.rear_axle_m,
            f.cg_height_m,
            f.front_track_m,
            f.rear_track_m,
            f.front_spring_n_per_m,
            f.rear_spring_n_per_m,
            f.front_damper_ns_per_m,
            f.rear_damper_ns_per_m,
            f.front_unsprung_mass_kg,
            f.rear_unsprung_mass_kg,
            f.front_tire_n_per_m,
            f.rear_tire_n_per_m,
            f.front_antiroll_nm_per_rad,
            f.rear_antiroll_nm_per_rad,
        );
        for n in &c.equivalent.notes {
            say!("  7-DOF: {n}");
        }
        let rows: Vec<(String, Vec<Option<f64>>)> = c
            .gaps
            .iter()
            .map(|g| {
                (
                    g.signal.clone(),
                    vec![
                        Some(100.0 * g.nrmse),
                        Some(g.worst_gap),
                        Some(g.worst_time_s),
                    ],
                )
            })
            .collect();
        say_part!(
            "{}",
            output::table::render(
                &["NRMSE %".into(), "largest gap".into(), "at (s)".into()],
                &rows
            )
        );
        for (i, cause) in c.causes.iter().enumerate() {
            say!("  cause {}: {cause}", i + 1);
        }
        say_part!(
            "{}",
            side_by_side(
                &CAR_KEYS,
                [&c.multibody, &c.full_car],
                ["multibody car", "7-DOF"]
            )
        );
    }
    Ok(())
}

/// The two models' metrics `keys` as a table, one column per model.
fn side_by_side(keys: &[&str], runs: [&simulate::CaseResult; 2], names: [&str; 2]) -> String {
    let rows: Vec<(String, Vec<Option<f64>>)> = keys
        .iter()
        .map(|k| {
            (
                k.to_string(),
                runs.iter()
                    .map(|r| wishbone::metrics::evaluate(k, &r.record, &r.ctx))
                    .collect(),
            )
        })
        .collect();
    output::table::render(&[names[0].into(), names[1].into()], &rows)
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

/// A run's standard metrics as a JSON object (null where a metric does not apply).
fn metrics(r: &simulate::CaseResult) -> serde_json::Value {
    let m: serde_json::Map<String, serde_json::Value> = r
        .metrics
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                v.map_or(serde_json::Value::Null, |x| serde_json::json!(x)),
            )
        })
        .collect();
    m.into()
}
