//! Co-simulation: one case of a scene stepped by an outside master (an FMU's importer:
//! fmpy, Simulink's FMU block, a Modelica tool, a hardware-in-the-loop rig) with the road under
//! each wheel and each actuator's force as its inputs, every signal of the plant as its
//! outputs and the scene's numbers as its parameters; its state saved, restored and
//! serialised.
//!
//! [`Interface`] is what the master sees (the variables, their value references, units and
//! start values, the fixed internal step); [`CoSim`] steps it. The stepping is
//! [`super::simulate::step_loop`]'s, so an FMU fed the road of a scene reproduces
//! `wishbone simulate` of that scene:
//!
//! - the road under wheel `w` over a communication step from `t0` is `z + ż·(t − t0)` from
//!   the inputs `in.road_z_m` and `in.road_vz_mps` set at `t0` (a first-order hold; ż = 0
//!   holds the height). A height that differs from where the road had got to is an exact
//!   jump at the communication point: the tyre damper's impulse, as a step of a scene;
//! - each actuator pushes with its input force plus the case's controller's (a passive case:
//!   the input alone), held over each internal step;
//! - the communication step is any whole multiple of the scene's `sim.dt_s`, the internal
//!   step, at which the plant, its guards and the controller are stepped.
//!
//! Parameters: the model's numbers (rates, damping, masses, gravity) rebuild the plant and its
//! static position, so they are *fixed* (settable before initialisation; applied as the
//! scene's `--set` keys); the controller's gains act on the next step, so they are *tunable*.
//!
//! A saved state is a copy of the plant ([`crate::plant::Plant::duplicate`]); a serialised
//! state is the parameters and inputs at the start and every input, gain and step since, which
//! deserialising replays from the static position: rapier is deterministic on one machine and
//! build, so the replay lands on the same bits (the token holds the build's interface).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use sha2::{Digest, Sha256};

use super::simulate::{bind_controllers, build_plant};
use crate::control::{Controller, ControllerSpec};
use crate::error::{Error, Result};
use crate::model::mechanism::{Mechanism, Rate};
use crate::plant::Plant;
use crate::road::WheelRoad;
use crate::scene::{Case, ModelSpec, Scene};

/// What a variable is to the master (FMI's causality).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Output,
    Input,
    Parameter,
}

/// When a variable may change (FMI's variability).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Changes at any time (inputs, outputs).
    Continuous,
    /// Set before initialisation only: changing it needs the plant rebuilt.
    Fixed,
    /// Settable between communication steps.
    Tunable,
}

/// One variable the master sees.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name: an output under its CSV name (`body_z_m`), an input as `in.…`
    /// (`in.road_z_m`), a parameter as its scene key (`model.chassis_mass_kg`,
    /// `controller.kp`).
    pub name: String,
    /// FMI's value reference: 1, 2, … in the order of [`Interface::variables`] (0 is time).
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    /// The SI unit from the name's suffix (`m`, `m/s`, `N`, `N.s/m` …), if it has one.
    pub unit: Option<&'static str>,
    pub description: String,
    /// The start value of an input or parameter.
    pub start: Option<f64>,
}

/// A unit of the variables: its name and exponents of FMI's base units (kg, m, s, rad) and the
/// factor to SI (deg → rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub factor: f64,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32, factor: f64) -> Unit {
    Unit {
        name,
        kg,
        m,
        s,
        rad,
        factor,
    }
}

/// Signal and key suffixes (GUIDE §2) and their units, longer suffixes first.
const SUFFIXES: [(&str, Unit); 18] = [
    ("_mps2", unit("m/s2", 0, 1, -2, 0, 1.0)),
    ("_radps2", unit("rad/s2", 0, 0, -2, 1, 1.0)),
    ("_radps", unit("rad/s", 0, 0, -1, 1, 1.0)),
    ("_mps", unit("m/s", 0, 1, -1, 0, 1.0)),
    ("_ns_per_m", unit("N.s/m", 1, 0, -1, 0, 1.0)),
    ("_nm_per_rad", unit("N.m/rad", 1, 2, -2, -1, 1.0)),
    ("_n_per_m", unit("N/m", 1, 0, -2, 0, 1.0)),
    ("_kg_m2", unit("kg.m2", 1, 2, 0, 0, 1.0)),
    ("_nm", unit("N.m", 1, 2, -2, 0, 1.0)),
    ("_n", unit("N", 1, 1, -2, 0, 1.0)),
    (
        "_deg",
        unit("deg", 0, 0, 0, 1, std::f64::consts::PI / 180.0),
    ),
    ("_rad", unit("rad", 0, 0, 0, 1, 1.0)),
    ("_mm", unit("mm", 0, 1, 0, 0, 1e-3)),
    ("_m", unit("m", 0, 1, 0, 0, 1.0)),
    ("_hz", unit("Hz", 0, 0, -1, 0, 1.0)),
    ("_kg", unit("kg", 1, 0, 0, 0, 1.0)),
    ("_j", unit("J", 1, 2, -2, 0, 1.0)),
    ("_s", unit("s", 0, 0, 1, 0, 1.0)),
];

