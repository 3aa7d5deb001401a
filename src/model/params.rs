//! Parameter sets of the lumped models, with the papers' values as presets. SI units; rates
//! are per wheel; distances from the body's centre of gravity.

use serde::{Deserialize, Serialize};

/// Standard gravity, m/s².
pub const G: f64 = 9.81;

fn g() -> f64 {
    G
}
fn two() -> f64 {
    2.0
}
fn half_metre() -> f64 {
    0.5
}

/// A check failed: the key and what is wrong with its value.
pub type Invalid = (String, String);

/// Require `v` finite and > 0 (or ≥ 0 when `allow_zero`).
pub fn positive(key: &str, v: f64, allow_zero: bool) -> Result<(), Invalid> {
    if !v.is_finite() {
        return Err((key.into(), format!("{v} is not a finite number")));
    }
    if v < 0.0 || (!allow_zero && v == 0.0) {
        let need = if allow_zero {
            "zero or more"
        } else {
            "more than zero"
        };
        return Err((
            key.into(),
            format!("{v} is not physical: it must be {need}"),
        ));
    }
    Ok(())
}

/// The 2-DOF quarter car: sprung and unsprung mass, suspension spring and damper, tyre spring
/// and damper, and an actuator between the masses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuarterCar {
    /// Sprung (body) mass, kg.
    pub sprung_mass_kg: f64,
    /// Unsprung (wheel) mass, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension spring rate at the wheel, N/m.
    pub spring_n_per_m: f64,
    /// Suspension damping at the wheel, N·s/m.
    pub damper_ns_per_m: f64,
    /// Tyre radial stiffness, N/m.
    pub tire_n_per_m: f64,
    /// Tyre damping, N·s/m.
    #[serde(default)]
    pub tire_damping_ns_per_m: f64,
    /// Gravity, m/s².
    #[serde(default = "g")]
    pub gravity_mps2: f64,
    /// Force at the wheel per unit actuator force (an actuator along a coilover with motion
    /// ratio MR pushes the wheel with MR·F); 1 for an actuator between the masses.
    #[serde(default = "one")]
    pub actuator_ratio: f64,
    /// Nonlinear spring at the wheel: `[x, ΔF]` rows, the change of force (N) from the
    /// static value against compression from the static position (m, bump positive; rows
    /// through `[0, 0]`, x increasing, ΔF rising). Replaces `spring_n_per_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spring_table: Option<Vec<[f64; 2]>>,
    /// Damper at the wheel in bump and in rebound: `[|v|, |F|]` rows from `[0, 0]`, m/s
    /// and N. Each replaces `damper_ns_per_m` in its direction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damper_bump_table: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damper_rebound_table: Option<Vec<[f64; 2]>>,
    /// Stops at the wheel: engage past a clearance (m of wheel travel from the static
    /// position, in bump or in rebound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bump_stop: Option<StopAtWheel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rebound_stop: Option<StopAtWheel>,
}

/// A stop at the wheel of a quarter car.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopAtWheel {
    /// Wheel travel from the static position before the stop engages, m.
    pub clearance_m: f64,
    /// A rate past the clearance, N/m, or a table of `[x, F]` rows from `[0, 0]` (m past the
    /// clearance, N).
    #[serde(default)]
    pub stiffness_n_per_m: Option<f64>,
    #[serde(default)]
    pub table: Option<Vec<[f64; 2]>>,
}

/// Check a `[x, F]` table: finite, at least two rows, x increasing, F not decreasing
/// (rising when `strict`), and through `[0, 0]` (as its first row when `from_zero`).
pub fn check_table(
    key: &str,
    t: &[[f64; 2]],
    from_zero: bool,
    strict: bool,
) -> Result<(), Invalid> {
    let bad = |m: String| Err((key.to_string(), m));
    if t.len() < 2 {
        return bad("needs at least two [x, F] rows".into());
    }
    if let Some(i) = t
        .iter()
        .position(|r| !r[0].is_finite() || !r[1].is_finite())
    {
        return bad(format!("row {} is not two finite numbers", i + 1));
    }
    if let Some(i) = t.windows(2).position(|w| w[1][0] <= w[0][0]) {
        return bad(format!("x must increase: row {} does not", i + 2));
    }
    if let Some(i) = t
        .windows(2)
        .position(|w| w[1][1] < w[0][1] || (strict && w[1][1] == w[0][1]))
    {
        return bad(format!(
            "F must {}: row {} does not",
            if strict { "rise" } else { "not fall" },
            i + 2
        ));
    }
    if from_zero && t[0] != [0.0, 0.0] {
        return bad("the first row must be [0, 0]".into());
    }
    if !from_zero && !t.contains(&[0.0, 0.0]) {
        return bad("must pass through [0, 0] (the static position)".into());
    }
    Ok(())
}

