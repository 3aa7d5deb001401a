//! A car from corners: a front and a rear left-corner URDF placed by wheelbase (their own
//! lateral coordinates give the tracks), mirrored for the right side, on one chassis with its
//! mass, centre of gravity and inertia, with anti-roll bars between the sides; and the car as
//! one standard URDF with the `wb` extension.
//!
//! Car axes: ISO 8855, origin on the ground under the centre of gravity. Each corner keeps its
//! links, joints, loops and force elements; its rig (root and chassis slide) is replaced by the
//! car's chassis, its main spring becomes a spring with the free length its own static
//! position gives (so the car's ride height can follow from the car's weight), its damper a
//! damper on the same line. Not carried over yet: actuators. A steering rack is locked unless
//! the car steers (`[steering]`): then the front racks slide (a front corner without a rack of
//! its own is given one), the rear ones stay locked.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use crate::error::{Error, Location};
use crate::model::mechanism::*;

mod assembly;
mod steering;
mod urdf_writer;
pub use assembly::assemble;
pub use steering::with_rack;
pub use urdf_writer::write_urdf;

/// An anti-roll bar of an axle: its rate and lever, and where its drop links meet the arms.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AntiRollSpec {
    /// Bar rate, N·m/rad.
    pub rate_nm_per_rad: f64,
    /// Lever arm from the drop link to the bar's axis, m.
    pub lever_m: f64,
    /// The corner's hardpoint where the drop link meets the lower arm (default SPRING_A).
    #[serde(default)]
    pub at: Option<String>,
}

/// A car description (`cars/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarSpec {
    pub name: Option<String>,
    /// Left-corner URDFs (relative to the car file).
    pub front: PathBuf,
    pub rear: PathBuf,
    pub wheelbase_m: f64,
    /// From the centre of gravity forward to the front axle, m.
    pub cg_to_front_axle_m: f64,
    pub cg_height_m: f64,
    pub chassis_mass_kg: f64,
    /// Roll, pitch and yaw inertia of the chassis about its centre of gravity, kg·m²
    /// (exactly three, checked on reading).
    pub inertia_kg_m2: Vec<f64>,
    #[serde(default)]
    pub front_antiroll: Option<AntiRollSpec>,
    #[serde(default)]
    pub rear_antiroll: Option<AntiRollSpec>,
    /// The steering: the front corners' racks driven from a steering-wheel angle.
    #[serde(default)]
    pub steering: Option<SteeringSpec>,
    /// The tyres in the road's plane (none: the tyres push only along the road's normal).
    #[serde(default)]
    pub tire: Option<TireSpec>,
    /// Which wheels the speed controller drives.
    #[serde(default)]
    pub drive: Option<DriveSpec>,
    /// The tyre law of [`CarSpec::tire`], read when the car file is (`read`).
    #[serde(skip)]
    pub tire_model: Option<crate::model::tire::TireModel>,
}

/// A car's steering (`[steering]`): the steering wheel turns both front racks through an
/// overall ratio.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringSpec {
    /// Overall steering ratio at straight ahead: the steering-wheel angle over the mean of
    /// the two front wheels' steer angles (each corner's rack travel follows from its own
    /// kinematics at the static position).
    pub ratio: f64,
    /// The rack's mass, kg, when the front corner has no rack of its own: the car adds one
    /// sliding across the car at TIEROD_C, the tie rod's inner ball on it, half the mass a
    /// side (default 3 kg).
    #[serde(default)]
    pub rack_mass_kg: Option<f64>,
}

/// A car's tyres in the road's plane (`[tire]`): a Magic Formula 6.1 `.tir` file, or a
/// linear tyre.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TireSpec {
    /// A `.tir` file (relative to the car file): Magic Formula 6.1.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// `"linear"` for a linear tyre (with the three keys below).
    #[serde(default)]
    pub model: Option<String>,
    /// The linear tyre's cornering stiffness (N/rad), longitudinal slip stiffness (N) at
    /// its nominal load (N), relaxation length (m) and friction coefficient.
    #[serde(default)]
    pub cornering_stiffness_n_per_rad: Option<f64>,
    #[serde(default)]
    pub longitudinal_stiffness_n: Option<f64>,
    #[serde(default)]
    pub nominal_load_n: Option<f64>,
    #[serde(default)]
    pub relaxation_length_m: Option<f64>,
    #[serde(default)]
    pub friction: Option<f64>,
}

