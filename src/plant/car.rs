//! The whole car in rapier: a chassis free in six DoF (the multibody's root), four
//! double-wishbone corners with their loops closed, their springs, dampers and stops, the
//! anti-roll bars, and each tyre on a post that follows its own track of the road (the rear
//! ones after the wheelbase delay when the car drives). It starts at the car's static
//! position (`kinematics::car::statics`). Signals: body heave (m, up), pitch (rad, ISO 8855: nose
//! down positive) and roll (rad, left side up), their rates, the CG's vertical acceleration,
//! and per corner (`fl_`, `fr_`, `rl_`, `rr_`) the road, the body's vertical velocity over
//! the wheel, the actuator's force, tyre force, suspension deflection
//! (body minus wheel, from static), camber and toe (each wheel's own: top out and toe-in
//! positive), every element's force, and the largest loop gap.
//!
//! Actuators `fl`, `fr`, `rl`, `rr`: one per corner along its `wb:actuator` line, else its
//! main spring's, pushing its ends apart (N, positive extends).
//!
//! Inertial loads: a longitudinal and a lateral acceleration in time (m/s², ISO 8855: forward
//! and left) load every link with its d'Alembert force −m·a at its centre of mass. They need
//! the contact patches held ([`CarPlant::hold_patches`]): pads hold each patch where it stood
//! at the start, in x and y, through a spring of the tyre's horizontal stiffness, as on a
//! kinematics-and-compliance rig (not a handling tyre). When the car brakes (a_x < 0) the
//! brakes are locked: a pad holds the upright's point at the patch. Otherwise it holds the
//! contact point and the force's moment about the spin axis goes through the drive shaft to
//! the chassis (all four wheels driven, inboard): the wheel does not spin under it.

mod driver;
mod handling;

pub use driver::{Path, PathDriver};
pub use handling::{linearised, HandlingSpec, Steering};

use std::sync::Arc;

use nalgebra::{Rotation3, Vector3};
use rapier3d_f64::prelude::*;

use super::rapier::{
    bodies_energy, carriers, element_drawing, n, post_tire_force, quat, rapier_world, v,
    wheel_geometry, Contact, Ends, Options, V,
};
use super::road_surface::RoadSurface;
use super::{Plant, WheelSite};
use crate::kinematics::car::CarStatics;
use crate::kinematics::linkage::{camber_deg, toe_deg};
use crate::model::car::{mirror, CarSpec, SteeringSpec, CORNERS};
use crate::model::mechanism::{Element, Mechanism};
use crate::road::{Shape, Side, WheelRoad};

#[derive(Debug, Clone)]
struct Wheel {
    link: usize,
    radius: f64,
    stiffness: f64,
    damping: f64,
    /// Spin axis (outboard) and centre in the wheel body's frame.
    axis: V,
    centre: V,
    /// Right side (centre at negative y in the chassis frame): its axis is mirrored y → −y
    /// before camber and toe are read, so both sides read in their own sense.
    right: bool,
    /// The link the wheel spins on (its upright), and the point of it at the contact patch at
    /// the start, in its frame (what a pad holds when the brake is locked).
    upright: usize,
    pad_local: V,
    /// The wheel centre and the contact patch in the chassis frame at the start (for the
    /// deflection and the patch's motion).
    start_local: Vector3<f64>,
    patch_local: Vector3<f64>,
}

/// Reduced coordinates, the default (`formulation = "reduced"`): the chassis the root of one
/// rapier multibody tree holding every corner (each wheel folded into its upright), the loops
/// closed by impulse ball joints; 3 rapier steps of one substep and 4 Gauss–Seidel iterations
/// per step, the forces and the road evaluated before each rapier step (rapier's own substeps
/// would hold them: a first-order error, 0.64 % in tyre force at 1 ms on a post jump with 2 × 2
/// against 0.044 % with 3 × 1), the dampers fed the velocity at the state's time, a road jump's
/// step given the mean tyre spring and nothing carried across it, the links' velocities brought
/// to the step's end ([`super::rapier::step_world`]), no position-stabilisation pass (a sweep
/// in the joints' order that breaks the mirror). Figures against MuJoCo and the converged
/// answer: the manual's "The whole car".
pub fn tree_options(gravity: f64) -> Options {
    Options {
        gravity,
        multibody_tree: true,
        solver_iterations: 1,
        pgs_iterations: 4,
        force_steps: 3,
        predict_velocity: true,
        stabilization_iterations: Some(0),
        ..Options::default()
    }
}

/// The tree for a car whose tyres grip in the road's plane ([`tree_options`] with 8
/// Gauss–Seidel iterations): its loops close to 1e-9 m instead of 5e-7 m, which the tyres'
/// slip angles need (a loop gap turns a wheel by gap/arm: at 2 iterations a left and a right
/// step steer mirror to 5e-6 of their peaks, at 8 to 1e-10), for about 7 % more time.
pub fn handling_options(gravity: f64) -> Options {
    Options {
        pgs_iterations: 8,
        ..tree_options(gravity)
    }
}

/// Maximal coordinates (`formulation = "maximal"`): every link its own rigid body, every
/// joint and loop an impulse constraint; 3 rapier steps per step, forces, road and damper
/// velocities as for the tree, 16 solver iterations, no position-stabilisation pass. Within
/// 0.015 % (attitude) and 0.025 % (tyre forces) of MuJoCo's converged answer at dt 1 ms, about
/// 3× the tree's speed; but a symmetric input rolls it by 1.3e-8 rad and its loops open by up
/// to 2e-6 m, which turns the toe by some 1e-3° (manual: "The whole car").
pub fn maximal_options(gravity: f64) -> Options {
    Options {
        gravity,
        multibody_tree: false,
        solver_iterations: 1,
        pgs_iterations: 16,
        force_steps: 3,
        predict_velocity: true,
        stabilization_iterations: Some(0),
        ..Options::default()
    }
}

/// The driver's natural frequency holding the car on its road (speed, lane and heading) on
/// surfaces, Hz (critically damped): soft beside the ride's 1–2 Hz.
const DRIVER_HZ: f64 = 0.5;

