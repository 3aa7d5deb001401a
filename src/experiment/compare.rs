//! Physical against mathematical: each case run on the multibody and on the 2-DOF quarter car
//! whose parameters are derived from the same URDF ([`crate::reduce::equivalent::equivalent`]), with the
//! same road and the same controller code.

use super::simulate::{self, CaseResult};
use crate::error::{Error, Result};
use crate::metrics::nrmse;
use crate::model::params::QuarterCar;
use crate::reduce::equivalent::{self, Equivalent};
use crate::scene::{Case, ModelSpec, Scene};

/// The comparison of one case.
#[derive(Debug, Clone)]
pub struct CaseComparison {
    /// The 2-DOF derived from this case's own multibody.
    pub equivalent: Equivalent,
    pub multibody: CaseResult,
    pub quarter_car: CaseResult,
    /// NRMSE of body acceleration and displacement: RMS of the difference over the
    /// multibody's peak-to-peak.
    pub nrmse_body_az: f64,
    pub nrmse_body_z: f64,
    /// Where the two models part most: the time (s) of the largest body-acceleration gap.
    pub worst_time_s: f64,
    pub worst_gap_mps2: f64,
}

/// Derive the quarter car equivalent to a multibody case.
pub fn equivalent_case(case: &Case) -> Result<(Case, Equivalent)> {
    let ModelSpec::Multibody(m) = &case.model else {
        return Err(Error::usage(format!(
            "case '{}': compare needs a multibody model",
            case.name
        )));
    };
    let eq = equivalent::equivalent(&m.mechanism, m.params.gravity_mps2)
        .map_err(|e| Error::usage(format!("{}: {e}", m.urdf_path.display())))?;
    let qc = QuarterCar {
        sprung_mass_kg: eq.sprung_mass_kg,
        unsprung_mass_kg: eq.unsprung_mass_kg,
        spring_n_per_m: eq.effective_wheel_rate_n_per_m,
        damper_ns_per_m: eq.wheel_damping_ns_per_m,
        tire_n_per_m: eq.tire_n_per_m,
        tire_damping_ns_per_m: eq.tire_damping_ns_per_m,
        gravity_mps2: m.params.gravity_mps2,
        actuator_ratio: eq.motion_ratio,
        ..QuarterCar::linear()
    };
    // Stops, tables and bump/rebound dampers: the nonlinear 2-DOF, each element mapped to
    // the wheel through its own line; its notes replace the linearisation's.
    let mut eq = eq;
    let qc = if crate::reduce::wheel_map::is_nonlinear(&m.mechanism) {
        let (qc, notes) = crate::reduce::wheel_map::nonlinear_quarter_car(&m.mechanism, &eq, qc)
            .map_err(|e| Error::usage(format!("{}: {e}", m.urdf_path.display())))?;
        eq.notes = notes;
        qc
    } else {
        qc
    };
    let mut c = case.clone();
    c.model = ModelSpec::QuarterCar(qc);
    Ok((c, eq))
}

/// Run every case of a multibody scene on both models, each case against the 2-DOF derived
/// from its own multibody (3D frames of the multibody every `visual_dt` s when given).
pub fn run(scene: &Scene, visual_dt: Option<f64>) -> Result<Vec<CaseComparison>> {
    run_live(scene, visual_dt, None)
}

/// Run each (multibody, lumped) pair of cases side by side, the pairs in parallel, with each
/// model's batches handed to its own live view; the multibody's record named `multibody`.
/// The two must be sampled at the same times.
fn run_pairs<'a, E: Sync>(
    pairs: &'a [(Case, Case, E)],
    visual_dt: Option<f64>,
    live: Option<(&dyn simulate::Live, &dyn simulate::Live)>,
    lumped: &str,
) -> Result<Vec<(&'a Case, &'a E, CaseResult, CaseResult)>> {
    use rayon::prelude::*;
    pairs
        .par_iter()
        .map(|(mb, lc, eq)| {
            let (a, b) = rayon::join(
                || simulate::run_case_live(mb, visual_dt, live.map(|l| l.0)),
                || simulate::run_case_live(lc, None, live.map(|l| l.1)),
            );
            let (mut a, b) = (a?, b?);
            // The record's model names tell the two apart in the tidy CSV.
            a.record.model = "multibody".into();
            if a.record.time != b.record.time {
                return Err(Error::usage(format!(
                    "case '{}': the multibody and the {lumped} were sampled at different times \
                     ({} and {} samples): nothing to compare point by point",
                    mb.name,
                    a.record.time.len(),
                    b.record.time.len()
                )));
            }
            Ok((mb, eq, a, b))
        })
        .collect()
}

/// A signal of a run, empty when it has none; an acceleration as the mean over each output
/// interval ([`interval_mean`]).
fn column(r: &CaseResult, s: &str) -> Vec<f64> {
    interval_mean(&r.record, s)
}

