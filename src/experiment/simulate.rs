//! Simulate the cases of a scene: step a plant under its road and controller, record the
//! signals at the output rate, and evaluate metrics.

use std::collections::BTreeMap;

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::metrics::{self, Context};
use crate::plant::{self, DrawnPlant, Mode, Plant};
use crate::record::Record;
use crate::road::WheelRoad;
use crate::scene::{Case, ModelSpec, Scene};

/// Set (by a Ctrl-C handler) to stop every running simulation at its next step; the run then
/// returns [`Error::Interrupted`] so that outputs such as a recording are closed properly.
pub static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The outcome of one case.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub record: Record,
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Static equilibrium (name, value): deflections m, forces N.
    pub statics: Vec<(String, f64)>,
    pub modes: Vec<Mode>,
    pub ctx: Context,
    /// 3D frames (time s, frame) when asked for.
    pub frames: Vec<(f64, crate::plant::Frame3d)>,
}

/// Build the plant of a case.
pub fn build_plant(case: &Case) -> std::result::Result<Box<dyn Plant>, String> {
    build(case).map(Built::into_plant)
}

/// Build the plant of a case, keeping what it can draw.
pub fn build(case: &Case) -> std::result::Result<Built, String> {
    let integ = case.sim.integrator;
    let plain = |p: std::result::Result<Box<dyn Plant>, String>| p.map(Built::Plain);
    match &case.model {
        ModelSpec::QuarterCar(p) => plain(plant::quarter_car::build(p, integ)),
        ModelSpec::HalfCar(p) => plain(plant::half_car::build(
            p,
            false,
            case.accel_x.clone(),
            integ,
        )),
        ModelSpec::HalfCar4(p) => {
            plain(plant::half_car::build(p, true, case.accel_x.clone(), integ))
        }
        ModelSpec::FullCar(p) => plain(plant::full_car::build(
            p,
            [case.accel_x.clone(), case.accel_y.clone()],
            integ,
        )),
        ModelSpec::Car(c) => {
            let base = if c.reduced && c.tire.is_some() {
                plant::car::handling_options(c.gravity_mps2)
            } else if c.reduced {
                plant::car::tree_options(c.gravity_mps2)
            } else {
                plant::car::maximal_options(c.gravity_mps2)
            };
            let opts = plant::multibody::Options {
                solver_iterations: c.solver_iterations.unwrap_or(base.solver_iterations),
                pgs_iterations: c.pgs_iterations.unwrap_or(base.pgs_iterations),
                force_steps: c.force_steps.unwrap_or(base.force_steps),
                contact: if c.surface {
                    plant::multibody::Contact::Surface
                } else {
                    plant::multibody::Contact::Post
                },
                ..base
            };
            let handling = c.tire.as_ref().map(|t| plant::car::HandlingSpec {
                tire: t.clone(),
                linearised: c.linear_tires,
                road_friction: c.road_friction,
                rigid_kinematics: c.rigid_kinematics,
                steering: case
                    .steer_wheel
                    .clone()
                    .unwrap_or(plant::car::Steering::None),
                speed: case
                    .speed
                    .as_ref()
                    .map_or(crate::road::Shape::Flat, |s| s.0.clone()),
                coast: case.speed.as_ref().is_some_and(|s| s.1),
                drive: c.spec.drive_axle(),
            });
            let mut p =
                plant::car::CarPlant::with_handling(&c.spec, &c.front, &c.rear, opts, handling)?;
            if let Some(k) = c.patch {
                p.hold_patches(k, [case.accel_x.clone(), case.accel_y.clone()]);
            }
            Ok(Built::Drawn(Box::new(p)))
        }
        ModelSpec::Linearised(l) => plain(plant::linearised::build(&l.model, l.effects, integ)),
        ModelSpec::Bicycle(b) => plain(
            plant::bicycle::BicyclePlant::new(
                (**b).clone(),
                case.steer_wheel
                    .as_ref()
                    .unwrap_or(&plant::car::Steering::None),
                case.speed
                    .as_ref()
                    .map_or(crate::road::Shape::Flat, |s| s.0.clone()),
            )
            .map(|p| Box::new(p) as Box<dyn Plant>),
        ),
        ModelSpec::Multibody(m) => {
            let (steps, pgs) = m.params.solver();
            let opts = plant::multibody::Options {
                gravity: m.params.gravity_mps2,
                merge_wheel: m.params.fold_wheel,
                contact: match m.params.road_contact {
                    crate::model::params::RoadContact::Post => plant::multibody::Contact::Post,
                    crate::model::params::RoadContact::Surface => {
                        plant::multibody::Contact::Surface
                    }
                },
                ..plant::multibody::Options::corner(steps, pgs)
            };
            let mut p = plant::multibody::MultibodyPlant::new(m.mechanism.clone(), opts)?;
            if m.mechanism.rack.is_some() {
                p.set_steering(case.steer.clone())?;
            }
            Ok(Built::Drawn(Box::new(p)))
        }
    }
}

