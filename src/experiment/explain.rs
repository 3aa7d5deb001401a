//! Why the multibody and its lumped model part, effect by effect: a ladder of models from
//! the multibody down to the classic 2-DOF, each rung taking one effect out, each run on the
//! case's own road and controller. Per signal, with y_0 the multibody, y_k the rungs and
//! D = y_N − y_0 the whole gap:
//!
//! - a rung's NRMSE is ‖y_k − y_0‖ over the multibody's range (the last one's is the whole gap);
//! - its step is ‖y_k − y_{k−1}‖ on the same normalisation: what taking that one effect out
//!   changes, as large as it is whatever else changes;
//! - its share is the projection ⟨y_k − y_{k−1}, D⟩ / ⟨D, D⟩: the part of the whole gap that
//!   effect makes, signed (negative when it cancels part of another's). The shares sum to one
//!   by construction; the steps sum to the whole gap only when the effects move the response
//!   alike — their sum over the whole gap says how far from independent they are (two effects
//!   in different directions add like the sides of a triangle).
//!
//! The order of the rungs is the ladder's: an effect's step and share are measured with the
//! effects above it already taken out.
//!
//! A corner's rungs ([`crate::plant::linearised::Effects`]): the multibody; its kinematics
//! frozen at the static position with everything else kept (element laws, stops, tyre lift-off:
//! [`crate::plant::linearised::frozen_corner`]); the tyre held to the road; the stops out; the element laws
//! at their slopes — the exact linearisation; the tyre moved to the wheel centre; m_c = m_u —
//! the classic 2-DOF. Beside them the multibody against itself at half its step (its own
//! time-step error, which the first rung's step holds too) and the modes of every rung (the
//! multibody's identified from its free response, [`super::identify`]).
//!
//! A car's rungs: the multibody car; its own linear response, by finite differences in the
//! road's amplitude ((y(εr) − y(0))/ε with ε = 1/100, added to the unkicked run: every
//! nonlinearity out — tyre lift-off, the geometry's and the rates' change with travel, stops);
//! the 7-DOF derived from it. The 7-DOF's linear gap (wheel masses and the arms' inertia, roll
//! centres and anti-geometry, the bars' linkage, the chassis inertia about the real CG) is one
//! step: the car's exact linearisation, which would part it effect by effect, is not built.

use rayon::prelude::*;

use super::compare::{interval_mean, CarComparison, CaseComparison, CAR_SIGNALS};
use super::identify;
use super::simulate::{self, CaseResult};
use crate::error::{Error, Result};
use crate::plant::linearised::Effects;
use crate::plant::Mode;
use crate::scene::{Case, LinearisedSpec, ModelSpec};

/// The signals a corner's ladder is measured on, with their names in words.
pub const CORNER_SIGNALS: [(&str, &str); 4] = [
    ("body_az_mps2", "body acceleration"),
    ("body_z_m", "body displacement"),
    ("susp_defl_m", "travel"),
    ("tire_force_n", "tyre load"),
];

/// One rung of a ladder.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Rung {
    /// Short name (the record's model name in CSV and plots).
    pub key: String,
    /// The effect taken out, in a word or two (a plot's label).
    pub label: String,
    /// What the rung's model is.
    pub model: String,
    /// The effect this rung takes out (what separates it from the rung above).
    pub effect: String,
    /// Per signal of the ladder: NRMSE against the multibody, the step from the rung above
    /// (its NRMSE against that rung) and its share of the whole gap (the step's projection on
    /// it), fractions.
    pub nrmse: Vec<f64>,
    pub step: Vec<f64>,
    pub share: Vec<f64>,
    /// The rung's modes (its linearisation's eigenvalues; none for a nonlinear rung).
    pub modes: Vec<Mode>,
    #[serde(skip)]
    pub result: CaseResult,
}

/// A case's ladder.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Ladder {
    pub case: String,
    /// The signals measured (names), in the order of every per-signal list.
    pub signals: Vec<String>,
    /// The multibody's time step and its change at half that step (its own time-step error
    /// on the same normalisation), per signal, measured on `half_step_case` (the first case
    /// of this model: once per model, not per controller).
    pub multibody_dt_s: f64,
    pub multibody_half_step: Vec<f64>,
    pub half_step_case: String,
    /// The multibody's modes, identified from its free response about its static position.
    pub multibody_modes: Vec<Mode>,
    /// Rungs from the multibody's first neighbour down to the classic lumped model.
    pub rungs: Vec<Rung>,
    /// The whole gap (the last rung's NRMSE) and the sum of the steps over it, per signal
    /// (1 when the effects add like numbers; the shares sum to 1 by construction).
    pub whole: Vec<f64>,
    pub step_sum: Vec<f64>,
}