/// The rapier car.
pub struct CarPlant {
    mech: Arc<Mechanism>,
    opts: Options,
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    start: Vec<(Vector3<f64>, Rotation3<f64>)>,
    wheels: Vec<Wheel>,
    elements: Vec<(Ends, Element, f64)>,
    /// Anti-roll bars: drop-link ends on the arms, their points in the chassis frame at
    /// design, and the rate at the drop links (N/m).
    arbs: Vec<(Ends, Ends, f64)>,
    loops: Vec<Ends>,
    names: Vec<String>,
    sites: Vec<WheelSite>,
    road_z: [f64; 4],
    road_v: [f64; 4],
    prev_vz: f64,
    az: f64,
    /// The chassis at the start: CG and rotation.
    cg0: Vector3<f64>,
    rot0: Rotation3<f64>,
    pub statics: CarStatics,
    /// Each element's force at the start, N (the springs' colour scale in the 3D view).
    start_forces: Vec<f64>,
    /// Held contact patches: stiffness (N/m), damping (N·s/m) and each pad's (x, y), m.
    pads: Option<(f64, f64, [[f64; 2]; 4])>,
    /// The road as a surface under each wheel (surface contact; empty on posts).
    surfaces: Vec<RoadSurface>,
    /// On surfaces with free patches, the driver: the tyres roll free and slide sideways
    /// without friction, so the slopes' pushes would carry the car off its road; a force and a
    /// yaw moment on the chassis at its CG (no pitch or roll moment) hold its speed, lane and
    /// heading, soft beside the ride ([`DRIVER_HZ`]). The car's yaw inertia, kg·m², when on.
    driver: Option<f64>,
    /// Something a step could not do (a contact query that failed): reported as divergence.
    fault: Option<String>,
    /// The chassis link.
    chassis: usize,
    /// The link whose body carries each link (a folded wheel's is its upright's).
    host: Vec<usize>,
    /// Per corner an actuator along its `wb:actuator` line (else its main spring's), pushing
    /// its ends apart (N, positive extends), and its force now.
    acts: Vec<Ends>,
    act_names: Vec<String>,
    act_n: [f64; 4],
    /// Longitudinal and lateral acceleration in time, m/s², and their values now.
    accel: [Shape; 2],
    accel_now: [f64; 2],
    /// The chassis's pitch and roll rates a step ago, rad/s, and their derivatives.
    prev_rates: [f64; 2],
    ang_acc: [f64; 2],
    /// The velocities the dampers see ([`Self::vel_at`]; nothing kept at the start and after
    /// a jump).
    carried: super::rapier::CarriedVelocity,
    /// Each tyre damper's impulse of a road jump not yet delivered, N·s (up): on the tree it
    /// goes as a force over the next rapier step (an impulse on a link's rigid body is lost:
    /// rapier writes a tree's link velocities from its generalized ones).
    pending_impulse: [f64; 4],
    /// Each post's road jump at the start of the coming step, m (the step's tyre spring is the
    /// mean of the post before and after it; with `predict_velocity`).
    pending_jump: [f64; 4],
    /// Each corner's hardpoints, for the 3D view.
    drawings: Vec<super::CornerDrawing>,
    /// The bushed joints (their implicit parts; the bushings' forces are the mechanism's).
    bushed: Vec<super::bushing::BushedJoint>,
    /// Tyres in the road's plane, steering and speed control, when the car handles.
    handling: Option<handling::Handling>,
    /// The car's steering and its front corner (the rack's kinematics), when it steers.
    steering: Option<SteeringSpec>,
    front_template: Option<Mechanism>,
}
/// A copy in the present state ([`Plant::duplicate`]): every field, rapier's world by
/// `copy_world`.
impl Clone for CarPlant {
    fn clone(&self) -> Self {
        CarPlant {
            mech: self.mech.clone(),
            opts: self.opts.clone(),
            world: super::rapier::copy_world(&self.world),
            bodies: self.bodies.clone(),
            start: self.start.clone(),
            wheels: self.wheels.clone(),
            elements: self.elements.clone(),
            arbs: self.arbs.clone(),
            loops: self.loops.clone(),
            names: self.names.clone(),
            sites: self.sites.clone(),
            road_z: self.road_z,
            road_v: self.road_v,
            prev_vz: self.prev_vz,
            az: self.az,
            cg0: self.cg0,
            rot0: self.rot0,
            statics: self.statics.clone(),
            start_forces: self.start_forces.clone(),
            pads: self.pads,
            surfaces: self.surfaces.clone(),
            driver: self.driver,
            fault: self.fault.clone(),
            chassis: self.chassis,
            host: self.host.clone(),
            acts: self.acts.clone(),
            act_names: self.act_names.clone(),
            act_n: self.act_n,
            accel: self.accel.clone(),
            accel_now: self.accel_now,
            prev_rates: self.prev_rates,
            ang_acc: self.ang_acc,
            carried: self.carried.clone(),
            drawings: self.drawings.clone(),
            bushed: self.bushed.clone(),
            pending_impulse: self.pending_impulse,
            pending_jump: self.pending_jump,
            handling: self.handling.clone(),
            steering: self.steering.clone(),
            front_template: self.front_template.clone(),
        }
    }
}

impl CarPlant {
    /// Build the car from its description and its front and rear left corners.
    pub fn new(
        spec: &CarSpec,
        front: &Mechanism,
        rear: &Mechanism,
        opts: Options,
    ) -> Result<Self, String> {
        Self::with_handling(spec, front, rear, opts, None)
    }

