//! The tyre in the road's plane, one law for the corner's post rig and the car: from the
//! contact's kinematics (the road's normal, the wheel's spin axis, the velocity of the wheel's
//! material point at the contact point and of the contact centre moving with the wheel's
//! carrier) and the normal load, the longitudinal and lateral forces and the aligning moment
//! in TNO's ISO W axes, as world vectors at the contact point.
//!
//! Slip is relaxed, never divided by the speed: each tyre carries the contact's deflections
//! u, v (m), du/dt = −V_sx − (|V_cx|/σκ)·u and dv/dt = V_sy − (|V_cx|/σα)·v, and the law is
//! evaluated at κ′ = u/σκ, tan α′ = v/σα (Pacejka's first-order relaxation model; at steady
//! state κ′ = −V_sx/|V_cx| and tan α′ = V_sy/|V_cx|: the relaxed slip carries the rolling
//! direction already, so the formula is handed tan α′·sgn(V_cx) and its α* = tan α·sgn(V_cx)
//! is tan α′ whichever way the wheel rolls or creeps). At standstill the deflections are a
//! spring of stiffness K/σ (the carcass): a parked car neither creeps nor turns NaN. Below
//! the tyre's `VXLOW` a damper c = τ·K/σ (τ = [`LOW_SPEED_DAMPING_S`]) on the slip velocity,
//! fading linearly to zero at `VXLOW`, keeps that spring from ringing, and what the formula
//! gives at zero slip (conicity, ply steer, camber thrust: forces of a rolling tyre) fades in
//! over the same range, so that a tyre at rest pushes only by its deflection. The deflections are
//! advanced exactly for inputs held over a step (exponential decay), after the step
//! (symplectic: the spring stays stable for ωh < 2).

pub mod magic_formula;

use nalgebra::Vector3;

use crate::model::tire::{LinearTire, Mf61, TireModel};
use magic_formula::{evaluate_mounted, MfInput};

/// The time constant of the carcass's low-speed damping, s: c = τ·(K/σ).
pub const LOW_SPEED_DAMPING_S: f64 = 0.05;
/// The speed below which the linear tyre damps its carcass, m/s (an MF file's `VXLOW`).
const LINEAR_VXLOW: f64 = 1.0;
/// The shortest relaxation length used, m (at a vanishing load the law's goes to zero).
const MIN_SIGMA: f64 = 1e-3;

/// One contact's kinematics, world frame (m, m/s, N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// The road's unit normal, out of the road.
    pub normal: Vector3<f64>,
    /// The wheel's unit spin axis pointing to the car's left (the left wheel's outboard
    /// axis, the right wheel's inboard one).
    pub axis_left: Vector3<f64>,
    /// The contact point, on the road (where the forces act).
    pub point: Vector3<f64>,
    /// The velocity of the wheel's material point at the contact point (the slip velocity).
    pub slip_velocity: Vector3<f64>,
    /// The velocity of the contact centre carried by the wheel's carrier (not spinning).
    pub centre_velocity: Vector3<f64>,
    /// The normal load, N (0: off the road).
    pub fz: f64,
}

/// What the tyre does at one contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TireForce {
    /// The in-plane force on the wheel (N, world) at the contact point, and the aligning
    /// moment about the normal (N·m, world).
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
    /// In the tyre's axes: longitudinal and lateral force (N), aligning moment (N·m).
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    /// The relaxed slips the law saw: κ′, α′ (rad), and the inclination γ (rad).
    pub kappa: f64,
    pub alpha: f64,
    pub gamma: f64,
}

/// The law of one tyre.
#[derive(Debug, Clone, PartialEq)]
enum Law {
    Mf(Box<Mf61>),
    Linear(LinearTire),
    /// A frictionless road: nothing in the plane.
    None,
}

/// A tyre's law and its contact's deflections.
#[derive(Debug, Clone, PartialEq)]
pub struct Tire {
    law: Law,
    /// Mounted on the car's left side (an MF tyre measured on the other side is mirrored).
    left: bool,
    /// Deflections u (longitudinal) and v (lateral), m.
    u: f64,
    v: f64,
}

