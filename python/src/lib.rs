//! `wishbone._wishbone`: the Python front end over the Wishbone library, beside the CLI. Thin:
//! each function loads what the CLI loads, calls the same experiment and hands back plain
//! lists and dicts (the `wishbone` Python package turns them into numpy arrays and pandas
//! DataFrames); the per-step path (`Simulation`, `Batch`, `EnvCore`) takes and returns numpy
//! arrays filled here, no Python list per step. Bad input raises `WishboneError` (a `ValueError`) with the CLI's one-line
//! message; a diverged run raises `DivergedError` with its time and cause.

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use wishbone::experiment::design as ex_design;
use wishbone::experiment::kinematics as ex_kinematics;
use wishbone::experiment::simulate as ex_simulate;
use wishbone::Error;

mod env;

create_exception!(
    _wishbone,
    WishboneError,
    PyValueError,
    "Bad input: a file, key or value to fix (the CLI's exit code 2), with its one-line message."
);
create_exception!(
    _wishbone,
    DivergedError,
    PyRuntimeError,
    "The simulation diverged: args are (message, time_s, cause)."
);

fn py_err(e: Error) -> PyErr {
    match e {
        Error::Diverged {
            ref case,
            time_s,
            ref cause,
        } => {
            let _ = case;
            DivergedError::new_err((e.to_string(), time_s, cause.clone()))
        }
        other => WishboneError::new_err(other.to_string()),
    }
}

fn usage(e: String) -> PyErr {
    WishboneError::new_err(e)
}

/// One case's results: (case, model, columns with `time_s` first, one list per column,
/// metrics by name).
type CaseOut = (
    String,
    String,
    Vec<String>,
    Vec<Vec<f64>>,
    BTreeMap<String, Option<f64>>,
);

/// Run every case of a scene (`sets`: `section.key=value` overrides, as `--set`).
#[pyfunction]
#[pyo3(signature = (scene, sets=Vec::new()))]
fn simulate(py: Python<'_>, scene: PathBuf, sets: Vec<String>) -> PyResult<Vec<CaseOut>> {
    let sc = wishbone::scene::Scene::load(&scene, &sets).map_err(py_err)?;
    ex_simulate::validate(&sc).map_err(py_err)?;
    let results = py.detach(|| ex_simulate::run_scene(&sc)).map_err(py_err)?;
    Ok(results
        .into_iter()
        .map(|r| case_out(&r.record, r.metrics))
        .collect())
}

fn case_out(r: &wishbone::record::Record, metrics: BTreeMap<String, Option<f64>>) -> CaseOut {
    let mut names = vec!["time_s".to_string()];
    names.extend(r.names.iter().cloned());
    let mut cols = vec![r.time.clone()];
    cols.extend(r.columns.iter().cloned());
    (r.case.clone(), r.model.clone(), names, cols, metrics)
}

/// Run every case of a scene on the multibody (corner or car) and on the lumped model
/// derived from it (`wishbone compare`): both models' records (model `multibody` and
/// `quarter_car` or `full_car`), and the comparison's JSON (`--json`).
#[pyfunction]
#[pyo3(signature = (scene, sets=Vec::new()))]
fn compare(py: Python<'_>, scene: PathBuf, sets: Vec<String>) -> PyResult<(Vec<CaseOut>, String)> {
    use wishbone::experiment::compare as ex_compare;
    let sc = wishbone::scene::Scene::load(&scene, &sets).map_err(py_err)?;
    ex_simulate::validate(&sc).map_err(py_err)?;
    let is_car = sc
        .cases
        .iter()
        .any(|c| matches!(c.model, wishbone::scene::ModelSpec::Car(_)));
    if is_car {
        let cmp = py
            .detach(|| ex_compare::run_car(&sc, None, None))
            .map_err(py_err)?;
        let recs = cmp
            .iter()
            .flat_map(|c| {
                [
                    case_out(&c.multibody.record, c.multibody.metrics.clone()),
                    case_out(&c.full_car.record, c.full_car.metrics.clone()),
                ]
            })
            .collect();
        Ok((recs, wishbone::output::compare::car_json(&cmp).to_string()))
    } else {
        let cmp = py.detach(|| ex_compare::run(&sc, None)).map_err(py_err)?;
        let recs = cmp
            .iter()
            .flat_map(|c| {
                [
                    case_out(&c.multibody.record, c.multibody.metrics.clone()),
                    case_out(&c.quarter_car.record, c.quarter_car.metrics.clone()),
                ]
            })
            .collect();
        Ok((recs, wishbone::output::compare::json(&cmp).to_string()))
    }
}

