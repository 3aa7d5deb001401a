//! The corner's exact linearisation as a plant ([`crate::reduce::linearised`]): a quarter car
//! in the corner's own coordinates q = (z_b, s) — chassis height and wheel-centre travel from
//! the static position — with the linkage's full mass matrix, its rates and damping through
//! the motion ratios and the tyre at its contact point:
//!
//!   M q̈ + C q̇ + K q = k_t [1, a]ᵀ r + c_t [1, a]ᵀ ṙ + [0, −MR_a]ᵀ f_a.
//!
//! [`Effects`] take the multibody's effects out one at a time (the rungs of `compare
//! --explain`): the tyre at the wheel centre with the classic 2-DOF's rate, and m_c = m_u,
//! give the classic 2-DOF exactly; the element laws, stops and tyre lift-off put the
//! nonlinear characteristics back on the frozen kinematics ([`frozen_corner`]).
//! Signals as the multibody's where it has them (spring and damper forces at the spring),
//! displacements from the static position, forces totals (static preload included).

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix2};

use super::linear::{boxed, Description, LinearSystem, OutputRow};
use super::{Integrator, Plant};
use crate::reduce::linearised::Linearised;
use crate::road::{Side, WheelSite};

pub mod frozen_corner;

/// Which of the multibody's effects a lumped corner keeps. The exact linearisation keeps the
/// contact point and the coupling mass; the classic 2-DOF keeps neither.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Effects {
    /// The tyre at its contact point (its height z_b + a·s, its damper on the wheel centre's
    /// rate); else at the wheel centre with the classic 2-DOF's rate k_t a² and damping
    /// c_t a².
    pub contact_point: bool,
    /// The kinetic coupling m_c; else m_c = m_u (the classic 2-DOF's kinetic energy).
    pub coupling_mass: bool,
    /// Each spring and damper by its own law (tables, bump against rebound) through its
    /// line's motion ratio frozen at the static position; else by its slope there.
    pub element_laws: bool,
    /// The stops through their lines' frozen motion ratios; else left out.
    pub stops: bool,
    /// The tyre leaves the road (its force never pulls); else it pulls.
    pub tyre_lift_off: bool,
}

impl Effects {
    /// The exact linearisation.
    pub const LINEAR: Effects = Effects {
        contact_point: true,
        coupling_mass: true,
        element_laws: false,
        stops: false,
        tyre_lift_off: false,
    };
    /// The classic 2-DOF.
    pub const CLASSIC: Effects = Effects {
        contact_point: false,
        coupling_mass: false,
        element_laws: false,
        stops: false,
        tyre_lift_off: false,
    };
    /// Everything the frozen kinematics can hold.
    pub const FROZEN: Effects = Effects {
        contact_point: true,
        coupling_mass: true,
        element_laws: true,
        stops: true,
        tyre_lift_off: true,
    };

    /// Whether the model is nonlinear (stepped by RK4 on [`frozen_corner`]).
    pub fn nonlinear(&self) -> bool {
        self.element_laws || self.stops || self.tyre_lift_off
    }
}

/// The signals of a lumped corner.
pub const SIGNALS: [&str; 12] = [
    "road_z_m",
    "body_z_m",
    "body_vz_mps",
    "body_az_mps2",
    "wheel_z_m",
    "wheel_vz_mps",
    "wheel_az_mps2",
    "susp_defl_m",
    "tire_force_n",
    "spring_force_n",
    "damper_force_n",
    "actuator_force_n",
];

/// The matrices of a corner with `fx`'s linear effects, in q = (z_b, s): mass, stiffness,
/// damping, and the tyre's generalised direction for its force, its deflection and its rate
/// (the contact point: [1, a]; the wheel centre: [1, 1]), with the tyre's rate and damping.
#[derive(Debug, Clone)]
pub struct Matrices {
    pub m: Matrix2<f64>,
    pub k: Matrix2<f64>,
    pub c: Matrix2<f64>,
    /// The tyre force's generalised direction J_f, and the rows its deflection and its rate
    /// read (z_b + a s, ż_b + ṡ at the contact point; z_b + s at the wheel centre).
    pub tyre_force_dir: [f64; 2],
    pub tyre_height_row: [f64; 2],
    pub tyre_rate_row: [f64; 2],
    pub tyre_k: f64,
    pub tyre_c: f64,
    /// The suspension's own rate and damping at the wheel (k_s, c_s), N/m and N·s/m.
    pub wheel_k: f64,
    pub wheel_c: f64,
}