    /// [`CarPlant::new`], with tyres that grip in the road's plane, steering and speed
    /// control when `handling` is given.
    pub fn with_handling(
        spec: &CarSpec,
        front: &Mechanism,
        rear: &Mechanism,
        opts: Options,
        handling: Option<HandlingSpec>,
    ) -> Result<Self, String> {
        let mech = crate::kinematics::car::assemble(spec, front, rear)?;
        super::bushing::check(&mech)?;
        // On bushed corners the static position is the linkage's and the rubber's together.
        let (st, bushed_motions) = if mech.bushings.is_empty() {
            (
                crate::kinematics::car::statics(spec, front, rear, opts.gravity)?,
                None,
            )
        } else {
            let (st, mo) = crate::kinematics::car::statics_with_bushings(&mech, opts.gravity)?;
            (st, Some(mo))
        };
        // Every link's frame at the static position: each corner's template solved at its
        // travel, placed and mirrored as assembled, then carried by the chassis's pose.
        let c0 = Vector3::new(0.0, 0.0, spec.cg_height_m);
        let rot = crate::model::car::attitude(st.roll_rad, st.pitch_rad, 0.0);
        let to_world = |p: &Vector3<f64>| c0 + Vector3::new(0.0, 0.0, st.heave_m) + rot * (p - c0);
        let mut start: Vec<(Vector3<f64>, Rotation3<f64>)> = mech
            .links
            .iter()
            .map(|l| (l.frame_origin, l.frame_rot))
            .collect();
        start[1] = (to_world(&mech.links[1].frame_origin), rot);
        let chassis_link = mech.free_chassis().ok_or("the car has no free chassis")?;
        let (mut drawings, mut act_lines) = (Vec::new(), Vec::new());
        for (k, prefix) in CORNERS.iter().enumerate() {
            let pl = crate::model::car::Placement::of(spec, front, rear, k)?;
            let m = pl.template;
            let g = crate::kinematics::linkage::Geometry::from_mechanism(m)?;
            let roles = crate::kinematics::linkage::Roles::find(m, &g)?;
            // The template's links as assembled: its rig chassis is the car's chassis.
            let in_car = |l: usize| -> Result<usize, String> {
                if Some(l) == m.rig_chassis() {
                    return Ok(chassis_link);
                }
                mech.link(&format!("{prefix}_{}", m.links[l].name))
                    .ok_or_else(|| {
                        format!("{prefix}: link '{}' is not in the car", m.links[l].name)
                    })
            };
            // The actuator's line: its `wb:actuator`, else the main spring's.
            let line = m
                .actuator
                .as_ref()
                .or(m.coilover.as_ref().map(|c| &c.line))
                .ok_or_else(|| format!("{prefix}: the corner has no actuator or spring line"))?;
            act_lines.push((
                in_car(line.link1)?,
                in_car(line.link2)?,
                pl.point(&line.point1),
                pl.point(&line.point2),
            ));
            drawings.push(super::CornerDrawing::of(
                &g,
                &roles,
                |q| pl.point(q),
                in_car,
            )?);
            let p =
                crate::kinematics::linkage::Solver::new(g.clone()).solve_travel(st.travel_m[k])?;
            for (i, l) in m.links.iter().enumerate() {
                let Some(ci) = mech.link(&format!("{prefix}_{}", l.name)) else {
                    continue;
                };
                let (o, r) = match roles.motion(i, &g, &p) {
                    Some(mo) => (mo.apply(&l.frame_origin), mo.rot * l.frame_rot),
                    None => (l.frame_origin, l.frame_rot),
                };
                start[ci] = (to_world(&pl.point(&o)), rot * pl.rotation(&r));
            }
        }
        if let Some(mo) = &bushed_motions {
            for (i, l) in mech.links.iter().enumerate() {
                if i != mech.root {
                    start[i] = (mo[i].apply(&l.frame_origin), mo[i].rot * l.frame_rot);
                }
            }
        }
        // Each wheel folded into its upright when that is exact (`wheel_merge`: no torque
        // about its spin axis acts on it; the pads' moments about it go elsewhere).
        let mut host: Vec<usize> = (0..mech.links.len()).collect();
        if opts.merge_wheel {
            for t in &mech.tires {
                if let Ok((w, up)) = super::rapier::wheel_merge_link(&mech, t.link) {
                    host[w] = up;
                }
            }
        }
        // Points of a link in the frame of the body that carries it.
        let local = |l: usize, p: &Vector3<f64>| {
            let link = &mech.links[host[l]];
            v(&(link.frame_rot.inverse() * (p - link.frame_origin)))
        };
        let ends = |l1: usize, l2: usize, p1: &Vector3<f64>, p2: &Vector3<f64>| Ends {
            l1,
            l2,
            p1: local(l1, p1),
            p2: local(l2, p2),
        };
        let elements = mech
            .elements
            .iter()
            .map(|e| {
                (
                    ends(e.line.link1, e.line.link2, &e.line.point1, &e.line.point2),
                    e.clone(),
                    (e.line.point1 - e.line.point2).norm(),
                )
            })
            .collect();
        let arbs = mech
            .antiroll_bars
            .iter()
            .map(|a| {
                (
                    ends(a.link1, a.chassis, &a.point1, &a.point1),
                    ends(a.link2, a.chassis, &a.point2, &a.point2),
                    a.stiffness(),
                )
            })
            .collect();
        let loops = mech
            .loops
            .iter()
            .map(|l| ends(l.link1, l.link2, &l.point, &l.point))
            .collect();
        let acts: Vec<Ends> = act_lines
            .iter()
            .map(|(l1, l2, p1, p2)| ends(*l1, *l2, p1, p2))
            .collect();
        let wheels: Vec<Wheel> = mech
            .tires
            .iter()
            .enumerate()
            .map(|(k, t)| -> Result<Wheel, String> {
                let j = mech
                    .parent_joint(t.link)
                    .ok_or("a tyre's wheel has no joint to spin on")?;
                let l = &mech.links[host[t.link]];
                let (so, _) = start[t.link];
                let (co, cr) = start[1];
                let (_, hr) = start[host[t.link]];
                // The spin axis made to point outboard (away from the chassis's centre
                // plane), whichever way the URDF's joint axis turns: each wheel's angles are
                // read from its outboard axis.
                let start_local = cr.inverse() * (so - co);
                let mut axis = l.frame_rot.inverse() * j.axis;
                if (cr.inverse() * (hr * axis)).y * start_local.y < 0.0 {
                    axis = -axis;
                }
                let (uo, ur) = start[j.parent];
                let pad_local = ur.inverse() * (Vector3::from(st.contact_m[k]) - uo);
                Ok(Wheel {
                    link: t.link,
                    upright: j.parent,
                    pad_local: v(&pad_local),
                    radius: t.radius,
                    stiffness: t.stiffness,
                    damping: t.damping,
                    axis: v(&axis),
                    centre: local(t.link, &mech.links[t.link].frame_origin),
                    right: start_local.y < 0.0,
                    start_local,
                    patch_local: cr.inverse() * (Vector3::from(st.contact_m[k]) - co),
                })
            })
            .collect::<Result<_, String>>()?;
        let mut names: Vec<String> = [
            "heave_m",
            "pitch_rad",
            "roll_rad",
            "heave_vz_mps",
            "pitch_rate_radps",
            "roll_rate_radps",
            "cg_az_mps2",
            "pitch_acc_radps2",
            "roll_acc_radps2",
            "accel_x_mps2",
            "accel_y_mps2",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for p in CORNERS {
            for s in [
                "road_z_m",
                "body_vz_mps",
                "actuator_force_n",
                "tire_force_n",
                "tire_fx_n",
                "tire_fy_n",
                "susp_defl_m",
                "camber_deg",
                "toe_deg",
                "patch_dx_m",
                "patch_dy_m",
            ] {
                names.push(format!("{p}_{s}"));
            }
        }
        for e in &mech.elements {
            names.push(format!("{}_force_n", e.line.name));
        }
        names.push("loop_error_m".into());
        if handling.is_some() {
            names.extend(handling::SIGNALS.iter().map(|s| s.to_string()));
            for p in CORNERS {
                for s in handling::CORNER_SIGNALS {
                    names.push(format!("{p}_{s}"));
                }
            }
        }
        // Measured from the front axle, as the lumped models' are: a road feature reaches the
        // front wheels of the car and of its 7-DOF at the same time.
        let front_axle = 0.5 * (st.contact_m[0][0] + st.contact_m[1][0]);
        let sites = (0..4)
            .map(|k| WheelSite {
                x_m: st.contact_m[k][0] - front_axle,
                side: if k % 2 == 0 { Side::Left } else { Side::Right },
            })
            .collect();
        let chassis = chassis_link;
        let mech = Arc::new(mech);
        let (mut world, bodies, named) = rapier_world(&mech, &host, &start, &opts, None, 1e-3)?;
        let mut bushed = super::bushing::bushed_joints(&mech);
        super::bushing::attach(&mut bushed, &mut world, &named, true);
        let cg0 = to_world(&c0);
        let mut p = CarPlant {
            mech,
            opts,
            world,
            bodies,
            start,
            wheels,
            elements,
            arbs,
            loops,
            names,
            sites,
            road_z: [0.0; 4],
            road_v: [0.0; 4],
            prev_vz: 0.0,
            az: 0.0,
            cg0,
            rot0: rot,
            statics: st,
            start_forces: Vec::new(),
            pads: None,
            surfaces: Vec::new(),
            driver: None,
            fault: None,
            chassis,
            host,
            acts,
            act_names: CORNERS.iter().map(|c| c.to_string()).collect(),
            act_n: [0.0; 4],
            accel: [Shape::Flat, Shape::Flat],
            accel_now: [0.0; 2],
            prev_rates: [0.0; 2],
            ang_acc: [0.0; 2],
            carried: Default::default(),
            pending_impulse: [0.0; 4],
            pending_jump: [0.0; 4],
            drawings,
            bushed,
            handling: None,
            steering: spec.steering.clone(),
            front_template: spec.steering.as_ref().map(|_| front.clone()),
        };
        if let Some(h) = handling {
            p.handling = Some(handling::Handling::new(&p, h)?);
        }
        p.start_forces = p
            .elements
            .iter()
            .map(|(ends, el, l0)| el.force(l0 - p.line(ends).0, 0.0).0)
            .collect();
        Ok(p)
    }

    /// Hold the contact patches where they stand at the start, in x and y, through a spring
    /// of `stiffness` N/m (damped near critically for a quarter of the car's mass), and load
    /// the car with `accel` (longitudinal, lateral; m/s² in time).
    pub fn hold_patches(&mut self, stiffness: f64, accel: [Shape; 2]) {
        let c = 2.0 * (stiffness * 0.25 * self.statics.mass_kg).sqrt();
        let xy = |k: usize| [self.statics.contact_m[k][0], self.statics.contact_m[k][1]];
        self.pads = Some((stiffness, c, [xy(0), xy(1), xy(2), xy(3)]));
        self.accel = accel;
    }

    /// A held patch's horizontal force on the tyre, N (x, y; none when lifted off).
    fn pad_force(&self, k: usize, vertical: f64) -> [f64; 2] {
        let Some((kp, cp, anchor)) = &self.pads else {
            return [0.0; 2];
        };
        if vertical <= 0.0 {
            return [0.0; 2];
        }
        let w = &self.wheels[k];
        let p = self.pad_point(k);
        let v = self.vel_at(w.upright, p);
        [
            -kp * (p.x - anchor[k][0]) - cp * v.x,
            -kp * (p.y - anchor[k][1]) - cp * v.y,
        ]
    }

    /// Whether the car brakes now (the pads' longitudinal force through locked brakes).
    fn braking(&self) -> bool {
        self.accel_now[0] < 0.0
    }

    /// Where pad `k` holds its tyre, world: braking, the upright's point at the patch (the
    /// wheel locked to it); otherwise the contact point (the wheel turns under it, held by
    /// its drive shaft).
    fn pad_point(&self, k: usize) -> V {
        let w = &self.wheels[k];
        if self.braking() {
            self.point(w.upright, w.pad_local)
        } else {
            self.wheel_geometry(w).2
        }
    }

    fn body(&self, l: usize) -> &RigidBody {
        &self.world.bodies[self.bodies[l]]
    }

    /// The velocity of link `l`'s point `p` (world) at the state's time
    /// ([`super::rapier::CarriedVelocity`]).
    fn vel_at(&self, l: usize, p: V) -> V {
        self.carried.at(l, self.body(l), p)
    }

    /// One rapier step of `h` s, its velocities kept for [`Self::vel_at`] when the car
    /// predicts them and `carry` (false for a step that delivers an impulse).
    fn rapier_step(&mut self, h: f64, carry: bool) {
        let keep = self.opts.predict_velocity && carry;
        self.carried.step(&mut self.world, &self.bodies, h, keep);
    }

    fn point(&self, l: usize, p: V) -> V {
        self.body(l).position().transform_point(p)
    }

    /// Length (m), extension rate (m/s), unit direction (end 2 → end 1) and ends of a line.
    fn line(&self, e: &Ends) -> (f64, f64, V, V, V) {
        let (p1, p2) = (self.point(e.l1, e.p1), self.point(e.l2, e.p2));
        let d = p1 - p2;
        let len = d.length();
        let u = d / len;
        let rate = u.dot(self.vel_at(e.l1, p1) - self.vel_at(e.l2, p2));
        (len, rate, u, p1, p2)
    }

    fn push(&mut self, link: usize, f: V, p: V) {
        super::rapier::push(&mut self.world.bodies[self.bodies[link]], f, p);
    }

    /// A wheel's centre, axis and lowest rim point, world.
    fn wheel_geometry(&self, w: &Wheel) -> (V, V, V) {
        wheel_geometry(self.body(w.link), w.centre, w.axis, w.radius)
    }

    /// A tyre's force on its wheel `lead` s ahead: the vector (N; up on a post, along the
    /// surface's normal on a surface), where it acts (world) and its size (N; none when lifted
    /// off).
    fn tire_push(&self, k: usize, lead: f64) -> (V, V, f64) {
        self.tire_push_below(k, lead, 0.0)
    }

    /// [`Self::tire_push`] with post `k` `drop` m lower (no effect on a surface).
    fn tire_push_below(&self, k: usize, lead: f64, drop: f64) -> (V, V, f64) {
        let w = &self.wheels[k];
        let (c, _, cp) = self.wheel_geometry(w);
        if let Some(s) = self.surfaces.get(k) {
            return s
                .force(w.stiffness, w.damping, lead)
                .unwrap_or((V::ZERO, cp, 0.0));
        }
        let rate = self.road_v[k] - self.vel_at(w.link, c).z;
        let pen = self.road_z[k] - drop - cp.z + rate * lead;
        let f = post_tire_force(w.stiffness, w.damping, pen, rate);
        (V::new(0.0, 0.0, f), cp, f)
    }

    /// A tyre's force, N, `lead` s ahead (see [`Self::tire_push`]).
    fn tire_force(&self, k: usize, lead: f64) -> f64 {
        self.tire_push(k, lead).2
    }

    /// The rise of a drop-link point relative to the chassis (chassis frame), m.
    fn rise(&self, e: &Ends) -> f64 {
        let p = self.point(e.l1, e.p1);
        let ch = self.body(e.l2).position();
        let local = ch.inverse_transform_point(p);
        local.z - e.p2.z
    }

    /// The rate of [`Self::rise`], m/s.
    fn rise_rate(&self, e: &Ends) -> f64 {
        let p = self.point(e.l1, e.p1);
        let up = self.body(e.l2).rotation() * V::Z;
        up.dot(self.vel_at(e.l1, p) - self.vel_at(e.l2, p))
    }

    fn apply_forces(&mut self, h: f64) {
        for hd in &self.bodies {
            if let Some(b) = self.world.bodies.get_mut(*hd) {
                b.reset_forces(false);
                b.reset_torques(false);
            }
        }
        for (l, f, p, t) in
            super::bushing::step_loads(&self.mech, &self.bushed, &mut self.world, &self.bodies, h)
        {
            self.push(l, f, p);
            self.world.bodies[self.bodies[l]].add_torque(t, false);
        }
        let n_sub = self.opts.solver_iterations.max(1);
        let lead = (n_sub as f64 - 1.0) / (2.0 * n_sub as f64) * h;
        for k in 0..self.elements.len() {
            let (ends, el, l0) = &self.elements[k];
            let (len, rate, u, p1, p2) = self.line(ends);
            // Springs and stops: the mean force over the substeps along the current velocity
            // (a held force lags the substepped motion); dampers at the current rate.
            let f = if matches!(el.kind, crate::model::mechanism::ElementKind::Damper { .. }) {
                el.force(l0 - len, -rate).0
            } else {
                (0..n_sub)
                    .map(|i| {
                        el.force(l0 - len - rate * h * i as f64 / n_sub as f64, -rate)
                            .0
                    })
                    .sum::<f64>()
                    / n_sub as f64
            };
            let (l1, l2) = (ends.l1, ends.l2);
            self.push(l1, u * f, p1);
            self.push(l2, -u * f, p2);
        }
        for k in 0..4 {
            let f = self.act_n[k];
            if f != 0.0 {
                let e = self.acts[k];
                let (_, _, u, p1, p2) = self.line(&e);
                self.push(e.l1, u * f, p1);
                self.push(e.l2, -u * f, p2);
            }
        }
        for k in 0..self.arbs.len() {
            let (a, b, rate) = self.arbs[k];
            // The mean force over the substeps along the current velocity, as for the springs
            // (a force held from the step's start lags the motion and feeds it energy).
            let f = rate
                * (self.rise(&a) - self.rise(&b)
                    + (self.rise_rate(&a) - self.rise_rate(&b)) * lead);
            let up = self.body(a.l2).rotation() * V::Z;
            let (pa, pb) = (self.point(a.l1, a.p1), self.point(b.l1, b.p1));
            // Down on the side that rose more, up on the other; the reverse on the chassis.
            self.push(a.l1, -up * f, pa);
            self.push(a.l2, up * f, pa);
            self.push(b.l1, up * f, pb);
            self.push(b.l2, -up * f, pb);
        }
        let mut fz = [0.0; 4];
        for (k, fzk) in fz.iter_mut().enumerate() {
            let (mut fv, at, mut f) = self.tire_push(k, lead);
            let jump = std::mem::take(&mut self.pending_jump[k]);
            if jump != 0.0 {
                // The step that starts at a jump: its kick spans half a step before the jump
                // and half after (rapier's step read as a leapfrog's), so the spring is the
                // mean of the two; the damper's impulse c_t·dz below.
                f = 0.5 * (f + self.tire_push_below(k, lead, jump).2);
                fv = V::new(0.0, 0.0, f);
            }
            *fzk = f;
            let (c, axis, cp) = self.wheel_geometry(&self.wheels[k]);
            let link = self.wheels[k].link;
            let kick = std::mem::take(&mut self.pending_impulse[k]) / h;
            self.push(link, fv + V::new(0.0, 0.0, kick), at);
            if self.pads.is_some() {
                let [fx, fy] = self.pad_force(k, f);
                let fh = V::new(fx, fy, 0.0);
                if self.braking() {
                    // Through the locked brake: on the upright where the pad holds it.
                    let up = self.wheels[k].upright;
                    let p = self.pad_point(k);
                    self.push(up, fh, p);
                } else {
                    // On the tyre, its moment about the spin axis through the drive shaft to
                    // the chassis, not into spinning the wheel.
                    self.push(link, fh, cp);
                    let spin = axis * (cp - c).cross(fh).dot(axis);
                    self.torque(link, -spin);
                    self.torque(self.chassis, spin);
                }
            }
        }
        self.apply_handling(fz);
        if let Some(i_zz) = self.driver {
            let w = 2.0 * std::f64::consts::PI * DRIVER_HZ;
            let m = self.statics.mass_kg;
            let yaw = self.yaw();
            let ch = &mut self.world.bodies[self.bodies[self.chassis]];
            let (p, vl, wz) = (
                ch.center_of_mass() - v(&self.cg0),
                ch.linvel(),
                ch.angvel().z,
            );
            let f = -(p * (m * w * w) + vl * (2.0 * m * w));
            ch.add_force(V::new(f.x, f.y, 0.0), false);
            ch.add_torque(
                V::new(0.0, 0.0, -i_zz * (w * w * yaw + 2.0 * w * wz)),
                false,
            );
        }
        // d'Alembert: −m·a on every link at its centre of mass.
        let [ax, ay] = self.accel_now;
        if ax != 0.0 || ay != 0.0 {
            // Once per body: a folded wheel rides on its upright's.
            let carriers: Vec<usize> = self.carriers().collect();
            for i in carriers {
                let b = &mut self.world.bodies[self.bodies[i]];
                let m = b.mass();
                b.add_force(V::new(-m * ax, -m * ay, 0.0), false);
            }
        }
    }

    fn torque(&mut self, link: usize, t: V) {
        self.world.bodies[self.bodies[link]].add_torque(t, false);
    }

    /// The links that carry a rapier body (every moving link, less a folded wheel).
    fn carriers(&self) -> impl Iterator<Item = usize> + '_ {
        carriers(&self.mech, &self.host)
    }

