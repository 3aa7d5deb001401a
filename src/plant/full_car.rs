//! The 7-DOF full car: body heave Z (m, up), pitch θ and roll φ (rad, ISO 8855: θ about +Y,
//! nose down; φ about +X, left side up) and four wheel heights. A body corner at (x, y) from
//! the CG is at height Z − x·θ + y·φ. Each corner has a spring-damper and an actuator to its
//! wheel, each wheel a tyre to the road; anti-roll bars act on the left-right difference of
//! the suspension deflections with a rate K_arb/t² (N/m) for a bar of K_arb N·m/rad.
//!
//!   M Z̈ = Σ F_i − M g,   I_yy θ̈ = −Σ x_i F_i,   I_xx φ̈ = Σ y_i F_i,
//!   m_i z̈_i = −F_i + k_t (z_ri − z_i) + c_t (ż_ri − ż_i) − m_i g,
//! with F_i = k_i (z_i − z_bi) + c_i (ż_i − ż_bi) + f_ai upward on the body. A longitudinal
//! acceleration a_x and a lateral a_y (m/s², ISO 8855: forward, left) load the body through
//! its CG height h as pitch and roll moments −M h a_x and +M h a_y (braking pitches nose down,
//! a left turn rolls left side up); the unsprung masses' share goes straight to the road.

use std::sync::Arc;

use super::linear::{boxed, Description};
use super::lumped::{Actuator, Bottom, Element, ForcePart, Network};
use super::{Integrator, Plant};
use crate::model::params::FullCar;
use crate::road::{Shape, Side, WheelSite};

/// Corner names in the order of the wheels.
pub use crate::model::car::CORNERS;

