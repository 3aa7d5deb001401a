//! `EnvCore`: the per-step path of the Gymnasium environments (`wishbone.envs`) in Rust. One
//! call per agent step takes the action as a float64 numpy array, holds it over the plant's
//! `decimation` steps, and hands back the observation, reward, termination and truncation as
//! numpy arrays filled here: no Python list and no numpy arithmetic per step. What is observed
//! and scored (signal indices, scales, weights) is laid out once by the Python side
//! (`wishbone.envs._Layout`, whose own numpy formulas are the reference the tests hold this
//! to).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use wishbone::experiment::simulate::Stepper;
use wishbone::Error;

use crate::{build_stepper, check_watch, driver_input, py_err, repr, run_watched, usage};

/// The reward of a diverged step.
const DIVERGED_REWARD: f64 = -100.0;

/// One term of the cost: `count` consecutive watched signals, weighted `weight`, each mean
/// square over its scale² (`scale` m, m/s² …; `None`: the copy's static tyre load, N, the
/// watched signal's offset too).
#[derive(Clone, Copy)]
struct Term {
    count: usize,
    weight: f64,
    scale: Option<f64>,
}

/// What every copy observes and scores.
struct Layout {
    n_force: usize,
    max_force_n: f64,
    /// The steering-wheel angle at action 1, rad (`None`: no steering action).
    steer_rad: Option<f64>,
    /// The drive force at action 1, N (`None`: no drive action).
    drive_n: Option<f64>,
    decimation: usize,
    obs_idx: Vec<usize>,
    /// The observation positions of the tyre forces, one per `tyre` entry (their static load
    /// taken off).
    obs_tyre: Vec<usize>,
    tyre: Vec<usize>,
    preview_s: Vec<f64>,
    scales: Vec<f64>,
    high: Vec<f64>,
    normalize: bool,
    watch: Vec<usize>,
    terms: Vec<Term>,
    w_effort: f64,
    w_steer: f64,
    /// (signal index, bound): |value| beyond the bound ends the episode.
    limits: Vec<(usize, f64)>,
}

impl Layout {
    fn n_action(&self) -> usize {
        self.n_force + usize::from(self.steer_rad.is_some()) + usize::from(self.drive_n.is_some())
    }
}

/// One copy: its stepper, the static tyre loads (N, ≥ 1) its tyre changes are taken from, each
/// watched signal's offset and 1/scale², and whether it was just reset (the vectorised form's
/// autoreset step holds it).
struct Copy {
    s: Stepper,
    tyre0: Vec<f64>,
    off: Vec<f64>,
    inv2: Vec<f64>,
    hold: bool,
}

impl Copy {
    fn new(s: Stepper, l: &Layout) -> Copy {
        let mut c = Copy {
            s,
            tyre0: Vec::new(),
            off: Vec::new(),
            inv2: Vec::new(),
            hold: false,
        };
        c.statics(l);
        c
    }

    /// The static loads and the watched signals' offsets and scales, from the state now (at
    /// rest after a reset).
    fn statics(&mut self, l: &Layout) {
        let v = self.s.values();
        self.tyre0 = l.tyre.iter().map(|&i| v[i].max(1.0)).collect();
        self.off.clear();
        self.inv2.clear();
        let mut tyre = self.tyre0.iter();
        for t in &l.terms {
            for _ in 0..t.count {
                match t.scale {
                    Some(s) => {
                        self.off.push(0.0);
                        self.inv2.push(1.0 / (s * s));
                    }
                    None => {
                        let f = *tyre.next().unwrap_or(&1.0);
                        self.off.push(f);
                        self.inv2.push(1.0 / (f * f));
                    }
                }
            }
        }
    }

    /// The observation now into `out`: the observed signals, the tyre loads' changes from
    /// static, the road ahead; normalised when asked, NaN as 0, clipped to the bounds.
    fn observe(&self, l: &Layout, out: &mut [f64]) {
        let v = self.s.values();
        let n = l.obs_idx.len();
        for (o, &i) in out[..n].iter_mut().zip(&l.obs_idx) {
            *o = v[i];
        }
        for (&p, f) in l.obs_tyre.iter().zip(&self.tyre0) {
            out[p] -= f;
        }
        let mut j = n;
        for &t in &l.preview_s {
            for z in self.s.road_ahead(t) {
                out[j] = z;
                j += 1;
            }
        }
        for (k, o) in out.iter_mut().enumerate() {
            let x = if l.normalize { *o / l.scales[k] } else { *o };
            *o = if x.is_nan() {
                0.0
            } else {
                x.clamp(-l.high[k], l.high[k])
            };
        }
    }