/// Each acceleration signal and the velocity it is the rate of.
pub const RATES: [(&str, &str); 4] = [
    ("body_az_mps2", "body_vz_mps"),
    ("cg_az_mps2", "heave_vz_mps"),
    ("pitch_acc_radps2", "pitch_rate_radps"),
    ("roll_acc_radps2", "roll_rate_radps"),
];

/// Signal `s` of a record as two models are compared on it: an acceleration of [`RATES`] as
/// its velocity's change over each output interval (the first sample its own), any other
/// signal as it stands; empty when the record has none. The multibody reports accelerations
/// so already (its velocity's change over a step: at dt = the output interval, the same
/// numbers), a lumped model the instantaneous value, which leads that mean by half an
/// interval: held against each other as they stand, a 1 ms interval costs about ω·dt/2 of
/// each mode's share (1 % of a 3.7 Hz wheel hop's), and at a road jump one sample compares the
/// acceleration after the jump with the mean over the interval before it.
pub fn interval_mean(r: &crate::record::Record, s: &str) -> Vec<f64> {
    let own = r.get(s).map(|c| c.to_vec()).unwrap_or_default();
    let Some((_, v)) = RATES.iter().find(|(a, _)| *a == s) else {
        return own;
    };
    let (Some(v), false) = (r.get(v), own.is_empty()) else {
        return own;
    };
    let t = &r.time;
    let mut out = own;
    for i in 1..out.len().min(v.len()) {
        out[i] = (v[i] - v[i - 1]) / (t[i] - t[i - 1]);
    }
    out
}

/// [`run`], handing each model's batches to its own live view (multibody, 2-DOF) as they
/// are computed.
pub fn run_live(
    scene: &Scene,
    visual_dt: Option<f64>,
    live: Option<(&dyn simulate::Live, &dyn simulate::Live)>,
) -> Result<Vec<CaseComparison>> {
    let pairs: Vec<(Case, Case, Equivalent)> = scene
        .cases
        .iter()
        .map(|c| equivalent_case(c).map(|(q, e)| (c.clone(), q, e)))
        .collect::<Result<_>>()?;
    let runs = run_pairs(&pairs, visual_dt, live, "2-DOF")?;
    Ok(runs
        .into_iter()
        .map(|(_, eq, a, b)| {
            let (az_a, az_b) = (column(&a, "body_az_mps2"), column(&b, "body_az_mps2"));
            let (worst_i, worst_gap) = az_a
                .iter()
                .zip(&az_b)
                .enumerate()
                .map(|(i, (x, y))| (i, (x - y).abs()))
                .fold((0, 0.0), |m, v| if v.1 > m.1 { v } else { m });
            CaseComparison {
                equivalent: eq.clone(),
                nrmse_body_az: nrmse(&az_a, &az_b),
                nrmse_body_z: nrmse(&column(&a, "body_z_m"), &column(&b, "body_z_m")),
                worst_time_s: a.record.time.get(worst_i).copied().unwrap_or(0.0),
                worst_gap_mps2: worst_gap,
                multibody: a,
                quarter_car: b,
            }
        })
        .collect())
}

/// The multibody car's signals and the 7-DOF's that hold the same quantity.
pub const CAR_SIGNALS: [(&str, &str); 7] = [
    ("cg_az_mps2", "body_az_mps2"),
    ("pitch_acc_radps2", "pitch_acc_radps2"),
    ("roll_acc_radps2", "roll_acc_radps2"),
    ("fl_susp_defl_m", "fl_susp_defl_m"),
    ("fr_susp_defl_m", "fr_susp_defl_m"),
    ("rl_susp_defl_m", "rl_susp_defl_m"),
    ("rr_susp_defl_m", "rr_susp_defl_m"),
];

/// One signal of the car against the 7-DOF.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SignalGap {
    /// The multibody's signal name (the 7-DOF's may differ: `cg_az_mps2` is its
    /// `body_az_mps2`).
    pub signal: String,
    /// RMS of the difference over the multibody's peak-to-peak.
    pub nrmse: f64,
    /// The largest difference and when, s.
    pub worst_gap: f64,
    pub worst_time_s: f64,
}

/// The comparison of one car case.
#[derive(Debug, Clone)]
pub struct CarComparison {
    pub equivalent: crate::reduce::car_equivalent::CarEquivalent,
    pub multibody: CaseResult,
    pub full_car: CaseResult,
    /// Every signal of [`CAR_SIGNALS`], in that order.
    pub gaps: Vec<SignalGap>,
    /// What the geometry did in this run that the 7-DOF cannot, with its size, largest first
    /// by its likely share of the gaps: the named causes.
    pub causes: Vec<String>,
}

