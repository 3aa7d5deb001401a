//! Bushings in the rapier plants (the corner's and the car's).
//!
//! A bushed tree joint is a multibody joint with all six axes free, its frame at the joint's
//! elastic centre with x along the bushings' axis. Each bushing's force and moment
//! ([`crate::model::bushing::Bushing::wrench`], its damping likewise) are applied exactly,
//! from the two links' poses and velocities, before each rapier step. Stiff rubber on light
//! arms has modes far above the ride's (several hundred Hz), so each free axis also carries an
//! implicit part: rapier's joint spring with its rest at the axis's coordinate now, at a part
//! of the combined rate (none where the explicit force is stable, up to half for a stiff one:
//! stable for any rate), and rapier's
//! implicit joint damping at the combined damping, whose start-of-step value is handed back as
//! an explicit force so that only the change over the step is implicit. The combined rates
//! are the bushings' rates moved to the elastic centre (diagonal there for bushings on one
//! axis); only the implicit parts use them, the forces are each bushing's own.

use nalgebra::{Rotation3, Vector3};
use rapier3d_f64::prelude::*;

use crate::model::bushing::{Bushed, Direction};
use crate::model::mechanism::Mechanism;

type V = rapier3d_f64::math::Vector;

fn v(p: &Vector3<f64>) -> V {
    V::new(p.x, p.y, p.z)
}

fn n(p: V) -> Vector3<f64> {
    Vector3::new(p.x, p.y, p.z)
}

/// A bushed tree joint in rapier.
#[derive(Debug, Clone)]
pub(crate) struct BushedJoint {
    /// The joint (index into the mechanism's joints) and its multibody handle.
    pub(crate) joint: usize,
    pub(crate) handle: Option<MultibodyJointHandle>,
    /// Combined stiffness and damping per free axis at the elastic centre (linear x, y, z;
    /// angular x, y, z of the joint frame; x the axis).
    k: [f64; 6],
    c: [f64; 6],
    /// Each axis's apparent inverse inertia (1/kg or 1/(kg·m²), the others free: rapier's
    /// `dof_inverse_inertia`), at the start.
    inv_inertia: [f64; 6],
    /// Half of every rate implicit, whatever the frequencies (see [`attach`]).
    half: bool,
}

/// The fraction of a bushed axis's combined rate made implicit over a (sub)step `h`: none
/// while the axis's frequency ω (its rate over its apparent inertia) keeps ω·h ≤ 1, where the
/// explicit force is stable with a margin of two and keeps the scheme symplectic (no
/// numerical damping), rising towards ½ for a stiff one (stable for any rate):
/// ½·(1 − 1/(ωh)²).
fn implicit_fraction(k: f64, inv_inertia: f64, h: f64) -> f64 {
    let wh2 = k * inv_inertia * h * h;
    if wh2 <= 1.0 {
        0.0
    } else {
        0.5 * (1.0 - 1.0 / wh2)
    }
}

/// A bushed joint's elastic centre and axis (world, m) and its six combined rates and damping.
pub(crate) type JointFrame = (Vector3<f64>, Vector3<f64>, [f64; 6], [f64; 6]);

/// A bushed joint's frame: its elastic centre (world at design, m: the bushings' centres
/// weighted by their radial rates), its axis, and the combined rates and damping there.
pub(crate) fn joint_frame(m: &Mechanism, ji: usize) -> Option<JointFrame> {
    let bs: Vec<_> = m
        .bushings
        .iter()
        .filter(|b| b.at == Bushed::Joint(ji))
        .collect();
    let first = bs.first()?;
    let axis = first.axis.normalize();
    let wsum: f64 = bs.iter().map(|b| b.rate(Direction::Radial)).sum();
    let centre = if wsum > 0.0 {
        bs.iter()
            .map(|b| b.point * b.rate(Direction::Radial))
            .sum::<Vector3<f64>>()
            / wsum
    } else {
        first.point
    };
    let (mut k, mut c) = ([0.0; 6], [0.0; 6]);
    for b in &bs {
        let s2 = (b.point - centre).dot(&axis).powi(2);
        let r = |d: Direction| b.rate(d);
        let d = |d: Direction| b.damping[d.index()];
        k[0] += r(Direction::Axial);
        k[1] += r(Direction::Radial);
        k[2] += r(Direction::Radial);
        k[3] += r(Direction::Torsional);
        k[4] += r(Direction::Conical) + r(Direction::Radial) * s2;
        k[5] += r(Direction::Conical) + r(Direction::Radial) * s2;
        c[0] += d(Direction::Axial);
        c[1] += d(Direction::Radial);
        c[2] += d(Direction::Radial);
        c[3] += d(Direction::Torsional);
        c[4] += d(Direction::Conical) + d(Direction::Radial) * s2;
        c[5] += d(Direction::Conical) + d(Direction::Radial) * s2;
    }
    Some((centre, axis, k, c))
}

