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
    /// Six degrees of freedom: a car's chassis on the ground (a URDF `floating` joint from
    /// the root, not marked as a ball).
    Free,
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

/// How a spring's preload is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Preload {
    /// From static equilibrium at the design position (the design is the ride height).
    Static,
    /// The spring's free length, m: the ride height follows from static equilibrium.
    FreeLength(f64),
    /// The spring's force at the design length, N (compression positive).
    Force(f64),
}

/// The corner's main spring, with a damper on the same line (zero for a `wb:spring`).
/// Its force is `table` (or the rate) at the deflection from its free length, and zero once
/// the spring is longer than that (a coil lifts off its seat).
#[derive(Debug, Clone)]
pub struct Coilover {
    pub line: LineElement,
    pub rate: Rate,
    /// A force–deflection table at the spring (deflection from free length, m; N), in
    /// place of the rate's stiffness.
    pub table: Option<Curve>,
    pub preload: Preload,
}

pub use super::curve::Curve;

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
    /// A further spring: `curve` at the deflection from its free length (m), which is
    /// `design_deflection` at the design length; no force once longer than free.
    Spring {
        curve: Curve,
        design_deflection: f64,
    },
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
            ElementKind::Spring {
                curve,
                design_deflection,
            } => (curve.force((design_deflection + c).max(0.0)), false),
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
            ElementKind::Spring {
                curve,
                design_deflection,
            } => curve.energy((design_deflection + c).max(0.0)),
        }
    }

    pub fn is_stop(&self) -> bool {
        matches!(
            self.kind,
            ElementKind::BumpStop { .. } | ElementKind::ReboundStop { .. }
        )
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

/// An anti-roll bar: a torsion bar on the chassis whose drop links meet two links (the left
/// and right arms) at two points. Its force is `stiffness·(d1 − d2)` with d the rise of
/// each point relative to the chassis along the chassis's vertical: up on the point that
/// rose less, down on the other, and the reverse on the chassis.
#[derive(Debug, Clone)]
pub struct AntiRollBar {
    pub name: String,
    pub chassis: usize,
    pub link1: usize,
    pub link2: usize,
    /// Drop-link points, world frame at design, m.
    pub point1: Vector3<f64>,
    pub point2: Vector3<f64>,
    /// Bar rate, N·m/rad, and its lever arm (drop link to bar axis), m.
    pub rate_nm_per_rad: f64,
    pub lever_m: f64,
}

impl AntiRollBar {
    /// Linear rate at the drop links, N/m: rate / lever².
    pub fn stiffness(&self) -> f64 {
        self.rate_nm_per_rad / (self.lever_m * self.lever_m)
    }
}

/// A named point (GUIDE §2 names), world frame at design.
#[derive(Debug, Clone)]
pub struct Hardpoint {
    pub name: String,
    pub point: Vector3<f64>,
}

/// The double wishbone's hardpoints by their vehicle-dynamics names (Chrono::Vehicle's
/// templates use the same): the one list the URDF reader, the linkage, the plants and the
/// drawing name them from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum HardpointId {
    /// Lower arm's front and back chassis pivots, its outer ball joint.
    LcaF,
    LcaB,
    LcaU,
    /// Upper arm's front and back chassis pivots, its outer ball joint.
    UcaF,
    UcaB,
    UcaU,
    /// Tie rod's inner (chassis or rack) and outer (upright) ball joints.
    TierodC,
    TierodU,
    /// Main spring's chassis and arm ends.
    SpringC,
    SpringA,
    /// Damper's chassis and arm ends (the coilover's, unless a separate damper).
    ShockC,
    ShockA,
    /// Wheel centre.
    Spindle,
}

impl HardpointId {
    /// Every hardpoint, in this order.
    pub const ALL: [HardpointId; 13] = [
        HardpointId::LcaF,
        HardpointId::LcaB,
        HardpointId::LcaU,
        HardpointId::UcaF,
        HardpointId::UcaB,
        HardpointId::UcaU,
        HardpointId::TierodC,
        HardpointId::TierodU,
        HardpointId::SpringC,
        HardpointId::SpringA,
        HardpointId::ShockC,
        HardpointId::ShockA,
        HardpointId::Spindle,
    ];

