//! The linear single-track (bicycle) model at the car's speed, with roll when its parameters
//! have it ([`crate::model::params::Bicycle`]). Free-body diagram, ISO 8855 (x forward, y left,
//! yaw and roll left positive), v the CG's lateral velocity, r the yaw rate, φ the roll (left
//! side up), V the forward speed (given in time):
//!
//!   m (v̇ + V r) − m_s h φ̈ = F_f + F_r
//!   I_z ṙ = a F_f − b F_r
//!   (I_x + m_s h²) φ̈ − m_s h (v̇ + V r) = −(k_φ − m_s g h) φ − c_φ φ̇
//!
//! with α_f = (v + a r)/V − δ − ε_f φ, α_r = (v − b r)/V − ε_r φ, each axle's force
//! F = −C α + C_γφ φ relaxed over its tyres' relaxation length (σ Ḟ = V (F_ss − F)),
//! δ = δ_sw / i_s. Integrated by RK4. Signals as the car's that hold the same quantity:
//! `yaw_rate_radps`, `lat_accel_mps2` (the sprung CG's: v̇ + V r − h φ̈), `sideslip_rad`,
//! `roll_rad`, the steering, the path, and each wheel's slip angle (its axle's) and lateral
//! force (half its axle's).

use super::car::Steering;
use super::Plant;
use crate::model::params::Bicycle;
use crate::road::{Shape, WheelRoad, WheelSite};

const SIGNALS: [&str; 22] = [
    "speed_mps",
    "x_m",
    "y_m",
    "yaw_rad",
    "yaw_rate_radps",
    "lat_accel_mps2",
    "long_accel_mps2",
    "sideslip_rad",
    "roll_rad",
    "steer_wheel_deg",
    "steer_deg",
    "ackermann_steer_deg",
    "fl_slip_angle_deg",
    "fr_slip_angle_deg",
    "rl_slip_angle_deg",
    "rr_slip_angle_deg",
    "fl_tire_fy_n",
    "fr_tire_fy_n",
    "rl_tire_fy_n",
    "rr_tire_fy_n",
    "front_force_n",
    "rear_force_n",
];

/// State: v, r, x, y, ψ, F_f, F_r, φ, φ̇.
const N: usize = 9;

/// The bicycle model as a plant.
#[derive(Clone)]
pub struct BicyclePlant {
    p: Bicycle,
    steering: Shape,
    speed: Shape,
    names: Vec<String>,
    x: [f64; N],
    t: f64,
}

impl BicyclePlant {
    /// The model of `p` steered by `steering` (the steering-wheel angle, rad, in time: a
    /// path driver is not its own) at the speed `speed` (m/s, in time).
    pub fn new(p: Bicycle, steering: &Steering, speed: Shape) -> Result<Self, String> {
        let steering = match steering {
            Steering::None => Shape::Flat,
            Steering::Wheel(s) => s.clone(),
            Steering::Path(_) => {
                return Err(
                    "the bicycle model drives no path of its own: replay the car's steering".into(),
                )
            }
        };
        Ok(BicyclePlant {
            p,
            steering,
            speed,
            names: SIGNALS.iter().map(|s| s.to_string()).collect(),
            x: [0.0; N],
            t: 0.0,
        })
    }

    /// Inputs at `t`: speed (m/s), its rate, the steering-wheel angle (rad).
    fn inputs(&self, t: f64) -> (f64, f64, f64) {
        let (v, dv) = self.speed.eval(t, false);
        (v, dv, self.steering.eval(t, false).0)
    }

    /// The axles' steady forces and slip angles at state `x` and time `t`.
    fn axles(&self, x: &[f64; N], t: f64) -> ([f64; 2], [f64; 2]) {
        let p = &self.p;
        let (v, _, sw) = self.inputs(t);
        let vv = v.abs().max(0.1);
        let delta = sw / p.steering_ratio;
        let (es, cs) = p.roll.as_ref().map_or(([0.0; 2], [0.0; 2]), |r| {
            (
                [r.front_roll_steer, r.rear_roll_steer],
                [r.front_roll_camber_n_per_rad, r.rear_roll_camber_n_per_rad],
            )
        });
        let phi = x[7];
        let af = (x[0] + p.front_axle_m * x[1]) / vv - delta - es[0] * phi;
        let ar = (x[0] - p.rear_axle_m * x[1]) / vv - es[1] * phi;
        (
            [
                -p.front_cornering_n_per_rad * af + cs[0] * phi,
                -p.rear_cornering_n_per_rad * ar + cs[1] * phi,
            ],
            [af, ar],
        )
    }

    /// The axles' forces now (relaxed, or steady without relaxation).
    fn forces(&self, x: &[f64; N], t: f64) -> [f64; 2] {
        let (ss, _) = self.axles(x, t);
        [
            if self.p.front_relaxation_m > 0.0 {
                x[5]
            } else {
                ss[0]
            },
            if self.p.rear_relaxation_m > 0.0 {
                x[6]
            } else {
                ss[1]
            },
        ]
    }