/// Which wheels drive (`[drive]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// `"front"`, `"rear"` or `"all"` (default `"all"`): the speed controller's drive torque
    /// is shared equally by these wheels (an open differential); its brake torque by all
    /// four in proportion to their static loads.
    #[serde(default)]
    pub axle: Option<String>,
}

/// The driven wheels: front, rear or all four.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DriveAxle {
    Front,
    Rear,
    #[default]
    All,
}

impl DriveAxle {
    /// Whether corner `k` (fl, fr, rl, rr) is driven.
    pub fn drives(self, k: usize) -> bool {
        match self {
            DriveAxle::Front => k < 2,
            DriveAxle::Rear => k >= 2,
            DriveAxle::All => true,
        }
    }
}

impl CarSpec {
    /// The driven wheels.
    pub fn drive_axle(&self) -> DriveAxle {
        match self.drive.as_ref().and_then(|d| d.axle.as_deref()) {
            Some("front") => DriveAxle::Front,
            Some("rear") => DriveAxle::Rear,
            _ => DriveAxle::All,
        }
    }
}

/// The corners' prefixes, in order: front left, front right, rear left, rear right.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// Read and check a car file and the corners it names.
pub fn read(path: &Path) -> Result<(CarSpec, Mechanism, Mechanism), Error> {
    use super::source::{line_of_offset, parse_path, Source};
    let (src, _) = Source::read(path)?;
    let spec: CarSpec = toml::from_str(&src.text).map_err(|e: toml::de::Error| {
        // The line the error's span starts on, and the key written there.
        let line = e.span().map(|r| line_of_offset(&src.text, r.start));
        let key = line
            .and_then(|l| src.text.lines().nth(l - 1))
            .and_then(|t| t.split_once('='))
            .map(|(k, _)| k.trim())
            .filter(|k| {
                !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_.\"".contains(c))
            });
        let mut loc = Location::file(path).with_line(line);
        if let Some(k) = key {
            loc = loc.with_element(k);
        }
        Error::input(loc, e.message())
    })?;
    let at_key = |k: &str, m: String| src.error(&parse_path(k), m);
    let num = |v: f64| {
        if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    };
    // Physical ranges: a chassis between 50 kg and 20 t, lengths between 1 mm and 20 m.
    let range = |k: &str, v: f64, lo: f64, hi: f64, unit: &str| {
        (!(v.is_finite() && v >= lo && v <= hi)).then(|| {
            at_key(
                k,
                format!("{} {unit} must lie in [{lo}, {hi}] {unit}", num(v)),
            )
        })
    };
    for (k, v, lo, hi, unit) in [
        ("wheelbase_m", spec.wheelbase_m, 0.3, 20.0, "m"),
        ("cg_height_m", spec.cg_height_m, 0.01, 5.0, "m"),
        (
            "chassis_mass_kg",
            spec.chassis_mass_kg,
            50.0,
            20_000.0,
            "kg",
        ),
    ] {
        if let Some(e) = range(k, v, lo, hi, unit) {
            return Err(e);
        }
    }
    if spec.inertia_kg_m2.len() != 3 {
        return Err(at_key(
            "inertia_kg_m2",
            format!(
                "{} values where three are needed: roll, pitch and yaw, kg·m²",
                spec.inertia_kg_m2.len()
            ),
        ));
    }
    let i = &spec.inertia_kg_m2;
    if let Some(e) = (0..3).find_map(|j| range("inertia_kg_m2", i[j], 1.0, 1e6, "kg·m²")) {
        return Err(e);
    }
    // Principal moments of a rigid body obey the triangle inequality.
    if i[0] > i[1] + i[2] || i[1] > i[0] + i[2] || i[2] > i[0] + i[1] {
        return Err(at_key(
            "inertia_kg_m2",
            format!(
                "[{}, {}, {}] kg·m² is no rigid body's: each moment must be at most the sum of the other two",
                i[0], i[1], i[2]
            ),
        ));
    }
    let a = spec.cg_to_front_axle_m;
    if !(a.is_finite() && a > 0.0 && a < spec.wheelbase_m) {
        return Err(at_key(
            "cg_to_front_axle_m",
            format!(
                "{a} m: the centre of gravity must lie between the axles (0 to {} m)",
                spec.wheelbase_m
            ),
        ));
    }
    for (k, arb) in [
        ("front_antiroll", &spec.front_antiroll),
        ("rear_antiroll", &spec.rear_antiroll),
    ] {
        if let Some(b) = arb {
            if let Some(e) = range(
                &format!("{k}.rate_nm_per_rad"),
                b.rate_nm_per_rad,
                1e-3,
                1e7,
                "N·m/rad",
            )
            .or_else(|| range(&format!("{k}.lever_m"), b.lever_m, 0.01, 2.0, "m"))
            {
                return Err(e);
            }
        }
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut front = crate::model::urdf::load(&base.join(&spec.front))?;
    let rear = crate::model::urdf::load(&base.join(&spec.rear))?;
    let mut spec = spec;
    if let Some(st) = &spec.steering {
        if let Some(e) = range("steering.ratio", st.ratio, 2.0, 100.0, "") {
            return Err(e);
        }
        let m = st.rack_mass_kg.unwrap_or(DEFAULT_RACK_MASS_KG);
        if let Some(e) = range("steering.rack_mass_kg", m, 0.1, 100.0, "kg") {
            return Err(e);
        }
        if front.rack.is_none() {
            front = steering::with_rack(&front, 0.5 * m)
                .map_err(|e| at_key("steering", format!("{}: {e}", spec.front.display())))?;
        }
    }
    if let Some(d) = spec.drive.as_ref().and_then(|d| d.axle.as_deref()) {
        if !["front", "rear", "all"].contains(&d) {
            return Err(at_key(
                "drive.axle",
                format!("'{d}': \"front\", \"rear\" or \"all\""),
            ));
        }
    }
    if let Some(t) = &spec.tire {
        spec.tire_model = Some(tire_model(t, base, &at_key)?);
    }
    Ok((spec, front, rear))
}

