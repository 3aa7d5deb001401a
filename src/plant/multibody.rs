//! The physical model: a URDF mechanism stepped by rapier (f64) as a reduced-coordinate
//! multibody tree, with its loops closed by impulse ball joints and the coilover, actuator and
//! tyre forces applied at points each step. The chassis heaves on the rig's prismatic joint;
//! the tyre stands on a post that follows the road.
//!
//! Static equilibrium is the design position: the coilover preload comes from the principle
//! of virtual work on the Newton solution of the linkage ([`crate::reduce::equivalent::equivalent`]), the
//! post starts at the height that loads the tyre with the whole weight. Displacements are
//! reported from there, positive up; forces are totals, spring and tyre positive in
//! compression; the actuator pushes its ends apart.

use std::sync::Arc;

use nalgebra::{Rotation3, Vector3};
use rapier3d_f64::prelude::*;

use super::rapier::{
    bodies_energy, carriers, copy_world, element_drawing, n, quat, rapier_world, v, Ends, Frame, V,
};
pub use super::rapier::{
    tyre_width, wheel_merge, wheel_merge_link, Contact, Options, LOOP_GAP_LIMIT_M,
};
use super::road_surface::RoadSurface;
use super::{Mode, Plant};
use crate::kinematics::linkage::{self, camber_deg, toe_deg};
use crate::model::mechanism::{JointKind, Mechanism, Tire};
use crate::reduce::equivalent::{self, Equivalent};
use crate::road::{Side, WheelRoad, WheelSite};

const SIGNALS: [&str; 16] = [
    "road_z_m",
    "body_z_m",
    "body_vz_mps",
    "body_az_mps2",
    "wheel_z_m",
    "wheel_vz_mps",
    "susp_defl_m",
    "tire_force_n",
    "spring_force_n",
    "damper_force_n",
    "actuator_force_n",
    "spring_length_m",
    "damper_velocity_mps",
    "camber_deg",
    "toe_deg",
    "loop_error_m",
];

/// The rapier multibody plant.
pub struct MultibodyPlant {
    mech: Arc<Mechanism>,
    opts: Options,
    pub eq: Equivalent,
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    loops: Vec<Ends>,
    spring: Ends,
    actuator: Option<Ends>,
    spring_l0: f64,
    /// The tyre (the constructor requires one).
    tire: Tire,
    tire_axis_local: V,
    chassis: usize,
    post_z0: f64,
    design_body_z: f64,
    design_wheel_z: f64,
    names: Vec<String>,
    sites: Vec<WheelSite>,
    acts: Vec<String>,
    road_z: f64,
    road_v: f64,
    u: f64,
    prev_vz: f64,
    az: f64,
    /// The road as a surface under the wheel (surface contact), its contact queried once when
    /// the state changes (reset, end of a step) and used by forces and outputs.
    surface: Option<RoadSurface>,
    /// Something the step could not do (a contact query that failed): reported as divergence.
    fault: Option<String>,
    /// Joints with URDF limits: (joint index, lower, upper), rad or m from design.
    limited: Vec<(usize, f64, f64)>,
    /// The link whose rapier body carries each link (itself, or the upright for a wheel
    /// folded into it), and the link's frame in that link's frame.
    host: Vec<usize>,
    offset: Vec<rapier3d_f64::math::Pose>,
    /// The wheel centre in its host's frame.
    wheel_centre_local: V,
    /// Why the wheel keeps its spin DoF (None: folded into the upright).
    pub wheel_spin_kept: Option<String>,
    /// The hardpoints and the links' roles, for the construction lines of the 3D view.
    drawing: Option<super::CornerDrawing>,
    /// Dampers and stops on their own lines: ends, element and design length (m).
    elements: Vec<(Ends, crate::model::mechanism::Element, f64)>,
    /// The main spring's deflection from its free length at the design length, m.
    spring_d0: f64,
    /// Every link's frame at the start (the static position).
    start: Vec<Frame>,
    /// Tyre width for drawing, m: the wheel's cylinder visual, else 0.2.
    tyre_width: f64,
    /// The steering rack, when the corner has one.
    rack: Option<Rack>,
    /// The bushed joints (their implicit parts; the bushings' forces are the mechanism's).
    bushed: Vec<super::bushing::BushedJoint>,
    /// The tyre damper's impulse of a road jump not yet delivered, N·s (up).
    pending_impulse: f64,
    /// A road jump (m) whose step has not run yet: that step's tyre spring is the mean of
    /// the post before and after it.
    pending_jump: f64,
    /// The velocities the dampers see ([`Self::vel_at`]; nothing kept at the start, after a
    /// jump and after an impulse).
    carried: super::rapier::CarriedVelocity,
}
/// A copy in the present state ([`Plant::duplicate`]): every field, rapier's world by
/// [`copy_world`].
impl Clone for MultibodyPlant {
    fn clone(&self) -> Self {
        MultibodyPlant {
            mech: self.mech.clone(),
            opts: self.opts.clone(),
            eq: self.eq.clone(),
            world: copy_world(&self.world),
            bodies: self.bodies.clone(),
            loops: self.loops.clone(),
            spring: self.spring,
            actuator: self.actuator,
            spring_l0: self.spring_l0,
            tire: self.tire.clone(),
            tire_axis_local: self.tire_axis_local,
            chassis: self.chassis,
            post_z0: self.post_z0,
            design_body_z: self.design_body_z,
            design_wheel_z: self.design_wheel_z,
            names: self.names.clone(),
            sites: self.sites.clone(),
            acts: self.acts.clone(),
            road_z: self.road_z,
            road_v: self.road_v,
            u: self.u,
            prev_vz: self.prev_vz,
            az: self.az,
            surface: self.surface.clone(),
            fault: self.fault.clone(),
            limited: self.limited.clone(),
            host: self.host.clone(),
            offset: self.offset.clone(),
            wheel_centre_local: self.wheel_centre_local,
            wheel_spin_kept: self.wheel_spin_kept.clone(),
            drawing: self.drawing.clone(),
            elements: self.elements.clone(),
            spring_d0: self.spring_d0,
            start: self.start.clone(),
            tyre_width: self.tyre_width,
            rack: self.rack.clone(),
            bushed: self.bushed.clone(),
            pending_impulse: self.pending_impulse,
            pending_jump: self.pending_jump,
            carried: self.carried.clone(),
        }
    }
}