/// Assemble a car file (`wishbone assemble`): its summary and statics as JSON text (the
/// CLI's `--json`), and, with `urdf_out`, the car's URDF written there.
#[pyfunction]
#[pyo3(signature = (car, urdf_out=None))]
fn assemble(car: PathBuf, urdf_out: Option<PathBuf>) -> PyResult<String> {
    let r = wishbone::experiment::assemble::Report::of(&car).map_err(py_err)?;
    if let Some(out) = urdf_out {
        let text = wishbone::model::car::write_urdf(&r.mech);
        wishbone::output::write_atomic(&out, |w| w.write_all(text.as_bytes())).map_err(py_err)?;
    }
    Ok(r.json(&car).to_string())
}

/// The case names of a scene.
#[pyfunction]
#[pyo3(signature = (scene, sets=Vec::new()))]
fn cases(scene: PathBuf, sets: Vec<String>) -> PyResult<Vec<String>> {
    let sc = wishbone::scene::Scene::load(&scene, &sets).map_err(py_err)?;
    Ok(sc.cases.iter().map(|c| c.name.clone()).collect())
}

/// The wheel-travel sweep (`travel` m, MIN < MAX) or, with `rack`, the rack sweep at
/// `at_travel`: (columns, one list per column), the CLI's `--csv` columns.
#[pyfunction]
#[pyo3(signature = (urdf, travel=(-0.08, 0.08), points=33, rack=None, at_travel=0.0))]
fn kinematics(
    urdf: PathBuf,
    travel: (f64, f64),
    points: usize,
    rack: Option<(f64, f64)>,
    at_travel: f64,
) -> PyResult<(Vec<String>, Vec<Vec<f64>>)> {
    let m = wishbone::model::urdf::load(&urdf).map_err(py_err)?;
    let bad = |e: String| usage(format!("{}: {e}", urdf.display()));
    let range = |(a, b): (f64, f64), what: &str| {
        if a.is_finite() && b.is_finite() && a < b {
            Ok((a, b))
        } else {
            Err(usage(format!(
                "{what}: expected (MIN, MAX) in metres with MIN < MAX"
            )))
        }
    };
    ex_kinematics::check_points(points).map_err(|e| usage(format!("points: {e}")))?;
    let columns = |names: &[&str], rows: Vec<Vec<f64>>| {
        let cols = (0..names.len())
            .map(|j| rows.iter().map(|r| r[j]).collect())
            .collect();
        (names.iter().map(|s| s.to_string()).collect(), cols)
    };
    match rack {
        Some(r) => {
            let (a, b) = range(r, "rack")?;
            let rows = ex_kinematics::rack_sweep(&m, a, b, points, at_travel).map_err(bad)?;
            Ok(columns(
                &ex_kinematics::RACK_COLUMNS,
                rows.iter().map(|r| r.values().to_vec()).collect(),
            ))
        }
        None => {
            let (a, b) = range(travel, "travel")?;
            let rows = ex_kinematics::sweep(&m, a, b, points).map_err(bad)?;
            Ok(columns(
                &ex_kinematics::COLUMNS,
                rows.iter().map(|r| r.values().to_vec()).collect(),
            ))
        }
    }
}

/// Check a URDF corner or car: (robot name, link names, joint names, degrees of freedom).
#[pyfunction]
fn check_urdf(urdf: PathBuf) -> PyResult<(String, Vec<String>, Vec<String>, isize)> {
    let m = wishbone::model::urdf::load(&urdf).map_err(py_err)?;
    // The file's links and joints, as `wishbone check` lists them (not the loader's rig).
    let (links, joints) = m.written();
    Ok((
        m.name.clone(),
        links.iter().map(|l| l.name.clone()).collect(),
        joints.iter().map(|j| j.name.clone()).collect(),
        m.dof(),
    ))
}

/// Run a design study (`wishbone design`): the outcome as JSON text, and, with `urdf_out`,
/// the moved corner written there.
#[pyfunction]
#[pyo3(signature = (study, urdf_out=None))]
fn design(study: PathBuf, urdf_out: Option<PathBuf>) -> PyResult<String> {
    let s = ex_design::Study::load(&study).map_err(py_err)?;
    let (m, g) = ex_design::corner(&s).map_err(py_err)?;
    let bad = |e: String| usage(format!("{}: {e}", study.display()));
    let p = ex_design::Problem::new(&s, g).map_err(bad)?;
    let o = ex_design::solve(&p).map_err(bad)?;
    if let Some(out) = urdf_out {
        let new = ex_design::moved_urdf(&s, &m, &o).map_err(py_err)?;
        wishbone::output::write_atomic(&out, |w| w.write_all(new.as_bytes())).map_err(py_err)?;
    }
    serde_json::to_string(&o).map_err(|e| usage(e.to_string()))
}

