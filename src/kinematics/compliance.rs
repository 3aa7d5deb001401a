//! The linkage with its bushings in static equilibrium under loads: a K&C rig in maximal
//! coordinates, written apart from the Newton linkage of [`super::linkage`].
//!
//! Every moving link is a rigid body with six coordinates (a wheel rides with its upright: the
//! brake holds it, and a traction load acts at the wheel centre); each rigid joint is a set of
//! constraints held by Lagrange multipliers (a ball: its point; a revolute: its point and
//! axis); each bushing, spring, stop and anti-roll bar is a force, with gravity on every link;
//! the chassis (and a rack, at its travel) is held, as on a kinematics-and-compliance rig; each
//! tyre stands on a pad that holds its contact point at a height ([`Pad::Height`], the pad's
//! force the unknown) or carries a given vertical load ([`Pad::Load`]). Loads at the contact
//! patch (forces, the aligning moment about the vertical) and at the wheel centre.
//!
//! Newton's method on the equilibrium and the constraints, with a finite-difference Jacobian
//! of the analytic residual. With no force at all the solution is the rigid linkage's pose at
//! the same contact height: `tests/compliance.rs` holds the two formulations together.
//! ISO 8855 axes, SI units; a link's motion maps a design point p to `rot·p + trans`.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

use super::linkage::{contact_point, Motion};
use crate::model::bushing::Bushing;
use crate::model::mechanism::{Curve, Element, JointKind, LineElement, Mechanism};

/// How a tyre's pad holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pad {
    /// The contact point held at this height change from design, m (up); the pad's vertical
    /// force follows.
    Height(f64),
    /// A vertical load at the contact point, N (up): the wheel finds its height.
    Load(f64),
    /// A radial tyre on level ground at height `ground_z_m` (world): `stiffness` N/m times
    /// the contact point's depth below it, up at the contact point, none once it lifts off
    /// (a car standing on its wheels, [`Rig::on_ground`]).
    Tyre { ground_z_m: f64, stiffness: f64 },
}

/// The loads on one tyre, ISO 8855 axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreLoad {
    pub pad: Pad,
    /// Force at the contact point, N (x forward, y left; z adds to a [`Pad::Load`]).
    pub patch_n: Vector3<f64>,
    /// Force at the wheel centre, N (traction through an inboard drive shaft).
    pub centre_n: Vector3<f64>,
    /// Moment about the vertical at the contact point, N·m (positive turns the wheel to the
    /// left, seen from above).
    pub aligning_nm: f64,
}

impl TyreLoad {
    /// The pad alone: no load but its vertical reaction or load.
    pub fn pad(pad: Pad) -> TyreLoad {
        TyreLoad {
            pad,
            patch_n: Vector3::zeros(),
            centre_n: Vector3::zeros(),
            aligning_nm: 0.0,
        }
    }
}

/// The vertical force a load-carrying pad puts on its wheel, N (up): a given load, or a
/// tyre's; 0 for a height-holding pad (its force is a multiplier).
fn pad_force(pad: &Pad, w: &Wheel) -> f64 {
    match *pad {
        Pad::Load(f) => f,
        Pad::Tyre {
            ground_z_m,
            stiffness,
        } => stiffness * (ground_z_m - w.contact.z).max(0.0),
        Pad::Height(_) => 0.0,
    }
}

/// A link that does not move on the rig.
const HELD: usize = usize::MAX;

/// A constraint of a rigid joint between two bodies (either may be [`HELD`]).
#[derive(Debug, Clone)]
enum Constraint {
    /// The design point `p` of both bodies coincides: three rows.
    Point { a: usize, b: usize, p: Vector3<f64> },
    /// Body a's axis stays perpendicular to two normals of body b: two rows.
    Axis {
        a: usize,
        b: usize,
        axis: Vector3<f64>,
        normals: [Vector3<f64>; 2],
    },
}

impl Constraint {
    fn rows(&self) -> usize {
        match self {
            Constraint::Point { .. } => 3,
            Constraint::Axis { .. } => 2,
        }
    }
}

/// A tyre on the rig.
#[derive(Debug, Clone)]
struct Site {
    body: usize,
    centre: Vector3<f64>,
    /// Spin axis at design, unit, outboard.
    axis: Vector3<f64>,
    radius: f64,
}

/// A force element's law on the rig: the main spring (its curve at the deflection from its
/// free length; none when longer) or a separate element (springs and stops; dampers give no
/// static force).
#[derive(Debug, Clone)]
enum Law {
    Main { curve: Curve, free_length: f64 },
    Element(Element),
}

/// A mechanism set up on the rig.
#[derive(Debug, Clone)]
pub struct Rig {
    m: Mechanism,
    gravity: f64,
    /// Each link's body (index into `bodies`), or [`HELD`].
    body_of: Vec<usize>,
    /// Each moving body's links and its reference point at design (its centre of mass).
    bodies: Vec<(Vec<usize>, Vector3<f64>)>,
    /// The held links' motions (the rack's travel; the rest stay).
    held: Vec<Motion>,
    constraints: Vec<Constraint>,
    lines: Vec<(LineElement, Law)>,
    sites: Vec<Site>,
    /// The last solution (each body's rotation and translation, the multipliers).
    rot: Vec<Rotation3<f64>>,
    trans: Vec<Vector3<f64>>,
    lambda: DVector<f64>,
}

/// An equilibrium on the rig.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Every link's motion from design (held links' too), by link index.
    pub motions: Vec<Motion>,
    /// Each tyre's pad force, N (up), in the mechanism's tyre order.
    pub pad_n: Vec<f64>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// The largest force residual (N or N·m) and constraint gap (m) left.
    pub residual: (f64, f64),
    /// The rigid joints' multipliers (their constraint forces, N and N·m), in the rig's
    /// constraint order.
    pub multipliers: DVector<f64>,
}

/// A tyre's state in a solution: wheel centre, outboard spin axis and contact point, world.
#[derive(Debug, Clone, Copy)]
pub struct Wheel {
    pub centre: Vector3<f64>,
    pub axis: Vector3<f64>,
    pub contact: Vector3<f64>,
}

fn skew_cross(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    a.cross(b)
}

/// Two unit vectors perpendicular to `a` and to each other.
fn normals(a: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let f = crate::model::bushing::frame_of(a);
    [f.column(1).into_owned(), f.column(2).into_owned()]
}

/// Largest step Newton takes per iteration: m and rad.
const MAX_STEP_M: f64 = 0.02;
const MAX_STEP_RAD: f64 = 0.1;
/// A small stiffness on every coordinate in the Newton matrix only (N/m, N·m/rad), so a mode
/// nothing holds and nothing drives (a tie rod's spin about its own line) does not make it
/// singular; the residual stays exact.
const REGULARISE: f64 = 1e-3;
/// The stiffness (N·m/rad) that holds a two-ball link's spin in Newton's step.
const SPIN_HOLD: f64 = 1e3;