/// The steering rack: its joint held on the rack-travel input by a stiff implicit spring
/// (rapier's joint spring, integrated implicitly, so it costs no time step), whose force is
/// the rack force.
#[derive(Debug, Clone)]
struct Rack {
    joint: usize,
    handle: Option<MultibodyJointHandle>,
    /// Rack travel against time (m from design along the rack's axis).
    input: crate::road::Shape,
    /// Travel (m) and its rate (m/s) asked for at the end of the current step.
    target: f64,
    target_v: f64,
    /// The static rack force, N: the spring's rest sits `hold/K` past the target, so the
    /// corner starts still.
    hold: f64,
}

impl Rack {
    /// The implicit spring's rest: with rapier's damping −C·v on the joint, the force
    /// K·(rest − x) − C·v is hold + K·(target − x) + C·(target_v − v), a PD servo.
    fn rest(&self) -> f64 {
        self.target + (self.hold + RACK_C * self.target_v) / RACK_K
    }
}

/// A road jump smaller than this (m) is rounding, not a step of the road (an FMU master's
/// interpolation of a held height moves it by an ulp): it moves the post without the jump's
/// impulse and its step's mean spring, so that the step stays the same as without it.
pub const JUMP_FLOOR_M: f64 = 1e-9;

/// Stiffness (N/m) and damping (N·s/m) holding the rack on its input: 50 µm per kN.
pub(crate) const RACK_K: f64 = 2e7;
pub(crate) const RACK_C: f64 = 5e3;

