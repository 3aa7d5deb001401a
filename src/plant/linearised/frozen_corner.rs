//! A corner on frozen kinematics: the mass matrix, the motion ratios and the contact point's
//! slope of its static position ([`crate::reduce::linearised`]) with each force element's own
//! law through its line, the stops and the tyre's lift-off — what the multibody holds but for
//! the change of its geometry with travel. In q = (z_b, s) from the static position:
//!
//!   M q̈ = J_t (F_t − F_t0) − [0, Σ_e (F_e(c_e0 + MR_e s, MR_e ṡ) − F_e0)·MR_e
//!          + k_g s + c_g ṡ + MR_a f_a]
//!
//! with F_t the tyre's force (from its deflection at the contact point, lifting off when
//! [`Effects::tyre_lift_off`]), J_t = [1, a], k_g and c_g what the elements' laws leave of the
//! linear rates (the geometric stiffness, the static tyre load's −F_t·b among it; the
//! coilover's damper). Classic RK4, the road at the
//! start, middle and end of each step.

use super::{Effects, Matrices, SIGNALS};
use crate::model::mechanism::ElementKind;
use crate::plant::{Plant, WheelSite};
use crate::reduce::linearised::{ElementAtRest, Linearised};
use crate::road::{Side, WheelRoad};

/// The frozen-kinematics corner.
#[derive(Debug, Clone)]
pub struct FrozenCorner {
    mx: Matrices,
    minv: nalgebra::Matrix2<f64>,
    fx: Effects,
    /// Elements kept by their own laws (the main spring first when the laws are kept).
    laws: Vec<ElementAtRest>,
    /// The linear rate and damping at the wheel left beside them, N/m and N·s/m.
    k_lin: f64,
    c_lin: f64,
    actuator_ratio: f64,
    tire_load: f64,
    /// Spring output: its motion ratio, rate, preload and the coilover damper, at the spring.
    spring: (f64, f64, f64, f64),
    /// The main spring is the first of `laws`.
    spring_law: bool,
    x: [f64; 4],
    road: (f64, f64),
    u: f64,
    acc: [f64; 2],
    names: Vec<String>,
    sites: Vec<WheelSite>,
    acts: Vec<String>,
}

impl FrozenCorner {
    pub fn new(l: &Linearised, fx: Effects) -> Result<FrozenCorner, String> {
        let mx = Matrices::of(l, fx);
        let minv =
            mx.m.try_inverse()
                .ok_or("the corner's mass matrix is singular")?;
        let mut laws = Vec::new();
        let (mut k_lin, mut c_lin) = (mx.wheel_k, mx.wheel_c);
        let coil_c = l.spring_damping_ns_per_m * l.spring_motion_ratio.powi(2);
        if fx.element_laws {
            // Every spring and damper by its law: the linear rates keep only the geometric
            // stiffness and the coilover's (linear) damper.
            k_lin = l.geometric_rate_n_per_m;
            c_lin = coil_c;
            laws.push(l.spring.clone());
            laws.extend(l.elements.iter().filter(|e| !e.element.is_stop()).cloned());
        }
        if fx.stops {
            laws.extend(l.elements.iter().filter(|e| e.element.is_stop()).cloned());
        }
        Ok(FrozenCorner {
            mx,
            minv,
            fx,
            spring_law: fx.element_laws,
            laws,
            k_lin,
            c_lin,
            actuator_ratio: l.actuator_ratio,
            tire_load: l.tire_load_n,
            spring: (
                l.spring_motion_ratio,
                l.spring_rate_n_per_m,
                l.spring_preload_n,
                l.spring_damping_ns_per_m,
            ),
            x: [0.0; 4],
            road: (0.0, 0.0),
            u: 0.0,
            acc: [0.0; 2],
            names: SIGNALS.iter().map(|s| s.to_string()).collect(),
            sites: vec![WheelSite {
                x_m: 0.0,
                side: Side::Centre,
            }],
            acts: vec!["actuator".into()],
        })
    }

    /// The tyre's force, N (up; never pulling when it lifts off).
    fn tire(&self, x: &[f64; 4], road: (f64, f64)) -> f64 {
        let (h, r) = (self.mx.tyre_height_row, self.mx.tyre_rate_row);
        let pen = road.0 - h[0] * x[0] - h[1] * x[1];
        let rate = road.1 - r[0] * x[2] - r[1] * x[3];
        let (k, c) = (self.mx.tyre_k, self.mx.tyre_c);
        if self.fx.tyre_lift_off {
            let pen = self.tire_load / k + pen;
            if pen <= 0.0 {
                0.0
            } else {
                (k * pen + c * rate).max(0.0)
            }
        } else {
            self.tire_load + k * pen + c * rate
        }
    }

    /// Generalised force on s of the elements kept by their laws, N (their static part out).
    fn laws_force(&self, s: f64, v: f64) -> f64 {
        self.laws
            .iter()
            .map(|e| {
                let mr = e.motion_ratio;
                let f = e.element.force(e.compression_m + mr * s, mr * v).0;
                let f0 = match e.element.kind {
                    ElementKind::Damper { .. } => 0.0,
                    _ => e.force_n,
                };
                (f - f0) * mr
            })
            .sum()
    }

