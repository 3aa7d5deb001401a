//! Work and precision: the cost of an answer at a given error, for our corner and for MuJoCo
//! on the same URDF. Each method (our accuracy levels; MuJoCo's Euler, implicitfast and RK4)
//! is run at several time steps on the bench's 20 mm post step; its error is the NRMSE (over
//! the standard deviation of the converged signal) of body travel, wheel travel and tyre force
//! against its own engine's converged answer, on the common 1 ms grid; its cost the simulated
//! seconds per wall second of stepping alone (best of the repetitions). Each converged answer
//! is checked by halving its step once more; the two converged answers are compared (the
//! model agreement, the floor below which the engines' errors say nothing of each other); and
//! the two engines' costs are set side by side at equal wheel-travel error on their Pareto
//! fronts. The same study on the whole car is [`super::work_precision_car`]; both run through
//! [`study`].

use std::time::Instant;

use serde::Serialize;

use super::bench;
use crate::model::params::Accuracy;

/// The signals compared, in this order everywhere.
pub const SIGNALS: [&str; 3] = ["body_z_m", "wheel_z_m", "tire_force_n"];
/// Index of wheel travel in [`SIGNALS`]: the signal of the equal-error comparison.
pub const WHEEL: usize = 1;
/// The errors (fractions) at which the engines are compared.
pub const EQUAL_ERRORS: [f64; 4] = [3e-4, 1e-3, 3e-3, 1e-2];
/// The common grid of the comparison, s.
const GRID_S: f64 = 1e-3;

/// What to run.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Simulated time of every run, s (the post steps at 1 s).
    pub duration_s: f64,
    /// Timed repetitions of each run (best kept).
    pub reps: usize,
    /// Our steps, s.
    pub ours_dt_s: Vec<f64>,
    /// Our converged answer: the reference level at this step (checked at half of it).
    pub ours_converged_dt_s: f64,
    /// MuJoCo's steps for Euler and implicitfast, s.
    pub mujoco_dt_s: Vec<f64>,
    /// MuJoCo's steps for RK4, s (coarser: at 0.1 ms its error is already at its converged
    /// answer's own resolution, 1e-9).
    pub mujoco_rk4_dt_s: Vec<f64>,
    /// MuJoCo's converged answer: RK4 at this step (checked at half of it).
    pub mujoco_converged_dt_s: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            duration_s: 3.0,
            reps: 3,
            ours_dt_s: vec![4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4],
            ours_converged_dt_s: 1e-3 / 64.0,
            mujoco_dt_s: vec![2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4],
            mujoco_rk4_dt_s: vec![4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4],
            // Fine: the post's jump delivers its impulse over one step, so MuJoCo's RK4
            // converges at first order in the wheel (at 0.05 ms its halving was not a tenth
            // of its smallest error).
            mujoco_converged_dt_s: 1.25e-5,
        }
    }
}

/// One run of one method at one step.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// "wishbone" or "mujoco".
    pub engine: String,
    /// Our accuracy level (reference, fast, draft) or MuJoCo's integrator.
    pub method: String,
    pub dt_s: f64,
    /// Per signal of [`SIGNALS`]: NRMSE over the converged signal's standard deviation (a
    /// fraction); None when the run stopped.
    pub error: Vec<Option<f64>>,
    /// Simulated seconds per wall second, stepping only, best of the repetitions.
    pub sim_s_per_wall_s: Option<f64>,
    /// Why the run has no figures (it diverged, or the engine failed).
    pub stopped: Option<String>,
}

/// A converged answer and its check: the same method at half the step.
#[derive(Debug, Clone, Serialize)]
pub struct Converged {
    pub engine: String,
    pub method: String,
    pub dt_s: f64,
    pub check_dt_s: f64,
    /// Per signal: NRMSE of the half-step answer against this one.
    pub change: Vec<f64>,
    /// Per signal: the smallest error reported against this answer.
    pub smallest_error: Vec<Option<f64>>,
    /// Every change below a tenth of its smallest reported error.
    pub converged: bool,
}