/// The shipped corner's URDF and the shipped car file, as text (for environments that run
/// without the source tree).
#[pyfunction]
fn builtin_files() -> (String, String) {
    (
        wishbone::experiment::bench::CORNER_URDF.to_string(),
        wishbone::experiment::bench::CAR_TOML.to_string(),
    )
}

/// `obj` as numbers: a float64 numpy array read in place (any shape, flattened in C order),
/// else any sequence of numbers (a list, an array of another dtype) converted once; `what`
/// names it in the error.
fn f64s(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        // A contiguous array copied at once (no borrow to track: copied under the GIL).
        if let Ok(v) = a.to_vec() {
            return Ok(v);
        }
        if let Ok(r) = a.try_readonly() {
            return Ok(r.as_array().iter().copied().collect());
        }
    }
    let np = PyModule::import(obj.py(), "numpy")?;
    let a = np
        .call_method1("asarray", (obj, "float64"))
        .and_then(|a| a.call_method1("reshape", (-1,)))
        .map_err(|_| usage(format!("{what} {}: numbers", repr(obj))))?;
    let a = a.extract::<PyReadonlyArrayDyn<'_, f64>>()?;
    Ok(a.as_array().iter().copied().collect())
}

/// Optional numbers ([`f64s`]): `None` stays `None`.
fn opt_f64s(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<f64>>> {
    match obj {
        Some(o) if !o.is_none() => f64s(o, what).map(Some),
        _ => Ok(None),
    }
}

/// The driver's inputs from Python: `steer_rad` (the steering-wheel angle, rad, left
/// positive) and `drive_n` (the drive or brake force at the wheels, N), each `None` for the
/// scene's own.
fn driver_input(steer_rad: Option<f64>, drive_n: Option<f64>) -> wishbone::plant::DriverInput {
    wishbone::plant::DriverInput {
        steer_wheel_rad: steer_rad,
        drive_n,
    }
}

/// The handling car's file (the passenger car with a 16:1 steering and the Magic Formula
/// tyre, `cars/passenger_handling.toml`) and its tyre's property file (`.tir`), as text.
#[pyfunction]
fn builtin_handling_files() -> (String, String) {
    (
        wishbone::experiment::bench::HANDLING_CAR_TOML.to_string(),
        wishbone::experiment::bench::TIRE_TIR.to_string(),
    )
}

/// One case of a scene stepped from Python: the CLI's stepping loop (road jumps, guards) an
/// output step at a time, the actuator forces from the case's controller or from the caller.
#[pyclass(unsendable)]
struct Simulation {
    stepper: ex_simulate::Stepper,
    scene: PathBuf,
    case: Option<String>,
}

/// Case `case` (default the first) of `scene` loaded with `sets`, at static equilibrium;
/// `validate`: the scene's checks first (every case's plant built once more), which a copy
/// rebuilt on a new road seed of a scene already checked can skip.
fn build_stepper(
    scene: &std::path::Path,
    case: Option<&str>,
    sets: &[String],
    validate: bool,
) -> PyResult<ex_simulate::Stepper> {
    let sc = wishbone::scene::Scene::load(scene, sets).map_err(py_err)?;
    if validate {
        ex_simulate::validate(&sc).map_err(py_err)?;
    }
    let i = match case {
        Some(name) => sc.case_index(name).map_err(py_err)?,
        None => 0,
    };
    ex_simulate::Stepper::new(&sc.cases[i]).map_err(py_err)
}

/// The signal indices `watch` checked against a plant of `count` signals, and `offsets`
/// (empty, or `copies` × one per watched signal).
fn check_watch(count: usize, watch: &[usize], offsets: &[f64], copies: usize) -> PyResult<()> {
    if let Some(&i) = watch.iter().find(|&&i| i >= count) {
        return Err(usage(format!(
            "watch: signal index {i}; the plant reports {count}"
        )));
    }
    if !offsets.is_empty() && offsets.len() != copies * watch.len() {
        return Err(usage(format!(
            "offsets: {} given for {copies} copies × {} watched signals",
            offsets.len(),
            watch.len()
        )));
    }
    Ok(())
}

/// `n` (a Python object) as a count of steps that `stepper` has left before its end: a whole
/// number (an `int` or anything with `__index__`, not a bool) from 0 to its steps left, else
/// a [`WishboneError`] naming what is wrong, before any step (10**30 too, which fits no
/// integer type here).
fn step_count(stepper: &ex_simulate::Stepper, n: &Bound<'_, PyAny>) -> PyResult<usize> {
    if n.is_exact_instance_of::<pyo3::types::PyInt>() {
        if let Ok(k) = n.extract::<usize>() {
            stepper.check_steps(k).map_err(py_err)?;
            return Ok(k);
        }
    }
    let whole = || usage(format!("n = {}: a whole number of steps", repr(n)));
    if n.is_instance_of::<pyo3::types::PyBool>() {
        return Err(whole());
    }
    let i = n.call_method0("__index__").map_err(|_| whole())?;
    if i.lt(0).unwrap_or(false) {
        return Err(usage(format!("n = {}: a number of steps ≥ 0", repr(&i))));
    }
    match i.extract::<usize>() {
        Ok(k) => {
            stepper.check_steps(k).map_err(py_err)?;
            Ok(k)
        }
        Err(_) => Err(py_err(stepper.past_end(repr(&i)))),
    }
}

/// A Python object's `repr`, or `?`.
fn repr(o: &Bound<'_, PyAny>) -> String {
    o.repr().map_or_else(|_| "?".into(), |r| r.to_string())
}

/// `n` steps of `stepper` with `forces` held (or its controllers), returning the mean over
/// the steps of (value − offset)² of each watched signal (`offsets` empty: 0).
fn run_watched(
    stepper: &mut ex_simulate::Stepper,
    n: usize,
    forces: Option<&[f64]>,
    watch: &[usize],
    offsets: &[f64],
) -> wishbone::Result<Vec<f64>> {
    let mut acc = vec![0.0; watch.len()];
    for _ in 0..n {
        stepper.step(forces)?;
        let v = stepper.values();
        for (k, &i) in watch.iter().enumerate() {
            let d = v[i] - offsets.get(k).copied().unwrap_or(0.0);
            acc[k] += d * d;
        }
    }
    if n > 0 {
        acc.iter_mut().for_each(|a| *a /= n as f64);
    }
    Ok(acc)
}

#[pymethods]
impl Simulation {
    /// Load `scene` (with `sets` overrides) and build case `case` (default the first), at
    /// static equilibrium, t = 0.
    #[new]
    #[pyo3(signature = (scene, case=None, sets=Vec::new()))]
    fn new(scene: PathBuf, case: Option<String>, sets: Vec<String>) -> PyResult<Self> {
        Ok(Simulation {
            stepper: build_stepper(&scene, case.as_deref(), &sets, true)?,
            scene,
            case,
        })
    }

    /// Rebuild the case with `sets` in place of the first ones (a new `road.seed`: another
    /// realisation of a random road), at static equilibrium, t = 0.
    fn reseed(&mut self, sets: Vec<String>) -> PyResult<()> {
        self.stepper = build_stepper(&self.scene, self.case.as_deref(), &sets, false)?;
        Ok(())
    }

    /// Back to static equilibrium at t = 0.
    fn reset(&mut self) -> PyResult<()> {
        self.stepper.reset().map_err(py_err)
    }

    /// One output step; `forces` (N, one per actuator, positive extends) replace the case's
    /// controller for this step.
    #[pyo3(signature = (forces=None))]
    fn step(&mut self, forces: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let f = opt_f64s(forces, "forces")?;
        self.stepper.step(f.as_deref()).map_err(py_err)
    }

    /// Set the driver's inputs of a car with tyres in the road's plane, held from the next
    /// step on until set again or reset: `steer_rad` the steering-wheel angle (rad, left
    /// positive; the racks' target at each step's end, a zero-order hold), `drive_n` the drive
    /// (positive) or brake (negative) force at the wheels (N, in place of the speed
    /// controller); `None` gives that input back to the scene.
    #[pyo3(signature = (steer_rad=None, drive_n=None))]
    fn set_driver(&mut self, steer_rad: Option<f64>, drive_n: Option<f64>) -> PyResult<()> {
        self.stepper
            .set_driver(driver_input(steer_rad, drive_n))
            .map_err(py_err)
    }

    /// `n` steps with the same forces (or the controller); stops at the first error. With
    /// `watch` (signal indices), returns the mean over the `n` steps of (value − offset)² for
    /// each (`offsets` default 0): a running cost without a call per step. `n` beyond the
    /// steps left before the scene's end is refused before any step is taken.
    #[pyo3(signature = (n, forces=None, watch=Vec::new(), offsets=Vec::new()))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        n: &Bound<'py, PyAny>,
        forces: Option<&Bound<'py, PyAny>>,
        watch: Vec<usize>,
        offsets: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = step_count(&self.stepper, n)?;
        let f = opt_f64s(forces, "forces")?;
        check_watch(self.stepper.names().len(), &watch, &offsets, 1)?;
        run_watched(&mut self.stepper, n, f.as_deref(), &watch, &offsets)
            .map(|v| PyArray1::from_vec(py, v))
            .map_err(py_err)
    }

    /// Every signal now, in the order of `names` (a new float64 array).
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.stepper.values())
    }

    /// The road height under each wheel `ahead_s` seconds from now, m (a preview).
    fn road_ahead<'py>(&self, py: Python<'py>, ahead_s: f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.stepper.road_ahead(ahead_s))
    }

    #[getter]
    fn names(&self) -> Vec<String> {
        self.stepper.names().to_vec()
    }
    #[getter]
    fn actuators(&self) -> Vec<String> {
        self.stepper.actuators().to_vec()
    }
    /// The forces of the last step, N.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.stepper.forces())
    }
    #[getter]
    fn time(&self) -> f64 {
        self.stepper.time_s()
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.stepper.dt_s()
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.stepper.duration_s()
    }
    /// The steps left before the scene's end.
    #[getter]
    fn steps_left(&self) -> usize {
        self.stepper.steps_left()
    }
    #[getter]
    fn case(&self) -> String {
        self.stepper.case_name().to_string()
    }
}

