//! The `[model]` of a scene: model types, the one preset table, and the resolution of a
//! lumped parameter set or a multibody URDF with its overrides.

use super::*;

/// The model of a case, validated.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSpec {
    QuarterCar(QuarterCar),
    /// Seed 003's 2-DOF half car.
    HalfCar(HalfCar),
    /// The 4-DOF half car with axle masses.
    HalfCar4(HalfCar),
    FullCar(FullCar),
    /// The rapier multibody of a URDF, with the mechanism loaded and overrides applied.
    Multibody(Box<MultibodySpec>),
    /// The whole car in rapier, from a car file and its corners.
    Car(Box<CarModel>),
    /// A multibody corner's exact linearisation about its static position (or a rung between
    /// it and the classic 2-DOF: its [`crate::plant::linearised::Effects`]).
    Linearised(Box<LinearisedSpec>),
    /// The single-track (bicycle) model derived from a car (`compare` on a car that handles).
    Bicycle(Box<crate::model::params::Bicycle>),
}

/// A lumped corner derived from a multibody corner's URDF and overrides.
#[derive(Debug, Clone)]
pub struct LinearisedSpec {
    /// The corner it is derived from.
    pub corner: MultibodySpec,
    pub effects: crate::plant::linearised::Effects,
    /// Its parameters, from the Newton kinematics at the static position.
    pub model: std::sync::Arc<crate::reduce::linearised::Linearised>,
}

impl PartialEq for LinearisedSpec {
    fn eq(&self, o: &Self) -> bool {
        self.corner == o.corner && self.effects == o.effects
    }
}

impl LinearisedSpec {
    /// The lumped corner with effects `fx` of a multibody corner.
    pub fn of(corner: &MultibodySpec, fx: crate::plant::linearised::Effects) -> Result<Self> {
        let l = crate::reduce::linearised::linearise(&corner.mechanism, corner.params.gravity_mps2)
            .map_err(|e| {
                crate::error::Error::input(crate::error::Location::file(&corner.urdf_path), e)
            })?;
        Ok(LinearisedSpec {
            corner: corner.clone(),
            effects: fx,
            model: std::sync::Arc::new(l),
        })
    }
}

/// A car model: its description, its corners and the solver's settings.
#[derive(Debug, Clone)]
pub struct CarModel {
    pub car_path: PathBuf,
    pub spec: crate::model::car::CarSpec,
    pub front: std::sync::Arc<crate::model::mechanism::Mechanism>,
    pub rear: std::sync::Arc<crate::model::mechanism::Mechanism>,
    /// Rapier's multibody tree (reduced coordinates, the default) or impulse joints.
    pub reduced: bool,
    /// Rapier substeps per step and solver iterations per substep; `None` for the
    /// formulation's own (`plant::car::tree_options`, `maximal_options`).
    pub solver_iterations: Option<usize>,
    pub pgs_iterations: Option<usize>,
    /// Rapier steps per step, the forces evaluated before each; `None` for the formulation's.
    pub force_steps: Option<usize>,
    pub gravity_mps2: f64,
    /// Contact patches held in x and y with this stiffness, N/m; `None` for free patches.
    pub patch: Option<f64>,
    /// Each tyre on the road as a surface (enveloping it by the tyre's radius), not a post.
    pub surface: bool,
    /// The tyres' law in the road's plane (none: they push only along the road's normal).
    pub tire: Option<crate::model::tire::TireModel>,
    /// The law linearised at each wheel's static load (`tire = "linear"`).
    pub linear_tires: bool,
    /// The road's friction, times the one the tyres were measured on.
    pub road_friction: f64,
    /// Slip and inclination read from the chassis's heading and the nominal steer
    /// (`tire_kinematics = "rigid"`): no roll steer, bump steer, toe, camber or Ackermann.
    pub rigid_kinematics: bool,
}

/// The horizontal stiffness of a held contact patch (a tyre's lateral stiffness), N/m.
pub const DEFAULT_PATCH_STIFFNESS: f64 = 2.0e5;

