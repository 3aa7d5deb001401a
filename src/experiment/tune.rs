//! PID tuning: Nelder–Mead (argmin) over log10 of Kp, Ki, Kd, minimising RMS or ISO 2631
//! Wk-weighted body acceleration (or the tyre's load variation) with the actuator saturated at
//! a force limit and penalties on suspension deflection beyond its limit and on the wheel's
//! hop — the RMS dynamic tyre load — beyond a multiple of the passive case's (by default the
//! passive's own: a tune cannot buy body comfort with an undamped wheel). A run that diverges
//! costs 1e6.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;

use super::constraint::Constraint;
use super::{compare, simulate};
use crate::control::{AntiWindup, ControllerSpec};
use crate::error::{Error, Result};
use crate::metrics;
use crate::scene::{Case, ModelSpec};

/// What to tune for.
#[derive(Debug, Clone)]
pub struct Goal {
    /// `rms_body_az_mps2` or `wk_rms_body_az_mps2`.
    pub objective: String,
    /// Largest suspension deflection allowed, m.
    pub max_defl_m: f64,
    /// Actuator force limit (saturation), N.
    pub max_force_n: f64,
    pub max_iters: u64,
    /// Tune on the equivalent 2-DOF of a multibody case (fast), then verify on the multibody.
    pub on_equivalent: bool,
    /// Tune on the multibody case's exact linearisation (fast; its coupling mass and tyre
    /// geometry held), then verify on the multibody.
    pub on_linearised: bool,
    /// The largest RMS dynamic tyre load (the largest corner's) allowed, as a multiple of the
    /// passive case's; `None`: no limit.
    pub max_wheel_hop: Option<f64>,
}

/// The objectives `tune` takes.
pub const OBJECTIVES: [&str; 3] = [
    "rms_body_az_mps2",
    "wk_rms_body_az_mps2",
    "rms_dyn_tire_force_n",
];

/// Gains and what they achieve.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub objective: f64,
    /// The largest suspension deflection of any corner, m.
    pub peak_susp_defl_m: f64,
    pub peak_actuator_force_n: f64,
    /// The wheel's hop: the largest corner's RMS dynamic tyre load (about its static load), N.
    pub rms_dyn_tire_force_n: f64,
    /// The largest corner's RMS suspension deflection (wheel travel), m.
    pub rms_susp_defl_m: f64,
}

/// The largest of a record's `<stat>_<…suffix>` metrics over its corners.
fn worst_corner(r: &simulate::CaseResult, stat: &str, suffix: &str) -> f64 {
    r.record
        .names
        .iter()
        .filter(|n| n.ends_with(suffix))
        .filter_map(|n| metrics::evaluate(&format!("{stat}_{n}"), &r.record, &r.ctx))
        .fold(f64::NAN, f64::max)
}

fn with_gains(case: &Case, g: [f64; 3], limit: f64) -> Case {
    let (signal, tf) = match &case.controller {
        ControllerSpec::Pid {
            signal,
            derivative_filter_s,
            ..
        } => (signal.clone(), *derivative_filter_s),
        ControllerSpec::Pi { signal, .. } => (signal.clone(), 0.01),
        _ => (None, 0.01),
    };
    let mut c = case.clone();
    c.controller = ControllerSpec::Pid {
        kp: g[0],
        ki: g[1],
        kd: g[2],
        signal,
        setpoint: 0.0,
        derivative_filter_s: if tf > 0.0 { tf } else { 0.01 },
        limit_n: Some(limit),
        anti_windup: AntiWindup::Clamp,
        tracking_s: None,
        bandwidth_hz: None,
    };
    c
}

/// Evaluate gains on a case: the outcome, or None when the run diverged.
pub fn evaluate(case: &Case, g: [f64; 3], goal: &Goal) -> Result<Option<Outcome>> {
    Ok(evaluate_or_divergence(case, g, goal)?.ok())
}

