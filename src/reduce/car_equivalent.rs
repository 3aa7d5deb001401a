//! The 7-DOF full car derived from a multibody car, for holding the two against each other.
//!
//! Each corner is linearised where it sits in the car (its travel and tyre load from
//! [`crate::kinematics::car::statics`], its spring keeping the free length of its rig), by the
//! corner's own derivation ([`crate::reduce::equivalent::equivalent_at`]): unsprung mass from the kinetic
//! energy per unit wheel-centre velocity, the effective wheel rate with the preload, gravity
//! and tyre-load terms, the damping through the motion ratio, the tyre's rate at the wheel
//! centre. The
//! sprung body is what is left: its mass the car's less the four unsprung masses, its centre
//! of gravity the car's less the unsprung masses at the wheel centres, its inertia the car
//! locked rigid less the unsprung masses' vertical motion (the wheels ride with the body fore,
//! aft and sideways; the 7-DOF's wheels move only up and down). Each anti-roll bar is its drop-link rate through the drop link's
//! motion ratio, at the wheel, times the track squared.

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::linkage::{Geometry, Roles, Solver};
use crate::model::car::{CarSpec, Placement, CORNERS};
use crate::model::mechanism::Mechanism;
use crate::model::params::FullCar;
use crate::reduce::equivalent::Equivalent;

/// A 7-DOF full car derived from a multibody car, with what it rests on.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CarEquivalent {
    pub full_car: FullCar,
    /// Each corner's equivalent at the car's static position (fl, fr, rl, rr).
    pub corners: Vec<Equivalent>,
    /// Anti-roll bar rate at the wheel, front and rear, N/m (of left-right travel difference).
    pub antiroll_wheel_rate_n_per_m: [f64; 2],
    /// Anti-roll bar drop-link motion ratio (drop-link rise per wheel travel), front and rear.
    pub antiroll_motion_ratio: [f64; 2],
    /// The sprung body's centre of gravity at design (car frame, m).
    pub sprung_cg_m: [f64; 3],
    /// The whole car's mass, kg.
    pub total_mass_kg: f64,
    /// What the 7-DOF holds only approximately or not at all, in words.
    pub notes: Vec<String>,
}

fn mean(a: f64, b: f64) -> f64 {
    0.5 * (a + b)
}