    /// World pose of link `i`'s frame (a folded link rides on its host at its design offset).
    fn link_pose(&self, i: usize) -> rapier3d_f64::math::Pose {
        let (h, k) = (&self.mech.links[self.host[i]], &self.mech.links[i]);
        let offset = rapier3d_f64::math::Pose::from_parts(
            v(&(h.frame_rot.inverse() * (k.frame_origin - h.frame_origin))),
            quat(&(h.frame_rot.inverse() * k.frame_rot)),
        );
        *self.body(i).position() * offset
    }

    /// A design point (car frame) carried by link `l`'s motion since design, world.
    fn moved(&self, l: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let link = &self.mech.links[l];
        n(self
            .link_pose(l)
            .transform_point(v(&(link.frame_rot.inverse() * (p - link.frame_origin)))))
    }

    /// Corner `k` for the 3D view: its arms, construction lines, tyre contact and road.
    fn corner_frame(&self, k: usize) -> super::Frame3d {
        let mut f = super::Frame3d::default();
        let w = &self.wheels[k];
        let (c, axis, _) = self.wheel_geometry(w);
        let (fv, point, fz) = self.tire_push(k, 0.0);
        f.contact = Some(([point.x, point.y, point.z], fv.into()));
        let depth = match self.surfaces.get(k) {
            Some(s) => s.touch().map_or(0.0, |t| t.depth),
            None => fz / w.stiffness,
        }
        .clamp(0.0, w.radius);
        let width = super::rapier::tyre_width(&self.mech, w.link);
        f.patch = Some((
            [point.x, point.y, point.z],
            2.0 * (2.0 * w.radius * depth - depth * depth).sqrt(),
            width,
        ));
        f.road = Some((self.road_z[k], [c.x, c.y]));
        f.on_surface = !self.surfaces.is_empty();
        let moved = |l: usize, q: &Vector3<f64>| self.moved(l, q);
        let (points, construction) = self.drawings[k].draw(moved, &n(c), &n(axis), w.radius);
        f.linkage = Some(points);
        f.construction = Some(construction);
        f
    }