/// Evaluate gains: the outcome, or the time (s) at which the run diverged.
fn evaluate_or_divergence(
    case: &Case,
    g: [f64; 3],
    goal: &Goal,
) -> Result<std::result::Result<Outcome, f64>> {
    let c = with_gains(case, g, goal.max_force_n);
    match simulate::run_case(&c) {
        Ok(r) => {
            let m = |k: &str| metrics::evaluate(k, &r.record, &r.ctx).unwrap_or(f64::NAN);
            // Every corner is held to the deflection limit; a model without one is refused.
            let defl = metrics::peak_over_corners(&r.record, "susp_defl_m").ok_or_else(|| {
                Error::usage(format!(
                    "case '{}': --max-defl: the model reports no suspension deflection",
                    case.name
                ))
            })?;
            let force = metrics::peak_over_corners(&r.record, "actuator_force_n").unwrap_or(0.0);
            let hop = worst_corner(&r, "rms_dyn", "tire_force_n");
            let objective = if goal.objective == "rms_dyn_tire_force_n" {
                hop
            } else {
                m(&goal.objective)
            };
            Ok(Ok(Outcome {
                kp: g[0],
                ki: g[1],
                kd: g[2],
                objective,
                peak_susp_defl_m: defl,
                peak_actuator_force_n: force,
                rms_dyn_tire_force_n: hop,
                rms_susp_defl_m: worst_corner(&r, "rms", "susp_defl_m"),
            }))
        }
        Err(Error::Diverged { time_s, .. }) => Ok(Err(time_s)),
        Err(e) => Err(e),
    }
}

struct Problem {
    case: Case,
    goal: Goal,
    /// The wheel-hop limit, N (the passive case's RMS dynamic tyre load times the goal's
    /// multiple).
    hop_limit: Option<f64>,
}

impl CostFunction for Problem {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let g = [10f64.powf(p[0]), 10f64.powf(p[1]), 10f64.powf(p[2])];
        let out = evaluate_or_divergence(&self.case, g, &self.goal)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))?;
        Ok(match out {
            // Diverged: worse the sooner, so the search still has a slope to follow.
            Err(t) => 1e6 * (2.0 - t / self.case.sim.duration_s),
            Ok(o) if !(o.objective.is_finite() && o.peak_susp_defl_m.is_finite()) => 1e6,
            Ok(o) => {
                let excess = (o.peak_susp_defl_m / self.goal.max_defl_m - 1.0).max(0.0);
                let hop = self.hop_limit.map_or(0.0, |l| {
                    if o.rms_dyn_tire_force_n.is_finite() {
                        (o.rms_dyn_tire_force_n / l - 1.0).max(0.0)
                    } else {
                        1.0
                    }
                });
                o.objective * (1.0 + 100.0 * (excess + hop))
            }
        })
    }
}

