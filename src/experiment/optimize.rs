//! Passive-parameter optimisation by the GA: at each speed of a scene's `[optimize]` table,
//! the model keys within their bounds that minimise RMS (or ISO 2631 Wk-weighted) body
//! acceleration, with penalties beyond the limits on suspension travel and dynamic tyre load.
//! Any plant can be the objective; the multibody is some 100× slower than the 7-DOF.

use serde::Serialize;

use super::constraint::Constraint;
use super::simulate;
use crate::error::{Error, Result};
use crate::ga;
use crate::metrics;
use crate::scene::{Case, ModelSpec, OptimizeSpec, Scene};

/// The outcome for one case at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedResult {
    pub case: String,
    pub speed_kmh: f64,
    pub baseline_objective: f64,
    pub best_objective: f64,
    /// The best values of the optimised keys.
    pub best: Vec<(String, f64)>,
    /// Best cost after each generation.
    pub history: Vec<f64>,
    pub best_peak_susp_defl_m: f64,
    pub best_dyn_tire_ratio: f64,
    /// GA evaluations run, and how many of them failed (diverged or could not be built);
    /// a failed evaluation costs infinity.
    pub evaluations: usize,
    pub failed_evaluations: usize,
    /// The first failure's message, when any failed.
    pub first_failure: Option<String>,
    /// The scene's limits held against the best point's run.
    pub constraints: Vec<Constraint>,
}

impl SpeedResult {
    /// Whether every limit holds at the best point.
    pub fn feasible(&self) -> bool {
        self.constraints.iter().all(|c| c.holds)
    }
    /// Whether the best point's objective is below the scene's own values'.
    pub fn improved(&self) -> bool {
        self.best_objective < self.baseline_objective
    }
}

/// Replace model keys of a lumped case (through its serialised parameters).
fn with_params(case: &Case, keys: &[(String, f64, f64)], x: &[f64]) -> Result<Case> {
    fn set<T: Serialize + serde::de::DeserializeOwned>(
        p: &T,
        keys: &[(String, f64, f64)],
        x: &[f64],
    ) -> Result<T> {
        let mut t = toml::Value::try_from(p).map_err(|e| Error::usage(e.to_string()))?;
        if let toml::Value::Table(tab) = &mut t {
            for ((k, ..), v) in keys.iter().zip(x) {
                let name = k.strip_prefix("model.").unwrap_or(k);
                if !tab.contains_key(name) {
                    return Err(Error::usage(format!(
                        "optimize.bounds: '{k}' is not a parameter of this model"
                    )));
                }
                tab.insert(name.to_string(), toml::Value::Float(*v));
            }
        }
        t.try_into()
            .map_err(|e: toml::de::Error| Error::usage(e.to_string()))
    }
    // The replaced values must still be physical: a bound reaching below zero is bad input.
    let checked = |r: std::result::Result<(), (String, String)>| {
        r.map_err(|(k, m)| Error::usage(format!("optimize.bounds: model.{k}: {m}")))
    };
    let mut c = case.clone();
    c.model = match &case.model {
        ModelSpec::QuarterCar(p) => {
            let q: crate::model::params::QuarterCar = set(p, keys, x)?;
            checked(q.validate())?;
            ModelSpec::QuarterCar(q)
        }
        ModelSpec::HalfCar(p) => {
            let h: crate::model::params::HalfCar = set(p, keys, x)?;
            checked(h.validate(false))?;
            ModelSpec::HalfCar(h)
        }
        ModelSpec::HalfCar4(p) => {
            let h: crate::model::params::HalfCar = set(p, keys, x)?;
            checked(h.validate(true))?;
            ModelSpec::HalfCar4(h)
        }
        ModelSpec::FullCar(p) => {
            let f: crate::model::params::FullCar = set(p, keys, x)?;
            checked(f.validate())?;
            ModelSpec::FullCar(f)
        }
        // Unreachable from `run`, which rebuilds multibody cases from their scene.
        ModelSpec::Multibody(_) | ModelSpec::Car(_) | ModelSpec::Linearised(_) => {
            return Err(Error::usage("a multibody case is set up through its scene"))
        }
        ModelSpec::Bicycle(_) => {
            return Err(Error::usage(
                "the bicycle model has no suspension to optimise",
            ))
        }
    };
    Ok(c)
}

/// (objective, largest peak deflection m, largest RMS dynamic tyre load / static load).
fn evaluate(case: &Case, spec: &OptimizeSpec) -> Result<(f64, f64, f64)> {
    let r = simulate::run_case(case)?;
    let obj = metrics::evaluate(&spec.objective, &r.record, &r.ctx).unwrap_or(f64::INFINITY);
    let defl = match metrics::peak_over_corners(&r.record, "susp_defl_m") {
        Some(d) => d,
        None if spec.max_susp_defl_m.is_some() => {
            return Err(Error::usage(format!(
                "{}: optimize.max_susp_defl_m: the model reports no suspension deflection",
                case.name
            )))
        }
        None => 0.0,
    };
    let mut tire = 0.0f64;
    for (n, col) in r.record.names.iter().zip(&r.record.columns) {
        if n.ends_with("tire_force_n") && !col.is_empty() && col[0] > 0.0 {
            let dyn_rms = metrics::evaluate(&format!("rms_dyn_{n}"), &r.record, &r.ctx)
                .unwrap_or(f64::INFINITY);
            tire = tire.max(dyn_rms / col[0]);
        }
    }
    if spec.max_dyn_tire_ratio.is_some()
        && !r.record.names.iter().any(|n| n.ends_with("tire_force_n"))
    {
        return Err(Error::usage(format!(
            "{}: optimize.max_dyn_tire_ratio: the model reports no tyre force",
            case.name
        )));
    }
    Ok((obj, defl, tire))
}