/// A controller per actuator and the index of the signal each measures.
pub fn bind_controllers<P: Plant + ?Sized>(
    case: &Case,
    plant: &P,
) -> std::result::Result<Vec<(Controller, Option<usize>)>, String> {
    let acts = plant.actuators();
    let (acc, vel) = if acts.len() == 1 {
        ("body_az_mps2", "body_vz_mps")
    } else {
        ("{a}_body_az_mps2", "{a}_body_vz_mps")
    };
    acts.iter()
        .map(|a| {
            let ctrl = case.controller.build();
            let idx = match case.controller.signal(acc, vel) {
                None => None,
                Some(sig) => {
                    let sig = sig.replace("{a}", a);
                    let i = plant
                        .signals()
                        .iter()
                        .position(|s| *s == sig)
                        .ok_or_else(|| {
                            format!(
                                "the controller measures '{sig}', which {} does not report",
                                plant.kind()
                            )
                        })?;
                    Some(i)
                }
            };
            Ok((ctrl, idx))
        })
        .collect()
}

/// Why [`step_loop`] stopped before its last step.
#[derive(Debug)]
pub enum Halt {
    /// The plant could not be set up for this run (its reset, or a road too short).
    Setup(String),
    /// The state left what the plant can represent: the time (s) and what happened.
    Diverged { time_s: f64, what: String },
    /// Ctrl-C, at this time (s).
    Interrupted { time_s: f64 },
    /// The observer's own error.
    Observer(Error),
}

/// Where [`step_loop`] calls its observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    /// After the reset, at t = 0.
    Start,
    /// After step `k` (0-based), at t = (k + 1)·dt.
    Step(usize),
}

/// Whether every wheel's road is defined for a run of `t_end` s (a sampled profile ends; a
/// run beyond it would see a made-up road); the error says where it ends.
fn road_covers(road: &WheelRoad, t_end: f64) -> std::result::Result<(), String> {
    match road.defined_until_s() {
        Some(until) if until < t_end - 1e-9 * t_end.max(1.0) => Err(format!(
            "road: the profile ends at t = {until:.3} s under a wheel but the run lasts \
             {t_end} s; lengthen the profile or shorten sim.duration_s"
        )),
        _ => Ok(()),
    }
}

/// The one stepping loop of every experiment, benchmark and test: reset `plant` to its static
/// equilibrium, then `n` steps of `dt` under `road`, each controller updated from its signal
/// before the step, each step split at the road's exact jumps (applied at their instant), the
/// divergence guards after every step. `after(at, t, plant, controllers)` sees the state at
/// t = 0 ([`At::Start`]) and after each step. Refuses a road whose sampled profile ends
/// before the run does.
pub fn step_loop<P: Plant + ?Sized>(
    plant: &mut P,
    road: &WheelRoad,
    dt: f64,
    n: usize,
    ctrls: &mut [(Controller, Option<usize>)],
    mut after: impl FnMut(At, f64, &P, &[(Controller, Option<usize>)]) -> Result<()>,
) -> std::result::Result<(), Halt> {
    road_covers(road, n as f64 * dt).map_err(Halt::Setup)?;
    plant.reset(road, dt).map_err(Halt::Setup)?;
    ctrls.iter_mut().for_each(|c| c.0.reset());
    after(At::Start, 0.0, plant, ctrls).map_err(Halt::Observer)?;
    let mut u = vec![0.0; plant.actuators().len()];
    let jumps = road.jumps().to_vec();
    let mut next_jump = 0;
    for k in 0..n {
        update_controllers(ctrls, plant, dt, &mut u);
        let t1 = advance(plant, road, &jumps, &mut next_jump, k, dt, &u)?;
        after(At::Step(k), t1, plant, ctrls).map_err(Halt::Observer)?;
    }
    Ok(())
}

