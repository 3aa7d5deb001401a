//! `wishbone design`: hardpoints moved within bounds so that the kinematic curves meet their
//! targets, by a bounded Levenberg–Marquardt search on the implicit-function derivatives of
//! [`crate::kinematics::sensitivity`], from the design and from a Latin-hypercube set of
//! starts; limits (reach beyond the travel, ball-joint swing, link lengths) as stiff
//! penalties, packaging boxes as bounds.

pub mod study;

use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::kinematics::curves::{self, CurveId, BALL_JOINTS};
use crate::kinematics::linkage::{Geometry, Pose};
use crate::kinematics::sensitivity::{self, Coord};
use crate::model::mechanism::{HardpointId, Mechanism};
pub use study::{ComplianceTarget, Free, FreeRate, Goal, Limits, PointBox, Study, Target};

/// Weight of a limit's excess (per degree or per mm) against a target's error (per
/// tolerance): stiff enough that a limit yields less than 0.01 (deg or mm) to any target.
const PENALTY: f64 = 1e3;
/// A limit is reported binding within this much of it (deg or mm).
const BINDING: f64 = 0.01;

/// One quantity a target sets: a linear combination of curve values at travel points, and
/// its goal.
#[derive(Debug, Clone)]
struct Quantity {
    /// (travel index, coefficient).
    terms: Vec<(usize, f64)>,
    goal: (f64, f64),
}

/// The study made ready to evaluate: travels, the coordinates each group moves, the
/// quantities of each target, and the groups' bounds (mm) after the packaging boxes.
pub struct Problem<'a> {
    pub study: &'a Study,
    pub base: Geometry,
    /// Every (wheel travel, rack travel) evaluated, m: the grid, then targets' own points,
    /// then the margin's two ends (last).
    travels: Vec<(f64, f64)>,
    coords: Vec<(Coord, usize, f64)>,
    quantities: Vec<(usize, Quantity)>,
    /// The corner read from its URDF (its text beside it), when a compliance target or a free
    /// rate needs its bushings.
    corner: Option<(Mechanism, String)>,
    /// Every variable's name: the hardpoint groups (mm), then the free rates (the natural
    /// logarithm of their factor on the design rates).
    pub names: Vec<String>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The steps of the compliance targets' central differences: per hardpoint group (mm) and
/// per free rate (its factor's logarithm).
const COMPLIANCE_STEP_MM: f64 = 0.05;
const COMPLIANCE_STEP_LN: f64 = 1e-3;

/// One evaluation at a point of the search.
pub struct Eval {
    /// Targets' residuals, then limits' penalties.
    pub r: DVector<f64>,
    /// d r / d v (per mm of each group), when asked.
    pub j: Option<DMatrix<f64>>,
    /// Each target's worst error (curve units; per mm for slopes).
    pub errors: Vec<f64>,
    /// Each limit: (name, value, excess over it: positive when violated).
    pub limits: Vec<(String, f64, f64)>,
    pub n_targets: usize,
}

impl Eval {
    pub fn cost(&self) -> f64 {
        self.r.norm_squared()
    }
}