/// The observed order of one method's error in its step: the least-squares slope of log
/// error against log dt over its points, per signal.
#[derive(Debug, Clone, Serialize)]
pub struct Order {
    pub engine: String,
    pub method: String,
    pub order: Vec<Option<f64>>,
}

/// The engines side by side at one error of the compared signals (the corner: wheel travel).
#[derive(Debug, Clone, Serialize)]
pub struct EqualError {
    /// Wheel-travel NRMSE, a fraction.
    pub error: f64,
    /// Each engine's simulated s per wall s on its Pareto front at that error (log-log
    /// interpolation); None where the front does not reach it.
    pub ours_sim_s_per_wall_s: Option<f64>,
    pub mujoco_sim_s_per_wall_s: Option<f64>,
    /// Ours over MuJoCo's; None out of range.
    pub ratio: Option<f64>,
    /// Ours (the front) over each MuJoCo integrator's alone at that error (along its own
    /// steps), by integrator; None where it does not reach the error.
    pub ratio_to_integrator: std::collections::BTreeMap<String, Option<f64>>,
}

/// The whole study.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub case: String,
    /// What the plot's title says the study is.
    pub title: String,
    pub duration_s: f64,
    pub signals: Vec<String>,
    /// Indices into `signals`: a point's largest error among them is the equal-error
    /// comparison's (the corner: wheel travel alone).
    pub compared: Vec<usize>,
    /// That figure in words.
    pub equal_error_on: String,
    pub reps: usize,
    pub points: Vec<Point>,
    pub converged: Vec<Converged>,
    /// NRMSE of MuJoCo's converged answer against ours, per signal (each from its start).
    pub agreement: Option<Vec<f64>>,
    pub orders: Vec<Order>,
    pub equal_error: Vec<EqualError>,
    /// The goal of issue 41 (≥ 2 at every error of [`EQUAL_ERRORS`]) and whether it is met.
    pub goal_ratio: f64,
    pub goal_met: bool,
    /// Why MuJoCo's rows are missing, if they are.
    pub mujoco_skipped: Option<String>,
    /// The machine's 1-minute load average at the start, when it can be read.
    pub load_average: Option<f64>,
    /// The same study on the whole car ([`super::work_precision_car`]), when it was run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub car: Option<Box<Report>>,
}

/// A signal set on the 1 ms grid: per grid index, the signals when the run landed there.
pub(crate) type Traj = Vec<Option<Vec<f64>>>;

/// A run's trajectory and (when timed) its simulated s per wall s, or why it stopped.
pub(crate) type Run = std::result::Result<(Traj, Option<f64>), String>;

pub(crate) fn grid_len(duration_s: f64) -> usize {
    (duration_s / GRID_S).round() as usize + 1
}

/// RMS over the grid points both have, over `reference`'s standard deviation (all its
/// points), per signal; `from_start` compares each from its first sample.
fn nrmse(run: &Traj, reference: &Traj, from_start: bool) -> Vec<f64> {
    let n = reference.iter().flatten().map(Vec::len).next().unwrap_or(0);
    let origin = |t: &Traj| match (from_start, t.first().cloned().flatten()) {
        (true, Some(v)) => v,
        _ => vec![0.0; n],
    };
    let (o_run, o_ref) = (origin(run), origin(reference));
    (0..n)
        .map(|s| {
            let vals: Vec<f64> = reference
                .iter()
                .flatten()
                .map(|v| v[s] - o_ref[s])
                .collect();
            let n = vals.len().max(1) as f64;
            let mean = vals.iter().sum::<f64>() / n;
            let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            let (mut sum, mut k) = (0.0, 0usize);
            for (a, b) in run.iter().zip(reference) {
                if let (Some(a), Some(b)) = (a, b) {
                    sum += ((a[s] - o_run[s]) - (b[s] - o_ref[s])).powi(2);
                    k += 1;
                }
            }
            (sum / k.max(1) as f64).sqrt() / sd.max(1e-300)
        })
        .collect()
}

