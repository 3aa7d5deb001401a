//! What the rapier corner and the rapier car share: the world built from a mechanism (bodies,
//! the tree as multibody joints, the loops as impulse ball joints), the solver's options, the
//! wheel folded into its upright, force lines between bodies, the post tyre's force law, and
//! the conversions between nalgebra and rapier's glam types.

use nalgebra::{Rotation3, Vector3};
use rapier3d_f64::prelude::*;

use crate::model::mechanism::{JointKind, Mechanism};

pub(crate) type V = rapier3d_f64::math::Vector;

pub(crate) fn v(p: &Vector3<f64>) -> V {
    V::new(p.x, p.y, p.z)
}
pub(crate) fn n(p: V) -> Vector3<f64> {
    Vector3::new(p.x, p.y, p.z)
}
pub(crate) fn quat(r: &Rotation3<f64>) -> rapier3d_f64::math::Rotation {
    let m = r.matrix();
    let cols = rapier3d_f64::math::Matrix::from_cols(
        V::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        V::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        V::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    );
    rapier3d_f64::math::Rotation::from_mat3(&cols)
}

/// Options of the rapier corner and car.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Gravity, m/s².
    pub gravity: f64,
    /// Rapier solver iterations per step.
    pub solver_iterations: usize,
    /// Tree joints as reduced-coordinate multibody joints (true) or as impulse joints
    /// between free rigid bodies (false).
    pub multibody_tree: bool,
    /// Hold the chassis at its design height (a kinematics rig) instead of letting it heave.
    pub fixed_chassis: bool,
    /// Springs are evaluated this fraction of a step ahead; `None`: (n − 1)/(2n) for n
    /// solver substeps, the lag of a force held over the step against the substepped motion.
    pub force_lead: Option<f64>,
    /// How the tyre meets the road.
    pub contact: Contact,
    /// Internal projected Gauss–Seidel iterations per substep (rapier's
    /// `num_internal_pgs_iterations`): they close the loops tighter at few substeps.
    pub pgs_iterations: usize,
    /// Fold the wheel into its upright when that is exact: see [`wheel_merge`].
    pub merge_wheel: bool,
    /// Rapier steps per plant step, the forces (springs, dampers, stops, anti-roll bars,
    /// tyres) and the road evaluated anew before each: forces follow the state within the
    /// step instead of being held through rapier's substeps (`solver_iterations` per rapier
    /// step). 1: one rapier step per plant step.
    pub force_steps: usize,
    /// Feed velocity-dependent forces (dampers, tyre damping) the velocities carried from
    /// half a step behind (where rapier's symplectic Euler leaves them) to the state's time:
    /// the step's error falls with dt² instead of dt (corner and car; false: rapier's
    /// velocities as they are, first order).
    pub predict_velocity: bool,
    /// Rapier's position-stabilisation passes per substep (`None`: rapier's default). They
    /// are sweeps in the joints' order, so they break the mirror symmetry of impulse joints.
    pub stabilization_iterations: Option<usize>,
}

/// Whether the wheel can be folded into its upright exactly, and why not when it cannot.
///
/// An axisymmetric wheel on a revolute spin joint, with its centre of mass on the axis and no
/// torque about the axis, keeps its absolute spin rate (zero from rest): its spin coordinate is
/// cyclic with zero momentum, and the Routhian of the corner is that of the upright carrying
/// the wheel's mass and its inertia with the spin part removed, I_w − I_s·a·aᵀ. Our tyres
/// apply no torque about the axis: the post's vertical force acts at the rim's lowest point,
/// whose lever arm lies in the plane of the axis and the vertical; the surface ball's normal
/// force passes through the wheel centre. A drive or brake torque, or a longitudinal tyre force
/// at the contact patch, would break this (no such element exists yet).
pub fn wheel_merge(m: &Mechanism) -> Result<(usize, usize), String> {
    let tire = m.tire.as_ref().ok_or("no tyre")?;
    wheel_merge_link(m, tire.link)
}