impl Matrices {
    pub fn of(l: &Linearised, fx: Effects) -> Matrices {
        let mc = if fx.coupling_mass {
            l.coupling_mass_kg
        } else {
            l.unsprung_mass_kg
        };
        let m = Matrix2::new(l.total_mass_kg, mc, mc, l.unsprung_mass_kg);
        let (tyre_k, tyre_c, a) = if fx.contact_point {
            (l.tire_n_per_m, l.tire_damping_ns_per_m, l.contact_ratio)
        } else {
            let e = &l.equivalent;
            (e.tire_n_per_m, e.tire_damping_ns_per_m, 1.0)
        };
        let (ks, cs) = (l.wheel_rate_n_per_m, l.wheel_damping_ns_per_m);
        let dir = [1.0, a];
        let height = [1.0, a];
        let rate = [1.0, 1.0];
        let k = Matrix2::new(
            tyre_k * dir[0] * height[0],
            tyre_k * dir[0] * height[1],
            tyre_k * dir[1] * height[0],
            tyre_k * dir[1] * height[1] + ks,
        );
        let c = Matrix2::new(
            tyre_c * dir[0] * rate[0],
            tyre_c * dir[0] * rate[1],
            tyre_c * dir[1] * rate[0],
            tyre_c * dir[1] * rate[1] + cs,
        );
        Matrices {
            m,
            k,
            c,
            tyre_force_dir: dir,
            tyre_height_row: height,
            tyre_rate_row: rate,
            tyre_k,
            tyre_c,
            wheel_k: ks,
            wheel_c: cs,
        }
    }
}

/// The corner's lumped model with `fx`'s effects as a plant.
pub fn build(
    l: &Linearised,
    fx: Effects,
    integrator: Integrator,
) -> Result<Box<dyn Plant>, String> {
    if fx.nonlinear() {
        if integrator != Integrator::Rk4 {
            return Err("a lumped corner with element laws, stops or tyre lift-off integrates by RK4: set sim.integrator = \"rk4\"".into());
        }
        return Ok(Box::new(frozen_corner::FrozenCorner::new(l, fx)?));
    }
    let (sys, energy) = system(l, fx)?;
    let desc = Description {
        kind: "linearised".into(),
        dof_names: vec!["body_z".into(), "travel".into()],
        masses: vec![l.total_mass_kg, l.unsprung_mass_kg],
        wheel_sites: vec![WheelSite {
            x_m: 0.0,
            side: Side::Centre,
        }],
        actuators: vec!["actuator".into()],
        extras: vec![],
        statics: vec![
            ("spring_force_n".into(), l.spring_preload_n),
            ("tire_force_n".into(), l.tire_load_n),
            ("tire_deflection_m".into(), l.tire_load_n / l.tire_n_per_m),
        ],
        energy: Some(energy),
    };
    boxed(desc, sys, integrator)
}