fn level_name(a: Accuracy) -> &'static str {
    match a {
        Accuracy::Reference => "reference",
        Accuracy::Fast => "fast",
        Accuracy::Draft => "draft",
    }
}

/// Our corner at `level` and step `dt`: its trajectory on the grid and (with `reps` > 0) its
/// cost, or why it stopped.
fn ours(level: Accuracy, dt: f64, set: &Settings, reps: usize) -> crate::Result<Run> {
    ours_case(
        bench::multibody_case(level, None, true)?,
        SIGNALS.as_slice(),
        dt,
        set,
        reps,
    )
}

/// A case at step `dt`: the named signals on the grid and (with `reps` > 0) the cost of its
/// stepping alone, or why it stopped.
pub(crate) fn ours_case(
    mut c: crate::scene::Case,
    signals: &[&str],
    dt: f64,
    set: &Settings,
    reps: usize,
) -> crate::Result<Run> {
    c.sim.dt_s = dt;
    c.sim.duration_s = set.duration_s;
    let mut plant = super::simulate::build_plant(&c).map_err(crate::Error::usage)?;
    let road = c.road.bind(plant.wheel_sites());
    let idx: Vec<usize> = signals
        .iter()
        .map(|s| {
            plant
                .signals()
                .iter()
                .position(|n| n == s)
                .ok_or_else(|| crate::Error::usage(format!("work-precision: no signal {s}")))
        })
        .collect::<crate::Result<_>>()?;
    let n = (set.duration_s / dt).round() as usize;
    let mut traj: Traj = vec![None; grid_len(set.duration_s)];
    let mut out = vec![0.0; plant.signals().len()];
    let r = super::simulate::step_loop(plant.as_mut(), &road, dt, n, &mut [], |_, t, p, _| {
        let g = t / GRID_S;
        let k = g.round();
        if (g - k).abs() < 1e-6 && (k as usize) < traj.len() {
            p.outputs(&mut out);
            traj[k as usize] = Some(idx.iter().map(|&i| out[i]).collect());
        }
        Ok(())
    });
    if let Err(h) = r {
        return Ok(Err(format!("stopped: {h:?}")));
    }
    if reps == 0 {
        return Ok(Ok((traj, None)));
    }
    let mut wall = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r =
            super::simulate::step_loop(plant.as_mut(), &road, dt, n, &mut [], |_, _, _, _| Ok(()));
        wall = wall.min(t0.elapsed().as_secs_f64());
        std::hint::black_box(plant.signal(0));
        if let Err(h) = r {
            return Ok(Err(format!("stopped: {h:?}")));
        }
    }
    Ok(Ok((traj, Some(n as f64 * dt / wall))))
}

/// MuJoCo through one of the reference scripts (built in), written with its model to a
/// temporary directory: the script's arguments before `--dt`, and the signals its trajectory
/// CSV has after its time column.
pub(crate) struct Mujoco {
    pub(crate) dir: tempfile::TempDir,
    pub(crate) args: Vec<String>,
    pub(crate) signals: usize,
}

impl Mujoco {
    /// The built-in corner through `tests/reference/mujoco_corner.py`.
    fn corner() -> crate::Result<Self> {
        let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
        let io = |e: std::io::Error| crate::Error::usage(format!("work-precision: {e}"));
        let (script, urdf) = (
            dir.path().join("mujoco_corner.py"),
            dir.path().join("corner.urdf"),
        );
        std::fs::write(&script, bench::MUJOCO_SCRIPT).map_err(io)?;
        std::fs::write(&urdf, bench::CORNER_URDF).map_err(io)?;
        let mech = crate::model::urdf::parse(&urdf, bench::CORNER_URDF)?;
        let eq = crate::reduce::equivalent::equivalent(&mech, crate::model::params::G)
            .map_err(crate::Error::usage)?;
        let args = vec![
            script.display().to_string(),
            urdf.display().to_string(),
            "--spring-rate".into(),
            eq.spring_rate_n_per_m.to_string(),
            "--preload".into(),
            eq.spring_preload_n.to_string(),
            "--damping".into(),
            eq.damper_ns_per_m.to_string(),
            "--tire-load".into(),
            eq.tire_load_n.to_string(),
        ];
        Ok(Mujoco {
            dir,
            args,
            signals: SIGNALS.len(),
        })
    }

