//! The car driven in the road's plane: each tyre's law (`plant::tire`) at its contact, the
//! front racks driven from a steering-wheel angle through the steering ratio (a stiff implicit
//! servo on each rack joint, as the corner's), a speed controller whose drive torque goes
//! through the drive shafts to the chassis and whose brake torque through the calipers to the
//! uprights, and the car started at its speed, rolling. The road is the posts' level plane.
//!
//! Each wheel stays folded into its upright (`rapier::wheel_merge`), its spin a state of its
//! own: I_s·dω_s/dt = the axial moment of its tyre's force and aligning moment plus the drive
//! or brake torque (that moment is taken off the upright), and the upright is given the
//! reaction of the spinning wheel's turning, −I_s·ω_s·(Ω × a) (Ω the upright's angular
//! velocity, a the spin axis): the Routhian of the wheel's cyclic spin, exact as the folded
//! wheel is, four tree coordinates fewer than spin joints (the car steps 10-15 % faster).

use nalgebra::Vector3;
use rapier3d_f64::prelude::*;

use super::super::rapier::{n, v, V};
use super::super::tire::{Kinematics, Tire, TireForce};
use super::CarPlant;
use crate::model::car::{DriveAxle, CORNERS};
use crate::model::tire::TireModel;
use crate::road::Shape;

/// The natural frequency of the speed controller, Hz (critically damped PI on the speed).
const SPEED_HZ: f64 = 0.5;

/// What the car drives with when its tyres grip in the road's plane.
#[derive(Debug, Clone)]
pub struct HandlingSpec {
    /// The tyres' law (all four).
    pub tire: TireModel,
    /// Each tyre linearised at its wheel's static load: a linear tyre with the law's
    /// cornering and longitudinal stiffness and relaxation length there (for the bicycle
    /// model's comparison).
    pub linearised: bool,
    /// The road's friction, times the one the tyres were measured on (0: ice without grip).
    pub road_friction: f64,
    /// Read each tyre's slip and inclination from the chassis's heading and the steering's
    /// nominal angle (parallel steer) instead of the wheel's own axis: the car without roll
    /// steer, bump steer, toe, camber or Ackermann, as the bicycle model sees it.
    pub rigid_kinematics: bool,
    /// The steering wheel.
    pub steering: Steering,
    /// The speed the driver holds, m/s, against time (the car starts at its value at 0).
    pub speed: Shape,
    /// Coast from the start speed instead: no drive or brake torque (FMVSS 126's sine with
    /// dwell is driven so).
    pub coast: bool,
    /// The driven wheels.
    pub drive: DriveAxle,
}

/// How the steering wheel is turned.
#[derive(Debug, Clone)]
pub enum Steering {
    /// Held straight (a car without steering, or none asked for).
    None,
    /// The steering-wheel angle against time, rad (left positive).
    Wheel(Shape),
    /// A driver following a path.
    Path(super::driver::PathDriver),
}

/// One front rack's servo: its joint, multibody handle, the sign of its axis against the
/// car's y (+1 left, −1 mirrored right), the static force it holds (N) and its design point
/// in the chassis frame.
#[derive(Debug, Clone)]
pub(super) struct RackServo {
    joint: usize,
    handle: Option<MultibodyJointHandle>,
    sign: f64,
    hold: f64,
    /// The rack link, and its frame origin in the chassis's frame at the start.
    link: usize,
    local: Vector3<f64>,
}

/// The car's handling state.
#[derive(Debug, Clone)]
pub(super) struct Handling {
    pub(super) spec: HandlingSpec,
    tires: Vec<Tire>,
    /// The forces each tyre applied in the last step.
    pub(super) forces: [TireForce; 4],
    racks: Vec<RackServo>,
    /// Steering ratio and the front wheels' steer angle per rack travel (rad/m).
    ratio: f64,
    gain: f64,
    /// Steering-wheel angle (rad) and its rate asked for at the end of the current step.
    sw: (f64, f64),
    /// The speed controller's integral of the speed error (m) and its force now (N).
    integral: f64,
    pub(super) drive_n: f64,
    /// Each wheel's drive (positive) or brake torque now, N·m, and its share of braking.
    torque: [f64; 4],
    brake_share: [f64; 4],
    /// Each wheel's loaded radius at the static position, m.
    loaded_radius: [f64; 4],
    /// Each wheel's absolute spin rate about its left-pointing axis (rad/s, positive rolling
    /// forward), its spin inertia (kg·m²), and the axial moment on it in the last step (N·m).
    pub(super) spin: [f64; 4],
    spin_inertia: [f64; 4],
    axial: [f64; 4],
    /// The wheelbase between the static contact patches, m.
    wheelbase: f64,
    /// A path driver's lateral error now, m.
    path_error: f64,
    /// The chassis's centre of mass and velocity at the start and a step ago, and its
    /// acceleration over the last output step (world).
    x0: V,
    v_prev: V,
    pub(super) accel: V,
    /// The driver's inputs set from outside, over the scene's steering and speed control.
    input: crate::plant::DriverInput,
}