/// [`wheel_merge`] for the wheel link `w` (a car has four): the wheel and its upright.
pub fn wheel_merge_link(m: &Mechanism, w: usize) -> Result<(usize, usize), String> {
    let j = m.parent_joint(w).ok_or("the tyre's link has no joint")?;
    if j.kind != JointKind::Revolute || j.limits.is_some() {
        return Err("the wheel is not on a free revolute (spin) joint".into());
    }
    if m.joints.iter().any(|k| k.parent == w)
        || m.loops.iter().any(|l| l.link1 == w || l.link2 == w)
    {
        return Err("other links hang on the wheel".into());
    }
    let mut lines = m
        .coilover
        .iter()
        .map(|c| &c.line)
        .chain(m.actuator.iter())
        .chain(m.elements.iter().map(|e| &e.line));
    if lines.any(|l| l.link1 == w || l.link2 == w) {
        return Err("a force element acts on the wheel".into());
    }
    let l = &m.links[w];
    let a = j.axis.normalize();
    let scale = l.inertia.trace().max(1e-12);
    let ia = l.inertia * a;
    let is = a.dot(&ia);
    if (ia - a * is).norm() > 1e-9 * scale {
        return Err("the spin axis is not a principal axis of the wheel's inertia".into());
    }
    let u = a
        .cross(&Vector3::x())
        .try_normalize(1e-6)
        .unwrap_or_else(|| a.cross(&Vector3::y()).normalize());
    let t = a.cross(&u);
    let (iu, it, iut) = (
        u.dot(&(l.inertia * u)),
        t.dot(&(l.inertia * t)),
        u.dot(&(l.inertia * t)),
    );
    if (iu - it).abs() > 1e-9 * scale || iut.abs() > 1e-9 * scale {
        return Err("the wheel's inertia is not axisymmetric about its spin axis".into());
    }
    if (l.com - j.point).cross(&a).norm() > 1e-9 {
        return Err("the wheel's centre of mass is off its spin axis".into());
    }
    Ok((w, j.parent))
}

/// How the tyre meets the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Contact {
    /// A flat post under the rim's lowest point follows the road height (a post rig).
    #[default]
    Post,
    /// The road is a parry3d heightfield that moves under the wheel at the driving speed; a
    /// ball of the tyre's radius finds the touch and the normal, so short bumps are enveloped
    /// by the radius; the force acts at the thin disc's point along that normal
    /// ([`super::road_surface`]).
    Surface,
}

impl Options {
    /// The corner at `steps` rapier steps per step (one substep each, the forces and the road
    /// evaluated before each) of `pgs` Gauss–Seidel iterations: an accuracy level's
    /// (`model::params::Accuracy::solver`).
    pub fn corner(steps: usize, pgs: usize) -> Options {
        Options {
            solver_iterations: 1,
            force_steps: steps.max(1),
            pgs_iterations: pgs.max(1),
            ..Options::default()
        }
    }
}

impl Default for Options {
    /// The corner at its reference level (`model::params::Accuracy::Reference`).
    fn default() -> Self {
        let (steps, pgs) = crate::model::params::Accuracy::Reference.solver();
        Options {
            gravity: crate::model::params::G,
            solver_iterations: 1,
            multibody_tree: true,
            fixed_chassis: false,
            force_lead: None,
            contact: Contact::Post,
            pgs_iterations: pgs,
            merge_wheel: true,
            force_steps: steps,
            predict_velocity: true,
            stabilization_iterations: None,
        }
    }
}

/// A force element's ends in its links' local frames.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ends {
    pub(crate) l1: usize,
    pub(crate) l2: usize,
    pub(crate) p1: V,
    pub(crate) p2: V,
}

/// Largest loop-closure gap a run may have, m: beyond it the linkage is no longer the one the
/// URDF describes (gaps are ~1e-6 m in a healthy run).
pub const LOOP_GAP_LIMIT_M: f64 = 1e-3;