impl<'a> Problem<'a> {
    pub fn new(study: &'a Study, base: Geometry) -> Result<Problem<'a>, String> {
        let grid = study.grid();
        let rack0 = study.rack_m;
        let mut travels: Vec<(f64, f64)> = grid.iter().map(|&t| (t, rack0)).collect();
        let mut quantities = Vec::new();
        let h = crate::kinematics::step::TRAVEL_M;
        for (ti, t) in study.targets.iter().enumerate() {
            // The target's points (indices into `travels`) and their abscissae (m): grid
            // travels in its range, or its own rack travels with the wheel held.
            let (inside, xs): (Vec<usize>, Vec<f64>) = match t.rack_mm {
                Some((a, b)) => {
                    let n = study.points;
                    let wheel = t.at_mm.unwrap_or(0.0) * 1e-3;
                    crate::kinematics::grid(a, b, n)
                        .into_iter()
                        .map(|x| {
                            let r = x * 1e-3;
                            travels.push((wheel, r));
                            (travels.len() - 1, r)
                        })
                        .unzip()
                }
                None => {
                    let (a, b) = (t.range_mm.0 * 1e-3 - 1e-12, t.range_mm.1 * 1e-3 + 1e-12);
                    (0..grid.len())
                        .filter(|&i| grid[i] >= a && grid[i] <= b)
                        .map(|i| (i, grid[i]))
                        .unzip()
                }
            };
            let at = if t.rack_mm.is_some() { None } else { t.at_mm };
            if at.is_none() && inside.len() < 2 {
                return Err(format!(
                    "{}: fewer than two grid points in its travel range",
                    t.label
                ));
            }
            let mut add = |x: f64| {
                travels.push((x, rack0));
                travels.len() - 1
            };
            let qs: Vec<Quantity> = match (&t.goal, at) {
                (Goal::Value(v), Some(at)) => {
                    vec![Quantity {
                        terms: vec![(add(at * 1e-3), 1.0)],
                        goal: (*v, *v),
                    }]
                }
                (Goal::Slope(s), Some(at)) => {
                    let (p, m) = (add(at * 1e-3 + h), add(at * 1e-3 - h));
                    let c = 1e-3 / (2.0 * h);
                    vec![Quantity {
                        terms: vec![(p, c), (m, -c)],
                        goal: (*s, *s),
                    }]
                }
                (Goal::Slope(s), None) => {
                    // Least-squares slope per mm: Σ (x − x̄) c / Σ (x − x̄)².
                    let xs: Vec<f64> = xs.iter().map(|x| x * 1e3).collect();
                    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
                    let sxx: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
                    let terms = inside
                        .iter()
                        .zip(&xs)
                        .map(|(&i, x)| (i, (x - mean) / sxx))
                        .collect();
                    vec![Quantity {
                        terms,
                        goal: (*s, *s),
                    }]
                }
                (Goal::Value(v), None) => inside
                    .iter()
                    .map(|&i| Quantity {
                        terms: vec![(i, 1.0)],
                        goal: (*v, *v),
                    })
                    .collect(),
                (Goal::Band(lo, hi), _) => inside
                    .iter()
                    .map(|&i| Quantity {
                        terms: vec![(i, 1.0)],
                        goal: (*lo, *hi),
                    })
                    .collect(),
                (Goal::Table(tab), _) => inside
                    .iter()
                    .zip(&xs)
                    .map(|(&i, x)| {
                        let v = interpolate(tab, x * 1e3);
                        Quantity {
                            terms: vec![(i, 1.0)],
                            goal: (v, v),
                        }
                    })
                    .collect(),
            };
            quantities.extend(qs.into_iter().map(|q| (ti, q)));
        }
        let margin = study.limits.travel_margin_m;
        travels.push((study.travel_m.0 - margin, rack0));
        travels.push((study.travel_m.1 + margin, rack0));
        let coords = study
            .free
            .iter()
            .enumerate()
            .flat_map(|(k, f)| f.coords.iter().zip(&f.scale).map(move |(c, s)| (*c, k, *s)))
            .collect::<Vec<_>>();
        let (mut lo, mut hi): (Vec<f64>, Vec<f64>) =
            study.free.iter().map(|f| (f.lo_mm, f.hi_mm)).unzip();
        for b in &study.limits.boxes {
            for axis in 0..3 {
                let c = Coord {
                    point: b.point,
                    axis,
                };
                let x0 = c.get(&base);
                match coords.iter().find(|(cc, _, _)| *cc == c) {
                    Some(&(_, k, s)) => {
                        // x0 + s·v·1e-3 within [min, max].
                        let (a, bb) = ((b.min[axis] - x0) * 1e3 / s, (b.max[axis] - x0) * 1e3 / s);
                        let (a, bb) = (a.min(bb), a.max(bb));
                        lo[k] = lo[k].max(a);
                        hi[k] = hi[k].min(bb);
                    }
                    None if x0 < b.min[axis] - 1e-9 || x0 > b.max[axis] + 1e-9 => {
                        return Err(format!(
                            "the packaging box of {} cannot hold it: {} is fixed at {:.1} mm, outside [{:.1}, {:.1}]",
                            b.point, c.name(), x0 * 1e3, b.min[axis] * 1e3, b.max[axis] * 1e3
                        ));
                    }
                    None => {}
                }
            }
        }
        for (k, f) in study.free.iter().enumerate() {
            if lo[k] > hi[k] {
                return Err(format!(
                    "free group {} cannot meet its packaging boxes within its bounds",
                    f.name()
                ));
            }
        }
        for r in &study.rates {
            lo.push(r.lo.ln());
            hi.push(r.hi.ln());
        }
        let names = study
            .free
            .iter()
            .map(|f| f.name())
            .chain(study.rates.iter().map(|r| r.name()))
            .collect();
        let corner = if study.compliance.is_empty() && study.rates.is_empty() {
            None
        } else {
            let m = crate::model::urdf::load(&study.urdf).map_err(|e| e.to_string())?;
            let text = crate::inputs::read_to_string(&study.urdf)
                .map_err(|e| format!("{}: cannot read: {e}", study.urdf.display()))?;
            Some((m, text))
        };
        Ok(Problem {
            study,
            base,
            travels,
            coords,
            quantities,
            corner,
            names,
            lo,
            hi,
        })
    }

    /// The number of free groups: hardpoint groups, then free rates.
    pub fn dim(&self) -> usize {
        self.study.free.len() + self.study.rates.len()
    }

    /// The hardpoints moved at group moves `v` (mm), world at design, m.
    pub fn moves(&self, v: &[f64]) -> Vec<(HardpointId, Vector3<f64>)> {
        let g = self.geometry(v);
        sensitivity::LINKAGE_POINTS
            .iter()
            .filter_map(|&h| {
                let (a, b) = (self.base.point(h)?, g.point(h)?);
                ((b - a).norm() > 1e-12).then_some((h, b))
            })
            .collect()
    }

    /// Each free rate's factor on its design rates at `v`.
    pub fn factors(&self, v: &[f64]) -> Vec<f64> {
        let n = self.study.free.len();
        (0..self.study.rates.len())
            .map(|i| v[n + i].exp())
            .collect()
    }

    /// The corner's bushings with the free rates at `v` (the design's when none is free).
    pub fn bushings(&self, v: &[f64]) -> Vec<crate::model::bushing::Bushing> {
        let Some((m, _)) = &self.corner else {
            return Vec::new();
        };
        let mut out = m.bushings.clone();
        for (r, s) in self.study.rates.iter().zip(self.factors(v)) {
            for b in out.iter_mut().filter(|b| r.bushings.contains(&b.name)) {
                *b = match r.direction {
                    Some(d) => b.scaled_direction(d, s),
                    None => b.scaled(s),
                };
            }
        }
        // Nine significant digits: the rates as `design --urdf` writes them (a design rate
        // keeps its own value).
        let round = |x: f64| format!("{x:.8e}").parse::<f64>().unwrap_or(x);
        for b in out.iter_mut() {
            for c in b.rates.iter_mut().flatten() {
                *c = match &*c {
                    crate::model::curve::Curve::Rate(k) => {
                        crate::model::curve::Curve::Rate(round(*k))
                    }
                    crate::model::curve::Curve::Table(t) => crate::model::curve::Curve::Table(
                        t.iter().map(|&(x, f)| (x, round(f))).collect(),
                    ),
                };
            }
            b.damping = b.damping.map(round);
        }
        out
    }

    /// The corner as `design --urdf` writes it at `v`: its moved hardpoints (the URDF re-read
    /// after [`crate::model::urdf_edit::move_hardpoints`]) and its free rates.
    pub fn mechanism(&self, v: &[f64]) -> Result<Mechanism, String> {
        let (m0, text) = self.corner.as_ref().ok_or("the corner was not read")?;
        let moves = self.moves(v);
        let mut m = if moves.is_empty() {
            m0.clone()
        } else {
            let t = crate::model::urdf_edit::move_hardpoints(text, m0, &moves)?;
            crate::model::urdf::parse(&self.study.urdf, &t).map_err(|e| e.to_string())?
        };
        let bushings = self.bushings(v);
        for b in m.bushings.iter_mut() {
            if let Some(n) = bushings.iter().find(|n| n.name == b.name) {
                b.rates = n.rates.clone();
                b.damping = n.damping;
            }
        }
        Ok(m)
    }

    /// Each compliance target's values at its travels at `v`, on the K&C rig
    /// ([`crate::experiment::kc::compliance_at`], its default settings and gravity).
    pub fn compliance_values(&self, v: &[f64]) -> Result<Vec<Vec<f64>>, String> {
        if self.study.compliance.is_empty() {
            return Ok(Vec::new());
        }
        let m = self.mechanism(v)?;
        let mut travels: Vec<f64> = self
            .study
            .compliance
            .iter()
            .flat_map(|c| c.travels_m.iter().copied())
            .collect();
        travels.sort_by(f64::total_cmp);
        travels.dedup();
        let set = crate::experiment::kc::Settings::default();
        let g =
            crate::experiment::kc::compliance_at(&m, crate::model::params::G, &set, 0, &travels)
                .map_err(|e| format!("the K&C rig: {e}"))?;
        self.study
            .compliance
            .iter()
            .map(|c| {
                c.travels_m
                    .iter()
                    .map(|t| {
                        let i = travels.partition_point(|x| x < t);
                        let x = g[i].get(c.quantity).unwrap_or(f64::NAN);
                        if x.is_finite() {
                            Ok(x)
                        } else {
                            Err(format!("{}: {} is not finite", c.label, c.quantity))
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The residual rows of target `ti` (curve targets, then compliance targets).
    fn rows_of(&self, ti: usize) -> Vec<usize> {
        let nt = self.study.targets.len();
        if ti < nt {
            return (0..self.quantities.len())
                .filter(|&r| self.quantities[r].0 == ti)
                .collect();
        }
        let mut r = self.quantities.len();
        for (ci, c) in self.study.compliance.iter().enumerate() {
            let n = c.travels_m.len();
            if nt + ci == ti {
                return (r..r + n).collect();
            }
            r += n;
        }
        Vec::new()
    }

    /// Every target's tolerance, curve targets then compliance targets.
    fn tolerances(&self) -> Vec<f64> {
        self.study
            .targets
            .iter()
            .map(|t| t.tolerance)
            .chain(self.study.compliance.iter().map(|c| c.tolerance))
            .collect()
    }

    /// Every target's label, curve targets then compliance targets.
    fn labels(&self) -> Vec<String> {
        self.study
            .targets
            .iter()
            .map(|t| t.label.clone())
            .chain(self.study.compliance.iter().map(|c| c.label.clone()))
            .collect()
    }

    /// The geometry at group moves `v` (mm).
    pub fn geometry(&self, v: &[f64]) -> Geometry {
        let mut g = self.base.clone();
        for &(c, k, s) in &self.coords {
            c.set(&mut g, c.get(&self.base) + s * v[k] * 1e-3);
        }
        g
    }

    /// The curves on the study's grid at group moves `v` (mm).
    pub fn grid_curves(&self, v: &[f64]) -> Result<Vec<[f64; 10]>, String> {
        sensitivity::curves_at(&self.geometry(v), &self.study.grid(), self.study.rack_m)
    }

    /// Residuals (and with `jacobian`, their derivatives) at group moves `v` (mm); an error
    /// when the linkage does not close somewhere on the range and its margin.
    pub fn eval(&self, v: &[f64], jacobian: bool) -> Result<Eval, String> {
        let g = self.geometry(v);
        let coords: Vec<Coord> = self.coords.iter().map(|c| c.0).collect();
        let sens = if jacobian {
            sweep_points(&g, &self.travels, &coords)?
        } else {
            sweep_points(&g, &self.travels, &[])?
        };
        let k = self.dim();
        let nt = self.study.targets.len();
        let counts: Vec<usize> = (0..nt)
            .map(|t| self.quantities.iter().filter(|q| q.0 == t).count())
            .collect();
        let mut r = Vec::new();
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut errors = vec![0.0f64; nt + self.study.compliance.len()];
        for (ti, q) in &self.quantities {
            let t = &self.study.targets[*ti];
            let ci = CurveId::ALL.iter().position(|c| *c == t.curve).unwrap_or(0);
            let val: f64 = q.terms.iter().map(|&(i, a)| a * sens[i].values[ci]).sum();
            let off = val - val.clamp(q.goal.0, q.goal.1);
            errors[*ti] = errors[*ti].max(off.abs());
            let s = t.weight / t.tolerance / (counts[*ti] as f64).sqrt();
            r.push(s * off);
            if jacobian {
                let mut row = vec![0.0; k];
                if off != 0.0 || q.goal.0 == q.goal.1 {
                    for (j, &(_, grp, sc)) in self.coords.iter().enumerate() {
                        let d: f64 = q.terms.iter().map(|&(i, a)| a * sens[i].d[j][ci]).sum();
                        row[grp] += s * d * sc * 1e-3;
                    }
                }
                rows.push(row);
            }
        }
        if !self.study.compliance.is_empty() {
            let vals = self.compliance_values(v)?;
            // Forward differences of the rig's gradients, one variable at a time, stepped
            // inward at an upper bound (the search needs their direction, the residuals are
            // exact).
            let mut d: Vec<Vec<Vec<f64>>> = Vec::new();
            if jacobian {
                let nh = self.study.free.len();
                for grp in 0..k {
                    let mut h = if grp < nh {
                        COMPLIANCE_STEP_MM
                    } else {
                        COMPLIANCE_STEP_LN
                    };
                    if v[grp] + h > self.hi[grp] {
                        h = -h;
                    }
                    let mut w = v.to_vec();
                    w[grp] += h;
                    let a = self.compliance_values(&w)?;
                    d.push(
                        a.iter()
                            .zip(&vals)
                            .map(|(a, b)| a.iter().zip(b).map(|(a, b)| (a - b) / h).collect())
                            .collect(),
                    );
                }
            }
            for (ci, c) in self.study.compliance.iter().enumerate() {
                let s = c.weight / c.tolerance / (c.travels_m.len() as f64).sqrt();
                for (ti, &val) in vals[ci].iter().enumerate() {
                    let off = val - val.clamp(c.goal.0, c.goal.1);
                    errors[nt + ci] = errors[nt + ci].max(off.abs());
                    r.push(s * off);
                    if jacobian {
                        let row = (0..k)
                            .map(|grp| {
                                if off != 0.0 || c.goal.0 == c.goal.1 {
                                    s * d[grp][ci][ti]
                                } else {
                                    0.0
                                }
                            })
                            .collect();
                        rows.push(row);
                    }
                }
            }
        }
        let n_targets = r.len();
        let limits = self.limit_values(&g, &sens.iter().map(|s| &s.pose).collect::<Vec<_>>());
        let near = limits.iter().any(|l| l.2 > -BINDING * 50.0);
        for l in &limits {
            r.push(PENALTY * l.2.max(0.0));
        }
        if jacobian {
            // Limits by forward differences over the groups, when one is near.
            let mut lrows = vec![vec![0.0; k]; limits.len()];
            if near {
                let dv = 1e-3;
                for grp in 0..k {
                    let mut vp = v.to_vec();
                    vp[grp] += dv;
                    let gp = self.geometry(&vp);
                    let poses = sweep_points(&gp, &self.travels, &[])
                        .map(|s| s.into_iter().map(|s| s.pose).collect::<Vec<_>>());
                    if let Ok(p) = poses {
                        let lp = self.limit_values(&gp, &p.iter().collect::<Vec<_>>());
                        for (i, (a, b)) in limits.iter().zip(&lp).enumerate() {
                            lrows[i][grp] = PENALTY * (b.2.max(0.0) - a.2.max(0.0)) / dv;
                        }
                    }
                }
            }
            rows.extend(lrows);
        }
        let j = jacobian.then(|| DMatrix::from_fn(rows.len(), k, |i, c| rows[i][c]));
        Ok(Eval {
            r: DVector::from_vec(r),
            j,
            errors,
            limits,
            n_targets,
        })
    }

    /// Each limit's (name, value, excess): ball swings (deg) and link lengths (mm).
    fn limit_values(&self, g: &Geometry, poses: &[&Pose]) -> Vec<(String, f64, f64)> {
        let l = &self.study.limits;
        let mut out = Vec::new();
        if let Some(cone) = l.ball_cone_deg {
            let mut worst = [0.0f64; 4];
            for p in poses {
                for (w, a) in worst.iter_mut().zip(curves::ball_articulation_deg(g, p)) {
                    *w = w.max(a);
                }
            }
            for (h, w) in BALL_JOINTS.iter().zip(worst) {
                out.push((format!("ball swing at {h} (deg)"), w, w - cone));
            }
        }
        let lengths = curves::link_lengths(g);
        for (i, lim) in l.lengths.iter().enumerate() {
            if let Some((a, b)) = lim {
                let x = lengths[i];
                let excess = ((a - x).max(x - b)) * 1e3;
                out.push((format!("{} (mm)", study::LENGTH_KEYS[i]), x * 1e3, excess));
            }
        }
        out
    }
}

/// [`sensitivity::sweep`] at (wheel travel, rack travel) points (m), one sweep per rack
/// travel, in the points' order.
fn sweep_points(
    g: &Geometry,
    points: &[(f64, f64)],
    coords: &[Coord],
) -> Result<Vec<sensitivity::Sensitivity>, String> {
    let mut out: Vec<Option<sensitivity::Sensitivity>> = vec![None; points.len()];
    let mut racks: Vec<f64> = points.iter().map(|p| p.1).collect();
    racks.sort_by(f64::total_cmp);
    racks.dedup();
    for r in racks {
        let idx: Vec<usize> = (0..points.len()).filter(|&i| points[i].1 == r).collect();
        let ts: Vec<f64> = idx.iter().map(|&i| points[i].0).collect();
        for (i, s) in idx.into_iter().zip(sensitivity::sweep(g, &ts, r, coords)?) {
            out[i] = Some(s);
        }
    }
    Ok(out.into_iter().flatten().collect())
}

/// The table's value at `x`: its rows (x increasing) joined by straight lines, the end
/// segments carried on beyond the table.
pub fn interpolate(tab: &[(f64, f64)], x: f64) -> f64 {
    let i = tab.partition_point(|p| p.0 <= x).clamp(1, tab.len() - 1);
    let ((x0, y0), (x1, y1)) = (tab[i - 1], tab[i]);
    y0 + (y1 - y0) / (x1 - x0) * (x - x0)
}

/// A local minimum from `v0` by Levenberg–Marquardt within the bounds: a group at a bound
/// that the gradient pushes outward is held there; the step is the damped Gauss–Newton step
/// of the others, clipped to the box. Returns (moves, evaluation, iterations, evaluations).
pub fn least_squares(p: &Problem, v0: &[f64]) -> Result<(Vec<f64>, Eval, usize, usize), String> {
    let k = p.dim();
    let mut v: Vec<f64> = (0..k).map(|i| v0[i].clamp(p.lo[i], p.hi[i])).collect();
    let mut e = p.eval(&v, true)?;
    let mut evals = 1;
    let mut lambda = 1e-3;
    let mut it = 0;
    // Compliance targets come from the rig's equilibria and their differences: their search
    // stops once every target is met to a hundredth of its tolerance, or when an iteration
    // gains less than 1e-6 of the cost.
    let compliance = !p.study.compliance.is_empty();
    let stall = if compliance { 1e-6 } else { 1e-15 };
    let tol = p.tolerances();
    while it < 200 {
        if compliance
            && e.errors.iter().zip(&tol).all(|(x, t)| *x <= 0.01 * t)
            && e.limits.iter().all(|l| l.2 <= 0.0)
        {
            break;
        }
        it += 1;
        let j = e.j.as_ref().ok_or("no Jacobian")?;
        let grad = j.transpose() * &e.r;
        let free: Vec<usize> = (0..k)
            .filter(|&i| {
                let at_lo = v[i] <= p.lo[i] + 1e-12 && grad[i] > 0.0;
                let at_hi = v[i] >= p.hi[i] - 1e-12 && grad[i] < 0.0;
                !(at_lo || at_hi)
            })
            .collect();
        let proj: f64 = free.iter().map(|&i| grad[i] * grad[i]).sum::<f64>().sqrt();
        if free.is_empty() || proj < 1e-14 * (1.0 + e.cost()) || e.cost() < 1e-28 {
            break;
        }
        let jf = DMatrix::from_fn(j.nrows(), free.len(), |r, c| j[(r, free[c])]);
        let jtj = jf.transpose() * &jf;
        let gf = DVector::from_fn(free.len(), |i, _| grad[free[i]]);
        let mut accepted = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for d in 0..free.len() {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
            }
            let step = match a.clone().cholesky() {
                Some(c) => c.solve(&(-&gf)),
                None => {
                    lambda *= 10.0;
                    continue;
                }
            };
            let mut vn = v.clone();
            for (c, &i) in free.iter().enumerate() {
                vn[i] = (v[i] + step[c]).clamp(p.lo[i], p.hi[i]);
            }
            let moved: f64 = (0..k).map(|i| (vn[i] - v[i]).abs()).fold(0.0, f64::max);
            if moved < 1e-10 {
                break;
            }
            evals += 1;
            match p.eval(&vn, true) {
                Ok(en) if en.cost() < e.cost() => {
                    let rel = (e.cost() - en.cost()) / e.cost().max(1e-300);
                    v = vn;
                    e = en;
                    lambda = (lambda / 3.0).max(1e-12);
                    accepted = true;
                    if rel < stall {
                        accepted = false;
                    }
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !accepted {
            break;
        }
    }
    Ok((v, e, it, evals))
}

/// A group's result.
#[derive(Debug, Clone, Serialize)]
pub struct GroupResult {
    pub name: String,
    /// A hardpoint group's move and bounds, mm (0 for a free rate).
    pub moved_mm: f64,
    pub bounds_mm: (f64, f64),
    /// "lower" or "upper" when it ends on a bound.
    pub at_bound: Option<&'static str>,
    /// A free rate's result.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<RateResult>,
}

/// A free rate's factor on the design rates and, for one direction, its rate.
#[derive(Debug, Clone, Serialize)]
pub struct RateResult {
    pub factor: f64,
    pub factor_bounds: (f64, f64),
    /// The first bushing's small-deflection rate at design and now, `unit`.
    pub design_rate: Option<f64>,
    pub rate: Option<f64>,
    /// N/m or N·m/rad; empty for every direction.
    pub unit: &'static str,
}

/// A hardpoint that moved.
#[derive(Debug, Clone, Serialize)]
pub struct PointMove {
    pub point: String,
    #[serde(skip)]
    pub id: HardpointId,
    pub from_m: [f64; 3],
    pub to_m: [f64; 3],
    pub moved_mm: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct TargetResult {
    pub target: String,
    pub met: bool,
    /// Worst error at the answer and at the design, curve units (per mm for slopes).
    pub error: f64,
    pub error_before: f64,
    pub tolerance: f64,
    /// What holds a missed target back: the groups on a bound it pushes against, and the
    /// limits at their edge.
    pub held_by: Vec<String>,
    /// A compliance target's gradient at its travels, at the design and at the answer (its
    /// unit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values_before: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LimitResult {
    pub limit: String,
    pub value: f64,
    /// Positive when violated, deg or mm.
    pub excess: f64,
    pub binding: bool,
}

/// A direction of the free groups along which the targets barely change.
#[derive(Debug, Clone, Serialize)]
pub struct IllPosed {
    /// Its singular value over the largest.
    pub ratio: f64,
    /// (group, component of the unit direction).
    pub direction: Vec<(String, f64)>,
}

/// What a study found.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub feasible: bool,
    pub groups: Vec<GroupResult>,
    pub points: Vec<PointMove>,
    pub targets: Vec<TargetResult>,
    pub limits: Vec<LimitResult>,
    pub ill_posed: Vec<IllPosed>,
    pub cost_before: f64,
    pub cost: f64,
    pub starts_run: usize,
    pub iterations: usize,
    pub evaluations: usize,
    /// Evaluations the genetic algorithm spent (0 when it did not run).
    pub ga_evaluations: usize,
    pub travel_m: Vec<f64>,
    /// Curves on the grid ([`CurveId::ALL`] order), before and after.
    #[serde(skip)]
    pub before: Vec<[f64; 10]>,
    #[serde(skip)]
    pub after: Vec<[f64; 10]>,
    #[serde(skip)]
    pub geometry: Geometry,
    /// The corner's bushings at the answer (empty when the study reads none).
    #[serde(skip)]
    pub bushings: Vec<crate::model::bushing::Bushing>,
}

/// Solve a study from the design and its starts; the best answer found.
pub fn solve(p: &Problem) -> Result<Outcome, String> {
    let k = p.dim();
    let zero = vec![0.0; k];
    let e0 = p
        .eval(&zero, true)
        .map_err(|e| format!("the design itself: {e}"))?;
    let mut starts = vec![zero.clone()];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(p.study.seed);
    let n = p.study.starts;
    // Latin hypercube: each group's range cut in n strata, one start per stratum, the
    // strata shuffled per group.
    let mut strata: Vec<Vec<usize>> = (0..k).map(|_| (0..n).collect()).collect();
    for s in strata.iter_mut() {
        for i in (1..s.len()).rev() {
            s.swap(i, rng.random_range(0..=i));
        }
    }
    let mut cells: Vec<Vec<f64>> = vec![Vec::with_capacity(k); n];
    for (g, s) in strata.iter().enumerate() {
        for (cell, &stratum) in cells.iter_mut().zip(s) {
            let u = (stratum as f64 + rng.random::<f64>()) / n as f64;
            cell.push(p.lo[g] + u * (p.hi[g] - p.lo[g]));
        }
    }
    starts.extend(cells);
    let mut best: Option<(Vec<f64>, Eval)> = None;
    let (mut iterations, mut evaluations, mut run) = (0, 1, 0);
    for s in &starts {
        run += 1;
        let Ok((v, e, it, ev)) = least_squares(p, s) else {
            continue;
        };
        iterations += it;
        evaluations += ev;
        let met = met(p, &e);
        if best.as_ref().is_none_or(|b| e.cost() < b.1.cost()) {
            best = Some((v, e));
        }
        if met {
            break;
        }
    }
    // The GA as a fallback, its best polished by least squares.
    let mut ga_evaluations = 0;
    if let Some((population, generations)) = p.study.ga {
        if !best.as_ref().is_some_and(|b| met(p, &b.1)) {
            let bounds: Vec<(f64, f64)> = (0..k).map(|i| (p.lo[i], p.hi[i])).collect();
            let params = crate::ga::Params {
                population,
                generations,
                seed: p.study.seed,
                ..Default::default()
            };
            let cost = |v: &[f64]| p.eval(v, false).map_or(f64::INFINITY, |e| e.cost());
            let o = crate::ga::minimize(cost, &bounds, &params, |_, _| {});
            ga_evaluations = population * (generations + 1);
            if let Ok((v, e, it, ev)) = least_squares(p, &o.best) {
                iterations += it;
                evaluations += ev;
                if best.as_ref().is_none_or(|b| e.cost() < b.1.cost()) {
                    best = Some((v, e));
                }
            }
        }
    }
    let (v, e) = best.ok_or("no start closed the linkage over the travel")?;
    let nh = p.study.free.len();
    let groups = (0..k)
        .map(|i| {
            let at_bound = if v[i] <= p.lo[i] + 1e-6 && p.lo[i] < 0.0 {
                Some("lower")
            } else if v[i] >= p.hi[i] - 1e-6 && p.hi[i] > 0.0 {
                Some("upper")
            } else {
                None
            };
            if i < nh {
                return GroupResult {
                    name: p.names[i].clone(),
                    moved_mm: v[i],
                    bounds_mm: (p.lo[i], p.hi[i]),
                    at_bound,
                    rate: None,
                };
            }
            let r = &p.study.rates[i - nh];
            GroupResult {
                name: p.names[i].clone(),
                moved_mm: 0.0,
                bounds_mm: (0.0, 0.0),
                at_bound,
                rate: Some(RateResult {
                    factor: v[i].exp(),
                    factor_bounds: (r.lo, r.hi),
                    design_rate: r.design_rate,
                    rate: r.design_rate.map(|k0| k0 * v[i].exp()),
                    unit: r.unit(),
                }),
            }
        })
        .collect();
    let g = p.geometry(&v);
    let points = p
        .moves(&v)
        .into_iter()
        .filter_map(|(h, b)| {
            let a = p.base.point(h)?;
            Some(PointMove {
                point: h.name().into(),
                id: h,
                from_m: a.into(),
                to_m: b.into(),
                moved_mm: ((b - a) * 1e3).into(),
            })
        })
        .collect();
    let (c0, c1) = if p.study.compliance.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        (p.compliance_values(&zero)?, p.compliance_values(&v)?)
    };
    let nt = p.study.targets.len();
    let targets = p
        .labels()
        .into_iter()
        .zip(p.tolerances())
        .enumerate()
        .map(|(i, (label, tolerance))| {
            let met = e.errors[i] <= tolerance;
            TargetResult {
                target: label,
                met,
                error: e.errors[i],
                error_before: e0.errors[i],
                tolerance,
                held_by: if met { vec![] } else { held_by(p, &e, i, &v) },
                values_before: (i >= nt).then(|| c0[i - nt].clone()),
                values: (i >= nt).then(|| c1[i - nt].clone()),
            }
        })
        .collect();
    let limits = e
        .limits
        .iter()
        .map(|(n, val, x)| LimitResult {
            limit: n.clone(),
            value: *val,
            excess: *x,
            binding: *x > -BINDING,
        })
        .collect();
    let ill_posed = ill_posed(p, &e);
    Ok(Outcome {
        feasible: met(p, &e),
        groups,
        points,
        targets,
        limits,
        ill_posed,
        cost_before: e0.cost(),
        cost: e.cost(),
        starts_run: run,
        iterations,
        evaluations,
        ga_evaluations,
        travel_m: p.study.grid(),
        before: p.grid_curves(&zero)?,
        after: p.grid_curves(&v)?,
        geometry: g,
        bushings: p.bushings(&v),
    })
}

/// What holds target `ti` back at `v`: each group on a bound that the target's own gradient
/// pushes against, and each limit at its edge.
fn held_by(p: &Problem, e: &Eval, ti: usize, v: &[f64]) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(j) = &e.j {
        let rows = p.rows_of(ti);
        let nh = p.study.free.len();
        for (g, name) in p.names.iter().enumerate() {
            // d(½ Σ r²)/dv over this target's residuals.
            let grad: f64 = rows.iter().map(|&r| j[(r, g)] * e.r[r]).sum();
            let bound = |x: f64| {
                if g < nh {
                    format!("{x:+.1} mm")
                } else {
                    format!("×{:.3}", x.exp())
                }
            };
            if v[g] >= p.hi[g] - 1e-6 && grad < 0.0 {
                out.push(format!("{name} at its upper bound {}", bound(p.hi[g])));
            } else if v[g] <= p.lo[g] + 1e-6 && grad > 0.0 {
                out.push(format!("{name} at its lower bound {}", bound(p.lo[g])));
            }
        }
    }
    out.extend(
        e.limits
            .iter()
            .filter(|l| l.2 > -BINDING)
            .map(|l| format!("{} at {:.3}", l.0, l.1)),
    );
    out
}

/// Every target within its tolerance and every limit kept (within [`BINDING`]).
fn met(p: &Problem, e: &Eval) -> bool {
    p.tolerances()
        .iter()
        .zip(&e.errors)
        .all(|(t, err)| err <= t)
        && e.limits.iter().all(|l| l.2 <= BINDING)
}

/// The directions of the free groups the targets cannot see: right singular vectors of the
/// targets' Jacobian whose singular value is below 1e-6 of the largest.
fn ill_posed(p: &Problem, e: &Eval) -> Vec<IllPosed> {
    let Some(j) = &e.j else { return vec![] };
    let jt = j.rows(0, e.n_targets).into_owned();
    // JᵀJ's eigenpairs are the squared singular values and the right singular vectors,
    // all k of them even with fewer target quantities than groups.
    let eig = (jt.transpose() * &jt).symmetric_eigen();
    let lmax = eig.eigenvalues.max().max(0.0);
    let mut out = Vec::new();
    for i in 0..p.dim() {
        let ratio = if lmax > 0.0 {
            (eig.eigenvalues[i].max(0.0) / lmax).sqrt()
        } else {
            0.0
        };
        if ratio < 1e-6 {
            let v = eig.eigenvectors.column(i);
            // Sign: the largest component positive.
            let big = v
                .iter()
                .copied()
                .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
            let sign = if big < 0.0 { -1.0 } else { 1.0 };
            out.push(IllPosed {
                ratio,
                direction: p
                    .names
                    .iter()
                    .zip(v.iter())
                    .filter(|(_, c)| c.abs() > 1e-3)
                    .map(|(f, c)| (f.clone(), sign * c))
                    .collect(),
            });
        }
    }
    out
}

/// The sensitivity table: for each curve, per coordinate, the change per +1 mm of the
/// coordinate in the curve's value at the range's low end, at design travel (or the range's
/// middle), at its high end, and in its least-squares slope over the range (per mm).
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityTable {
    pub travel_mm: [f64; 3],
    pub curves: Vec<String>,
    /// Per coordinate: (name, per curve [at low, at design, at high, slope]).
    pub rows: Vec<(String, Vec<[f64; 4]>)>,
}

/// The table for `curves` over `range` (m) with `points` grid points, every linkage
/// hardpoint coordinate.
pub fn sensitivity_table(
    g: &Geometry,
    curves_: &[CurveId],
    range: (f64, f64),
    points: usize,
    rack: f64,
) -> Result<SensitivityTable, String> {
    let n = points.max(2);
    let grid = crate::kinematics::grid(range.0, range.1, n);
    let mid = if range.0 <= 0.0 && range.1 >= 0.0 {
        0.0
    } else {
        0.5 * (range.0 + range.1)
    };
    let mut travels = vec![range.0, mid, range.1];
    travels.extend(&grid);
    let coords = sensitivity::all_coords();
    let s = sensitivity::sweep(g, &travels, rack, &coords)?;
    let xs: Vec<f64> = grid.iter().map(|x| x * 1e3).collect();
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
    let rows = coords
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let per = curves_
                .iter()
                .map(|cv| {
                    let ci = CurveId::ALL.iter().position(|x| x == cv).unwrap_or(0);
                    let d = |i: usize| s[i].d[j][ci] * 1e-3;
                    let slope: f64 = xs
                        .iter()
                        .enumerate()
                        .map(|(i, x)| (x - mean) / sxx * d(3 + i))
                        .sum();
                    [d(0), d(1), d(2), slope]
                })
                .collect();
            (c.name(), per)
        })
        .collect();
    Ok(SensitivityTable {
        travel_mm: [range.0 * 1e3, mid * 1e3, range.1 * 1e3],
        curves: curves_.iter().map(|c| c.name().to_string()).collect(),
        rows,
    })
}

/// A study's corner loaded: its mechanism and its linkage geometry (errors name the URDF).
pub fn corner(study: &Study) -> crate::Result<(Mechanism, Geometry)> {
    let m = crate::model::urdf::load(&study.urdf)?;
    let g = Geometry::from_mechanism(&m).map_err(|e| urdf_error(study, e))?;
    Ok((m, g))
}

/// The study's URDF text with the outcome's moved hardpoints and its free bushing rates written
/// in (only the attributes that place a moved point or give a changed rate change).
pub fn moved_urdf(study: &Study, m: &Mechanism, o: &Outcome) -> crate::Result<String> {
    let text = crate::inputs::read_to_string(&study.urdf)
        .map_err(|e| crate::Error::usage(format!("{}: cannot read: {e}", study.urdf.display())))?;
    let moves: Vec<(HardpointId, Vector3<f64>)> = o
        .points
        .iter()
        .map(|p| (p.id, Vector3::from(p.to_m)))
        .collect();
    let moved = crate::model::urdf_edit::move_hardpoints(&text, m, &moves)
        .map_err(|e| urdf_error(study, e))?;
    if o.bushings.is_empty() {
        return Ok(moved);
    }
    crate::model::urdf_edit::set_bushing_rates(&moved, m, &o.bushings)
        .map_err(|e| urdf_error(study, e))
}

fn urdf_error(study: &Study, e: String) -> crate::Error {
    crate::Error::usage(format!("{}: {e}", study.urdf.display()))
}