/// The unit a name's suffix gives (`body_vz_mps` → m/s), if any.
pub fn unit_of(name: &str) -> Option<Unit> {
    let key = name.rsplit('.').next().unwrap_or(name);
    SUFFIXES
        .iter()
        .find(|(s, _)| key.strip_suffix(s).is_some_and(|stem| !stem.is_empty()))
        .map(|(_, u)| *u)
}

/// What a parameter acts on.
#[derive(Debug, Clone, PartialEq)]
enum Binding {
    /// A key of the scene's `[model]`, applied as `--set model.KEY=VALUE`.
    Model(String),
    /// A gain of every actuator's controller, changed in place.
    Gain(Gain),
}

/// The gains of a PID-type controller that a master may tune.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Gain {
    Kp,
    Ki,
    Kd,
    Setpoint,
}

/// Which signal a wheel's inputs measure against: the plant's actuator names where there is
/// one actuator per wheel (`fl`, `front`), else `w0`, `w1` …; a single wheel has no prefix.
fn wheel_prefixes(plant: &dyn Plant) -> Vec<String> {
    let n = plant.wheel_sites().len();
    let acts = plant.actuators();
    if n == 1 {
        vec![String::new()]
    } else if acts.len() == n {
        acts.iter().map(|a| format!("{a}_")).collect()
    } else {
        (0..n).map(|i| format!("w{i}_")).collect()
    }
}

/// The outputs the case's controller adds to the plant's signals (its P, I and D terms, N, of
/// the first actuator, as the CSV has them), when it is active.
const CONTROLLER_TERMS: [&str; 3] = ["ctrl_p_n", "ctrl_i_n", "ctrl_d_n"];

/// What a master sees of one case of a scene, and where the scene is.
#[derive(Debug, Clone)]
pub struct Interface {
    /// The scene file and the `KEY=VALUE` overrides it is loaded with.
    pub scene: PathBuf,
    pub sets: Vec<String>,
    /// The scene's name and description, and the case's name.
    pub name: String,
    pub description: String,
    pub case: String,
    /// The model type (`multibody`, `car`, `quarter_car` …).
    pub model: String,
    /// The fixed internal step (the scene's `sim.dt_s`), s: a communication step is a whole
    /// multiple of it.
    pub dt_s: f64,
    /// The scene's duration, s (the default experiment's stop time).
    pub duration_s: f64,
    /// Outputs, then inputs, then parameters; value reference = position + 1.
    pub variables: Vec<Variable>,
    /// How many outputs, wheels and actuators.
    pub n_outputs: usize,
    pub n_wheels: usize,
    pub n_actuators: usize,
    bindings: Vec<Binding>,
    /// Whether the case's controller is active (its terms are outputs).
    active: bool,
    /// A digest of everything above that a master or a saved state relies on.
    pub token: String,
}