/// The tyre's axes at a contact: heading x, left y (both in the road plane), inclination γ.
fn axes(k: &Kinematics) -> (Vector3<f64>, Vector3<f64>, f64) {
    let x = k
        .axis_left
        .cross(&k.normal)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let y = k.normal.cross(&x);
    let gamma = k.axis_left.dot(&k.normal).clamp(-1.0, 1.0).asin();
    (x, y, gamma)
}

impl Tire {
    /// A tyre of law `model` on a road of friction `mu` times the one it was measured on,
    /// mounted on the left (`left`) or right of the car.
    pub fn new(model: &TireModel, mu: f64, left: bool) -> Tire {
        let law = if mu <= 0.0 {
            Law::None
        } else {
            match model {
                TireModel::MagicFormula(p) => Law::Mf(Box::new(p.on_road(mu))),
                TireModel::Linear(l) => Law::Linear(LinearTire {
                    friction: l.friction * mu,
                    ..l.clone()
                }),
            }
        };
        Tire {
            law,
            left,
            u: 0.0,
            v: 0.0,
        }
    }

    /// Back to an undeflected contact.
    pub fn reset(&mut self) {
        (self.u, self.v) = (0.0, 0.0);
    }

    /// The contact's deflections (u, v), m.
    pub fn deflections(&self) -> (f64, f64) {
        (self.u, self.v)
    }

    /// Relaxation lengths (σκ, σα, m) and the carcass's stiffnesses K/σ (longitudinal,
    /// lateral; N/m) at load `fz` and inclination `gamma`.
    fn relaxation(&self, fz: f64, gamma: f64) -> ((f64, f64), (f64, f64)) {
        match &self.law {
            Law::Mf(p) => {
                let (kxk, kya, sk, sa) = magic_formula::stiffness(p, fz, gamma);
                let (sk, sa) = (sk.max(MIN_SIGMA), sa.max(MIN_SIGMA));
                ((sk, sa), (kxk.abs() / sk, kya.abs() / sa))
            }
            Law::Linear(l) => {
                let s = l.relaxation_length_m.max(MIN_SIGMA);
                let r = fz / l.nominal_load_n;
                (
                    (s, s),
                    (
                        l.longitudinal_stiffness_n * r / s,
                        l.cornering_stiffness_n_per_rad * r / s,
                    ),
                )
            }
            Law::None => ((1.0, 1.0), (0.0, 0.0)),
        }
    }

    /// The largest longitudinal and lateral force the tyre can give (N, magnitudes) at load
    /// `fz` (N) and inclination `gamma` (rad) on its road: the friction ellipse's semi-axes.
    /// A Magic Formula tyre's peak factors D_x = μ_x·F_z and D_y = μ_y·F_z
    /// ([`magic_formula::peaks`], the road's friction in μ); a linear tyre's friction circle,
    /// friction × F_z on both; none on a frictionless road or off the ground.
    pub fn peak_forces(&self, fz: f64, gamma: f64) -> (f64, f64) {
        if fz <= 0.0 {
            return (0.0, 0.0);
        }
        match &self.law {
            Law::Mf(p) => magic_formula::peaks(p, fz, gamma),
            Law::Linear(l) => (l.friction * fz, l.friction * fz),
            Law::None => (0.0, 0.0),
        }
    }