impl MultibodyPlant {
    /// Build the plant from a validated mechanism (a double wishbone with its hardpoints).
    pub fn new(mech: Arc<Mechanism>, opts: Options) -> Result<Self, String> {
        let eq = equivalent::equivalent(&mech, opts.gravity)?;
        super::bushing::check(&mech)?;
        let co = mech
            .coilover
            .clone()
            .ok_or("the URDF has no <wb:coilover>")?;
        let tire = mech.tire.clone().ok_or("the URDF has no <wb:tire>")?;
        let mut host: Vec<usize> = (0..mech.links.len()).collect();
        let wheel_spin_kept = if opts.merge_wheel {
            match wheel_merge(&mech) {
                Ok((w, upright)) => {
                    host[w] = upright;
                    None
                }
                Err(e) => Some(e),
            }
        } else {
            Some("not asked to".into())
        };
        // Points of a link in the frame of the body that carries it.
        let local = |l: usize, p: &Vector3<f64>| {
            let link = &mech.links[host[l]];
            v(&(link.frame_rot.inverse() * (p - link.frame_origin)))
        };
        let offset: Vec<rapier3d_f64::math::Pose> = (0..mech.links.len())
            .map(|l| {
                let (h, k) = (&mech.links[host[l]], &mech.links[l]);
                rapier3d_f64::math::Pose::from_parts(
                    v(&(h.frame_rot.inverse() * (k.frame_origin - h.frame_origin))),
                    quat(&(h.frame_rot.inverse() * k.frame_rot)),
                )
            })
            .collect();
        let spring = Ends {
            l1: co.line.link1,
            l2: co.line.link2,
            p1: local(co.line.link1, &co.line.point1),
            p2: local(co.line.link2, &co.line.point2),
        };
        let actuator = mech.actuator.as_ref().map(|a| Ends {
            l1: a.link1,
            l2: a.link2,
            p1: local(a.link1, &a.point1),
            p2: local(a.link2, &a.point2),
        });
        let loops = mech
            .loops
            .iter()
            .map(|l| Ends {
                l1: l.link1,
                l2: l.link2,
                p1: local(l.link1, &l.point),
                p2: local(l.link2, &l.point),
            })
            .collect();
        let elements = mech
            .elements
            .iter()
            .map(|e| {
                let ends = Ends {
                    l1: e.line.link1,
                    l2: e.line.link2,
                    p1: local(e.line.link1, &e.line.point1),
                    p2: local(e.line.link2, &e.line.point2),
                };
                (ends, e.clone(), (e.line.point1 - e.line.point2).norm())
            })
            .collect();
        // Every element's force (N, compression positive), length (m), extension rate (m/s)
        // and, for a stop, whether it is engaged (0/1).
        let names: Vec<String> = SIGNALS
            .iter()
            .map(|s| s.to_string())
            .chain(
                mech.rack
                    .iter()
                    .flat_map(|_| ["rack_m".to_string(), "rack_force_n".to_string()]),
            )
            .chain(mech.elements.iter().flat_map(|e| {
                let n = &e.line.name;
                let mut v = vec![
                    format!("{n}_force_n"),
                    format!("{n}_length_m"),
                    format!("{n}_velocity_mps"),
                ];
                if e.is_stop() {
                    v.push(format!("{n}_engaged"));
                }
                v
            }))
            .collect();
        let wheel_joint = mech
            .parent_joint(tire.link)
            .ok_or("the tyre's link has no joint")?;
        let axis_w = if wheel_joint.axis.y < 0.0 {
            -wheel_joint.axis
        } else {
            wheel_joint.axis
        };
        let tire_axis_local = v(&(mech.links[host[tire.link]].frame_rot.inverse() * axis_w));
        let chassis = mech
            .rig_chassis()
            .ok_or("the URDF needs the chassis on a prismatic joint to the root (the rig)")?;
        let wheel_centre = mech.links[tire.link].frame_origin;
        let wheel_centre_local = local(tire.link, &wheel_centre);
        let contact = linkage::contact_point(&wheel_centre, &axis_w, tire.radius);
        let post_z0 = contact.z + eq.tire_load_n / tire.stiffness;
        let spring_l0 = (co.line.point1 - co.line.point2).norm();
        let spring_d0 = eq.equilibrium.spring_free_length_m - spring_l0;
        let start = if mech.bushings.is_empty() {
            start_pose(&mech, &eq.equilibrium)?
        } else {
            bushed_start_pose(&mech, &eq, opts.gravity)?
        };
        let bushed = super::bushing::bushed_joints(&mech);
        let mut p = MultibodyPlant {
            design_body_z: start[chassis].0.z,
            design_wheel_z: start[tire.link].0.z,
            spring_d0,
            start,
            tyre_width: tyre_width(&mech, tire.link),
            rack: mech.rack.map(|joint| Rack {
                joint,
                handle: None,
                input: crate::road::Shape::Flat,
                target: 0.0,
                target_v: 0.0,
                hold: eq.equilibrium.rack_force_n.unwrap_or(0.0),
            }),
            mech,
            opts,
            eq,
            world: PhysicsWorld::new(),
            bodies: Vec::new(),
            loops,
            spring,
            actuator,
            spring_l0,
            tire,
            tire_axis_local,
            chassis,
            post_z0,
            names,
            sites: vec![WheelSite {
                x_m: 0.0,
                side: Side::Centre,
            }],
            acts: vec!["actuator".into()],
            road_z: 0.0,
            road_v: 0.0,
            u: 0.0,
            prev_vz: 0.0,
            az: 0.0,
            surface: None,
            fault: None,
            limited: Vec::new(),
            host,
            offset,
            wheel_centre_local,
            wheel_spin_kept,
            drawing: None,
            elements,
            bushed,
            pending_impulse: 0.0,
            pending_jump: 0.0,
            carried: Default::default(),
        };
        p.drawing = linkage::Geometry::from_mechanism(&p.mech)
            .ok()
            .and_then(|g| {
                let roles = linkage::Roles::find(&p.mech, &g).ok()?;
                super::CornerDrawing::of(&g, &roles, |q| *q, Ok).ok()
            });
        p.limited = p
            .mech
            .joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.limits.map(|(lo, hi)| (i, lo, hi)))
            .collect();
        p.build_world(1e-3)?;
        Ok(p)
    }

    fn build_world(&mut self, dt: f64) -> Result<(), String> {
        let locked = self.opts.fixed_chassis.then_some(self.chassis);
        let (mut w, bodies, named) =
            rapier_world(&self.mech, &self.host, &self.start, &self.opts, locked, dt)?;
        super::bushing::attach(&mut self.bushed, &mut w, &named, false);
        if let Some(r) = self.rack.as_mut() {
            r.handle = named.iter().find(|(j, _)| *j == r.joint).map(|(_, h)| *h);
        }
        if let Some(r) = self.rack.as_mut() {
            let h = r
                .handle
                .ok_or("the steering rack needs the multibody tree (multibody_tree = true)")?;
            (r.target, r.target_v) = r.input.eval(0.0, false);
            let (mb, id) = w.multibody_joints.get_mut(h).ok_or("no rack joint")?;
            let link = mb.link_mut(id).ok_or("no rack link")?;
            link.joint.set_spring(0, RACK_K, r.rest());
            let dof = link.assembly_id();
            mb.damping_mut()[dof] = RACK_C;
        }
        self.world = w;
        self.bodies = bodies;
        Ok(())
    }

    fn body(&self, l: usize) -> &RigidBody {
        &self.world.bodies[self.bodies[l]]
    }

    fn point(&self, l: usize, p: V) -> V {
        self.body(l).position().transform_point(p)
    }

    /// Length (m), extension rate (m/s) and unit direction (from end 2 to end 1) of a line.
    fn line(&self, e: &Ends) -> (f64, f64, V, V, V) {
        let (p1, p2) = (self.point(e.l1, e.p1), self.point(e.l2, e.p2));
        let d = p1 - p2;
        let len = d.length();
        let u = d / len;
        let rate = u.dot(self.vel_at(e.l1, p1) - self.vel_at(e.l2, p2));
        (len, rate, u, p1, p2)
    }

    /// The velocity of link `l`'s point `p` (world) at the state's time
    /// ([`super::rapier::CarriedVelocity`]).
    fn vel_at(&self, l: usize, p: V) -> V {
        self.carried.at(l, self.body(l), p)
    }

    /// Spring force (N, compression), damper force (N, compression) and damper velocity (m/s,
    /// extension positive), with the spring evaluated `lead` seconds ahead along the current
    /// velocity.
    fn coilover_at(&self, lead: f64) -> (f64, f64, f64) {
        let (len, rate, ..) = self.line(&self.spring);
        let d = self.spring_d0 + self.spring_l0 - len - rate * lead;
        let fs = if d > 0.0 {
            self.eq.equilibrium.spring_curve.force(d)
        } else {
            0.0
        };
        (fs, -self.eq.damper_ns_per_m * rate, rate)
    }

    fn coilover(&self) -> (f64, f64, f64) {
        self.coilover_at(0.0)
    }

    /// Wheel centre, outboard spin axis and contact point (lowest rim point), world.
    fn wheel_geometry(&self) -> (V, V, V) {
        super::rapier::wheel_geometry(
            self.body(self.tire.link),
            self.wheel_centre_local,
            self.tire_axis_local,
            self.tire.radius,
        )
    }

    /// Surface contact: the tyre's force vector (N), its point and its size, `lead` s ahead.
    fn surface_force(&self, lead: f64) -> Option<(V, V, f64)> {
        self.surface
            .as_ref()?
            .force(self.tire.stiffness, self.tire.damping, lead)
    }

    /// Tyre force (N, up, zero when lifted off) for the current state and post, with the
    /// deflection evaluated `lead` seconds ahead.
    fn tire_force_at(&self, lead: f64) -> f64 {
        self.tire_force_below(lead, 0.0)
    }

    /// [`Self::tire_force_at`] with the post `drop` m lower.
    fn tire_force_below(&self, lead: f64, drop: f64) -> f64 {
        if self.surface.is_some() {
            return self.surface_force(lead).map_or(0.0, |f| f.2);
        }
        let t = &self.tire;
        let (c, _, cp) = self.wheel_geometry();
        let vz = self.vel_at(self.tire.link, c).z;
        let rate = self.road_v - vz;
        let pen = self.post_z0 + self.road_z - drop - cp.z + rate * lead;
        super::rapier::post_tire_force(t.stiffness, t.damping, pen, rate)
    }

    fn tire_force(&self) -> f64 {
        self.tire_force_at(0.0)
    }

    /// Kinetic energy of the moving links, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.carriers()
            .map(|i| self.world.bodies[self.bodies[i]].kinetic_energy())
            .sum()
    }

    /// The links that carry a rapier body (every moving link, less a folded wheel).
    fn carriers(&self) -> impl Iterator<Item = usize> + '_ {
        carriers(&self.mech, &self.host)
    }

    /// Whether the wheel is folded into its upright (its spin DoF removed, exactly).
    pub fn wheel_folded(&self) -> bool {
        self.wheel_spin_kept.is_none()
    }

    /// World pose of a link's frame: origin and rotation.
    pub fn link_pose(&self, link: usize) -> (Vector3<f64>, Rotation3<f64>) {
        let pose = *self.body(link).position() * self.offset[link];
        let q = pose.rotation;
        let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w, q.x, q.y, q.z,
        ));
        (n(pose.translation), uq.to_rotation_matrix())
    }

    /// Add a force (N) at a world point (m) to a link, with its torque about the link's
    /// centre of mass.
    fn push(&mut self, link: usize, f: V, p: V) {
        super::rapier::push(&mut self.world.bodies[self.bodies[link]], f, p);
    }

    /// Forces held over a step of `h` s: the springs are evaluated at the middle of the step,
    /// so that a force held constant does not lag the motion (which would feed energy into the
    /// wheel hop).
    fn apply_forces(&mut self, h: f64) {
        for h in &self.bodies {
            if let Some(b) = self.world.bodies.get_mut(*h) {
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
        let n = self.opts.solver_iterations.max(1) as f64;
        let lead = self.opts.force_lead.unwrap_or((n - 1.0) / (2.0 * n)) * h;
        let (fs, fd, _) = self.coilover_at(lead);
        let (_, _, u, p1, p2) = self.line(&self.spring);
        let f = fs + fd;
        self.push(self.spring.l1, u * f, p1);
        self.push(self.spring.l2, -u * f, p2);
        if let Some(a) = self.actuator {
            let (_, _, u, p1, p2) = self.line(&a);
            self.push(a.l1, u * self.u, p1);
            self.push(a.l2, -u * self.u, p2);
        }
        // Separate dampers and stops. A stop's force is held over the step while rapier moves
        // the line through its substeps: hold the mean of the force at the substeps' positions
        // along the current velocity (for a linear spring this is the spring's lead above; for
        // a stop that engages within the step it is what the substeps would have seen).
        let substeps = self.opts.solver_iterations.max(1);
        for k in 0..self.elements.len() {
            let (ends, el, l0) = &self.elements[k];
            let (len, rate, u, p1, p2) = self.line(ends);
            let f = if el.is_stop() {
                (0..substeps)
                    .map(|i| {
                        let tau = h * i as f64 / substeps as f64;
                        el.force(l0 - len - rate * tau, -rate).0
                    })
                    .sum::<f64>()
                    / substeps as f64
            } else {
                el.force(l0 - len, -rate).0
            };
            let (l1, l2) = (ends.l1, ends.l2);
            self.push(l1, u * f, p1);
            self.push(l2, -u * f, p2);
        }
        if self.surface.is_some() {
            if let Some((f, p, _)) = self.surface_force(lead) {
                self.push(self.tire.link, f, p);
            }
        } else {
            // The step that starts at a jump: its kick spans half a step before the jump and
            // half after (rapier's step read as a leapfrog's), so the spring is the mean of
            // the two; the damper's impulse c_t·dz below.
            let jump = std::mem::take(&mut self.pending_jump);
            let ft = if jump != 0.0 {
                0.5 * (self.tire_force_at(lead) + self.tire_force_below(lead, jump))
            } else {
                self.tire_force_at(lead)
            };
            let (_, _, cp) = self.wheel_geometry();
            // A road jump's damper impulse, over this step.
            let kick = std::mem::take(&mut self.pending_impulse) / h;
            self.push(self.tire.link, V::new(0.0, 0.0, ft + kick), cp);
        }
    }

    /// Coordinate of tree joint `i` from the design position: rotation about its axis (rad)
    /// for a revolute joint, travel along it (m) for a prismatic one; 0 for others.
    pub fn joint_coordinate(&self, i: usize) -> f64 {
        let j = &self.mech.joints[i];
        let (pl, cl) = (&self.mech.links[j.parent], &self.mech.links[j.child]);
        let (op, rp) = self.link_pose(j.parent);
        let (oc, rc) = self.link_pose(j.child);
        // The axis in the parent's frame (fixed there for both joint kinds).
        let axis_p = pl.frame_rot.inverse() * j.axis;
        match j.kind {
            JointKind::Prismatic => {
                let now = rp.inverse() * (oc - op);
                let design = pl.frame_rot.inverse() * (cl.frame_origin - pl.frame_origin);
                (now - design).dot(&axis_p)
            }
            JointKind::Revolute => {
                let rel_now = rp.inverse() * rc;
                let rel_design = pl.frame_rot.inverse() * cl.frame_rot;
                let d = rel_now * rel_design.inverse();
                d.axis_angle()
                    .map_or(0.0, |(ax, ang)| ang * ax.dot(&axis_p).signum())
            }
            JointKind::Ball | JointKind::Fixed | JointKind::Free => 0.0,
        }
    }

    /// Rack travel (m from design) and its rate (m/s), along the rack's axis.
    fn rack_state(&self, r: &Rack) -> (f64, f64) {
        let j = &self.mech.joints[r.joint];
        let axis = v(&(self.mech.links[j.parent].frame_rot.inverse() * j.axis.normalize()));
        let (pb, cb) = (self.body(j.parent), self.body(j.child));
        let a = pb.rotation() * axis;
        let vrel = cb.linvel() - pb.velocity_at_point(cb.translation());
        (self.joint_coordinate(r.joint), a.dot(vrel))
    }

    /// Drive the rack with a rack travel against time (m from design along the rack's
    /// axis); an error when the corner has no rack.
    pub fn set_steering(&mut self, input: crate::road::Shape) -> Result<(), String> {
        let r = self
            .rack
            .as_mut()
            .ok_or("the corner has no steering rack (<wb:rack joint=\"…\"/>)")?;
        r.input = input;
        Ok(())
    }

    /// Largest loop-closure gap, m.
    pub fn loop_error(&self) -> f64 {
        self.loops
            .iter()
            .map(|e| (self.point(e.l1, e.p1) - self.point(e.l2, e.p2)).length())
            .fold(0.0, f64::max)
    }

    /// The stiffest mode's angular frequency, rad/s: the wheel hop on tyre and spring, and
    /// on the stops at their steepest (through their motion ratios).
    fn omega_max(&self) -> f64 {
        use crate::model::mechanism::ElementKind;
        let stops: f64 = self
            .mech
            .elements
            .iter()
            .zip(&self.eq.equilibrium.elements)
            .filter_map(|(e, st)| match &e.kind {
                ElementKind::BumpStop { curve, .. } | ElementKind::ReboundStop { curve, .. } => {
                    Some(curve.steepest() * st.motion_ratio * st.motion_ratio)
                }
                _ => None,
            })
            .fold(0.0, f64::max);
        ((self.tire.stiffness + self.eq.wheel_rate_n_per_m + stops) / self.eq.unsprung_mass_kg)
            .sqrt()
    }
}

/// Every link's frame at the static position: the linkage solved at the equilibrium's travel,
/// the whole corner lowered by the ride-height change.
fn start_pose(
    m: &Mechanism,
    e: &crate::kinematics::statics::Equilibrium,
) -> Result<Vec<Frame>, String> {
    let g = linkage::Geometry::from_mechanism(m)?;
    let roles = linkage::Roles::find(m, &g)?;
    let pose = e.pose.as_ref().ok_or("no static pose")?;
    let dz = Vector3::new(0.0, 0.0, e.ride_height_change_m);
    Ok(m.links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == m.root {
                return (l.frame_origin, l.frame_rot);
            }
            match roles.motion(i, &g, pose) {
                Some(mo) => (mo.apply(&l.frame_origin) + dz, mo.rot * l.frame_rot),
                None => (l.frame_origin + dz, l.frame_rot),
            }
        })
        .collect())
}