    /// One agent step with the action `a` (fractions, clipped to ±1 here): (reward, terminated,
    /// truncated, the divergence message). A step past the run's end is refused (an error).
    fn step(
        &mut self,
        l: &Layout,
        a: &[f64],
        u: &mut [f64],
    ) -> wishbone::Result<(f64, bool, bool, Option<String>)> {
        let clip = |x: f64| x.clamp(-1.0, 1.0);
        for (ui, &ai) in u.iter_mut().zip(a) {
            *ui = clip(ai) * l.max_force_n;
        }
        let mut k = l.n_force;
        let mut effort_steer = 0.0;
        if l.steer_rad.is_some() || l.drive_n.is_some() {
            let steer = l.steer_rad.map(|s| {
                let x = clip(a[k]);
                k += 1;
                effort_steer = x * x;
                x * s
            });
            let drive = l.drive_n.map(|d| clip(a[k]) * d);
            self.s.set_driver(driver_input(steer, drive))?;
        }
        let left = self.s.steps_left();
        let n = if left == 0 {
            l.decimation
        } else {
            l.decimation.min(left)
        };
        let ms = match run_watched(&mut self.s, n, Some(u), &l.watch, &self.off) {
            Ok(ms) => ms,
            Err(e @ Error::Diverged { .. }) => {
                return Ok((DIVERGED_REWARD, true, false, Some(e.to_string())));
            }
            Err(e) => return Err(e),
        };
        let mut cost = 0.0;
        let mut j = 0;
        for t in &l.terms {
            if t.count > 0 {
                let m: f64 =
                    (j..j + t.count).map(|i| ms[i] * self.inv2[i]).sum::<f64>() / t.count as f64;
                cost += t.weight * m;
            }
            j += t.count;
        }
        if l.n_force > 0 {
            let e: f64 =
                u.iter().map(|f| (f / l.max_force_n).powi(2)).sum::<f64>() / l.n_force as f64;
            cost += l.w_effort * e;
        }
        cost += l.w_steer * effort_steer;
        let v = self.s.values();
        let over = l.limits.iter().any(|&(i, b)| v[i].abs() > b);
        let truncated = self.s.steps_left() == 0 && !over;
        Ok((-cost, over, truncated, None))
    }
}

/// `obj` as a float64 array of `len` entries (any shape): read in place when it is one, else
/// converted once (numpy.asarray); a one-line `WishboneError` naming the action otherwise, or
/// when an entry is not finite.
fn action(obj: &Bound<'_, PyAny>, len: usize, shape: impl Fn() -> String) -> PyResult<Vec<f64>> {
    let take = |a: &Bound<'_, PyArrayDyn<f64>>| -> PyResult<Vec<f64>> {
        if a.len() != len {
            return Err(usage(format!(
                "action of shape {:?}: the environment takes {} (numbers in [-1, 1])",
                a.shape(),
                shape()
            )));
        }
        // A contiguous array copied at once (under the GIL: no borrow to track), else read
        // through a borrow.
        let v: Vec<f64> = match a.to_vec() {
            Ok(v) => v,
            Err(_) => a.try_readonly()?.as_array().iter().copied().collect(),
        };
        if v.iter().any(|x| !x.is_finite()) {
            return Err(usage(format!(
                "action {v:?}: not a finite number (numbers in [-1, 1])"
            )));
        }
        Ok(v)
    };
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return take(a);
    }
    let np = PyModule::import(obj.py(), "numpy")?;
    let bad = || {
        usage(format!(
            "action {}: numbers in [-1, 1], shape {}",
            repr(obj),
            shape()
        ))
    };
    let a = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| bad())?;
    let a = a.cast_into::<PyArrayDyn<f64>>().map_err(|_| bad())?;
    take(&a)
}