    /// The force and moment now (from the deflections and the contact's kinematics).
    pub fn force(&self, k: &Kinematics) -> TireForce {
        if k.fz <= 0.0 || matches!(self.law, Law::None) {
            return TireForce::default();
        }
        let (x, y, gamma) = axes(k);
        let (vcx, vcy) = (k.centre_velocity.dot(&x), k.centre_velocity.dot(&y));
        let (vsx, vsy) = (k.slip_velocity.dot(&x), k.slip_velocity.dot(&y));
        let ((sk, sa), (cx, cy)) = self.relaxation(k.fz, gamma);
        let kappa = self.u / sk;
        let tan_a = self.v / sa;
        let alpha = tan_a.atan();
        let (mut fx, mut fy, mz, vxlow) = match &self.law {
            Law::Mf(p) => {
                // The relaxed slip already opposes the sliding whichever way the wheel rolls
                // (tan α′ → V_sy/|V_cx|); the formula multiplies tan α by sgn(V_cx), so hand it
                // tan α′·sgn(V_cx) and it sees α* = tan α′. Otherwise the lateral force flips
                // with the sign of a parked car's creep (a parked car diverged so).
                let alpha_law = if vcx < 0.0 { -alpha } else { alpha };
                let inp = MfInput {
                    fz: k.fz,
                    kappa,
                    alpha: alpha_law,
                    gamma,
                    vcx,
                    vc: vcx.hypot(vcy),
                };
                let o = evaluate_mounted(p, self.left, &inp);
                // What the formula gives at zero slip (conicity, ply steer, camber thrust)
                // comes from rolling: below VXLOW it fades in with the speed.
                let fade = (1.0 - vcx.abs() / p.vxlow.max(1e-9)).max(0.0);
                if fade > 0.0 {
                    let z = MfInput {
                        kappa: 0.0,
                        alpha: 0.0,
                        ..inp
                    };
                    let o0 = evaluate_mounted(p, self.left, &z);
                    (
                        o.fx - fade * o0.fx,
                        o.fy - fade * o0.fy,
                        o.mz - fade * o0.mz,
                        p.vxlow,
                    )
                } else {
                    (o.fx, o.fy, o.mz, p.vxlow)
                }
            }
            Law::Linear(l) => {
                let r = k.fz / l.nominal_load_n;
                let (mut fx, mut fy) = (
                    l.longitudinal_stiffness_n * kappa * r,
                    -l.cornering_stiffness_n_per_rad * tan_a * r,
                );
                let cap = l.friction * k.fz;
                let f = fx.hypot(fy);
                if f > cap {
                    fx *= cap / f;
                    fy *= cap / f;
                }
                (fx, fy, 0.0, LINEAR_VXLOW)
            }
            Law::None => unreachable!("handled above"),
        };
        // The carcass's low-speed damping, fading out by VXLOW.
        let fade = (1.0 - vcx.abs() / vxlow.max(1e-9)).max(0.0);
        if fade > 0.0 {
            fx -= LOW_SPEED_DAMPING_S * cx * vsx * fade;
            fy -= LOW_SPEED_DAMPING_S * cy * vsy * fade;
        }
        TireForce {
            force: x * fx + y * fy,
            moment: k.normal * mz,
            fx,
            fy,
            mz,
            kappa,
            alpha,
            gamma,
        }
    }

    /// Advance the deflections by `h` s with the contact's kinematics at the step's end held
    /// (exact for held inputs); an unloaded contact springs back to zero.
    pub fn advance(&mut self, k: &Kinematics, h: f64) {
        if k.fz <= 0.0 || matches!(self.law, Law::None) {
            self.reset();
            return;
        }
        let (x, y, gamma) = axes(k);
        let vcx = k.centre_velocity.dot(&x);
        let (vsx, vsy) = (k.slip_velocity.dot(&x), k.slip_velocity.dot(&y));
        let ((sk, sa), _) = self.relaxation(k.fz, gamma);
        let step = |d: f64, drive: f64, sigma: f64| {
            let a = vcx.abs() / sigma;
            let (decay, gain) = if a * h < 1e-12 {
                (1.0, h)
            } else {
                ((-a * h).exp(), -(-a * h).exp_m1() / a)
            };
            d * decay + drive * gain
        };
        // The slips a tread can hold: |κ′| ≤ 1 and |tan α′| ≤ 2 (beyond, it slides).
        self.u = step(self.u, -vsx, sk).clamp(-sk, sk);
        self.v = step(self.v, vsy, sa).clamp(-2.0 * sa, 2.0 * sa);
    }
}

/// A tyre's cornering stiffness (N/rad, positive) and relaxation length σα (m) at load `fz`
/// (N), upright and rolling straight: the bicycle model's axle stiffness is twice it at the
/// axle's static load per wheel.
pub fn cornering_stiffness(model: &TireModel, fz: f64) -> (f64, f64) {
    match model {
        TireModel::MagicFormula(p) => {
            let o = magic_formula::evaluate(
                p,
                &MfInput {
                    fz,
                    kappa: 0.0,
                    alpha: 0.0,
                    gamma: 0.0,
                    vcx: 1.0,
                    vc: 1.0,
                },
            );
            (o.kya.abs(), o.sigma_alpha)
        }
        TireModel::Linear(l) => (
            l.cornering_stiffness_n_per_rad * fz / l.nominal_load_n,
            l.relaxation_length_m,
        ),
    }
}