/// Run the optimisation of each chosen case (`case` None: every case of the scene) at every
/// speed. Fails when more than half of a GA's evaluations fail.
pub fn run(
    scene: &Scene,
    sets: &[String],
    case: Option<&str>,
    p: &ga::Params,
    progress: bool,
) -> Result<Vec<SpeedResult>> {
    let spec = scene.optimize.clone().ok_or_else(|| {
        Error::usage(format!(
            "{}: the scene has no [optimize] table",
            scene.path.display()
        ))
    })?;
    let chosen: Vec<usize> = match case {
        Some(n) => vec![scene.case_index(n)?],
        None => (0..scene.cases.len()).collect(),
    };
    let mut out = Vec::new();
    for &ci in &chosen {
        for &v in &spec.speeds_kmh {
            out.push(run_one(scene, sets, ci, v, &spec, p, progress)?);
        }
    }
    Ok(out)
}

/// The GA for case `ci` of the scene at `v` km/h.
fn run_one(
    scene: &Scene,
    sets: &[String],
    ci: usize,
    v: f64,
    spec: &OptimizeSpec,
    p: &ga::Params,
    progress: bool,
) -> Result<SpeedResult> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    {
        let mut s = sets.to_vec();
        s.push(format!("road.speed_kmh={v}"));
        let sc = Scene::load(&scene.path, &s)?;
        let base = sc.cases[ci].clone();
        let (baseline, ..) = evaluate(&base, spec)?;
        if !baseline.is_finite() {
            return Err(Error::usage(format!(
                "{}: optimize.objective: '{}' is not a metric of case '{}' (a car reports cg_az_mps2, the lumped models body_az_mps2)",
                scene.path.display(),
                spec.objective,
                base.name
            )));
        }
        // A multibody case is rebuilt from its scene with the keys set (its force elements come
        // from the URDF and the derived preload); a lumped one has its parameters replaced.
        let multibody = matches!(
            base.model,
            ModelSpec::Multibody(_) | ModelSpec::Car(_) | ModelSpec::Linearised(_)
        );
        let make = |x: &[f64]| -> Result<Case> {
            if multibody {
                let mut s2 = s.clone();
                s2.extend(
                    spec.bounds
                        .iter()
                        .zip(x)
                        .map(|((k, ..), v)| format!("{k}={v}")),
                );
                Ok(Scene::load(&scene.path, &s2)?.cases[ci].clone())
            } else {
                with_params(&base, &spec.bounds, x)
            }
        };
        // Check the keys once, before the GA spends its evaluations.
        let mid: Vec<f64> = spec
            .bounds
            .iter()
            .map(|(_, lo, hi)| 0.5 * (lo + hi))
            .collect();
        make(&mid)?;
        let bar = if progress {
            indicatif::ProgressBar::new(p.generations as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        bar.set_message(format!("{} {v} km/h", base.name));
        let (evals, failed) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let first_failure = std::sync::Mutex::new(None::<String>);
        let fail = |e: Error| {
            failed.fetch_add(1, Ordering::Relaxed);
            if let Ok(mut f) = first_failure.lock() {
                f.get_or_insert_with(|| e.to_string());
            }
            f64::INFINITY
        };
        let cost = |x: &[f64]| -> f64 {
            evals.fetch_add(1, Ordering::Relaxed);
            let c = match make(x) {
                Ok(c) => c,
                Err(e) => return fail(e),
            };
            match evaluate(&c, spec) {
                Ok((obj, defl, tire)) => {
                    let over =
                        |val: f64, lim: Option<f64>| lim.map_or(0.0, |l| (val / l - 1.0).max(0.0));
                    obj * (1.0
                        + 10.0
                            * (over(defl, spec.max_susp_defl_m)
                                + over(tire, spec.max_dyn_tire_ratio)))
                }
                Err(e) => fail(e),
            }
        };
        let bounds: Vec<(f64, f64)> = spec.bounds.iter().map(|(_, lo, hi)| (*lo, *hi)).collect();
        let res = ga::minimize(cost, &bounds, p, |_, _| bar.inc(1));
        bar.finish_and_clear();
        let (evaluations, failed_evaluations) = (evals.into_inner(), failed.into_inner());
        let first_failure = first_failure.into_inner().ok().flatten();
        if 2 * failed_evaluations > evaluations {
            return Err(Error::usage(format!(
                "{}: case '{}' at {v} km/h: {failed_evaluations} of {evaluations} GA evaluations \
                 failed; the first: {}",
                scene.path.display(),
                base.name,
                first_failure.as_deref().unwrap_or("?")
            )));
        }
        let best_case = make(&res.best)?;
        let (obj, defl, tire) = evaluate(&best_case, spec)?;
        let constraints = [
            ("peak_susp_defl_m", defl, spec.max_susp_defl_m),
            ("dyn_tire_ratio", tire, spec.max_dyn_tire_ratio),
        ]
        .into_iter()
        .filter_map(|(n, v, lim)| lim.map(|l| Constraint::at_most(n, v, l)))
        .collect();
        Ok(SpeedResult {
            constraints,
            case: base.name.clone(),
            speed_kmh: v,
            baseline_objective: baseline,
            best_objective: obj,
            best: spec
                .bounds
                .iter()
                .map(|b| b.0.clone())
                .zip(res.best.iter().copied())
                .collect(),
            history: res.history,
            best_peak_susp_defl_m: defl,
            best_dyn_tire_ratio: tire,
            evaluations,
            failed_evaluations,
            first_failure,
        })
    }
}
