//! Scenes: TOML files naming a model and its parameters, a road, the cases to run, the time
//! step and optional expectations. Every error names the file, line and key.
//!
//! Cases may change any key of the scene with a `set` table (`"model.body_mass_kg" = 1000`);
//! `--set KEY=VALUE` on the command line does the same for every case.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Deserialize;

use crate::control::ControllerSpec;
use crate::error::{Error, Result};
use crate::model::params::{FullCar, HalfCar, QuarterCar};
use crate::model::source::{parse_path, render, Seg, Source};
use crate::plant::Integrator;
use crate::road::{self, Mode, Road, Shape, Track};

mod driver_spec;
mod model;
mod road_spec;
mod study;

use model::resolve_model;
pub use model::{
    CarModel, LinearisedSpec, ModelSpec, MultibodySpec, Preset, CAR_KEYS, DEFAULT_PATCH_STIFFNESS,
    EFFECT_KEYS, MODEL_TYPES, PRESETS,
};
use road_spec::{resolve_road, shape, RoadSpec};
use study::{parse_optimize, parse_sweep};
pub use study::{OptimizeSpec, SweepAxis, SweepSpec, OPTIMIZE_KEYS, SEED_KEY, SWEEP_KEYS};

fn rk4() -> Integrator {
    Integrator::Rk4
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Simulated time, s.
    pub duration_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// Output sample interval, s (a whole multiple of dt; default dt).
    #[serde(default)]
    pub output_dt_s: Option<f64>,
    #[serde(default = "rk4")]
    pub integrator: Integrator,
}

impl SimSpec {
    /// Integration steps per output sample.
    pub fn decimation(&self) -> usize {
        self.output_dt_s
            .map_or(1, |o| (o / self.dt_s).round() as usize)
            .max(1)
    }
    pub fn steps(&self) -> usize {
        (self.duration_s / self.dt_s).round() as usize
    }
}

/// An expectation of a scripted test: a metric of a case within bounds.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// Case name; absent: every case.
    #[serde(default)]
    pub case: Option<String>,
    pub metric: String,
    #[serde(default)]
    pub min: Option<f64>,
    #[serde(default)]
    pub max: Option<f64>,
}

/// Output files a scene asks for (relative to the current directory).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    pub csv: Option<PathBuf>,
    pub plot: Option<PathBuf>,
    pub json: Option<PathBuf>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseHead {
    name: String,
    #[serde(default)]
    controller: Option<toml::Value>,
    #[serde(default)]
    set: Option<toml::Table>,
    /// Free text for the reader of the scene.
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<String>,
}

/// One fully resolved case.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub model: ModelSpec,
    pub sim: SimSpec,
    pub road: Road,
    /// Road step (t0 s, height m) for step-response metrics, when the road is a step.
    pub step: Option<(f64, f64)>,
    /// Longitudinal and lateral acceleration profiles (m/s², in time; ISO 8855: forward,
    /// left) of the car: d'Alembert loads on the body.
    pub accel_x: Shape,
    pub accel_y: Shape,
    /// Steering-rack travel against time (m from design along the rack's axis), for a
    /// multibody corner with a rack.
    pub steer: Shape,
    /// A car's steering: the steering-wheel angle against time (rad, left positive) or a
    /// path driver, when it steers.
    pub steer_wheel: Option<crate::plant::car::Steering>,
    /// The speed a car's driver holds against time (m/s), and whether it coasts from its
    /// start instead, when its tyres grip in the road's plane.
    pub speed: Option<(Shape, bool)>,
    pub controller: ControllerSpec,
}

/// A loaded, validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    pub cases: Vec<Case>,
    pub expects: Vec<(usize, Expect)>,
    pub output: OutputSpec,
    pub sweep: Option<SweepSpec>,
    pub optimize: Option<OptimizeSpec>,
}

/// The keys of a scene's top level.
pub const TOP_KEYS: [&str; 14] = [
    "speed",
    "optimize",
    "lateral",
    "steering",
    "sweep",
    "name",
    "description",
    "model",
    "sim",
    "road",
    "longitudinal",
    "case",
    "output",
    "expect",
];

/// Parse a `--set` value: TOML if it parses as a value, else a string.
pub fn parse_value(s: &str) -> toml::Value {
    let doc = format!("v = {s}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(s.into())),
        Err(_) => toml::Value::String(s.into()),
    }
}

