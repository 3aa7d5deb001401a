//! Plants: anything that advances in time under road inputs and actuator forces and reports
//! named signals. The lumped models and (later) the rapier multibody implement [`Plant`], so
//! every experiment runs on any of them.

pub mod bicycle;
pub(crate) mod bushing;
pub mod car;
pub mod frame;
pub mod full_car;
pub mod half_car;
pub mod linear;
pub mod linearised;
pub mod lumped;
pub mod multibody;
pub mod quarter_car;
pub mod quarter_car_nl;
pub mod rapier;
pub mod road_surface;
pub mod tire;

pub(crate) use frame::CornerDrawing;
pub use frame::{BodyAttitude, Draw3d, DrawnPlant, Frame3d, LineKind, LinkagePoints};

use crate::road::{WheelRoad, WheelSite};

/// How a lumped plant advances in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classic fourth-order Runge–Kutta; road sampled at the start, middle and end of a step.
    Rk4,
    /// Exact discretisation for inputs held constant over each step (matrix exponential).
    Zoh,
}

/// The driver's inputs set from outside the plant (a front end closing the loop: a
/// lane-keeping or path-following controller in Python), held from the next step on until
/// set again or the plant is reset (a reset clears them). Only the car with tyres in the
/// road's plane takes them ([`Plant::set_driver`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriverInput {
    /// The steering-wheel angle, rad, left positive (ISO 8855: a positive angle turns the car
    /// to the left, yaw rate positive): the front racks' target at the end of each following
    /// step, held there (its rate taken as zero: a zero-order hold, as a scripted step with
    /// `rise_s = 0`). It replaces the scene's steering (a steering-wheel shape, or a path
    /// driver's angle: the driver still reports its lateral error, `path_error_m`, for path
    /// following from outside); `None`: the scene's steering.
    pub steer_wheel_rad: Option<f64>,
    /// The drive (positive) or brake (negative) force at the wheels' contacts, N, summed over
    /// the wheels, in place of the speed controller's: a drive force shared equally by the
    /// driven wheels, a brake force by the wheels' static loads (as the speed controller's).
    /// `None`: the speed controller holding the scene's `[speed]`.
    pub drive_n: Option<f64>,
}

/// A vibration mode of a linear(ised) plant.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Mode {
    /// Undamped natural frequency |λ|/2π, Hz.
    pub freq_hz: f64,
    /// Damped natural frequency Im(λ)/2π, Hz.
    pub damped_freq_hz: f64,
    /// Damping ratio −Re(λ)/|λ|.
    pub damping_ratio: f64,
    /// The coordinate holding most of the mode's kinetic energy.
    pub dof: String,
}

/// A plant stepped at a fixed time step.
///
/// Signal values are those at the current time, computed with the actuator force applied over
/// the step that just ended (a sensor read before the controller updates). Displacements are
/// from static equilibrium, positive up; forces include static preload.
pub trait Plant: Send {
    /// Model name, e.g. `quarter_car`.
    fn kind(&self) -> &str;
    /// Names of the signals, with their units (GUIDE §2).
    fn signals(&self) -> &[String];
    /// The wheels, for the road to know what each sees.
    fn wheel_sites(&self) -> &[WheelSite];
    /// Actuator names; `step` takes one force per actuator, N, positive extends.
    fn actuators(&self) -> &[String];
    /// Return to static equilibrium at t = 0, prepared to step at `dt`; the error says why
    /// the plant cannot be set up.
    fn reset(&mut self, road: &WheelRoad, dt: f64) -> Result<(), String>;
    /// Advance from `t` by `h` with the actuator forces held. The road is sampled inside the
    /// step and at its end as a left limit: jumps are applied by [`Plant::jump`].
    fn step(&mut self, t: f64, h: f64, road: &WheelRoad, actuator_n: &[f64]);
    /// Close an output step of `dt` s, after all of its parts (a road jump splits a step):
    /// a quantity differenced over time (an acceleration from velocities) is taken over the
    /// whole step here, never over a part that can be 1e-12 s long.
    fn end_step(&mut self, dt: f64) {
        let _ = dt;
    }
    /// [`Plant::end_step`] then [`Plant::divergence`], as the stepping loop calls them after
    /// every output step (one call where a plant can do both at once).
    fn close_step(&mut self, dt: f64) -> Option<String> {
        self.end_step(dt);
        self.divergence()
    }
    /// Apply an exact road jump of `dz` m under `wheel` at the current time.
    fn jump(&mut self, wheel: usize, dz: f64);
    /// All signals now, in the order of [`Plant::signals`].
    fn outputs(&self, out: &mut [f64]);
    /// Length of a [`Plant::snapshot`].
    fn snapshot_len(&self) -> usize {
        self.signals().len()
    }
    /// What must be kept of this instant to compute every signal later (by default, the
    /// signals themselves). Recording snapshots and converting them in bulk is faster.
    fn snapshot(&self, out: &mut [f64]) {
        self.outputs(out)
    }
    /// Signal columns from `snaps`, consecutive snapshots of [`Plant::snapshot_len`] values.
    fn signals_from_snapshots(&self, snaps: &[f64]) -> Vec<Vec<f64>> {
        let w = self.snapshot_len();
        (0..w)
            .map(|j| snaps.iter().skip(j).step_by(w).copied().collect())
            .collect()
    }
    /// One signal now.
    fn signal(&self, idx: usize) -> f64;
    /// Static equilibrium values: deflections (m) and forces (N) of the force elements.
    fn static_report(&self) -> Vec<(String, f64)>;
    /// Vibration modes, by ascending frequency.
    fn modes(&self) -> Vec<Mode> {
        Vec::new()
    }
    /// Whether `dt` is usable; the error says the limit.
    fn check_dt(&self, dt: f64) -> Result<(), String>;
    /// Total mechanical energy, J, where the plant defines it.
    fn energy(&self) -> Option<f64> {
        None
    }
    /// A likely cause when the state has diverged.
    fn divergence(&self) -> Option<String>;
    fn boxed_clone(&self) -> Box<dyn Plant>;
    /// A copy of this plant in its present state, whose every later step repeats the
    /// original's bit for bit (a co-simulation master saves and restores states); `None`
    /// where the plant cannot be copied. [`Plant::boxed_clone`] builds a fresh plant instead.
    fn duplicate(&self) -> Option<Box<dyn Plant>> {
        None
    }
    /// The raw state vector (for tests and diagnostics).
    fn state(&self) -> Vec<f64>;
    /// Set the driver's inputs from outside ([`DriverInput`]); the error says why the plant
    /// takes none (only the car with tyres in the road's plane steers and drives).
    fn set_driver(&mut self, input: DriverInput) -> Result<(), String> {
        let _ = input;
        Err(format!(
            "the {} plant takes no steering or drive input: the car with tyres in the road's \
             plane does (a car file with [tire])",
            self.kind()
        ))
    }
}