/// A force element as a line of a 3D frame and what it is: its ends, its force now (N,
/// compression positive) and, for a spring, its static force (the colour scale).
pub(crate) fn element_drawing(
    el: &crate::model::mechanism::Element,
    l0: f64,
    len: f64,
    rate: f64,
    (p1, p2): (V, V),
    static_n: f64,
) -> ((String, [f64; 3], [f64; 3], f64), super::LineKind) {
    use super::LineKind;
    use crate::model::mechanism::ElementKind;
    let (force, engaged) = el.force(l0 - len, -rate);
    let kind = match el.kind {
        ElementKind::Damper { .. } => LineKind::Damper { design_m: l0 },
        ElementKind::BumpStop { .. } => LineKind::Stop {
            bump: true,
            engaged,
        },
        ElementKind::ReboundStop { .. } => LineKind::Stop {
            bump: false,
            engaged,
        },
        ElementKind::Spring { .. } => LineKind::Spring { static_n },
    };
    (
        (
            el.line.name.clone(),
            [p1.x, p1.y, p1.z],
            [p2.x, p2.y, p2.z],
            force,
        ),
        kind,
    )
}

/// The links that carry a rapier body: every moving link, less one folded into its host
/// (`host[i]` the link whose body carries link `i`).
pub(crate) fn carriers<'a>(
    m: &'a Mechanism,
    host: &'a [usize],
) -> impl Iterator<Item = usize> + 'a {
    (0..host.len()).filter(move |&i| i != m.root && host[i] == i)
}

/// Kinetic and gravitational energy (gravity `g` m/s² along −z, zero at z = 0) of the bodies of
/// `links`, J.
pub(crate) fn bodies_energy(
    w: &PhysicsWorld,
    bodies: &[RigidBodyHandle],
    links: impl Iterator<Item = usize>,
    g: f64,
) -> f64 {
    links
        .map(|i| {
            let b = &w.bodies[bodies[i]];
            b.kinetic_energy() + b.mass() * g * b.center_of_mass().z
        })
        .sum()
}

/// The tyre's width for drawing: the length of the wheel link's cylinder visual, else 0.2 m.
pub fn tyre_width(m: &Mechanism, wheel: usize) -> f64 {
    m.links[wheel]
        .visuals
        .iter()
        .find_map(|v| match v.shape {
            crate::model::mechanism::VisualShape::Cylinder { length, .. } => Some(length),
            _ => None,
        })
        .unwrap_or(0.2)
}

/// A built world: the world, each link's body, each tree joint's multibody handle (by joint
/// index).
pub(crate) type RapierWorld = (
    PhysicsWorld,
    Vec<RigidBodyHandle>,
    Vec<(usize, MultibodyJointHandle)>,
);