/// Every link's frame at the static position of a corner with bushings: the K&C rig's
/// equilibrium with the chassis held and the tyre carrying the whole weight (the linkage and
/// its bushings, [`crate::kinematics::compliance`]), the corner lowered so that the contact
/// point stays where the post holds it.
fn bushed_start_pose(m: &Mechanism, eq: &Equivalent, gravity: f64) -> Result<Vec<Frame>, String> {
    use crate::kinematics::compliance::{Pad, Rig, TyreLoad};
    let q = &eq.equilibrium;
    let mut rig = Rig::new(
        m,
        gravity,
        Some((q.spring_curve.clone(), q.spring_free_length_m)),
        0.0,
    )?;
    let s = rig.solve(&[TyreLoad::pad(Pad::Load(eq.tire_load_n))])?;
    let (now, design) = (rig.wheels(&s)[0], rig.design_wheels()[0]);
    let dz = Vector3::new(0.0, 0.0, design.contact.z - now.contact.z);
    Ok(m.links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == m.root {
                return (l.frame_origin, l.frame_rot);
            }
            let mo = &s.motions[i];
            (mo.apply(&l.frame_origin) + dz, mo.rot * l.frame_rot)
        })
        .collect())
}

impl Plant for MultibodyPlant {
    fn kind(&self) -> &str {
        "multibody"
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

    fn reset(&mut self, road: &WheelRoad, dt: f64) -> Result<(), String> {
        // A fresh world at the design position: the same start every run (determinism).
        self.build_world(dt)?;
        self.fault = None;
        let (mut z, mut vz) = ([0.0], [0.0]);
        road.sample(0.0, false, &mut z, &mut vz);
        self.road_z = z[0];
        self.road_v = vz[0];
        self.u = 0.0;
        self.prev_vz = 0.0;
        self.az = 0.0;
        self.pending_impulse = 0.0;
        self.pending_jump = 0.0;
        self.carried.clear();
        self.surface = None;
        if let (Contact::Surface, Some(v)) = (self.opts.contact, road.speed_mps()) {
            let r = self.tire.radius;
            let (c, a, _) = self.wheel_geometry();
            self.surface = Some(RoadSurface::new(road, 0, v, self.post_z0, r, c, a)?);
        }
        Ok(())
    }

    fn end_step(&mut self, dt: f64) {
        let vz_now = self.body(self.chassis).linvel().z;
        self.az = (vz_now - self.prev_vz) / dt;
        self.prev_vz = vz_now;
    }

    fn step(&mut self, t: f64, h: f64, road: &WheelRoad, actuator_n: &[f64]) {
        let (mut z, mut vz) = ([0.0], [0.0]);
        road.sample(t, false, &mut z, &mut vz);
        self.road_z = z[0];
        self.road_v = vz[0];
        self.u = actuator_n.first().copied().unwrap_or(0.0);
        if let Some(r) = self.rack.as_mut() {
            (r.target, r.target_v) = r.input.eval(t + h, true);
            if let Some((mb, id)) = r
                .handle
                .and_then(|hd| self.world.multibody_joints.get_mut(hd))
            {
                if let Some(link) = mb.link_mut(id) {
                    link.joint.set_spring(0, RACK_K, r.rest());
                }
            }
        }
        // `force_steps` rapier steps, the forces and the road evaluated anew before each.
        let n = self.opts.force_steps.max(1);
        let hs = h / n as f64;
        for i in 0..n {
            if i > 0 {
                road.sample(t + hs * i as f64, true, &mut z, &mut vz);
                self.road_z = z[0];
                self.road_v = vz[0];
            }
            // Nothing is carried across a step that delivers an impulse.
            let keep = self.opts.predict_velocity && self.pending_impulse == 0.0;
            self.apply_forces(hs);
            self.carried.step(&mut self.world, &self.bodies, hs, keep);
            let (c, a, _) = self.wheel_geometry();
            let ts = if i + 1 == n {
                t + h
            } else {
                t + hs * (i + 1) as f64
            };
            if let Some(Err(e)) = self.surface.as_mut().map(|s| s.advance(road, ts, hs, c, a)) {
                self.fault = Some(e);
            }
        }
        road.sample(t + h, true, &mut z, &mut vz);
        self.road_z = z[0];
        self.road_v = vz[0];
    }

    fn jump(&mut self, _wheel: usize, dz: f64) {
        if dz.abs() < JUMP_FLOOR_M {
            // Rounding, not a road: a held input interpolated by a master moves by an ulp.
            self.road_z += dz;
            return;
        }
        // The road's jump changes the forces between steps: nothing to carry forward.
        self.carried.clear();
        if self.surface.is_some() {
            // The surface has the step's edge itself: the tyre rolls over it.
            self.road_z += dz;
            return;
        }
        // The post's velocity is dz·δ(t): the tyre damper gives the wheel an impulse c_t·dz,
        // delivered as a force over the next rapier step (an impulse on a link's rigid body
        // is lost: rapier writes a tree's link velocities from its generalized ones).
        let ct = self.tire.damping;
        let (_, _, cp) = self.wheel_geometry();
        let in_contact = self.post_z0 + self.road_z + dz > cp.z;
        if in_contact && ct > 0.0 {
            self.pending_impulse += ct * dz;
        }
        if self.opts.predict_velocity {
            self.pending_jump += dz;
        }
        self.road_z += dz;
    }

    fn outputs(&self, out: &mut [f64]) {
        let chassis = self.body(self.chassis);
        let (c, axis, _) = self.wheel_geometry();
        let (fs, fd, rate) = self.coilover();
        let (len, ..) = self.line(&self.spring);
        let bz = chassis.translation().z - self.design_body_z;
        let wz = c.z - self.design_wheel_z;
        let vals = [
            self.road_z,
            bz,
            chassis.linvel().z,
            self.az,
            wz,
            self.body(self.tire.link).velocity_at_point(c).z,
            bz - wz,
            self.tire_force(),
            fs,
            fd,
            self.u,
            len,
            rate,
            camber_deg(&n(axis)),
            toe_deg(&n(axis)),
            self.loop_error(),
        ];
        out[..vals.len()].copy_from_slice(&vals);
        let mut i = vals.len();
        if let Some(r) = &self.rack {
            let (x, v) = self.rack_state(r);
            out[i] = x;
            out[i + 1] = RACK_K * (r.rest() - x) - RACK_C * v;
            i += 2;
        }
        for (ends, el, l0) in &self.elements {
            let (len, rate, ..) = self.line(ends);
            let (f, engaged) = el.force(l0 - len, -rate);
            out[i..i + 3].copy_from_slice(&[f, len, rate]);
            i += 3;
            if el.is_stop() {
                out[i] = if engaged { 1.0 } else { 0.0 };
                i += 1;
            }
        }
    }

    fn signal(&self, idx: usize) -> f64 {
        let mut out = vec![0.0; self.names.len()];
        self.outputs(&mut out);
        out[idx]
    }

    fn static_report(&self) -> Vec<(String, f64)> {
        let e = &self.eq;
        vec![
            ("spring_force_n".into(), e.spring_preload_n),
            ("tire_force_n".into(), e.tire_load_n),
            ("motion_ratio".into(), e.motion_ratio),
            ("wheel_rate_n_per_m".into(), e.wheel_rate_n_per_m),
            ("unsprung_mass_kg".into(), e.unsprung_mass_kg),
            ("sprung_mass_kg".into(), e.sprung_mass_kg),
        ]
    }

    fn modes(&self) -> Vec<Mode> {
        Vec::new()
    }

    fn check_dt(&self, dt: f64) -> Result<(), String> {
        let w = self.omega_max();
        if dt * w > 1.0 {
            return Err(format!(
                "dt {dt} s is too large for the tyre stiffness: the wheel hop on tyre, spring and stops ({:.1} Hz) needs dt below {:.2e} s",
                w / (2.0 * std::f64::consts::PI),
                1.0 / w
            ));
        }
        Ok(())
    }

    fn energy(&self) -> Option<f64> {
        let g = self.opts.gravity;
        let mut e = 0.0;
        e += bodies_energy(&self.world, &self.bodies, self.carriers(), g);
        let (len, ..) = self.line(&self.spring);
        let d = (self.spring_d0 + self.spring_l0 - len).max(0.0);
        e += self.eq.equilibrium.spring_curve.energy(d);
        for (ends, el, l0) in &self.elements {
            e += el.energy(l0 - self.line(ends).0);
        }
        let (_, _, cp) = self.wheel_geometry();
        let pen = (self.post_z0 + self.road_z - cp.z).max(0.0);
        e += 0.5 * self.tire.stiffness * pen * pen;
        e += super::bushing::energy(&self.mech, &self.world, &self.bodies);
        Some(e)
    }

    fn divergence(&self) -> Option<String> {
        if let Some(f) = &self.fault {
            return Some(f.clone());
        }
        for (i, h) in self.bodies.iter().enumerate() {
            let b = &self.world.bodies[*h];
            let p = b.translation();
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())
                || b.linvel().length() > 100.0
            {
                return Some(format!("link '{}' ran away", self.mech.links[i].name));
            }
        }
        let gap = self.loop_error();
        if gap > LOOP_GAP_LIMIT_M {
            return Some(format!(
                "a loop closure opened by {gap:.3e} m (limit {LOOP_GAP_LIMIT_M:e} m; likely \
                 cause: the linkage near a locked or singular position, or dt too large)"
            ));
        }
        for &(i, lo, hi) in &self.limited {
            let q = self.joint_coordinate(i);
            if q < lo || q > hi {
                let j = &self.mech.joints[i];
                let unit = if j.kind == JointKind::Prismatic {
                    "m"
                } else {
                    "rad"
                };
                return Some(format!(
                    "joint '{}' at {q:.4} {unit}, beyond its URDF limits [{lo}, {hi}] {unit} \
                     (likely cause: a road input larger than the corner's travel)",
                    j.name
                ));
            }
        }
        // The wheel below the road by more than the tyre can deflect: it fell through.
        let (_, _, cp) = self.wheel_geometry();
        let sink = self.post_z0 + self.road_z - cp.z;
        if sink > self.tire.radius {
            return Some(format!(
                "the wheel is {sink:.3} m below the road surface, more than the tyre radius \
                 {} m: it fell through the road (likely cause: a road step higher than the \
                 tyre can deflect, or a tyre too soft for its load)",
                self.tire.radius
            ));
        }
        None
    }

