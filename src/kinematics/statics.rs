//! Static equilibrium of a corner on the rig, by virtual work on the Newton kinematics.
//!
//! On the rig the chassis heaves on its slide and the tyre stands on a post, so the tyre
//! carries the whole moving weight W and the only unknown is the wheel's travel s relative to
//! the chassis. At equilibrium the generalised force along s vanishes:
//! `Σ F_e·dL_e/ds + W·dz_c/ds − Σ m_i g·dz_i/ds = 0`, with F_e every spring, stop and damper
//! force along its line (compression positive), z_c the tyre's contact point and z_i the links'
//! centres of mass, all with the chassis held. When the main spring takes its preload from
//! equilibrium (no free length, no preload) s = 0 and the equation gives the preload.

use crate::kinematics::linkage::{contact_point, Geometry, Pose, Roles, Solver};
use crate::model::mechanism::{Curve, LineElement, Mechanism, Preload, Rate};

/// Step of the central differences along the travel, m.
const H: f64 = super::step::TRAVEL_M;
/// Largest wheel travel searched for an equilibrium, m.
const SEARCH_M: f64 = 0.3;

/// A force element at the static position.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ElementState {
    pub name: String,
    /// Force along the line, N (compression positive).
    pub force_n: f64,
    /// Length, m.
    pub length_m: f64,
    /// Motion ratio −dL/ds at the static position (line shortening per wheel travel).
    pub motion_ratio: f64,
}

/// The static position of the corner on the rig and the forces there.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Equilibrium {
    /// Whether the design position is the static one (the main spring's preload was solved).
    pub at_design: bool,
    /// Wheel-centre travel from design relative to the chassis, m (positive in bump).
    pub travel_m: f64,
    /// Change of the chassis height from design (the ride height), m (positive up).
    pub ride_height_change_m: f64,
    /// Tyre load, N.
    pub tire_load_n: f64,
    /// The main spring: its force-deflection law at the spring (deflection from free length,
    /// m), free length (m) and state at equilibrium.
    pub spring_curve: Curve,
    pub spring_free_length_m: f64,
    pub spring: ElementState,
    /// Motion ratio of the main spring at design, −dL/ds (converts a wheel rate).
    pub design_motion_ratio: f64,
    /// Every separate element (URDF order).
    pub elements: Vec<ElementState>,
    /// The force the steering rack holds at the static position, N along its axis (the
    /// corner's load pushes it the other way), when the corner has a rack.
    pub rack_force_n: Option<f64>,
    /// The solved linkage at equilibrium (chassis held at design).
    #[serde(skip)]
    pub pose: Option<Pose>,
}

/// What the virtual work needs at one travel: line lengths and their rates along s, the
/// contact point's height and the gravity term, from central differences.
struct Probe<'a> {
    m: &'a Mechanism,
    g: Geometry,
    roles: Roles,
    solver: Solver,
    gravity: f64,
}

struct At {
    pose: Pose,
    /// Main spring length and dL/ds.
    spring: (f64, f64),
    /// Each element's length and dL/ds.
    elements: Vec<(f64, f64)>,
    /// dz_contact/ds and Σ m g dz_i/ds.
    dzc: f64,
    grav: f64,
    zc: f64,
}

impl Probe<'_> {
    fn line_len(&self, l: &LineElement, p: &Pose) -> f64 {
        self.roles.line_length(&self.g, p, l)
    }

    fn zc(&self, p: &Pose) -> f64 {
        contact_point(&p.spindle, &p.spin_axis, self.g.tire_radius).z
    }

    fn at(&mut self, s: f64) -> Result<At, String> {
        let up = self.solver.solve_travel(s + H)?;
        let dn = self.solver.solve_travel(s - H)?;
        let pose = self.solver.solve_travel(s)?;
        let d = |f: &dyn Fn(&Pose) -> f64| (f(&up) - f(&dn)) / (2.0 * H);
        let co = self.m.coilover.as_ref().ok_or("the URDF has no spring")?;
        let spring = (
            self.line_len(&co.line, &pose),
            d(&|p| self.line_len(&co.line, p)),
        );
        let elements = self
            .m
            .elements
            .iter()
            .map(|e| {
                (
                    self.line_len(&e.line, &pose),
                    d(&|p| self.line_len(&e.line, p)),
                )
            })
            .collect();
        let mut grav = 0.0;
        for (i, l) in self.m.links.iter().enumerate() {
            let z = |p: &Pose| {
                self.roles
                    .motion(i, &self.g, p)
                    .map_or(l.com.z, |mo| mo.apply(&l.com).z)
            };
            grav += l.mass * self.gravity * d(&z);
        }
        Ok(At {
            spring,
            elements,
            dzc: d(&|p| self.zc(p)),
            grav,
            zc: self.zc(&pose),
            pose,
        })
    }
}

