//! A validated mechanism: rigid links, tree joints, loop closures and force elements, all in
//! the world frame at the design position (m, kg, kg·m²; ISO 8855 axes).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// A rigid link.
#[derive(Debug, Clone)]
pub struct Link {
    pub name: String,
    /// Mass, kg (0 for the fixed root).
    pub mass: f64,
    /// Link frame at the design position: origin (m) and orientation.
    pub frame_origin: Vector3<f64>,
    pub frame_rot: Rotation3<f64>,
    /// Centre of mass, world frame at design, m.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, world axes at design, kg·m².
    pub inertia: Matrix3<f64>,
    pub visuals: Vec<Visual>,
}

/// Visual geometry of a link, in the link frame.
#[derive(Debug, Clone)]
pub struct Visual {
    pub origin: Vector3<f64>,
    pub rot: Rotation3<f64>,
    pub shape: VisualShape,
}

#[derive(Debug, Clone)]
pub enum VisualShape {
    Box { size: [f64; 3] },
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
    Capsule { radius: f64, length: f64 },
    Mesh { filename: String, scale: [f64; 3] },
}

/// Joint kinds of the tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Prismatic,
    Revolute,
    /// Three rotations about a point (a URDF `floating` joint marked `<wb:ball>`).
    Ball,
    Fixed,
}

/// A joint of the tree.
#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Indices into `Mechanism::links`.
    pub parent: usize,
    pub child: usize,
    /// Joint point, world frame at design, m.
    pub point: Vector3<f64>,
    /// Unit axis, world frame (revolute, prismatic).
    pub axis: Vector3<f64>,
    /// Travel limits from the URDF `<limit>` of a revolute or prismatic joint, relative to
    /// the design position (rad or m, positive about / along `axis`); `None` when unlimited.
    pub limits: Option<(f64, f64)>,
}

/// A loop closure: two links joined by a ball joint at a point.
#[derive(Debug, Clone)]
pub struct LoopClosure {
    pub name: String,
    pub link1: usize,
    pub link2: usize,
    /// World point at design, m.
    pub point: Vector3<f64>,
}

/// A force element acting along the line between two points on two links.
#[derive(Debug, Clone)]
pub struct LineElement {
    pub name: String,
    pub link1: usize,
    pub link2: usize,
    pub point1: Vector3<f64>,
    pub point2: Vector3<f64>,
}

/// How a coilover's rate is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// At the spring itself: N/m, N·s/m.
    AtSpring { stiffness: f64, damping: f64 },
    /// At the wheel (converted by the motion ratio at design): N/m, N·s/m.
    AtWheel { stiffness: f64, damping: f64 },
}

/// Spring and damper along one line; preload set so the design position is static
/// equilibrium.
#[derive(Debug, Clone)]
pub struct Coilover {
    pub line: LineElement,
    pub rate: Rate,
}

/// A force against a deflection or a velocity: a rate, or a table of (x, F) points joined by
/// straight lines (x increasing, F not decreasing), extended past its last point along its
/// last segment. Units follow the use: m and N for springs and stops, m/s and N for dampers.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    Rate(f64),
    Table(Vec<(f64, f64)>),
}

impl Curve {
    /// The force at `x` ≥ 0.
    pub fn force(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => k * x,
            Curve::Table(t) => {
                let i = t.partition_point(|p| p.0 <= x).clamp(1, t.len() - 1);
                let ((x0, f0), (x1, f1)) = (t[i - 1], t[i]);
                f0 + (f1 - f0) / (x1 - x0) * (x - x0)
            }
        }
    }

    /// The work ∫₀ˣ F dx, J (the potential of a spring-like curve).
    pub fn energy(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => 0.5 * k * x * x,
            Curve::Table(t) => {
                // Exact for the piecewise-linear curve, from 0 (F(0) from the table's line).
                let mut e = 0.0;
                let mut a = 0.0;
                let mut pts: Vec<f64> = t
                    .iter()
                    .map(|p| p.0)
                    .filter(|&v| v > 0.0 && v < x)
                    .collect();
                pts.push(x);
                for b in pts {
                    e += 0.5 * (self.force(a) + self.force(b)) * (b - a);
                    a = b;
                }
                e
            }
        }
    }

    /// The slope at `x` ≥ 0 (a rate, N/m or N·s/m).
    pub fn slope(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => *k,
            Curve::Table(t) => {
                let i = t.partition_point(|p| p.0 <= x).clamp(1, t.len() - 1);
                (t[i].1 - t[i - 1].1) / (t[i].0 - t[i - 1].0)
            }
        }
    }
}