/// The rack mass a car's steering adds when its front corner has no rack, kg.
pub const DEFAULT_RACK_MASS_KG: f64 = 3.0;

/// The tyre law a `[tire]` table names: a `.tir` file or a linear tyre.
fn tire_model(
    t: &TireSpec,
    base: &Path,
    at_key: &dyn Fn(&str, String) -> Error,
) -> Result<crate::model::tire::TireModel, Error> {
    use crate::model::tire::{LinearTire, TireModel};
    let linear_keys = [
        (
            "cornering_stiffness_n_per_rad",
            t.cornering_stiffness_n_per_rad,
        ),
        ("longitudinal_stiffness_n", t.longitudinal_stiffness_n),
        ("nominal_load_n", t.nominal_load_n),
        ("relaxation_length_m", t.relaxation_length_m),
        ("friction", t.friction),
    ];
    match (&t.file, t.model.as_deref()) {
        (Some(f), None) => {
            if let Some((k, _)) = linear_keys.iter().find(|(_, v)| v.is_some()) {
                return Err(at_key(
                    &format!("tire.{k}"),
                    "a .tir file gives its own stiffnesses: this key is for model = \"linear\""
                        .into(),
                ));
            }
            Ok(TireModel::MagicFormula(Box::new(
                crate::model::tire::read_tir(&base.join(f))?,
            )))
        }
        (None, Some("linear")) => {
            let mut v = [0.0; 5];
            for (i, (k, x)) in linear_keys.iter().enumerate() {
                let (lo, hi, default) = match i {
                    3 => (1e-3, 5.0, Some(0.5)),
                    4 => (0.0, 5.0, Some(1.0)),
                    _ => (1.0, 1e7, None),
                };
                let x = match (x, default) {
                    (Some(x), _) => *x,
                    (None, Some(d)) => d,
                    (None, None) => {
                        return Err(at_key(
                            &format!("tire.{k}"),
                            "missing: a linear tyre needs cornering_stiffness_n_per_rad, longitudinal_stiffness_n and nominal_load_n".into(),
                        ))
                    }
                };
                if !(x.is_finite() && x >= lo && x <= hi) {
                    return Err(at_key(
                        &format!("tire.{k}"),
                        format!("{x} must lie in [{lo}, {hi}]"),
                    ));
                }
                v[i] = x;
            }
            Ok(TireModel::Linear(LinearTire {
                cornering_stiffness_n_per_rad: v[0],
                longitudinal_stiffness_n: v[1],
                nominal_load_n: v[2],
                relaxation_length_m: v[3],
                friction: v[4],
            }))
        }
        (None, Some(m)) => Err(at_key(
            "tire.model",
            format!("'{m}': \"linear\" (or give file = \"….tir\" for a Magic Formula tyre)"),
        )),
        (Some(_), Some(_)) => Err(at_key(
            "tire",
            "either file (a .tir) or model = \"linear\", not both".into(),
        )),
        (None, None) => Err(at_key(
            "tire",
            "needs file = \"….tir\" (Magic Formula 6.1) or model = \"linear\"".into(),
        )),
    }
}