/// Each actuator's force from its controller, on the signal it measures before the step.
fn update_controllers<P: Plant + ?Sized>(
    ctrls: &mut [(Controller, Option<usize>)],
    plant: &P,
    dt: f64,
    u: &mut [f64],
) {
    for (ui, (c, idx)) in u.iter_mut().zip(ctrls.iter_mut()) {
        if let Some(i) = idx {
            *ui = c.update(plant.signal(*i), dt);
        }
    }
}

/// Output step `k` (from k·dt to (k + 1)·dt) of `plant` with the actuator forces `u` held:
/// split at the road's exact jumps (applied at their instant; `next_jump` the first not yet
/// applied), then closed and checked by the divergence guards and for Ctrl-C. Returns the
/// step's end time, s.
fn advance<P: Plant + ?Sized>(
    plant: &mut P,
    road: &WheelRoad,
    jumps: &[crate::road::Jump],
    next_jump: &mut usize,
    k: usize,
    dt: f64,
    u: &[f64],
) -> std::result::Result<f64, Halt> {
    let t = k as f64 * dt;
    let t1 = (k + 1) as f64 * dt;
    let mut ta = t;
    while *next_jump < jumps.len() && jumps[*next_jump].time_s <= t1 {
        let j = jumps[*next_jump];
        if j.time_s > ta {
            plant.step(ta, j.time_s - ta, road, u);
            ta = j.time_s;
        }
        plant.jump(j.wheel, j.dz_m);
        *next_jump += 1;
    }
    if t1 > ta {
        plant.step(ta, t1 - ta, road, u);
    }
    if let Some(what) = plant.close_step(dt) {
        return Err(Halt::Diverged { time_s: t1, what });
    }
    if INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Halt::Interrupted { time_s: t1 });
    }
    Ok(t1)
}

/// A case stepped by its caller one output step at a time — the loop of [`step_loop`] (road
/// jumps, guards), with the actuator forces from the case's controllers or from the caller
/// (a controller of its own: LQR, MPC, a learned policy). For front ends that close the loop
/// outside the library (Python).
pub struct Stepper {
    case: Case,
    plant: Box<dyn Plant>,
    road: WheelRoad,
    jumps: Vec<crate::road::Jump>,
    next_jump: usize,
    ctrls: Vec<(Controller, Option<usize>)>,
    u: Vec<f64>,
    /// Whether any step so far took the caller's forces (a divergence then blames the loop
    /// closed outside, not the time step).
    driven: bool,
    k: usize,
    out: Vec<f64>,
}

impl Stepper {
    /// Build the case's plant, road and controllers and reset to static equilibrium at t = 0.
    pub fn new(case: &Case) -> Result<Stepper> {
        let plant = build_plant(case).map_err(Error::usage)?;
        let road = case.road.bind(plant.wheel_sites());
        let ctrls = bind_controllers(case, plant.as_ref()).map_err(Error::usage)?;
        let mut s = Stepper {
            case: case.clone(),
            jumps: road.jumps().to_vec(),
            road,
            next_jump: 0,
            u: vec![0.0; plant.actuators().len()],
            ctrls,
            driven: false,
            k: 0,
            out: vec![0.0; plant.signals().len()],
            plant,
        };
        s.reset()?;
        Ok(s)
    }

    /// Back to static equilibrium at t = 0, the controllers reset.
    pub fn reset(&mut self) -> Result<()> {
        let dt = self.case.sim.dt_s;
        let setup = |e: String| halted(&self.case, false, Halt::Setup(e));
        self.plant.check_dt(dt).map_err(setup)?;
        self.plant.reset(&self.road, dt).map_err(setup)?;
        self.ctrls.iter_mut().for_each(|c| c.0.reset());
        self.next_jump = 0;
        self.k = 0;
        self.driven = false;
        self.u.iter_mut().for_each(|u| *u = 0.0);
        self.plant.outputs(&mut self.out);
        Ok(())
    }