/// Build the 7-DOF; `accel` is the longitudinal and the lateral acceleration in time.
pub fn build(
    p: &FullCar,
    accel: [Shape; 2],
    integrator: Integrator,
) -> Result<Box<dyn Plant>, String> {
    let g = p.gravity_mps2;
    let nd = 7;
    let unit = |i: usize| {
        let mut r = vec![0.0; nd];
        r[i] = 1.0;
        r
    };
    let (a, b) = (p.front_axle_m, p.rear_axle_m);
    let geo = [
        (a, 0.5 * p.front_track_m, Side::Left),
        (a, -0.5 * p.front_track_m, Side::Right),
        (-b, 0.5 * p.rear_track_m, Side::Left),
        (-b, -0.5 * p.rear_track_m, Side::Right),
    ];
    let corner_row = |i: usize| {
        let (x, y, _) = geo[i];
        let mut r = vec![0.0; nd];
        r[0] = 1.0;
        r[1] = -x;
        r[2] = y;
        r
    };
    let mut dofs = vec![
        ("body_z".to_string(), p.body_mass_kg),
        ("pitch".to_string(), p.pitch_inertia_kgm2),
        ("roll".to_string(), p.roll_inertia_kgm2),
    ];
    let mut gravity = vec![-p.body_mass_kg * g, 0.0, 0.0];
    let mut elements = Vec::new();
    let mut actuators = Vec::new();
    for (i, c) in CORNERS.iter().enumerate() {
        let front = i < 2;
        let mu = if front {
            p.front_unsprung_mass_kg
        } else {
            p.rear_unsprung_mass_kg
        };
        dofs.push((format!("{c}_wheel_z"), mu));
        gravity.push(-mu * g);
        elements.push(Element {
            name: format!("{c}_spring"),
            k: if front {
                p.front_spring_n_per_m
            } else {
                p.rear_spring_n_per_m
            },
            c: if front {
                p.front_damper_ns_per_m
            } else {
                p.rear_damper_ns_per_m
            },
            top: corner_row(i),
            bottom: Bottom::Dofs(unit(3 + i)),
        });
        actuators.push(Actuator {
            name: c.to_string(),
            top: corner_row(i),
            bottom: unit(3 + i),
        });
    }
    for (i, c) in CORNERS.iter().enumerate() {
        elements.push(Element {
            name: format!("{c}_tire"),
            k: if i < 2 {
                p.front_tire_n_per_m
            } else {
                p.rear_tire_n_per_m
            },
            c: p.tire_damping_ns_per_m,
            top: unit(3 + i),
            bottom: Bottom::Road(i),
        });
    }
    let defl = |i: usize| {
        let mut r = corner_row(i);
        r[3 + i] -= 1.0;
        r
    };
    for (name, karb, t, l, r) in [
        (
            "front_arb",
            p.front_antiroll_nm_per_rad,
            p.front_track_m,
            0,
            1,
        ),
        ("rear_arb", p.rear_antiroll_nm_per_rad, p.rear_track_m, 2, 3),
    ] {
        if karb > 0.0 {
            elements.push(Element {
                name: name.into(),
                k: karb / (t * t),
                c: 0.0,
                top: defl(l),
                bottom: Bottom::Dofs(defl(r)),
            });
        }
    }
    if let Some(h_ra) = p.roll_axis_height_m {
        // The body's weight over its roll axis: a negative roll stiffness.
        elements.push(Element {
            name: "roll_gravity".into(),
            k: -p.body_mass_kg * g * (p.cg_height_m - h_ra),
            c: 0.0,
            top: unit(2),
            bottom: Bottom::Dofs(vec![0.0; nd]),
        });
    }
    let net = Network {
        dofs,
        gravity,
        elements,
        actuators,
        n_wheels: 4,
        extras: vec![
            ("pitch_moment".into(), unit(1)),
            ("roll_moment".into(), unit(2)),
        ],
    };
    let mut l = net.assemble()?;
    l.out_position("body_z_m", &unit(0));
    l.out_velocity("body_vz_mps", &unit(0));
    l.out_acceleration("body_az_mps2", &unit(0));
    l.out_position("pitch_rad", &unit(1));
    l.out_velocity("pitch_rate_radps", &unit(1));
    l.out_acceleration("pitch_acc_radps2", &unit(1));
    l.out_position("roll_rad", &unit(2));
    l.out_velocity("roll_rate_radps", &unit(2));
    l.out_acceleration("roll_acc_radps2", &unit(2));
    for (i, c) in CORNERS.iter().enumerate() {
        l.out_road(&format!("{c}_road_z_m"), i);
        l.out_position(&format!("{c}_body_z_m"), &corner_row(i));
        l.out_velocity(&format!("{c}_body_vz_mps"), &corner_row(i));
        l.out_acceleration(&format!("{c}_body_az_mps2"), &corner_row(i));
        l.out_position(&format!("{c}_wheel_z_m"), &unit(3 + i));
        l.out_position(&format!("{c}_susp_defl_m"), &defl(i));
        l.out_force(&format!("{c}_spring_force_n"), i, ForcePart::Spring);
        l.out_force(&format!("{c}_tire_force_n"), 4 + i, ForcePart::Total);
        l.out_actuator(&format!("{c}_actuator_force_n"), i);
    }
    let mut statics = Vec::new();
    for (i, el) in net.elements.iter().enumerate().take(8) {
        let (d, f) = l.static_element(i);
        statics.push((format!("{}_deflection_m", el.name), d));
        statics.push((format!("{}_force_n", el.name), f));
    }
    statics.push(("pitch_rad".into(), l.q_eq[1]));
    let lumped = l.clone();
    let desc = Description {
        kind: "full_car".into(),
        dof_names: net.dofs.iter().map(|d| d.0.clone()).collect(),
        masses: net.dofs.iter().map(|d| d.1).collect(),
        wheel_sites: geo
            .iter()
            .map(|&(x, _, side)| WheelSite { x_m: x - a, side })
            .collect(),
        actuators: CORNERS.iter().map(|c| c.to_string()).collect(),
        extras: {
            let [ax, ay] = accel;
            let arm = p.body_mass_kg * p.cg_height_m;
            vec![(ax, -arm), (ay, arm)]
        },
        statics,
        energy: Some(Arc::new(move |x, r| lumped.energy(x, r))),
    };
    boxed(desc, l.sys, integrator)
}