/// Derive the 7-DOF equivalent to a car case.
pub fn full_car_case(case: &Case) -> Result<(Case, crate::reduce::car_equivalent::CarEquivalent)> {
    let ModelSpec::Car(c) = &case.model else {
        return Err(Error::usage(format!(
            "case '{}': a car comparison needs a car model",
            case.name
        )));
    };
    let eq = crate::reduce::car_equivalent::derive(&c.spec, &c.front, &c.rear, c.gravity_mps2)
        .map_err(|e| Error::usage(format!("{}: {e}", c.car_path.display())))?;
    let mut fc = case.clone();
    fc.model = ModelSpec::FullCar(eq.full_car.clone());
    Ok((fc, eq))
}

fn gap(signal: &str, a: &[f64], b: &[f64], t: &[f64]) -> SignalGap {
    let (i, g) = a
        .iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| (i, (x - y).abs()))
        .fold((0, 0.0), |m, v| if v.1 > m.1 { v } else { m });
    SignalGap {
        signal: signal.into(),
        nrmse: nrmse(a, b),
        worst_gap: g,
        worst_time_s: t.get(i).copied().unwrap_or(0.0),
    }
}

/// Peak |x| of a signal, 0 when absent.
fn peak(r: &CaseResult, s: &str) -> f64 {
    r.record
        .get(s)
        .map_or(0.0, |c| c.iter().fold(0.0, |m, v| m.max(v.abs())))
}

/// What the car's geometry did in a run that the 7-DOF holds no term for, each with its size
/// and the signals it shows in, ranked by the gaps of those signals.
fn causes(mb: &CaseResult, gaps: &[SignalGap], held: bool) -> Vec<String> {
    let of = |names: &[&str]| -> f64 {
        gaps.iter()
            .filter(|g| names.iter().any(|n| g.signal.starts_with(n)))
            .map(|g| g.nrmse)
            .fold(0.0, f64::max)
    };
    let mm = |s: &str| {
        1e3 * crate::model::car::CORNERS
            .iter()
            .map(|c| peak(mb, &format!("{c}_{s}")))
            .fold(0.0, f64::max)
    };
    let deg = |s: &str| {
        crate::model::car::CORNERS
            .iter()
            .map(|c| peak(mb, &format!("{c}_{s}")))
            .fold(0.0, f64::max)
    };
    let roll = of(&["roll"]);
    let pitch = of(&["pitch"]);
    let heave = of(&["cg_az"]);
    let defl = of(&["fl_", "fr_", "rl_", "rr_"]);
    let mut c: Vec<(f64, String)> = vec![
        (
            roll.max(defl),
            format!(
                "track change: the contact patches move up to {:.1} mm sideways with travel, which the 7-DOF's fixed half-tracks do not{}",
                mm("patch_dy_m"),
                if held {
                    "; with the patches held this is the roll centre: lateral forces through it jack the body"
                } else {
                    ""
                }
            ),
        ),
        (
            pitch.max(heave),
            format!(
                "wheelbase change: the patches move up to {:.1} mm fore and aft with travel{}",
                mm("patch_dx_m"),
                if held {
                    "; with the patches held, the side-view geometry's anti-dive and anti-squat"
                } else {
                    ""
                }
            ),
        ),
        (
            defl.max(heave),
            format!(
                "camber change up to {:.2}° and the wheel rate's change with travel (the 7-DOF's rates are the static slope)",
                deg("camber_deg") 
            ),
        ),
    ];
    c.sort_by(|a, b| b.0.total_cmp(&a.0));
    c.into_iter()
        .map(|(share, s)| {
            format!(
                "{s} (largest NRMSE among its signals {:.1} %)",
                100.0 * share
            )
        })
        .collect()
}

/// Run every case of a car scene on the multibody car and on the 7-DOF derived from it.
pub fn run_car(
    scene: &Scene,
    visual_dt: Option<f64>,
    live: Option<(&dyn simulate::Live, &dyn simulate::Live)>,
) -> Result<Vec<CarComparison>> {
    let pairs: Vec<(Case, Case, crate::reduce::car_equivalent::CarEquivalent)> = scene
        .cases
        .iter()
        .map(|c| full_car_case(c).map(|(f, e)| (c.clone(), f, e)))
        .collect::<Result<_>>()?;
    let runs = run_pairs(&pairs, visual_dt, live, "7-DOF")?;
    Ok(runs
        .into_iter()
        .map(|(mb, eq, a, b)| {
            let gaps: Vec<SignalGap> = CAR_SIGNALS
                .iter()
                .map(|(m, f)| gap(m, &column(&a, m), &column(&b, f), &a.record.time))
                .collect();
            let held = matches!(&mb.model, ModelSpec::Car(c) if c.patch.is_some());
            CarComparison {
                equivalent: eq.clone(),
                causes: causes(&a, &gaps, held),
                gaps,
                multibody: a,
                full_car: b,
            }
        })
        .collect())
}