/// The signals the car adds when it handles.
pub(super) const SIGNALS: [&str; 16] = [
    "speed_mps",
    "x_m",
    "y_m",
    "yaw_rad",
    "yaw_rate_radps",
    "lat_accel_mps2",
    "long_accel_mps2",
    "sideslip_rad",
    "steer_wheel_deg",
    "steer_deg",
    "ackermann_steer_deg",
    "rack_m",
    "rack_force_n",
    "steer_torque_nm",
    "drive_force_n",
    "path_error_m",
];

/// Each corner's signals it adds (after the corner prefix): the slip angle α′ (deg, ISO W:
/// positive sliding left), the slip ratio κ′, the aligning moment (N·m, about the road's
/// normal), and the tyre's peak longitudinal and lateral force at the recorded normal load
/// and its inclination on this road (N, magnitudes: its friction ellipse's semi-axes).
pub(super) const CORNER_SIGNALS: [&str; 5] = [
    "slip_angle_deg",
    "slip_ratio",
    "aligning_nm",
    "peak_fx_n",
    "peak_fy_n",
];

impl Handling {
    /// Set up the handling of `car` (already built with its wheels unfolded).
    pub(super) fn new(car: &CarPlant, spec: HandlingSpec) -> Result<Handling, String> {
        let st = &car.statics;
        let tires = (0..4)
            .map(|k| {
                let law = if spec.linearised {
                    linearised(&spec.tire, st.tire_load_n[k])
                } else {
                    spec.tire.clone()
                };
                Tire::new(&law, spec.road_friction, !car.wheels[k].right)
            })
            .collect();
        let loaded_radius: [f64; 4] = std::array::from_fn(|k| {
            let w = &car.wheels[k];
            w.radius - st.tire_load_n[k] / w.stiffness
        });
        let total: f64 = st.tire_load_n.iter().sum();
        let brake_share = std::array::from_fn(|k| st.tire_load_n[k] / total);
        // The front racks: each front corner's rack joint, driven when the car steers.
        let mut racks = Vec::new();
        let (mut ratio, mut gain) = (1.0, 0.0);
        if let (Some(steer), Some(front)) = (&car.steering, car.front_template.as_ref()) {
            ratio = steer.ratio;
            let mut angles = crate::kinematics::steering::CornerAngles::new(front)?;
            gain = angles.slopes(st.travel_m[0], true)?.steer_per_rack;
            if gain.abs() < 1e-6 {
                return Err("the front rack does not steer the wheels".into());
            }
            let hold = crate::kinematics::statics::solve(front, car.opts.gravity)?
                .rack_force_n
                .unwrap_or(0.0);
            for prefix in CORNERS.iter().take(2) {
                let name = front
                    .rack
                    .map(|r| format!("{prefix}_{}", front.joints[r].name))
                    .ok_or("the front corner has no rack")?;
                let joint = car
                    .mech
                    .joints
                    .iter()
                    .position(|j| j.name == name)
                    .ok_or_else(|| format!("{prefix}: the car has no rack joint '{name}'"))?;
                let j = &car.mech.joints[joint];
                let (co, cr) = car.start[car.chassis];
                let (ro, _) = car.start[j.child];
                racks.push(RackServo {
                    joint,
                    handle: None,
                    sign: j.axis.y.signum(),
                    hold,
                    link: j.child,
                    local: cr.inverse() * (ro - co),
                });
            }
        }
        Ok(Handling {
            spec,
            tires,
            forces: [TireForce::default(); 4],
            racks,
            ratio,
            gain,
            sw: (0.0, 0.0),
            integral: 0.0,
            drive_n: 0.0,
            torque: [0.0; 4],
            brake_share,
            loaded_radius,
            spin: [0.0; 4],
            spin_inertia: std::array::from_fn(|k| {
                let w = &car.wheels[k];
                let l = &car.mech.links[w.link];
                let a = car
                    .mech
                    .parent_joint(w.link)
                    .map_or(Vector3::y(), |j| j.axis.normalize());
                a.dot(&(l.inertia * a))
            }),
            axial: [0.0; 4],
            path_error: 0.0,
            wheelbase: 0.5
                * (st.contact_m[0][0] + st.contact_m[1][0]
                    - st.contact_m[2][0]
                    - st.contact_m[3][0]),
            x0: V::ZERO,
            v_prev: V::ZERO,
            accel: V::ZERO,
            input: crate::plant::DriverInput::default(),
        })
    }