/// What a separate force element does along its line (compression positive: the force pushes
/// the ends apart; the line's design length is its reference).
#[derive(Debug, Clone, PartialEq)]
pub enum ElementKind {
    /// A damper: force against the compression rate, with its own curve in bump
    /// (compressing) and in rebound (extending), each as |F| against |v|.
    Damper { bump: Curve, rebound: Curve },
    /// A bump stop: engages when the line has compressed past `clearance` (m).
    BumpStop { clearance: f64, curve: Curve },
    /// A rebound stop: engages when the line has extended past `clearance` (m).
    ReboundStop { clearance: f64, curve: Curve },
}

/// A separate force element between two links.
#[derive(Debug, Clone)]
pub struct Element {
    pub line: LineElement,
    pub kind: ElementKind,
}

impl Element {
    /// Force (N, compression positive) at compression `c` (m, design length minus length) and
    /// compression rate `v` (m/s), and whether a stop is engaged.
    pub fn force(&self, c: f64, v: f64) -> (f64, bool) {
        match &self.kind {
            ElementKind::Damper { bump, rebound } => {
                if v >= 0.0 {
                    (bump.force(v), false)
                } else {
                    (-rebound.force(-v), false)
                }
            }
            ElementKind::BumpStop { clearance, curve } => {
                let x = c - clearance;
                if x > 0.0 {
                    (curve.force(x), true)
                } else {
                    (0.0, false)
                }
            }
            ElementKind::ReboundStop { clearance, curve } => {
                let x = -c - clearance;
                if x > 0.0 {
                    (-curve.force(x), true)
                } else {
                    (0.0, false)
                }
            }
        }
    }

    /// Potential energy stored at compression `c`, J (stops; 0 for dampers).
    pub fn energy(&self, c: f64) -> f64 {
        match &self.kind {
            ElementKind::Damper { .. } => 0.0,
            ElementKind::BumpStop { clearance, curve } => curve.energy((c - clearance).max(0.0)),
            ElementKind::ReboundStop { clearance, curve } => {
                curve.energy((-c - clearance).max(0.0))
            }
        }
    }

    pub fn is_stop(&self) -> bool {
        !matches!(self.kind, ElementKind::Damper { .. })
    }
}

/// The tyre: radial spring and damper with lift-off, on the wheel link.
#[derive(Debug, Clone)]
pub struct Tire {
    pub link: usize,
    /// Unloaded radius, m.
    pub radius: f64,
    /// Radial stiffness, N/m.
    pub stiffness: f64,
    /// Radial damping, N·s/m.
    pub damping: f64,
}

/// A named point (GUIDE §2 names), world frame at design.
#[derive(Debug, Clone)]
pub struct Hardpoint {
    pub name: String,
    pub point: Vector3<f64>,
}

/// The whole mechanism.
#[derive(Debug, Clone)]
pub struct Mechanism {
    pub name: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub loops: Vec<LoopClosure>,
    pub coilover: Option<Coilover>,
    pub actuator: Option<LineElement>,
    pub tire: Option<Tire>,
    /// Dampers and stops on lines of their own, beside the coilover.
    pub elements: Vec<Element>,
    pub hardpoints: Vec<Hardpoint>,
    /// Index of the root (fixed) link.
    pub root: usize,
}

impl Mechanism {
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
    pub fn hardpoint(&self, name: &str) -> Option<Vector3<f64>> {
        self.hardpoints
            .iter()
            .find(|h| h.name == name)
            .map(|h| h.point)
    }
    /// The chassis, known by its place in the structure: the link on a prismatic joint to the
    /// fixed root (the rig's heave slide).
    pub fn rig_chassis(&self) -> Option<usize> {
        self.joints
            .iter()
            .find(|j| j.parent == self.root && j.kind == JointKind::Prismatic)
            .map(|j| j.child)
    }
    /// The joint whose child is `link`.
    pub fn parent_joint(&self, link: usize) -> Option<&Joint> {
        self.joints.iter().find(|j| j.child == link)
    }
    /// Degrees of freedom of the tree.
    pub fn tree_dof(&self) -> usize {
        self.joints
            .iter()
            .map(|j| match j.kind {
                JointKind::Prismatic | JointKind::Revolute => 1,
                JointKind::Ball => 3,
                JointKind::Fixed => 0,
            })
            .sum()
    }
    /// Mobility: tree DoF less three per ball loop closure.
    pub fn dof(&self) -> isize {
        self.tree_dof() as isize - 3 * self.loops.len() as isize
    }
}