/// The most copies a [`Batch`] holds, checked before any is built (each its own plant and
/// road, built and held in memory before the first step). The Gymnasium
/// environments bound their `num_envs` lower, per plant.
const MAX_COPIES: usize = 65536;

/// How many steps a batch's copies take in one call: the same for every copy, or one count
/// per copy (0: the copy is not stepped).
#[derive(FromPyObject)]
enum Counts {
    Same(usize),
    Each(Vec<usize>),
}

/// Many copies of one case stepped together in one call (a vectorised environment): each its
/// own plant and road (its own `sets`, e.g. `road.seed`), the same forces layout.
#[pyclass(unsendable)]
struct Batch {
    scene: PathBuf,
    case: Option<String>,
    envs: Vec<ex_simulate::Stepper>,
}

#[pymethods]
impl Batch {
    /// One copy per entry of `sets` (each a list of `section.key=value` overrides).
    #[new]
    #[pyo3(signature = (scene, sets, case=None))]
    fn new(scene: PathBuf, sets: Vec<Vec<String>>, case: Option<String>) -> PyResult<Self> {
        if sets.is_empty() {
            return Err(usage("a batch needs at least one copy".into()));
        }
        if sets.len() > MAX_COPIES {
            return Err(usage(format!(
                "{} copies asked: a batch holds at most {MAX_COPIES}",
                sets.len()
            )));
        }
        let envs = sets
            .iter()
            .map(|s| build_stepper(&scene, case.as_deref(), s, true))
            .collect::<PyResult<_>>()?;
        Ok(Batch { scene, case, envs })
    }