/// Set `path` (dotted) in `root` to `value`, creating tables as needed.
pub fn set_path(
    root: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> std::result::Result<(), String> {
    let segs: Vec<&str> = path.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("'{path}' is not a key path"));
    }
    let mut t = root;
    for (i, s) in segs.iter().enumerate() {
        if i + 1 == segs.len() {
            t.insert(s.to_string(), value);
            return Ok(());
        }
        let entry = t
            .entry(s.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match entry {
            toml::Value::Table(tt) => tt,
            _ => return Err(format!("'{}' is not a table", segs[..=i].join("."))),
        };
    }
    Ok(())
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner)
                if !matches!(key.as_str(), "road" | "sim") && key.split('.').count() < 2 =>
            {
                flatten(&key, inner, out)
            }
            _ => out.push((key, v.clone())),
        }
    }
}

fn key(s: &str) -> Seg {
    Seg::Key(s.into())
}

/// Extract the first `name` in backticks from a serde message.
fn backticked(msg: &str) -> Option<&str> {
    let a = msg.find('`')?;
    let b = msg[a + 1..].find('`')?;
    Some(&msg[a + 1..a + 1 + b])
}

/// Deserialize a table at `at`, with errors located at the offending key.
fn typed<T: DeserializeOwned>(src: &Source, at: &[Seg], v: toml::Value) -> Result<T> {
    let table = v.as_table().cloned();
    v.try_into::<T>().map_err(|e| {
        let msg = e.message().to_string();
        let mut p = at.to_vec();
        if let Some(k) = backticked(&msg) {
            if msg.starts_with("unknown variant") {
                // The backticked word is the value: name the key that holds it.
                let holder = table.iter().flatten().find(|(_, x)| x.as_str() == Some(k));
                if let Some((name, _)) = holder {
                    p.push(key(name));
                }
            } else if msg.starts_with("invalid") {
                // "invalid value: integer `-1`, expected u64": a value again, not a key (the
                // error read `road.-1`); name the key that holds it, if one does.
                let holder = table.iter().flatten().find(|(_, x)| x.to_string() == k);
                if let Some((name, _)) = holder {
                    p.push(key(name));
                }
            } else if !msg.starts_with("missing") && !k.contains(' ') {
                // A key of a nested table (a stop's) is named with the table that holds it.
                let nested = table.iter().flatten().find(|(name, x)| {
                    !table.as_ref().is_some_and(|t| t.contains_key(k))
                        && x.as_table().is_some_and(|t| t.contains_key(k))
                        && name.as_str() != k
                });
                if let Some((name, _)) = nested {
                    p.push(key(name));
                }
                p.push(key(k));
            }
        }
        src.error(&p, msg)
    })
}

