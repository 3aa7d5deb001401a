//! The equivalent 2-DOF of a double-wishbone corner: masses from the linkage's kinetic energy,
//! rates at the wheel through the motion ratios, the preload, gravity and tyre-load terms of
//! the linearised stiffness, the tyre at the wheel centre — all about a static position.

use crate::kinematics::linkage::{contact_point, Geometry, Pose, Roles, Solver};
use crate::model::mechanism::{Mechanism, Rate};

/// What the multibody needs to start in static equilibrium at the design position, and the
/// 2-DOF quarter car with equivalent parameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Equivalent {
    /// Total moving mass, kg.
    pub total_mass_kg: f64,
    /// Unsprung mass from the kinetic energy of the moving links per unit wheel-centre
    /// velocity (chassis held; a wheel's inertia about its free spin axis left out), kg.
    pub unsprung_mass_kg: f64,
    /// Σ m_i dz_i/dz_wheel, kg. The linkage's kinetic energy is ½M ż_b² + m_c ż_b q̇ + ½m_u q̇²
    /// (q the wheel's travel); a 2-DOF has m_c = m_u, so the difference is what it cannot hold.
    pub coupling_mass_kg: f64,
    /// The rest of the moving mass, M − m_u, kg.
    pub sprung_mass_kg: f64,
    /// Spring motion ratio −dL/dz_wheel at design.
    pub motion_ratio: f64,
    /// Spring rate and damping at the coilover, N/m and N·s/m.
    pub spring_rate_n_per_m: f64,
    pub damper_ns_per_m: f64,
    /// At the wheel: k·MR², c·MR².
    pub wheel_rate_n_per_m: f64,
    pub wheel_damping_ns_per_m: f64,
    /// The suspension's linearised stiffness at the wheel with the chassis held: k·MR² plus
    /// the preload and gravity terms F_s·dMR/dz + Σ m_i g d²z_i/dz² and the tyre load's
    /// −F_t·d²z_contact/dz², N/m. This, not k·MR², is what the small-amplitude dynamics see.
    /// The tyre load's term belongs here, not to the tyre: the contact point's height over the
    /// chassis is a function of the travel, so its curvature under the load acts between body
    /// and wheel (for seed 002's soft spring −79 N/m, 6 % of the rate; in the 20 kN/m tyre it
    /// was lost in series and the 2-DOF's body mode came out 2.5 % high).
    pub effective_wheel_rate_n_per_m: f64,
    /// Tyre stiffness and damping at the wheel centre: k_t·(dz_contact/dz_wheel)².
    pub tire_n_per_m: f64,
    pub tire_damping_ns_per_m: f64,
    /// Coilover force at design for static equilibrium (compression), N.
    pub spring_preload_n: f64,
    /// Static tyre load, N.
    pub tire_load_n: f64,
    /// The static position and every element's force there.
    pub equilibrium: crate::kinematics::statics::Equilibrium,
    /// What the 2-DOF holds only approximately or not at all (separate dampers linearised,
    /// stops left out), in words.
    pub notes: Vec<String>,
}

/// A link's inertia about its centre of mass in world axes at a pose turned by `rot` from
/// design, kg·m², less the part about a wheel's spin axis: a wheel spins freely on its
/// bearing (no torque about that axis), so its spin momentum stays zero and its inertia about
/// the axis takes no part in the suspension's motion (the multibody folds it out the same way).
pub fn spinless_inertia(
    m: &Mechanism,
    link: usize,
    rot: &nalgebra::Rotation3<f64>,
) -> nalgebra::Matrix3<f64> {
    let l = &m.links[link];
    let mut i = l.inertia;
    if m.tires.iter().any(|t| t.link == link) {
        if let Some(j) = m.parent_joint(link) {
            let a = j.axis.normalize();
            i -= a * a.transpose() * a.dot(&(l.inertia * a));
        }
    }
    rot.matrix() * i * rot.matrix().transpose()
}

/// Derive the equivalent parameters of a double-wishbone mechanism by central differences
/// (±0.5 mm of wheel travel) of the Newton solution and the principle of virtual work:
/// F_spring·dL/dz + F_tyre·dz_c/dz − Σ m_i g dz_i/dz = 0 with F_tyre the whole weight.
pub fn equivalent(m: &Mechanism, gravity: f64) -> Result<Equivalent, String> {
    equivalent_at(m, gravity, crate::kinematics::statics::solve(m, gravity)?)
}