    /// One run: the trajectory (when `record`) and the cost (when `reps` > 0), or why not.
    fn run(
        &self,
        integrator: &str,
        dt: f64,
        set: &Settings,
        reps: usize,
        record: bool,
    ) -> crate::Result<Run> {
        let csv = self
            .dir
            .path()
            .join(format!("traj_{integrator}_{dt:e}.csv"));
        let ms = (set.duration_s / GRID_S).round() as usize;
        let mut cmd = std::process::Command::new("python3");
        cmd.args(&self.args)
            .args(["--dt", &dt.to_string(), "--integrator", integrator])
            .args(["--steps", &ms.to_string(), "--reps", &reps.to_string()]);
        if record {
            cmd.arg("--trajectory").arg(&csv);
        }
        let v = match bench::python_json(cmd.output())? {
            Ok(v) => v,
            Err(why) => return Ok(Err(why)),
        };
        let cost = if reps > 0 {
            v["steps_per_s"].as_f64().map(|s| s * GRID_S)
        } else {
            None
        };
        let n = self.signals;
        let mut traj: Traj = vec![None; grid_len(set.duration_s)];
        if record {
            let text = std::fs::read_to_string(&csv)
                .map_err(|e| crate::Error::usage(format!("work-precision: {e}")))?;
            for line in text.lines().skip(1) {
                let f: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
                if f.len() < n + 1 {
                    continue;
                }
                let g = f[0] / GRID_S;
                let k = g.round();
                if (g - k).abs() < 1e-6 && (k as usize) < traj.len() {
                    traj[k as usize] = Some(f[1..=n].to_vec());
                }
            }
            if traj
                .iter()
                .any(|v| v.as_ref().is_some_and(|v| v.iter().any(|x| !x.is_finite())))
            {
                return Ok(Err("diverged (non-finite states)".into()));
            }
            if traj.last().is_some_and(Option::is_none) {
                return Ok(Err("stopped before the end".into()));
            }
        }
        Ok(Ok((traj, cost)))
    }
}

/// Whether `python3 -c "import mujoco"` works (else why not).
pub fn mujoco_available() -> std::result::Result<(), String> {
    match std::process::Command::new("python3")
        .args(["-c", "import mujoco"])
        .output()
    {
        Ok(o) if o.status.success() => Ok(()),
        Ok(_) => Err("MuJoCo is not installed (pip install mujoco)".into()),
        Err(e) => Err(format!("python3 cannot be run: {e}")),
    }
}

/// One method's cost at `error` along its own curve (its points over its steps, linear in
/// (log error, log cost) between neighbours); at an error above its coarsest point's, that
/// point's cost (a more accurate answer than asked for is still an answer); None below its
/// finest point's error.
pub fn method_cost_at(points: &[(f64, f64)], error: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(e, c)| e.is_finite() && c.is_finite() && *e > 0.0 && *c > 0.0)
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let first = p.first()?;
    if error < first.0 {
        return None;
    }
    if let Some(w) = p.windows(2).find(|w| error <= w[1].0) {
        let (a, b) = (w[0], w[1]);
        let s = (error.ln() - a.0.ln()) / (b.0.ln() - a.0.ln()).max(1e-300);
        return Some((a.1.ln() + s * (b.1.ln() - a.1.ln())).exp());
    }
    // Above the coarsest point: the best cost among the points that meet the error.
    p.iter().map(|q| q.1).max_by(f64::total_cmp)
}

/// An engine's Pareto front at `error`: the best cost over its methods (each along its own
/// curve, [`method_cost_at`]); None where no method reaches the error.
pub fn front_cost_at(methods: &[Vec<(f64, f64)>], error: f64) -> Option<f64> {
    methods
        .iter()
        .filter_map(|m| method_cost_at(m, error))
        .max_by(f64::total_cmp)
}