impl Scene {
    /// The index of the case named `name` (from `--case`), or an error naming the scene's cases.
    pub fn case_index(&self, name: &str) -> Result<usize> {
        self.cases
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.cases.iter().map(|c| c.name.as_str()).collect();
                Error::usage(format!(
                    "{}: --case {name}: no such case; the scene has {}",
                    self.path.display(),
                    names.join(", ")
                ))
            })
    }

    /// Load and validate a scene; `sets` are `KEY=VALUE` overrides for every case.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scene> {
        let (src, mut root) = Source::read(path)?;
        for s in sets {
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| Error::usage(format!("--set {s}: expected KEY=VALUE")))?;
            set_path(&mut root, k.trim(), parse_value(v.trim()))
                .map_err(|m| Error::usage(format!("--set {s}: {m}")))?;
        }
        for k in root.keys() {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(src.error(
                    &[key(k)],
                    format!("unknown key; expected one of {}", TOP_KEYS.join(", ")),
                ));
            }
        }
        let name = match root.get("name") {
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => return Err(src.error(&[key("name")], "must be a string")),
        };
        let description = match root.get("description") {
            Some(toml::Value::String(s)) => s.clone(),
            None => String::new(),
            Some(_) => return Err(src.error(&[key("description")], "must be a string")),
        };
        let output: OutputSpec = match root.get("output") {
            Some(v) => typed(&src, &[key("output")], v.clone())?,
            None => OutputSpec::default(),
        };

        // Cases: heads first, then each resolved against the scene with its `set` applied.
        let heads: Vec<CaseHead> = match root.get("case") {
            None => vec![CaseHead {
                name: "passive".into(),
                controller: None,
                set: None,
                description: None,
            }],
            Some(toml::Value::Array(a)) => a
                .iter()
                .enumerate()
                .map(|(i, v)| typed(&src, &[key("case"), Seg::Index(i)], v.clone()))
                .collect::<Result<_>>()?,
            Some(_) => {
                return Err(src.error(&[key("case")], "must be an array of tables ([[case]])"))
            }
        };
        let mut seen = BTreeSet::new();
        let mut cases = Vec::new();
        for (i, h) in heads.iter().enumerate() {
            let at = vec![key("case"), Seg::Index(i)];
            let valid = !h.name.is_empty()
                && h.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.+".contains(c));
            if !valid {
                return Err(src.error(
                    &[at.clone(), vec![key("name")]].concat(),
                    format!(
                        "'{}' is not a case name: use letters, digits and _ - . +",
                        h.name
                    ),
                ));
            }
            if !seen.insert(h.name.clone()) {
                return Err(src.error(
                    &[at.clone(), vec![key("name")]].concat(),
                    format!("case '{}' is defined twice", h.name),
                ));
            }
            let mut scene = root.clone();
            if let Some(set) = &h.set {
                let mut flat = Vec::new();
                flatten("", set, &mut flat);
                for (k, v) in flat {
                    let top = k.split('.').next().unwrap_or_default();
                    if !["model", "sim", "road", "longitudinal", "steering", "speed"].contains(&top)
                    {
                        return Err(src.error(
                            &[at.clone(), vec![key("set")]].concat(),
                            format!("'{k}': a case may set model, sim, road, longitudinal, steering or speed keys"),
                        ));
                    }
                    set_path(&mut scene, &k, v)
                        .map_err(|m| src.error(&[at.clone(), vec![key("set")]].concat(), m))?;
                }
            }
            let set_keys: Vec<String> = h
                .set
                .as_ref()
                .map(|s| {
                    let mut f = Vec::new();
                    flatten("", s, &mut f);
                    f.into_iter().map(|x| x.0).collect()
                })
                .unwrap_or_default();
            // Errors in keys a case changed point at the case's `set` table.
            let locate = |p: Vec<Seg>| -> Vec<Seg> {
                let r = render(&p);
                if set_keys.contains(&r) {
                    [at.clone(), vec![key("set")]].concat()
                } else {
                    p
                }
            };
            let model = resolve_model(&src, &scene, &locate)?;
            let sim = resolve_sim(&src, &scene)?;
            let (road, step) = resolve_road(&src, &scene, &sim, &model, "road")?;
            let surface = match &model {
                ModelSpec::Multibody(m) => {
                    m.params.road_contact == crate::model::params::RoadContact::Surface
                }
                ModelSpec::Car(c) => c.surface,
                _ => false,
            };
            {
                if surface && road.mode == Mode::Time {
                    return Err(src.error(
                        &locate(vec![key("model"), key("road_contact")]),
                        "surface contact drives over the road: the road needs speed_kmh",
                    ));
                }
            }
            // Inertial inputs: profiles in time, m/s², for the models that take them.
            let inertial = |name: &str| -> Result<Shape> {
                let Some(v) = scene.get(name) else {
                    return Ok(Shape::Flat);
                };
                let why = match &model {
                    ModelSpec::HalfCar(_) | ModelSpec::HalfCar4(_) if name == "longitudinal" => {
                        None
                    }
                    ModelSpec::HalfCar(_) | ModelSpec::HalfCar4(_) => {
                        Some("the half car takes only a longitudinal acceleration".to_string())
                    }
                    ModelSpec::FullCar(p) if p.cg_height_m <= 0.0 => Some(
                        "the full car needs cg_height_m in [model] for an inertial load".into(),
                    ),
                    ModelSpec::FullCar(_) => None,
                    ModelSpec::Car(c) if c.patch.is_none() => Some(
                        "a car under an inertial load needs its contact patches held: contact_patch = \"held\" in [model]".into(),
                    ),
                    ModelSpec::Car(_) => None,
                    _ => Some(format!(
                        "only the half car, the full car and the car take a {name} acceleration"
                    )),
                };
                if let Some(why) = why {
                    return Err(src.error(&[key(name)], why));
                }
                let spec: RoadSpec = typed(&src, &[key(name)], v.clone())?;
                if spec.speed_kmh.is_some() {
                    return Err(src.error(
                        &[key(name), key("speed_kmh")],
                        format!("the {name} acceleration is a profile in time"),
                    ));
                }
                Ok(shape(&src, &spec, &sim, name)?.0)
            };
            let accel_x = inertial("longitudinal")?;
            let accel_y = inertial("lateral")?;
            // A car that handles: its steering wheel and its speed.
            let handles = matches!(&model, ModelSpec::Car(c) if c.tire.is_some());
            let car = matches!(&model, ModelSpec::Car(_));
            // A car steers only with tyres that grip and a steering of its own.
            if let (Some(_), ModelSpec::Car(c)) = (scene.get("steering"), &model) {
                if !handles {
                    return Err(src.error(
                        &[key("steering")],
                        "the car steers only with tyres that grip in the road's plane: a [tire] in its car file or tire = \"….tir\" in [model]",
                    ));
                }
                if c.spec.steering.is_none() {
                    return Err(src.error(
                        &[key("steering")],
                        format!(
                            "the car has no steering: give {} a [steering] table (ratio)",
                            c.car_path.display()
                        ),
                    ));
                }
            }
            let speed = match scene.get("speed") {
                Some(v) if handles => Some(driver_spec::speed(&src, v)?),
                Some(_) => {
                    return Err(src.error(
                        &[key("speed")],
                        "a speed is held by a car whose tyres grip in the road's plane ([model] type = \"car\" with a tyre)",
                    ))
                }
                None if handles => Some((Shape::Flat, false)),
                None => None,
            };
            // A path driver's path reaches as far as the fastest speed takes the car.
            let steer_wheel = match scene.get("steering") {
                Some(v) if handles => {
                    let top = speed.as_ref().map_or(0.0, |(s, _)| {
                        (0..=100)
                            .map(|i| s.eval(sim.duration_s * i as f64 / 100.0, false).0)
                            .fold(0.0, f64::max)
                    });
                    Some(driver_spec::steering(
                        &src,
                        v,
                        top * sim.duration_s + 200.0,
                    )?)
                }
                _ => None,
            };
            let steer = match scene.get("steering") {
                None => Shape::Flat,
                Some(_) if car => Shape::Flat,
                Some(v) => {
                    let has_rack =
                        matches!(&model, ModelSpec::Multibody(m) if m.mechanism.rack.is_some());
                    if !has_rack {
                        return Err(src.error(
                            &[key("steering")],
                            "only a multibody corner with a steering rack (<wb:rack>) takes a steering input",
                        ));
                    }
                    let spec: RoadSpec = typed(&src, &[key("steering")], v.clone())?;
                    if spec.speed_kmh.is_some() {
                        return Err(src.error(
                            &[key("steering"), key("speed_kmh")],
                            "the rack travel is a profile in time",
                        ));
                    }
                    shape(&src, &spec, &sim, "steering")?.0
                }
            };
            let controller: ControllerSpec = match &h.controller {
                None => ControllerSpec::Passive,
                Some(v) => typed(
                    &src,
                    &[at.clone(), vec![key("controller")]].concat(),
                    v.clone(),
                )?,
            };
            controller.validate().map_err(|(k, m)| {
                src.error(&[at.clone(), vec![key("controller"), key(&k)]].concat(), m)
            })?;
            cases.push(Case {
                name: h.name.clone(),
                model,
                sim,
                road,
                step,
                accel_x,
                accel_y,
                steer,
                steer_wheel,
                speed,
                controller,
            });
        }

        let mut expects = Vec::new();
        if let Some(v) = root.get("expect") {
            let arr = match v {
                toml::Value::Array(a) => a,
                _ => {
                    return Err(
                        src.error(&[key("expect")], "must be an array of tables ([[expect]])")
                    )
                }
            };
            for (i, v) in arr.iter().enumerate() {
                let at = vec![key("expect"), Seg::Index(i)];
                let e: Expect = typed(&src, &at, v.clone())?;
                if let Some(c) = &e.case {
                    if !cases.iter().any(|k| &k.name == c) {
                        let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
                        return Err(src.error(
                            &[at.clone(), vec![key("case")]].concat(),
                            format!("unknown case '{c}'; the scene has {}", names.join(", ")),
                        ));
                    }
                }
                if e.min.is_none() && e.max.is_none() {
                    return Err(src.error(&at, "an expectation needs min, max or both"));
                }
                for (k, b) in [("min", e.min), ("max", e.max)] {
                    if b.is_some_and(|b| !b.is_finite()) {
                        return Err(src.error(
                            &[at.clone(), vec![key(k)]].concat(),
                            "must be a finite number",
                        ));
                    }
                }
                if let (Some(lo), Some(hi)) = (e.min, e.max) {
                    if lo > hi {
                        return Err(src.error(&at, format!("min {lo} is above max {hi}")));
                    }
                }
                expects.push((i, e));
            }
        }
        let sweep = match root.get("sweep") {
            None => None,
            Some(toml::Value::Table(t)) => {
                // Whether any case drives a random road (what a road.seed axis varies).
                let road_type = |tab: &toml::Table| {
                    tab.get("road")
                        .and_then(|r| r.get("type"))
                        .and_then(|v| v.as_str())
                        .map(str::to_string)
                };
                let mut types: Vec<String> = road_type(&root).into_iter().collect();
                if let Some(toml::Value::Array(cs)) = root.get("case") {
                    for c in cs.iter().filter_map(|c| c.as_table()) {
                        types.extend(road_type(c));
                        if let Some(v) = c
                            .get("set")
                            .and_then(|s| s.get("road.type"))
                            .and_then(|v| v.as_str())
                        {
                            types.push(v.to_string());
                        }
                    }
                }
                let random = types.iter().any(|t| t == "iso8608") || t.get("road.type").is_some();
                Some(parse_sweep(&src, t, &cases, random)?)
            }
            Some(_) => return Err(src.error(&[key("sweep")], "must be a table ([sweep])")),
        };
        let optimize = match root.get("optimize") {
            None => None,
            Some(toml::Value::Table(t)) => Some(parse_optimize(&src, t)?),
            Some(_) => return Err(src.error(&[key("optimize")], "must be a table ([optimize])")),
        };
        Ok(Scene {
            path: path.to_path_buf(),
            name,
            description,
            cases,
            expects,
            output,
            sweep,
            optimize,
        })
    }

    /// Where an expectation is written, for messages.
    pub fn expect_location(&self, i: usize) -> String {
        let line = Source::read(&self.path)
            .ok()
            .and_then(|(s, _)| s.line(&[key("expect"), Seg::Index(i)]));
        match line {
            Some(l) => format!("{}:{l}", self.path.display()),
            None => self.path.display().to_string(),
        }
    }
}

