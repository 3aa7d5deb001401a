//! The steering rack a car gives a front corner that has none: the tie rod's inner ball joint
//! (the ball joint at TIEROD_C whose parent is the chassis, found by structure) moves from the
//! chassis onto a rack link that slides across the car (its y axis) on a prismatic joint at
//! TIEROD_C, as Chrono::Vehicle's rack-pinion subsystem carries its suspensions' tie rods.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::model::mechanism::*;

/// `corner` with a rack of `mass_kg` (a slender bar across the car, 0.3 m long) carrying its
/// tie rod's inner ball, marked as the corner's rack (`Mechanism::rack`), its travel limited
/// to ±80 mm.
pub fn with_rack(corner: &Mechanism, mass_kg: f64) -> Result<Mechanism, String> {
    let chassis = corner
        .rig_chassis()
        .ok_or("the corner has no chassis on a rig slide")?;
    let at = corner
        .hardpoint_at(HardpointId::TierodC)
        .ok_or("the corner has no TIEROD_C hardpoint for the rack")?;
    let inner = corner
        .joints
        .iter()
        .position(|j| j.kind == JointKind::Ball && j.parent == chassis && (j.point - at).norm() < 1e-6)
        .ok_or("no ball joint from the chassis at TIEROD_C (the tie rod's inner ball) to put on a rack")?;
    let mut m = corner.clone();
    let rack = m.links.len();
    let length = 0.3;
    let i_end = mass_kg * length * length / 12.0;
    m.links.push(Link {
        name: "rack".into(),
        mass: mass_kg,
        frame_origin: at,
        frame_rot: Rotation3::identity(),
        com: at,
        inertia: Matrix3::from_diagonal(&Vector3::new(i_end, 1e-4 * mass_kg, i_end)),
        visuals: vec![Visual {
            origin: Vector3::new(0.0, -0.5 * length, 0.0),
            rot: Rotation3::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
            shape: VisualShape::Cylinder {
                radius: 0.015,
                length,
            },
        }],
    });
    m.joints[inner].parent = rack;
    m.joints.push(Joint {
        name: "rack_slide".into(),
        kind: JointKind::Prismatic,
        parent: chassis,
        child: rack,
        point: at,
        axis: Vector3::y(),
        limits: Some((-0.08, 0.08)),
    });
    m.rack = Some(m.joints.len() - 1);
    // The rack comes after the rig the loader added: the rig is no longer the last link and
    // joint (`Mechanism::written`), and this corner is the car's template, not a file's.
    m.loader_rig = false;
    Ok(m)
}