    /// The steps left before the case's end (`sim.duration_s` over `sim.dt_s`, rounded, as
    /// the CLI's run takes): a stepped case never runs past it.
    pub fn steps_left(&self) -> usize {
        self.case.sim.steps().saturating_sub(self.k)
    }

    /// Refuses `n` steps from now when they would go past the case's end (a usage error
    /// naming the steps left), before any is taken.
    pub fn check_steps(&self, n: usize) -> Result<()> {
        if n <= self.steps_left() {
            Ok(())
        } else {
            Err(self.past_end(n))
        }
    }

    /// The error for `n` steps from now that go past the case's end (`n` as the caller wrote
    /// it: a count beyond any integer type too).
    pub fn past_end(&self, n: impl std::fmt::Display) -> Error {
        Error::usage(format!(
            "case '{}': {n} step(s) from t = {} s go past the run's end at sim.duration_s = {} s; \
             {} step(s) of {} s are left (reset() starts again at t = 0)",
            self.case.name,
            self.time_s(),
            self.case.sim.duration_s,
            self.steps_left(),
            self.case.sim.dt_s
        ))
    }

    /// One output step: with `forces` (N, one per actuator, positive extends) when given,
    /// else the case's controllers. A diverged state stops with the time and the cause; a
    /// step past the case's end (see [`Stepper::steps_left`]) is refused.
    pub fn step(&mut self, forces: Option<&[f64]>) -> Result<()> {
        self.check_steps(1)?;
        let dt = self.case.sim.dt_s;
        road_covers(&self.road, (self.k + 1) as f64 * dt)
            .map_err(|e| halted(&self.case, false, Halt::Setup(e)))?;
        match forces {
            Some(f) => {
                if f.len() != self.u.len() {
                    return Err(Error::usage(format!(
                        "{} actuator force(s) given; the plant has {} ({})",
                        f.len(),
                        self.u.len(),
                        self.plant.actuators().join(", ")
                    )));
                }
                if let Some(x) = f.iter().find(|x| !x.is_finite()) {
                    return Err(Error::usage(format!("actuator force {x}: not finite")));
                }
                self.u.copy_from_slice(f);
                self.driven = true;
            }
            None => update_controllers(&mut self.ctrls, self.plant.as_ref(), dt, &mut self.u),
        }
        advance(
            self.plant.as_mut(),
            &self.road,
            &self.jumps,
            &mut self.next_jump,
            self.k,
            dt,
            &self.u,
        )
        .map_err(|h| halted(&self.case, self.driven, h))?;
        self.k += 1;
        self.plant.outputs(&mut self.out);
        Ok(())
    }

    /// Set the driver's inputs from outside, held from the next step on until set again or
    /// [`Stepper::reset`] (see [`crate::plant::DriverInput`]: the steering-wheel angle in rad,
    /// left positive, and the drive or brake force at the wheels in N, positive forward); a
    /// usage error when the plant takes none (only the car with tyres in the road's plane
    /// does) or an input is not finite.
    pub fn set_driver(&mut self, input: crate::plant::DriverInput) -> Result<()> {
        self.plant
            .set_driver(input)
            .map_err(|e| Error::usage(format!("case '{}': {e}", self.case.name)))
    }

    /// The case's name.
    pub fn case_name(&self) -> &str {
        &self.case.name
    }

    /// Time now, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.case.sim.dt_s
    }

    /// The output step, s.
    pub fn dt_s(&self) -> f64 {
        self.case.sim.dt_s
    }

    /// The case's duration, s.
    pub fn duration_s(&self) -> f64 {
        self.case.sim.duration_s
    }

    /// Signal names (with units), in the order of [`Stepper::values`].
    pub fn names(&self) -> &[String] {
        self.plant.signals()
    }

    /// Every signal now.
    pub fn values(&self) -> &[f64] {
        &self.out
    }

    /// The actuators' names.
    pub fn actuators(&self) -> &[String] {
        self.plant.actuators()
    }

    /// The forces applied in the last step, N.
    pub fn forces(&self) -> &[f64] {
        &self.u
    }

    /// The road height under each wheel (m) `ahead_s` seconds from now (a preview).
    pub fn road_ahead(&self, ahead_s: f64) -> Vec<f64> {
        let n = self.road.wheel_count();
        let (mut z, mut vz) = (vec![0.0; n], vec![0.0; n]);
        self.road
            .sample(self.time_s() + ahead_s, false, &mut z, &mut vz);
        z
    }
}