impl PartialEq for CarModel {
    fn eq(&self, o: &Self) -> bool {
        self.car_path == o.car_path
            && self.solver_iterations == o.solver_iterations
            && self.pgs_iterations == o.pgs_iterations
            && self.force_steps == o.force_steps
            && self.reduced == o.reduced
            && self.patch == o.patch
            && self.surface == o.surface
            && self.tire == o.tire
            && self.linear_tires == o.linear_tires
            && self.road_friction == o.road_friction
            && self.rigid_kinematics == o.rigid_kinematics
    }
}

/// A multibody model: its parameters and the validated mechanism.
#[derive(Debug, Clone)]
pub struct MultibodySpec {
    pub params: crate::model::params::Multibody,
    pub urdf_path: PathBuf,
    pub mechanism: std::sync::Arc<crate::model::mechanism::Mechanism>,
}

impl PartialEq for MultibodySpec {
    fn eq(&self, o: &Self) -> bool {
        self.params == o.params && self.urdf_path == o.urdf_path
    }
}

impl ModelSpec {
    pub fn type_name(&self) -> &'static str {
        match self {
            ModelSpec::QuarterCar(_) => "quarter_car",
            ModelSpec::HalfCar(_) => "half_car",
            ModelSpec::HalfCar4(_) => "half_car_4dof",
            ModelSpec::FullCar(_) => "full_car",
            ModelSpec::Multibody(_) => "multibody",
            ModelSpec::Car(_) => "car",
            ModelSpec::Linearised(_) => "linearised",
            ModelSpec::Bicycle(_) => "bicycle",
        }
    }
}

/// Model types a scene can name.
pub const MODEL_TYPES: [&str; 7] = [
    "multibody",
    "linearised",
    "car",
    "quarter_car",
    "half_car",
    "half_car_4dof",
    "full_car",
];

/// A preset's parameters as a scene's `[model]` keys.
pub(super) fn preset_keys<T: serde::Serialize>(p: T) -> toml::Table {
    match toml::Value::try_from(p) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    }
}

/// A named parameter set of a lumped model type.
pub struct Preset {
    /// The model type it is for.
    pub model: &'static str,
    pub name: &'static str,
    /// Its parameters as `[model]` keys.
    pub params: fn() -> toml::Table,
}

const fn preset(model: &'static str, name: &'static str, params: fn() -> toml::Table) -> Preset {
    Preset {
        model,
        name,
        params,
    }
}

/// The one table of presets: a preset is valid for a model type exactly when it is listed.
pub const PRESETS: [Preset; 6] = [
    preset("quarter_car", "seed001", || {
        preset_keys(QuarterCar::seed001())
    }),
    preset("quarter_car", "seed002", || {
        preset_keys(QuarterCar::seed002())
    }),
    preset("quarter_car", "passenger", || {
        preset_keys(QuarterCar::passenger())
    }),
    preset("half_car", "seed003", || preset_keys(HalfCar::seed003())),
    preset("half_car_4dof", "seed003", || {
        preset_keys(HalfCar::seed003())
    }),
    preset("full_car", "ikenaga2000", || {
        preset_keys(FullCar::ikenaga2000())
    }),
];