/// Least-squares slope of ln y on ln x.
fn slope(xy: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = xy
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The converged answer's check and the smallest errors reported against it.
fn check(
    engine: &str,
    method: &str,
    (dt, reference): (f64, &Traj),
    (half_dt, half): (f64, &Traj),
    points: &[Point],
) -> Converged {
    let change = nrmse(half, reference, false);
    let smallest: Vec<Option<f64>> = (0..change.len())
        .map(|s| {
            points
                .iter()
                .filter(|p| p.engine == engine)
                .filter_map(|p| p.error[s])
                .filter(|e| *e > 0.0)
                .min_by(f64::total_cmp)
        })
        .collect();
    let converged = change
        .iter()
        .zip(&smallest)
        .all(|(c, m)| m.is_none_or(|m| *c < 0.1 * m));
    Converged {
        engine: engine.into(),
        method: method.into(),
        dt_s: dt,
        check_dt_s: half_dt,
        change,
        smallest_error: smallest,
        converged,
    }
}

/// What a study compares: its signals, the equal-error figure and our side's methods.
pub(crate) struct Spec<'a> {
    pub case: String,
    pub title: String,
    pub signals: &'a [&'a str],
    /// The signals whose largest error is the equal-error comparison's.
    pub compared: Vec<usize>,
    /// Those signals in words, for tables and axes (e.g. "wheel travel").
    pub compared_in_words: String,
    /// Our methods' names (the first is the converged answer's method).
    pub ours_methods: Vec<&'a str>,
    /// Our run: method index, step, repetitions (0: untimed).
    pub ours: &'a dyn Fn(usize, f64, usize) -> crate::Result<Run>,
    /// MuJoCo's runner, or why there is none.
    pub mujoco: &'a dyn Fn() -> crate::Result<std::result::Result<Mujoco, String>>,
}

/// Run the corner's study; `progress` hears each run as it starts.
pub fn run(set: &Settings, progress: impl FnMut(&str)) -> crate::Result<Report> {
    let levels = [Accuracy::Reference, Accuracy::Fast, Accuracy::Draft];
    let spec = Spec {
        case: "urdf/quarter_car_double_wishbone.urdf (built in), 20 mm post step at 1 s".into(),
        title: "the corner on a 20 mm post step".into(),
        signals: SIGNALS.as_slice(),
        compared: vec![WHEEL],
        compared_in_words: "wheel travel".into(),
        ours_methods: levels.iter().map(|l| level_name(*l)).collect(),
        ours: &|m, dt, reps| ours(levels[m], dt, set, reps),
        mujoco: &|| match mujoco_available() {
            Ok(()) => Mujoco::corner().map(Ok),
            Err(why) => Ok(Err(why)),
        },
    };
    study(set, &spec, progress)
}

/// The largest error among `compared` (None when any is missing).
fn compared_error(error: &[Option<f64>], compared: &[usize]) -> Option<f64> {
    compared
        .iter()
        .map(|&s| error.get(s).copied().flatten())
        .try_fold(0.0f64, |m, e| e.map(|e| m.max(e)))
}

impl Report {
    /// A point's error in the equal-error comparison (the largest of [`Report::compared`]).
    pub fn compared_error(&self, p: &Point) -> Option<f64> {
        compared_error(&p.error, &self.compared)
    }

    /// The model agreement in the same figure.
    pub fn compared_agreement(&self) -> Option<f64> {
        let a: Vec<Option<f64>> = self.agreement.as_ref()?.iter().copied().map(Some).collect();
        compared_error(&a, &self.compared)
    }
}