/// A rapier world for a mechanism: a body per link that carries one (`host[i] == i`) at its
/// start frame, the tree as multibody joints whose zero is the start (or impulse joints), the
/// loops as impulse ball joints, damping zeroed; primed with an empty step. Returns the world,
/// each link's body and each tree joint's multibody handle by joint index.
pub(crate) fn rapier_world(
    m: &Mechanism,
    host: &[usize],
    start_frames: &[Frame],
    opts: &Options,
    locked_chassis: Option<usize>,
    dt: f64,
) -> Result<RapierWorld, String> {
    let mut w = PhysicsWorld::new();
    w.gravity = V::new(0.0, 0.0, -opts.gravity);
    w.integration_parameters.dt = dt;
    w.integration_parameters.num_solver_iterations = opts.solver_iterations.max(1);
    w.integration_parameters.num_internal_pgs_iterations = opts.pgs_iterations.max(1);
    if let Some(s) = opts.stabilization_iterations {
        w.integration_parameters
            .num_internal_stabilization_iterations = s;
    }
    // Mass properties of link `k` in the frame of link `i` (a folded wheel loses the
    // inertia about its spin axis: see `wheel_merge`).
    let props = |i: usize, k: usize| {
        let (li, lk) = (&m.links[i], &m.links[k]);
        let rinv = li.frame_rot.inverse();
        let com = v(&(rinv * (lk.com - li.frame_origin)));
        let mut inertia = lk.inertia;
        if k != i {
            if let Some(j) = m.parent_joint(k) {
                let a = j.axis.normalize();
                inertia -= a * a.transpose() * a.dot(&(lk.inertia * a));
            }
        }
        let il = rinv.matrix() * inertia * rinv.matrix().transpose();
        let im = rapier3d_f64::math::Matrix::from_cols(
            V::new(il[(0, 0)], il[(1, 0)], il[(2, 0)]),
            V::new(il[(0, 1)], il[(1, 1)], il[(2, 1)]),
            V::new(il[(0, 2)], il[(1, 2)], il[(2, 2)]),
        );
        MassProperties::with_inertia_matrix(com, lk.mass, im)
    };
    let mut bodies = Vec::with_capacity(m.links.len());
    let start: Vec<rapier3d_f64::math::Pose> = start_frames
        .iter()
        .map(|(o, r)| rapier3d_f64::math::Pose::from_parts(v(o), quat(r)))
        .collect();
    for (i, pose) in start.iter().copied().enumerate() {
        let rb = if i == m.root {
            RigidBodyBuilder::fixed().pose(pose).build()
        } else if host[i] != i {
            // Carried by its host: no body of its own.
            bodies.push(RigidBodyHandle::invalid());
            continue;
        } else {
            let mut mp = props(i, i);
            for k in (0..m.links.len()).filter(|&k| k != i && host[k] == i) {
                mp += props(i, k);
            }
            RigidBodyBuilder::dynamic()
                .pose(pose)
                .additional_mass_properties(mp)
                .can_sleep(false)
                .build()
        };
        bodies.push(w.bodies.insert(rb));
    }
    for i in 0..bodies.len() {
        bodies[i] = bodies[host[i]];
    }
    let mut handles = Vec::new();
    let mut named = Vec::new();
    for (ji, j) in m
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| host[j.child] == j.child)
    {
        let (pl, cl) = (&m.links[j.parent], &m.links[j.child]);
        let a1 = v(&(pl.frame_rot.inverse() * (j.point - pl.frame_origin)));
        let a2 = v(&(cl.frame_rot.inverse() * (j.point - cl.frame_origin)));
        let ax1 = v(&(pl.frame_rot.inverse() * j.axis));
        let ax2 = v(&(cl.frame_rot.inverse() * j.axis));
        if j.kind == JointKind::Free {
            // A free chassis is the root of the rapier multibody: no joint to the ground.
            continue;
        }
        // A bushed joint: all six axes free, its frame at the elastic centre along the
        // bushings' axis (their forces are applied each step: `super::bushing`).
        let bushed = super::bushing::joint_frame(m, ji);
        let (a1, a2, ax1, ax2) = match &bushed {
            Some((c, axis, ..)) => (
                v(&(pl.frame_rot.inverse() * (c - pl.frame_origin))),
                v(&(cl.frame_rot.inverse() * (c - cl.frame_origin))),
                v(&(pl.frame_rot.inverse() * axis)),
                v(&(cl.frame_rot.inverse() * axis)),
            ),
            None => (a1, a2, ax1, ax2),
        };
        let mask = match j.kind {
            _ if bushed.is_some() => JointAxesMask::empty(),
            JointKind::Prismatic if locked_chassis == Some(j.child) => {
                JointAxesMask::LOCKED_FIXED_AXES
            }
            JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            JointKind::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
            JointKind::Ball => JointAxesMask::LOCKED_SPHERICAL_AXES,
            JointKind::Fixed | JointKind::Free => JointAxesMask::LOCKED_FIXED_AXES,
        };
        let mut joint = GenericJointBuilder::new(mask)
            .local_anchor1(a1)
            .local_anchor2(a2)
            .local_axis1(ax1)
            .local_axis2(ax2)
            .build();
        // The joint's zero is the start pose (the static position, which is the design
        // position unless a spring's free length moves it).
        joint.local_frame2 = start[j.child].inverse() * start[j.parent] * joint.local_frame1;
        if opts.multibody_tree {
            let h = w
                .multibody_joints
                .insert(bodies[j.parent], bodies[j.child], joint, true)
                .ok_or_else(|| {
                    format!("rapier refused joint '{}' in the multibody tree", j.name)
                })?;
            handles.push(h);
            named.push((ji, h));
        } else {
            w.impulse_joints
                .insert(bodies[j.parent], bodies[j.child], joint, true);
        }
    }
    // A point of a link in the frame of the body that carries it.
    let local = |l: usize, p: &Vector3<f64>| {
        let link = &m.links[host[l]];
        v(&(link.frame_rot.inverse() * (p - link.frame_origin)))
    };
    for lp in &m.loops {
        let joint = SphericalJointBuilder::new()
            .local_anchor1(local(lp.link1, &lp.point))
            .local_anchor2(local(lp.link2, &lp.point));
        w.impulse_joints
            .insert(bodies[lp.link1], bodies[lp.link2], joint, true);
    }
    // Rapier damps every free multibody DoF by 0.1 by default: this model has none.
    for h in &handles {
        if let Some((mb, _)) = w.multibody_joints.get_mut(*h) {
            mb.damping_mut().fill(0.0);
        }
    }
    // Rapier computes world mass properties inside its first step: prime it with a step
    // in which nothing acts, so the first real step starts from complete data.
    let g = w.gravity;
    w.gravity = V::ZERO;
    w.integration_parameters.dt = 1e-9;
    w.step();
    w.gravity = g;
    w.integration_parameters.dt = dt;
    Ok((w, bodies, named))
}