impl StopAtWheel {
    fn validate(&self, key: &str) -> Result<(), Invalid> {
        positive(&format!("{key}.clearance_m"), self.clearance_m, false)?;
        match (&self.table, self.stiffness_n_per_m) {
            (Some(t), None) => check_table(&format!("{key}.table"), t, true, false),
            (None, Some(k)) => positive(&format!("{key}.stiffness_n_per_m"), k, false),
            _ => Err((
                key.into(),
                "give stiffness_n_per_m or table (not both)".into(),
            )),
        }
    }
}

fn one() -> f64 {
    1.0
}

impl QuarterCar {
    pub fn validate(&self) -> Result<(), Invalid> {
        positive("sprung_mass_kg", self.sprung_mass_kg, false)?;
        positive("unsprung_mass_kg", self.unsprung_mass_kg, false)?;
        positive("spring_n_per_m", self.spring_n_per_m, false)?;
        positive("damper_ns_per_m", self.damper_ns_per_m, true)?;
        positive("tire_n_per_m", self.tire_n_per_m, false)?;
        positive("tire_damping_ns_per_m", self.tire_damping_ns_per_m, true)?;
        positive("actuator_ratio", self.actuator_ratio, false)?;
        positive("gravity_mps2", self.gravity_mps2, true)?;
        if let Some(t) = &self.spring_table {
            check_table("spring_table", t, false, true)?;
        }
        for (k, t) in [
            ("damper_bump_table", &self.damper_bump_table),
            ("damper_rebound_table", &self.damper_rebound_table),
        ] {
            if let Some(t) = t {
                check_table(k, t, true, false)?;
            }
        }
        for (k, s) in [
            ("bump_stop", &self.bump_stop),
            ("rebound_stop", &self.rebound_stop),
        ] {
            if let Some(s) = s {
                s.validate(k)?;
            }
        }
        Ok(())
    }

    /// No nonlinear characteristics (the fields a linear quarter car leaves out).
    pub fn linear() -> Self {
        QuarterCar {
            sprung_mass_kg: 0.0,
            unsprung_mass_kg: 0.0,
            spring_n_per_m: 0.0,
            damper_ns_per_m: 0.0,
            tire_n_per_m: 0.0,
            tire_damping_ns_per_m: 0.0,
            gravity_mps2: G,
            actuator_ratio: 1.0,
            spring_table: None,
            damper_bump_table: None,
            damper_rebound_table: None,
            bump_stop: None,
            rebound_stop: None,
        }
    }

    /// Seed 001, Table 1 (Bhise et al. 2016 via Ali & Al-Zughaibi 2024).
    pub fn seed001() -> Self {
        QuarterCar {
            sprung_mass_kg: 241.5,
            unsprung_mass_kg: 41.5,
            spring_n_per_m: 6000.0,
            damper_ns_per_m: 1000.0,
            tire_n_per_m: 14000.0,
            tire_damping_ns_per_m: 1500.0,
            gravity_mps2: G,
            actuator_ratio: 1.0,
            ..QuarterCar::linear()
        }
    }

    /// Seed 002, Table 1 with the first point of its Table 2 grid (Ka 1500 N/m, Ca 30 N·s/m).
    pub fn seed002() -> Self {
        QuarterCar {
            sprung_mass_kg: 200.0,
            unsprung_mass_kg: 40.0,
            spring_n_per_m: 1500.0,
            damper_ns_per_m: 30.0,
            tire_n_per_m: 20000.0,
            tire_damping_ns_per_m: 0.0,
            gravity_mps2: G,
            actuator_ratio: 1.0,
            ..QuarterCar::linear()
        }
    }