/// Receives a run's results while it is computed, in batches (a live viewer, or a recording
/// that keeps what was computed before an interruption).
pub trait Live: Sync {
    /// A batch of case `case`: its samples since the last batch (every signal, as the final
    /// record has them) and its 3D frames since the last batch.
    fn batch(
        &self,
        case: &str,
        part: &Record,
        frames: &[(f64, crate::plant::Frame3d)],
    ) -> Result<()>;
}

/// Samples per live batch (5 s at 1 kHz output, a fraction of a second of computing for a
/// corner): each batch is one chunk per plotted signal and 3D entity in a recording, and a
/// chunk's schema weighs as much as hundreds of its samples. `output::decimate`'s buckets
/// divide it.
pub const LIVE_BATCH: usize = 5000;

/// Run one case on `plant`; the record holds every output sample.
pub fn run(case: &Case, plant: &mut dyn Plant) -> Result<Record> {
    run_observed(case, plant, None, |_| None, None).map(|r| r.0)
}

/// 3D frames: (time s, frame).
pub type Frames = Vec<(f64, crate::plant::Frame3d)>;

/// A case's plant as built: one that only steps, or one that can also be drawn.
pub enum Built {
    Plain(Box<dyn Plant>),
    Drawn(Box<dyn DrawnPlant>),
}

impl Built {
    /// The plant, whichever it is.
    pub fn into_plant(self) -> Box<dyn Plant> {
        match self {
            Built::Plain(p) => p,
            Built::Drawn(p) => p,
        }
    }
}

/// Run one case on `plant`, handing every batch of results to `live` as it is computed (and
/// what was computed before an interruption or a divergence, before the error returns), with
/// its 3D frames every `visual_dt` s when the plant can be drawn.
pub fn run_live(
    case: &Case,
    plant: &mut Built,
    visual_dt: Option<f64>,
    live: Option<&dyn Live>,
) -> Result<(Record, Frames)> {
    match plant {
        Built::Plain(p) => run_observed(case, p.as_mut(), None, |_| None, live),
        Built::Drawn(p) => run_observed(case, p.as_mut(), visual_dt, |p| Some(p.frame3d()), live),
    }
}