/// A study: our methods at their steps and MuJoCo's integrators at theirs, each against its
/// engine's converged answer (checked at half its step), the orders, fronts and ratios.
pub(crate) fn study(
    set: &Settings,
    spec: &Spec,
    mut progress: impl FnMut(&str),
) -> crate::Result<Report> {
    let load = load_average();
    let ns = spec.signals.len();
    let mut points = Vec::new();
    let mut converged = Vec::new();
    // Ours: the converged answer and its check first.
    let fine = |dt: f64| -> crate::Result<Traj> {
        match (spec.ours)(0, dt, 0)? {
            Ok((t, _)) => Ok(t),
            Err(why) => Err(crate::Error::usage(format!(
                "work-precision: the converged answer at {dt:e} s {why}"
            ))),
        }
    };
    progress(&format!(
        "wishbone {} at {:e} s and {:e} s (the converged answer)",
        spec.ours_methods[0],
        set.ours_converged_dt_s,
        set.ours_converged_dt_s / 2.0
    ));
    let ours_ref = fine(set.ours_converged_dt_s)?;
    let ours_half = fine(set.ours_converged_dt_s / 2.0)?;
    let point = |engine: &str, method: &str, dt: f64, r: Run, reference: &Traj| match r {
        Ok((t, cost)) => Point {
            engine: engine.into(),
            method: method.into(),
            dt_s: dt,
            error: nrmse(&t, reference, false).into_iter().map(Some).collect(),
            sim_s_per_wall_s: cost,
            stopped: None,
        },
        Err(why) => Point {
            engine: engine.into(),
            method: method.into(),
            dt_s: dt,
            error: vec![None; ns],
            sim_s_per_wall_s: None,
            stopped: Some(why),
        },
    };
    for (m, name) in spec.ours_methods.iter().enumerate() {
        for &dt in &set.ours_dt_s {
            progress(&format!("wishbone {name} at {dt:e} s"));
            let r = (spec.ours)(m, dt, set.reps.max(1))?;
            points.push(point("wishbone", name, dt, r, &ours_ref));
        }
    }
    converged.push(check(
        "wishbone",
        spec.ours_methods[0],
        (set.ours_converged_dt_s, &ours_ref),
        (set.ours_converged_dt_s / 2.0, &ours_half),
        &points,
    ));
    // MuJoCo.
    let mut agreement = None;
    let mut skipped = None;
    match (spec.mujoco)()? {
        Err(why) => skipped = Some(why),
        Ok(mj) => {
            let dt = set.mujoco_converged_dt_s;
            progress(&format!(
                "mujoco RK4 at {dt:e} s and {:e} s (the converged answer)",
                dt / 2.0
            ));
            let conv = mj.run("RK4", dt, set, 0, true)?;
            let half = mj.run("RK4", dt / 2.0, set, 0, true)?;
            match (conv, half) {
                (Ok((mref, _)), Ok((mhalf, _))) => {
                    for integrator in ["Euler", "implicitfast", "RK4"] {
                        let steps = if integrator == "RK4" {
                            &set.mujoco_rk4_dt_s
                        } else {
                            &set.mujoco_dt_s
                        };
                        for &dt in steps {
                            progress(&format!("mujoco {integrator} at {dt:e} s"));
                            let r = mj.run(integrator, dt, set, set.reps.max(1), true)?;
                            points.push(point("mujoco", integrator, dt, r, &mref));
                        }
                    }
                    converged.push(check(
                        "mujoco",
                        "RK4",
                        (dt, &mref),
                        (dt / 2.0, &mhalf),
                        &points,
                    ));
                    agreement = Some(nrmse(&mref, &ours_ref, true));
                }
                (Err(why), _) | (_, Err(why)) => skipped = Some(why),
            }
        }
    }
    // Orders, fronts, ratios.
    let mut orders = Vec::new();
    let mut methods: Vec<(String, String)> = Vec::new();
    for p in &points {
        let m = (p.engine.clone(), p.method.clone());
        if !methods.contains(&m) {
            methods.push(m);
        }
    }
    for (engine, method) in &methods {
        let of = |s: usize| -> Vec<(f64, f64)> {
            points
                .iter()
                .filter(|p| &p.engine == engine && &p.method == method)
                .filter_map(|p| p.error[s].map(|e| (p.dt_s, e)))
                .collect()
        };
        orders.push(Order {
            engine: engine.clone(),
            method: method.clone(),
            order: (0..ns).map(|s| slope(&of(s))).collect(),
        });
    }
    let curves = |engine: &str| -> Vec<Vec<(f64, f64)>> {
        methods
            .iter()
            .filter(|(e, _)| e == engine)
            .map(|(e, m)| {
                points
                    .iter()
                    .filter(|p| &p.engine == e && &p.method == m)
                    .filter_map(|p| {
                        Some((
                            compared_error(&p.error, &spec.compared)?,
                            p.sim_s_per_wall_s?,
                        ))
                    })
                    .collect()
            })
            .collect()
    };
    let (fo, fm) = (curves("wishbone"), curves("mujoco"));
    let mujoco_methods: Vec<&String> = methods
        .iter()
        .filter(|(e, _)| e == "mujoco")
        .map(|(_, m)| m)
        .collect();
    let equal_error: Vec<EqualError> = EQUAL_ERRORS
        .iter()
        .map(|&e| {
            let (o, m) = (front_cost_at(&fo, e), front_cost_at(&fm, e));
            EqualError {
                error: e,
                ours_sim_s_per_wall_s: o,
                mujoco_sim_s_per_wall_s: m,
                ratio: o.zip(m).map(|(o, m)| o / m),
                ratio_to_integrator: mujoco_methods
                    .iter()
                    .zip(&fm)
                    .map(|(name, curve)| {
                        let r = o.zip(method_cost_at(curve, e)).map(|(o, m)| o / m);
                        (name.to_string(), r)
                    })
                    .collect(),
            }
        })
        .collect();
    let goal_ratio = 2.0;
    let goal_met = equal_error
        .iter()
        .all(|q| q.ratio.is_some_and(|r| r >= goal_ratio));
    Ok(Report {
        case: spec.case.clone(),
        title: spec.title.clone(),
        duration_s: set.duration_s,
        signals: spec.signals.iter().map(|s| s.to_string()).collect(),
        compared: spec.compared.clone(),
        equal_error_on: spec.compared_in_words.clone(),
        reps: set.reps.max(1),
        points,
        converged,
        agreement,
        orders,
        equal_error,
        goal_ratio,
        goal_met,
        mujoco_skipped: skipped,
        load_average: load,
        car: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_best_cost_at_each_error() {
        let slow = vec![(0.01, 100.0), (0.005, 50.0)];
        let fast = vec![(0.02, 200.0), (0.04, 400.0)];
        let f = [slow.clone(), fast];
        assert_eq!(front_cost_at(&f, 0.001), None);
        assert!((front_cost_at(&f, 0.01).unwrap() - 100.0).abs() < 1e-9);
        let mid = method_cost_at(&slow, (0.005f64 * 0.01).sqrt()).unwrap();
        assert!((mid - (50.0f64 * 100.0).sqrt()).abs() < 1e-9);
        // Between the two methods' ranges the slow one's coarsest point holds.
        assert!((front_cost_at(&f, 0.015).unwrap() - 100.0).abs() < 1e-9);
        // In log-log, halfway (the geometric mean of the errors) is the geometric mean of
        // the costs; at 0.03 on this slope-one segment, 200 · 0.03/0.02.
        let half = (0.02f64 * 0.04).sqrt();
        assert!((front_cost_at(&f, half).unwrap() - 200.0f64 * 2f64.sqrt()).abs() < 1e-6);
        assert!((front_cost_at(&f, 0.03).unwrap() - 300.0).abs() < 1e-6);
        assert!((front_cost_at(&f, 1.0).unwrap() - 400.0).abs() < 1e-9);
    }

    #[test]
    fn a_first_order_error_has_slope_one() {
        let s = slope(&[(1.0, 2.0), (0.5, 1.0), (0.25, 0.5)]).unwrap();
        assert!((s - 1.0).abs() < 1e-12);
    }
}