/// The model's numbers a master may set before initialisation: (scene key under `model.`,
/// value now, description). The value is what the case's plant is built with (a URDF's coilover
/// at the spring reported at the wheel through the design motion ratio).
fn model_numbers(case: &Case) -> std::result::Result<Vec<(String, f64, String)>, String> {
    let mut out = Vec::new();
    let mut push = |k: &str, v: f64, d: &str| out.push((k.to_string(), v, d.to_string()));
    let at_wheel = |m: &Mechanism, g: f64| -> std::result::Result<Option<(f64, f64)>, String> {
        let Some(co) = &m.coilover else {
            return Ok(None);
        };
        if co.table.is_some() {
            return Ok(None);
        }
        Ok(Some(match co.rate {
            Rate::AtWheel { stiffness, damping } => (stiffness, damping),
            Rate::AtSpring { stiffness, damping } => {
                let mr = crate::kinematics::statics::solve(m, g)?.design_motion_ratio;
                (stiffness * mr * mr, damping * mr * mr)
            }
        }))
    };
    match &case.model {
        ModelSpec::Multibody(mb) => {
            let m = &mb.mechanism;
            let g = mb.params.gravity_mps2;
            if let Some((k, c)) = at_wheel(m, g)? {
                push(
                    "wheel_rate_n_per_m",
                    k,
                    "Coilover rate at the wheel (through the motion ratio at design)",
                );
                push(
                    "wheel_damping_ns_per_m",
                    c,
                    "Coilover damping at the wheel (through the motion ratio at design)",
                );
            }
            if let Some(t) = &m.tire {
                push("tire_n_per_m", t.stiffness, "Tyre radial stiffness");
                push("tire_damping_ns_per_m", t.damping, "Tyre radial damping");
            }
            if let Some(ch) = m.rig_chassis() {
                push(
                    "chassis_mass_kg",
                    m.links[ch].mass,
                    "Chassis (the corner's share of the sprung) mass; its inertia scales with it",
                );
            }
            push("gravity_mps2", g, "Gravity");
        }
        ModelSpec::Car(c) => {
            push(
                "chassis_mass_kg",
                c.spec.chassis_mass_kg,
                "Chassis (sprung) mass",
            );
            for (axle, m) in [("front", &c.front), ("rear", &c.rear)] {
                if let Some((k, d)) = at_wheel(m, c.gravity_mps2)? {
                    push(
                        &format!("{axle}_wheel_rate_n_per_m"),
                        k,
                        &format!("The {axle} coilovers' rate at the wheel"),
                    );
                    push(
                        &format!("{axle}_wheel_damping_ns_per_m"),
                        d,
                        &format!("The {axle} coilovers' damping at the wheel"),
                    );
                }
            }
            push("gravity_mps2", c.gravity_mps2, "Gravity");
        }
        lumped => {
            let table = match lumped {
                ModelSpec::QuarterCar(p) => toml::Value::try_from(p),
                ModelSpec::HalfCar(p) | ModelSpec::HalfCar4(p) => toml::Value::try_from(p),
                ModelSpec::FullCar(p) => toml::Value::try_from(p),
                _ => unreachable!("the rapier models are matched above"),
            }
            .map_err(|e| e.to_string())?;
            if let toml::Value::Table(t) = table {
                for (k, v) in t {
                    if let Some(x) = v.as_float() {
                        push(&k, x, &format!("The {} model's {k}", lumped.type_name()));
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The tunable gains of a controller: (gain, key, value now, description).
fn controller_gains(spec: &ControllerSpec) -> Vec<(Gain, &'static str, f64, &'static str)> {
    match spec {
        ControllerSpec::Passive => vec![],
        ControllerSpec::Pid {
            kp,
            ki,
            kd,
            setpoint,
            ..
        } => vec![
            (
                Gain::Kp,
                "kp",
                *kp,
                "PID proportional gain (force per unit of the measured signal)",
            ),
            (
                Gain::Ki,
                "ki",
                *ki,
                "PID integral gain (force per unit of the signal, per second)",
            ),
            (
                Gain::Kd,
                "kd",
                *kd,
                "PID derivative gain (force per unit of the signal's rate)",
            ),
            (
                Gain::Setpoint,
                "setpoint",
                *setpoint,
                "PID setpoint of the measured signal",
            ),
        ],
        ControllerSpec::Seed002Pid { .. } => vec![
            (
                Gain::Kp,
                "kp",
                0.8,
                "PID proportional gain (seed 002's Ziegler–Nichols)",
            ),
            (
                Gain::Ki,
                "ki",
                0.375,
                "PID integral gain (seed 002's Ziegler–Nichols)",
            ),
            (
                Gain::Kd,
                "kd",
                0.114,
                "PID derivative gain (seed 002's Ziegler–Nichols)",
            ),
        ],
        ControllerSpec::Pi {
            kp, ki, setpoint, ..
        } => vec![
            (Gain::Kp, "kp", *kp, "PI proportional gain"),
            (Gain::Ki, "ki", *ki, "PI integral gain"),
            (
                Gain::Setpoint,
                "setpoint",
                *setpoint,
                "PI setpoint of the measured signal",
            ),
        ],
        ControllerSpec::Skyhook { c_sky_ns_per_m, .. } => vec![(
            Gain::Kp,
            "c_sky_ns_per_m",
            *c_sky_ns_per_m,
            "Skyhook damping: force −c_sky·(body vertical velocity)",
        )],
    }
}

/// A signal's description for the master, from its name: its words without the unit.
fn describe(signal: &str) -> String {
    let stem = SUFFIXES
        .iter()
        .find_map(|(s, _)| signal.strip_suffix(s).filter(|t| !t.is_empty()))
        .unwrap_or(signal);
    let words = stem.replace('_', " ");
    let mut c = words.chars();
    let cap = c
        .next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect());
    format!("{cap} (the CSV's {signal})")
}

impl Interface {
    /// The interface of case `case` (default the first) of the scene at `scene` loaded with
    /// `sets`. The road comes from the inputs, so a case whose tyre meets the road as a surface
    /// (built ahead of the tyre from the scene's road) is refused.
    pub fn load(scene: &Path, case: Option<&str>, sets: &[String]) -> Result<Interface> {
        let sc = Scene::load(scene, sets)?;
        super::simulate::validate(&sc)?;
        let i = match case {
            Some(name) => sc.case_index(name)?,
            None => 0,
        };
        Interface::of(&sc, i, sets)
    }

    fn of(sc: &Scene, i: usize, sets: &[String]) -> Result<Interface> {
        let case = &sc.cases[i];
        let file = sc.path.display();
        let bad = |m: String| Error::usage(format!("{file}: case '{}': {m}", case.name));
        let surface = match &case.model {
            ModelSpec::Multibody(m) => {
                m.params.road_contact == crate::model::params::RoadContact::Surface
            }
            ModelSpec::Car(c) => c.surface,
            _ => false,
        };
        if surface {
            return Err(bad(
                "road_contact = \"surface\": the tyre then envelops the scene's road ahead of it, \
                 but an FMU takes the road under each wheel from its inputs; export it with \
                 --set model.road_contact=post"
                    .into(),
            ));
        }
        let plant = build_plant(case).map_err(|m| bad(format!("model: {m}")))?;
        let mut vars = Vec::new();
        let mut bindings = Vec::new();
        let mut var = |name: String,
                       causality: Causality,
                       variability: Variability,
                       description: String,
                       start: Option<f64>| {
            let vr = vars.len() as u32 + 1;
            vars.push(Variable {
                unit: unit_of(&name).map(|u| u.name),
                name,
                value_reference: vr,
                causality,
                variability,
                description,
                start,
            });
        };
        let active = case.controller != ControllerSpec::Passive;
        for s in plant.signals() {
            var(
                s.clone(),
                Causality::Output,
                Variability::Continuous,
                describe(s),
                None,
            );
        }
        if active {
            for (s, what) in CONTROLLER_TERMS.iter().zip(["P", "I", "D"]) {
                var(
                    s.to_string(),
                    Causality::Output,
                    Variability::Continuous,
                    format!("The controller's {what} term of the first actuator"),
                    None,
                );
            }
        }
        let n_outputs = plant.signals().len() + if active { 3 } else { 0 };
        let prefixes = wheel_prefixes(plant.as_ref());
        for p in &prefixes {
            let under = if p.is_empty() {
                "the wheel".to_string()
            } else {
                format!("wheel {}", p.trim_end_matches('_'))
            };
            var(
                format!("in.{p}road_z_m"),
                Causality::Input,
                Variability::Continuous,
                format!(
                    "Road height under {under} at the communication point, from the static \
                     position, positive up (a change is an exact jump)"
                ),
                Some(0.0),
            );
            var(
                format!("in.{p}road_vz_mps"),
                Causality::Input,
                Variability::Continuous,
                format!(
                    "Road rate under {under} over the coming communication step (0: the \
                     height is held)"
                ),
                Some(0.0),
            );
        }
        for a in plant.actuators() {
            var(
                format!("in.{a}_force_n"),
                Causality::Input,
                Variability::Continuous,
                format!(
                    "Force of actuator '{a}', pushing its ends apart (positive extends), added \
                     to the case's controller's"
                ),
                Some(0.0),
            );
        }
        for (k, v, d) in model_numbers(case).map_err(|m| bad(format!("model: {m}")))? {
            bindings.push(Binding::Model(k.clone()));
            var(
                format!("model.{k}"),
                Causality::Parameter,
                Variability::Fixed,
                d,
                Some(v),
            );
        }
        for (g, k, v, d) in controller_gains(&case.controller) {
            bindings.push(Binding::Gain(g));
            var(
                format!("controller.{k}"),
                Causality::Parameter,
                Variability::Tunable,
                d.to_string(),
                Some(v),
            );
        }
        let mut iface = Interface {
            scene: sc.path.clone(),
            sets: sets.to_vec(),
            name: sc.name.clone(),
            description: sc.description.clone(),
            case: case.name.clone(),
            model: case.model.type_name().to_string(),
            dt_s: case.sim.dt_s,
            duration_s: case.sim.duration_s,
            variables: vars,
            n_outputs,
            n_wheels: prefixes.len(),
            n_actuators: plant.actuators().len(),
            bindings,
            active,
            token: String::new(),
        };
        iface.token = iface.digest();
        Ok(iface)
    }

    /// A digest of the interface: the crate's version, the case, the step and every variable.
    fn digest(&self) -> String {
        let mut h = Sha256::new();
        h.update(env!("CARGO_PKG_VERSION"));
        h.update(format!(
            "|{}|{}|{}|{:?}|{:?}|",
            self.name, self.case, self.model, self.dt_s, self.duration_s
        ));
        for v in &self.variables {
            h.update(format!(
                "{}|{}|{:?}|{:?}|{:?}|{:?};",
                v.name, v.value_reference, v.causality, v.variability, v.unit, v.start
            ));
        }
        let d = h.finalize();
        let hex: String = d.iter().map(|b| format!("{b:02x}")).collect();
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &hex[0..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..32]
        )
    }

    /// The variables of one causality, in order.
    pub fn of_causality(&self, c: Causality) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(move |v| v.causality == c)
    }

    /// The variable with value reference `vr`.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        (vr as usize)
            .checked_sub(1)
            .and_then(|i| self.variables.get(i))
    }

    /// The units the variables use.
    pub fn units(&self) -> Vec<Unit> {
        let mut out: Vec<Unit> = Vec::new();
        for v in &self.variables {
            if let Some(u) = unit_of(&v.name) {
                if !out.iter().any(|o| o.name == u.name) {
                    out.push(u);
                }
            }
        }
        out
    }

    /// The start values of the inputs, then of the parameters.
    pub fn starts(&self) -> (Vec<f64>, Vec<f64>) {
        let starts = |c| {
            self.of_causality(c)
                .map(|v| v.start.unwrap_or(0.0))
                .collect()
        };
        (starts(Causality::Input), starts(Causality::Parameter))
    }

    fn first_input(&self) -> usize {
        self.n_outputs
    }
    fn first_parameter(&self) -> usize {
        self.n_outputs + 2 * self.n_wheels + self.n_actuators
    }

    /// The case rebuilt with the parameter values `params` (in the order of the parameters):
    /// the scene loaded with its overrides and each fixed parameter that differs from its
    /// start; the case's numbers read back must be those asked for (a case's own `set` of the
    /// same key would win over them).
    fn case_with(&self, params: &[f64]) -> std::result::Result<Case, String> {
        let mut sets = self.sets.clone();
        let first = self.first_parameter();
        let changed = |i: usize| {
            params[i].to_bits() != self.variables[first + i].start.unwrap_or(0.0).to_bits()
        };
        for (i, b) in self.bindings.iter().enumerate() {
            let Binding::Model(key) = b else { continue };
            // A coilover's rate and damping go together (a URDF's coilover at the spring is
            // replaced by one at the wheel).
            let partner = |k: &str| {
                self.bindings
                    .iter()
                    .position(|b| *b == Binding::Model(k.to_string()))
            };
            let pair = if let Some(stem) = key.strip_suffix("wheel_rate_n_per_m") {
                partner(&format!("{stem}wheel_damping_ns_per_m"))
            } else if let Some(stem) = key.strip_suffix("wheel_damping_ns_per_m") {
                partner(&format!("{stem}wheel_rate_n_per_m"))
            } else {
                None
            };
            if changed(i) || pair.is_some_and(changed) {
                sets.push(format!("model.{key}={:?}", params[i]));
            }
        }
        let sc = Scene::load(&self.scene, &sets).map_err(|e| e.to_string())?;
        let i = sc.case_index(&self.case).map_err(|e| e.to_string())?;
        let case = sc.cases[i].clone();
        let back = model_numbers(&case)?;
        for (i, b) in self.bindings.iter().enumerate() {
            let Binding::Model(key) = b else { continue };
            let got = back.iter().find(|(k, ..)| k == key).map(|x| x.1);
            let want = params[i];
            let close = got.is_some_and(|g| (g - want).abs() <= 1e-12 * want.abs().max(1e-300));
            if !close {
                return Err(format!(
                    "model.{key} = {want}: the case '{}' is built with {} (its own [[case]] set \
                     of the key wins)",
                    self.case,
                    got.map_or("none".to_string(), |g| g.to_string())
                ));
            }
        }
        Ok(case)
    }
}

/// One entry of a [`CoSim`]'s history since its start.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Entry {
    /// An input or a tunable parameter set to a new value (its value reference).
    Set(u32, f64),
    /// `repeat` communication steps of `n` internal steps each.
    Step { n: u64, repeat: u64 },
}

/// A chunk of the history and the chunk before it: a persistent list, so that a saved state
/// shares the history it grew from (saving is O(1)) and goes on alone after it.
#[derive(Debug)]
struct Chunk {
    entries: Vec<Entry>,
    prev: Option<Arc<Chunk>>,
}

/// The history of a [`CoSim`] since its start.
#[derive(Debug, Clone, Default)]
struct History {
    head: Option<Arc<Chunk>>,
}

impl History {
    fn push(&mut self, e: Entry) {
        if let Some(head) = self.head.as_mut().and_then(Arc::get_mut) {
            if head.entries.len() < 4096 {
                if let (Some(Entry::Step { n, repeat }), Entry::Step { n: n2, .. }) =
                    (head.entries.last_mut(), e)
                {
                    if *n == n2 {
                        *repeat += 1;
                        return;
                    }
                }
                head.entries.push(e);
                return;
            }
        }
        let prev = self.head.take();
        self.head = Some(Arc::new(Chunk {
            entries: vec![e],
            prev,
        }));
    }

    /// Every entry, oldest first.
    fn entries(&self) -> Vec<Entry> {
        let mut chunks = Vec::new();
        let mut c = self.head.as_deref();
        while let Some(ch) = c {
            chunks.push(&ch.entries);
            c = ch.prev.as_deref();
        }
        chunks
            .iter()
            .rev()
            .flat_map(|e| e.iter().copied())
            .collect()
    }
}

impl Drop for History {
    /// Without recursion through a long list.
    fn drop(&mut self) {
        let mut c = self.head.take();
        while let Some(ch) = c {
            match Arc::try_unwrap(ch) {
                Ok(mut ch) => c = ch.prev.take(),
                Err(_) => break,
            }
        }
    }
}

/// Bytes that open a serialised state.
const MAGIC: &[u8; 8] = b"WBFMUST1";

/// One case stepped by an outside master (see the module's documentation).
pub struct CoSim {
    iface: Arc<Interface>,
    plant: Box<dyn Plant>,
    road: WheelRoad,
    ctrls: Vec<(Controller, Option<usize>)>,
    /// Internal steps taken.
    k: u64,
    /// The inputs (per wheel its height and rate, then per actuator its force) and the
    /// parameters now.
    inputs: Vec<f64>,
    params: Vec<f64>,
    /// The road height under each wheel where the plant has it now, m.
    road_now: Vec<f64>,
    /// Heights and rates as the road is fed.
    z_in: Vec<f64>,
    vz_in: Vec<f64>,
    /// The forces of the last internal step, N.
    u: Vec<f64>,
    out: Vec<f64>,
    fresh: bool,
    /// The parameters and inputs at the start, and what happened since.
    start: (Vec<f64>, Vec<f64>),
    history: History,
    /// Why the run stopped (a divergence): no step after it.
    failed: Option<String>,
}

impl CoSim {
    /// Build the case with parameters `params` and inputs `inputs` (in the interface's order)
    /// at its static position, t = 0; the road under each wheel starts at its input height.
    pub fn start(
        iface: Arc<Interface>,
        params: &[f64],
        inputs: &[f64],
    ) -> std::result::Result<CoSim, String> {
        let np = iface.variables.len() - iface.first_parameter();
        let ni = iface.first_parameter() - iface.first_input();
        if params.len() != np || inputs.len() != ni {
            return Err(format!(
                "{} parameters and {} inputs given; the interface has {np} and {ni}",
                params.len(),
                inputs.len()
            ));
        }
        let case = iface.case_with(params)?;
        let mut plant = build_plant(&case).map_err(|m| format!("model: {m}"))?;
        let names: Vec<&str> = iface.variables[..iface.n_outputs]
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        let got = plant.signals().len() + if iface.active { 3 } else { 0 };
        if got != names.len() || plant.signals().iter().zip(&names).any(|(a, b)| a != b) {
            return Err("the parameters changed the plant's signals: rebuild the FMU".into());
        }
        let dt = iface.dt_s;
        plant.check_dt(dt).map_err(|m| format!("sim.dt_s: {m}"))?;
        let ctrls =
            bind_controllers(&case, plant.as_ref()).map_err(|m| format!("controller: {m}"))?;
        let mut road = WheelRoad::fed(plant.wheel_sites());
        let nw = iface.n_wheels;
        let z_in: Vec<f64> = (0..nw).map(|w| inputs[2 * w]).collect();
        let vz_in: Vec<f64> = (0..nw).map(|w| inputs[2 * w + 1]).collect();
        if let Some(x) = inputs.iter().chain(params).find(|x| !x.is_finite()) {
            return Err(format!("a start value {x} is not finite"));
        }
        road.feed(0.0, &z_in, &vz_in);
        plant.reset(&road, dt)?;
        let mut sim = CoSim {
            plant,
            road,
            ctrls,
            k: 0,
            inputs: inputs.to_vec(),
            params: params.to_vec(),
            road_now: z_in.clone(),
            z_in,
            vz_in,
            u: vec![0.0; iface.n_actuators],
            out: vec![0.0; iface.n_outputs],
            fresh: false,
            start: (params.to_vec(), inputs.to_vec()),
            history: History::default(),
            failed: None,
            iface,
        };
        sim.ctrls.iter_mut().for_each(|c| c.0.reset());
        for i in 0..sim.params.len() {
            sim.tune(i, sim.params[i]);
        }
        Ok(sim)
    }

    pub fn interface(&self) -> &Interface {
        &self.iface
    }

    /// Time since the start, s.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.iface.dt_s
    }

    /// The value of variable `vr` now (outputs at the current time).
    pub fn get(&mut self, vr: u32) -> std::result::Result<f64, String> {
        let i = (vr as usize)
            .checked_sub(1)
            .filter(|&i| i < self.iface.variables.len())
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        if i < self.iface.n_outputs {
            if !self.fresh {
                self.refresh();
                if let Some(j) = self.out.iter().position(|x| !x.is_finite()) {
                    let what = format!("{} is not finite", self.iface.variables[j].name);
                    return Err(self.fail(what));
                }
            }
            Ok(self.out[i])
        } else if i < self.iface.first_parameter() {
            Ok(self.inputs[i - self.iface.first_input()])
        } else {
            Ok(self.params[i - self.iface.first_parameter()])
        }
    }

    fn refresh(&mut self) {
        let n = self.plant.signals().len();
        self.plant.outputs(&mut self.out[..n]);
        if self.iface.active {
            let t = self.ctrls[0].0.terms();
            self.out[n..n + 3].copy_from_slice(&t);
        }
        self.fresh = true;
    }

    /// Set input or tunable parameter `vr` to `value`. A road height applies at once: a change
    /// is a jump of the road under that wheel now.
    pub fn set(&mut self, vr: u32, value: f64) -> std::result::Result<(), String> {
        let v = self
            .iface
            .variable(vr)
            .ok_or_else(|| format!("no variable has value reference {vr}"))?;
        if !value.is_finite() {
            return Err(format!("{} = {value}: not a finite number", v.name));
        }
        let i = vr as usize - 1;
        match v.causality {
            Causality::Output => Err(format!("{} is an output: it cannot be set", v.name)),
            Causality::Parameter if v.variability == Variability::Fixed => Err(format!(
                "{} is a fixed parameter: set it before initialisation (it rebuilds the plant)",
                v.name
            )),
            Causality::Parameter => {
                let p = i - self.iface.first_parameter();
                if self.params[p].to_bits() != value.to_bits() {
                    self.params[p] = value;
                    self.tune(p, value);
                    self.history.push(Entry::Set(vr, value));
                }
                Ok(())
            }
            Causality::Input => {
                let j = i - self.iface.first_input();
                if self.inputs[j].to_bits() == value.to_bits() {
                    return Ok(());
                }
                if let Some(f) = &self.failed {
                    return Err(format!("the run stopped: {f}"));
                }
                self.inputs[j] = value;
                self.history.push(Entry::Set(vr, value));
                if j < 2 * self.iface.n_wheels && j % 2 == 0 {
                    self.settle_wheel(j / 2);
                }
                Ok(())
            }
        }
    }

    /// The road under wheel `w` where its height input puts it: a difference is a jump now.
    fn settle_wheel(&mut self, w: usize) {
        let z = self.inputs[2 * w];
        let dz = z - self.road_now[w];
        if dz != 0.0 {
            self.plant.jump(w, dz);
            self.road_now[w] = z;
            self.fresh = false;
        }
    }

    /// Apply tunable parameter `p` (in the order of the parameters) to every controller.
    fn tune(&mut self, p: usize, value: f64) {
        let Binding::Gain(g) = self.iface.bindings[p] else {
            return;
        };
        for (c, _) in &mut self.ctrls {
            if let Controller::Pid(pid) = c {
                match g {
                    Gain::Kp => pid.gains.kp = value,
                    Gain::Ki => pid.gains.ki = value,
                    Gain::Kd => pid.gains.kd = value,
                    Gain::Setpoint => pid.gains.setpoint = value,
                }
            }
        }
    }

    /// One communication step from the master's time `t_s` (since the start) by `h_s`, a whole
    /// multiple of the internal step. A diverged state stops the run with the time and cause.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> std::result::Result<(), String> {
        if let Some(f) = &self.failed {
            return Err(format!("the run stopped: {f}"));
        }
        let dt = self.iface.dt_s;
        let r = h_s / dt;
        let n = r.round();
        if !(h_s > 0.0 && n >= 1.0 && (r - n).abs() <= 1e-6 * n) {
            return Err(format!(
                "communication step {h_s} s: it must be a whole multiple of the internal step \
                 {dt} s (sim.dt_s)"
            ));
        }
        let now = self.time_s();
        if (t_s - now).abs() > 1e-3 * dt {
            return Err(format!(
                "communication point {t_s} s: the FMU is at {now} s (steps are taken in order \
                 from the start, or from a state set back)"
            ));
        }
        self.step_n(n as u64)?;
        self.history.push(Entry::Step {
            n: n as u64,
            repeat: 1,
        });
        Ok(())
    }

    fn step_n(&mut self, n: u64) -> std::result::Result<(), String> {
        let dt = self.iface.dt_s;
        let nw = self.iface.n_wheels;
        for w in 0..nw {
            self.settle_wheel(w);
            self.z_in[w] = self.inputs[2 * w];
            self.vz_in[w] = self.inputs[2 * w + 1];
        }
        self.road.feed(self.time_s(), &self.z_in, &self.vz_in);
        for _ in 0..n {
            // As `simulate::step_loop` steps: the controllers on the signals before the step,
            // the step from k·dt to (k + 1)·dt, then its guards.
            for (a, (c, idx)) in self.ctrls.iter_mut().enumerate() {
                let ctrl = match idx {
                    Some(i) => c.update(self.plant.signal(*i), dt),
                    None => 0.0,
                };
                self.u[a] = ctrl + self.inputs[2 * nw + a];
            }
            let t = self.k as f64 * dt;
            let t1 = (self.k + 1) as f64 * dt;
            self.plant.step(t, t1 - t, &self.road, &self.u);
            self.k += 1;
            if let Some(what) = self.plant.close_step(dt) {
                return Err(self.fail(what));
            }
        }
        // Where the road has got to under each wheel (the rates land in `vz_in`, unchanged).
        let t = self.time_s();
        self.road
            .sample(t, true, &mut self.road_now, &mut self.vz_in);
        // The outputs are computed when first read.
        self.fresh = false;
        Ok(())
    }

    /// Stop the run: the message says when and the likely cause.
    fn fail(&mut self, what: String) -> String {
        let cause = if what.contains("likely cause") {
            what
        } else {
            format!(
                "{what} (likely cause: actuator forces that grow with the state they act on, a \
                 road input beyond what the tyre and the travel take, or a gain too high)"
            )
        };
        let msg = format!("diverged at t = {} s: {cause}", self.time_s());
        self.failed = Some(msg.clone());
        msg
    }

    /// A copy of the whole state (plant, controllers, inputs, parameters, history): setting it
    /// back and stepping repeats the steps taken from here bit for bit.
    pub fn save(&self) -> std::result::Result<CoSim, String> {
        let plant = self
            .plant
            .duplicate()
            .ok_or_else(|| format!("the {} plant cannot copy its state", self.plant.kind()))?;
        Ok(CoSim {
            iface: self.iface.clone(),
            plant,
            road: self.road.clone(),
            ctrls: self.ctrls.clone(),
            k: self.k,
            inputs: self.inputs.clone(),
            params: self.params.clone(),
            road_now: self.road_now.clone(),
            z_in: self.z_in.clone(),
            vz_in: self.vz_in.clone(),
            u: self.u.clone(),
            out: self.out.clone(),
            fresh: self.fresh,
            start: self.start.clone(),
            history: self.history.clone(),
            failed: self.failed.clone(),
        })
    }

    /// The state as bytes: the interface's token, the parameters and inputs at the start and
    /// the history since (see the module's documentation).
    pub fn serialize(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        let token = self.iface.token.as_bytes();
        b.extend_from_slice(&(token.len() as u64).to_le_bytes());
        b.extend_from_slice(token);
        for list in [&self.start.0, &self.start.1] {
            b.extend_from_slice(&(list.len() as u64).to_le_bytes());
            for x in list.iter() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        let entries = self.history.entries();
        b.extend_from_slice(&(entries.len() as u64).to_le_bytes());
        for e in entries {
            match e {
                Entry::Set(vr, v) => {
                    b.push(0);
                    b.extend_from_slice(&(vr as u64).to_le_bytes());
                    b.extend_from_slice(&v.to_le_bytes());
                }
                Entry::Step { n, repeat } => {
                    b.push(1);
                    b.extend_from_slice(&n.to_le_bytes());
                    b.extend_from_slice(&repeat.to_le_bytes());
                }
            }
        }
        b
    }

    /// The state that [`CoSim::serialize`] wrote, rebuilt by replaying its history from the
    /// start on `iface` (which must be the one it was written with).
    pub fn deserialize(iface: Arc<Interface>, bytes: &[u8]) -> std::result::Result<CoSim, String> {
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(8)? != MAGIC {
            return Err("not a serialised Wishbone FMU state".into());
        }
        let n = r.u64()? as usize;
        let token = r.take(n)?;
        if token != iface.token.as_bytes() {
            return Err(format!(
                "the state was serialised by another FMU (token {}; this one is {})",
                String::from_utf8_lossy(token),
                iface.token
            ));
        }
        let mut lists = [Vec::new(), Vec::new()];
        for l in &mut lists {
            let n = r.u64()? as usize;
            for _ in 0..n {
                l.push(r.f64()?);
            }
        }
        let [params, inputs] = lists;
        let mut sim = CoSim::start(iface, &params, &inputs)?;
        let n = r.u64()?;
        for _ in 0..n {
            match r.take(1)?[0] {
                0 => {
                    let vr = r.u64()? as u32;
                    let v = r.f64()?;
                    sim.set(vr, v)?;
                }
                1 => {
                    let (steps, repeat) = (r.u64()?, r.u64()?);
                    for _ in 0..repeat {
                        sim.step_n(steps)?;
                        sim.history.push(Entry::Step {
                            n: steps,
                            repeat: 1,
                        });
                    }
                }
                t => return Err(format!("a serialised state with an unknown entry {t}")),
            }
        }
        if r.at != bytes.len() {
            return Err("a serialised state with bytes after its end".into());
        }
        Ok(sim)
    }
}