/// The recording loop over any plant: `frame` draws it (or not) every `visual_dt` s.
fn run_observed<P: Plant + ?Sized>(
    case: &Case,
    plant: &mut P,
    visual_dt: Option<f64>,
    frame: fn(&P) -> Option<crate::plant::Frame3d>,
    live: Option<&dyn Live>,
) -> Result<(Record, Frames)> {
    let dt = case.sim.dt_s;
    plant
        .check_dt(dt)
        .map_err(|m| Error::usage(format!("case '{}': sim.dt_s: {m}", case.name)))?;
    let road: WheelRoad = case.road.bind(plant.wheel_sites());
    let mut ctrls = bind_controllers(case, plant)
        .map_err(|m| Error::usage(format!("case '{}': controller: {m}", case.name)))?;
    let n = case.sim.steps();
    let decim = case.sim.decimation();
    let names = plant.signals().to_vec();
    let w = plant.snapshot_len();
    let mut snaps: Vec<f64> = Vec::with_capacity((n / decim + 1) * w);
    let mut times: Vec<f64> = Vec::with_capacity(n / decim + 1);
    let mut snap = vec![0.0; w];
    // The controller's P, I and D terms (N) of the first actuator, recorded beside the signals.
    let active = ctrls.first().is_some_and(|c| c.1.is_some());
    let mut terms: [Vec<f64>; 3] = Default::default();
    let every = visual_dt.map(|v| ((v / dt).round() as usize).max(1));
    let mut frames = Vec::new();
    // Live batches: samples and frames sent so far.
    let (mut sent, mut sent_frames) = (0usize, 0usize);
    let flush = |plant: &P,
                 snaps: &[f64],
                 times: &[f64],
                 terms: &[Vec<f64>; 3],
                 frames: &[(f64, crate::plant::Frame3d)],
                 sent: &mut usize,
                 sent_frames: &mut usize|
     -> Result<()> {
        let Some(live) = live else { return Ok(()) };
        let mut part = Record {
            case: case.name.clone(),
            model: plant.kind().to_string(),
            names: plant.signals().to_vec(),
            time: times[*sent..].to_vec(),
            columns: plant.signals_from_snapshots(&snaps[*sent * w..]),
        };
        if active {
            for (name, col) in ["ctrl_p_n", "ctrl_i_n", "ctrl_d_n"].iter().zip(terms) {
                part.add_column(name, col[*sent..].to_vec());
            }
        }
        live.batch(&case.name, &part, &frames[*sent_frames..])?;
        *sent = times.len();
        *sent_frames = frames.len();
        Ok(())
    };
    let halt = step_loop(plant, &road, dt, n, &mut ctrls, |at, t1, plant, ctrls| {
        let k = match at {
            At::Start => {
                plant.snapshot(&mut snap);
                snaps.extend_from_slice(&snap);
                times.push(0.0);
                if active {
                    terms.iter_mut().for_each(|t| t.push(0.0));
                }
                if every.is_some() {
                    if let Some(f) = frame(plant) {
                        frames.push((0.0, f));
                    }
                }
                return Ok(());
            }
            At::Step(k) => k,
        };
        if (k + 1) % decim == 0 {
            plant.snapshot(&mut snap);
            snaps.extend_from_slice(&snap);
            times.push(t1);
            if active {
                let tm = ctrls[0].0.terms();
                for (col, v) in terms.iter_mut().zip(tm) {
                    col.push(v);
                }
            }
        }
        if let Some(e) = every {
            if (k + 1) % e == 0 {
                if let Some(f) = frame(plant) {
                    frames.push((t1, f));
                }
            }
        }
        if live.is_some() && times.len() - sent >= LIVE_BATCH {
            flush(
                plant,
                &snaps,
                &times,
                &terms,
                &frames,
                &mut sent,
                &mut sent_frames,
            )?;
        }
        Ok(())
    });
    // The rest, whether the run completed or stopped.
    flush(
        plant,
        &snaps,
        &times,
        &terms,
        &frames,
        &mut sent,
        &mut sent_frames,
    )?;
    halt.map_err(|h| halted(case, false, h))?;
    let columns = plant.signals_from_snapshots(&snaps);
    for (name, col) in names.iter().zip(&columns) {
        if let Some(i) = col.iter().position(|v| !v.is_finite()) {
            return Err(diverged(
                case,
                false,
                times[i],
                format!("{name} is not finite"),
            ));
        }
    }
    let mut rec = Record {
        case: case.name.clone(),
        model: plant.kind().to_string(),
        names,
        time: times,
        columns,
    };
    if active {
        let [p, i, d] = terms;
        rec.add_column("ctrl_p_n", p);
        rec.add_column("ctrl_i_n", i);
        rec.add_column("ctrl_d_n", d);
    }
    Ok((rec, frames))
}

/// The error a run of `case` stopped by `halt` reports; `driven` when the caller's forces
/// closed the loop.
fn halted(case: &Case, driven: bool, halt: Halt) -> Error {
    match halt {
        Halt::Setup(m) => Error::usage(format!("case '{}': {m}", case.name)),
        Halt::Diverged { time_s, what } => diverged(case, driven, time_s, what),
        Halt::Interrupted { time_s } => Error::Interrupted { time_s },
        Halt::Observer(e) => e,
    }
}

fn diverged(case: &Case, driven: bool, t: f64, what: String) -> Error {
    // A guard that knows its cause says it.
    if what.contains("likely cause") {
        return Error::Diverged {
            case: case.name.clone(),
            time_s: t,
            cause: what,
        };
    }
    // The passive plant passed its step-size check, so an active case (or one driven by its
    // caller's forces) that diverges has an unstable closed loop.
    let cause = if driven {
        "the closed loop is unstable: the forces given grow with the state they act on".to_string()
    } else if case.controller != crate::control::ControllerSpec::Passive {
        "the closed loop is unstable: a controller gain too high, or an unfiltered derivative \
         at this dt (set derivative_filter_s)"
            .to_string()
    } else {
        format!("dt {} s too large for the stiffest element", case.sim.dt_s)
    };
    Error::Diverged {
        case: case.name.clone(),
        time_s: t,
        cause: format!("{what} (likely cause: {cause})"),
    }
}