/// One rapier step of the world, the tree's link velocities then brought to the step's end.
///
/// Rapier 0.36 writes a multibody's generalized velocities into its links' rigid bodies at
/// the start of each substep, not after the last one: after `step()` every link of a tree
/// reports the velocity from before its last substep (a whole step behind at one substep),
/// while its pose is the step's end. Dampers, tyre damping and signals read those
/// velocities, so the tree was off by a first-order error with a large constant (the car's
/// heave 0.41 % at 1 ms against MuJoCo, 0.012 % once the velocities are brought up to date).
/// Each link's velocity is its body Jacobian at the new pose (rapier's, from the step's last
/// forward kinematics) times the generalized velocities (linear at its centre of mass, as a
/// rigid body's). Impulse-joint bodies are left as rapier leaves them (already current).
pub(crate) fn step_world(w: &mut PhysicsWorld) {
    w.step();
    sync_link_velocities(w);
}

/// Velocities at the state's time for the forces that depend on them. Rapier's step
/// (symplectic Euler) leaves velocities half a step behind the positions; a damper fed them
/// lags by h/2, a first-order error. Each body's velocity before the last rapier step is kept
/// and the velocity now carried forward along the change over that step (second order);
/// where nothing is kept (the start, after a jump, a step not kept) the stored velocity is
/// used.
#[derive(Debug, Clone, Default)]
pub(crate) struct CarriedVelocity {
    /// Each body's velocity (linear, angular) before the last rapier step, and the buffer
    /// the next step fills (the two trade places: no allocation).
    prev: Vec<(V, V)>,
    spare: Vec<(V, V)>,
    /// The fraction of the last step's change that takes its velocity to the state's time.
    lead: f64,
    /// The last rapier step, s (0 at the start or after a jump).
    last_h: f64,
}

impl CarriedVelocity {
    /// Nothing to carry forward (the start, a jump).
    pub(crate) fn clear(&mut self) {
        self.prev.clear();
        self.last_h = 0.0;
    }

    /// The velocity of body `b` (the body of index `i`) at world point `p` at the state's
    /// time.
    pub(crate) fn at(&self, i: usize, b: &RigidBody, p: V) -> V {
        let (lin, ang) = match self.prev.get(i) {
            Some((v0, w0)) => (
                b.linvel() + (b.linvel() - *v0) * self.lead,
                b.angvel() + (b.angvel() - *w0) * self.lead,
            ),
            None => (b.linvel(), b.angvel()),
        };
        lin + ang.cross(p - b.center_of_mass())
    }