impl Rig {
    /// Set a mechanism on the rig: its chassis (the rig's slide's link or a car's free
    /// chassis) and the root held, a rack held at `rack_m` (m along its axis), the wheels
    /// riding with their uprights, `main_spring` the corner's main spring law (its curve at
    /// the spring and free length, m) when it has one.
    pub fn new(
        m: &Mechanism,
        gravity: f64,
        main_spring: Option<(Curve, f64)>,
        rack_m: f64,
    ) -> Result<Rig, String> {
        Rig::build(m, gravity, main_spring, rack_m, true)
    }

    /// A car standing on its tyres ([`Pad::Tyre`]): its free chassis moves too, only the
    /// ground is held (the chassis's slide along the ground and its yaw, which nothing holds
    /// and nothing drives, stay where they are).
    pub fn on_ground(m: &Mechanism, gravity: f64) -> Result<Rig, String> {
        if m.free_chassis().is_none() {
            return Err("a rig on the ground takes a car (a free chassis)".into());
        }
        Rig::build(m, gravity, None, 0.0, false)
    }

    fn build(
        m: &Mechanism,
        gravity: f64,
        main_spring: Option<(Curve, f64)>,
        rack_m: f64,
        hold_chassis: bool,
    ) -> Result<Rig, String> {
        let n = m.links.len();
        let chassis = m
            .rig_chassis()
            .or_else(|| m.free_chassis())
            .ok_or("the mechanism has no chassis (a link on the rig's slide or a free joint)")?;
        // Links held with the chassis: the root, the chassis, and whatever rides on them
        // through a slide (the rack) or a fixed joint.
        let mut held = vec![false; n];
        held[m.root] = true;
        held[chassis] = hold_chassis;
        let mut held_motion = vec![
            Motion {
                rot: Rotation3::identity(),
                trans: Vector3::zeros(),
            };
            n
        ];
        // Bodies: union of links joined by a fixed joint or a wheel's spin joint.
        let mut rep: Vec<usize> = (0..n).collect();
        fn find(rep: &mut [usize], i: usize) -> usize {
            let mut r = i;
            while rep[r] != r {
                r = rep[r];
            }
            rep[i] = r;
            r
        }
        let spin = |j: &crate::model::mechanism::Joint| {
            j.kind == JointKind::Revolute && m.tires.iter().any(|t| t.link == j.child)
        };
        let bushed_joint = |ji: usize| {
            m.bushings
                .iter()
                .any(|b| b.at == crate::model::bushing::Bushed::Joint(ji))
        };
        let mut changed = true;
        while changed {
            changed = false;
            for (ji, j) in m.joints.iter().enumerate() {
                let ride = j.kind == JointKind::Fixed
                    || spin(j)
                    || (j.kind == JointKind::Prismatic && held[j.parent]);
                if ride && !bushed_joint(ji) && held[j.parent] && !held[j.child] {
                    held[j.child] = true;
                    if m.rack == Some(ji) {
                        held_motion[j.child].trans = j.axis.normalize() * rack_m;
                    }
                    changed = true;
                }
            }
        }
        if rack_m != 0.0 && m.rack.is_none() {
            return Err("the corner has no steering rack (<wb:rack>)".into());
        }
        // A rack on a moving chassis (a steering car's, on the ground) is held where it is on
        // the chassis: the steering wheel held, as on a K&C rig.
        let chassis_rack =
            |j: &crate::model::mechanism::Joint| j.kind == JointKind::Prismatic && !held[j.parent];
        for (ji, j) in m.joints.iter().enumerate() {
            if (j.kind == JointKind::Fixed || spin(j) || chassis_rack(j)) && !bushed_joint(ji) {
                let (a, b) = (find(&mut rep, j.parent), find(&mut rep, j.child));
                rep[b] = a;
            }
        }
        let mut body_of = vec![HELD; n];
        let mut bodies: Vec<(Vec<usize>, Vector3<f64>)> = Vec::new();
        let mut root_body = vec![HELD; n];
        for i in 0..n {
            if held[i] {
                continue;
            }
            let r = find(&mut rep, i);
            if root_body[r] == HELD {
                root_body[r] = bodies.len();
                bodies.push((Vec::new(), Vector3::zeros()));
            }
            body_of[i] = root_body[r];
            bodies[root_body[r]].0.push(i);
        }
        for (links, c) in bodies.iter_mut() {
            let mass: f64 = links.iter().map(|&l| m.links[l].mass).sum();
            *c = if mass > 0.0 {
                links
                    .iter()
                    .map(|&l| m.links[l].com * m.links[l].mass)
                    .sum::<Vector3<f64>>()
                    / mass
            } else {
                m.links[links[0]].frame_origin
            };
        }
        let side = |l: usize| body_of[l];
        let mut constraints = Vec::new();
        for (ji, j) in m.joints.iter().enumerate() {
            let (a, b) = (side(j.parent), side(j.child));
            if (a == HELD && b == HELD) || a == b || bushed_joint(ji) {
                continue;
            }
            match j.kind {
                JointKind::Ball => constraints.push(Constraint::Point { a, b, p: j.point }),
                JointKind::Revolute => {
                    let axis = j.axis.normalize();
                    constraints.push(Constraint::Point { a, b, p: j.point });
                    constraints.push(Constraint::Axis {
                        a,
                        b,
                        axis,
                        normals: normals(&axis),
                    });
                }
                // A car's chassis on the ground: nothing holds it but its tyres.
                JointKind::Free => {}
                k => {
                    return Err(format!(
                        "joint '{}' ({k:?}) between moving links: the K&C rig takes revolute and ball joints",
                        j.name
                    ))
                }
            }
        }
        for (li, lp) in m.loops.iter().enumerate() {
            let bushed = m
                .bushings
                .iter()
                .any(|b| b.at == crate::model::bushing::Bushed::Loop(li));
            let (a, b) = (side(lp.link1), side(lp.link2));
            if !(bushed || a == HELD && b == HELD) && a != b {
                constraints.push(Constraint::Point { a, b, p: lp.point });
            }
        }
        let mut lines = Vec::new();
        if let (Some(co), Some((curve, free_length))) = (&m.coilover, main_spring) {
            lines.push((co.line.clone(), Law::Main { curve, free_length }));
        }
        for e in &m.elements {
            if !matches!(e.kind, crate::model::mechanism::ElementKind::Damper { .. }) {
                lines.push((e.line.clone(), Law::Element(e.clone())));
            }
        }
        let sites = m
            .tires
            .iter()
            .map(|t| {
                let j = m.parent_joint(t.link).ok_or("a tyre's link has no joint")?;
                let c = m.links[t.link].frame_origin;
                // Outboard: a left wheel's axis points +y, a right one's (y < 0) −y.
                let mut a = j.axis.normalize();
                if a.y * if c.y < 0.0 { -1.0 } else { 1.0 } < 0.0 {
                    a = -a;
                }
                if body_of[t.link] == HELD {
                    return Err(format!(
                        "the tyre's link '{}' does not move on the rig",
                        m.links[t.link].name
                    ));
                }
                Ok(Site {
                    body: body_of[t.link],
                    centre: c,
                    axis: a,
                    radius: t.radius,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let nb = bodies.len();
        let rows: usize = constraints.iter().map(Constraint::rows).sum();
        Ok(Rig {
            m: m.clone(),
            gravity,
            body_of,
            bodies,
            held: held_motion,
            constraints,
            lines,
            sites,
            rot: vec![Rotation3::identity(); nb],
            trans: vec![Vector3::zeros(); nb],
            lambda: DVector::zeros(rows),
        })
    }

    /// The mechanism on the rig.
    pub fn mechanism(&self) -> &Mechanism {
        &self.m
    }

    /// Replace the bushings (same joints, other rates): a design study's or a test's change.
    pub fn set_bushings(&mut self, b: Vec<Bushing>) {
        self.m.bushings = b;
    }

    /// Start the next solve from the design position.
    pub fn reset(&mut self) {
        self.rot.fill(Rotation3::identity());
        self.trans.fill(Vector3::zeros());
        self.lambda.fill(0.0);
    }

    fn motion_of(&self, rot: &[Rotation3<f64>], trans: &[Vector3<f64>], link: usize) -> Motion {
        match self.body_of[link] {
            HELD => self.held[link],
            b => Motion {
                rot: rot[b],
                trans: trans[b],
            },
        }
    }

    fn site_state(&self, rot: &[Rotation3<f64>], trans: &[Vector3<f64>], s: &Site) -> Wheel {
        let (r, t) = (rot[s.body], trans[s.body]);
        let centre = r * s.centre + t;
        let axis = r * s.axis;
        Wheel {
            centre,
            axis,
            contact: contact_point(&centre, &axis, s.radius),
        }
    }

    /// The constraint rows' values at a pose, and the pads' height rows.
    fn gaps(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        loads: &[TyreLoad],
        out: &mut Vec<f64>,
    ) {
        out.clear();
        let mv = |b: usize, p: &Vector3<f64>| match b {
            HELD => *p,
            b => rot[b] * p + trans[b],
        };
        let turn = |b: usize, v: &Vector3<f64>| match b {
            HELD => *v,
            b => rot[b] * v,
        };
        for c in &self.constraints {
            match c {
                Constraint::Point { a, b, p } => {
                    let d = mv(*a, p) - mv(*b, p);
                    out.extend_from_slice(&[d.x, d.y, d.z]);
                }
                Constraint::Axis {
                    a,
                    b,
                    axis,
                    normals,
                } => {
                    let aa = turn(*a, axis);
                    out.push(aa.dot(&turn(*b, &normals[0])));
                    out.push(aa.dot(&turn(*b, &normals[1])));
                }
            }
        }
        for (s, l) in self.sites.iter().zip(loads) {
            if let Pad::Height(h) = l.pad {
                let design = contact_point(&s.centre, &s.axis, s.radius).z;
                out.push(self.site_state(rot, trans, s).contact.z - design - h);
            }
        }
    }

    /// The generalized force on every body (force and moment about its reference point, 6
    /// per body) of everything but the constraints, at a pose.
    fn forces(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        loads: &[TyreLoad],
        q: &mut DVector<f64>,
    ) {
        q.fill(0.0);
        let nb = self.bodies.len();
        let refp: Vec<Vector3<f64>> = (0..nb)
            .map(|b| rot[b] * self.bodies[b].1 + trans[b])
            .collect();
        let push = |q: &mut DVector<f64>, b: usize, p: &Vector3<f64>, f: &Vector3<f64>| {
            if b == HELD {
                return;
            }
            let m = skew_cross(&(p - refp[b]), f);
            for k in 0..3 {
                q[6 * b + k] += f[k];
                q[6 * b + 3 + k] += m[k];
            }
        };
        let moment = |q: &mut DVector<f64>, b: usize, m: &Vector3<f64>| {
            if b != HELD {
                for k in 0..3 {
                    q[6 * b + 3 + k] += m[k];
                }
            }
        };
        let g = Vector3::new(0.0, 0.0, -self.gravity);
        for (i, l) in self.m.links.iter().enumerate() {
            let b = self.body_of[i];
            if b != HELD && l.mass > 0.0 {
                let mo = self.motion_of(rot, trans, i);
                push(q, b, &mo.apply(&l.com), &(g * l.mass));
            }
        }
        for (line, law) in &self.lines {
            let (m1, m2) = (
                self.motion_of(rot, trans, line.link1),
                self.motion_of(rot, trans, line.link2),
            );
            let (p1, p2) = (m1.apply(&line.point1), m2.apply(&line.point2));
            let len = (p1 - p2).norm();
            let f = match law {
                Law::Main { curve, free_length } => {
                    let d = free_length - len;
                    if d > 0.0 {
                        curve.force(d)
                    } else {
                        0.0
                    }
                }
                Law::Element(e) => e.force((line.point1 - line.point2).norm() - len, 0.0).0,
            };
            // Compression positive pushes the ends apart.
            let u = (p1 - p2) / len;
            push(q, self.body_of[line.link1], &p1, &(u * f));
            push(q, self.body_of[line.link2], &p2, &(-u * f));
        }
        for bar in &self.m.antiroll_bars {
            let (m1, m2, mc) = (
                self.motion_of(rot, trans, bar.link1),
                self.motion_of(rot, trans, bar.link2),
                self.motion_of(rot, trans, bar.chassis),
            );
            let up = mc.rot * Vector3::z();
            let (p1, p2) = (m1.apply(&bar.point1), m2.apply(&bar.point2));
            let d1 = (p1 - mc.apply(&bar.point1)).dot(&up);
            let d2 = (p2 - mc.apply(&bar.point2)).dot(&up);
            let f = bar.stiffness() * (d1 - d2);
            push(q, self.body_of[bar.link1], &p1, &(-up * f));
            push(q, self.body_of[bar.link2], &p2, &(up * f));
            push(
                q,
                self.body_of[bar.chassis],
                &mc.apply(&bar.point1),
                &(up * f),
            );
            push(
                q,
                self.body_of[bar.chassis],
                &mc.apply(&bar.point2),
                &(-up * f),
            );
        }
        for bu in &self.m.bushings {
            let (m1, m2) = (
                self.motion_of(rot, trans, bu.link1),
                self.motion_of(rot, trans, bu.link2),
            );
            let w = bu.wrench((&m1.rot, &m1.trans), (&m2.rot, &m2.trans));
            let p2 = m2.apply(&bu.point);
            push(q, self.body_of[bu.link2], &p2, &w.force);
            moment(q, self.body_of[bu.link2], &w.moment);
            push(q, self.body_of[bu.link1], &p2, &(-w.force));
            moment(q, self.body_of[bu.link1], &(-w.moment));
        }
        for (s, l) in self.sites.iter().zip(loads) {
            let w = self.site_state(rot, trans, s);
            let mut f = l.patch_n;
            f.z += pad_force(&l.pad, &w);
            push(q, s.body, &w.contact, &f);
            push(q, s.body, &w.centre, &l.centre_n);
            moment(q, s.body, &Vector3::new(0.0, 0.0, l.aligning_nm));
        }
    }

    /// Each constraint row's generalized force per unit multiplier at a pose, as
    /// `put(row, body, force, moment about the body's reference point)` (a row touches one or
    /// two bodies).
    fn for_patterns(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        loads: &[TyreLoad],
        mut put: impl FnMut(usize, usize, &Vector3<f64>, &Vector3<f64>),
    ) {
        let refp = |b: usize| rot[b] * self.bodies[b].1 + trans[b];
        let mut col = 0;
        let mut at =
            |col: usize, b: usize, p: &Vector3<f64>, f: &Vector3<f64>, m: &Vector3<f64>| {
                if b != HELD {
                    put(col, b, f, &(m + (p - refp(b)).cross(f)));
                }
            };
        let mv = |b: usize, v: &Vector3<f64>| match b {
            HELD => *v,
            b => rot[b] * v + trans[b],
        };
        let turn = |b: usize, v: &Vector3<f64>| match b {
            HELD => *v,
            b => rot[b] * v,
        };
        let z0 = Vector3::zeros();
        for c in &self.constraints {
            match c {
                Constraint::Point { a, b, p: pt } => {
                    let (pa, pb) = (mv(*a, pt), mv(*b, pt));
                    for k in 0..3 {
                        let e = Vector3::ith(k, 1.0);
                        at(col, *a, &pa, &e, &z0);
                        at(col, *b, &pb, &(-e), &z0);
                        col += 1;
                    }
                }
                Constraint::Axis {
                    a,
                    b,
                    axis,
                    normals,
                } => {
                    let aa = turn(*a, axis);
                    for nrm in normals {
                        let nb_ = turn(*b, nrm);
                        at(col, *a, &z0, &z0, &aa.cross(&nb_));
                        at(col, *b, &z0, &z0, &nb_.cross(&aa));
                        col += 1;
                    }
                }
            }
        }
        for (s, l) in self.sites.iter().zip(loads) {
            if matches!(l.pad, Pad::Height(_)) {
                let w = self.site_state(rot, trans, s);
                at(col, s.body, &w.contact, &Vector3::z(), &z0);
                col += 1;
            }
        }
    }

    /// The constraint rows' generalized forces per unit multiplier (columns), at a pose.
    fn patterns(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        loads: &[TyreLoad],
    ) -> DMatrix<f64> {
        let nb = self.bodies.len();
        let rows: usize = self.constraints.iter().map(Constraint::rows).sum::<usize>()
            + loads
                .iter()
                .filter(|l| matches!(l.pad, Pad::Height(_)))
                .count();
        let mut p = DMatrix::zeros(6 * nb, rows);
        self.for_patterns(rot, trans, loads, |col, b, f, m| {
            for k in 0..3 {
                p[(6 * b + k, col)] += f[k];
                p[(6 * b + 3 + k, col)] += m[k];
            }
        });
        p
    }

    /// The residual: generalized forces (with the multipliers' constraint forces) then the
    /// constraint gaps.
    fn residual(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        lambda: &DVector<f64>,
        loads: &[TyreLoad],
        scratch: &mut (DVector<f64>, Vec<f64>),
    ) -> DVector<f64> {
        let nb = self.bodies.len();
        self.forces(rot, trans, loads, &mut scratch.0);
        let q = &mut scratch.0;
        self.for_patterns(rot, trans, loads, |col, b, f, m| {
            for k in 0..3 {
                q[6 * b + k] += lambda[col] * f[k];
                q[6 * b + 3 + k] += lambda[col] * m[k];
            }
        });
        let q = q.clone();
        self.gaps(rot, trans, loads, &mut scratch.1);
        let mut r = DVector::zeros(6 * nb + scratch.1.len());
        r.rows_mut(0, 6 * nb).copy_from(&q);
        for (k, g) in scratch.1.iter().enumerate() {
            r[6 * nb + k] = *g;
        }
        r
    }

    /// A pose moved by increments (translation of each reference point, then a rotation about
    /// it, world axes).
    fn moved(
        &self,
        rot: &[Rotation3<f64>],
        trans: &[Vector3<f64>],
        dx: &DVector<f64>,
    ) -> (Vec<Rotation3<f64>>, Vec<Vector3<f64>>) {
        let mut r2 = rot.to_vec();
        let mut t2 = trans.to_vec();
        for b in 0..self.bodies.len() {
            let c = self.bodies[b].1;
            let now = rot[b] * c + trans[b];
            let dc = Vector3::new(dx[6 * b], dx[6 * b + 1], dx[6 * b + 2]);
            let dth = Vector3::new(dx[6 * b + 3], dx[6 * b + 4], dx[6 * b + 5]);
            r2[b] = Rotation3::new(dth) * rot[b];
            t2[b] = now + dc - r2[b] * c;
        }
        (r2, t2)
    }

    /// Which bodies act on which (a constraint, a line, a bushing or a bar between them): for
    /// each body the bodies it touches, itself included.
    fn touching(&self) -> Vec<Vec<usize>> {
        let nb = self.bodies.len();
        let mut adj: Vec<Vec<usize>> = (0..nb).map(|b| vec![b]).collect();
        let mut link = |a: usize, b: usize| {
            if a != HELD && b != HELD && a != b {
                if !adj[a].contains(&b) {
                    adj[a].push(b);
                }
                if !adj[b].contains(&a) {
                    adj[b].push(a);
                }
            }
        };
        for c in &self.constraints {
            match c {
                Constraint::Point { a, b, .. } | Constraint::Axis { a, b, .. } => link(*a, *b),
            }
        }
        let bo = |l: usize| self.body_of[l];
        for (l, _) in &self.lines {
            link(bo(l.link1), bo(l.link2));
        }
        for x in &self.m.bushings {
            link(bo(x.link1), bo(x.link2));
        }
        for x in &self.m.antiroll_bars {
            link(bo(x.link1), bo(x.link2));
            link(bo(x.link1), bo(x.chassis));
            link(bo(x.link2), bo(x.chassis));
        }
        adj
    }

    /// A colouring of the bodies for the Jacobian's differences (no two bodies of a colour
    /// touch or touch a common body) and, per body, the residual rows that depend on it.
    fn colouring(&self, loads: &[TyreLoad]) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
        let nb = self.bodies.len();
        let adj = self.touching();
        let mut colour_of = vec![usize::MAX; nb];
        let mut colours: Vec<Vec<usize>> = Vec::new();
        for b in 0..nb {
            let near: Vec<usize> = adj[b]
                .iter()
                .flat_map(|&c| adj[c].iter().copied())
                .collect();
            let c = (0..)
                .find(|c| !near.iter().any(|&o| colour_of[o] == *c))
                .unwrap_or(0);
            colour_of[b] = c;
            if colours.len() <= c {
                colours.resize(c + 1, Vec::new());
            }
            colours[c].push(b);
        }
        let mut rows: Vec<Vec<usize>> = (0..nb)
            .map(|b| adj[b].iter().flat_map(|&c| 6 * c..6 * c + 6).collect())
            .collect();
        let mut at = 6 * nb;
        for c in &self.constraints {
            let (a, b) = match c {
                Constraint::Point { a, b, .. } | Constraint::Axis { a, b, .. } => (*a, *b),
            };
            for r in at..at + c.rows() {
                for x in [a, b] {
                    if x != HELD {
                        rows[x].push(r);
                    }
                }
            }
            at += c.rows();
        }
        for (s, l) in self.sites.iter().zip(loads) {
            if matches!(l.pad, Pad::Height(_)) {
                rows[s.body].push(at);
                at += 1;
            }
        }
        (colours, rows)
    }

    /// The bodies held by exactly two ball joints and nothing else (a tie rod), with the unit
    /// line through the balls now: they spin about it freely.
    fn spins(&self, rot: &[Rotation3<f64>], trans: &[Vector3<f64>]) -> Vec<(usize, Vector3<f64>)> {
        let mut out = Vec::new();
        for b in 0..self.bodies.len() {
            let links = &self.bodies[b].0;
            let on = |l: usize| links.contains(&l);
            let loaded = self.lines.iter().any(|(l, _)| on(l.link1) || on(l.link2))
                || self.m.bushings.iter().any(|x| on(x.link1) || on(x.link2))
                || self
                    .m
                    .antiroll_bars
                    .iter()
                    .any(|x| on(x.link1) || on(x.link2))
                || self.sites.iter().any(|s| s.body == b);
            let points: Vec<Vector3<f64>> = self
                .constraints
                .iter()
                .filter_map(|c| match c {
                    Constraint::Point { a, b: bb, p } if *a == b || *bb == b => Some(*p),
                    _ => None,
                })
                .collect();
            let axes = self
                .constraints
                .iter()
                .any(|c| matches!(c, Constraint::Axis { a, b: bb, .. } if *a == b || *bb == b));
            if !loaded && !axes && points.len() == 2 {
                let (p, q) = (rot[b] * points[0] + trans[b], rot[b] * points[1] + trans[b]);
                if let Some(u) = (q - p).try_normalize(1e-9) {
                    out.push((b, u));
                }
            }
        }
        out
    }

    /// Solve the equilibrium under `loads` (one per tyre, in the mechanism's order), from the
    /// last solution (or design after [`Rig::reset`]).
    pub fn solve(&mut self, loads: &[TyreLoad]) -> Result<Solution, String> {
        if loads.len() != self.sites.len() {
            return Err(format!(
                "{} tyre loads for {} tyres",
                loads.len(),
                self.sites.len()
            ));
        }
        let nb = self.bodies.len();
        let n6 = 6 * nb;
        let nc: usize = self.constraints.iter().map(Constraint::rows).sum();
        let npad = loads
            .iter()
            .filter(|l| matches!(l.pad, Pad::Height(_)))
            .count();
        let nl = nc + npad;
        let mut lambda = DVector::zeros(nl);
        if self.lambda.len() == nc {
            lambda.rows_mut(0, nc).copy_from(&self.lambda);
        }
        let (mut rot, mut trans) = (self.rot.clone(), self.trans.clone());
        let scale = self.force_scale(loads);
        // Forces to 1e-12 of those at play, or to what the stiffest rate makes of the
        // positions' rounding (a few ε of a metre), whichever is larger.
        let tol_f = (1e-12 * scale).max(16.0 * f64::EPSILON * self.stiffest());
        let tol_c = 1e-12;
        let mut scratch = (DVector::zeros(n6), Vec::new());
        let h = super::step::NEWTON;
        let mut iterations = 0;
        let mut r = self.residual(&rot, &trans, &lambda, loads, &mut scratch);
        // A two-ball link's spin about its own line is idle (it moves nothing else): its moment
        // about that line — its weight's, once a moved end takes the line off its centre of
        // mass — is not held to the tolerance, as nothing but that weight acts on the spin.
        let norms = |r: &DVector<f64>, rot: &[Rotation3<f64>], trans: &[Vector3<f64>]| {
            let mut f = r.rows(0, n6).into_owned();
            for (b, u) in self.spins(rot, trans) {
                let m = f.fixed_rows::<3>(6 * b + 3).into_owned();
                f.fixed_rows_mut::<3>(6 * b + 3)
                    .copy_from(&(m - u * u.dot(&m)));
            }
            (f.amax(), if nl > 0 { r.rows(n6, nl).amax() } else { 0.0 })
        };
        for it in 0..60 {
            let (rf, rc) = norms(&r, &rot, &trans);
            if !(rf.is_finite() && rc.is_finite()) {
                return Err(
                    "the rig's equilibrium diverged (a load beyond what the linkage can carry)"
                        .into(),
                );
            }
            if rf <= tol_f && rc <= tol_c {
                break;
            }
            iterations = it + 1;
            let mut j = DMatrix::zeros(n6 + nl, n6 + nl);
            // Forward differences, the bodies of one colour moved together: no residual row
            // depends on two of them, so each row's change is one body's.
            let (colours, rows) = self.colouring(loads);
            for colour in &colours {
                for k in 0..6 {
                    let mut dx = DVector::zeros(n6);
                    for &b in colour {
                        dx[6 * b + k] = h;
                    }
                    let (r2, t2) = self.moved(&rot, &trans, &dx);
                    let rk = self.residual(&r2, &t2, &lambda, loads, &mut scratch);
                    for &b in colour {
                        for &row in &rows[b] {
                            j[(row, 6 * b + k)] = (rk[row] - r[row]) / h;
                        }
                    }
                }
            }
            for k in 0..n6 {
                // ∂r/∂x is minus a stiffness: the regularising stiffness enters negative.
                j[(k, k)] -= REGULARISE;
            }
            for (b, u) in self.spins(&rot, &trans) {
                // A link between two balls spins about their line freely: hold that spin in
                // the step only (only its own weight acts on it, and that moment is left out
                // of the convergence test above).
                let mut blk = j.view_mut((6 * b + 3, 6 * b + 3), (3, 3));
                blk -= u * u.transpose() * SPIN_HOLD;
            }
            let p = self.patterns(&rot, &trans, loads);
            j.view_mut((0, n6), (n6, nl)).copy_from(&p);
            let mut step = j
                .lu()
                .solve(&(-&r))
                .ok_or("the rig's equilibrium has no unique solution (a mode no joint, bushing or pad holds)")?;
            // Limit the step.
            let mut big: f64 = 1.0;
            for b in 0..nb {
                let dc = step.rows(6 * b, 3).norm();
                let dth = step.rows(6 * b + 3, 3).norm();
                big = big.max(dc / MAX_STEP_M).max(dth / MAX_STEP_RAD);
            }
            if big > 1.0 {
                step /= big;
            }
            let (r2, t2) = self.moved(&rot, &trans, &step.rows(0, n6).into_owned());
            rot = r2;
            trans = t2;
            lambda += step.rows(n6, nl);
            r = self.residual(&rot, &trans, &lambda, loads, &mut scratch);
        }
        let (rf, rc) = norms(&r, &rot, &trans);
        if !(rf <= tol_f * 10.0 && rc <= tol_c * 10.0) {
            return Err(format!(
                "the rig's equilibrium did not converge (force residual {rf:.2e} N, gap {rc:.2e} m): a load beyond what the linkage can carry"
            ));
        }
        self.rot = rot.clone();
        self.trans = trans.clone();
        self.lambda = lambda.rows(0, nc).into_owned();
        let mut pad_n = Vec::with_capacity(loads.len());
        let mut k = nc;
        for l in loads {
            pad_n.push(match l.pad {
                // The constraint force on the wheel is the multiplier along +z.
                Pad::Height(_) => {
                    let f = lambda[k];
                    k += 1;
                    f
                }
                Pad::Load(f) => f,
                Pad::Tyre { .. } => 0.0,
            });
        }
        let wheels = self.sites.iter().map(|s| self.site_state(&rot, &trans, s));
        for ((f, l), w) in pad_n.iter_mut().zip(loads).zip(wheels) {
            if let Pad::Tyre { .. } = l.pad {
                *f = pad_force(&l.pad, &w);
            }
        }
        Ok(Solution {
            motions: (0..self.m.links.len())
                .map(|i| self.motion_of(&rot, &trans, i))
                .collect(),
            pad_n,
            iterations,
            residual: (rf, rc),
            multipliers: self.lambda.clone(),
        })
    }

    /// A size for the forces at play (weight, loads, springs' preloads), N: the residual's
    /// tolerance is relative to it.
    /// The stiffest linear rate on the rig, N/m (bushings' and pads' tyres').
    fn stiffest(&self) -> f64 {
        use crate::model::bushing::Direction;
        self.m
            .bushings
            .iter()
            .flat_map(|b| [b.rate(Direction::Radial), b.rate(Direction::Axial)])
            .chain(self.m.tires.iter().map(|t| t.stiffness))
            .fold(1.0, f64::max)
    }

    fn force_scale(&self, loads: &[TyreLoad]) -> f64 {
        let w: f64 = self.m.links.iter().map(|l| l.mass).sum::<f64>() * self.gravity;
        let l: f64 = loads
            .iter()
            .map(|l| {
                l.patch_n.norm()
                    + l.centre_n.norm()
                    + l.aligning_nm.abs()
                    + match l.pad {
                        Pad::Load(f) => f.abs(),
                        Pad::Height(_) | Pad::Tyre { .. } => 0.0,
                    }
            })
            .sum();
        w + l + 1.0
    }

    /// Each tyre's wheel centre, outboard axis and contact point in a solution.
    pub fn wheels(&self, s: &Solution) -> Vec<Wheel> {
        self.sites
            .iter()
            .zip(&self.m.tires)
            .map(|(site, t)| {
                let mo = &s.motions[t.link];
                let centre = mo.apply(&site.centre);
                let axis = mo.rot * site.axis;
                Wheel {
                    centre,
                    axis,
                    contact: contact_point(&centre, &axis, site.radius),
                }
            })
            .collect()
    }

    /// Each tyre at design.
    pub fn design_wheels(&self) -> Vec<Wheel> {
        self.sites
            .iter()
            .map(|s| Wheel {
                centre: s.centre,
                axis: s.axis,
                contact: contact_point(&s.centre, &s.axis, s.radius),
            })
            .collect()
    }

    /// Every bushing's deflection in a solution, in the mechanism's order.
    pub fn deflections(&self, s: &Solution) -> Vec<crate::model::bushing::Deflection> {
        self.m
            .bushings
            .iter()
            .map(|b| {
                let (m1, m2) = (&s.motions[b.link1], &s.motions[b.link2]);
                b.deflection((&m1.rot, &m1.trans), (&m2.rot, &m2.trans))
            })
            .collect()
    }

    /// The tangent stiffness of the rig at a solution `s` under `loads`, written out term by
    /// term (not differenced): K = −∂Q/∂u over the bodies' coordinates (6 per body: the
    /// reference point's translation, then a rotation about it, world axes), with the
    /// bushings' rates at their deflections carried through their frames, the springs' and
    /// bars' rates along their lines, and the geometric terms of every force at play (gravity,
    /// the springs' and bushings' preloads, the rigid joints' forces `lambda`, the pads'
    /// loads), each acting at a point that moves with its body; beside it the constraints'
    /// Jacobian G (one row per constraint, the pads' height rows last). The linear
    /// elastokinematics the nonlinear statics is held against at small loads.
    pub fn tangent(&self, s: &Solution, loads: &[TyreLoad]) -> (DMatrix<f64>, DMatrix<f64>) {
        use crate::model::bushing::Direction as D;
        let nb = self.bodies.len();
        let n = 6 * nb;
        let (rot, trans) = self.pose_of(s);
        let refp: Vec<Vector3<f64>> = (0..nb)
            .map(|b| rot[b] * self.bodies[b].1 + trans[b])
            .collect();
        let mut dq = DMatrix::<f64>::zeros(n, n);
        // δp of a point moving with body b: δc_b + δθ_b × (p − c_b).
        let attached = |b: usize, p: &Vector3<f64>| {
            let mut j = DMatrix::<f64>::zeros(3, n);
            if b != HELD {
                j.view_mut((0, 6 * b), (3, 3)).fill_with_identity();
                j.view_mut((0, 6 * b + 3), (3, 3))
                    .copy_from(&(-(p - refp[b]).cross_matrix()));
            }
            j
        };
        // The rotation columns of body b, as a 3×n selection.
        let theta = |b: usize| {
            let mut j = DMatrix::<f64>::zeros(3, n);
            if b != HELD {
                j.view_mut((0, 6 * b + 3), (3, 3)).fill_with_identity();
            }
            j
        };
        let translation = |b: usize| {
            let mut j = DMatrix::<f64>::zeros(3, n);
            if b != HELD {
                j.view_mut((0, 6 * b), (3, 3)).fill_with_identity();
            }
            j
        };
        let m3 = |m: &Matrix3<f64>| DMatrix::from_fn(3, 3, |r, c| m[(r, c)]);
        // A force f (its Jacobian jf) at a point p (its Jacobian jp) on body b: Q_b gains
        // (f, (p − c_b) × f), whose variation is (δf, δ(p − c_b) × f + (p − c_b) × δf).
        let add_force = |dq: &mut DMatrix<f64>,
                         b: usize,
                         p: &Vector3<f64>,
                         jp: &DMatrix<f64>,
                         f: &Vector3<f64>,
                         jf: &DMatrix<f64>| {
            if b == HELD {
                return;
            }
            let r = p - refp[b];
            let dr = jp - translation(b);
            let mut rows = dq.rows_mut(6 * b, 3);
            rows += jf;
            let mut rows = dq.rows_mut(6 * b + 3, 3);
            rows += m3(&r.cross_matrix()) * jf - m3(&f.cross_matrix()) * dr;
        };
        let add_moment = |dq: &mut DMatrix<f64>, b: usize, jm: &DMatrix<f64>| {
            if b != HELD {
                let mut rows = dq.rows_mut(6 * b + 3, 3);
                rows += jm;
            }
        };
        let zero = DMatrix::<f64>::zeros(3, n);
        let motion = |l: usize| s.motions[l];
        // Gravity.
        let g = Vector3::new(0.0, 0.0, -self.gravity);
        for (i, l) in self.m.links.iter().enumerate() {
            let b = self.body_of[i];
            if b != HELD && l.mass > 0.0 {
                let p = motion(i).apply(&l.com);
                add_force(&mut dq, b, &p, &attached(b, &p), &(g * l.mass), &zero);
            }
        }
        // Springs and stops along their lines.
        for (line, law) in &self.lines {
            let (b1, b2) = (self.body_of[line.link1], self.body_of[line.link2]);
            let (p1, p2) = (
                motion(line.link1).apply(&line.point1),
                motion(line.link2).apply(&line.point2),
            );
            let len = (p1 - p2).norm();
            let u = (p1 - p2) / len;
            let (f, dfdl) = match law {
                Law::Main { curve, free_length } => {
                    let d = free_length - len;
                    if d > 0.0 {
                        (curve.force(d), -curve.slope(d))
                    } else {
                        (0.0, 0.0)
                    }
                }
                Law::Element(e) => {
                    let c = (line.point1 - line.point2).norm() - len;
                    let h = 1e-9;
                    let at = |c: f64| e.force(c, 0.0).0;
                    (at(c), -(at(c + h) - at(c - h)) / (2.0 * h))
                }
            };
            let (j1, j2) = (attached(b1, &p1), attached(b2, &p2));
            let uu = u * u.transpose();
            let a = uu * dfdl + (Matrix3::identity() - uu) * (f / len);
            let jf = m3(&a) * (&j1 - &j2);
            add_force(&mut dq, b1, &p1, &j1, &(u * f), &jf);
            add_force(&mut dq, b2, &p2, &j2, &(-u * f), &(-&jf));
        }
        // Anti-roll bars (the chassis held: its vertical stays).
        for bar in &self.m.antiroll_bars {
            let (b1, b2) = (self.body_of[bar.link1], self.body_of[bar.link2]);
            let mc = motion(bar.chassis);
            let up = mc.rot * Vector3::z();
            let (p1, p2) = (
                motion(bar.link1).apply(&bar.point1),
                motion(bar.link2).apply(&bar.point2),
            );
            let d1 = (p1 - mc.apply(&bar.point1)).dot(&up);
            let d2 = (p2 - mc.apply(&bar.point2)).dot(&up);
            let k = bar.stiffness();
            let (j1, j2) = (attached(b1, &p1), attached(b2, &p2));
            let jf = m3(&(up * up.transpose() * (-k))) * (&j1 - &j2);
            let f = up * (-k * (d1 - d2));
            add_force(&mut dq, b1, &p1, &j1, &f, &jf);
            add_force(&mut dq, b2, &p2, &j2, &(-f), &(-&jf));
        }
        // Bushings: the force (and moment) on the second link at its bushing centre, in the
        // first link's bushing frame, which turns with the first link.
        for bu in &self.m.bushings {
            let (b1, b2) = (self.body_of[bu.link1], self.body_of[bu.link2]);
            let (m1, m2) = (motion(bu.link1), motion(bu.link2));
            let e1 = m1.rot.matrix() * bu.design_frame();
            let (p1, p2) = (m1.apply(&bu.point), m2.apply(&bu.point));
            let d = bu.deflection((&m1.rot, &m1.trans), (&m2.rot, &m2.trans));
            let (fl, ml) = bu.local_wrench(&d);
            let (f, m) = (e1 * fl, e1 * ml);
            // Tangent rates of the local laws at the deflection.
            let tr = d.translation;
            let mut kt = Matrix3::zeros();
            kt[(0, 0)] = bu.rates[D::Axial.index()]
                .as_ref()
                .map_or(0.0, |c| c.slope(tr[0].abs()));
            if let Some(c) = &bu.rates[D::Radial.index()] {
                let r = tr[1].hypot(tr[2]);
                let k = c.slope(r);
                if r > 1e-12 {
                    let nrm = Vector3::new(0.0, tr[1] / r, tr[2] / r);
                    let sec = c.force(r) / r;
                    let pr = Matrix3::from_diagonal(&Vector3::new(0.0, 1.0, 1.0));
                    kt += nrm * nrm.transpose() * k + (pr - nrm * nrm.transpose()) * sec;
                } else {
                    kt[(1, 1)] = k;
                    kt[(2, 2)] = k;
                }
            }
            let mut kr = Matrix3::zeros();
            kr[(0, 0)] = bu.rates[D::Torsional.index()]
                .as_ref()
                .map_or(0.0, |c| c.slope(d.twist.abs()));
            if let Some(c) = &bu.rates[D::Conical.index()] {
                let sw = d.swing[1].hypot(d.swing[2]);
                let k = c.slope(sw);
                if sw > 1e-12 {
                    let nrm = Vector3::new(0.0, d.swing[1] / sw, d.swing[2] / sw);
                    let sec = c.force(sw) / sw;
                    let pr = Matrix3::from_diagonal(&Vector3::new(0.0, 1.0, 1.0));
                    kr += nrm * nrm.transpose() * k + (pr - nrm * nrm.transpose()) * sec;
                } else {
                    kr[(1, 1)] = k;
                    kr[(2, 2)] = k;
                }
            }
            let (j1, j2) = (attached(b1, &p1), attached(b2, &p2));
            let e1t = m3(&e1.transpose());
            // δd_loc = E1ᵀ(δp2 − δp1) + E1ᵀ [p2 − p1]× δθ1; δρ_loc = E1ᵀ(δθ2 − δθ1).
            let jd = &e1t * (&j2 - &j1) + &e1t * m3(&(p2 - p1).cross_matrix()) * theta(b1);
            let jr = &e1t * (theta(b2) - theta(b1));
            let jf = m3(&e1) * m3(&(-kt)) * jd - m3(&f.cross_matrix()) * theta(b1);
            let jm = m3(&e1) * m3(&(-kr)) * jr - m3(&m.cross_matrix()) * theta(b1);
            add_force(&mut dq, b2, &p2, &j2, &f, &jf);
            add_moment(&mut dq, b2, &jm);
            add_force(&mut dq, b1, &p2, &j2, &(-f), &(-&jf));
            add_moment(&mut dq, b1, &(-&jm));
        }
        // The contact point: the lowest point of the rim, p = C − ρ·n̂, n̂ ∥ ẑ − a(a·ẑ).
        let contact_jac = |site: &Site| {
            let w = self.site_state(&rot, &trans, site);
            let gv = Vector3::z() - w.axis * w.axis.z;
            let gn = gv.norm();
            let nh = gv / gn;
            let a = w.axis;
            let dn = (Matrix3::identity() - nh * nh.transpose()) / gn
                * (Matrix3::identity() * a.z + a * Vector3::z().transpose())
                * a.cross_matrix();
            (
                w,
                attached(site.body, &w.centre) - m3(&(dn * site.radius)) * theta(site.body),
            )
        };
        for (site, l) in self.sites.iter().zip(loads) {
            let (w, jc) = contact_jac(site);
            let mut f = l.patch_n;
            let fp = pad_force(&l.pad, &w);
            f.z += fp;
            // A tyre's force follows the contact point's depth.
            let mut jf = zero.clone();
            if let (Pad::Tyre { stiffness, .. }, true) = (l.pad, fp > 0.0) {
                let mut row = jf.row_mut(2);
                row -= jc.row(2) * stiffness;
            }
            add_force(&mut dq, site.body, &w.contact, &jc, &f, &jf);
            add_force(
                &mut dq,
                site.body,
                &w.centre,
                &attached(site.body, &w.centre),
                &l.centre_n,
                &zero,
            );
        }
        // The rigid joints' forces and the pads' reactions at the solution's multipliers.
        let lambda = &s.multipliers;
        let mut k = 0;
        let mv = |b: usize, v: &Vector3<f64>| match b {
            HELD => *v,
            b => rot[b] * v + trans[b],
        };
        let turn = |b: usize, v: &Vector3<f64>| match b {
            HELD => *v,
            b => rot[b] * v,
        };
        for c in &self.constraints {
            match c {
                Constraint::Point { a, b, p } => {
                    let f = Vector3::new(lambda[k], lambda[k + 1], lambda[k + 2]);
                    let (pa, pb) = (mv(*a, p), mv(*b, p));
                    add_force(&mut dq, *a, &pa, &attached(*a, &pa), &f, &zero);
                    add_force(&mut dq, *b, &pb, &attached(*b, &pb), &(-f), &zero);
                    k += 3;
                }
                Constraint::Axis {
                    a,
                    b,
                    axis,
                    normals,
                } => {
                    let aa = turn(*a, axis);
                    for nrm in normals {
                        let nb_ = turn(*b, nrm);
                        let mu = lambda[k];
                        // m_a = μ·(a × n): δ = μ([n]×[a]× δθ_a − [a]×[n]× δθ_b); m_b = −m_a.
                        let jm = (m3(&(nb_.cross_matrix() * aa.cross_matrix())) * theta(*a)
                            - m3(&(aa.cross_matrix() * nb_.cross_matrix())) * theta(*b))
                            * mu;
                        add_moment(&mut dq, *a, &jm);
                        add_moment(&mut dq, *b, &(-&jm));
                        k += 1;
                    }
                }
            }
        }
        for ((site, l), f) in self.sites.iter().zip(loads).zip(&s.pad_n) {
            if matches!(l.pad, Pad::Height(_)) {
                let (w, jc) = contact_jac(site);
                add_force(
                    &mut dq,
                    site.body,
                    &w.contact,
                    &jc,
                    &Vector3::new(0.0, 0.0, *f),
                    &zero,
                );
            }
        }
        let g = self.patterns(&rot, &trans, loads).transpose();
        (-dq, g)
    }

    /// Each body's rotation and translation in a solution.
    fn pose_of(&self, s: &Solution) -> (Vec<Rotation3<f64>>, Vec<Vector3<f64>>) {
        (0..self.bodies.len())
            .map(|b| {
                let l = self.bodies[b].0[0];
                (s.motions[l].rot, s.motions[l].trans)
            })
            .unzip()
    }

    /// The bodies' coordinates' generalized forces of a set of loads at a solution (the
    /// right-hand side of the linear compliance), 6 per body.
    pub fn load_vector(&self, s: &Solution, loads: &[TyreLoad]) -> DVector<f64> {
        let nb = self.bodies.len();
        let (rot, trans) = self.pose_of(s);
        // Forces of the loads alone: the difference of the generalized forces with and
        // without them (gravity, springs and bushings cancel).
        let bare: Vec<TyreLoad> = loads
            .iter()
            .map(|l| {
                TyreLoad::pad(match l.pad {
                    Pad::Load(_) => Pad::Load(0.0),
                    p => p,
                })
            })
            .collect();
        let (mut a, mut b) = (DVector::zeros(6 * nb), DVector::zeros(6 * nb));
        self.forces(&rot, &trans, loads, &mut a);
        self.forces(&rot, &trans, &bare, &mut b);
        a - b
    }

    /// The motion of the bodies' coordinates (6 per body) a change of the loads gives in the
    /// linear elastokinematics: solve [K Gᵀ; G 0]·[u; μ] = [f; 0].
    pub fn linear_response(
        &self,
        s: &Solution,
        base: &[TyreLoad],
        dl: &[TyreLoad],
    ) -> Result<DVector<f64>, String> {
        let (k, g) = self.tangent(s, base);
        let f = self.load_vector(s, dl);
        let (n, m) = (k.nrows(), g.nrows());
        let mut a = DMatrix::zeros(n + m, n + m);
        a.view_mut((0, 0), (n, n)).copy_from(&k);
        a.view_mut((0, n), (n, m)).copy_from(&g.transpose());
        a.view_mut((n, 0), (m, n)).copy_from(&g);
        for i in 0..n {
            a[(i, i)] += REGULARISE;
        }
        let mut rhs = DVector::zeros(n + m);
        rhs.rows_mut(0, n).copy_from(&f);
        let u = a
            .lu()
            .solve(&rhs)
            .ok_or("the linear compliance is singular (a mode no bushing or joint holds)")?;
        Ok(u.rows(0, n).into_owned())
    }

    /// The motions a linear response `u` (6 per body) gives from a solution, to first order.
    pub fn apply_response(&self, s: &Solution, u: &DVector<f64>) -> Solution {
        let (rot, trans) = self.pose_of(s);
        let (r2, t2) = self.moved(&rot, &trans, u);
        Solution {
            motions: (0..self.m.links.len())
                .map(|i| self.motion_of(&r2, &t2, i))
                .collect(),
            ..s.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tangent written out term by term equals the finite-difference Jacobian of the
    /// residual Newton solves (its force rows against the bodies' coordinates), at the bushed
    /// corner's static position with gravity, its spring and the pad's load: every entry to
    /// 1e-5 of the matrix's largest.
    #[test]
    fn the_tangent_is_the_residual_s_jacobian() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/quarter_car_bushed.urdf");
        let m = crate::model::urdf::load(&path).unwrap();
        let eq = crate::kinematics::statics::solve(&m, 9.81).unwrap();
        let mut rig = Rig::new(
            &m,
            9.81,
            Some((eq.spring_curve.clone(), eq.spring_free_length_m)),
            0.0,
        )
        .unwrap();
        let loads = [TyreLoad {
            patch_n: Vector3::new(-300.0, 500.0, 0.0),
            aligning_nm: 20.0,
            ..TyreLoad::pad(Pad::Height(0.02))
        }];
        let s = rig.solve(&loads).unwrap();
        let (k, _) = rig.tangent(&s, &loads);
        let n = k.nrows();
        let (rot, trans) = rig.pose_of(&s);
        let mut lambda = DVector::zeros(s.multipliers.len() + 1);
        lambda
            .rows_mut(0, s.multipliers.len())
            .copy_from(&s.multipliers);
        lambda[s.multipliers.len()] = s.pad_n[0];
        let mut scratch = (DVector::zeros(n), Vec::new());
        let h = 1e-6;
        let mut fd = DMatrix::zeros(n, n);
        for c in 0..n {
            let mut dx = DVector::zeros(n);
            dx[c] = h;
            let (r1, t1) = rig.moved(&rot, &trans, &dx);
            dx[c] = -h;
            let (r2, t2) = rig.moved(&rot, &trans, &dx);
            let a = rig.residual(&r1, &t1, &lambda, &loads, &mut scratch);
            let b = rig.residual(&r2, &t2, &lambda, &loads, &mut scratch);
            let col = -(a - b).rows(0, n) / (2.0 * h);
            fd.set_column(c, &col);
        }
        let worst = (&k - &fd).amax() / fd.amax();
        println!("tangent vs FD: {worst:.3e} of {:.3e}", fd.amax());
        assert!(
            worst < 1e-5,
            "tangent against the residual's Jacobian: {worst:.3e} of its largest entry"
        );
    }
}