/// The per-step core of `wishbone.envs`' environments: one or more copies of a scene's case
/// (each its own plant and road), an agent step per call with the action held over
/// `decimation` plant steps; observations, rewards, terminations and truncations computed
/// here and returned as numpy arrays.
#[pyclass(unsendable)]
pub(crate) struct EnvCore {
    scene: PathBuf,
    case: Option<String>,
    copies: Vec<Copy>,
    l: Layout,
    u: Vec<f64>,
    /// The threads the vectorised step spreads its copies over (1: the calling thread).
    threads: usize,
    /// The observations per copy.
    n_obs: usize,
}

impl EnvCore {
    fn copy(&self, i: usize) -> PyResult<&Copy> {
        self.copies.get(i).ok_or_else(|| {
            usage(format!(
                "copy {i}: the environment has {}",
                self.copies.len()
            ))
        })
    }

    fn n_obs(&self) -> usize {
        self.n_obs
    }
}

#[pymethods]
impl EnvCore {
    /// One copy per entry of `sets` (`section.key=value` overrides, e.g. `road.seed`), the
    /// layout as `wishbone.envs._Layout` makes it: actuator forces `n_force` at action ±1 ×
    /// `max_force_n` (N), a steering-wheel angle at ±1 × `steer_rad` (rad) and a drive force
    /// at ±1 × `drive_n` (N) when given; the observed signal indices `obs_idx` (`obs_tyre`:
    /// the positions of the tyre forces `tyre`, taken from their static loads), the road
    /// `preview_s` s ahead, `scales` and bounds `high` per observation (`normalize`: divided
    /// by the scales); the cost's `terms` as (count, weight, scale or None for the static
    /// tyre loads) over the watched signal indices `watch`, `w_effort` times the mean square
    /// force fraction, `w_steer` times the square steering fraction; `limits` (signal index,
    /// bound) ending an episode beyond the bound; `validate`: the scene's checks first (a
    /// caller that built the scene's case already can skip them).
    #[new]
    #[pyo3(signature = (scene, sets, *, n_force, max_force_n, steer_rad, drive_n, decimation,
        obs_idx, obs_tyre, tyre, preview_s, scales, high, normalize, watch, terms, w_effort,
        w_steer, limits, case=None, validate=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scene: PathBuf,
        sets: Vec<Vec<String>>,
        n_force: usize,
        max_force_n: f64,
        steer_rad: Option<f64>,
        drive_n: Option<f64>,
        decimation: usize,
        obs_idx: Vec<usize>,
        obs_tyre: Vec<usize>,
        tyre: Vec<usize>,
        preview_s: Vec<f64>,
        scales: Vec<f64>,
        high: Vec<f64>,
        normalize: bool,
        watch: Vec<usize>,
        terms: Vec<(usize, f64, Option<f64>)>,
        w_effort: f64,
        w_steer: f64,
        limits: Vec<(usize, f64)>,
        case: Option<String>,
        validate: bool,
    ) -> PyResult<Self> {
        if sets.is_empty() {
            return Err(usage("an environment needs at least one copy".into()));
        }
        if decimation == 0 {
            return Err(usage("decimation: at least 1".into()));
        }
        let l = Layout {
            n_force,
            max_force_n,
            steer_rad,
            drive_n,
            decimation,
            obs_idx,
            obs_tyre,
            tyre,
            preview_s,
            scales,
            high,
            normalize,
            watch,
            terms: terms
                .into_iter()
                .map(|(count, weight, scale)| Term {
                    count,
                    weight,
                    scale,
                })
                .collect(),
            w_effort,
            w_steer,
            limits,
        };
        let first = build_stepper(&scene, case.as_deref(), &sets[0], validate)?;
        let count = first.names().len();
        let bad_index = l
            .obs_idx
            .iter()
            .chain(&l.tyre)
            .chain(l.limits.iter().map(|(i, _)| i))
            .any(|&i| i >= count);
        if bad_index {
            return Err(usage(format!("a signal index beyond the plant's {count}")));
        }
        check_watch(count, &l.watch, &[], 1)?;
        if first.actuators().len() != l.n_force {
            return Err(usage(format!(
                "{} actuators laid out; the plant has {}",
                l.n_force,
                first.actuators().len()
            )));
        }
        if l.terms.iter().map(|t| t.count).sum::<usize>() != l.watch.len()
            || l.terms
                .iter()
                .filter(|t| t.scale.is_none())
                .map(|t| t.count)
                .sum::<usize>()
                > l.tyre.len()
            || l.obs_tyre.len() != l.tyre.len()
            || l.obs_tyre.iter().any(|&p| p >= l.obs_idx.len())
        {
            return Err(usage(
                "the cost's terms, watched signals and tyres do not agree".into(),
            ));
        }
        let mut copies = vec![Copy::new(first, &l)];
        for s in &sets[1..] {
            copies.push(Copy::new(
                build_stepper(&scene, case.as_deref(), s, false)?,
                &l,
            ));
        }
        let core = EnvCore {
            scene,
            case,
            copies,
            u: vec![0.0; l.n_force],
            l,
            threads: 1,
            n_obs: 0,
        };
        let n =
            core.l.obs_idx.len() + core.l.preview_s.len() * core.copies[0].s.road_ahead(0.0).len();
        let mut core = core;
        core.n_obs = n;
        if core.l.scales.len() != n || core.l.high.len() != n {
            return Err(usage(format!(
                "{n} observations; scales or bounds of another length"
            )));
        }
        Ok(core)
    }

    /// Copy `i` back to static equilibrium at t = 0: rebuilt with `sets` (a new road seed), or
    /// reset in place when `sets` is None; `hold`: the next `step` leaves it where it is
    /// (reward 0: the vectorised form's autoreset step). Returns its observation.
    #[pyo3(signature = (i, sets=None, hold=false))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        i: usize,
        sets: Option<Vec<String>>,
        hold: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.copy(i)?;
        match sets {
            Some(s) => {
                let st = build_stepper(&self.scene, self.case.as_deref(), &s, false)?;
                self.copies[i] = Copy::new(st, &self.l);
            }
            None => {
                self.copies[i].s.reset().map_err(py_err)?;
                self.copies[i].statics(&self.l);
            }
        }
        self.copies[i].hold = hold;
        self.observe1(py, i)
    }

    /// Copy `i`'s observation now.
    fn observe1<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = self.copy(i)?;
        let mut o = vec![0.0; self.n_obs()];
        c.observe(&self.l, &mut o);
        Ok(PyArray1::from_slice(py, &o))
    }

    /// Every copy's observation now (copies × observations).
    fn observe<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.n_obs();
        let out = PyArray2::<f64>::zeros(py, [self.copies.len(), n], false);
        {
            let mut w = out.readwrite();
            let s = w.as_slice_mut().expect("a new C-contiguous array");
            for (c, o) in self.copies.iter().zip(s.chunks_mut(n.max(1))) {
                c.observe(&self.l, o);
            }
        }
        out
    }

    /// One agent step of copy 0 with `action` (fractions in [-1, 1], clipped; one per
    /// actuator, then the steering and drive when laid out): (observation, reward,
    /// terminated, truncated, the divergence message or None). A step past the run's end
    /// raises `WishboneError` before any plant step.
    #[allow(clippy::type_complexity)]
    fn step1<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool, Option<String>)> {
        let na = self.l.n_action();
        let a = self::action(action, na, || format!("({na},)"))?;
        let c = &mut self.copies[0];
        if c.s.steps_left() == 0 {
            c.s.check_steps(self.l.decimation).map_err(py_err)?;
        }
        let (r, term, trunc, status) = c.step(&self.l, &a, &mut self.u).map_err(py_err)?;
        let obs = self.observe1(py, 0)?;
        Ok((obs, r, term, trunc, status))
    }

    /// The threads `step` spreads the copies over, from 1 (the calling thread, the default) to
    /// 64; each thread takes a consecutive run of copies, so the results do not depend on it.
    #[setter]
    fn set_threads(&mut self, n: usize) -> PyResult<()> {
        if !(1..=64).contains(&n) {
            return Err(usage(format!("threads = {n}: from 1 to 64")));
        }
        self.threads = n;
        Ok(())
    }

    /// The threads `step` spreads the copies over.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Refuses `actions` (copies × actions) as `step` would, without stepping.
    fn check_actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let (k, na) = (self.copies.len(), self.l.n_action());
        self::action(actions, k * na, || format!("({k}, {na})")).map(|_| ())
    }

    /// One agent step of every copy, copy `i` with `actions[i]` (copies × actions, fractions
    /// in [-1, 1], clipped): (observations, rewards, terminated, truncated, the divergence
    /// messages, "" where none). A copy held by its reset is not stepped (reward 0, neither
    /// terminated nor truncated); a diverged copy stops where it diverged (reward −100,
    /// terminated). The physics runs without the GIL, on `threads` threads.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Vec<String>,
    )> {
        let (k, na) = (self.copies.len(), self.l.n_action());
        let a = self::action(actions, k * na, || format!("({k}, {na})"))?;
        for (e, c) in self.copies.iter().enumerate() {
            if !c.hold && c.s.steps_left() == 0 {
                c.s.check_steps(self.l.decimation)
                    .map_err(|err| usage(format!("copy {e}: {err}")))?;
            }
        }
        // Each copy's outcome: (reward, terminated, truncated, divergence message).
        let mut out: Vec<(f64, bool, bool, Option<String>)> = vec![(0.0, false, false, None); k];
        let (copies, l) = (&mut self.copies, &self.l);
        let threads = self.threads.clamp(1, k);
        let res: wishbone::Result<()> = py.detach(|| {
            // The copies in `threads` consecutive runs, each on a thread of its own (one: here).
            let chunk = k.div_ceil(threads);
            let run =
                |cs: &mut [Copy], os: &mut [(f64, bool, bool, Option<String>)], first: usize| {
                    let mut u = vec![0.0; l.n_force];
                    for (j, (c, o)) in cs.iter_mut().zip(os.iter_mut()).enumerate() {
                        if c.hold {
                            c.hold = false;
                            continue;
                        }
                        let e = first + j;
                        *o = c.step(l, &a[e * na..(e + 1) * na], &mut u)?;
                    }
                    Ok(())
                };
            if threads == 1 {
                return run(copies, &mut out, 0);
            }
            std::thread::scope(|sc| {
                let handles: Vec<_> = copies
                    .chunks_mut(chunk)
                    .zip(out.chunks_mut(chunk))
                    .enumerate()
                    .map(|(t, (cs, os))| sc.spawn(move || run(cs, os, t * chunk)))
                    .collect();
                handles.into_iter().try_for_each(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Error::usage(
                            "a stepping thread stopped on a panic".to_string(),
                        ))
                    })
                })
            })
        });
        let rew: Vec<f64> = out.iter().map(|o| o.0).collect();
        let term: Vec<bool> = out.iter().map(|o| o.1).collect();
        let trunc: Vec<bool> = out.iter().map(|o| o.2).collect();
        let status: Vec<String> = out.into_iter().map(|o| o.3.unwrap_or_default()).collect();
        res.map_err(py_err)?;
        Ok((
            self.observe(py),
            PyArray1::from_vec(py, rew),
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
            status,
        ))
    }

    /// Copy `i`'s signals now (in the order of `names`).
    fn values<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, self.copy(i)?.s.values()))
    }

    /// Copy `i`'s static tyre loads, N (at least 1), one per tyre laid out.
    fn static_tyre<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.copy(i)?.tyre0))
    }

    /// The road height under each wheel of copy `i`, `ahead_s` s from its now, m.
    fn road_ahead<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        ahead_s: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, self.copy(i)?.s.road_ahead(ahead_s)))
    }

    /// Copy `i`'s time, s.
    fn time(&self, i: usize) -> PyResult<f64> {
        Ok(self.copy(i)?.s.time_s())
    }

    /// The plant steps copy `i` has left before the scene's end.
    fn steps_left(&self, i: usize) -> PyResult<usize> {
        Ok(self.copy(i)?.s.steps_left())
    }

    /// The forces copy `i` applied in its last step, N.
    fn forces<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, self.copy(i)?.s.forces()))
    }

    /// The observations per copy.
    #[getter(n_obs)]
    fn n_obs_py(&self) -> usize {
        self.n_obs()
    }

    fn __len__(&self) -> usize {
        self.copies.len()
    }
}