fn resolve_sim(src: &Source, scene: &toml::Table) -> Result<SimSpec> {
    let at = |k: &str| vec![key("sim"), key(k)];
    let v = scene
        .get("sim")
        .cloned()
        .ok_or_else(|| src.error(&[], "the scene has no [sim] table"))?;
    let s: SimSpec = typed(src, &[key("sim")], v)?;
    for (k, val) in [("duration_s", s.duration_s), ("dt_s", s.dt_s)] {
        if !(val.is_finite() && val > 0.0) {
            return Err(src.error(&at(k), format!("{val} must be a finite number above zero")));
        }
    }
    if s.dt_s > s.duration_s {
        return Err(src.error(
            &at("dt_s"),
            format!("{} s is longer than the run ({} s)", s.dt_s, s.duration_s),
        ));
    }
    if s.duration_s / s.dt_s > 2e8 {
        return Err(src.error(
            &at("dt_s"),
            "more than 2e8 steps: choose a larger step or a shorter run",
        ));
    }
    if let Some(o) = s.output_dt_s {
        let r = o / s.dt_s;
        if !(o.is_finite() && o > 0.0)
            || (r - r.round()).abs() > 1e-6 * r.max(1.0)
            || r.round() < 1.0
        {
            return Err(src.error(
                &at("output_dt_s"),
                format!("{o} s must be a whole multiple of dt_s ({} s)", s.dt_s),
            ));
        }
    }
    Ok(s)
}

/// Parse a `--set`-style key for messages.
pub fn describe_key(k: &str) -> String {
    render(&parse_path(k))
}