    /// The chassis's heading from the start, rad (left positive).
    fn yaw(&self) -> f64 {
        let f = self.body(self.chassis).rotation() * V::X;
        let f0 = self.rot0 * Vector3::x();
        f.y.atan2(f.x) - f0.y.atan2(f0.x)
    }

    /// The car's moment of inertia about the vertical through its CG at the start, kg·m².
    fn yaw_inertia(&self) -> f64 {
        let c = &self.cg0;
        self.mech
            .links
            .iter()
            .zip(&self.start)
            .map(|(l, (o, r))| {
                let p = o + r * l.com - c;
                (r * l.inertia * r.transpose())[(2, 2)] + l.mass * (p.x * p.x + p.y * p.y)
            })
            .sum()
    }

    /// The chassis's heave (m), pitch and roll (rad) from the start.
    fn attitude(&self) -> (f64, f64, f64) {
        let ch = self.body(1);
        let cg = ch.center_of_mass();
        let q = ch.rotation();
        let r = Rotation3::from(nalgebra::UnitQuaternion::from_quaternion(
            nalgebra::Quaternion::new(q.w, q.x, q.y, q.z),
        ));
        let (roll, pitch, _) = r.euler_angles();
        let (r0, p0, _) = self.rot0.euler_angles();
        (cg.z - self.cg0.z, pitch - p0, roll - r0)
    }