    fn boxed_clone(&self) -> Box<dyn Plant> {
        let mut p =
            MultibodyPlant::new(self.mech.clone(), self.opts.clone()).expect("built before");
        p.eq = self.eq.clone();
        Box::new(p)
    }

    fn duplicate(&self) -> Option<Box<dyn Plant>> {
        // rapier's world is plain data: its copy steps as the original does.
        Some(Box::new(self.clone()))
    }

    fn state(&self) -> Vec<f64> {
        let mut s = Vec::new();
        for h in self.carriers().map(|i| self.bodies[i]) {
            let b = &self.world.bodies[h];
            let (p, vel) = (b.translation(), b.linvel());
            s.extend_from_slice(&[p.x, p.y, p.z, vel.x, vel.y, vel.z]);
        }
        s
    }
}

impl super::Draw3d for MultibodyPlant {
    fn frame3d(&self) -> super::Frame3d {
        let mut f = super::Frame3d::default();
        for i in (0..self.bodies.len()).filter(|&i| i != self.mech.root) {
            let pose = *self.body(i).position() * self.offset[i];
            let (t, q) = (pose.translation, pose.rotation);
            f.links.push((
                self.mech.links[i].name.clone(),
                [t.x, t.y, t.z],
                [q.x, q.y, q.z, q.w],
            ));
        }
        use super::LineKind;
        let (fs, fd, _) = self.coilover();
        let (_, _, _, p1, p2) = self.line(&self.spring);
        f.lines.push((
            "coilover".into(),
            [p1.x, p1.y, p1.z],
            [p2.x, p2.y, p2.z],
            fs + fd,
        ));
        let static_n = self.eq.spring_preload_n;
        f.line_kinds.push(if self.eq.damper_ns_per_m > 0.0 {
            LineKind::Coilover {
                static_n,
                design_m: self.spring_l0,
            }
        } else {
            LineKind::Spring { static_n }
        });
        for ((ends, el, l0), st) in self.elements.iter().zip(&self.eq.equilibrium.elements) {
            let (len, rate, _, p1, p2) = self.line(ends);
            let (line, kind) = element_drawing(el, *l0, len, rate, (p1, p2), st.force_n);
            f.lines.push(line);
            f.line_kinds.push(kind);
        }
        for (lp, e) in self.mech.loops.iter().zip(&self.loops) {
            let p = self.point(e.l1, e.p1);
            // A loop's first link's joint to its parent: draw the link from there to the loop.
            if let Some(j) = self.mech.parent_joint(e.l1) {
                let lj = &self.mech.links[e.l1];
                let a = self.point(
                    e.l1,
                    v(&(lj.frame_rot.inverse() * (j.point - lj.frame_origin))),
                );
                f.lines
                    .push((lp.name.clone(), [a.x, a.y, a.z], [p.x, p.y, p.z], 0.0));
                f.line_kinds.push(LineKind::Plain);
            }
        }
        f.bushings = super::bushing::drawing(&self.mech, &self.world, &self.bodies);
        let (c, axis, cp) = self.wheel_geometry();
        let ft = self.tire_force();
        f.contact = Some(([cp.x, cp.y, cp.z], [0.0, 0.0, ft]));
        // The patch of a radial tyre deflected by δ: a chord of 2√(2Rδ − δ²).
        let k_t = self.tire.stiffness;
        let depth = match &self.surface {
            Some(s) => s.touch().map_or(0.0, |c| c.depth),
            None => ft / k_t,
        }
        .clamp(0.0, self.tire.radius);
        let r = self.tire.radius;
        f.patch = Some((
            [cp.x, cp.y, cp.z],
            2.0 * (2.0 * r * depth - depth * depth).sqrt(),
            self.tyre_width,
        ));
        f.road = Some((self.post_z0 + self.road_z, [c.x, c.y]));
        f.on_surface = self.surface.is_some();
        if let Some(d) = &self.drawing {
            // Design hardpoints carried by their links' motion since design.
            let moved = |link: usize, p: &Vector3<f64>| {
                let l = &self.mech.links[link];
                let (o, r) = self.link_pose(link);
                o + r * (l.frame_rot.inverse() * (p - l.frame_origin))
            };
            let (points, construction) = d.draw(moved, &n(c), &n(axis), self.tire.radius);
            f.linkage = Some(points);
            f.construction = Some(construction);
        }
        let (fs, ..) = self.coilover();
        f.readout = vec![
            ("camber (deg)".into(), camber_deg(&n(axis))),
            ("toe (deg)".into(), toe_deg(&n(axis))),
            (
                // Wheel travel relative to the body, bump positive (−susp_defl_m).
                "travel (mm)".into(),
                1e3 * ((c.z - self.design_wheel_z)
                    - (self.body(self.chassis).translation().z - self.design_body_z)),
            ),
            ("spring force (kN)".into(), 1e-3 * fs),
        ];
        if let Some(c) = &f.construction {
            f.readout.extend([
                (
                    "scrub radius (mm)".into(),
                    1e3 * (c.contact.y - c.kingpin_ground.y),
                ),
                (
                    "caster trail (mm)".into(),
                    1e3 * (c.kingpin_ground.x - c.contact.x),
                ),
                ("side-view angle (deg)".into(), c.side_view_angle_deg),
            ]);
            if let Some(rc) = c.roll_centre {
                f.readout
                    .push(("roll centre height (mm)".into(), 1e3 * rc.z));
            }
        }
        if let Some(r) = &self.rack {
            f.readout
                .push(("rack (mm)".into(), 1e3 * self.rack_state(r).0));
        }
        f
    }
}