/// Derive the 7-DOF of a car from its description and its front and rear left corners.
pub fn derive(
    spec: &CarSpec,
    front: &Mechanism,
    rear: &Mechanism,
    gravity: f64,
) -> Result<CarEquivalent, String> {
    let st = crate::kinematics::car::statics(spec, front, rear, gravity)?;
    let car = crate::kinematics::car::assemble(spec, front, rear)?;
    let mut corners = Vec::new();
    let mut arb_mr = [0.0; 4];
    // Each corner's roll centre above the ground at the static position, m.
    let mut roll_centre = [f64::NAN; 4];
    let mut notes = Vec::new();
    for (k, name) in CORNERS.iter().enumerate() {
        let pl = Placement::of(spec, front, rear, k)?;
        let m = pl.template;
        let rig = crate::kinematics::statics::solve(m, gravity)?;
        let here = crate::kinematics::statics::at_travel(
            m,
            gravity,
            &rig,
            st.travel_m[k],
            st.tire_load_n[k],
        )?;
        let eq = crate::reduce::equivalent::equivalent_at(m, gravity, here)
            .map_err(|e| format!("{name}: {e}"))?;
        {
            let g = Geometry::from_mechanism(m)?;
            let p = Solver::new(g.clone()).solve_travel(st.travel_m[k])?;
            let c = crate::kinematics::linkage::Construction::at(&g, &p);
            if let Some(rc) = c.roll_centre {
                roll_centre[k] = rc.z - c.contact.z + st.contact_m[k][2];
            }
        }
        if let Some(q) = pl.antiroll_hardpoint().and_then(|at| m.hardpoint(at)) {
            let g = Geometry::from_mechanism(m)?;
            let roles = Roles::find(m, &g)?;
            let mut s = Solver::new(g.clone());
            let h = crate::kinematics::step::TRAVEL_M;
            let mut rise = |x: f64| -> Result<f64, String> {
                let p = s.solve_travel(x)?;
                Ok(roles
                    .motion(roles.lower, &g, &p)
                    .map_or(q.z, |mo| mo.apply(&q).z))
            };
            arb_mr[k] = (rise(st.travel_m[k] + h)? - rise(st.travel_m[k] - h)?) / (2.0 * h);
        }
        corners.push(eq);
    }
    // The car locked rigid, less the unsprung masses at the contact patches.
    let total: f64 = car.links.iter().map(|l| l.mass).sum();
    let m_u: Vec<f64> = corners.iter().map(|e| e.unsprung_mass_kg).collect();
    let patch: Vec<Vector3<f64>> = st.contact_m.iter().map(|c| Vector3::from(*c)).collect();
    let m_s = total - m_u.iter().sum::<f64>();
    let moment: Vector3<f64> = car.links.iter().map(|l| l.mass * l.com).sum();
    // The unsprung masses sit at the wheel centres (their centres of mass in the 7-DOF's
    // sense); their forces act at the patches.
    if car.tires.len() != 4 {
        return Err(format!(
            "a car has four tyres, this one {}",
            car.tires.len()
        ));
    }
    let centre: Vec<Vector3<f64>> = car.tires.iter().map(|t| car.links[t.link].com).collect();
    let cg = (moment - (0..4).map(|k| m_u[k] * centre[k]).sum::<Vector3<f64>>()) / m_s;
    // The body turns about the car's centre of gravity in height (the patches slide freely,
    // so the car keeps its horizontal momentum) and about the sprung CG in plan. The wheels
    // ride with the body fore-aft and sideways; the 7-DOF's wheel coordinates take only
    // their vertical motion, so only that part of their inertia leaves the body's.
    let about = Vector3::new(cg.x, cg.y, moment.z / total);
    let shift =
        |m: f64, r: Vector3<f64>| m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    let mut inertia: Matrix3<f64> = car
        .links
        .iter()
        .map(|l| l.inertia + shift(l.mass, l.com - about))
        .sum();
    for k in 0..4 {
        let r = patch[k] - about;
        inertia -= shift(m_u[k], Vector3::new(r.x, r.y, 0.0));
    }
    let track = [patch[0].y - patch[1].y, patch[2].y - patch[3].y];
    let arb_rate = |axle: usize, a: &Option<crate::model::car::AntiRollSpec>| -> f64 {
        a.as_ref().map_or(0.0, |a| {
            let k = a.rate_nm_per_rad / (a.lever_m * a.lever_m);
            k * arb_mr[2 * axle] * arb_mr[2 * axle + 1]
        })
    };
    let arb_w = [
        arb_rate(0, &spec.front_antiroll),
        arb_rate(1, &spec.rear_antiroll),
    ];
    let axle =
        |f: &dyn Fn(&Equivalent) -> f64, a: usize| mean(f(&corners[2 * a]), f(&corners[2 * a + 1]));
    for a in 0..2 {
        let (l, r) = (&corners[2 * a], &corners[2 * a + 1]);
        let d = (l.effective_wheel_rate_n_per_m - r.effective_wheel_rate_n_per_m).abs();
        if d > 1e-6 * l.effective_wheel_rate_n_per_m.abs() {
            notes.push(format!(
                "{} axle: left and right wheel rates differ by {d:.1} N/m; the 7-DOF takes their mean",
                ["front", "rear"][a]
            ));
        }
    }
    let ground = mean(patch[0].z, patch[2].z);
    let (a_s, b_s) = (
        mean(patch[0].x, patch[1].x) - cg.x,
        cg.x - mean(patch[2].x, patch[3].x),
    );
    let (h_f, h_r) = (
        mean(roll_centre[0], roll_centre[1]),
        mean(roll_centre[2], roll_centre[3]),
    );
    let roll_axis = h_f + (h_r - h_f) * a_s / (a_s + b_s);
    let roll_axis_height_m = if roll_axis.is_finite() {
        notes.push(format!(
            "roll axis {:.1} mm above the ground under the body's centre of gravity (roll centres {:.1} front, {:.1} mm rear): the weight's roll moment is in the 7-DOF, the lateral forces through it (jacking) are not",
            1e3 * roll_axis,
            1e3 * h_f,
            1e3 * h_r
        ));
        Some(roll_axis)
    } else {
        notes.push(
            "no roll centre (parallel arms in front view): the weight's roll moment is left out"
                .into(),
        );
        None
    };
    let full_car = FullCar {
        body_mass_kg: m_s,
        roll_inertia_kgm2: inertia[(0, 0)],
        pitch_inertia_kgm2: inertia[(1, 1)],
        front_axle_m: a_s,
        rear_axle_m: b_s,
        front_track_m: track[0],
        rear_track_m: track[1],
        front_spring_n_per_m: axle(&|e| e.effective_wheel_rate_n_per_m, 0),
        rear_spring_n_per_m: axle(&|e| e.effective_wheel_rate_n_per_m, 1),
        front_damper_ns_per_m: axle(&|e| e.wheel_damping_ns_per_m, 0),
        rear_damper_ns_per_m: axle(&|e| e.wheel_damping_ns_per_m, 1),
        front_unsprung_mass_kg: axle(&|e| e.unsprung_mass_kg, 0),
        rear_unsprung_mass_kg: axle(&|e| e.unsprung_mass_kg, 1),
        front_tire_n_per_m: axle(&|e| e.tire_n_per_m, 0),
        rear_tire_n_per_m: axle(&|e| e.tire_n_per_m, 1),
        tire_damping_ns_per_m: mean(
            axle(&|e| e.tire_damping_ns_per_m, 0),
            axle(&|e| e.tire_damping_ns_per_m, 1),
        ),
        front_antiroll_nm_per_rad: arb_w[0] * track[0] * track[0],
        rear_antiroll_nm_per_rad: arb_w[1] * track[1] * track[1],
        cg_height_m: cg.z - ground,
        roll_axis_height_m,
        gravity_mps2: gravity,
    };
    let coupling = corners
        .iter()
        .map(|e| (e.coupling_mass_kg - e.unsprung_mass_kg).abs())
        .fold(0.0, f64::max);
    notes.push(format!(
        "each corner's kinetic coupling with the body (up to {coupling:.2} kg off its unsprung mass) is not in the 7-DOF"
    ));
    notes.push(format!(
        "the body's products of inertia (roll-yaw {:.1}, pitch-roll {:.1} kg·m²) are left out",
        inertia[(0, 2)],
        inertia[(0, 1)]
    ));
    notes.push(
        "wheels move only vertically under the body's corners: no roll centre, jacking, anti-dive, track or camber change"
            .into(),
    );
    if [front, rear]
        .iter()
        .any(|m| crate::reduce::wheel_map::is_nonlinear(m))
    {
        notes.push(
            "stops, tables and bump/rebound dampers linearised at the static position".into(),
        );
    }
    for e in &corners {
        for n in &e.notes {
            if !notes.contains(n) {
                notes.push(n.clone());
            }
        }
    }
    Ok(CarEquivalent {
        full_car,
        corners,
        antiroll_wheel_rate_n_per_m: arb_w,
        antiroll_motion_ratio: [mean(arb_mr[0], arb_mr[1]), mean(arb_mr[2], arb_mr[3])],
        sprung_cg_m: [cg.x, cg.y, cg.z],
        total_mass_kg: total,
        notes,
    })
}