/// The rungs of a corner: (key, the effect in a word or two, what the model is, the effect
/// taken out, its effects; `None` for the classic 2-DOF itself).
type RungSpec = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    Option<Effects>,
);

fn corner_rungs() -> Vec<RungSpec> {
    let fx = Effects::FROZEN;
    let held = Effects {
        tyre_lift_off: false,
        ..fx
    };
    let no_stops = Effects {
        stops: false,
        ..held
    };
    let wheel_centre = Effects {
        contact_point: false,
        ..Effects::LINEAR
    };
    vec![
        (
            "frozen_kinematics",
            "kinematics",
            "the kinematics frozen at the static position (constant mass matrix, motion ratios and contact-point slope), every element by its own law, stops, tyre lift-off",
            "kinematic nonlinearity: the motion ratios', mass matrix's and contact point's change with travel (with the multibody's own time step)",
            Some(fx),
        ),
        (
            "tyre_held",
            "lift-off",
            "the same with a tyre that pulls",
            "tyre lift-off",
            Some(held),
        ),
        (
            "no_stops",
            "stops",
            "the same without stops",
            "the stops",
            Some(no_stops),
        ),
        (
            "linearised",
            "element laws",
            "the exact linearisation: every element at its slope at the static position",
            "the element laws (spring and damper tables, bump against rebound) at their slopes",
            Some(Effects::LINEAR),
        ),
        (
            "tyre_at_wheel_centre",
            "contact point",
            "the linearisation with the classic 2-DOF's tyre on the wheel centre",
            "the tyre at its contact point (its height z_b + a·s, a = dz_c/ds; its damper on the wheel centre's rate, pushing at the contact point)",
            Some(wheel_centre),
        ),
        (
            "classic_2dof",
            "coupling mass",
            "the classic 2-DOF (m_s = M − m_u over m_u)",
            "the coupling mass m_c against m_u",
            None,
        ),
    ]
}

/// The classic (linear) 2-DOF of a multibody case.
fn classic(case: &Case) -> Result<Case> {
    let (mut c, eq) = super::compare::equivalent_case(case)?;
    if let ModelSpec::QuarterCar(q) = &mut c.model {
        *q = crate::model::params::QuarterCar {
            spring_table: None,
            damper_bump_table: None,
            damper_rebound_table: None,
            bump_stop: None,
            rebound_stop: None,
            damper_ns_per_m: eq.wheel_damping_ns_per_m,
            ..q.clone()
        };
    }
    Ok(c)
}

/// A signal of a run as the ladder compares it (accelerations as interval means).
fn signal(r: &CaseResult, s: &str) -> Vec<f64> {
    interval_mean(&r.record, s)
}

fn gaps(signals: &[&str], a: &CaseResult, b: &CaseResult, reference: &CaseResult) -> Vec<f64> {
    signals
        .iter()
        .map(|s| {
            let (r, x, y) = (signal(reference, s), signal(a, s), signal(b, s));
            if r.is_empty() || x.is_empty() || y.is_empty() {
                return f64::NAN;
            }
            // The RMS difference of a and b over the reference's range.
            let n = x.len().min(y.len()).max(1);
            let ms = x
                .iter()
                .zip(&y)
                .map(|(p, q)| (p - q) * (p - q))
                .sum::<f64>()
                / n as f64;
            let (lo, hi) = r
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            ms.sqrt() / (hi - lo).max(1e-300)
        })
        .collect()
}