/// Tune the gains of `case`; returns (before, after) outcomes and evaluations used. `before`
/// uses the case's own gains when it has a PID (or PI), else passive. `hop_limit` (N) bounds
/// the RMS dynamic tyre load of the model tuned on.
pub fn tune(case: &Case, goal: &Goal, hop_limit: Option<f64>) -> Result<(Outcome, Outcome)> {
    if !OBJECTIVES.contains(&goal.objective.as_str()) {
        return Err(Error::usage(format!(
            "--objective {}: expected one of {}",
            goal.objective,
            OBJECTIVES.join(", ")
        )));
    }
    let start = match &case.controller {
        ControllerSpec::Pid { kp, ki, kd, .. } => [*kp, *ki, *kd],
        ControllerSpec::Seed002Pid { .. } => [0.8, 0.375, 0.114],
        ControllerSpec::Pi { kp, ki, .. } => [*kp, *ki, 0.0],
        _ => [0.0, 0.0, 0.0],
    };
    let before = evaluate(case, start, goal)?
        .ok_or_else(|| Error::usage(format!("case '{}': the starting gains diverge", case.name)))?;
    let work_case = match (&case.model, goal.on_equivalent, goal.on_linearised) {
        (ModelSpec::Multibody(_), true, _) => compare::equivalent_case(case)?.0,
        (ModelSpec::Multibody(m), _, true) => {
            let mut c = case.clone();
            c.model = ModelSpec::Linearised(Box::new(crate::scene::LinearisedSpec::of(
                m,
                crate::plant::linearised::Effects::LINEAR,
            )?));
            c
        }
        _ => case.clone(),
    };
    // On body acceleration, Kp adds apparent mass (N per m/s²), Ki is a skyhook damper
    // (N·s/m) and Kd acts on jerk: start at 0.1·m, 10·m (s⁻¹) and 0.001·m (s), whatever the
    // case had.
    // The sprung mass each actuator carries.
    let mass = match &work_case.model {
        ModelSpec::QuarterCar(q) => q.sprung_mass_kg,
        ModelSpec::HalfCar(h) | ModelSpec::HalfCar4(h) => 0.5 * h.body_mass_kg,
        ModelSpec::FullCar(f) => 0.25 * f.body_mass_kg,
        ModelSpec::Car(c) => 0.25 * c.spec.chassis_mass_kg,
        ModelSpec::Multibody(_) => compare::equivalent_case(&work_case)?.1.sprung_mass_kg,
        ModelSpec::Linearised(l) => l.model.equivalent.sprung_mass_kg,
        ModelSpec::Bicycle(_) => {
            return Err(Error::usage("the bicycle model has no actuator to tune"))
        }
    };
    let x0 = vec![
        (mass * 0.1).log10(),
        (mass * 10.0).log10(),
        (mass * 1e-3).log10(),
    ];
    let simplex = vec![
        x0.clone(),
        vec![x0[0] + 0.5, x0[1], x0[2]],
        vec![x0[0], x0[1] + 0.5, x0[2]],
        vec![x0[0], x0[1], x0[2] + 0.5],
    ];
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-4)
        .map_err(|e| Error::usage(e.to_string()))?;
    let res = Executor::new(
        Problem {
            case: work_case,
            goal: goal.clone(),
            hop_limit,
        },
        solver,
    )
    .configure(|s| s.max_iters(goal.max_iters))
    .run()
    .map_err(|e| Error::usage(format!("tuning failed: {e}")))?;
    let best = res.state().get_best_param().cloned().unwrap_or(x0);
    let g = [
        10f64.powf(best[0]),
        10f64.powf(best[1]),
        10f64.powf(best[2]),
    ];
    let after = evaluate(case, g, goal)?
        .ok_or_else(|| Error::usage("the tuned gains diverge on the scene's own model"))?;
    Ok((before, after))
}

/// A tuning run: the case, its passive outcome (None when passive diverges), the starting
/// gains' and the tuned gains' outcomes.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    pub case: String,
    pub passive: Option<Outcome>,
    pub before: Outcome,
    pub after: Outcome,
    /// The limits held against the tuned gains' run.
    pub constraints: Vec<Constraint>,
    /// Whether the tuned objective is below the starting gains'.
    pub improved: bool,
    /// Whether the tuned gains' wheel hop (RMS dynamic tyre load) grows past the passive
    /// case's: a tune that buys body comfort with the wheel.
    pub wheel_hop_grew: bool,
}

impl Report {
    /// Whether every limit holds at the tuned gains.
    pub fn feasible(&self) -> bool {
        self.constraints.iter().all(|c| c.holds)
    }
}

