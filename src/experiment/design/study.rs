//! A design study file: the corner, which hardpoint coordinates may move and how far, the
//! curves wanted over a travel range, and the limits the linkage must keep.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::kinematics::curves::CurveId;
use crate::kinematics::sensitivity::{Coord, LINKAGE_POINTS};
use crate::model::mechanism::HardpointId;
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
    pub targets: Vec<Target>,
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
    coords: Vec<String>,
    #[serde(default)]
    scale: Option<Vec<f64>>,
    bounds_mm: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    curve: String,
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
        let mut seen = Vec::new();
        for (i, f) in raw.free.iter().enumerate() {
            let key = |k: &str| format!("free[{i}].{k}");
            if f.coords.is_empty() {
                return Err(at(&key("coords"), "no coordinates".into()));
            }
            let coords = f
                .coords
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
            let [b0, b1] = f.bounds_mm;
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
        for (i, t) in raw.target.iter().enumerate() {
            let key = |k: &str| format!("target[{i}].{k}");
            let curve = CurveId::from_name(&t.curve).ok_or_else(|| {
                at(
                    &key("curve"),
                    format!(
                        "unknown curve '{}'; expected one of {}",
                        t.curve,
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
            targets,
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