    /// One rapier step of `h` s of `w` ([`step_world`]); with `keep` the velocities of
    /// `bodies` before it become the base of [`Self::at`], else nothing is carried from it.
    pub(crate) fn step(
        &mut self,
        w: &mut PhysicsWorld,
        bodies: &[RigidBodyHandle],
        h: f64,
        keep: bool,
    ) {
        let mut before = std::mem::take(&mut self.spare);
        before.clear();
        if keep {
            before.extend(bodies.iter().map(|hd| {
                let b = &w.bodies[*hd];
                (b.linvel(), b.angvel())
            }));
        }
        w.integration_parameters.dt = h;
        step_world(w);
        self.spare = std::mem::replace(&mut self.prev, before);
        self.lead = h / (h + self.last_h);
        self.last_h = h;
    }
}

/// Every multibody link's rigid-body velocity set from the tree's generalized velocities
/// (its body Jacobian at the current pose times them): after a step, or after the
/// generalized velocities were set (a car started at speed).
pub(crate) fn sync_link_velocities(w: &mut PhysicsWorld) {
    let (mbs, bodies) = (&w.multibody_joints, &mut w.bodies);
    for mb in mbs.multibodies() {
        let qd = mb.generalized_velocity();
        for (i, link) in mb.links().enumerate() {
            let jac = mb.body_jacobian(i);
            let mut vel = [0.0; 6];
            for (r, out) in vel.iter_mut().enumerate() {
                *out = (0..qd.len()).map(|c| jac[(r, c)] * qd[c]).sum();
            }
            if let Some(b) = bodies.get_mut(link.rigid_body_handle()) {
                b.set_linvel(V::new(vel[0], vel[1], vel[2]), false);
                b.set_angvel(V::new(vel[3], vel[4], vel[5]), false);
            }
        }
    }
}

/// A copy of `w` that steps as `w` does: every set of bodies, colliders, joints and contacts
/// copied (rapier keeps its warm-start impulses there), the pipelines (workspaces rebuilt at
/// every step) new.
pub(crate) fn copy_world(w: &PhysicsWorld) -> PhysicsWorld {
    PhysicsWorld {
        gravity: w.gravity,
        integration_parameters: w.integration_parameters,
        physics_pipeline: PhysicsPipeline::new(),
        collision_pipeline: CollisionPipeline::new(),
        islands: w.islands.clone(),
        broad_phase: w.broad_phase.clone(),
        narrow_phase: w.narrow_phase.clone(),
        bodies: w.bodies.clone(),
        colliders: w.colliders.clone(),
        impulse_joints: w.impulse_joints.clone(),
        multibody_joints: w.multibody_joints.clone(),
        soft_bodies: w.soft_bodies.clone(),
        ccd_solver: w.ccd_solver.clone(),
    }
}

/// A link frame in the world: origin (m) and rotation.
pub(crate) type Frame = (Vector3<f64>, Rotation3<f64>);

/// The post tyre's force law: a radial spring-damper that only pushes, N (up). `pen` is the
/// post's penetration of the rim's lowest point (m, positive in contact) and `rate` its rate
/// (m/s, positive closing).
pub(crate) fn post_tire_force(stiffness: f64, damping: f64, pen: f64, rate: f64) -> f64 {
    if pen <= 0.0 {
        0.0
    } else {
        (stiffness * pen + damping * rate).max(0.0)
    }
}

/// A wheel's centre, outboard spin axis and lowest rim point (world), from its body and its
/// centre and axis in the body's frame.
pub(crate) fn wheel_geometry(b: &RigidBody, centre: V, axis: V, radius: f64) -> (V, V, V) {
    let c = b.position().transform_point(centre);
    let a = b.rotation() * axis;
    let down = V::Z - a * a.z;
    (c, a, c - down.normalize() * radius)
}

/// Add a force `f` at world point `p` to a body (as a force and the torque about its centre of
/// mass; rapier keeps both until they are reset).
pub(crate) fn push(b: &mut RigidBody, f: V, p: V) {
    let com = b.center_of_mass();
    b.add_force(f, false);
    b.add_torque((p - com).cross(f), false);
}