/// The state-space system ẋ = A x + B u of a linear corner (x = [z_b, s, ż_b, ṡ], u = [r, ṙ,
/// f_a]) with its named outputs, and its energy function.
pub fn system(
    l: &Linearised,
    fx: Effects,
) -> Result<(LinearSystem, super::linear::EnergyFn), String> {
    let mx = Matrices::of(l, fx);
    let minv =
        mx.m.try_inverse()
            .ok_or("the corner's mass matrix is singular (m_c² ≥ M_t·m_u)")?;
    let (mk, mc) = (minv * mx.k, minv * mx.c);
    let j = nalgebra::Vector2::from(mx.tyre_force_dir);
    let b_r = minv * j * mx.tyre_k;
    let b_v = minv * j * mx.tyre_c;
    let b_a = minv * nalgebra::Vector2::new(0.0, -l.actuator_ratio);
    let mut a = DMatrix::zeros(4, 4);
    let mut b = DMatrix::zeros(4, 3);
    for i in 0..2 {
        a[(i, 2 + i)] = 1.0;
        for k in 0..2 {
            a[(2 + i, k)] = -mk[(i, k)];
            a[(2 + i, 2 + k)] = -mc[(i, k)];
        }
        b[(2 + i, 0)] = b_r[i];
        b[(2 + i, 1)] = b_v[i];
        b[(2 + i, 2)] = b_a[i];
    }
    let row = |cx: [f64; 4], du: [f64; 3], e: f64, name: &str| OutputRow {
        name: name.into(),
        cx: DVector::from_row_slice(&cx),
        du: DVector::from_row_slice(&du),
        e,
    };
    let acc = |w: [f64; 2]| -> ([f64; 4], [f64; 3]) {
        let cx = std::array::from_fn(|k| w[0] * a[(2, k)] + w[1] * a[(3, k)]);
        let du = std::array::from_fn(|k| w[0] * b[(2, k)] + w[1] * b[(3, k)]);
        (cx, du)
    };
    let (h, r) = (mx.tyre_height_row, mx.tyre_rate_row);
    let (kt, ct) = (mx.tyre_k, mx.tyre_c);
    let (mr, ks, cs) = (
        l.spring_motion_ratio,
        l.spring_rate_n_per_m,
        l.spring_damping_ns_per_m,
    );
    let (body_acc, body_du) = acc([1.0, 0.0]);
    let (wheel_acc, wheel_du) = acc([1.0, 1.0]);
    let outputs = vec![
        row([0.0; 4], [1.0, 0.0, 0.0], 0.0, "road_z_m"),
        row([1.0, 0.0, 0.0, 0.0], [0.0; 3], 0.0, "body_z_m"),
        row([0.0, 0.0, 1.0, 0.0], [0.0; 3], 0.0, "body_vz_mps"),
        row(body_acc, body_du, 0.0, "body_az_mps2"),
        row([1.0, 1.0, 0.0, 0.0], [0.0; 3], 0.0, "wheel_z_m"),
        row([0.0, 0.0, 1.0, 1.0], [0.0; 3], 0.0, "wheel_vz_mps"),
        row(wheel_acc, wheel_du, 0.0, "wheel_az_mps2"),
        row([0.0, -1.0, 0.0, 0.0], [0.0; 3], 0.0, "susp_defl_m"),
        row(
            [-kt * h[0], -kt * h[1], -ct * r[0], -ct * r[1]],
            [kt, ct, 0.0],
            l.tire_load_n,
            "tire_force_n",
        ),
        row(
            [0.0, ks * mr, 0.0, 0.0],
            [0.0; 3],
            l.spring_preload_n,
            "spring_force_n",
        ),
        row([0.0, 0.0, 0.0, cs * mr], [0.0; 3], 0.0, "damper_force_n"),
        row([0.0; 4], [0.0, 0.0, 1.0], 0.0, "actuator_force_n"),
    ];
    debug_assert_eq!(outputs.len(), SIGNALS.len());
    let sys = LinearSystem {
        a,
        b,
        g: DVector::zeros(4),
        outputs,
        x_eq: DVector::zeros(4),
    };
    // Kinetic energy, the suspension's potential and the tyre's, from the static position.
    let (m, wheel_k) = (mx.m, mx.wheel_k);
    let energy: super::linear::EnergyFn = Arc::new(move |x: &[f64], road: &[f64]| {
        let v = nalgebra::Vector2::new(x[2], x[3]);
        let pen = road[0] - h[0] * x[0] - h[1] * x[1];
        0.5 * v.dot(&(m * v)) + 0.5 * wheel_k * x[1] * x[1] + 0.5 * kt * pen * pen
    });
    Ok((sys, energy))
}
