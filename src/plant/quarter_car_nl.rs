//! The 2-DOF quarter car with nonlinear characteristics at the wheel: a spring table, bump
//! and rebound damper curves, bump and rebound stops, and a tyre that lifts off. Coordinates
//! z up from the static position; x = z_w − z_b is the suspension's compression (bump
//! positive):
//!
//!   m_b z̈_b =  F_s(x) + F_d(ẋ) + F_stops(x) + f_a
//!   m_w z̈_w = −F_s(x) − F_d(ẋ) − F_stops(x) − f_a + F_t − W
//!
//! with F_s the spring's change of force from its static value m_b·g, F_t = max(0, W +
//! k_t (z_r − z_w) + c_t (ż_r − ż_w)) the tyre's total force and W = (m_b + m_w)·g its static
//! load. Integrated by classic RK4 with the road at the start, middle and end of each step.
//! Signals are those of the linear quarter car, forces as totals (positive in compression),
//! plus each stop's force and whether it is engaged.

use super::{Plant, WheelSite};
use crate::model::mechanism::Curve;
use crate::model::params::{QuarterCar, StopAtWheel};
use crate::road::{Side, WheelRoad};

const SIGNALS: [&str; 16] = [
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
    "bumpstop_force_n",
    "bumpstop_engaged",
    "reboundstop_force_n",
    "reboundstop_engaged",
];

/// A table of `[x, F]` rows as a curve.
fn curve(t: &[[f64; 2]]) -> Curve {
    Curve::Table(t.iter().map(|r| (r[0], r[1])).collect())
}

/// A stop at the wheel: its clearance (m of travel from the static position) and its curve.
#[derive(Debug, Clone)]
struct Stop {
    clearance: f64,
    curve: Curve,
}

impl Stop {
    fn of(s: &StopAtWheel) -> Stop {
        Stop {
            clearance: s.clearance_m,
            curve: match (&s.table, s.stiffness_n_per_m) {
                (Some(t), _) => curve(t),
                (None, Some(k)) => Curve::Rate(k),
                (None, None) => Curve::Rate(0.0),
            },
        }
    }
    /// Force (N, compression positive) at travel `past` (m beyond the static position, in
    /// the stop's direction).
    fn force(&self, past: f64) -> f64 {
        let x = past - self.clearance;
        if x > 0.0 {
            self.curve.force(x)
        } else {
            0.0
        }
    }
}

/// The nonlinear quarter car.
#[derive(Debug, Clone)]
pub struct NonlinearQuarterCar {
    p: QuarterCar,
    spring: Curve,
    bump: Curve,
    rebound: Curve,
    bump_stop: Option<Stop>,
    rebound_stop: Option<Stop>,
    /// [z_b, z_w, ż_b, ż_w] from the static position.
    x: [f64; 4],
    /// Road height and rate now; actuator force.
    road: (f64, f64),
    u: f64,
    /// Accelerations at the current state (for the outputs).
    acc: [f64; 2],
    names: Vec<String>,
    sites: Vec<WheelSite>,
    acts: Vec<String>,
}

/// Whether a quarter car needs the nonlinear plant.
pub fn is_nonlinear(p: &QuarterCar) -> bool {
    p.spring_table.is_some()
        || p.damper_bump_table.is_some()
        || p.damper_rebound_table.is_some()
        || p.bump_stop.is_some()
        || p.rebound_stop.is_some()
}

impl NonlinearQuarterCar {
    pub fn new(p: &QuarterCar) -> NonlinearQuarterCar {
        let lin = |c: f64| Curve::Rate(c);
        NonlinearQuarterCar {
            spring: p
                .spring_table
                .as_deref()
                .map_or(lin(p.spring_n_per_m), curve),
            bump: p
                .damper_bump_table
                .as_deref()
                .map_or(lin(p.damper_ns_per_m), curve),
            rebound: p
                .damper_rebound_table
                .as_deref()
                .map_or(lin(p.damper_ns_per_m), curve),
            bump_stop: p.bump_stop.as_ref().map(Stop::of),
            rebound_stop: p.rebound_stop.as_ref().map(Stop::of),
            p: p.clone(),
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
        }
    }

    fn w(&self) -> f64 {
        (self.p.sprung_mass_kg + self.p.unsprung_mass_kg) * self.p.gravity_mps2
    }