    /// Rebuild copy `i` with `sets` (a new road seed), at static equilibrium, t = 0.
    fn reset(&mut self, i: usize, sets: Vec<String>) -> PyResult<()> {
        if i >= self.envs.len() {
            return Err(usage(format!(
                "copy {i}: the batch has {}",
                self.envs.len()
            )));
        }
        self.envs[i] = build_stepper(&self.scene, self.case.as_deref(), &sets, false)?;
        Ok(())
    }

    /// `n` steps of every copy (`n` a count, or one count per copy), copy `i` with forces
    /// `forces[i·m .. (i+1)·m]` (m actuators) held. Returns every copy's signals after the
    /// steps (flat, copy-major), the mean over the steps of (value − offset)² for each
    /// watched signal index (flat, copy-major; `offsets` one per copy and watched signal,
    /// default 0), and per copy the divergence message or an empty string (a diverged copy
    /// stops where it diverged). Copies whose `hold` entry is true, or whose count is 0, are
    /// not stepped (a copy just reset). A count beyond a copy's steps left before the scene's
    /// end is refused before any copy steps.
    #[pyo3(signature = (forces, n, watch=Vec::new(), offsets=None, hold=Vec::new()))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        forces: &Bound<'py, PyAny>,
        n: Counts,
        watch: Vec<usize>,
        offsets: Option<&Bound<'py, PyAny>>,
        hold: Vec<bool>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Vec<String>,
    )> {
        let forces = f64s(forces, "forces")?;
        let offsets = opt_f64s(offsets, "offsets")?.unwrap_or_default();
        let m = self.envs[0].actuators().len();
        let count = self.envs[0].names().len();
        let k = self.envs.len();
        if forces.len() != k * m {
            return Err(usage(format!(
                "{} forces given; the batch needs {k} copies × {m} actuators",
                forces.len()
            )));
        }
        check_watch(count, &watch, &offsets, k)?;
        // Bad forces refused before any copy steps (a copy's own refusal would read as its
        // divergence).
        if let Some(x) = forces.iter().find(|x| !x.is_finite()) {
            return Err(usage(format!("actuator force {x}: not finite")));
        }
        if !hold.is_empty() && hold.len() != k {
            return Err(usage(format!("hold: {} given for {k} copies", hold.len())));
        }
        let counts: Vec<usize> = match n {
            Counts::Same(n) => vec![n; k],
            Counts::Each(c) if c.len() == k => c,
            Counts::Each(c) => {
                return Err(usage(format!("n: {} counts given for {k} copies", c.len())))
            }
        };
        let held = |e: usize| hold.get(e).copied().unwrap_or(false) || counts[e] == 0;
        for (e, stepper) in self.envs.iter().enumerate() {
            if !held(e) {
                stepper
                    .check_steps(counts[e])
                    .map_err(|err| usage(format!("copy {e}: {err}")))?;
            }
        }
        let w = watch.len();
        let mut values = Vec::with_capacity(k * count);
        let mut ms = vec![0.0; k * w];
        let mut status = vec![String::new(); k];
        let envs = &mut self.envs;
        py.detach(|| {
            for (e, stepper) in envs.iter_mut().enumerate() {
                if !held(e) {
                    let off = if offsets.is_empty() {
                        &[][..]
                    } else {
                        &offsets[e * w..(e + 1) * w]
                    };
                    let f = &forces[e * m..(e + 1) * m];
                    match run_watched(stepper, counts[e], Some(f), &watch, off) {
                        Ok(acc) => ms[e * w..(e + 1) * w].copy_from_slice(&acc),
                        Err(err) => status[e] = err.to_string(),
                    }
                }
                values.extend_from_slice(stepper.values());
            }
        });
        Ok((
            PyArray1::from_vec(py, values),
            PyArray1::from_vec(py, ms),
            status,
        ))
    }

    /// Every copy's signals now (flat, copy-major).
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .envs
            .iter()
            .flat_map(|s| s.values().iter().copied())
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// The road height under each wheel of copy `i`, `ahead_s` seconds from its now, m.
    fn road_ahead(&self, i: usize, ahead_s: f64) -> PyResult<Vec<f64>> {
        match self.envs.get(i) {
            Some(s) => Ok(s.road_ahead(ahead_s)),
            None => Err(usage(format!(
                "copy {i}: the batch has {}",
                self.envs.len()
            ))),
        }
    }

    /// The time of copy `i`, s.
    fn time(&self, i: usize) -> f64 {
        self.envs.get(i).map_or(f64::NAN, |s| s.time_s())
    }

    /// The steps copy `i` has left before the scene's end.
    fn steps_left(&self, i: usize) -> PyResult<usize> {
        match self.envs.get(i) {
            Some(s) => Ok(s.steps_left()),
            None => Err(usage(format!(
                "copy {i}: the batch has {}",
                self.envs.len()
            ))),
        }
    }

    #[getter]
    fn names(&self) -> Vec<String> {
        self.envs[0].names().to_vec()
    }
    #[getter]
    fn actuators(&self) -> Vec<String> {
        self.envs[0].actuators().to_vec()
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.envs[0].dt_s()
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.envs[0].duration_s()
    }
    fn __len__(&self) -> usize {
        self.envs.len()
    }
}

#[pymodule]
fn _wishbone(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WishboneError", m.py().get_type::<WishboneError>())?;
    m.add("DivergedError", m.py().get_type::<DivergedError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(cases, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(assemble, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(check_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_files, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_handling_files, m)?)?;
    m.add_class::<Simulation>()?;
    m.add_class::<Batch>()?;
    m.add_class::<env::EnvCore>()?;
    Ok(())
}
