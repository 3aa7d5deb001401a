//! A design study file: the corner, which hardpoint coordinates may move and how far, the
//! curves wanted over a travel range, and the limits the linkage must keep.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::kinematics::curves::CurveId;
use crate::kinematics::sensitivity::{Coord, LINKAGE_POINTS};
use crate::model::bushing::Direction;
use crate::model::mechanism::{HardpointId, Mechanism};
use crate::model::source::{parse_path, Source};

/// A group of coordinates moved together by one amount (times each one's scale), mm.
#[derive(Debug, Clone, PartialEq)]
pub struct Free {
    pub coords: Vec<Coord>,
    /// Per coordinate: +1 moves it with the group, −1 against it (a mirror).
    pub scale: Vec<f64>,
    /// The group's travel from design, mm.
    pub lo_mm: f64,
    pub hi_mm: f64,
}

impl Free {
    /// `UCA_F.z+UCA_B.z`, with a `-` before a mirrored one.
    pub fn name(&self) -> String {
        self.coords
            .iter()
            .zip(&self.scale)
            .enumerate()
            .map(|(i, (c, s))| {
                let sign = match (i, *s < 0.0) {
                    (_, true) => "-",
                    (0, false) => "",
                    _ => "+",
                };
                format!("{sign}{}", c.name())
            })
            .collect()
    }
}

/// Bushing rates scaled together by one factor: one direction (its rate or table, and its
/// damping) or every direction of each bushing named.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeRate {
    /// The bushings, by their names in the URDF.
    pub bushings: Vec<String>,
    /// One direction, or every direction the bushing has a rate in (`None`, `rate = "all"`).
    pub direction: Option<Direction>,
    /// The factor's range on the design rates (`lo ≤ 1 ≤ hi`).
    pub lo: f64,
    pub hi: f64,
    /// The first bushing's small-deflection design rate in its direction (N/m or N·m/rad),
    /// for reports; `None` for every direction.
    pub design_rate: Option<f64>,
}

impl FreeRate {
    /// `lca_front.radial`, `lca_front+lca_rear.all`.
    pub fn name(&self) -> String {
        format!(
            "{}.{}",
            self.bushings.join("+"),
            self.direction.map_or("all", |d| d.name())
        )
    }

    /// The unit of the rate it reports (none for every direction).
    pub fn unit(&self) -> &'static str {
        self.direction.map_or("", |d| d.unit())
    }
}

/// The K&C gradients a compliance target may set ([`crate::experiment::kc::Gradients`]'s
/// names): per kN of lateral, braking or traction force, per kN·m of aligning moment, and the
/// lateral stiffness at the contact patch (N/mm).
pub fn compliance_quantities() -> [&'static str; 14] {
    crate::experiment::kc::Gradients::names()
}

/// The default tolerance of a compliance target: 0.001 in deg per kN (kN·m), 0.01 mm/kN,
/// 1 N/mm.
pub fn default_compliance_tolerance(quantity: &str) -> f64 {
    if quantity.ends_with("_n_per_mm") {
        1.0
    } else if quantity.ends_with("_mm_per_kn") {
        0.01
    } else {
        0.001
    }
}

/// How many travels a compliance target over a travel range is taken at (ends included).
pub const COMPLIANCE_TRAVELS: usize = 5;

/// A target on a compliance gradient of the K&C rig ([`crate::experiment::kc`]), at the
/// static position or at wheel travels from it.
#[derive(Debug, Clone, PartialEq)]
pub struct ComplianceTarget {
    /// A name of [`compliance_quantities`].
    pub quantity: &'static str,
    /// Between these two values (equal for a value), the quantity's unit.
    pub goal: (f64, f64),
    /// Wheel travels from the static position on the rig, m (bump +): `[0]` by default.
    pub travels_m: Vec<f64>,
    pub weight: f64,
    /// What counts as met, the quantity's unit.
    pub tolerance: f64,
    /// `target[1] (lateral_steer_deg_per_kn value)`.
    pub label: String,
}