/// The bushed joints of a mechanism, with their combined rates (handles set once the world is
/// built).
pub(crate) fn bushed_joints(m: &Mechanism) -> Vec<BushedJoint> {
    (0..m.joints.len())
        .filter_map(|ji| {
            let (_, _, k, c) = joint_frame(m, ji)?;
            Some(BushedJoint {
                joint: ji,
                handle: None,
                k,
                c,
                inv_inertia: [0.0; 6],
                half: false,
            })
        })
        .collect()
}

/// Refuse what the rapier plants cannot step: a bushing on a loop closure.
pub(crate) fn check(m: &Mechanism) -> Result<(), String> {
    match m.bushings.iter().find(|b| matches!(b.at, Bushed::Loop(_))) {
        Some(b) => Err(format!(
            "bushing '{}' is on a loop closure: the rapier plants take bushings on tree joints (the arms' pivots, a tree ball joint); the K&C rig takes both",
            b.name
        )),
        None => Ok(()),
    }
}

/// Set each bushed joint's implicit damping (once, after the world is built) and its handle.
///
/// `half`: half of every bushed axis's rate implicit whatever its frequency. The car needs it:
/// with the forces explicit, the car on its free chassis is unstable at its step (undamped, it
/// diverges within 0.04 s) although each corner's bushed axes, their coupling through the tree
/// included, stay below 3.3 kHz (ω·h = 0.8 over a 0.25 ms substep) and the same corner on its
/// rig is stable; the cause is not found. Half the rate implicit damps the rubber's modes
/// numerically (as a damper of ½·k·h).
pub(crate) fn attach(
    joints: &mut [BushedJoint],
    world: &mut PhysicsWorld,
    named: &[(usize, MultibodyJointHandle)],
    half: bool,
) {
    let (mbs, bodies) = (&mut world.multibody_joints, &world.bodies);
    for bj in joints.iter_mut() {
        bj.handle = named.iter().find(|(j, _)| *j == bj.joint).map(|(_, h)| *h);
        bj.half = half;
        if let Some((mb, id)) = bj.handle.and_then(|h| mbs.get_mut(h)) {
            let aid = mb.link(id).map_or(0, |l| l.assembly_id());
            let inv = mb.dof_inverse_inertia(bodies);
            for a in 0..6 {
                mb.damping_mut()[aid + a] = bj.c[a];
                bj.inv_inertia[a] = inv.get(aid + a).copied().unwrap_or(0.0);
            }
        }
    }
}

/// A link's motion from design (rotation, translation: p ↦ R·p + t) from its body's pose.
fn motion(
    m: &Mechanism,
    world: &PhysicsWorld,
    bodies: &[RigidBodyHandle],
    l: usize,
) -> (Rotation3<f64>, Vector3<f64>) {
    let link = &m.links[l];
    let b = &world.bodies[bodies[l]];
    let q = b.rotation();
    let now =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
            .to_rotation_matrix();
    let r = now * link.frame_rot.inverse();
    (r, n(b.translation()) - r * link.frame_origin)
}