/// Tune case `case` of a scene (None: the first with a controller, else the first), after
/// checking the goal's limits.
pub fn run_scene(scene: &crate::scene::Scene, case: Option<&str>, goal: &Goal) -> Result<Report> {
    for (k, v) in [
        ("--max-defl", goal.max_defl_m),
        ("--max-force", goal.max_force_n),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::usage(format!(
                "{k} {v}: must be a finite number above zero"
            )));
        }
    }
    let c = match case {
        Some(n) => &scene.cases[scene.case_index(n)?],
        None => scene
            .cases
            .iter()
            .find(|c| c.controller != ControllerSpec::Passive)
            .unwrap_or(&scene.cases[0]),
    };
    // A PID needs an actuator to drive and a body acceleration to read.
    let plant = crate::experiment::simulate::build_plant(c)
        .map_err(|m| Error::usage(format!("case '{}': model: {m}", c.name)))?;
    if plant.actuators().is_empty() || !plant.signals().iter().any(|s| s.ends_with("body_az_mps2"))
    {
        return Err(Error::usage(format!(
            "case '{}': the {} model has no actuator and body acceleration to tune",
            c.name,
            c.model.type_name()
        )));
    }
    if let Some(k) = goal.max_wheel_hop {
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::usage(format!(
                "--max-wheel-hop {k}: a finite multiple above zero of the passive case's, or none"
            )));
        }
    }
    let passive = {
        let mut p = c.clone();
        p.controller = ControllerSpec::Passive;
        evaluate(&p, [0.0, 0.0, 0.0], goal)?
    };
    let hop = |o: &Outcome| o.rms_dyn_tire_force_n;
    let hop_limit = match (goal.max_wheel_hop, &passive) {
        (Some(k), Some(p)) if hop(p).is_finite() => Some(k * hop(p)),
        (Some(_), Some(_)) => {
            return Err(Error::usage(format!(
                "case '{}': --max-wheel-hop: the model reports no tyre force (give --max-wheel-hop none)",
                c.name
            )))
        }
        _ => None,
    };
    // On the lumped model the limit is the lumped model's passive hop times the multiple.
    let work_limit = match (goal.max_wheel_hop, goal.on_equivalent || goal.on_linearised) {
        (Some(k), true) if matches!(c.model, ModelSpec::Multibody(_)) => {
            let mut p = c.clone();
            p.controller = ControllerSpec::Passive;
            p.model = match goal.on_equivalent {
                true => compare::equivalent_case(&p)?.0.model,
                false => match &c.model {
                    ModelSpec::Multibody(m) => {
                        ModelSpec::Linearised(Box::new(crate::scene::LinearisedSpec::of(
                            m,
                            crate::plant::linearised::Effects::LINEAR,
                        )?))
                    }
                    other => other.clone(),
                },
            };
            evaluate(&p, [0.0, 0.0, 0.0], goal)?.map(|o| k * hop(&o))
        }
        _ => hop_limit,
    };
    let (before, after) = tune(c, goal, work_limit)?;
    let mut constraints = vec![
        Constraint::at_most("peak_susp_defl_m", after.peak_susp_defl_m, goal.max_defl_m),
        // The actuator saturates at the limit; checked all the same.
        Constraint::at_most(
            "peak_actuator_force_n",
            after.peak_actuator_force_n,
            goal.max_force_n * (1.0 + 1e-9),
        ),
    ];
    if let Some(l) = hop_limit {
        constraints.push(Constraint::at_most(
            "rms_dyn_tire_force_n",
            hop(&after),
            l * (1.0 + 1e-9),
        ));
    }
    Ok(Report {
        case: c.name.clone(),
        wheel_hop_grew: passive
            .as_ref()
            .is_some_and(|p| hop(&after) > hop(p) * (1.0 + 1e-9)),
        passive,
        improved: after.objective < before.objective,
        before,
        after,
        constraints,
    })
}

/// The tuned case's runs for a report's CSV and plot: passive (no actuator force), at the
/// starting gains and at the tuned ones, as cases `passive`, `before` and `tuned`.
pub fn runs(
    scene: &crate::scene::Scene,
    report: &Report,
    goal: &Goal,
) -> Result<Vec<simulate::CaseResult>> {
    let i = scene.case_index(&report.case)?;
    let case = &scene.cases[i];
    let mut passive = case.clone();
    passive.controller = ControllerSpec::Passive;
    let gains = |o: &Outcome| [o.kp, o.ki, o.kd];
    [
        ("passive", passive),
        (
            "before",
            with_gains(case, gains(&report.before), goal.max_force_n),
        ),
        (
            "tuned",
            with_gains(case, gains(&report.after), goal.max_force_n),
        ),
    ]
    .into_iter()
    .map(|(name, mut c)| {
        c.name = name.into();
        simulate::run_case(&c)
    })
    .collect()
}
