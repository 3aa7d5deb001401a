//! A multibody corner's force elements at the wheel, for the nonlinear 2-DOF: each element
//! through its own line's motion ratio along the Newton kinematics, from the static
//! position. Springs and stops are exact force–travel tables (the motion ratio's change with
//! travel included); dampers are mapped through their motion ratio at the static position.

use crate::kinematics::linkage::{Geometry, Pose, Roles, Solver};
use crate::model::mechanism::{Curve, ElementKind, LineElement, Mechanism};
use crate::model::params::{QuarterCar, StopAtWheel};
use crate::reduce::equivalent::Equivalent;

/// Travel sampled for the spring table either side of the static position, m, and its step.
const SPRING_SPAN_M: f64 = 0.12;
const SPRING_STEP_M: f64 = 0.004;
/// Travel sampled past a stop's engagement, m, and its step.
const STOP_SPAN_M: f64 = 0.08;
const STOP_STEP_M: f64 = 0.001;
const H: f64 = 2e-4;

/// Whether the corner needs the nonlinear 2-DOF: stops, tables or a damper that differs in
/// bump and rebound.
pub fn is_nonlinear(m: &Mechanism) -> bool {
    m.coilover.as_ref().is_some_and(|c| c.table.is_some())
        || m.elements.iter().any(|e| match &e.kind {
            ElementKind::Damper { bump, rebound } => {
                bump != rebound || matches!(bump, Curve::Table(_))
            }
            ElementKind::Spring { curve, .. } => matches!(curve, Curve::Table(_)),
            _ => true,
        })
}

struct Kin<'a> {
    m: &'a Mechanism,
    g: Geometry,
    roles: Roles,
    solver: Solver,
    s0: f64,
}

impl Kin<'_> {
    fn pose(&mut self, x: f64) -> Option<Pose> {
        self.solver.solve_travel(self.s0 + x).ok()
    }
    fn len(&self, l: &LineElement, p: &Pose) -> f64 {
        self.roles.line_length(&self.g, p, l)
    }
    /// Line length and motion ratio −dL/ds at travel x from the static position.
    fn line(&mut self, l: &LineElement, x: f64) -> Option<(f64, f64)> {
        let (a, b, c) = (self.pose(x + H)?, self.pose(x - H)?, self.pose(x)?);
        Some((
            self.len(l, &c),
            -(self.len(l, &a) - self.len(l, &b)) / (2.0 * H),
        ))
    }
    /// Force at the wheel (N, compression positive) of an element at travel x.
    fn wheel_force(&mut self, e: &crate::model::mechanism::Element, x: f64) -> Option<f64> {
        let (len, mr) = self.line(&e.line, x)?;
        let l0 = (e.line.point1 - e.line.point2).norm();
        Some(e.force(l0 - len, 0.0).0 * mr)
    }
}