    /// A mid-size passenger car corner (our default scene): 1.2 Hz body, ζ ≈ 0.3.
    pub fn passenger() -> Self {
        QuarterCar {
            sprung_mass_kg: 350.0,
            unsprung_mass_kg: 40.0,
            spring_n_per_m: 20000.0,
            damper_ns_per_m: 1600.0,
            tire_n_per_m: 200000.0,
            tire_damping_ns_per_m: 100.0,
            gravity_mps2: G,
            actuator_ratio: 1.0,
            ..QuarterCar::linear()
        }
    }
}

/// The half car (bounce and pitch). With `unsprung` masses it has 4 DOF (body heave, pitch,
/// front and rear axle); without, it is seed 003's 2-DOF body on springs to the road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfCar {
    /// Body mass, kg.
    pub body_mass_kg: f64,
    /// Body pitch inertia about its centre of gravity, kg·m².
    pub pitch_inertia_kgm2: f64,
    /// Centre of gravity to front axle, m.
    pub front_axle_m: f64,
    /// Centre of gravity to rear axle, m.
    pub rear_axle_m: f64,
    /// Front suspension rate per wheel, N/m.
    pub front_spring_n_per_m: f64,
    pub rear_spring_n_per_m: f64,
    /// Front suspension damping per wheel, N·s/m.
    pub front_damper_ns_per_m: f64,
    pub rear_damper_ns_per_m: f64,
    /// Wheels per axle (2 for a car: the per-wheel rates are doubled).
    #[serde(default = "two")]
    pub wheels_per_axle: f64,
    /// Centre of gravity height above the road, m (for the pitch moment m·a_x·h).
    #[serde(default = "half_metre")]
    pub cg_height_m: f64,
    /// Unsprung mass per wheel, kg (4-DOF model only).
    #[serde(default)]
    pub front_unsprung_mass_kg: Option<f64>,
    #[serde(default)]
    pub rear_unsprung_mass_kg: Option<f64>,
    /// Tyre stiffness per wheel, N/m (4-DOF model only).
    #[serde(default)]
    pub tire_n_per_m: Option<f64>,
    #[serde(default)]
    pub tire_damping_ns_per_m: f64,
    #[serde(default = "g")]
    pub gravity_mps2: f64,
}

impl HalfCar {
    pub fn validate(&self, four_dof: bool) -> Result<(), Invalid> {
        positive("body_mass_kg", self.body_mass_kg, false)?;
        positive("pitch_inertia_kgm2", self.pitch_inertia_kgm2, false)?;
        positive("front_axle_m", self.front_axle_m, false)?;
        positive("rear_axle_m", self.rear_axle_m, false)?;
        positive("front_spring_n_per_m", self.front_spring_n_per_m, false)?;
        positive("rear_spring_n_per_m", self.rear_spring_n_per_m, false)?;
        positive("front_damper_ns_per_m", self.front_damper_ns_per_m, true)?;
        positive("rear_damper_ns_per_m", self.rear_damper_ns_per_m, true)?;
        positive("wheels_per_axle", self.wheels_per_axle, false)?;
        positive("cg_height_m", self.cg_height_m, true)?;
        positive("tire_damping_ns_per_m", self.tire_damping_ns_per_m, true)?;
        positive("gravity_mps2", self.gravity_mps2, true)?;
        if four_dof {
            for (k, v) in [
                ("front_unsprung_mass_kg", self.front_unsprung_mass_kg),
                ("rear_unsprung_mass_kg", self.rear_unsprung_mass_kg),
                ("tire_n_per_m", self.tire_n_per_m),
            ] {
                match v {
                    Some(v) => positive(k, v, false)?,
                    None => return Err((k.into(), "is required by the 4-DOF half car".into())),
                }
            }
        }
        Ok(())
    }

    /// Seed 003 = MathWorks' "Automotive Suspension" example (sldemo_suspn).
    pub fn seed003() -> Self {
        HalfCar {
            body_mass_kg: 1200.0,
            pitch_inertia_kgm2: 2100.0,
            front_axle_m: 0.9,
            rear_axle_m: 1.2,
            front_spring_n_per_m: 28000.0,
            rear_spring_n_per_m: 21000.0,
            front_damper_ns_per_m: 2500.0,
            rear_damper_ns_per_m: 2000.0,
            wheels_per_axle: 2.0,
            cg_height_m: 0.5,
            front_unsprung_mass_kg: Some(40.0),
            rear_unsprung_mass_kg: Some(40.0),
            tire_n_per_m: Some(200000.0),
            tire_damping_ns_per_m: 0.0,
            gravity_mps2: G,
        }
    }
}

