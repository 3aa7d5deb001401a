//! The exact linearisation of a corner on its rig about its static position, in the corner's
//! own two coordinates: the chassis height z_b and the wheel-centre travel s relative to the
//! chassis (both from the static position, up and bump positive), derived by central
//! differences of the Newton kinematics (never read back from rapier).
//!
//! Kinetic energy T = ½ q̇ᵀ M q̇ with q = (z_b, s) and
//!
//!   M = [[M_t, m_c], [m_c, m_u]],  M_t the moving mass, m_c = Σ m_i dz_i/ds,
//!   m_u = Σ m_i |dr_i/ds|² + ω_iᵀ I_i ω_i (ω_i the link's rotation per unit travel),
//!
//! (a classic 2-DOF in (z_b, z_w = z_b + s) is the case m_c = m_u). The potential's Hessian,
//! with the tyre at its contact point z_b + z_c(s) (a = dz_c/ds, b = d²z_c/ds²):
//!
//!   K = [[k_t, k_t a], [k_t a, k_s + k_t a²]],
//!
//! k_s the suspension's rate at the wheel with the chassis held (every spring and engaged stop
//! through its line's motion ratio, with the preload and gravity terms and the static tyre
//! load's −F_t b: the equivalent's effective wheel rate). Damping, as the multibody applies it (the
//! tyre damper on the wheel centre's velocity, its force at the contact point):
//!
//!   C = [[c_t, c_t], [c_t a, c_t a + c_s]],  c_s = Σ c_e MR_e² (dampers at low speed).
//!
//! Road inputs enter as k_t [1, a]ᵀ r + c_t [1, a]ᵀ ṙ, an actuator along its line as
//! [0, −MR_a]ᵀ f_a (f_a extending).

use crate::model::mechanism::{Element, ElementKind, Mechanism};
use crate::reduce::equivalent::{self, Equivalent};

/// One force element of the corner at the static position, for the models that keep its own
/// law through a motion ratio frozen there.
#[derive(Debug, Clone)]
pub struct ElementAtRest {
    pub element: Element,
    /// Compression from the line's design length at the static position, m.
    pub compression_m: f64,
    /// −dL/ds at the static position.
    pub motion_ratio: f64,
    /// Force there, N (compression positive).
    pub force_n: f64,
}

/// The corner's exact linearisation about its static position (see the module's notes).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Linearised {
    /// M_t: every moving mass (chassis, arms, upright, wheel, tie rod), kg.
    pub total_mass_kg: f64,
    /// m_c = Σ m_i dz_i/ds, kg: the body–travel coupling of the kinetic energy.
    pub coupling_mass_kg: f64,
    /// m_u, kg: the kinetic energy per unit travel rate with the chassis held.
    pub unsprung_mass_kg: f64,
    /// k_s: the suspension's rate at the wheel with the chassis held (the tyre load's term
    /// −F_t·b in it), N/m.
    pub wheel_rate_n_per_m: f64,
    /// c_s: its damping at the wheel, N·s/m.
    pub wheel_damping_ns_per_m: f64,
    /// The tyre's radial stiffness and damping, N/m and N·s/m.
    pub tire_n_per_m: f64,
    pub tire_damping_ns_per_m: f64,
    /// a = dz_c/ds: the contact point's height per unit wheel-centre travel.
    pub contact_ratio: f64,
    /// b = d²z_c/ds², 1/m.
    pub contact_curvature_per_m: f64,
    /// The static tyre load F_t, N.
    pub tire_load_n: f64,
    /// The actuator's motion ratio −dL_a/ds (0 without an actuator: the multibody applies none).
    pub actuator_ratio: f64,
    /// The main spring at the spring: its motion ratio, its rate at the static deflection
    /// (N/m), its static force (N), its damper (N·s/m).
    pub spring_motion_ratio: f64,
    pub spring_rate_n_per_m: f64,
    pub spring_preload_n: f64,
    pub spring_damping_ns_per_m: f64,
    /// The static position's geometric stiffness at the wheel, N/m: what k_s holds beyond the
    /// elements' own rates (−Σ F_e d²L_e/ds² + Σ m_i g d²z_i/ds² − F_t b).
    pub geometric_rate_n_per_m: f64,
    /// The classic 2-DOF's parameters from the same kinematics.
    pub equivalent: Equivalent,
    /// Every separate element (URDF order) at the static position.
    #[serde(skip)]
    pub elements: Vec<ElementAtRest>,
    /// The main spring as an element (its law at the spring).
    #[serde(skip)]
    pub spring: ElementAtRest,
}