    /// The steering-wheel angle (rad) and its rate at time `t` (a path driver's: the last
    /// one it asked for).
    fn steering_at(&self, t: f64) -> (f64, f64) {
        match &self.spec.steering {
            Steering::None => (0.0, 0.0),
            Steering::Wheel(s) => s.eval(t, false),
            Steering::Path(_) => self.sw,
        }
    }

    /// The front wheels' nominal steer angle for a steering-wheel angle (rad).
    fn road_wheel_angle(&self, sw: f64) -> f64 {
        sw / self.ratio
    }

    /// The rack travel (m, along the car's y) for a steering-wheel angle (rad).
    fn rack_travel(&self, sw: f64) -> f64 {
        if self.gain == 0.0 {
            0.0
        } else {
            self.road_wheel_angle(sw) / self.gain
        }
    }
}

/// `law` as a linear tyre at load `fz` (N): its cornering and longitudinal stiffness and
/// relaxation length there, friction 1 (already linear: unchanged).
pub fn linearised(law: &TireModel, fz: f64) -> TireModel {
    use super::super::tire::magic_formula::{evaluate, MfInput};
    match law {
        TireModel::Linear(_) => law.clone(),
        TireModel::MagicFormula(p) => {
            let o = evaluate(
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
            TireModel::Linear(crate::model::tire::LinearTire {
                cornering_stiffness_n_per_rad: o.kya.abs(),
                longitudinal_stiffness_n: o.kxk,
                nominal_load_n: fz,
                relaxation_length_m: o.sigma_alpha,
                friction: 1.0,
            })
        }
    }
}

/// The rest position of a rack's implicit servo spring for a travel `x` (m) and rate `xv`
/// (m/s) along its own axis, holding `hold` N (see `multibody::Rack`).
fn servo_rest(x: f64, xv: f64, hold: f64) -> f64 {
    use super::super::multibody::{RACK_C, RACK_K};
    x + (hold + RACK_C * xv) / RACK_K
}

impl CarPlant {
    /// Set the driver's inputs from outside ([`crate::plant::DriverInput`]); an error when
    /// the car does not handle (no tyres in the road's plane) or an input is not finite.
    pub fn set_driver_input(&mut self, input: crate::plant::DriverInput) -> Result<(), String> {
        let h = self.handling.as_mut().ok_or(
            "the car takes steering and drive inputs with tyres in the road's plane (a car \
             file with [tire])",
        )?;
        for (what, x) in [
            ("steering-wheel angle (rad)", input.steer_wheel_rad),
            ("drive force (N)", input.drive_n),
        ] {
            if let Some(x) = x.filter(|x| !x.is_finite()) {
                return Err(format!("{what} {x}: not finite"));
            }
        }
        h.input = input;
        Ok(())
    }

    /// The contact of corner `k`: its kinematics for the tyre law, the wheel's outboard axis
    /// and the normal load `fz` (N).
    pub(super) fn contact(&self, k: usize, fz: f64) -> Kinematics {
        let w = &self.wheels[k];
        let (_, a, cp) = self.wheel_geometry(w);
        let pen = (self.road_z[k] - cp.z).max(0.0);
        let p = cp + V::Z * pen;
        let axis = if w.right { -a } else { a };
        let h = self.handling.as_ref();
        // The wheel's material point at the contact point: the upright's motion and the
        // wheel's spin relative to it.
        let centre = self.vel_at(w.upright, p);
        let (c, _, _) = self.wheel_geometry(w);
        let omega_u = self.body(w.upright).angvel();
        let rel = h.map_or(0.0, |h| h.spin[k]) - omega_u.dot(axis);
        let slip = centre + axis.cross(p - c) * rel;
        if let Some(h) = h.filter(|h| h.spec.rigid_kinematics) {
            // A rigid car's tyre: the chassis's heading turned by the nominal steer (front),
            // level; the chassis's own velocity at the contact point; the rim's rolling speed
            // along that heading.
            let steer = if k < 2 {
                h.road_wheel_angle(h.sw.0)
            } else {
                0.0
            };
            let psi = self.heading() + steer;
            let heading = V::new(psi.cos(), psi.sin(), 0.0);
            let own = axis.cross(V::Z).normalize();
            let rolling = (slip - centre).dot(own);
            let chassis = self.vel_at(self.chassis, p);
            let v_c = V::new(chassis.x, chassis.y, 0.0);
            return Kinematics {
                normal: Vector3::z(),
                axis_left: Vector3::new(-psi.sin(), psi.cos(), 0.0),
                point: n(p),
                slip_velocity: n(v_c + heading * rolling),
                centre_velocity: n(v_c),
                fz,
            };
        }
        Kinematics {
            normal: Vector3::z(),
            axis_left: n(axis),
            point: n(p),
            slip_velocity: n(slip),
            centre_velocity: n(centre),
            fz,
        }
    }

    /// The chassis's absolute heading, rad (left positive; the start's is zero).
    pub(super) fn heading(&self) -> f64 {
        self.yaw()
    }

    /// The chassis's forward speed (m/s) at its centre of mass.
    fn forward_speed(&self) -> f64 {
        let psi = self.heading();
        let vel = self.body(self.chassis).linvel();
        vel.x * psi.cos() + vel.y * psi.sin()
    }

    /// Start the handling run: the car rolling at its start speed, the racks' servos on their
    /// joints, the tyres undeflected, the controllers at rest.
    pub(super) fn reset_handling(
        &mut self,
        named: &[(usize, MultibodyJointHandle)],
    ) -> Result<(), String> {
        let Some(mut h) = self.handling.take() else {
            return Ok(());
        };
        if !self.surfaces.is_empty() {
            return Err(
                "tyres in the road's plane drive on the posts' level road, not on surfaces".into(),
            );
        }
        h.tires.iter_mut().for_each(Tire::reset);
        h.forces = [TireForce::default(); 4];
        h.integral = 0.0;
        h.drive_n = 0.0;
        h.torque = [0.0; 4];
        h.path_error = 0.0;
        h.sw = (0.0, 0.0);
        h.input = crate::plant::DriverInput::default();
        if let Steering::Path(d) = &mut h.spec.steering {
            d.reset();
        }
        h.sw = h.steering_at(0.0);
        for r in &mut h.racks {
            r.handle = named.iter().find(|(j, _)| *j == r.joint).map(|(_, hd)| *hd);
        }
        // The racks' servos: an implicit joint spring at the asked travel.
        for r in &h.racks {
            let hd = r
                .handle
                .ok_or("steering needs the multibody tree (formulation = \"reduced\")")?;
            let (mb, id) = self
                .world
                .multibody_joints
                .get_mut(hd)
                .ok_or("no rack joint")?;
            let link = mb.link_mut(id).ok_or("no rack link")?;
            let x = r.sign * h.rack_travel(h.sw.0);
            let xv = r.sign * h.rack_travel(h.sw.1);
            link.joint.set_spring(
                0,
                super::super::multibody::RACK_K,
                servo_rest(x, xv, r.hold),
            );
            let dof = link.assembly_id();
            mb.damping_mut()[dof] = super::super::multibody::RACK_C;
        }
        // Rolling at the start speed: every body at v0 forward, each wheel spinning at v0 over
        // its loaded radius.
        let v0 = h.spec.speed.eval(0.0, false).0;
        h.spin = std::array::from_fn(|k| v0 / h.loaded_radius[k]);
        h.axial = [0.0; 4];
        if v0 != 0.0 {
            if let Some((_, hd)) = named.first() {
                let (mb, _) = self.world.multibody_joints.get_mut(*hd).ok_or("no tree")?;
                mb.generalized_velocity_mut()[0] += v0;
                super::super::rapier::sync_link_velocities(&mut self.world);
            } else {
                for i in self.carriers().collect::<Vec<_>>() {
                    let b = &mut self.world.bodies[self.bodies[i]];
                    b.set_linvel(b.linvel() + V::new(v0, 0.0, 0.0), false);
                }
            }
        }
        let ch = self.body(self.chassis);
        h.x0 = ch.center_of_mass();
        h.v_prev = ch.linvel();
        h.accel = V::ZERO;
        self.handling = Some(h);
        Ok(())
    }

    /// Before a plant step from `t` of `h` s: the speed controller's torques and the racks'
    /// servo targets at the step's end.
    pub(super) fn handling_inputs(&mut self, t: f64, dt: f64) {
        let speed = self.forward_speed();
        let m = self.statics.mass_kg;
        let g = self.opts.gravity.max(1.0);
        let psi = self.heading();
        let front = {
            let (a, b) = (
                self.wheel_geometry(&self.wheels[0]).0,
                self.wheel_geometry(&self.wheels[1]).0,
            );
            [0.5 * (a.x + b.x), 0.5 * (a.y + b.y)]
        };
        let Some(h) = self.handling.as_mut() else {
            return;
        };
        let w = 2.0 * std::f64::consts::PI * SPEED_HZ;
        let target = h.spec.speed.eval(t, false).0;
        let e = target - speed;
        // PI, critically damped on the car's mass, its integral bounded to 0.8 g.
        let cap = 0.8 * m * g;
        h.integral = (h.integral + e * dt).clamp(-cap / (m * w * w), cap / (m * w * w));
        h.drive_n = if let Some(f) = h.input.drive_n {
            f
        } else if h.spec.coast {
            0.0
        } else {
            (m * (2.0 * w * e + w * w * h.integral)).clamp(-cap, cap)
        };
        let driven: Vec<usize> = (0..4).filter(|&k| h.spec.drive.drives(k)).collect();
        for k in 0..4 {
            h.torque[k] = if h.drive_n >= 0.0 {
                if driven.contains(&k) {
                    h.drive_n * h.loaded_radius[k] / driven.len() as f64
                } else {
                    0.0
                }
            } else {
                h.drive_n * h.brake_share[k] * h.loaded_radius[k]
            };
        }
        // The racks' targets at the step's end.
        let (ratio, wheelbase) = (h.ratio, h.wheelbase);
        if let Steering::Path(d) = &mut h.spec.steering {
            let x0 = [h.x0.x, h.x0.y];
            let (delta, err) = d.steer(
                [front[0] - x0[0], front[1] - x0[1]],
                psi,
                speed,
                wheelbase,
                dt,
            );
            // A steering-wheel angle set from outside over the driver's (whose path error
            // is still reported: path following by the caller).
            h.sw = match h.input.steer_wheel_rad {
                Some(sw) => (sw, 0.0),
                None => (ratio * delta, (ratio * delta - h.sw.0) / dt),
            };
            h.path_error = err;
        } else if let Some(sw) = h.input.steer_wheel_rad {
            h.sw = (sw, 0.0);
        } else {
            h.sw = h.steering_at(t + dt);
        }
        let targets: Vec<(MultibodyJointHandle, f64)> = h
            .racks
            .iter()
            .filter_map(|r| {
                let x = r.sign * h.rack_travel(h.sw.0);
                let xv = r.sign * h.rack_travel(h.sw.1);
                r.handle.map(|hd| (hd, servo_rest(x, xv, r.hold)))
            })
            .collect();
        for (hd, rest) in targets {
            if let Some((mb, id)) = self.world.multibody_joints.get_mut(hd) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint
                        .set_spring(0, super::super::multibody::RACK_K, rest);
                }
            }
        }
    }

    /// The tyres' in-plane forces and the wheels' drive and brake torques, added to the
    /// bodies before a rapier step; `fz` the normal loads just applied.
    pub(super) fn apply_handling(&mut self, fz: [f64; 4]) {
        if self.handling.is_none() {
            return;
        }
        let kin: Vec<Kinematics> = (0..4).map(|k| self.contact(k, fz[k])).collect();
        let h = self.handling.as_mut().expect("handling");
        let forces: Vec<TireForce> = (0..4).map(|k| h.tires[k].force(&kin[k])).collect();
        let (torque, spin, inertia) = (h.torque, h.spin, h.spin_inertia);
        h.forces[..4].copy_from_slice(&forces[..4]);
        let mut axial = [0.0; 4];
        for k in 0..4 {
            let w = self.wheels[k].clone();
            let f = &forces[k];
            // The wheel's own spin axis, left-pointing (a rigid car's tyre axes are not it).
            let (c, own, _) = self.wheel_geometry(&w);
            let a = if w.right { -own } else { own };
            let p = v(&kin[k].point);
            let (fv, mv) = (v(&f.force), v(&f.moment));
            // The tyre's force and moment on the wheel; their moment about the spin axis
            // turns the wheel (its own state), not the upright.
            axial[k] = a.dot((p - c).cross(fv) + mv) + torque[k];
            self.push(w.link, fv, p);
            self.torque(w.link, mv - a * (a.dot((p - c).cross(fv) + mv)));
            if torque[k] != 0.0 {
                // Drive: the shaft's reaction on the chassis; brake: the caliper's on the
                // upright.
                let t = a * torque[k];
                if torque[k] > 0.0 {
                    self.torque(self.chassis, -t);
                } else {
                    self.torque(w.upright, -t);
                }
            }
            // The spinning wheel turned with its upright: the bearing's reaction.
            let omega_u = self.body(w.upright).angvel();
            self.torque(w.upright, -omega_u.cross(a) * (inertia[k] * spin[k]));
        }
        if let Some(h) = self.handling.as_mut() {
            h.axial = axial;
        }
    }

    /// After a rapier step of `hs` s: each tyre's deflections advanced with the new state.
    pub(super) fn advance_tires(&mut self, hs: f64) {
        if self.handling.is_none() {
            return;
        }
        // The spins first (symplectic: the tyres then see the new spin).
        if let Some(h) = self.handling.as_mut() {
            for k in 0..4 {
                h.spin[k] += h.axial[k] / h.spin_inertia[k] * hs;
            }
        }
        let kin: Vec<Kinematics> = (0..4)
            .map(|k| self.contact(k, self.tire_force(k, 0.0)))
            .collect();
        let h = self.handling.as_mut().expect("handling");
        for (t, k) in h.tires.iter_mut().zip(&kin) {
            t.advance(k, hs);
        }
    }

    /// Close an output step of `dt` s: the chassis's acceleration over it.
    pub(super) fn end_handling_step(&mut self, dt: f64) {
        let vel = self.body(self.chassis).linvel();
        if let Some(h) = self.handling.as_mut() {
            h.accel = (vel - h.v_prev) / dt;
            h.v_prev = vel;
        }
    }

    /// The handling signals now ([`SIGNALS`], then per corner [`CORNER_SIGNALS`]).
    pub(super) fn handling_outputs(&self, vals: &mut Vec<f64>) {
        let Some(h) = &self.handling else {
            return;
        };
        let ch = self.body(self.chassis);
        let psi = self.heading();
        let (c, s) = (psi.cos(), psi.sin());
        let vel = ch.linvel();
        let (vx, vy) = (vel.x * c + vel.y * s, -vel.x * s + vel.y * c);
        let (ax, ay) = (
            h.accel.x * c + h.accel.y * s,
            -h.accel.x * s + h.accel.y * c,
        );
        let p = ch.center_of_mass() - h.x0;
        let rack = h.rack_travel(h.sw.0);
        // The racks' servo forces along the car's y, and what they ask of the steering wheel.
        let mut rack_force = 0.0;
        for r in &h.racks {
            let chp = ch.position();
            let axis = ch.rotation() * V::Y * r.sign;
            let now = self.body(r.link).translation();
            let design = chp.transform_point(v(&r.local));
            let x = (now - design).dot(axis);
            let xv = (self.body(r.link).linvel() - ch.velocity_at_point(now)).dot(axis);
            let rest = servo_rest(
                r.sign * h.rack_travel(h.sw.0),
                r.sign * h.rack_travel(h.sw.1),
                r.hold,
            );
            use super::super::multibody::{RACK_C, RACK_K};
            rack_force += r.sign * (RACK_K * (rest - x) - RACK_C * xv);
        }
        let torque = if h.gain != 0.0 {
            rack_force / (h.ratio * h.gain)
        } else {
            0.0
        };
        vals.extend([
            vx,
            p.x,
            p.y,
            psi,
            ch.angvel().z,
            ay,
            ax,
            vy.atan2(vx.abs().max(1e-9)),
            h.sw.0.to_degrees(),
            h.road_wheel_angle(h.sw.0).to_degrees(),
            (h.wheelbase * ch.angvel().z / vx.abs().max(0.1)).to_degrees(),
            rack,
            rack_force,
            torque,
            h.drive_n,
            h.path_error,
        ]);
        for (k, f) in h.forces.iter().enumerate() {
            let (px, py) = h.tires[k].peak_forces(self.tire_force(k, 0.0), f.gamma);
            vals.extend([f.alpha.to_degrees(), f.kappa, f.mz, px, py]);
        }
    }
}
