//! The 2-DOF quarter car. Free-body diagram, z up from the free-length position:
//!
//!   m_b z̈_b = k (z_w − z_b) + c (ż_w − ż_b) + f_a − m_b g
//!   m_w z̈_w = −k (z_w − z_b) − c (ż_w − ż_b) − f_a + k_t (z_r − z_w) + c_t (ż_r − ż_w) − m_w g
//!
//! f_a is the actuator force, positive pushing the masses apart. Signals are reported from the
//! static equilibrium; forces are totals (static preload included), positive in compression.

use std::sync::Arc;

use super::linear::{boxed, Description};
use super::lumped::{Actuator, Bottom, Element, ForcePart, Network};
use super::{Integrator, Plant};
use crate::model::params::QuarterCar;
use crate::road::{Side, WheelSite};

/// Build the network of a quarter car: coordinates [z_b, z_w].
pub fn network(p: &QuarterCar) -> Network {
    let g = p.gravity_mps2;
    Network {
        dofs: vec![
            ("body_z".into(), p.sprung_mass_kg),
            ("wheel_z".into(), p.unsprung_mass_kg),
        ],
        gravity: vec![-p.sprung_mass_kg * g, -p.unsprung_mass_kg * g],
        elements: vec![
            Element {
                name: "spring".into(),
                k: p.spring_n_per_m,
                c: p.damper_ns_per_m,
                top: vec![1.0, 0.0],
                bottom: Bottom::Dofs(vec![0.0, 1.0]),
            },
            Element {
                name: "tire".into(),
                k: p.tire_n_per_m,
                c: p.tire_damping_ns_per_m,
                top: vec![0.0, 1.0],
                bottom: Bottom::Road(0),
            },
        ],
        actuators: vec![Actuator {
            name: "actuator".into(),
            top: vec![p.actuator_ratio, 0.0],
            bottom: vec![0.0, p.actuator_ratio],
        }],
        n_wheels: 1,
        extras: vec![],
    }
}

/// The quarter car as a plant.
pub fn build(p: &QuarterCar, integrator: Integrator) -> Result<Box<dyn Plant>, String> {
    if super::quarter_car_nl::is_nonlinear(p) {
        if integrator != Integrator::Rk4 {
            return Err("the quarter car with tables or stops integrates by RK4: set sim.integrator = \"rk4\"".into());
        }
        return Ok(Box::new(super::quarter_car_nl::NonlinearQuarterCar::new(p)));
    }
    let net = network(p);
    let mut l = net.assemble()?;
    let (b, w) = ([1.0, 0.0], [0.0, 1.0]);
    l.out_road("road_z_m", 0);
    l.out_position("body_z_m", &b);
    l.out_velocity("body_vz_mps", &b);
    l.out_acceleration("body_az_mps2", &b);
    l.out_position("wheel_z_m", &w);
    l.out_velocity("wheel_vz_mps", &w);
    l.out_acceleration("wheel_az_mps2", &w);
    l.out_position("susp_defl_m", &[1.0, -1.0]);
    l.out_force("tire_force_n", 1, ForcePart::Total);
    l.out_force("spring_force_n", 0, ForcePart::Spring);
    l.out_force("damper_force_n", 0, ForcePart::Damper);
    l.out_actuator("actuator_force_n", 0);
    let (sd, sf) = l.static_element(0);
    let (td, tf) = l.static_element(1);
    let statics = vec![
        ("spring_deflection_m".into(), sd),
        ("spring_force_n".into(), sf),
        ("tire_deflection_m".into(), td),
        ("tire_force_n".into(), tf),
    ];
    let lumped = l.clone();
    let desc = Description {
        kind: "quarter_car".into(),
        dof_names: net.dofs.iter().map(|d| d.0.clone()).collect(),
        masses: net.dofs.iter().map(|d| d.1).collect(),
        wheel_sites: vec![WheelSite {
            x_m: 0.0,
            side: Side::Centre,
        }],
        actuators: vec!["actuator".into()],
        extras: vec![],
        statics,
        energy: Some(Arc::new(move |x, r| lumped.energy(x, r))),
    };
    boxed(desc, l.sys, integrator)
}