    /// Largest loop-closure gap, m.
    pub fn loop_error(&self) -> f64 {
        self.loops
            .iter()
            .map(|e| (self.point(e.l1, e.p1) - self.point(e.l2, e.p2)).length())
            .fold(0.0, f64::max)
    }
}

impl Plant for CarPlant {
    fn kind(&self) -> &str {
        "car"
    }
    fn signals(&self) -> &[String] {
        &self.names
    }
    fn wheel_sites(&self) -> &[WheelSite] {
        &self.sites
    }
    fn actuators(&self) -> &[String] {
        &self.act_names
    }

    fn set_driver(&mut self, input: super::DriverInput) -> Result<(), String> {
        self.set_driver_input(input)
    }

    fn reset(&mut self, road: &WheelRoad, dt: f64) -> Result<(), String> {
        let (mut world, bodies, named) =
            rapier_world(&self.mech, &self.host, &self.start, &self.opts, None, dt)?;
        super::bushing::attach(&mut self.bushed, &mut world, &named, true);
        self.world = world;
        self.bodies = bodies;
        road.sample(0.0, false, &mut self.road_z, &mut self.road_v);
        self.pending_impulse = [0.0; 4];
        self.pending_jump = [0.0; 4];
        self.surfaces.clear();
        self.driver = None;
        self.fault = None;
        if let (Contact::Surface, Some(speed)) = (self.opts.contact, road.speed_mps()) {
            for k in 0..4 {
                let (c, a, _) = self.wheel_geometry(&self.wheels[k]);
                let r = self.wheels[k].radius;
                self.surfaces
                    .push(RoadSurface::new(road, k, speed, 0.0, r, c, a)?);
            }
            if self.pads.is_none() {
                self.driver = Some(self.yaw_inertia());
            }
        }
        self.prev_vz = 0.0;
        self.az = 0.0;
        self.prev_rates = [0.0; 2];
        self.ang_acc = [0.0; 2];
        self.accel_now = [0.0; 2];
        self.act_n = [0.0; 4];
        self.carried.clear();
        self.reset_handling(&named)?;
        Ok(())
    }

    fn end_step(&mut self, dt: f64) {
        let ch = self.body(self.chassis);
        let (vz, w) = (ch.linvel().z, ch.angvel());
        self.az = (vz - self.prev_vz) / dt;
        self.prev_vz = vz;
        self.ang_acc = [
            (w.y - self.prev_rates[0]) / dt,
            (w.x - self.prev_rates[1]) / dt,
        ];
        self.prev_rates = [w.y, w.x];
        self.end_handling_step(dt);
    }