pub(super) fn resolve_model(
    src: &Source,
    scene: &toml::Table,
    locate: &dyn Fn(Vec<Seg>) -> Vec<Seg>,
) -> Result<ModelSpec> {
    let at = |k: &str| locate(vec![key("model"), key(k)]);
    let table = match scene.get("model") {
        Some(toml::Value::Table(t)) => t.clone(),
        Some(_) => return Err(src.error(&[key("model")], "must be a table ([model])")),
        None => return Err(src.error(&[], "the scene has no [model] table")),
    };
    let types = MODEL_TYPES;
    let ty = match table.get("type") {
        Some(toml::Value::String(s)) => s.clone(),
        Some(_) => return Err(src.error(&at("type"), "must be a string")),
        None => {
            return Err(src.error(
                &[key("model")],
                format!("needs a type: one of {}", types.join(", ")),
            ))
        }
    };
    if !types.contains(&ty.as_str()) {
        return Err(src.error(
            &at("type"),
            format!("unknown model '{ty}'; expected one of {}", types.join(", ")),
        ));
    }
    let presets: Vec<&Preset> = PRESETS.iter().filter(|p| p.model == ty).collect();
    if ty == "multibody" {
        return resolve_multibody(src, &table, locate);
    }
    if ty == "car" {
        return resolve_car(src, &table, locate);
    }
    if ty == "linearised" {
        return resolve_linearised(src, &table, locate);
    }
    let mut params = toml::Table::new();
    if let Some(p) = table.get("preset") {
        let name = p
            .as_str()
            .ok_or_else(|| src.error(&at("preset"), "must be a string"))?;
        let Some(p) = presets.iter().find(|p| p.name == name) else {
            let names: Vec<&str> = presets.iter().map(|p| p.name).collect();
            return Err(src.error(
                &at("preset"),
                format!(
                    "unknown preset '{name}' for {ty}; expected one of {}",
                    names.join(", ")
                ),
            ));
        };
        params = (p.params)();
    }
    for (k, v) in &table {
        if k == "type" || k == "preset" {
            continue;
        }
        // Characteristics (tables, stops) are typed by the model's own deserialisation.
        const CURVES: [&str; 5] = [
            "spring_table",
            "damper_bump_table",
            "damper_rebound_table",
            "bump_stop",
            "rebound_stop",
        ];
        if !(v.is_float() || v.is_integer() || CURVES.contains(&k.as_str())) {
            return Err(src.error(&at(k), format!("expected a number, found {}", v.type_str())));
        }
        params.insert(k.clone(), v.clone());
    }
    let v = toml::Value::Table(params);
    let loc_err = |(k, m): (String, String)| src.error(&at(&k), m);
    let typed_at = |v: toml::Value| -> Result<toml::Value> { Ok(v) };
    let v = typed_at(v)?;
    Ok(match ty.as_str() {
        "quarter_car" => {
            let p: QuarterCar = typed(src, &[key("model")], v)?;
            p.validate().map_err(loc_err)?;
            ModelSpec::QuarterCar(p)
        }
        "half_car" | "half_car_4dof" => {
            let p: HalfCar = typed(src, &[key("model")], v)?;
            let four = ty == "half_car_4dof";
            p.validate(four).map_err(loc_err)?;
            if four {
                ModelSpec::HalfCar4(p)
            } else {
                ModelSpec::HalfCar(p)
            }
        }
        _ => {
            let p: FullCar = typed(src, &[key("model")], v)?;
            p.validate().map_err(loc_err)?;
            ModelSpec::FullCar(p)
        }
    })
}

/// `[model] type = "car"`: `car` (a car file, relative to the scene), optional
/// `formulation` (`"reduced"`, the default: rapier's multibody tree; or `"maximal"`: every
/// link a rigid body, joints as impulse constraints, about 3× faster), `solver_iterations`
/// (rapier substeps per rapier step, default 2 reduced, 1 maximal), `pgs_iterations` (per
/// substep, default 2 reduced, 16 maximal), `force_steps` (rapier steps per step, the forces
/// evaluated before each: default 2 reduced, 3 maximal), `gravity_mps2`, overrides of the car file (`chassis_mass_kg`,
/// `front_`/`rear_wheel_rate_n_per_m` and `front_`/`rear_wheel_damping_ns_per_m`: each axle's
/// coilover at the wheel through its motion ratio at design), and `contact_patch`:
/// `"free"` (default: the posts push only up, the patches slide without friction) or
/// `"held"` (pads hold each patch in x and y through the tyre's horizontal stiffness
/// `patch_stiffness_n_per_m`, default 200 kN/m, as on a kinematics-and-compliance rig), and
/// `road_contact`: `"post"` (default) or `"surface"` (each tyre a ball on its track of the road
/// as a surface, driven at the road's speed; the drive holds each patch along the road);
/// `tire`: the tyres in the road's plane — `"car"` (default: the car file's `[tire]`, if it
/// has one), `"none"`, `"linear"` (the car's tyre linearised at each wheel's static load) or a
/// `.tir` file (relative to the scene); `road_friction` (times the tyres' measured friction,
/// default 1), and `tire_kinematics`: `"linkage"` (default: each wheel's own axis) or
/// `"rigid"` (the chassis's heading and the nominal steer: no roll steer, camber or toe).
/// The keys of a car's `[model]` (besides `type`).
pub const CAR_KEYS: [&str; 17] = [
    "tire",
    "road_friction",
    "tire_kinematics",
    "car",
    "formulation",
    "force_steps",
    "solver_iterations",
    "pgs_iterations",
    "gravity_mps2",
    "contact_patch",
    "patch_stiffness_n_per_m",
    "road_contact",
    "chassis_mass_kg",
    "front_wheel_rate_n_per_m",
    "rear_wheel_rate_n_per_m",
    "front_wheel_damping_ns_per_m",
    "rear_wheel_damping_ns_per_m",
];