/// [`equivalent`] about a given state of the corner (its travel, spring force and tyre load),
/// e.g. a corner of a car at the car's static position ([`crate::kinematics::statics::at_travel`]).
pub fn equivalent_at(
    m: &Mechanism,
    gravity: f64,
    eqm: crate::kinematics::statics::Equilibrium,
) -> Result<Equivalent, String> {
    use crate::model::mechanism::ElementKind;
    let g = Geometry::from_mechanism(m)?;
    let roles = Roles::find(m, &g)?;
    let co = m.coilover.as_ref().ok_or("the URDF has no <wb:coilover>")?;
    let tire = m.tire.as_ref().ok_or("the URDF has no <wb:tire>")?;
    let mut s = Solver::new(g.clone());
    let h = crate::kinematics::step::TRAVEL_M;
    let s0 = eqm.travel_m;
    let p_up = s.solve_travel(s0 + h)?;
    let p_dn = s.solve_travel(s0 - h)?;
    let p0 = s.solve_travel(s0)?;
    let total = m.moving_mass();
    let (mut mu, mut mc, mut grav2) = (0.0, 0.0, 0.0);
    for (i, l) in m.links.iter().enumerate() {
        let (Some(a), Some(b), Some(c)) = (
            roles.motion(i, &g, &p_up),
            roles.motion(i, &g, &p_dn),
            roles.motion(i, &g, &p0),
        ) else {
            continue;
        };
        let v = (a.apply(&l.com) - b.apply(&l.com)) / (2.0 * h);
        let dr = a.rot * b.rot.inverse();
        let w = dr.scaled_axis() / (2.0 * h);
        mu += l.mass * v.norm_squared() + w.dot(&(spinless_inertia(m, i, &c.rot) * w));
        mc += l.mass * v.z;
        let z2 = (a.apply(&l.com).z - 2.0 * c.apply(&l.com).z + b.apply(&l.com).z) / (h * h);
        grav2 += l.mass * gravity * z2;
    }
    let line_len = |e: &crate::model::mechanism::LineElement, p: &Pose| roles.line_length(&g, p, e);
    // Length, dL/ds and d²L/ds² of a line at equilibrium.
    let derivs = |e: &crate::model::mechanism::LineElement| {
        let (u, c, d) = (line_len(e, &p_up), line_len(e, &p0), line_len(e, &p_dn));
        (c, (u - d) / (2.0 * h), (u - 2.0 * c + d) / (h * h))
    };
    let (_, dl, d2l) = derivs(&co.line);
    let mr = -dl;
    let cz = |p: &Pose| contact_point(&p.spindle, &p.spin_axis, g.tire_radius).z;
    let dzc = (cz(&p_up) - cz(&p_dn)) / (2.0 * h);
    let d2zc = (cz(&p_up) - 2.0 * cz(&p0) + cz(&p_dn)) / (h * h);
    let ft = eqm.tire_load_n;
    let preload = eqm.spring.force_n;
    let deflection = eqm.spring_free_length_m - eqm.spring.length_m;
    let k = if deflection > 0.0 {
        eqm.spring_curve.slope(deflection)
    } else {
        0.0
    };
    let c = match co.rate {
        Rate::AtSpring { damping, .. } => damping,
        Rate::AtWheel { damping, .. } => damping / eqm.design_motion_ratio.powi(2),
    };
    // Second derivatives of the potential with the chassis held: spring, gravity Σ m g z_i,
    // the tyre's load through the contact point's curvature (½k_t(post − z_c)²'s second term),
    // and every further spring or engaged stop; the tyre's own rate at the wheel centre.
    let mut k_eff = k * dl * dl - preload * d2l + grav2 - ft * d2zc;
    let kt_eff = tire.stiffness * dzc * dzc;
    let (mut c_extra, mut k_extra, mut notes) = (0.0, 0.0, Vec::new());
    for e in &m.elements {
        let (len, dl_e, d2l_e) = derivs(&e.line);
        let mr_e = -dl_e;
        let l0 = (e.line.point1 - e.line.point2).norm();
        let comp = l0 - len;
        let (f_e, engaged) = e.force(comp, 0.0);
        let dfdc = (e.force(comp + 1e-7, 0.0).0 - e.force(comp - 1e-7, 0.0).0) / 2e-7;
        k_eff += dfdc * dl_e * dl_e - f_e * d2l_e;
        let name = &e.line.name;
        match &e.kind {
            ElementKind::Damper { bump, rebound } => {
                let (cb, cr) = (bump.slope(0.0), rebound.slope(0.0));
                c_extra += 0.5 * (cb + cr) * mr_e * mr_e;
                if bump != rebound || !matches!(bump, crate::model::mechanism::Curve::Rate(_)) {
                    notes.push(format!(
                        "damper '{name}' linearised at low speed: (bump {cb:.0} + rebound {cr:.0})/2 N·s/m × MR {mr_e:.3}²"
                    ));
                }
            }
            ElementKind::Spring { curve, .. } => {
                k_extra += dfdc * mr_e * mr_e;
                if matches!(curve, crate::model::mechanism::Curve::Table(_)) {
                    notes.push(format!(
                        "spring '{name}' linearised at the static position: {dfdc:.0} N/m × MR {mr_e:.3}²"
                    ));
                }
            }
            ElementKind::BumpStop { clearance, .. }
            | ElementKind::ReboundStop { clearance, .. } => {
                let what = if matches!(e.kind, ElementKind::BumpStop { .. }) {
                    ("bump", "bump")
                } else {
                    ("rebound", "rebound")
                };
                let gap = if what.0 == "bump" {
                    clearance - comp
                } else {
                    clearance + comp
                };
                notes.push(if engaged {
                    format!("{} stop '{name}' engaged at the static position ({f_e:.0} N): in the 2-DOF by its slope only", what.0)
                } else {
                    format!(
                        "{} stop '{name}' not in the 2-DOF (engages after about {:.1} mm of {}, MR {mr_e:.3})",
                        what.0,
                        1e3 * gap / mr_e.abs().max(1e-9),
                        what.1
                    )
                });
            }
        }
    }
    // Bushings, on the rigid linkage: the arms' swing twists their rubber (and a ball's
    // bushing tilts), a rate and a damping at the wheel in parallel with the spring's. Their
    // compliance in the directions the joints hold is in series with the linkage and left
    // out (its effect on the wheel rate is of the order of the spring's rate over the
    // bushings', 1e-3).
    let (mut k_bush, mut c_bush) = (0.0, 0.0);
    for b in &m.bushings {
        let defl = |p: &Pose| {
            let mo = |l: usize| {
                roles.motion(l, &g, p).map_or(
                    (nalgebra::Rotation3::identity(), nalgebra::Vector3::zeros()),
                    |x| (x.rot, x.trans),
                )
            };
            let (m1, m2) = (mo(b.link1), mo(b.link2));
            b.deflection((&m1.0, &m1.1), (&m2.0, &m2.1))
        };
        let (du, d0, dd) = (defl(&p_up), defl(&p0), defl(&p_dn));
        let kb = (b.energy(&du) - 2.0 * b.energy(&d0) + b.energy(&dd)) / (h * h);
        // Damping along each direction's rate per unit wheel travel (twist and swing, and
        // any shift a ball's bushing sees).
        let rates = |a: &crate::model::bushing::Deflection,
                     z: &crate::model::bushing::Deflection| {
            let t = |i: usize| (a.translation[i] - z.translation[i]) / (2.0 * h);
            let s = |i: usize| (a.swing[i] - z.swing[i]) / (2.0 * h);
            [
                t(1).hypot(t(2)),
                t(0),
                s(1).hypot(s(2)),
                (a.twist - z.twist) / (2.0 * h),
            ]
        };
        let r = rates(&du, &dd);
        let cb: f64 = (0..4).map(|i| b.damping[i] * r[i] * r[i]).sum();
        k_bush += kb;
        c_bush += cb;
    }
    if !m.bushings.is_empty() {
        k_eff += k_bush;
        notes.push(format!(
            "bushings at the wheel: {k_bush:.0} N/m and {c_bush:.1} N·s/m from their twist on the rigid linkage (their compliance in series with it is not in the 2-DOF)"
        ));
    }
    if matches!(co.table, Some(crate::model::mechanism::Curve::Table(_))) {
        notes.push(format!(
            "spring '{}' linearised at the static position: {k:.0} N/m at the spring",
            eqm.spring.name
        ));
    }
    Ok(Equivalent {
        total_mass_kg: total,
        unsprung_mass_kg: mu,
        coupling_mass_kg: mc,
        sprung_mass_kg: total - mu,
        motion_ratio: mr,
        spring_rate_n_per_m: k,
        damper_ns_per_m: c,
        wheel_rate_n_per_m: k * mr * mr + k_extra + k_bush,
        wheel_damping_ns_per_m: c * mr * mr + c_extra + c_bush,
        effective_wheel_rate_n_per_m: k_eff,
        tire_n_per_m: kt_eff,
        tire_damping_ns_per_m: tire.damping * dzc * dzc,
        spring_preload_n: preload,
        tire_load_n: ft,
        notes,
        equilibrium: eqm,
    })
}