/// The main spring's law at the spring: a table, or the rate (a wheel rate converted by the
/// design motion ratio).
fn spring_curve(table: &Option<Curve>, rate: Rate, mr: f64) -> Curve {
    match (table, rate) {
        (Some(t), _) => t.clone(),
        (None, Rate::AtSpring { stiffness, .. }) => Curve::Rate(stiffness),
        (None, Rate::AtWheel { stiffness, .. }) => Curve::Rate(stiffness / (mr * mr)),
    }
}

/// Force of a spring law at deflection `d` from free length: none once longer than free.
fn spring_force(c: &Curve, d: f64) -> f64 {
    if d > 0.0 {
        c.force(d)
    } else {
        0.0
    }
}

/// Solve the static equilibrium of the corner on the rig.
pub fn solve(m: &Mechanism, gravity: f64) -> Result<Equilibrium, String> {
    let g = Geometry::from_mechanism(m)?;
    let roles = Roles::find(m, &g)?;
    let co = m
        .coilover
        .as_ref()
        .ok_or("the URDF has no <wb:coilover> or <wb:spring>")?;
    let total = m.moving_mass();
    let w = total * gravity;
    let mut probe = Probe {
        m,
        solver: Solver::new(g.clone()),
        g,
        roles,
        gravity,
    };
    let a0 = probe.at(0.0)?;
    let l_design = (co.line.point1 - co.line.point2).norm();
    let mr0 = -a0.spring.1;
    let curve = spring_curve(&co.table, co.rate, mr0);
    let element_force = |k: usize, len: f64| {
        let e = &m.elements[k];
        e.force((e.line.point1 - e.line.point2).norm() - len, 0.0).0
    };
    // Generalised force along s of everything but the main spring, N.
    let others = |a: &At| {
        let mut q = w * a.dzc - a.grav;
        for (k, (len, dl)) in a.elements.iter().enumerate() {
            q += element_force(k, *len) * dl;
        }
        q
    };
    let name = if co.line.name.is_empty() {
        "spring".to_string()
    } else {
        co.line.name.clone()
    };
    let free_length = match co.preload {
        Preload::Static => {
            let f = -others(&a0) / a0.spring.1;
            let d = curve.inverse(f).filter(|_| f > 0.0).ok_or_else(|| {
                format!(
                    "spring '{name}': static equilibrium at the design position needs {f:.1} N in it, which it cannot give{}",
                    if f <= 0.0 { " (it would have to pull)" } else { "" }
                )
            })?;
            l_design + d
        }
        Preload::FreeLength(lf) => lf,
        Preload::Force(f) => {
            l_design
                + curve
                    .inverse(f)
                    .ok_or_else(|| format!("spring '{name}': preload {f} N is beyond its table"))?
        }
    };
    let residual = |a: &At| spring_force(&curve, free_length - a.spring.0) * a.spring.1 + others(a);
    // The residual falls with travel for a stable corner: search from design in the direction
    // it points, then bisect.
    let (s_star, at) = if co.preload == Preload::Static {
        (0.0, a0)
    } else {
        let r0 = residual(&a0);
        let dir = r0.signum();
        let limits = arm_limits(m, &probe.roles, &probe.g);
        let (mut lo, mut r_lo) = (0.0, r0);
        let mut step = 0.005;
        let mut hi = None;
        let mut reached = 0.0;
        while reached < SEARCH_M {
            let s = dir * (reached + step).min(SEARCH_M);
            let a = match probe.at(s) {
                Ok(a) => a,
                Err(_) => break,
            };
            if let Some((lo_lim, hi_lim, sign)) = limits {
                if !(lo_lim..=hi_lim).contains(&(sign * a.pose.theta_lower)) {
                    break;
                }
            }
            let r = residual(&a);
            if r.signum() != dir || r == 0.0 {
                hi = Some((s, r));
                break;
            }
            (lo, r_lo) = (s, r);
            reached = s.abs();
            step *= 1.5;
        }
        let Some((mut hi, mut r_hi)) = hi else {
            let f0 = spring_force(&curve, free_length - l_design);
            let need = -others(&a0) / a0.spring.1;
            return Err(format!(
                "spring '{name}' (free length {free_length:.4} m) cannot carry the corner: it gives {f0:.0} N at design where static equilibrium needs {need:.0} N, and no position within {:.0} mm of {} balances it",
                1e3 * reached.max(lo.abs()),
                if dir > 0.0 { "bump" } else { "rebound" }
            ));
        };
        // Bisection with a secant guess (Illinois), to 1e-12 m.
        for _ in 0..200 {
            if (hi - lo).abs() < 1e-12 {
                break;
            }
            let s = (lo * r_hi - hi * r_lo) / (r_hi - r_lo);
            let s = if s.is_finite() && (s - lo) * (s - hi) < 0.0 {
                s
            } else {
                0.5 * (lo + hi)
            };
            let r = residual(&probe.at(s)?);
            if r.signum() == r_lo.signum() {
                lo = s;
                r_lo = r;
                r_hi *= 0.5;
            } else {
                hi = s;
                r_hi = r;
                r_lo *= 0.5;
            }
        }
        let s = if r_lo.abs() < r_hi.abs() { lo } else { hi };
        (s, probe.at(s)?)
    };
    // A corner resting on a stop has a spring that cannot carry it.
    for (k, e) in m.elements.iter().enumerate() {
        let f = element_force(k, at.elements[k].0);
        if e.is_stop() && f != 0.0 {
            return Err(format!(
                "spring '{name}' (free length {free_length:.4} m) cannot carry the corner: at the static position ({:+.1} mm of wheel travel) stop '{}' carries {:.0} N",
                1e3 * s_star,
                e.line.name,
                f.abs()
            ));
        }
    }
    let rack_force_n = if m.rack.is_some() {
        // −Q along the rack with the wheel's travel held: Q = Σ F_e·dL_e/dx + W·dz_c/dx
        // − Σ m g·dz_i/dx, by central differences of the rack travel x.
        let q = |probe: &mut Probe, x: f64| -> Result<f64, String> {
            probe.solver.set_rack(x)?;
            let p = probe.solver.solve_travel(s_star);
            probe.solver.set_rack(0.0)?;
            let p = p?;
            let mut v = -w * probe.zc(&p);
            for (i, l) in m.links.iter().enumerate() {
                let z = probe
                    .roles
                    .motion(i, &probe.g, &p)
                    .map_or(l.com.z, |mo| mo.apply(&l.com).z);
                v += l.mass * gravity * z;
            }
            // The forces at equilibrium times the lengths here: the virtual work's sum.
            v -= spring_force(&curve, free_length - at.spring.0) * probe.line_len(&co.line, &p);
            for (k, e) in m.elements.iter().enumerate() {
                v -= element_force(k, at.elements[k].0) * probe.line_len(&e.line, &p);
            }
            Ok(v)
        };
        Some(super::step::central(
            |x| q(&mut probe, x),
            0.0,
            super::step::RACK_M,
        )?)
    } else {
        None
    };
    let a_design = probe.at(0.0)?;
    let mut eq = state(m, name, curve, free_length, mr0, s_star, at, &a_design, w);
    eq.at_design = co.preload == Preload::Static;
    eq.rack_force_n = rack_force_n;
    Ok(eq)
}