/// Every bushing's elastic and damping force and moment, and each bushed joint's handed-back
/// implicit damping, as (link, force, point, moment) to add before a rapier step; the joints'
/// implicit springs re-centred on their coordinates now.
pub(crate) fn step_loads(
    m: &Mechanism,
    joints: &[BushedJoint],
    world: &mut PhysicsWorld,
    bodies: &[RigidBodyHandle],
    h: f64,
) -> Vec<(usize, V, V, V)> {
    // Rapier integrates the joints' springs over each substep.
    let h = h / world.integration_parameters.num_solver_iterations.max(1) as f64;
    let mut out = Vec::with_capacity(2 * m.bushings.len() + 2 * joints.len());
    for bu in &m.bushings {
        let (m1, m2) = (
            motion(m, world, bodies, bu.link1),
            motion(m, world, bodies, bu.link2),
        );
        let w = bu.wrench((&m1.0, &m1.1), (&m2.0, &m2.1));
        let p2 = m2.0 * bu.point + m2.1;
        let (b1, b2) = (
            &world.bodies[bodies[bu.link1]],
            &world.bodies[bodies[bu.link2]],
        );
        let vrel = n(b2.velocity_at_point(v(&p2)) - b1.velocity_at_point(v(&p2)));
        let wrel = n(b2.angvel() - b1.angvel());
        let (fd, md) = bu.damping_wrench(&m1.0, &vrel, &wrel);
        let (f, mo) = (w.force + fd, w.moment + md);

        out.push((bu.link2, v(&f), v(&p2), v(&mo)));
        out.push((bu.link1, v(&-f), v(&p2), v(&-mo)));
    }
    for bj in joints {
        let Some((mb, id)) = bj.handle.and_then(|h| world.multibody_joints.get_mut(h)) else {
            continue;
        };
        let Some(link) = mb.link(id) else { continue };
        let aid = link.assembly_id();
        let coords = link.joint.coords();
        let (f1, f2) = (link.joint.data.local_frame1, link.joint.data.local_frame2);
        let qd: Vec<f64> = (0..6).map(|a| mb.generalized_velocity()[aid + a]).collect();
        if let Some(l) = mb.link_mut(id) {
            for (a, &coord) in coords.iter().enumerate().take(6) {
                let frac = if bj.half {
                    0.5
                } else {
                    implicit_fraction(bj.k[a], bj.inv_inertia[a], h)
                };
                l.joint.set_spring(a, frac * bj.k[a], coord);
            }
        }
        let j = &m.joints[bj.joint];
        let (pb, cb) = (
            &world.bodies[bodies[j.parent]],
            &world.bodies[bodies[j.child]],
        );
        let axes = pb.rotation() * f1.rotation;
        let origin = cb.position() * f2;
        let fl = V::new(bj.c[0] * qd[0], bj.c[1] * qd[1], bj.c[2] * qd[2]);
        let tl = V::new(bj.c[3] * qd[3], bj.c[4] * qd[4], bj.c[5] * qd[5]);
        let (f, t) = (axes * fl, axes * tl);
        out.push((j.child, f, origin.translation, t));
        out.push((j.parent, -f, origin.translation, -t));
    }
    out
}

/// Potential energy in every bushing now, J.
pub(crate) fn energy(m: &Mechanism, world: &PhysicsWorld, bodies: &[RigidBodyHandle]) -> f64 {
    m.bushings
        .iter()
        .map(|bu| {
            let (m1, m2) = (
                motion(m, world, bodies, bu.link1),
                motion(m, world, bodies, bu.link2),
            );
            bu.energy(&bu.deflection((&m1.0, &m1.1), (&m2.0, &m2.1)))
        })
        .sum()
}

/// Each bushing's centre as its first link carries it and as its second does (world, m): what
/// a 3D view draws of its deflection.
pub(crate) fn drawing(
    m: &Mechanism,
    world: &PhysicsWorld,
    bodies: &[RigidBodyHandle],
) -> Vec<(String, [f64; 3], [f64; 3])> {
    m.bushings
        .iter()
        .map(|bu| {
            let (m1, m2) = (
                motion(m, world, bodies, bu.link1),
                motion(m, world, bodies, bu.link2),
            );
            let (p1, p2) = (m1.0 * bu.point + m1.1, m2.0 * bu.point + m2.1);
            (bu.name.clone(), p1.into(), p2.into())
        })
        .collect()
}