/// The chassis's rotation from its design attitude (ISO 8855): roll about x (rad, left side
/// up positive), pitch about y (rad, nose down positive), yaw about z (rad, to the left),
/// applied roll first, then pitch, then yaw. The car, its statics and the viewer's bodies all
/// turn by this one convention.
pub fn attitude(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll_rad, pitch_rad, yaw_rad)
}

/// Mirror a point or vector across the car's centre plane (y → −y).
pub fn mirror(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

/// Where corner `k` (fl, fr, rl, rr) of a car goes: its template (the front or rear left
/// corner), whether it is mirrored to the right side, its shift along x that puts its wheel
/// centre on its axle, and its axle's anti-roll bar.
pub struct Placement<'a> {
    pub template: &'a Mechanism,
    pub flip: bool,
    pub dx: Vector3<f64>,
    pub antiroll: Option<&'a AntiRollSpec>,
}

impl<'a> Placement<'a> {
    pub fn of(
        spec: &'a CarSpec,
        front: &'a Mechanism,
        rear: &'a Mechanism,
        k: usize,
    ) -> Result<Self, String> {
        let (template, axle_x, antiroll) = if k < 2 {
            (front, spec.cg_to_front_axle_m, spec.front_antiroll.as_ref())
        } else {
            (
                rear,
                spec.cg_to_front_axle_m - spec.wheelbase_m,
                spec.rear_antiroll.as_ref(),
            )
        };
        let tire = template
            .tire
            .as_ref()
            .ok_or_else(|| format!("{}: the corner has no tyre", CORNERS[k]))?;
        let spindle_x = template.links[tire.link].frame_origin.x;
        Ok(Placement {
            template,
            flip: k % 2 == 1,
            dx: Vector3::new(axle_x - spindle_x, 0.0, 0.0),
            antiroll,
        })
    }

    /// A point (or a link frame's origin) of the template, in the car.
    pub fn point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.vector(p) + self.dx
    }

    /// A direction of the template, in the car (mirrored, not shifted).
    pub fn vector(&self, a: &Vector3<f64>) -> Vector3<f64> {
        if self.flip {
            mirror(a)
        } else {
            *a
        }
    }

    /// A rotation of the template, in the car: M·R·M on the mirrored side.
    pub fn rotation(&self, r: &Rotation3<f64>) -> Rotation3<f64> {
        if self.flip {
            let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
            Rotation3::from_matrix_unchecked(m * r.matrix() * m)
        } else {
            *r
        }
    }

    /// The template's hardpoint where the anti-roll bar's drop link meets the lower arm
    /// (SPRING_A unless the bar names another), when the axle has a bar.
    pub fn antiroll_hardpoint(&self) -> Option<&'a str> {
        self.antiroll
            .map(|a| a.at.as_deref().unwrap_or(HardpointId::SpringA.name()))
    }
}

/// What the assembly takes from a corner's own kinematics: its main spring at the corner's
/// static position on its rig (the curve, m and N, and the free length that puts it there, m),
/// its damping at the coilover (N·s/m) and its lower arm's link (for the anti-roll bars).
#[derive(Debug, Clone)]
pub struct CornerAtRest {
    pub spring_curve: Curve,
    pub spring_free_length_m: f64,
    pub damper_ns_per_m: f64,
    pub lower_arm: usize,
}