/// The nonlinear 2-DOF of a corner: the linear equivalent's masses and tyre, with its spring
/// as a force–travel table, its dampers' curves and its stops at the wheel. Returns the
/// model and what the mapping had to approximate or leave out.
pub fn nonlinear_quarter_car(
    m: &Mechanism,
    eq: &Equivalent,
    base: QuarterCar,
) -> Result<(QuarterCar, Vec<String>), String> {
    let g = Geometry::from_mechanism(m)?;
    let roles = Roles::find(m, &g)?;
    let mut k = Kin {
        m,
        solver: Solver::new(g.clone()),
        g,
        roles,
        s0: eq.equilibrium.travel_m,
    };
    let _ = k.m;
    let co = m.coilover.as_ref().ok_or("no spring")?;
    let q = &eq.equilibrium;
    let mut notes = Vec::new();
    // Springs (the main one and any further ones), with the gravity's geometric term: the
    // wheel force change from the static position; its slope there is the effective rate.
    let main = crate::model::mechanism::Element {
        line: co.line.clone(),
        kind: ElementKind::Spring {
            curve: q.spring_curve.clone(),
            design_deflection: q.spring_free_length_m - (co.line.point1 - co.line.point2).norm(),
        },
    };
    let springs: Vec<&crate::model::mechanism::Element> = std::iter::once(&main)
        .chain(
            m.elements
                .iter()
                .filter(|e| matches!(e.kind, ElementKind::Spring { .. })),
        )
        .collect();
    let f_static: f64 = springs
        .iter()
        .map(|e| k.wheel_force(e, 0.0).unwrap_or(f64::NAN))
        .sum();
    let spring_k: f64 = {
        let (a, b): (f64, f64) = springs
            .iter()
            .map(|e| {
                (
                    k.wheel_force(e, H).unwrap_or(f64::NAN),
                    k.wheel_force(e, -H).unwrap_or(f64::NAN),
                )
            })
            .fold((0.0, 0.0), |(x, y), (a, b)| (x + a, y + b));
        (a - b) / (2.0 * H)
    };
    // What the effective rate holds beyond the springs' own wheel forces (gravity's and the
    // tyre load's terms).
    let extra_k = eq.effective_wheel_rate_n_per_m
        - spring_k
        - m.elements
            .iter()
            .filter(|e| e.is_stop())
            .map(|e| {
                (k.wheel_force(e, H).unwrap_or(0.0) - k.wheel_force(e, -H).unwrap_or(0.0))
                    / (2.0 * H)
            })
            .sum::<f64>();
    let n = (SPRING_SPAN_M / SPRING_STEP_M).round() as i64;
    let mut table = Vec::new();
    for i in -n..=n {
        let x = i as f64 * SPRING_STEP_M;
        let f: Option<f64> = springs.iter().map(|e| k.wheel_force(e, x)).sum();
        if let Some(f) = f {
            table.push([x, f - f_static + extra_k * x]);
        }
    }
    let rising = table.windows(2).all(|w| w[1][1] > w[0][1]);
    let spring_table = if rising && table.len() >= 2 {
        let (lo, hi) = (table[0][0], table[table.len() - 1][0]);
        notes.push(format!(
            "spring at the wheel: a force–travel table from {:+.0} to {:+.0} mm (the motion ratio's change with travel included), extended along its end slopes",
            1e3 * lo,
            1e3 * hi
        ));
        Some(table)
    } else {
        notes.push(
            "spring at the wheel kept linear (its force–travel curve does not rise everywhere)"
                .into(),
        );
        None
    };
    // Stops: travel to engagement from the kinematics, then the wheel force past it.
    let mut bump_stop = None;
    let mut rebound_stop = None;
    for e in m.elements.iter().filter(|e| e.is_stop()) {
        let bump = matches!(e.kind, ElementKind::BumpStop { .. });
        let dir = if bump { 1.0 } else { -1.0 };
        let engaged = |k: &mut Kin, x: f64| k.wheel_force(e, dir * x).is_some_and(|f| f != 0.0);
        let (mut lo, mut hi) = (0.0, 0.0);
        let mut found = false;
        let mut x = 0.0;
        while x < 0.3 {
            x += 0.002;
            if k.pose(dir * x).is_none() {
                break;
            }
            if engaged(&mut k, x) {
                hi = x;
                found = true;
                break;
            }
            lo = x;
        }
        let what = if bump { "bump" } else { "rebound" };
        let name = &e.line.name;
        if !found {
            notes.push(format!(
                "{what} stop '{name}' left out: it does not engage within the travel the kinematics reach"
            ));
            continue;
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if engaged(&mut k, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let x_e = lo;
        let mut rows = vec![[0.0, 0.0]];
        let steps = (STOP_SPAN_M / STOP_STEP_M).round() as usize;
        for i in 1..=steps {
            let past = i as f64 * STOP_STEP_M;
            match k.wheel_force(e, dir * (x_e + past)) {
                Some(f) => rows.push([past, f.abs()]),
                None => break,
            }
        }
        let slot = if bump {
            &mut bump_stop
        } else {
            &mut rebound_stop
        };
        if slot.is_some() {
            notes.push(format!(
                "{what} stop '{name}' left out: the 2-DOF holds one {what} stop"
            ));
            continue;
        }
        notes.push(format!(
            "{what} stop '{name}' at the wheel: engages after {:.1} mm of {what} (kinematics), {} mm of its curve through its line's motion ratio",
            1e3 * x_e,
            1e3 * (rows.len() - 1) as f64 * STOP_STEP_M
        ));
        *slot = Some(StopAtWheel {
            clearance_m: x_e,
            stiffness_n_per_m: None,
            table: Some(rows),
        });
    }
    // Dampers: the coilover's and each separate one, through the motion ratio at the static
    // position; bump and rebound each a table at the breakpoints of every curve.
    let mut dampers: Vec<(f64, Curve, Curve)> = Vec::new();
    if eq.damper_ns_per_m > 0.0 {
        let c = Curve::Rate(eq.damper_ns_per_m);
        dampers.push((eq.motion_ratio, c.clone(), c));
    }
    for e in &m.elements {
        if let ElementKind::Damper { bump, rebound } = &e.kind {
            let (_, mr) = k
                .line(&e.line, 0.0)
                .ok_or("the kinematics fail at the static position")?;
            dampers.push((mr.abs(), bump.clone(), rebound.clone()));
        }
    }
    let curve_at_wheel = |pick: fn(&(f64, Curve, Curve)) -> &Curve| -> Vec<[f64; 2]> {
        let mut vs: Vec<f64> = vec![0.0];
        for d in &dampers {
            if let Curve::Table(t) = pick(d) {
                vs.extend(t.iter().map(|p| p.0 / d.0));
            }
        }
        let top = vs.iter().cloned().fold(0.1, f64::max) * 2.0;
        vs.push(top);
        vs.sort_by(|a, b| a.total_cmp(b));
        vs.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        vs.iter()
            .map(|&v| {
                [
                    v,
                    dampers.iter().map(|d| d.0 * pick(d).force(d.0 * v)).sum(),
                ]
            })
            .collect()
    };
    let bump_table = curve_at_wheel(|d| &d.1);
    let rebound_table = curve_at_wheel(|d| &d.2);
    if m.elements
        .iter()
        .any(|e| matches!(e.kind, ElementKind::Damper { .. }))
    {
        notes.push("dampers at the wheel through their motion ratios at the static position (their change with travel left out)".into());
    }
    Ok((
        QuarterCar {
            spring_table,
            damper_bump_table: Some(bump_table),
            damper_rebound_table: Some(rebound_table),
            bump_stop,
            rebound_stop,
            ..base
        },
        notes,
    ))
}