/// The 7-DOF full car: body heave, pitch and roll, four wheel hops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FullCar {
    /// Sprung mass, kg.
    pub body_mass_kg: f64,
    /// Roll inertia about the CG, kg·m².
    pub roll_inertia_kgm2: f64,
    /// Pitch inertia about the CG, kg·m².
    pub pitch_inertia_kgm2: f64,
    /// CG to front axle, m.
    pub front_axle_m: f64,
    /// CG to rear axle, m.
    pub rear_axle_m: f64,
    /// Track widths, m (CG on the centreline).
    pub front_track_m: f64,
    pub rear_track_m: f64,
    /// Suspension rates per wheel, N/m.
    pub front_spring_n_per_m: f64,
    pub rear_spring_n_per_m: f64,
    /// Damping per wheel, N·s/m.
    pub front_damper_ns_per_m: f64,
    pub rear_damper_ns_per_m: f64,
    /// Unsprung masses per wheel, kg.
    pub front_unsprung_mass_kg: f64,
    pub rear_unsprung_mass_kg: f64,
    /// Tyre stiffness per wheel, N/m.
    pub front_tire_n_per_m: f64,
    pub rear_tire_n_per_m: f64,
    #[serde(default)]
    pub tire_damping_ns_per_m: f64,
    /// Anti-roll bar stiffness, N·m/rad of body roll relative to the axle.
    #[serde(default)]
    pub front_antiroll_nm_per_rad: f64,
    #[serde(default)]
    pub rear_antiroll_nm_per_rad: f64,
    /// Height of the body's centre of gravity above the ground, m: the arm of the pitch and
    /// roll moments of a longitudinal or lateral acceleration (none without it).
    #[serde(default)]
    pub cg_height_m: f64,
    /// Height of the roll axis under the body's centre of gravity, m (from the roll centres):
    /// when given, the body's weight works against the roll stiffness, −M g (h − h_ra) per
    /// radian, as it does on a real car (the body turns about its roll axis, and its centre
    /// of gravity falls as it rolls). Needs `cg_height_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_axis_height_m: Option<f64>,
    #[serde(default = "g")]
    pub gravity_mps2: f64,
}