    fn step(&mut self, t: f64, h: f64, road: &WheelRoad, actuator_n: &[f64]) {
        for (k, f) in self.act_n.iter_mut().enumerate() {
            *f = actuator_n.get(k).copied().unwrap_or(0.0);
        }
        self.handling_inputs(t, h);
        // Each rapier step with the forces and the road where the state is at its start.
        let n = self.opts.force_steps.max(1);
        let hs = h / n as f64;
        for i in 0..n {
            let ts = t + hs * i as f64;
            road.sample(ts, false, &mut self.road_z, &mut self.road_v);
            let mid = ts + 0.5 * hs;
            self.accel_now = [
                self.accel[0].eval(mid, false).0,
                self.accel[1].eval(mid, false).0,
            ];
            // Nothing is carried across a step that delivers an impulse.
            let carry = self.pending_impulse.iter().all(|&i| i == 0.0);
            self.apply_forces(hs);
            self.rapier_step(hs, carry);
            self.advance_tires(hs);
            for k in 0..self.surfaces.len() {
                let (c, a, _) = self.wheel_geometry(&self.wheels[k]);
                if let Err(e) = self.surfaces[k].advance(road, ts + hs, hs, c, a) {
                    self.fault = Some(e);
                }
            }
        }
        road.sample(t + h, true, &mut self.road_z, &mut self.road_v);
    }

    fn jump(&mut self, wheel: usize, dz: f64) {
        if dz.abs() < super::multibody::JUMP_FLOOR_M {
            // Rounding, not a road: a held input interpolated by a master moves by an ulp.
            self.road_z[wheel] += dz;
            return;
        }
        // The impulse changes the velocities between steps: none to carry forward.
        self.carried.clear();
        if !self.surfaces.is_empty() {
            // The surface has the step's edge itself: the tyre rolls over it.
            self.road_z[wheel] += dz;
            return;
        }
        // The post's velocity is dz·δ(t): the tyre damper's impulse c_t·dz on the wheel.
        let w = &self.wheels[wheel];
        let (_, _, cp) = self.wheel_geometry(w);
        if self.road_z[wheel] + dz > cp.z && w.damping > 0.0 {
            if self.opts.multibody_tree {
                self.pending_impulse[wheel] += w.damping * dz;
            } else {
                let hd = self.bodies[w.link];
                let imp = V::new(0.0, 0.0, w.damping * dz);
                self.world.bodies[hd].apply_impulse_at_point(imp, cp, false);
            }
        }
        if self.opts.predict_velocity {
            self.pending_jump[wheel] += dz;
        }
        self.road_z[wheel] += dz;
    }