fn resolve_car(
    src: &Source,
    table: &toml::Table,
    locate: &dyn Fn(Vec<Seg>) -> Vec<Seg>,
) -> Result<ModelSpec> {
    let at = |k: &str| locate(vec![key("model"), key(k)]);
    for k in table.keys() {
        if k != "type" && !CAR_KEYS.contains(&k.as_str()) {
            return Err(src.error(
                &at(k),
                format!(
                    "unknown key '{k}' for a car; expected one of {}",
                    CAR_KEYS.join(", ")
                ),
            ));
        }
    }
    let file = table
        .get("car")
        .and_then(|v| v.as_str())
        .ok_or_else(|| src.error(&[key("model")], "a car needs car = \"cars/….toml\""))?;
    let base = src.path.parent().unwrap_or(Path::new("."));
    let car_path = base.join(file);
    if let Err(e) = std::fs::metadata(&car_path) {
        return Err(src.error(
            &at("car"),
            format!("cannot read {}: {e}", car_path.display()),
        ));
    }
    let (mut spec, mut front, mut rear) = crate::model::car::read(&car_path)?;
    let int = |k: &str| -> Result<Option<usize>> {
        match table.get(k) {
            None => Ok(None),
            Some(toml::Value::Integer(n)) if (1..=1000).contains(n) => Ok(Some(*n as usize)),
            Some(v) => Err(src.error(&at(k), format!("{v}: a whole number from 1 to 1000"))),
        }
    };
    let gravity_mps2 = match table.get("gravity_mps2") {
        None => crate::model::params::G,
        Some(v) => match v.as_float().or(v.as_integer().map(|i| i as f64)) {
            Some(g) if g.is_finite() && g >= 0.0 => g,
            _ => return Err(src.error(&at("gravity_mps2"), "a finite number, zero or more")),
        },
    };
    let patch_k = match table.get("patch_stiffness_n_per_m") {
        None => DEFAULT_PATCH_STIFFNESS,
        Some(v) => match v.as_float().or(v.as_integer().map(|i| i as f64)) {
            Some(k) if k.is_finite() && k > 0.0 => k,
            _ => {
                return Err(src.error(
                    &at("patch_stiffness_n_per_m"),
                    "a finite number more than zero (N/m)",
                ))
            }
        },
    };
    // Which of two named choices key `k` makes (`None` or the first: false), the error naming
    // both.
    let second = |k: &str, [a, b]: [&str; 2]| -> Result<bool> {
        match table.get(k).map(|v| v.as_str()) {
            None => Ok(false),
            Some(Some(v)) if v == a => Ok(false),
            Some(Some(v)) if v == b => Ok(true),
            Some(v) => Err(src.error(&at(k), format!("{v:?}: \"{a}\" or \"{b}\""))),
        }
    };
    let patch = if second("contact_patch", ["free", "held"])? {
        Some(patch_k)
    } else if table.contains_key("patch_stiffness_n_per_m") {
        return Err(src.error(
            &at("patch_stiffness_n_per_m"),
            "free contact patches have no stiffness: set contact_patch = \"held\"",
        ));
    } else {
        None
    };
    let surface = second("road_contact", ["post", "surface"])?;
    // Overrides of the car file: the chassis mass, and each axle's coilover rate and damping
    // at the wheel (through the corner's motion ratio at design).
    let number = |k: &str| -> Result<Option<f64>> {
        match table.get(k) {
            None => Ok(None),
            Some(v) => match v.as_float().or(v.as_integer().map(|i| i as f64)) {
                Some(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
                _ => Err(src.error(&at(k), "a finite number more than zero")),
            },
        }
    };
    if let Some(m) = number("chassis_mass_kg")? {
        if !(50.0..=20_000.0).contains(&m) {
            return Err(src.error(
                &at("chassis_mass_kg"),
                format!("{m} kg must lie in [50, 20000] kg"),
            ));
        }
        spec.chassis_mass_kg = m;
    }
    for (axle, m) in [("front", &mut front), ("rear", &mut rear)] {
        let rate_key = format!("{axle}_wheel_rate_n_per_m");
        let damping_key = format!("{axle}_wheel_damping_ns_per_m");
        let (k, c) = (number(&rate_key)?, number(&damping_key)?);
        if k.is_none() && c.is_none() {
            continue;
        }
        let mr = crate::kinematics::statics::solve(m, gravity_mps2)
            .map_err(|e| src.error(&at(&rate_key), format!("{}: {e}", car_path.display())))?
            .design_motion_ratio;
        let Some(co) = m.coilover.as_mut() else {
            return Err(src.error(&at(&rate_key), "the corner has no coilover to set"));
        };
        if k.is_some() && co.table.is_some() {
            return Err(src.error(
                &at(&rate_key),
                "the corner's spring is a table: a wheel rate cannot replace it",
            ));
        }
        use crate::model::mechanism::Rate;
        let (k0, c0) = match co.rate {
            Rate::AtSpring { stiffness, damping } => (stiffness * mr * mr, damping * mr * mr),
            Rate::AtWheel { stiffness, damping } => (stiffness, damping),
        };
        co.rate = Rate::AtWheel {
            stiffness: k.unwrap_or(k0),
            damping: c.unwrap_or(c0),
        };
    }
    let reduced = !second("formulation", ["reduced", "maximal"])?;
    // The tyres in the road's plane: the car file's, none, linearised, or a .tir of the scene's.
    let (tire, linear_tires) = match table.get("tire") {
        None => (spec.tire_model.clone(), false),
        Some(toml::Value::String(t)) => match t.as_str() {
            "car" => (spec.tire_model.clone(), false),
            "none" => (None, false),
            "linear" => match &spec.tire_model {
                Some(m) => (Some(m.clone()), true),
                None => {
                    return Err(src.error(
                        &at("tire"),
                        format!(
                            "\"linear\" linearises the car's tyre, and {} has no [tire]",
                            car_path.display()
                        ),
                    ))
                }
            },
            f => {
                let p = base.join(f);
                let m = crate::model::tire::read_tir(&p)?;
                (
                    Some(crate::model::tire::TireModel::MagicFormula(Box::new(m))),
                    false,
                )
            }
        },
        Some(_) => {
            return Err(src.error(&at("tire"), "\"car\", \"none\", \"linear\" or a .tir file"))
        }
    };
    let road_friction = match table.get("road_friction") {
        None => 1.0,
        Some(v) => match v.as_float().or(v.as_integer().map(|i| i as f64)) {
            Some(m) if m.is_finite() && (0.0..=3.0).contains(&m) => m,
            _ => return Err(src.error(&at("road_friction"), "a number from 0 to 3")),
        },
    };
    let rigid_kinematics = second("tire_kinematics", ["linkage", "rigid"])?;
    if tire.is_none() {
        for k in ["road_friction", "tire_kinematics"] {
            if table.contains_key(k) {
                return Err(src.error(
                    &at(k),
                    "applies to tyres in the road's plane, and the car has none",
                ));
            }
        }
    } else {
        if patch.is_some() {
            return Err(src.error(
                &at("contact_patch"),
                "tyres in the road's plane hold the patches themselves: no held pads",
            ));
        }
        if surface {
            return Err(src.error(
                &at("road_contact"),
                "tyres in the road's plane drive on the posts' level road, not on surfaces",
            ));
        }
        if !reduced && spec.steering.is_some() {
            return Err(src.error(
                &at("formulation"),
                "a car that steers needs the multibody tree (formulation = \"reduced\"): its racks are servos on tree joints",
            ));
        }
    }
    // The static position must exist.
    crate::kinematics::car::statics(&spec, &front, &rear, gravity_mps2)
        .map_err(|e| crate::error::Error::input(crate::error::Location::file(&car_path), e))?;
    Ok(ModelSpec::Car(Box::new(CarModel {
        car_path,
        spec,
        front: std::sync::Arc::new(front),
        rear: std::sync::Arc::new(rear),
        solver_iterations: int("solver_iterations")?,
        pgs_iterations: int("pgs_iterations")?,
        force_steps: int("force_steps")?,
        reduced,
        gravity_mps2,
        patch,
        surface,
        tire,
        linear_tires,
        road_friction,
        rigid_kinematics,
    })))
}

/// The keys of a `linearised` model's effects (booleans), with their defaults: the exact
/// linearisation keeps the contact point and the coupling mass.
pub const EFFECT_KEYS: [(&str, bool); 5] = [
    ("contact_point", true),
    ("coupling_mass", true),
    ("element_laws", false),
    ("stops", false),
    ("tyre_lift_off", false),
];

/// The multibody's keys a linearised corner takes: its URDF and the overrides of its elements.
pub const LINEARISED_KEYS: [&str; 7] = [
    "urdf",
    "wheel_rate_n_per_m",
    "wheel_damping_ns_per_m",
    "tire_n_per_m",
    "tire_damping_ns_per_m",
    "chassis_mass_kg",
    "gravity_mps2",
];

/// `[model] type = "linearised"`: the multibody's keys (`urdf` and its overrides) without its
/// solver's, and the effects kept ([`EFFECT_KEYS`]).
fn resolve_linearised(
    src: &Source,
    table: &toml::Table,
    locate: &dyn Fn(Vec<Seg>) -> Vec<Seg>,
) -> Result<ModelSpec> {
    let at = |k: &str| locate(vec![key("model"), key(k)]);
    let mut t = table.clone();
    t.remove("type");
    for k in t.keys() {
        if [
            "accuracy",
            "solver_iterations",
            "pgs_iterations",
            "fold_wheel",
            "road_contact",
        ]
        .contains(&k.as_str())
        {
            return Err(src.error(
                &at(k),
                format!("a linearised corner is not stepped by rapier and stands on a post: '{k}' is the multibody's"),
            ));
        }
        if !LINEARISED_KEYS.contains(&k.as_str()) && !EFFECT_KEYS.iter().any(|e| e.0 == k) {
            let mut all: Vec<&str> = LINEARISED_KEYS.to_vec();
            all.extend(EFFECT_KEYS.iter().map(|e| e.0));
            return Err(src.error(
                &at(k),
                format!(
                    "unknown key '{k}' for a linearised corner; expected one of {}",
                    all.join(", ")
                ),
            ));
        }
    }
    let mut flags = [false; 5];
    for (i, (k, default)) in EFFECT_KEYS.iter().enumerate() {
        flags[i] = match t.remove(*k) {
            None => *default,
            Some(toml::Value::Boolean(b)) => b,
            Some(v) => {
                return Err(src.error(&at(k), format!("{v}: true or false")));
            }
        };
    }
    let fx = crate::plant::linearised::Effects {
        contact_point: flags[0],
        coupling_mass: flags[1],
        element_laws: flags[2],
        stops: flags[3],
        tyre_lift_off: flags[4],
    };
    let ModelSpec::Multibody(m) = resolve_multibody(src, &t, locate)? else {
        unreachable!("resolve_multibody returns a multibody")
    };
    if m.mechanism.tire.is_none() || m.mechanism.coilover.is_none() {
        return Err(src.error(
            &at("urdf"),
            format!(
                "{}: a linearised corner needs a <wb:tire> and a main spring",
                m.urdf_path.display()
            ),
        ));
    }
    Ok(ModelSpec::Linearised(Box::new(LinearisedSpec::of(&m, fx)?)))
}

pub(super) fn resolve_multibody(
    src: &Source,
    table: &toml::Table,
    locate: &dyn Fn(Vec<Seg>) -> Vec<Seg>,
) -> Result<ModelSpec> {
    use crate::model::mechanism::Rate;
    let at = |k: &str| locate(vec![key("model"), key(k)]);
    let mut t = table.clone();
    t.remove("type");
    if t.contains_key("preset") {
        return Err(src.error(
            &at("preset"),
            "the multibody takes its parameters from its URDF: no preset",
        ));
    }
    let p: crate::model::params::Multibody = typed(src, &[key("model")], toml::Value::Table(t))?;
    p.validate().map_err(|(k, m)| src.error(&at(&k), m))?;
    let base = src.path.parent().unwrap_or(Path::new("."));
    let urdf_path = base.join(&p.urdf);
    if let Err(e) = std::fs::metadata(&urdf_path) {
        return Err(src.error(
            &at("urdf"),
            format!("cannot read {}: {e}", urdf_path.display()),
        ));
    }
    let mut mech = crate::model::urdf::load(&urdf_path)?;
    if mech.free_chassis().is_some() {
        return Err(src.error(
            &at("urdf"),
            format!(
                "{} is a car (its chassis is free): the multibody model takes a corner on a rig; simulate a car with [model] type = \"car\" and car = \"cars/….toml\"",
                urdf_path.display()
            ),
        ));
    }
    if let Some(co) = mech.coilover.as_mut() {
        if p.wheel_rate_n_per_m.is_some() || p.wheel_damping_ns_per_m.is_some() {
            // Overrides are wheel rates; keep the URDF's other value as a wheel rate too.
            let (k0, c0) = match co.rate {
                Rate::AtWheel { stiffness, damping } => (stiffness, damping),
                Rate::AtSpring { .. } => (f64::NAN, f64::NAN),
            };
            let k = p.wheel_rate_n_per_m.unwrap_or(k0);
            let c = p.wheel_damping_ns_per_m.unwrap_or(c0);
            if !(k.is_finite() && c.is_finite()) {
                return Err(src.error(&at("wheel_rate_n_per_m"), "the URDF gives its coilover at the spring: override both wheel_rate_n_per_m and wheel_damping_ns_per_m"));
            }
            co.rate = Rate::AtWheel {
                stiffness: k,
                damping: c,
            };
        }
    }
    if let Some(tire) = mech.tire.as_mut() {
        if let Some(k) = p.tire_n_per_m {
            tire.stiffness = k;
        }
        if let Some(c) = p.tire_damping_ns_per_m {
            tire.damping = c;
        }
    }
    if let Some(m) = p.chassis_mass_kg {
        let chassis = mech.rig_chassis().ok_or_else(|| {
            src.error(
                &at("chassis_mass_kg"),
                "the URDF has no chassis on a prismatic rig joint",
            )
        })?;
        let l = &mut mech.links[chassis];
        l.inertia *= m / l.mass;
        l.mass = m;
    }
    // The static position must exist (a spring's free length may leave none).
    if mech.tire.is_some() && mech.coilover.is_some() {
        crate::kinematics::statics::solve(&mech, p.gravity_mps2)
            .map_err(|e| crate::error::Error::input(crate::error::Location::file(&urdf_path), e))?;
    }
    Ok(ModelSpec::Multibody(Box::new(MultibodySpec {
        params: p,
        urdf_path,
        mechanism: std::sync::Arc::new(mech),
    })))
}