/// What a target asks of its curve.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    /// The value at every point (curve units).
    Value(f64),
    /// The slope: least squares over the target's points, or the local slope at `at_mm`
    /// (curve units per mm of travel).
    Slope(f64),
    /// Between two values at every point.
    Band(f64, f64),
    /// A table of (travel mm, value), joined by straight lines (a reference corner's curve
    /// is read into one).
    Table(Vec<(f64, f64)>),
}

/// One target on one curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub curve: CurveId,
    pub goal: Goal,
    /// Where: a travel range (mm), or one travel (`at_mm`).
    pub range_mm: (f64, f64),
    pub at_mm: Option<f64>,
    /// A rack-travel range instead (mm along the rack's axis), the wheel held at `at_mm`
    /// (default the design): the target's curve against rack travel, its slope per mm of
    /// rack, its table over rack mm.
    pub rack_mm: Option<(f64, f64)>,
    pub weight: f64,
    /// What counts as met, curve units (per mm for a slope).
    pub tolerance: f64,
    /// How the file writes it, for reports: `target[2] (toe_deg slope)`.
    pub label: String,
}

/// A packaging box a hardpoint must stay inside at design, m (world).
#[derive(Debug, Clone, PartialEq)]
pub struct PointBox {
    pub point: HardpointId,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// Hard limits on the moved linkage.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// The linkage must close this far beyond the travel range, m.
    pub travel_margin_m: f64,
    /// Largest swing of any ball joint from design over the range and margin, deg.
    pub ball_cone_deg: Option<f64>,
    /// Lower arm, upper arm and tie-rod lengths allowed, m.
    pub lengths: [Option<(f64, f64)>; 3],
    pub boxes: Vec<PointBox>,
}

/// A whole study.
#[derive(Debug, Clone)]
pub struct Study {
    pub path: PathBuf,
    pub urdf: PathBuf,
    /// The grid of wheel travels, m.
    pub travel_m: (f64, f64),
    pub points: usize,
    /// Rack travel held, m.
    pub rack_m: f64,
    pub free: Vec<Free>,
    /// Free bushing rates, after the hardpoint groups in the search's variables.
    pub rates: Vec<FreeRate>,
    pub targets: Vec<Target>,
    /// Compliance targets, after the curve targets in the outcome.
    pub compliance: Vec<ComplianceTarget>,
    pub limits: Limits,
    /// Starts besides the design for the least-squares search.
    pub starts: usize,
    pub seed: u64,
    /// The genetic algorithm's population and generations, when the study asks for it as a
    /// fallback: it runs when the least-squares starts leave a target missed, and its best
    /// is polished by least squares.
    pub ga: Option<(usize, usize)>,
}

pub const LENGTH_KEYS: [&str; 3] = ["lower_arm_mm", "upper_arm_mm", "tie_rod_mm"];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    urdf: String,
    travel_mm: [f64; 2],
    #[serde(default = "default_points")]
    points: usize,
    #[serde(default)]
    rack_mm: f64,
    #[serde(default = "default_starts")]
    starts: usize,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    free: Vec<RawFree>,
    #[serde(default)]
    target: Vec<RawTarget>,
    #[serde(default)]
    limits: Option<RawLimits>,
    ga: Option<RawGa>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGa {
    #[serde(default = "default_population")]
    population: usize,
    #[serde(default = "default_generations")]
    generations: usize,
}

fn default_population() -> usize {
    40
}
fn default_generations() -> usize {
    40
}