    fn outputs(&self, out: &mut [f64]) {
        let (heave, pitch, roll) = self.attitude();
        let ch = self.body(1);
        let w = ch.angvel();
        let mut vals = vec![
            heave,
            pitch,
            roll,
            ch.linvel().z,
            w.y,
            w.x,
            self.az,
            self.ang_acc[0],
            self.ang_acc[1],
            self.accel_now[0],
            self.accel_now[1],
        ];
        let chp = *ch.position();
        let yaw = self.yaw();
        for k in 0..4 {
            let wh = &self.wheels[k];
            let (c, a, cp) = self.wheel_geometry(wh);
            let local = n(chp.inverse_transform_point(c));
            let patch = n(chp.inverse_transform_point(cp)) - wh.patch_local;
            let defl = -(local.z - wh.start_local.z);
            // The outboard axis in the car's heading frame (the world turned by the chassis's
            // yaw: camber to the road, toe to the heading), then mirrored on the right.
            let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw) * n(a);
            let axis = if wh.right { mirror(&heading) } else { heading };
            let fz = self.tire_force(k, 0.0);
            let [fx, fy] = match &self.handling {
                Some(h) => [h.forces[k].fx, h.forces[k].fy],
                None => self.pad_force(k, fz),
            };
            // The body's vertical velocity over the wheel's start position.
            let over = chp.transform_point(v(&wh.start_local));
            let body_vz = ch.velocity_at_point(over).z;
            vals.extend([
                self.road_z[k],
                body_vz,
                self.act_n[k],
                fz,
                fx,
                fy,
                defl,
                camber_deg(&axis),
                toe_deg(&axis),
                patch.x,
                patch.y,
            ]);
        }
        for (ends, el, l0) in &self.elements {
            let (len, rate, ..) = self.line(ends);
            vals.push(el.force(l0 - len, -rate).0);
        }
        vals.push(self.loop_error());
        self.handling_outputs(&mut vals);
        out[..vals.len()].copy_from_slice(&vals);
    }

    fn signal(&self, idx: usize) -> f64 {
        let mut out = vec![0.0; self.names.len()];
        self.outputs(&mut out);
        out[idx]
    }

    fn static_report(&self) -> Vec<(String, f64)> {
        CORNERS
            .iter()
            .enumerate()
            .map(|(k, p)| (format!("{p}_tire_force_n"), self.statics.tire_load_n[k]))
            .collect()
    }

    fn check_dt(&self, dt: f64) -> Result<(), String> {
        let m_u = 35.0f64.max(self.mech.links[self.wheels[0].link].mass);
        let w = (self.wheels[0].stiffness / m_u).sqrt();
        if dt * w > 1.0 {
            return Err(format!("dt {dt} s is too large for the tyre stiffness: the wheel hop needs dt below {:.2e} s", 1.0 / w));
        }
        Ok(())
    }

    fn energy(&self) -> Option<f64> {
        let g = self.opts.gravity;
        let mut e = 0.0;
        e += bodies_energy(&self.world, &self.bodies, self.carriers(), g);
        for (ends, el, l0) in &self.elements {
            e += el.energy(l0 - self.line(ends).0);
        }
        for (a, b, rate) in &self.arbs {
            e += 0.5 * rate * (self.rise(a) - self.rise(b)).powi(2);
        }
        e += super::bushing::energy(&self.mech, &self.world, &self.bodies);
        for k in 0..4 {
            let w = &self.wheels[k];
            let (_, _, cp) = self.wheel_geometry(w);
            let pen = match self.surfaces.get(k) {
                Some(s) => s.touch().map_or(0.0, |c| c.depth),
                None => (self.road_z[k] - cp.z).max(0.0),
            };
            e += 0.5 * w.stiffness * pen * pen;
            if let Some((kp, _, anchor)) = &self.pads {
                let p = self.pad_point(k);
                e += 0.5 * kp * ((p.x - anchor[k][0]).powi(2) + (p.y - anchor[k][1]).powi(2));
            }
        }
        if let Some(i_zz) = self.driver {
            let w = 2.0 * std::f64::consts::PI * DRIVER_HZ;
            let p = self.body(self.chassis).center_of_mass() - v(&self.cg0);
            e += 0.5 * w * w * (self.statics.mass_kg * (p.x * p.x + p.y * p.y))
                + 0.5 * w * w * i_zz * self.yaw().powi(2);
        }
        Some(e)
    }

    fn divergence(&self) -> Option<String> {
        for (i, h) in self.bodies.iter().enumerate() {
            let Some(b) = self.world.bodies.get(*h) else {
                continue;
            };
            let (p, vl) = (b.translation(), b.linvel());
            if !(p.is_finite() && vl.is_finite()) {
                return Some(format!(
                    "link '{}' is no longer finite",
                    self.mech.links[i].name
                ));
            }
            if vl.length() > 100.0 {
                return Some(format!(
                    "link '{}' ran away ({:.0} m/s)",
                    self.mech.links[i].name,
                    vl.length()
                ));
            }
        }
        let gap = self.loop_error();
        if gap > super::rapier::LOOP_GAP_LIMIT_M {
            return Some(format!("a loop closure opened by {gap:.2e} m"));
        }
        if let Some(e) = &self.fault {
            return Some(e.clone());
        }
        // A wheel below the road by more than its tyre can deflect: it fell through.
        for (k, w) in self.wheels.iter().enumerate() {
            if let Some(s) = self.surfaces.get(k) {
                if let Some(why) = s.lost() {
                    return Some(format!(
                        "the {} wheel {why} (likely cause: a road step higher than the tyre can \
                         deflect, or a tyre too soft for its load)",
                        CORNERS[k]
                    ));
                }
                continue;
            }
            let sink = self.road_z[k] - self.wheel_geometry(w).2.z;
            if sink > w.radius {
                return Some(format!(
                    "the {} wheel is {sink:.3} m below the road surface, more than the tyre \
                     radius {} m: it fell through the road (likely cause: a road step higher \
                     than the tyre can deflect, or a tyre too soft for its load)",
                    CORNERS[k], w.radius
                ));
            }
        }
        None
    }

    fn boxed_clone(&self) -> Box<dyn Plant> {
        let mut p = CarPlant {
            mech: self.mech.clone(),
            opts: self.opts.clone(),
            world: PhysicsWorld::new(),
            bodies: vec![],
            start: self.start.clone(),
            wheels: self.wheels.clone(),
            elements: self.elements.clone(),
            arbs: self.arbs.clone(),
            loops: self.loops.clone(),
            names: self.names.clone(),
            sites: self.sites.clone(),
            road_z: self.road_z,
            road_v: self.road_v,
            prev_vz: 0.0,
            az: 0.0,
            cg0: self.cg0,
            rot0: self.rot0,
            statics: self.statics.clone(),
            start_forces: self.start_forces.clone(),
            pads: self.pads,
            surfaces: Vec::new(),
            driver: None,
            fault: None,
            chassis: self.chassis,
            host: self.host.clone(),
            acts: self.acts.clone(),
            act_names: self.act_names.clone(),
            act_n: [0.0; 4],
            accel: self.accel.clone(),
            accel_now: [0.0; 2],
            prev_rates: [0.0; 2],
            ang_acc: [0.0; 2],
            carried: Default::default(),
            pending_impulse: [0.0; 4],
            pending_jump: [0.0; 4],
            drawings: self.drawings.clone(),
            bushed: self.bushed.clone(),
            handling: self.handling.clone(),
            steering: self.steering.clone(),
            front_template: self.front_template.clone(),
        };
        if let Ok((mut w, b, named)) = rapier_world(&p.mech, &p.host, &p.start, &p.opts, None, 1e-3)
        {
            super::bushing::attach(&mut p.bushed, &mut w, &named, true);
            p.world = w;
            p.bodies = b;
        }
        Box::new(p)
    }

    fn duplicate(&self) -> Option<Box<dyn Plant>> {
        // rapier's world is plain data: its copy steps as the original does.
        Some(Box::new(self.clone()))
    }

    fn state(&self) -> Vec<f64> {
        let mut s = Vec::new();
        for h in &self.bodies {
            if let Some(b) = self.world.bodies.get(*h) {
                let (p, vl) = (b.translation(), b.linvel());
                s.extend([p.x, p.y, p.z, vl.x, vl.y, vl.z]);
            }
        }
        s
    }
}

impl super::Draw3d for CarPlant {
    fn frame3d(&self) -> super::Frame3d {
        let mut f = super::Frame3d::default();
        for i in (0..self.bodies.len()).filter(|&i| i != self.mech.root) {
            let pose = self.link_pose(i);
            let (t, q) = (pose.translation, pose.rotation);
            f.links.push((
                self.mech.links[i].name.clone(),
                [t.x, t.y, t.z],
                [q.x, q.y, q.z, q.w],
            ));
        }
        for (k, name) in CORNERS.iter().enumerate() {
            f.corners.push((name.to_string(), self.corner_frame(k)));
        }
        f.bushings = super::bushing::drawing(&self.mech, &self.world, &self.bodies);
        for (k, (ends, el, l0)) in self.elements.iter().enumerate() {
            let (len, rate, _, p1, p2) = self.line(ends);
            let (line, kind) = element_drawing(el, *l0, len, rate, (p1, p2), self.start_forces[k]);
            f.lines.push(line);
            f.line_kinds.push(kind);
        }
        let (heave_m, pitch_rad, roll_rad) = self.attitude();
        // The body's box spans the wheels' patches: 0.4 m beyond the axles, 0.1 m beyond
        // the tracks, 0.2 m high either side of the centre of gravity.
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (_, c) in &f.corners {
            if let Some((p, ..)) = c.patch {
                for i in 0..2 {
                    lo[i] = lo[i].min(p[i] - self.cg0[i]);
                    hi[i] = hi[i].max(p[i] - self.cg0[i]);
                }
            }
        }
        if lo[0].is_finite() {
            f.body = Some(super::BodyAttitude {
                cg0: self.cg0.into(),
                heave_m,
                pitch_rad,
                roll_rad,
                offset_m: [0.5 * (hi[0] + lo[0]), 0.5 * (hi[1] + lo[1]), 0.0],
                half_m: [
                    0.5 * (hi[0] - lo[0]) + 0.4,
                    0.5 * (hi[1] - lo[1]) + 0.1,
                    0.2,
                ],
            });
        }
        f.readout = vec![
            ("heave (mm)".into(), 1e3 * heave_m),
            ("pitch (deg)".into(), pitch_rad.to_degrees()),
            ("roll (deg)".into(), roll_rad.to_degrees()),
        ];
        f
    }
}
