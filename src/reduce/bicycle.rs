//! What a car implies for its single-track model, but for its tyres: its mass and yaw
//! inertia (from the assembled URDF's links at design, about the CG's vertical), where its CG
//! sits between the axles (the static loads), each axle's static load per wheel, and for the
//! model with roll: the sprung mass, its height over the roll axis and roll inertia, the roll
//! stiffness and damping of the 7-DOF derived from the same car
//! ([`crate::reduce::car_equivalent`]: wheel rates, anti-roll bars, tyres in series), and each
//! axle's roll steer and inclination per roll from its corner's kinematics
//! ([`crate::kinematics::steering`]): a roll φ (left side up) moves the left wheel by
//! −(t/2)·f·φ and the right by +(t/2)·f·φ, f the suspension's share of the roll (the rest is
//! the tyres'), which turns both wheels by −(t/2)·f·(dδ/ds)·φ and leans both (ISO) by
//! (1 + (t/2)·f·dc/ds)·φ.

use crate::model::car::{CarSpec, Placement};
use crate::model::mechanism::Mechanism;

/// The car's side of its single-track model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BicycleGeometry {
    pub mass_kg: f64,
    pub yaw_inertia_kgm2: f64,
    /// CG to the front and rear axles (between the static contact patches), m.
    pub front_axle_m: f64,
    pub rear_axle_m: f64,
    /// Static load per wheel on each axle, N.
    pub front_wheel_load_n: f64,
    pub rear_wheel_load_n: f64,
    /// The sprung mass (kg), its CG over the roll axis (m), its roll inertia (kg·m²).
    pub sprung_mass_kg: f64,
    pub roll_arm_m: f64,
    pub roll_inertia_kgm2: f64,
    pub roll_stiffness_nm_per_rad: f64,
    pub roll_damping_nms_per_rad: f64,
    /// Each axle's steer angle and ISO inclination per roll angle (rad/rad).
    pub front_roll_steer: f64,
    pub rear_roll_steer: f64,
    pub front_roll_inclination: f64,
    pub rear_roll_inclination: f64,
    /// Each axle's left wheel's static toe-in and camber (top out positive), rad (the right
    /// wheel mirrors it).
    pub front_static_toe_rad: f64,
    pub rear_static_toe_rad: f64,
    pub front_static_camber_rad: f64,
    pub rear_static_camber_rad: f64,
}

/// Derive the car's side of its single-track model.
pub fn derive(
    spec: &CarSpec,
    front: &Mechanism,
    rear: &Mechanism,
    gravity: f64,
) -> Result<BicycleGeometry, String> {
    let st = crate::kinematics::car::statics(spec, front, rear, gravity)?;
    let car = crate::kinematics::car::assemble(spec, front, rear)?;
    let eq = crate::reduce::car_equivalent::derive(spec, front, rear, gravity)?;
    let fc = &eq.full_car;
    let cg = st.cg_m;
    let yaw_inertia = car
        .links
        .iter()
        .map(|l| {
            let (dx, dy) = (l.com.x - cg[0], l.com.y - cg[1]);
            l.inertia[(2, 2)] + l.mass * (dx * dx + dy * dy)
        })
        .sum();
    let axle_x = |a: usize| 0.5 * (st.contact_m[2 * a][0] + st.contact_m[2 * a + 1][0]);
    let roll_axis = fc
        .roll_axis_height_m
        .ok_or("the car has no roll axis (parallel arms in front view)")?;
    // Roll stiffness per axle: the wheel rates' ½k·t² and the bar's, in series with the
    // tyres' ½k_t·t²; f the suspension's share of the roll.
    let axle = |k_w: f64, k_arb: f64, k_t: f64, t: f64| {
        let (ks, kt) = (0.5 * k_w * t * t + k_arb, 0.5 * k_t * t * t);
        (ks * kt / (ks + kt), kt / (ks + kt))
    };
    let (kf, ff) = axle(
        fc.front_spring_n_per_m,
        fc.front_antiroll_nm_per_rad,
        fc.front_tire_n_per_m,
        fc.front_track_m,
    );
    let (kr, fr) = axle(
        fc.rear_spring_n_per_m,
        fc.rear_antiroll_nm_per_rad,
        fc.rear_tire_n_per_m,
        fc.rear_track_m,
    );
    let (mut slopes, mut stat) = (Vec::new(), Vec::new());
    for k in [0, 2] {
        let pl = Placement::of(spec, front, rear, k)?;
        let mut a = crate::kinematics::steering::CornerAngles::new(pl.template)?;
        slopes.push(a.slopes(st.travel_m[k], false)?);
        stat.push(a.at(0.0, st.travel_m[k])?);
    }
    let steer = |s: &crate::kinematics::steering::AngleSlopes, t: f64, f: f64| {
        -0.5 * t * f * s.steer_per_travel
    };
    let lean = |s: &crate::kinematics::steering::AngleSlopes, t: f64, f: f64| {
        1.0 + 0.5 * t * f * s.camber_per_travel
    };
    Ok(BicycleGeometry {
        mass_kg: st.mass_kg,
        yaw_inertia_kgm2: yaw_inertia,
        front_axle_m: axle_x(0) - cg[0],
        rear_axle_m: cg[0] - axle_x(1),
        front_wheel_load_n: 0.5 * (st.tire_load_n[0] + st.tire_load_n[1]),
        rear_wheel_load_n: 0.5 * (st.tire_load_n[2] + st.tire_load_n[3]),
        sprung_mass_kg: fc.body_mass_kg,
        roll_arm_m: fc.cg_height_m - roll_axis,
        roll_inertia_kgm2: fc.roll_inertia_kgm2,
        roll_stiffness_nm_per_rad: kf + kr,
        roll_damping_nms_per_rad: 0.5 * fc.front_damper_ns_per_m * fc.front_track_m.powi(2)
            + 0.5 * fc.rear_damper_ns_per_m * fc.rear_track_m.powi(2),
        front_roll_steer: steer(&slopes[0], fc.front_track_m, ff),
        rear_roll_steer: steer(&slopes[1], fc.rear_track_m, fr),
        front_roll_inclination: lean(&slopes[0], fc.front_track_m, ff),
        rear_roll_inclination: lean(&slopes[1], fc.rear_track_m, fr),
        front_static_toe_rad: -stat[0].0,
        rear_static_toe_rad: -stat[1].0,
        front_static_camber_rad: stat[0].1,
        rear_static_camber_rad: stat[1].1,
    })
}