    /// dx/dt and the lateral accelerations (the roll axis's v̇ + V r, and φ̈).
    fn deriv(&self, x: &[f64; N], t: f64) -> ([f64; N], f64, f64) {
        let p = &self.p;
        let (v, _, _) = self.inputs(t);
        let (ss, _) = self.axles(x, t);
        let f = self.forces(x, t);
        let (vy, r, psi) = (x[0], x[1], x[4]);
        let m = p.mass_kg;
        let (dv, ddphi) = match &p.roll {
            None => ((f[0] + f[1]) / m - v * r, 0.0),
            Some(rl) => {
                // [m, −m_s h; −m_s h, I′] [v̇; φ̈] = [F − m V r; m_s h V r − k′ φ − c φ̇]
                let g = 9.81;
                let (ms, h) = (rl.sprung_mass_kg, rl.roll_arm_m);
                let ip = rl.roll_inertia_kgm2 + ms * h * h;
                let b1 = f[0] + f[1] - m * v * r;
                let b2 = ms * h * v * r
                    - (rl.roll_stiffness_nm_per_rad - ms * g * h) * x[7]
                    - rl.roll_damping_nms_per_rad * x[8];
                let det = m * ip - ms * h * ms * h;
                ((ip * b1 + ms * h * b2) / det, (ms * h * b1 + m * b2) / det)
            }
        };
        let relax = |sigma: f64, target: f64, now: f64| {
            if sigma > 0.0 {
                v.abs() / sigma * (target - now)
            } else {
                0.0
            }
        };
        let d = [
            dv,
            (p.front_axle_m * f[0] - p.rear_axle_m * f[1]) / p.yaw_inertia_kgm2,
            v * psi.cos() - vy * psi.sin(),
            v * psi.sin() + vy * psi.cos(),
            r,
            relax(p.front_relaxation_m, ss[0], x[5]),
            relax(p.rear_relaxation_m, ss[1], x[6]),
            x[8],
            ddphi,
        ];
        (d, dv + v * r, ddphi)
    }
}

impl Plant for BicyclePlant {
    fn kind(&self) -> &str {
        "bicycle"
    }
    fn signals(&self) -> &[String] {
        &self.names
    }
    fn wheel_sites(&self) -> &[WheelSite] {
        &[]
    }
    fn actuators(&self) -> &[String] {
        &[]
    }
    fn reset(&mut self, _road: &WheelRoad, _dt: f64) -> Result<(), String> {
        self.x = [0.0; N];
        self.t = 0.0;
        // The relaxed forces start where the state puts them (zero steer: zero).
        let (ss, _) = self.axles(&self.x, 0.0);
        self.x[5] = ss[0];
        self.x[6] = ss[1];
        Ok(())
    }
    fn step(&mut self, t: f64, h: f64, _road: &WheelRoad, _u: &[f64]) {
        let add = |a: &[f64; N], k: &[f64; N], s: f64| {
            let mut o = *a;
            for i in 0..N {
                o[i] += s * k[i];
            }
            o
        };
        let x = self.x;
        let (k1, ..) = self.deriv(&x, t);
        let (k2, ..) = self.deriv(&add(&x, &k1, 0.5 * h), t + 0.5 * h);
        let (k3, ..) = self.deriv(&add(&x, &k2, 0.5 * h), t + 0.5 * h);
        let (k4, ..) = self.deriv(&add(&x, &k3, h), t + h);
        for i in 0..N {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        self.t = t + h;
    }
    fn jump(&mut self, _wheel: usize, _dz: f64) {}
    fn outputs(&self, out: &mut [f64]) {
        let p = &self.p;
        let (x, t) = (&self.x, self.t);
        let (v, dv, sw) = self.inputs(t);
        let (_, ay, ddphi) = self.deriv(x, t);
        let f = self.forces(x, t);
        let h = p.roll.as_ref().map_or(0.0, |r| r.roll_arm_m);
        // Each axle's slip angle as its relaxed force says (less the roll camber's part).
        let cs = p.roll.as_ref().map_or([0.0; 2], |r| {
            [r.front_roll_camber_n_per_rad, r.rear_roll_camber_n_per_rad]
        });
        let af = -(f[0] - cs[0] * x[7]) / p.front_cornering_n_per_rad;
        let ar = -(f[1] - cs[1] * x[7]) / p.rear_cornering_n_per_rad;
        let vv = v.abs().max(0.1);
        let vals = [
            v,
            x[2],
            x[3],
            x[4],
            x[1],
            ay - h * ddphi,
            dv,
            x[0].atan2(vv),
            x[7],
            sw.to_degrees(),
            (sw / p.steering_ratio).to_degrees(),
            (p.wheelbase_m() * x[1] / vv).to_degrees(),
            af.to_degrees(),
            af.to_degrees(),
            ar.to_degrees(),
            ar.to_degrees(),
            0.5 * f[0],
            0.5 * f[0],
            0.5 * f[1],
            0.5 * f[1],
            f[0],
            f[1],
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
    fn signal(&self, idx: usize) -> f64 {
        let mut out = vec![0.0; self.names.len()];
        self.outputs(&mut out);
        out[idx]
    }
    fn static_report(&self) -> Vec<(String, f64)> {
        vec![
            (
                "understeer_gradient_deg_per_g".into(),
                self.p.understeer_gradient().to_degrees() * 9.81,
            ),
            ("wheelbase_m".into(), self.p.wheelbase_m()),
        ]
    }
    fn check_dt(&self, dt: f64) -> Result<(), String> {
        // The fastest mode: the tyres' relaxation at the top speed, V/σ.
        let v = (0..=100)
            .map(|i| self.speed.eval(i as f64, false).0.abs())
            .fold(1.0, f64::max);
        let sigma = self.p.front_relaxation_m.min(self.p.rear_relaxation_m);
        if sigma > 0.0 && dt * v / sigma > 1.0 {
            return Err(format!(
                "dt {dt} s is too large for the tyres' relaxation at {v:.1} m/s (dt below {:.2e} s)",
                sigma / v
            ));
        }
        Ok(())
    }
    fn divergence(&self) -> Option<String> {
        if self.x.iter().any(|v| !v.is_finite()) {
            return Some("the bicycle model's state is no longer finite".into());
        }
        None
    }
    fn boxed_clone(&self) -> Box<dyn Plant> {
        Box::new(self.clone())
    }
    fn state(&self) -> Vec<f64> {
        self.x.to_vec()
    }
}