impl Linearised {
    /// The mass matrix [[M_t, m_c], [m_c, m_u]], kg.
    pub fn mass(&self) -> [[f64; 2]; 2] {
        [
            [self.total_mass_kg, self.coupling_mass_kg],
            [self.coupling_mass_kg, self.unsprung_mass_kg],
        ]
    }
    /// The stiffness matrix with the tyre at its contact point, N/m.
    pub fn stiffness(&self) -> [[f64; 2]; 2] {
        let (kt, a) = (self.tire_n_per_m, self.contact_ratio);
        [[kt, kt * a], [kt * a, self.wheel_rate_n_per_m + kt * a * a]]
    }
    /// The damping matrix (not symmetric: the tyre damper reads the wheel centre's
    /// velocity and pushes at the contact point), N·s/m.
    pub fn damping(&self) -> [[f64; 2]; 2] {
        let (ct, a) = (self.tire_damping_ns_per_m, self.contact_ratio);
        [[ct, ct], [ct * a, ct * a + self.wheel_damping_ns_per_m]]
    }
}

/// Linearise a corner about its static position on the rig.
pub fn linearise(m: &Mechanism, gravity: f64) -> Result<Linearised, String> {
    let eq = equivalent::equivalent(m, gravity)?;
    linearise_from(m, eq)
}

/// [`linearise`] from the corner's equivalent (its static position and the shared terms).
pub fn linearise_from(m: &Mechanism, eq: Equivalent) -> Result<Linearised, String> {
    use crate::kinematics::linkage::{contact_point, Geometry, Pose, Roles, Solver};
    let g = Geometry::from_mechanism(m)?;
    let roles = Roles::find(m, &g)?;
    let co = m.coilover.as_ref().ok_or("the URDF has no <wb:coilover>")?;
    let tire = m.tire.as_ref().ok_or("the URDF has no <wb:tire>")?;
    let h = crate::kinematics::step::TRAVEL_M;
    let s0 = eq.equilibrium.travel_m;
    let mut solver = Solver::new(g.clone());
    let (up, p0, dn) = (
        solver.solve_travel(s0 + h)?,
        solver.solve_travel(s0)?,
        solver.solve_travel(s0 - h)?,
    );
    let zc = |p: &Pose| contact_point(&p.spindle, &p.spin_axis, g.tire_radius).z;
    let a = (zc(&up) - zc(&dn)) / (2.0 * h);
    let b = (zc(&up) - 2.0 * zc(&p0) + zc(&dn)) / (h * h);
    let len = |l: &crate::model::mechanism::LineElement, p: &Pose| roles.line_length(&g, p, l);
    let line = |l: &crate::model::mechanism::LineElement| {
        let (u, c, d) = (len(l, &up), len(l, &p0), len(l, &dn));
        (c, -(u - d) / (2.0 * h), (u - 2.0 * c + d) / (h * h))
    };
    let actuator_ratio = m.actuator.as_ref().map_or(0.0, |l| line(l).1);
    let q = &eq.equilibrium;
    // The main spring as an element: its law at the spring from its free length.
    let l_design = (co.line.point1 - co.line.point2).norm();
    let spring_el = Element {
        line: co.line.clone(),
        kind: ElementKind::Spring {
            curve: q.spring_curve.clone(),
            design_deflection: q.spring_free_length_m - l_design,
        },
    };
    let (l_s, mr_s, _) = line(&co.line);
    let at_rest = |el: Element, (l, mr): (f64, f64)| {
        let c = (el.line.point1 - el.line.point2).norm() - l;
        let f = el.force(c, 0.0).0;
        ElementAtRest {
            element: el,
            compression_m: c,
            motion_ratio: mr,
            force_n: f,
        }
    };
    let spring = at_rest(spring_el, (l_s, mr_s));
    let slope = |e: &ElementAtRest| {
        let d = 1e-7;
        (e.element.force(e.compression_m + d, 0.0).0 - e.element.force(e.compression_m - d, 0.0).0)
            / (2.0 * d)
    };
    // The geometric part of k_s: what it holds beyond each element's rate through its line.
    let mut elastic = slope(&spring) * mr_s * mr_s;
    let mut elements = Vec::new();
    for e in &m.elements {
        let (l, mr, _) = line(&e.line);
        let r = at_rest(e.clone(), (l, mr));
        if !matches!(e.kind, ElementKind::Damper { .. }) {
            elastic += slope(&r) * mr * mr;
        }
        elements.push(r);
    }
    Ok(Linearised {
        total_mass_kg: eq.total_mass_kg,
        coupling_mass_kg: eq.coupling_mass_kg,
        unsprung_mass_kg: eq.unsprung_mass_kg,
        wheel_rate_n_per_m: eq.effective_wheel_rate_n_per_m,
        wheel_damping_ns_per_m: eq.wheel_damping_ns_per_m,
        tire_n_per_m: tire.stiffness,
        tire_damping_ns_per_m: tire.damping,
        contact_ratio: a,
        contact_curvature_per_m: b,
        tire_load_n: eq.tire_load_n,
        actuator_ratio,
        spring_motion_ratio: mr_s,
        spring_rate_n_per_m: slope(&spring),
        spring_preload_n: spring.force_n,
        spring_damping_ns_per_m: eq.damper_ns_per_m,
        geometric_rate_n_per_m: eq.effective_wheel_rate_n_per_m - elastic,
        equivalent: eq,
        elements,
        spring,
    })
}