/// Reads a serialised state.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("a serialised state cut short")?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> std::result::Result<u64, String> {
        let s = self.take(8)?;
        Ok(u64::from_le_bytes(s.try_into().expect("eight bytes")))
    }
    fn f64(&mut self) -> std::result::Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_suffixes() {
        assert_eq!(unit_of("body_vz_mps").map(|u| u.name), Some("m/s"));
        assert_eq!(unit_of("body_az_mps2").map(|u| u.name), Some("m/s2"));
        assert_eq!(unit_of("in.fl_road_z_m").map(|u| u.name), Some("m"));
        assert_eq!(
            unit_of("model.wheel_damping_ns_per_m").map(|u| u.name),
            Some("N.s/m")
        );
        assert_eq!(unit_of("controller.kp"), None);
        assert_eq!(unit_of("camber_deg").map(|u| u.rad), Some(1));
    }

    #[test]
    fn history_is_shared_then_forks() {
        let mut h = History::default();
        h.push(Entry::Set(3, 1.0));
        h.push(Entry::Step { n: 2, repeat: 1 });
        h.push(Entry::Step { n: 2, repeat: 1 });
        let saved = h.clone();
        h.push(Entry::Step { n: 2, repeat: 1 });
        assert_eq!(
            saved.entries(),
            vec![Entry::Set(3, 1.0), Entry::Step { n: 2, repeat: 2 }]
        );
        assert_eq!(
            h.entries(),
            vec![
                Entry::Set(3, 1.0),
                Entry::Step { n: 2, repeat: 2 },
                Entry::Step { n: 2, repeat: 1 }
            ]
        );
    }
}