/// The checks of a loaded scene that need its plants: the step size, the controllers'
/// signals, the road's defined range and the expectations' metrics. Errors name the file.
pub fn validate(sc: &Scene) -> Result<()> {
    let file = sc.path.display();
    for c in &sc.cases {
        let plant = build_plant(c)
            .map_err(|m| Error::usage(format!("{file}: case '{}': model: {m}", c.name)))?;
        plant
            .check_dt(c.sim.dt_s)
            .map_err(|m| Error::usage(format!("{file}: case '{}': sim.dt_s: {m}", c.name)))?;
        bind_controllers(c, plant.as_ref())
            .map_err(|m| Error::usage(format!("{file}: case '{}': controller: {m}", c.name)))?;
        road_covers(&c.road.bind(plant.wheel_sites()), c.sim.duration_s)
            .map_err(|m| Error::usage(format!("{file}: case '{}': {m}", c.name)))?;
        for (i, e) in &sc.expects {
            if e.case.as_deref().is_none_or(|n| n == c.name) {
                metrics::check_name(&e.metric, plant.signals()).map_err(|m| {
                    Error::usage(format!(
                        "{}: expect[{i}].metric: case '{}': {m}",
                        sc.expect_location(*i),
                        c.name
                    ))
                })?;
            }
        }
        let named = |key: &str, m: &str| {
            metrics::check_name(m, plant.signals())
                .map_err(|why| Error::usage(format!("{file}: {key}: case '{}': {why}", c.name)))
        };
        if let Some(o) = &sc.optimize {
            named("optimize.objective", &o.objective)?;
        }
        if let Some(sw) = &sc.sweep {
            for m in &sw.metrics {
                named("sweep.metrics", m)?;
            }
        }
    }
    Ok(())
}

/// Run one case from its description: build, simulate, evaluate.
pub fn run_case(case: &Case) -> Result<CaseResult> {
    run_case_with_frames(case, None)
}

/// [`run_case`], with 3D frames every `visual_dt` s in the result.
pub fn run_case_with_frames(case: &Case, visual_dt: Option<f64>) -> Result<CaseResult> {
    run_case_live(case, visual_dt, None)
}

/// [`run_case_with_frames`], handing batches to `live` as they are computed.
pub fn run_case_live(
    case: &Case,
    visual_dt: Option<f64>,
    live: Option<&dyn Live>,
) -> Result<CaseResult> {
    let mut built =
        build(case).map_err(|m| Error::usage(format!("case '{}': model: {m}", case.name)))?;
    let (record, frames) = run_live(case, &mut built, visual_dt, live)?;
    let plant = built.into_plant();
    let ctx = Context {
        step: case.step,
        modes: plant.modes(),
    };
    let metrics = metrics::standard(&record, &ctx);
    Ok(CaseResult {
        record,
        metrics,
        statics: plant.static_report(),
        modes: ctx.modes.clone(),
        ctx,
        frames,
    })
}

/// Run every case of a scene (in parallel; results in case order).
pub fn run_scene(scene: &Scene) -> Result<Vec<CaseResult>> {
    run_scene_with_frames(scene, None)
}

/// [`run_scene`] with 3D frames every `visual_dt` s.
pub fn run_scene_with_frames(scene: &Scene, visual_dt: Option<f64>) -> Result<Vec<CaseResult>> {
    run_scene_live(scene, visual_dt, None)
}

/// [`run_scene_with_frames`], each case's results handed to `live` in batches as computed.
pub fn run_scene_live(
    scene: &Scene,
    visual_dt: Option<f64>,
    live: Option<&dyn Live>,
) -> Result<Vec<CaseResult>> {
    use rayon::prelude::*;
    scene
        .cases
        .par_iter()
        .map(|c| run_case_live(c, visual_dt, live))
        .collect()
}

/// Signal names a case's plant reports (to validate expectations before running).
pub fn signal_names(case: &Case) -> Result<Vec<String>> {
    let plant =
        build_plant(case).map_err(|m| Error::usage(format!("case '{}': model: {m}", case.name)))?;
    Ok(plant.signals().to_vec())
}
