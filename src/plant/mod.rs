//! Plants: anything that advances in time under road inputs and actuator forces and reports
//! named signals. The lumped models and (later) the rapier multibody implement [`Plant`], so
//! every experiment runs on any of them.

pub mod car;
pub mod full_car;
pub mod half_car;
pub mod linear;
pub mod lumped;
pub mod multibody;
pub mod quarter_car;
pub mod quarter_car_nl;
pub mod road_surface;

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

/// What a 3D view needs of a plant at one instant (world frame, m, N).
#[derive(Debug, Clone, Default)]
pub struct Frame3d {
    /// Every moving link: name, translation and rotation quaternion (x, y, z, w).
    pub links: Vec<(String, [f64; 3], [f64; 4])>,
    /// Force lines: name, the two ends and the force along them (N, compression positive).
    pub lines: Vec<(String, [f64; 3], [f64; 3], f64)>,
    /// What each line is (in the order of `lines`), for drawing it as what it is.
    pub line_kinds: Vec<LineKind>,
    /// The linkage's points now, for drawing the arms from their hardpoints.
    pub linkage: Option<LinkagePoints>,
    /// The tyre's contact patch: centre, length along the road and width, m.
    pub patch: Option<([f64; 3], f64, f64)>,
    /// Tyre contact point and the force on the tyre there.
    pub contact: Option<([f64; 3], [f64; 3])>,
    /// Road (post) height under the wheel, m, and the wheel centre (x, y).
    pub road: Option<(f64, [f64; 2])>,
    /// Whether the tyre drives on the road as a surface (no post under it).
    pub on_surface: bool,
    /// The suspension's construction lines now (instant and roll centres, kingpin axis),
    /// when the mechanism has the hardpoints for them.
    pub construction: Option<crate::kinematics::linkage::Construction>,
    /// Values to show beside the view: a readable name with its unit, and the value.
    pub readout: Vec<(String, f64)>,
    /// A car's corners, each with its own linkage, construction lines, tyre and road (drawn
    /// under `<name>/`), by name (`fl` …).
    pub corners: Vec<(String, Frame3d)>,
}

/// What a force line of a 3D frame is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LineKind {
    /// A spring (drawn as a coil), with its static force (N) for the colour scale.
    Spring { static_n: f64 },
    /// A damper (body and rod), with its design length (m).
    Damper { design_m: f64 },
    /// A stop, whether engaged now; `bump` for a bump stop.
    Stop { bump: bool, engaged: bool },
    /// A coilover: spring and damper on one line.
    Coilover { static_n: f64, design_m: f64 },
    /// Anything else (a link drawn between two joints, an actuator).
    #[default]
    Plain,
}

/// The double wishbone's points at one instant, world frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkagePoints {
    pub lca_f: [f64; 3],
    pub lca_b: [f64; 3],
    pub lca_u: [f64; 3],
    pub uca_f: [f64; 3],
    pub uca_b: [f64; 3],
    pub uca_u: [f64; 3],
    pub tierod_c: [f64; 3],
    pub tierod_u: [f64; 3],
    pub spindle: [f64; 3],
}

/// A double wishbone's hardpoints for drawing its arms and construction lines: each design
/// point (the mechanism's frame) with the link that carries it.
#[derive(Debug, Clone)]
pub(crate) struct CornerDrawing {
    chassis: usize,
    upright: usize,
    /// The tie rod's link, else the upright.
    tie: usize,
    /// Lower front, lower back, upper front, upper back pivots (on the chassis).
    pivots: [nalgebra::Vector3<f64>; 4],
    /// The arms' outer ball joints (on the upright).
    lca_u: nalgebra::Vector3<f64>,
    uca_u: nalgebra::Vector3<f64>,
    /// The tie rod's inner and outer ends (on the tie rod).
    tierod: [nalgebra::Vector3<f64>; 2],
}

impl CornerDrawing {
    /// From a corner's geometry and roles, its points placed by `place` and its links mapped
    /// by `link` (both the identity for the corner on its own).
    pub(crate) fn of(
        g: &crate::kinematics::linkage::Geometry,
        roles: &crate::kinematics::linkage::Roles,
        place: impl Fn(&nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64>,
        link: impl Fn(usize) -> Result<usize, String>,
    ) -> Result<Self, String> {
        let upright = link(roles.upright)?;
        Ok(CornerDrawing {
            chassis: link(roles.chassis)?,
            upright,
            tie: roles.tie_rod.map(&link).transpose()?.unwrap_or(upright),
            pivots: [g.lca_f, g.lca_b, g.uca_f, g.uca_b].map(|p| place(&p)),
            lca_u: place(&g.lca_u),
            uca_u: place(&g.uca_u),
            tierod: [place(&g.tierod_c), place(&g.tierod_u)],
        })
    }

    /// The arms' points and the construction lines now, each design point carried by its
    /// link's motion (`moved`, world), the wheel centred at `spindle` on `axis` (radius m).
    pub(crate) fn draw(
        &self,
        moved: impl Fn(usize, &nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64>,
        spindle: &nalgebra::Vector3<f64>,
        axis: &nalgebra::Vector3<f64>,
        radius: f64,
    ) -> (LinkagePoints, crate::kinematics::linkage::Construction) {
        let pivots = self.pivots.map(|p| moved(self.chassis, &p));
        let (lca_u, uca_u) = (
            moved(self.upright, &self.lca_u),
            moved(self.upright, &self.uca_u),
        );
        let a3 = |v: nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        let points = LinkagePoints {
            lca_f: a3(pivots[0]),
            lca_b: a3(pivots[1]),
            lca_u: a3(lca_u),
            uca_f: a3(pivots[2]),
            uca_b: a3(pivots[3]),
            uca_u: a3(uca_u),
            tierod_c: a3(moved(self.tie, &self.tierod[0])),
            tierod_u: a3(moved(self.tie, &self.tierod[1])),
            spindle: a3(*spindle),
        };
        let construction = crate::kinematics::linkage::Construction::of(
            pivots, &lca_u, &uca_u, spindle, axis, radius,
        );
        (points, construction)
    }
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
    /// The raw state vector (for tests and diagnostics).
    fn state(&self) -> Vec<f64>;
    /// The 3D state for a viewer; `None` for plants without geometry.
    fn frame3d(&self) -> Option<Frame3d> {
        None
    }
    /// The concrete plant, for tools that need more than the trait.
    fn as_any(&self) -> &dyn std::any::Any;
}