    /// The name written in a URDF (`<wb:hardpoint name="LCA_F">`).
    pub fn name(self) -> &'static str {
        match self {
            HardpointId::LcaF => "LCA_F",
            HardpointId::LcaB => "LCA_B",
            HardpointId::LcaU => "LCA_U",
            HardpointId::UcaF => "UCA_F",
            HardpointId::UcaB => "UCA_B",
            HardpointId::UcaU => "UCA_U",
            HardpointId::TierodC => "TIEROD_C",
            HardpointId::TierodU => "TIEROD_U",
            HardpointId::SpringC => "SPRING_C",
            HardpointId::SpringA => "SPRING_A",
            HardpointId::ShockC => "SHOCK_C",
            HardpointId::ShockA => "SHOCK_A",
            HardpointId::Spindle => "SPINDLE",
        }
    }

    /// The hardpoint a URDF name means, if it is one of ours.
    pub fn from_name(name: &str) -> Option<HardpointId> {
        HardpointId::ALL.into_iter().find(|h| h.name() == name)
    }
}

impl std::fmt::Display for HardpointId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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
    /// Every tyre (a car has four); `tire` is the first.
    pub tires: Vec<Tire>,
    /// Anti-roll bars between the two sides.
    pub antiroll_bars: Vec<AntiRollBar>,
    /// Dampers and stops on lines of their own, beside the coilover.
    pub elements: Vec<Element>,
    pub hardpoints: Vec<Hardpoint>,
    /// Rubber bushings that make joints or loops compliant ([`super::bushing`]).
    pub bushings: Vec<super::bushing::Bushing>,
    /// The steering rack: a prismatic joint (index into `joints`) from the chassis that
    /// carries the tie rod's inner ball, driven by the scene's steering input.
    pub rack: Option<usize>,
    /// Index of the root (fixed) link.
    pub root: usize,
    /// The rig (the root `ground` and the chassis's vertical slide, the last link and joint)
    /// was added by the loader under a corner written from its chassis; it is not in the file.
    pub loader_rig: bool,
}

impl Mechanism {
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }
    /// A hardpoint of ours by its id, when the mechanism gives it.
    pub fn hardpoint_at(&self, id: HardpointId) -> Option<Vector3<f64>> {
        self.hardpoint(id.name())
    }
    pub fn hardpoint(&self, name: &str) -> Option<Vector3<f64>> {
        self.hardpoints
            .iter()
            .find(|h| h.name == name)
            .map(|h| h.point)
    }
    /// The mass of every link but the fixed root, kg.
    pub fn moving_mass(&self) -> f64 {
        self.links
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != self.root)
            .map(|(_, l)| l.mass)
            .sum()
    }

    /// The links and joints the file wrote: all but the rig the loader added
    /// ([`Mechanism::loader_rig`]), which are the last link and the last joint.
    pub fn written(&self) -> (&[Link], &[Joint]) {
        let r = usize::from(self.loader_rig);
        (
            &self.links[..self.links.len() - r],
            &self.joints[..self.joints.len() - r],
        )
    }

    /// The chassis, known by its place in the structure: the link on a prismatic joint to the
    /// fixed root (the rig's heave slide).
    pub fn rig_chassis(&self) -> Option<usize> {
        self.joints
            .iter()
            .find(|j| j.parent == self.root && j.kind == JointKind::Prismatic)
            .map(|j| j.child)
    }
    /// A car's chassis: the link on a free joint from the root.
    pub fn free_chassis(&self) -> Option<usize> {
        self.joints
            .iter()
            .find(|j| j.parent == self.root && j.kind == JointKind::Free)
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
                JointKind::Free => 6,
            })
            .sum()
    }
    /// Mobility: tree DoF less three per ball loop closure.
    pub fn dof(&self) -> isize {
        self.tree_dof() as isize - 3 * self.loops.len() as isize
    }
}