    fn deriv(&self, x: &[f64; 4], road: (f64, f64)) -> [f64; 4] {
        let ft = self.tire(x, road) - self.tire_load;
        let j = self.mx.tyre_force_dir;
        let q_s = ft * j[1]
            - self.laws_force(x[1], x[3])
            - self.k_lin * x[1]
            - self.c_lin * x[3]
            - self.actuator_ratio * self.u;
        let q = nalgebra::Vector2::new(ft * j[0], q_s);
        let acc = self.minv * q;
        [x[2], x[3], acc[0], acc[1]]
    }

    fn sample(road: &WheelRoad, t: f64, left: bool) -> (f64, f64) {
        let (mut z, mut v) = ([0.0], [0.0]);
        road.sample(t, left, &mut z, &mut v);
        (z[0], v[0])
    }
}

impl Plant for FrozenCorner {
    fn kind(&self) -> &str {
        "frozen_corner"
    }
    fn signals(&self) -> &[String] {
        &self.names
    }
    fn wheel_sites(&self) -> &[WheelSite] {
        &self.sites
    }
    fn actuators(&self) -> &[String] {
        &self.acts
    }

    fn reset(&mut self, road: &WheelRoad, _dt: f64) -> Result<(), String> {
        self.x = [0.0; 4];
        self.u = 0.0;
        self.road = Self::sample(road, 0.0, false);
        let d = self.deriv(&self.x, self.road);
        self.acc = [d[2], d[3]];
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64, road: &WheelRoad, actuator_n: &[f64]) {
        self.u = actuator_n.first().copied().unwrap_or(0.0);
        let r0 = self.road;
        let rm = Self::sample(road, t + 0.5 * h, false);
        let r1 = Self::sample(road, t + h, true);
        let add = |a: &[f64; 4], k: &[f64; 4], s: f64| -> [f64; 4] {
            std::array::from_fn(|i| a[i] + s * k[i])
        };
        let k1 = self.deriv(&self.x, r0);
        let k2 = self.deriv(&add(&self.x, &k1, 0.5 * h), rm);
        let k3 = self.deriv(&add(&self.x, &k2, 0.5 * h), rm);
        let k4 = self.deriv(&add(&self.x, &k3, h), r1);
        for i in 0..4 {
            self.x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        self.road = r1;
        let d = self.deriv(&self.x, self.road);
        self.acc = [d[2], d[3]];
    }

    fn jump(&mut self, _wheel: usize, dz: f64) {
        // The road's rate is dz·δ(t): the tyre damper's impulse c_t·dz along J_t while the
        // tyre is in contact.
        if self.tire(&self.x, (self.road.0 + dz, 0.0)) > 0.0 {
            let j = self.mx.tyre_force_dir;
            let imp = self.mx.tyre_c * dz;
            let dv = self.minv * nalgebra::Vector2::new(imp * j[0], imp * j[1]);
            self.x[2] += dv[0];
            self.x[3] += dv[1];
        }
        self.road.0 += dz;
        let d = self.deriv(&self.x, self.road);
        self.acc = [d[2], d[3]];
    }

    fn outputs(&self, out: &mut [f64]) {
        let x = &self.x;
        let (mr, k, f0, c) = self.spring;
        let spring = if self.spring_law {
            let e = &self.laws[0];
            e.element.force(e.compression_m + mr * x[1], 0.0).0
        } else {
            f0 + k * mr * x[1]
        };
        let vals = [
            self.road.0,
            x[0],
            x[2],
            self.acc[0],
            x[0] + x[1],
            x[2] + x[3],
            self.acc[0] + self.acc[1],
            -x[1],
            self.tire(x, self.road),
            spring,
            c * mr * x[3],
            self.u,
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }

    fn signal(&self, idx: usize) -> f64 {
        let mut out = [0.0; SIGNALS.len()];
        self.outputs(&mut out);
        out[idx]
    }

    fn static_report(&self) -> Vec<(String, f64)> {
        vec![
            ("spring_force_n".into(), self.spring.2),
            ("tire_force_n".into(), self.tire_load),
        ]
    }

    fn check_dt(&self, dt: f64) -> Result<(), String> {
        // The stiffest the wheel gets: tyre, suspension and every kept law at its steepest.
        let steep: f64 = self
            .laws
            .iter()
            .map(|e| {
                let s = match &e.element.kind {
                    ElementKind::Spring { curve, .. }
                    | ElementKind::BumpStop { curve, .. }
                    | ElementKind::ReboundStop { curve, .. } => curve.steepest(),
                    ElementKind::Damper { .. } => 0.0,
                };
                s * e.motion_ratio * e.motion_ratio
            })
            .sum();
        let k = self.mx.k[(1, 1)].abs() + self.mx.k[(0, 0)].abs() + steep;
        let m = self.mx.m[(1, 1)] - self.mx.m[(0, 1)].powi(2) / self.mx.m[(0, 0)];
        let w = (k / m.max(1e-12)).sqrt();
        if dt * w > 2.78 {
            return Err(format!(
                "dt {dt} s is above the RK4 stability limit {:.3e} s for the wheel on its tyre, spring and stops ({:.1} Hz)",
                2.78 / w,
                w / (2.0 * std::f64::consts::PI)
            ));
        }
        Ok(())
    }

    fn divergence(&self) -> Option<String> {
        if self.x.iter().any(|v| !v.is_finite()) {
            return Some("the state is no longer finite".into());
        }
        if let Some(i) = self.x.iter().position(|v| v.abs() > 1e3) {
            let what = ["body_z", "travel", "body_vz", "travel rate"][i];
            return Some(format!("{what} ran away to {:.3e}", self.x[i]));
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