fn default_points() -> usize {
    41
}
fn default_starts() -> usize {
    8
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFree {
    coords: Option<Vec<String>>,
    #[serde(default)]
    scale: Option<Vec<f64>>,
    bounds_mm: Option<[f64; 2]>,
    bushing: Option<OneOrMany>,
    rate: Option<String>,
    bounds: Option<[f64; 2]>,
    factor: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    curve: Option<String>,
    compliance: Option<String>,
    value: Option<f64>,
    slope: Option<f64>,
    band: Option<[f64; 2]>,
    table: Option<Vec<[f64; 2]>>,
    /// Another corner's URDF whose curve is the target.
    #[serde(rename = "match")]
    match_urdf: Option<String>,
    travel_mm: Option<[f64; 2]>,
    at_mm: Option<f64>,
    rack_mm: Option<[f64; 2]>,
    #[serde(default = "one")]
    weight: f64,
    tolerance: Option<f64>,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    #[serde(default = "default_margin")]
    travel_margin_mm: f64,
    ball_cone_deg: Option<f64>,
    lower_arm_mm: Option<[f64; 2]>,
    upper_arm_mm: Option<[f64; 2]>,
    tie_rod_mm: Option<[f64; 2]>,
    #[serde(default, rename = "box")]
    boxes: Vec<RawBox>,
}

fn default_margin() -> f64 {
    10.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBox {
    point: String,
    min_mm: [f64; 3],
    max_mm: [f64; 3],
}

/// The default tolerance of a target on `curve`: 0.01° (1e-4°/mm for a slope) for angles,
/// 0.5 mm (0.01 mm/mm) for lengths.
pub fn default_tolerance(curve: CurveId, slope: bool) -> f64 {
    match (curve.is_angle(), slope) {
        (true, false) => 0.01,
        (true, true) => 1e-4,
        (false, false) => 5e-4,
        (false, true) => 1e-5,
    }
}

impl Study {
    /// Read a study file; relative paths in it are taken from the file's folder. A
    /// `match = "corner.urdf"` target becomes a table: that corner's curve on the study's grid.
    pub fn load(path: &Path) -> Result<Study> {
        let (src, _) = Source::read(path)?;
        let raw: Raw = toml::from_str(&src.text).map_err(|e| {
            let line = e
                .span()
                .map(|s| crate::model::source::line_of_offset(&src.text, s.start));
            Error::input(
                crate::error::Location::file(path).with_line(line),
                e.message().to_string(),
            )
        })?;
        let at = |k: &str, msg: String| src.error(&parse_path(k), msg);
        let dir = path.parent().unwrap_or(Path::new("."));
        let urdf = dir.join(&raw.urdf);
        let (lo, hi) = (raw.travel_mm[0], raw.travel_mm[1]);
        if !(lo.is_finite() && hi.is_finite() && lo < hi && hi - lo <= 400.0) {
            return Err(at(
                "travel_mm",
                "expected [MIN, MAX] mm with MIN < MAX, at most 400 mm apart".into(),
            ));
        }
        if !(2..=401).contains(&raw.points) {
            return Err(at("points", "between 2 and 401".into()));
        }
        if !raw.rack_mm.is_finite() || raw.rack_mm.abs() > 200.0 {
            return Err(at("rack_mm", "a rack travel within ±200 mm".into()));
        }
        if raw.starts > 64 {
            return Err(at("starts", "at most 64".into()));
        }
        if raw.free.is_empty() {
            return Err(at("free", "no [[free]] group: nothing may move".into()));
        }
        let mut free = Vec::new();
        let mut rates = Vec::new();
        let mut seen = Vec::new();
        // The corner, read when a bushing rate is free or a compliance target asks for it.
        let mut corner: Option<Mechanism> = None;
        let mut seen_rates: Vec<(String, Option<Direction>)> = Vec::new();
        for (i, f) in raw.free.iter().enumerate() {
            let key = |k: &str| format!("free[{i}].{k}");
            if let Some(b) = &f.bushing {
                if f.coords.is_some() || f.scale.is_some() || f.bounds_mm.is_some() {
                    return Err(at(
                        &key("bushing"),
                        "a bushing's free rate takes bushing, rate and bounds (or factor): drop coords, scale and bounds_mm".into(),
                    ));
                }
                let m = loaded(&mut corner, &urdf)?;
                rates.push(free_rate(m, &urdf, b, f, &mut seen_rates, &|k, msg| {
                    at(&key(k), msg)
                })?);
                continue;
            }
            if f.rate.is_some() || f.bounds.is_some() || f.factor.is_some() {
                return Err(at(
                    &key("rate"),
                    "rate, bounds and factor go with bushing = \"NAME\"".into(),
                ));
            }
            let (Some(f_coords), Some(bounds_mm)) = (&f.coords, f.bounds_mm) else {
                return Err(at(
                    &key(if f.coords.is_none() { "coords" } else { "bounds_mm" }),
                    "a free group needs coords and bounds_mm (hardpoint coordinates), or bushing, rate and bounds (a bushing's rate)".into(),
                ));
            };
            if f_coords.is_empty() {
                return Err(at(&key("coords"), "no coordinates".into()));
            }
            let coords = f_coords
                .iter()
                .map(|c| {
                    let c2 = Coord::from_name(c);
                    if let Some(c2) = c2 {
                        if seen.contains(&c2) {
                            return Err(at(
                                &key("coords"),
                                format!("{c} is in two [[free]] groups"),
                            ));
                        }
                        seen.push(c2);
                    }
                    c2.ok_or_else(|| {
                        at(
                            &key("coords"),
                            format!(
                                "'{c}': expected POINT.x, .y or .z with POINT one of {}",
                                LINKAGE_POINTS.map(|h| h.name()).join(", ")
                            ),
                        )
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let scale = f.scale.clone().unwrap_or_else(|| vec![1.0; coords.len()]);
            if scale.len() != coords.len()
                || scale
                    .iter()
                    .any(|s| !(s.is_finite() && s.abs() > 0.0 && s.abs() <= 10.0))
            {
                return Err(at(
                    &key("scale"),
                    "one non-zero factor (within ±10) per coordinate".into(),
                ));
            }
            let [b0, b1] = bounds_mm;
            if !(b0.is_finite()
                && b1.is_finite()
                && b0 <= 0.0
                && 0.0 <= b1
                && b0 < b1
                && b1 - b0 <= 200.0)
            {
                return Err(at(&key("bounds_mm"), "expected [LOW, HIGH] mm around the design (LOW ≤ 0 ≤ HIGH, at most 200 mm apart)".into()));
            }
            free.push(Free {
                coords,
                scale,
                lo_mm: b0,
                hi_mm: b1,
            });
        }
        if raw.target.is_empty() {
            return Err(at("target", "no [[target]]: nothing to design for".into()));
        }
        let n = raw.points;
        let grid = crate::kinematics::grid(lo, hi, n);
        let mut targets = Vec::new();
        let mut compliance = Vec::new();
        for (i, t) in raw.target.iter().enumerate() {
            let key = |k: &str| format!("target[{i}].{k}");
            if let Some(q) = &t.compliance {
                if t.curve.is_some() {
                    return Err(at(
                        &key("compliance"),
                        "give curve (a kinematic curve) or compliance (a K&C gradient), not both"
                            .into(),
                    ));
                }
                let m = loaded(&mut corner, &urdf)?;
                compliance.push(compliance_target(
                    m,
                    &urdf,
                    i,
                    q,
                    t,
                    (lo, hi),
                    &|k, msg| at(&key(k), msg),
                )?);
                continue;
            }
            let Some(curve_name) = &t.curve else {
                return Err(at(
                    &key("curve"),
                    "a target needs curve = \"…\" (a kinematic curve) or compliance = \"…\" (a K&C gradient)".into(),
                ));
            };
            let curve = CurveId::from_name(curve_name).ok_or_else(|| {
                at(
                    &key("curve"),
                    format!(
                        "unknown curve '{}'; expected one of {}",
                        curve_name,
                        CurveId::ALL.map(|c| c.name()).join(", ")
                    ),
                )
            })?;
            let kinds = [
                t.value.is_some(),
                t.slope.is_some(),
                t.band.is_some(),
                t.table.is_some(),
                t.match_urdf.is_some(),
            ];
            if kinds.iter().filter(|k| **k).count() != 1 {
                return Err(at(
                    &key("curve"),
                    "give exactly one of value, slope, band, table, match".into(),
                ));
            }
            let range = t.travel_mm.unwrap_or([lo, hi]);
            if !(range[0] < range[1] && range[0] >= lo - 1e-9 && range[1] <= hi + 1e-9) {
                return Err(at(
                    &key("travel_mm"),
                    format!("a range inside the study's travel_mm [{lo}, {hi}]"),
                ));
            }
            if let Some(a) = t.at_mm {
                if !(a.is_finite() && a >= lo && a <= hi) {
                    return Err(at(
                        &key("at_mm"),
                        format!("a travel inside [{lo}, {hi}] mm"),
                    ));
                }
            }
            let rack = match t.rack_mm {
                None => None,
                Some([a, b]) => {
                    if !(a.is_finite() && b.is_finite() && a < b && a >= -200.0 && b <= 200.0) {
                        return Err(at(
                            &key("rack_mm"),
                            "expected [MIN, MAX] mm of rack travel, MIN < MAX, within ±200".into(),
                        ));
                    }
                    if t.travel_mm.is_some() {
                        return Err(at(
                            &key("rack_mm"),
                            "a rack target holds the wheel at at_mm: drop travel_mm".into(),
                        ));
                    }
                    Some((a, b))
                }
            };
            // A rack target's grid: `points` rack travels (mm), the wheel at at_mm.
            let rack_grid: Vec<f64> =
                rack.map_or_else(Vec::new, |(a, b)| crate::kinematics::grid(a, b, n));
            let finite = |x: f64, k: &str| {
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(at(&key(k), "not a finite number".into()))
                }
            };
            let (goal, what) = if let Some(v) = t.value {
                (Goal::Value(finite(v, "value")?), "value")
            } else if let Some(s) = t.slope {
                (Goal::Slope(finite(s, "slope")?), "slope")
            } else if let Some([a, b]) = t.band {
                if !(a.is_finite() && b.is_finite() && a < b) {
                    return Err(at(
                        &key("band"),
                        "expected [LOW, HIGH] with LOW < HIGH".into(),
                    ));
                }
                (Goal::Band(a, b), "band")
            } else if let Some(tab) = &t.table {
                let ok = tab.len() >= 2
                    && tab.iter().all(|p| p[0].is_finite() && p[1].is_finite())
                    && tab.windows(2).all(|w| w[0][0] < w[1][0]);
                if !ok {
                    return Err(at(
                        &key("table"),
                        "at least two [travel_mm, value] rows, travel increasing".into(),
                    ));
                }
                (
                    Goal::Table(tab.iter().map(|p| (p[0], p[1])).collect()),
                    "table",
                )
            } else {
                let other = dir.join(t.match_urdf.as_deref().unwrap_or_default());
                let points: Vec<(f64, f64)> = if rack.is_some() {
                    let wheel = t.at_mm.unwrap_or(0.0) * 1e-3;
                    rack_grid.iter().map(|r| (wheel, r * 1e-3)).collect()
                } else {
                    grid.iter()
                        .map(|x| (x * 1e-3, raw.rack_mm * 1e-3))
                        .collect()
                };
                let vals = reference(&other, curve, &points)
                    .map_err(|e| at(&key("match"), format!("{}: {e}", other.display())))?;
                let xs = if rack.is_some() { &rack_grid } else { &grid };
                (Goal::Table(xs.iter().copied().zip(vals).collect()), "match")
            };
            if rack.is_none()
                && t.at_mm.is_some()
                && matches!(goal, Goal::Band(..) | Goal::Table(_))
            {
                return Err(at(
                    &key("at_mm"),
                    "at_mm goes with a value or a slope".into(),
                ));
            }
            if !(t.weight.is_finite() && t.weight > 0.0) {
                return Err(at(&key("weight"), "a positive weight".into()));
            }
            let slope = matches!(goal, Goal::Slope(_));
            let tolerance = t
                .tolerance
                .unwrap_or_else(|| default_tolerance(curve, slope));
            if !(tolerance.is_finite() && tolerance > 0.0) {
                return Err(at(&key("tolerance"), "a positive tolerance".into()));
            }
            targets.push(Target {
                curve,
                goal,
                range_mm: (range[0], range[1]),
                at_mm: t.at_mm,
                rack_mm: rack,
                weight: t.weight,
                tolerance,
                label: format!(
                    "target[{i}] ({} {what}{})",
                    curve.name(),
                    if rack.is_some() { " over rack" } else { "" }
                ),
            });
        }
        let limits = match &raw.limits {
            None => Limits {
                travel_margin_m: default_margin() * 1e-3,
                ball_cone_deg: None,
                lengths: [None; 3],
                boxes: vec![],
            },
            Some(l) => {
                if !(l.travel_margin_mm.is_finite() && (0.0..=100.0).contains(&l.travel_margin_mm))
                {
                    return Err(at("limits.travel_margin_mm", "between 0 and 100 mm".into()));
                }
                if let Some(c) = l.ball_cone_deg {
                    if !(c.is_finite() && c > 0.0 && c < 90.0) {
                        return Err(at(
                            "limits.ball_cone_deg",
                            "an angle between 0 and 90°".into(),
                        ));
                    }
                }
                let mut lengths = [None; 3];
                for (k, (v, name)) in [l.lower_arm_mm, l.upper_arm_mm, l.tie_rod_mm]
                    .iter()
                    .zip(LENGTH_KEYS)
                    .enumerate()
                {
                    if let Some([a, b]) = v {
                        if !(a.is_finite() && b.is_finite() && *a > 0.0 && a < b) {
                            return Err(at(
                                &format!("limits.{name}"),
                                "expected [MIN, MAX] mm with 0 < MIN < MAX".into(),
                            ));
                        }
                        lengths[k] = Some((a * 1e-3, b * 1e-3));
                    }
                }
                let boxes = l
                    .boxes
                    .iter()
                    .enumerate()
                    .map(|(i, b)| {
                        let key = |k: &str| format!("limits.box[{i}].{k}");
                        let point = HardpointId::from_name(&b.point)
                            .filter(|h| LINKAGE_POINTS.contains(h))
                            .ok_or_else(|| {
                                at(
                                    &key("point"),
                                    format!(
                                        "'{}': one of {}",
                                        b.point,
                                        LINKAGE_POINTS.map(|h| h.name()).join(", ")
                                    ),
                                )
                            })?;
                        if (0..3).any(|k| {
                            !(b.min_mm[k].is_finite()
                                && b.max_mm[k].is_finite()
                                && b.min_mm[k] < b.max_mm[k])
                        }) {
                            return Err(at(
                                &key("min_mm"),
                                "min_mm below max_mm on every axis".into(),
                            ));
                        }
                        Ok(PointBox {
                            point,
                            min: b.min_mm.map(|x| x * 1e-3),
                            max: b.max_mm.map(|x| x * 1e-3),
                        })
                    })
                    .collect::<Result<_>>()?;
                Limits {
                    travel_margin_m: l.travel_margin_mm * 1e-3,
                    ball_cone_deg: l.ball_cone_deg,
                    lengths,
                    boxes,
                }
            }
        };
        let ga = match &raw.ga {
            None => None,
            Some(g) => {
                if !(4..=1000).contains(&g.population) {
                    return Err(at("ga.population", "between 4 and 1000".into()));
                }
                if !(1..=1000).contains(&g.generations) {
                    return Err(at("ga.generations", "between 1 and 1000".into()));
                }
                Some((g.population, g.generations))
            }
        };
        Ok(Study {
            ga,
            path: path.to_path_buf(),
            urdf,
            travel_m: (lo * 1e-3, hi * 1e-3),
            points: n,
            rack_m: raw.rack_mm * 1e-3,
            free,
            rates,
            targets,
            compliance,
            limits,
            starts: raw.starts,
            seed: raw.seed,
        })
    }

    /// The grid of wheel travels, m.
    pub fn grid(&self) -> Vec<f64> {
        crate::kinematics::grid(self.travel_m.0, self.travel_m.1, self.points)
    }
}

/// The corner in `slot`, read from `urdf` the first time.
fn loaded<'a>(slot: &'a mut Option<Mechanism>, urdf: &Path) -> Result<&'a Mechanism> {
    if slot.is_none() {
        *slot = Some(crate::model::urdf::load(urdf)?);
    }
    slot.as_ref()
        .ok_or_else(|| Error::usage(format!("{}: not read", urdf.display())))
}

/// A `[[free]] bushing = …` group read against the corner's bushings; `at` makes an error at
/// a key of the group.
fn free_rate(
    m: &Mechanism,
    urdf: &Path,
    b: &OneOrMany,
    f: &RawFree,
    seen: &mut Vec<(String, Option<Direction>)>,
    at: &dyn Fn(&str, String) -> Error,
) -> Result<FreeRate> {
    let names: Vec<String> = match b {
        OneOrMany::One(s) => vec![s.clone()],
        OneOrMany::Many(v) => v.clone(),
    };
    if names.is_empty() {
        return Err(at("bushing", "no bushing named".into()));
    }
    if m.bushings.is_empty() {
        return Err(at(
            "bushing",
            format!("{} has no <wb:bushing>: no rate to free", urdf.display()),
        ));
    }
    let known = m
        .bushings
        .iter()
        .map(|b| b.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let bs = names
        .iter()
        .map(|n| {
            m.bushings.iter().find(|b| &b.name == n).ok_or_else(|| {
                at(
                    "bushing",
                    format!(
                        "no bushing '{n}' in {}; its bushings: {known}",
                        urdf.display()
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let rate = f.rate.as_deref().ok_or_else(|| {
        at(
            "rate",
            "which rate: radial, axial, conical, torsional or all".into(),
        )
    })?;
    let direction = if rate == "all" {
        None
    } else {
        Some(Direction::from_name(rate).ok_or_else(|| {
            at(
                "rate",
                format!("unknown rate direction '{rate}'; expected radial, axial, conical, torsional or all"),
            )
        })?)
    };
    for b in &bs {
        if let Some(d) = direction {
            if b.rates[d.index()].is_none() {
                return Err(at(
                    "rate",
                    format!(
                        "bushing '{}' leaves its {} direction free: no rate to vary",
                        b.name,
                        d.name()
                    ),
                ));
            }
        }
        let clash = seen
            .iter()
            .any(|(n, d)| *n == b.name && (d.is_none() || direction.is_none() || *d == direction));
        if clash {
            return Err(at(
                "bushing",
                format!("{}.{rate} is in two [[free]] groups", b.name),
            ));
        }
        seen.push((b.name.clone(), direction));
    }
    let (lo, hi) = match (f.bounds, f.factor) {
        (Some(_), Some(_)) => return Err(at("bounds", "give bounds or factor, not both".into())),
        (None, None) => {
            return Err(at(
                "bounds",
                "needs bounds = [LOW, HIGH] (N/m or N·m/rad) or factor = [LOW, HIGH] (on the design rates)"
                    .into(),
            ))
        }
        (Some([a, b]), None) => {
            let Some(d) = direction.filter(|_| bs.len() == 1) else {
                return Err(at(
                    "bounds",
                    "bounds set one bushing's one rate (N/m or N·m/rad): give factor = [LOW, HIGH] for several bushings or every rate".into(),
                ));
            };
            let k0 = bs[0].rate(d);
            if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= k0 && k0 <= b && a < b && b <= 1e4 * a)
            {
                return Err(at(
                    "bounds",
                    format!(
                        "expected [LOW, HIGH] {} around the design rate {k0:e} (0 < LOW ≤ {k0:e} ≤ HIGH, LOW < HIGH, at most 10⁴ apart)",
                        d.unit()
                    ),
                ));
            }
            (a / k0, b / k0)
        }
        (None, Some([a, b])) => {
            if !(a.is_finite() && b.is_finite() && a > 0.0 && a <= 1.0 && 1.0 <= b && a < b && b <= 1e4 * a)
            {
                return Err(at(
                    "factor",
                    "expected [LOW, HIGH] factors on the design rates (0 < LOW ≤ 1 ≤ HIGH, LOW < HIGH, at most 10⁴ apart)".into(),
                ));
            }
            (a, b)
        }
    };
    Ok(FreeRate {
        bushings: names,
        direction,
        lo,
        hi,
        design_rate: direction.map(|d| bs[0].rate(d)),
    })
}

/// A `[[target]] compliance = …` read; `study_mm` the study's travel range, `at` an error at a
/// key of the target.
fn compliance_target(
    m: &Mechanism,
    urdf: &Path,
    i: usize,
    q: &str,
    t: &RawTarget,
    study_mm: (f64, f64),
    at: &dyn Fn(&str, String) -> Error,
) -> Result<ComplianceTarget> {
    let quantity = compliance_quantities()
        .into_iter()
        .find(|n| *n == q)
        .ok_or_else(|| {
            at(
                "compliance",
                format!(
                    "unknown compliance gradient '{q}'; expected one of {}",
                    compliance_quantities().join(", ")
                ),
            )
        })?;
    if m.bushings.is_empty() {
        return Err(at(
            "compliance",
            format!(
                "{} has no <wb:bushing>: a rigid linkage has no compliance to set",
                urdf.display()
            ),
        ));
    }
    for (k, given) in [
        ("slope", t.slope.is_some()),
        ("table", t.table.is_some()),
        ("match", t.match_urdf.is_some()),
        ("rack_mm", t.rack_mm.is_some()),
    ] {
        if given {
            return Err(at(
                k,
                "a compliance target takes value or band (at at_mm or over travel_mm)".into(),
            ));
        }
    }
    let (goal, what) = match (t.value, t.band) {
        (Some(v), None) if v.is_finite() => ((v, v), "value"),
        (Some(_), None) => return Err(at("value", "not a finite number".into())),
        (None, Some([a, b])) if a.is_finite() && b.is_finite() && a < b => ((a, b), "band"),
        (None, Some(_)) => return Err(at("band", "expected [LOW, HIGH] with LOW < HIGH".into())),
        _ => return Err(at("compliance", "give exactly one of value, band".into())),
    };
    let (lo, hi) = study_mm;
    let travels_m = match (t.at_mm, t.travel_mm) {
        (Some(_), Some(_)) => return Err(at("at_mm", "give at_mm or travel_mm, not both".into())),
        (Some(a), None) => {
            if !(a.is_finite() && a >= lo && a <= hi) {
                return Err(at("at_mm", format!("a travel inside [{lo}, {hi}] mm")));
            }
            vec![a * 1e-3]
        }
        (None, Some([a, b])) => {
            if !(a.is_finite() && b.is_finite() && a < b && a >= lo - 1e-9 && b <= hi + 1e-9) {
                return Err(at(
                    "travel_mm",
                    format!("a range inside the study's travel_mm [{lo}, {hi}]"),
                ));
            }
            crate::kinematics::grid(a, b, COMPLIANCE_TRAVELS)
                .into_iter()
                .map(|x| x * 1e-3)
                .collect()
        }
        (None, None) => vec![0.0],
    };
    if !(t.weight.is_finite() && t.weight > 0.0) {
        return Err(at("weight", "a positive weight".into()));
    }
    let tolerance = t
        .tolerance
        .unwrap_or_else(|| default_compliance_tolerance(quantity));
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(at("tolerance", "a positive tolerance".into()));
    }
    Ok(ComplianceTarget {
        quantity,
        goal,
        travels_m,
        weight: t.weight,
        tolerance,
        label: format!("target[{i}] ({quantity} {what})"),
    })
}

/// Another corner's curve at (wheel travel, rack travel) points, m.
fn reference(
    urdf: &Path,
    curve: CurveId,
    points: &[(f64, f64)],
) -> std::result::Result<Vec<f64>, String> {
    let m = crate::model::urdf::load(urdf).map_err(|e| e.to_string())?;
    let g = crate::kinematics::linkage::Geometry::from_mechanism(&m)?;
    let i = CurveId::ALL.iter().position(|c| *c == curve).unwrap_or(0);
    let mut s = crate::kinematics::linkage::Solver::new(g.clone());
    points
        .iter()
        .map(|&(t, r)| {
            s.set_rack(r)?;
            Ok(crate::kinematics::curves::values(&g, &s.solve_travel(t)?)[i])
        })
        .collect()
}