/// Per rung (from the second run on), per signal: the projection of its step on the whole
/// gap, ⟨y_k − y_{k−1}, y_N − y_0⟩ / ⟨y_N − y_0, y_N − y_0⟩.
fn projections(signals: &[&str], runs: &[&CaseResult]) -> Vec<Vec<f64>> {
    let cols: Vec<Vec<Vec<f64>>> = runs
        .iter()
        .map(|r| signals.iter().map(|s| signal(r, s)).collect())
        .collect();
    let n = runs.len();
    (1..n)
        .map(|k| {
            (0..signals.len())
                .map(|j| {
                    let (y0, yn, a, b) =
                        (&cols[0][j], &cols[n - 1][j], &cols[k][j], &cols[k - 1][j]);
                    let m = y0.len().min(yn.len()).min(a.len()).min(b.len());
                    let (mut dot, mut dd) = (0.0, 0.0);
                    for i in 0..m {
                        let d = yn[i] - y0[i];
                        dot += (a[i] - b[i]) * d;
                        dd += d * d;
                    }
                    if dd > 0.0 {
                        dot / dd
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect()
}

/// The multibody's modes about its static position, identified from its free response
/// (stepped at the case's dt for 1 s after the pulses).
pub fn multibody_modes(case: &Case) -> Result<Vec<Mode>> {
    let mut p = simulate::build_plant(case)
        .map_err(|m| Error::usage(format!("case '{}': model: {m}", case.name)))?;
    let id = identify::identify(
        p.as_mut(),
        case.sim.dt_s,
        1.0,
        1e-5,
        1e5,
        &identify::CORNER_STATES,
    )
    .map_err(|m| Error::usage(format!("case '{}': identifying its modes: {m}", case.name)))?;
    Ok(id.modes)
}

/// The ladder of each compared case of a corner scene.
pub fn corner(cmp: &[CaseComparison], cases: &[Case]) -> Result<Vec<Ladder>> {
    let signals: Vec<&str> = CORNER_SIGNALS.iter().map(|s| s.0).collect();
    // The multibody's modes and its change at half its step once per distinct model (its
    // cases differ by controller), on the first case with it.
    let mut firsts: Vec<usize> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        if !firsts.iter().any(|&j| cases[j].model == c.model) {
            firsts.push(i);
        }
    }
    let models: Vec<(&ModelSpec, Vec<Mode>, Vec<f64>, String)> = firsts
        .par_iter()
        .map(|&i| {
            let case = &cases[i];
            let half = || -> Result<CaseResult> {
                let mut c = case.clone();
                c.sim.dt_s = case.sim.dt_s / 2.0;
                c.sim.output_dt_s = Some(case.sim.dt_s * case.sim.decimation() as f64);
                simulate::run_case(&c)
            };
            let (modes, h) = rayon::join(|| multibody_modes(case), half);
            let reference = &cmp[i].multibody;
            Ok((
                &case.model,
                modes?,
                gaps(&signals, &h?, reference, reference),
                case.name.clone(),
            ))
        })
        .collect::<Result<_>>()?;
    cases
        .par_iter()
        .zip(cmp)
        .map(|(case, cc)| {
            let ModelSpec::Multibody(mb) = &case.model else {
                return Err(Error::usage(format!(
                    "case '{}': explain needs a multibody model",
                    case.name
                )));
            };
            let (_, mb_modes, half_step, half_case) = models
                .iter()
                .find(|(m, ..)| *m == &case.model)
                .cloned()
                .ok_or_else(|| Error::usage("a case's model was not among the scene's"))?;
            let lin = LinearisedSpec::of(mb, Effects::LINEAR)?;
            let rungs = || -> Result<Vec<(usize, CaseResult)>> {
                corner_rungs()
                    .par_iter()
                    .enumerate()
                    .map(|(i, (key, _, _, _, fx))| {
                        let mut c = match fx {
                            Some(fx) => {
                                let mut c = case.clone();
                                c.model = ModelSpec::Linearised(Box::new(LinearisedSpec {
                                    effects: *fx,
                                    ..lin.clone()
                                }));
                                if fx.nonlinear() {
                                    c.sim.integrator = crate::plant::Integrator::Rk4;
                                }
                                c
                            }
                            None => classic(case)?,
                        };
                        c.name = case.name.clone();
                        let mut r = simulate::run_case(&c)?;
                        r.record.model = key.to_string();
                        Ok((i, r))
                    })
                    .collect()
            };
            let mut rs = rungs()?;
            rs.sort_by_key(|(i, _)| *i);
            let reference = &cc.multibody;
            let mut out: Vec<Rung> = Vec::new();
            for ((key, label, model, effect, _), (_, r)) in corner_rungs().into_iter().zip(rs) {
                let above = out.last().map_or(reference, |p| &p.result);
                out.push(Rung {
                    key: key.into(),
                    label: label.into(),
                    model: model.into(),
                    effect: effect.into(),
                    nrmse: gaps(&signals, &r, reference, reference),
                    step: gaps(&signals, &r, above, reference),
                    share: Vec::new(),
                    modes: r.modes.clone(),
                    result: r,
                });
            }
            let whole = out.last().map(|r| r.nrmse.clone()).unwrap_or_default();
            let results: Vec<&CaseResult> = std::iter::once(reference)
                .chain(out.iter().map(|r| &r.result))
                .collect();
            let shares = projections(&signals, &results);
            for (r, sh) in out.iter_mut().zip(shares) {
                r.share = sh;
            }
            let step_sum = (0..signals.len())
                .map(|k| out.iter().map(|r| r.step[k]).sum::<f64>() / whole[k])
                .collect();
            Ok(Ladder {
                case: case.name.clone(),
                signals: signals.iter().map(|s| s.to_string()).collect(),
                multibody_dt_s: case.sim.dt_s,
                multibody_half_step: half_step,
                half_step_case: half_case,
                multibody_modes: mb_modes,
                rungs: out,
                whole,
                step_sum,
            })
        })
        .collect()
}

/// Amplitude of the car's finite difference in the road's heights.
const CAR_EPS: f64 = 0.01;

/// A record's every column as y0 + (y_eps − y0)/eps (the same samples).
fn linear_response(
    y0: &crate::record::Record,
    ye: &crate::record::Record,
    eps: f64,
) -> crate::record::Record {
    let mut r = crate::record::Record::new(&y0.case, "linear_response", Vec::new());
    r.time = y0.time.clone();
    for (name, c0) in y0.names.iter().zip(&y0.columns) {
        if let Some(ce) = ye.get(name) {
            r.add_column(
                name,
                c0.iter().zip(ce).map(|(a, b)| a + (b - a) / eps).collect(),
            );
        }
    }
    r
}

/// A 7-DOF record under the multibody car's names ([`CAR_SIGNALS`]; its body velocity as the
/// car's heave rate).
fn as_car(r: &crate::record::Record) -> crate::record::Record {
    let mut out = r.clone();
    for n in &mut out.names {
        if let Some((m, _)) = CAR_SIGNALS.iter().find(|(m, f)| f == n && m != n) {
            *n = m.to_string();
        } else if n == "body_vz_mps" {
            *n = "heave_vz_mps".into();
        }
    }
    out.model = "seven_dof".into();
    out
}

/// The ladder of each compared case of a car scene.
pub fn car(cmp: &[CarComparison], cases: &[Case]) -> Result<Vec<Ladder>> {
    let signals: Vec<&str> = CAR_SIGNALS.iter().map(|s| s.0).collect();
    cases
        .par_iter()
        .zip(cmp)
        .map(|(case, cc)| {
            let scaled = |k: f64| -> Result<CaseResult> {
                let mut c = case.clone();
                c.road = case.road.scaled(k);
                c.step = case.step.map(|(t, h)| (t, k * h));
                simulate::run_case(&c)
            };
            let half = || -> Result<CaseResult> {
                let mut c = case.clone();
                c.sim.dt_s = case.sim.dt_s / 2.0;
                c.sim.output_dt_s = Some(case.sim.dt_s * case.sim.decimation() as f64);
                simulate::run_case(&c)
            };
            let ((y0, ye), h) = rayon::join(|| rayon::join(|| scaled(0.0), || scaled(CAR_EPS)), half);
            let (y0, ye, h) = (y0?, ye?, h?);
            let reference = &cc.multibody;
            let mut lin = y0.clone();
            lin.record = linear_response(&y0.record, &ye.record, CAR_EPS);
            let mut seven = cc.full_car.clone();
            seven.record = as_car(&cc.full_car.record);
            let specs = [
                (
                    "linear_response",
                    "nonlinearity",
                    "the multibody car's own linear response: (y(εr) − y(0))/ε on the road scaled by ε = 1/100, added to the unkicked run",
                    "nonlinearity: tyre lift-off, the geometry's and the rates' change with travel, stops",
                    lin,
                ),
                (
                    "seven_dof",
                    "7-DOF's linear model",
                    "the 7-DOF derived from the car",
                    "the 7-DOF's linear model: wheel masses and the arms' inertia, roll centres and anti-geometry, the bars' linkage, the chassis inertia about the real CG (one step: the car's exact linearisation is not built)",
                    seven,
                ),
            ];
            let mut out: Vec<Rung> = Vec::new();
            for (key, label, model, effect, r) in specs {
                let above = out.last().map_or(reference, |p| &p.result);
                out.push(Rung {
                    key: key.into(),
                    label: label.into(),
                    model: model.into(),
                    effect: effect.into(),
                    nrmse: gaps(&signals, &r, reference, reference),
                    step: gaps(&signals, &r, above, reference),
                    share: Vec::new(),
                    modes: r.modes.clone(),
                    result: r,
                });
            }
            let whole = out.last().map(|r| r.nrmse.clone()).unwrap_or_default();
            let shares = {
                let results: Vec<&CaseResult> = std::iter::once(reference)
                    .chain(out.iter().map(|r| &r.result))
                    .collect();
                projections(&signals, &results)
            };
            for (r, sh) in out.iter_mut().zip(shares) {
                r.share = sh;
            }
            let step_sum = (0..signals.len())
                .map(|k| out.iter().map(|r| r.step[k]).sum::<f64>() / whole[k])
                .collect();
            Ok(Ladder {
                case: case.name.clone(),
                signals: signals.iter().map(|s| s.to_string()).collect(),
                multibody_dt_s: case.sim.dt_s,
                multibody_half_step: gaps(&signals, &h, reference, reference),
                half_step_case: case.name.clone(),
                multibody_modes: Vec::new(),
                rungs: out,
                whole,
                step_sum,
            })
        })
        .collect()
}