/// Every element's state at a solved travel.
#[allow(clippy::too_many_arguments)]
fn state(
    m: &Mechanism,
    name: String,
    curve: Curve,
    free_length: f64,
    mr0: f64,
    s: f64,
    at: At,
    a_design: &At,
    tire_load: f64,
) -> Equilibrium {
    let spring = ElementState {
        name,
        force_n: spring_force(&curve, free_length - at.spring.0),
        length_m: at.spring.0,
        motion_ratio: -at.spring.1,
    };
    let elements = m
        .elements
        .iter()
        .enumerate()
        .map(|(k, e)| ElementState {
            name: e.line.name.clone(),
            force_n: e
                .force(
                    (e.line.point1 - e.line.point2).norm() - at.elements[k].0,
                    0.0,
                )
                .0,
            length_m: at.elements[k].0,
            motion_ratio: -at.elements[k].1,
        })
        .collect();
    Equilibrium {
        at_design: false,
        travel_m: s,
        // The post holds the contact point where it was at design.
        ride_height_change_m: -(at.zc - a_design.zc),
        tire_load_n: tire_load,
        spring_curve: curve,
        spring_free_length_m: free_length,
        spring,
        design_motion_ratio: mr0,
        elements,
        rack_force_n: None,
        pose: Some(at.pose),
    }
}

/// The corner held at wheel travel `s` (m from design, bump positive) with the tyre carrying
/// `tire_load` N, its spring keeping the free length of its rig equilibrium `rig`: the state
/// of a corner in a car, whose load the rig did not know. Not an equilibrium of the rig.
pub fn at_travel(
    m: &Mechanism,
    gravity: f64,
    rig: &Equilibrium,
    s: f64,
    tire_load: f64,
) -> Result<Equilibrium, String> {
    let g = Geometry::from_mechanism(m)?;
    let roles = Roles::find(m, &g)?;
    let mut probe = Probe {
        m,
        solver: Solver::new(g.clone()),
        g,
        roles,
        gravity,
    };
    let at = probe.at(s)?;
    let a_design = probe.at(0.0)?;
    Ok(state(
        m,
        rig.spring.name.clone(),
        rig.spring_curve.clone(),
        rig.spring_free_length_m,
        rig.design_motion_ratio,
        s,
        at,
        &a_design,
        tire_load,
    ))
}

/// The lower arm's URDF limits (rad from design, about its joint's axis) and the sign that
/// turns the solver's lower-arm angle (about LCA_B → LCA_F) into that joint's angle.
fn arm_limits(m: &Mechanism, roles: &Roles, g: &Geometry) -> Option<(f64, f64, f64)> {
    let j = m.parent_joint(roles.lower)?;
    let (lo, hi) = j.limits?;
    Some((lo, hi, j.axis.dot(&(g.lca_f - g.lca_b)).signum()))
}