impl FullCar {
    pub fn validate(&self) -> Result<(), Invalid> {
        for (k, v, z) in [
            ("body_mass_kg", self.body_mass_kg, false),
            ("roll_inertia_kgm2", self.roll_inertia_kgm2, false),
            ("pitch_inertia_kgm2", self.pitch_inertia_kgm2, false),
            ("front_axle_m", self.front_axle_m, false),
            ("rear_axle_m", self.rear_axle_m, false),
            ("front_track_m", self.front_track_m, false),
            ("rear_track_m", self.rear_track_m, false),
            ("front_spring_n_per_m", self.front_spring_n_per_m, false),
            ("rear_spring_n_per_m", self.rear_spring_n_per_m, false),
            ("front_damper_ns_per_m", self.front_damper_ns_per_m, true),
            ("rear_damper_ns_per_m", self.rear_damper_ns_per_m, true),
            ("front_unsprung_mass_kg", self.front_unsprung_mass_kg, false),
            ("rear_unsprung_mass_kg", self.rear_unsprung_mass_kg, false),
            ("front_tire_n_per_m", self.front_tire_n_per_m, false),
            ("rear_tire_n_per_m", self.rear_tire_n_per_m, false),
            ("tire_damping_ns_per_m", self.tire_damping_ns_per_m, true),
            (
                "front_antiroll_nm_per_rad",
                self.front_antiroll_nm_per_rad,
                true,
            ),
            (
                "rear_antiroll_nm_per_rad",
                self.rear_antiroll_nm_per_rad,
                true,
            ),
            ("cg_height_m", self.cg_height_m, true),
            ("gravity_mps2", self.gravity_mps2, true),
        ] {
            positive(k, v, z)?;
        }
        if let Some(h) = self.roll_axis_height_m {
            if !h.is_finite() || h >= self.cg_height_m {
                return Err((
                    "roll_axis_height_m".into(),
                    format!(
                        "{h} is not physical: it must be finite and below cg_height_m ({})",
                        self.cg_height_m
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Masses, inertias and rates of Ikenaga, Lewis, Campos & Davis, "Active suspension
    /// control of ground vehicle based on a full-vehicle model", Proc. ACC 2000, as widely
    /// reproduced; the tracks (1.52 m) are ours.
    pub fn ikenaga2000() -> Self {
        FullCar {
            body_mass_kg: 1460.0,
            roll_inertia_kgm2: 460.0,
            pitch_inertia_kgm2: 2460.0,
            front_axle_m: 1.011,
            rear_axle_m: 1.803,
            front_track_m: 1.52,
            rear_track_m: 1.52,
            front_spring_n_per_m: 19960.0,
            rear_spring_n_per_m: 17500.0,
            front_damper_ns_per_m: 1290.0,
            rear_damper_ns_per_m: 1620.0,
            front_unsprung_mass_kg: 40.0,
            rear_unsprung_mass_kg: 35.5,
            front_tire_n_per_m: 175500.0,
            rear_tire_n_per_m: 175500.0,
            tire_damping_ns_per_m: 0.0,
            front_antiroll_nm_per_rad: 0.0,
            rear_antiroll_nm_per_rad: 0.0,
            cg_height_m: 0.0,
            roll_axis_height_m: None,
            gravity_mps2: G,
        }
    }
}

/// How the multibody's tyre meets the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoadContact {
    /// A post rig: the road height under the rim's lowest point.
    #[default]
    Post,
    /// The road surface (a heightfield driven under the wheel): bumps are enveloped.
    Surface,
}

fn yes() -> bool {
    true
}

/// How accurately the multibody is stepped: rapier steps per step (one substep each) and internal
/// Gauss–Seidel iterations per substep. The measured bounds of each level (loop gap, drift,
/// energy, agreement with the reference) are in the manual (Performance) and held by tests/multibody.rs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Accuracy {
    /// 4 rapier steps a step, 1 iteration each: the validated level.
    #[default]
    Reference,
    /// 2 rapier steps, 2 iterations each: ~1.6× faster, within a tenth of a percent of the
    /// reference; for sweeps and optimisation.
    Fast,
    /// 1 rapier step, 4 iterations: ~3× faster, within a few tenths of a percent; for
    /// screening.
    Draft,
}

impl Accuracy {
    /// (substeps, internal PGS iterations per substep).
    pub fn solver(self) -> (usize, usize) {
        match self {
            Accuracy::Reference => (4, 1),
            Accuracy::Fast => (2, 2),
            Accuracy::Draft => (1, 4),
        }
    }
}

/// The multibody model of a scene: a URDF and optional overrides of its force elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Multibody {
    /// URDF file, relative to the scene file.
    pub urdf: String,
    /// Coilover rate at the wheel, N/m (converted by the motion ratio at design).
    #[serde(default)]
    pub wheel_rate_n_per_m: Option<f64>,
    /// Coilover damping at the wheel, N·s/m.
    #[serde(default)]
    pub wheel_damping_ns_per_m: Option<f64>,
    /// Tyre radial stiffness and damping.
    #[serde(default)]
    pub tire_n_per_m: Option<f64>,
    #[serde(default)]
    pub tire_damping_ns_per_m: Option<f64>,
    /// Chassis (quarter sprung) mass, kg.
    #[serde(default)]
    pub chassis_mass_kg: Option<f64>,
    /// Accuracy level (sets the two below unless they are given).
    #[serde(default)]
    pub accuracy: Accuracy,
    /// Rapier steps per step (one substep each, the forces evaluated before each); default
    /// from `accuracy`.
    #[serde(default)]
    pub solver_iterations: Option<usize>,
    /// Internal Gauss–Seidel iterations per substep; default from `accuracy`.
    #[serde(default)]
    pub pgs_iterations: Option<usize>,
    /// Fold the wheel into its upright where that is exact (no torque about the spin axis:
    /// true of the tyres here); `false` keeps the spin DoF, for checking.
    #[serde(default = "yes")]
    pub fold_wheel: bool,
    /// How the tyre meets the road: a post under the wheel, or the road surface itself.
    #[serde(default)]
    pub road_contact: RoadContact,
    #[serde(default = "g")]
    pub gravity_mps2: f64,
}

impl Multibody {
    /// (substeps, internal PGS iterations per substep) this model is stepped with.
    pub fn solver(&self) -> (usize, usize) {
        let (s, p) = self.accuracy.solver();
        (
            self.solver_iterations.unwrap_or(s),
            self.pgs_iterations.unwrap_or(p),
        )
    }

    pub fn validate(&self) -> Result<(), Invalid> {
        for (k, v, z) in [
            ("wheel_rate_n_per_m", self.wheel_rate_n_per_m, false),
            ("wheel_damping_ns_per_m", self.wheel_damping_ns_per_m, true),
            ("tire_n_per_m", self.tire_n_per_m, false),
            ("tire_damping_ns_per_m", self.tire_damping_ns_per_m, true),
            ("chassis_mass_kg", self.chassis_mass_kg, false),
        ] {
            if let Some(v) = v {
                positive(k, v, z)?;
            }
        }
        for (k, v) in [
            ("solver_iterations", self.solver_iterations),
            ("pgs_iterations", self.pgs_iterations),
        ] {
            if let Some(n) = v.filter(|n| *n == 0 || *n > 1000) {
                return Err((k.into(), format!("{n} must be from 1 to 1000")));
            }
        }
        positive("gravity_mps2", self.gravity_mps2, true)
    }
}

/// The linear single-track (bicycle) model: the car's two axles each one tyre on the
/// centreline, at the car's speed (given in time), its sideslip and yaw; with `roll`, a third
/// degree of freedom: the sprung body rolling about the roll axis, turning the wheels (roll
/// steer) and leaning them (roll camber). ISO 8855 signs: a slip angle α pushes an axle by
/// −C·α, yaw and roll (left side up) positive in a left turn.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bicycle {
    /// The whole car's mass, kg, and its yaw inertia about the CG, kg·m².
    pub mass_kg: f64,
    pub yaw_inertia_kgm2: f64,
    /// CG to the front and rear axles, m.
    pub front_axle_m: f64,
    pub rear_axle_m: f64,
    /// Each axle's cornering stiffness (both tyres), N/rad, positive.
    pub front_cornering_n_per_rad: f64,
    pub rear_cornering_n_per_rad: f64,
    /// Each axle's tyres' relaxation length, m (0: forces without lag).
    pub front_relaxation_m: f64,
    pub rear_relaxation_m: f64,
    /// Steering-wheel angle per front-wheel angle.
    pub steering_ratio: f64,
    /// The roll degree of freedom, when modelled.
    pub roll: Option<BicycleRoll>,
}

/// The roll of the single-track model with roll.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BicycleRoll {
    /// The sprung mass (kg), its CG above the roll axis (m), its roll inertia about its CG
    /// (kg·m²).
    pub sprung_mass_kg: f64,
    pub roll_arm_m: f64,
    pub roll_inertia_kgm2: f64,
    /// Roll stiffness (suspension and anti-roll bars in series with the tyres, N·m/rad) and
    /// damping (N·m·s/rad).
    pub roll_stiffness_nm_per_rad: f64,
    pub roll_damping_nms_per_rad: f64,
    /// Each axle's wheels' steer angle per roll angle (rad/rad, left positive): roll steer.
    pub front_roll_steer: f64,
    pub rear_roll_steer: f64,
    /// Each axle's lateral force per roll angle through its wheels' inclination
    /// (N/rad, ISO: the inclination per roll times the axle's camber stiffness).
    pub front_roll_camber_n_per_rad: f64,
    pub rear_roll_camber_n_per_rad: f64,
}

impl Bicycle {
    /// The wheelbase, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.front_axle_m + self.rear_axle_m
    }

    /// The understeer gradient m/L·(b/C_f − a/C_r), rad per m/s² (the textbook's, without
    /// roll).
    pub fn understeer_gradient(&self) -> f64 {
        self.mass_kg / self.wheelbase_m()
            * (self.rear_axle_m / self.front_cornering_n_per_rad
                - self.front_axle_m / self.rear_cornering_n_per_rad)
    }

    /// The steady-state yaw-rate gain r/δ at speed `v` (m/s) of the front wheels' angle,
    /// 1/s: V/(L + K·V²), without roll.
    pub fn yaw_rate_gain(&self, v: f64) -> f64 {
        v / (self.wheelbase_m() + self.understeer_gradient() * v * v)
    }
}