    /// Spring change, damper, bump-stop and rebound-stop forces (N, compression positive).
    fn forces(&self, x: &[f64; 4]) -> (f64, f64, f64, f64) {
        let (c, v) = (x[1] - x[0], x[3] - x[2]);
        let fs = self.spring.force(c);
        let fd = if v >= 0.0 {
            self.bump.force(v)
        } else {
            -self.rebound.force(-v)
        };
        let fb = self.bump_stop.as_ref().map_or(0.0, |s| s.force(c));
        let fr = -self.rebound_stop.as_ref().map_or(0.0, |s| s.force(-c));
        (fs, fd, fb, fr)
    }

    fn tire(&self, x: &[f64; 4], road: (f64, f64)) -> f64 {
        let t = self.w()
            + self.p.tire_n_per_m * (road.0 - x[1])
            + self.p.tire_damping_ns_per_m * (road.1 - x[3]);
        t.max(0.0)
    }

    fn deriv(&self, x: &[f64; 4], road: (f64, f64)) -> [f64; 4] {
        let (fs, fd, fb, fr) = self.forces(x);
        let f = fs + fd + fb + fr + self.p.actuator_ratio * self.u;
        let ab = f / self.p.sprung_mass_kg;
        let aw = (-f + self.tire(x, road) - self.w()) / self.p.unsprung_mass_kg;
        [x[2], x[3], ab, aw]
    }

    fn sample(road: &WheelRoad, t: f64, left: bool) -> (f64, f64) {
        let (mut z, mut v) = ([0.0], [0.0]);
        road.sample(t, left, &mut z, &mut v);
        (z[0], v[0])
    }
}

impl Plant for NonlinearQuarterCar {
    fn kind(&self) -> &str {
        "quarter_car"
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
        // The road's rate is dz·δ(t): the tyre damper gives the wheel an impulse c_t·dz while
        // the tyre is in contact.
        if self.tire(&self.x, (self.road.0 + dz, 0.0)) > 0.0 {
            self.x[3] += self.p.tire_damping_ns_per_m * dz / self.p.unsprung_mass_kg;
        }
        self.road.0 += dz;
        let d = self.deriv(&self.x, self.road);
        self.acc = [d[2], d[3]];
    }

    fn outputs(&self, out: &mut [f64]) {
        let x = &self.x;
        let (fs, fd, fb, fr) = self.forces(x);
        let vals = [
            self.road.0,
            x[0],
            x[2],
            self.acc[0],
            x[1],
            x[3],
            self.acc[1],
            x[0] - x[1],
            self.tire(x, self.road),
            self.p.sprung_mass_kg * self.p.gravity_mps2 + fs,
            fd,
            self.u,
            fb,
            if fb != 0.0 { 1.0 } else { 0.0 },
            fr,
            if fr != 0.0 { 1.0 } else { 0.0 },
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
            (
                "spring_force_n".into(),
                self.p.sprung_mass_kg * self.p.gravity_mps2,
            ),
            ("tire_force_n".into(), self.w()),
            ("tire_deflection_m".into(), self.w() / self.p.tire_n_per_m),
        ]
    }

    fn check_dt(&self, dt: f64) -> Result<(), String> {
        // The stiffest the corner gets: tyre and spring, plus a stop at its steepest.
        let stops = [&self.bump_stop, &self.rebound_stop]
            .iter()
            .filter_map(|s| s.as_ref().map(|s| s.curve.steepest()))
            .fold(0.0, f64::max);
        let k = self.p.tire_n_per_m + self.spring.steepest() + stops;
        let w = (k / self.p.unsprung_mass_kg).sqrt();
        if dt * w > 2.78 {
            return Err(format!(
                "dt {dt} s is above the RK4 stability limit {:.3e} s for the wheel on its tyre, spring and stops ({:.1} Hz)",
                2.78 / w,
                w / (2.0 * std::f64::consts::PI)
            ));
        }
        Ok(())
    }

    fn energy(&self) -> Option<f64> {
        None
    }

    fn divergence(&self) -> Option<String> {
        if self.x.iter().any(|v| !v.is_finite()) {
            return Some("the state is no longer finite".into());
        }
        if let Some(i) = self.x.iter().position(|v| v.abs() > 1e3) {
            let what = ["body_z", "wheel_z", "body_vz", "wheel_vz"][i];
            return Some(format!("{what} ran away to {:.3e}", self.x[i]));
        }
        None
    }

    fn boxed_clone(&self) -> Box<dyn Plant> {
        Box::new(self.clone())
    }

    fn duplicate(&self) -> Option<Box<dyn Plant>> {
        Some(Box::new(self.clone()))
    }

    fn state(&self) -> Vec<f64> {
        self.x.to_vec()
    }
}
