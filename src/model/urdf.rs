//! URDF → validated [`Mechanism`]. urdf-rs reads the standard tags but checks no structure, so
//! this loader does: unique names, links that exist, one root, one parent per link, no
//! cycles, positive masses, physical inertias, finite numbers, non-zero axes, and extension
//! elements (namespace [`WB_NS`]) that name existing links and agree with the hardpoints.
//! Every error names the file, line and element. DTDs (and so entity expansion) are refused.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use roxmltree::{Document, Node, ParsingOptions};

use super::mechanism::*;
use crate::error::{Error, Location};

/// The `wb` extension's elements and the attributes each accepts, as the loader checks them
/// (the manual's URDF reference lists the same; `tests/manual.rs` holds the two together).
pub const EXTENSION: &[(&str, &[&str])] = &[
    ("ball", &["joint"]),
    ("rack", &["joint"]),
    ("loop", &["name", "link1", "link2", "xyz", "xyz1", "xyz2"]),
    (
        "coilover",
        &[
            "name",
            "link1",
            "link2",
            "xyz1",
            "xyz2",
            "stiffness",
            "damping",
            "wheel_rate",
            "wheel_damping",
            "free_length",
            "preload",
        ],
    ),
    (
        "spring",
        &[
            "name",
            "link1",
            "link2",
            "xyz1",
            "xyz2",
            "stiffness",
            "wheel_rate",
            "table",
            "free_length",
            "preload",
        ],
    ),
    (
        "damper",
        &[
            "name",
            "link1",
            "link2",
            "xyz1",
            "xyz2",
            "damping",
            "bump",
            "rebound",
            "knee",
            "bump_high",
            "rebound_high",
            "bump_table",
            "rebound_table",
        ],
    ),
    (
        "bumpstop",
        &[
            "name",
            "link1",
            "link2",
            "xyz1",
            "xyz2",
            "clearance",
            "stiffness",
            "table",
        ],
    ),
    (
        "reboundstop",
        &[
            "name",
            "link1",
            "link2",
            "xyz1",
            "xyz2",
            "clearance",
            "stiffness",
            "table",
        ],
    ),
    (
        "antirollbar",
        &[
            "name", "chassis", "link1", "link2", "xyz1", "xyz2", "rate", "lever",
        ],
    ),
    (
        "bushing",
        &[
            "name",
            "joint",
            "xyz",
            "axis",
            "radial",
            "axial",
            "conical",
            "torsional",
            "radial_table",
            "axial_table",
            "conical_table",
            "torsional_table",
            "radial_damping",
            "axial_damping",
            "conical_damping",
            "torsional_damping",
        ],
    ),
    ("actuator", &["name", "link1", "link2", "xyz1", "xyz2"]),
    ("tire", &["link", "radius", "stiffness", "damping"]),
    ("hardpoint", &["name", "xyz"]),
];

/// The XML namespace of wishbone's URDF extension.
pub const WB_NS: &str = "https://wishbone.dev/urdf/1";

/// Distance within which two points coincide, m.
const COINCIDE_M: f64 = 1e-6;

struct Ctx<'a> {
    path: &'a Path,
    doc: &'a Document<'a>,
}

impl Ctx<'_> {
    fn err(&self, node: Option<Node>, element: impl Into<String>, msg: impl Into<String>) -> Error {
        let line = node.map(|n| self.doc.text_pos_at(n.range().start).row as usize);
        Error::input(
            Location::file(self.path)
                .with_line(line)
                .with_element(element),
            msg,
        )
    }
}

fn describe(n: Node) -> String {
    let tag = if n.tag_name().namespace() == Some(WB_NS) {
        format!("wb:{}", n.tag_name().name())
    } else {
        n.tag_name().name().to_string()
    };
    match n
        .attribute("name")
        .or(n.attribute("joint"))
        .or(n.attribute("link"))
    {
        Some(name) => format!(
            "<{tag} {}=\"{name}\">",
            if n.has_attribute("name") {
                "name"
            } else if n.has_attribute("joint") {
                "joint"
            } else {
                "link"
            }
        ),
        None => format!("<{tag}>"),
    }
}

fn rpy_rot(rpy: [f64; 3]) -> Rotation3<f64> {
    // URDF: fixed-axis roll about X, then pitch about Y, then yaw about Z.
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Parse "x y z".
fn parse3(s: &str) -> Option<Vector3<f64>> {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()?;
    (v.len() == 3 && v.iter().all(|x| x.is_finite())).then(|| Vector3::new(v[0], v[1], v[2]))
}

/// Load and validate a URDF file.
pub fn load(path: &Path) -> Result<Mechanism, Error> {
    let text = crate::inputs::read_to_string(path)
        .map_err(|e| Error::input(Location::file(path), format!("cannot read: {e}")))?;
    parse(path, &text)
}

/// Validate URDF text (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<Mechanism, Error> {
    let opts = ParsingOptions {
        allow_dtd: false,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, opts).map_err(|e| {
        let msg = e.to_string();
        let line = match &e {
            roxmltree::Error::DtdDetected => None,
            _ => Some(e.pos().row as usize),
        };
        let hint = if matches!(e, roxmltree::Error::DtdDetected) {
            " (DTDs and entities are not allowed)"
        } else {
            ""
        };
        Error::input(
            Location::file(path).with_line(line),
            format!("malformed XML: {msg}{hint}"),
        )
    })?;
    let cx = Ctx { path, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(cx.err(
            Some(root),
            format!("<{}>", root.tag_name().name()),
            "the root element must be <robot>",
        ));
    }
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| cx.err(None, "<robot>", format!("malformed URDF: {e}")))?;

    let elems = |tag: &str| -> Vec<Node> {
        root.children()
            .filter(|n| {
                n.is_element() && n.tag_name().namespace().is_none() && n.tag_name().name() == tag
            })
            .collect()
    };
    let link_nodes = elems("link");
    let joint_nodes = elems("joint");
    // Unique names.
    for (kind, nodes) in [("link", &link_nodes), ("joint", &joint_nodes)] {
        let mut seen = std::collections::BTreeSet::new();
        for n in nodes.iter() {
            let name = n.attribute("name").unwrap_or("");
            if name.is_empty() {
                return Err(cx.err(Some(*n), format!("<{kind}>"), "has no name"));
            }
            if !seen.insert(name) {
                return Err(cx.err(
                    Some(*n),
                    describe(*n),
                    format!("a second {kind} named '{name}': names must be unique"),
                ));
            }
        }
    }
    let lnode = |name: &str| {
        link_nodes
            .iter()
            .copied()
            .find(|n| n.attribute("name") == Some(name))
    };
    let jnode = |name: &str| {
        joint_nodes
            .iter()
            .copied()
            .find(|n| n.attribute("name") == Some(name))
    };

    // An extension element in another namespace (a mistyped xmlns:wb) would be dropped
    // silently, and the mechanism read without it.
    if let Some(n) = root.descendants().find(|n| {
        n.is_element()
            && n.tag_name().namespace().is_some_and(|ns| ns != WB_NS)
            && EXTENSION.iter().any(|(e, _)| *e == n.tag_name().name())
    }) {
        return Err(cx.err(
            Some(n),
            format!("<{}>", n.tag_name().name()),
            format!(
                "is in namespace '{}', not wishbone's: declare xmlns:wb=\"{WB_NS}\"",
                n.tag_name().namespace().unwrap_or("")
            ),
        ));
    }
    // Extension: ball marks first (they change what a floating joint means).
    let wb: Vec<Node> = root
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().namespace() == Some(WB_NS))
        .collect();
    let mut balls = Vec::new();
    for n in wb.iter().filter(|n| n.tag_name().name() == "ball") {
        let j = n
            .attribute("joint")
            .ok_or_else(|| cx.err(Some(*n), "<wb:ball>", "needs joint=\"…\""))?;
        match robot.joints.iter().find(|x| x.name == j) {
            None => {
                return Err(cx.err(
                    Some(*n),
                    describe(*n),
                    format!("names a joint '{j}' that does not exist"),
                ))
            }
            Some(x)
                if !matches!(
                    x.joint_type,
                    urdf_rs::JointType::Floating | urdf_rs::JointType::Spherical
                ) =>
            {
                return Err(cx.err(
                    Some(*n),
                    describe(*n),
                    format!("joint '{j}' must be of type floating to be a ball"),
                ))
            }
            _ => balls.push(j.to_string()),
        }
    }

    // The tree: joints, one root, no cycle, the design poses.
    let Tree {
        root: mut root_idx,
        origin,
        rot,
        mut joints,
    } = read_tree(&cx, &robot, lnode, jnode, &balls)?;

    // Links: mass and inertia.
    let mut links = read_links(&cx, &robot, lnode, root_idx, &origin, &rot)?;
    let loader_rig = links[root_idx].mass > 0.0;
    if loader_rig {
        // A corner written from its chassis: the rig (a fixed ground and the chassis on a
        // vertical slide at its frame, the world's origin) is the loader's, not the file's:
        // the same as the rig a file writes with its slide's origin at zero.
        for taken in [RIG_GROUND, RIG_SLIDE] {
            if let Some(n) = lnode(taken).or_else(|| jnode(taken)) {
                return Err(cx.err(
                    Some(n),
                    describe(n),
                    format!("'{taken}' is the name of the rig the loader puts a corner's chassis (the root link '{}') on: rename it", links[root_idx].name),
                ));
            }
        }
        links.push(Link {
            name: RIG_GROUND.into(),
            mass: 0.0,
            frame_origin: Vector3::zeros(),
            frame_rot: Rotation3::identity(),
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            visuals: Vec::new(),
        });
        joints.push(Joint {
            name: RIG_SLIDE.into(),
            kind: JointKind::Prismatic,
            parent: links.len() - 1,
            child: root_idx,
            point: links[root_idx].frame_origin,
            axis: Vector3::z(),
            limits: Some((-RIG_TRAVEL_M, RIG_TRAVEL_M)),
        });
        root_idx = links.len() - 1;
    }

    // Extension elements.
    let mut mech = Mechanism {
        name: robot.name.clone(),
        links,
        joints,
        loops: Vec::new(),
        coilover: None,
        actuator: None,
        tire: None,
        elements: Vec::new(),
        hardpoints: Vec::new(),
        bushings: Vec::new(),
        tires: Vec::new(),
        antiroll_bars: Vec::new(),
        rack: None,
        root: root_idx,
        loader_rig,
    };
    extension(&cx, &mut mech, &wb)?;
    // A slider from the chassis that carries the tie rod's inner ball is a steering rack; one
    // that no <wb:rack> drives would slide freely and steer the wheel at will.
    for (k, jt) in mech.joints.iter().enumerate() {
        let from_chassis = mech
            .parent_joint(jt.parent)
            .is_some_and(|p| p.parent == mech.root && p.kind == JointKind::Prismatic);
        let carries_ball = mech
            .joints
            .iter()
            .any(|b| b.parent == jt.child && b.kind == JointKind::Ball);
        if jt.kind == JointKind::Prismatic && from_chassis && carries_ball && mech.rack != Some(k) {
            return Err(cx.err(
                jnode(&jt.name),
                format!("<joint name=\"{}\">", jt.name),
                format!(
                    "a slider from the chassis carrying the tie rod that no <wb:rack> drives would steer freely: add <wb:rack joint=\"{}\"/>",
                    jt.name
                ),
            ));
        }
    }
    check_hardpoints(&cx, &mech, &wb)?;
    if mech.dof() < 1 {
        return Err(cx.err(
            None,
            "<robot>",
            format!(
                "the mechanism has {} degrees of freedom: it cannot move",
                mech.dof()
            ),
        ));
    }
    Ok(mech)
}

/// The names of the rig's ground link and slide joint the loader adds under a corner written
/// from its chassis (a root link with a mass).
pub const RIG_GROUND: &str = "ground";
/// See [`RIG_GROUND`].
pub const RIG_SLIDE: &str = "rig";
/// The travel of that slide either way from the design position, m.
pub const RIG_TRAVEL_M: f64 = 0.5;

/// The checked tree: the root link, each link's frame at the design position and the joints.
struct Tree {
    root: usize,
    origin: Vec<Vector3<f64>>,
    rot: Vec<Rotation3<f64>>,
    joints: Vec<Joint>,
}

/// The tree of the URDF's joints: each joint checked (links that exist, one parent per link,
/// its type, a non-zero axis, `balls` the floating joints marked as ball joints), one root,
/// no cycle, and every link's frame at the design position walked from the root.
fn read_tree<'a, 'i: 'a>(
    cx: &Ctx,
    robot: &urdf_rs::Robot,
    lnode: impl Fn(&str) -> Option<Node<'a, 'i>>,
    jnode: impl Fn(&str) -> Option<Node<'a, 'i>>,
    balls: &[String],
) -> Result<Tree, Error> {
    let link_idx = |name: &str| robot.links.iter().position(|l| l.name == name);
    // Tree structure.
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut tree = Vec::new();
    for j in &robot.joints {
        let node = jnode(&j.name);
        let el = format!("<joint name=\"{}\">", j.name);
        let p = link_idx(&j.parent.link).ok_or_else(|| {
            cx.err(
                node,
                &el,
                format!("parent link '{}' does not exist", j.parent.link),
            )
        })?;
        let c = link_idx(&j.child.link).ok_or_else(|| {
            cx.err(
                node,
                &el,
                format!("child link '{}' does not exist", j.child.link),
            )
        })?;
        if p == c {
            return Err(cx.err(node, &el, "a joint cannot join a link to itself"));
        }
        if let Some(prev) = parent_of[c] {
            return Err(cx.err(node, &el, format!("link '{}' already has a parent ('{}'): a link has one parent; close loops with <wb:loop>", j.child.link, robot.links[prev].name)));
        }
        parent_of[c] = Some(p);
        if !finite3(&j.origin.xyz) || !finite3(&j.origin.rpy) || !finite3(&j.axis.xyz) {
            return Err(cx.err(node, &el, "origin and axis must be finite numbers"));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Floating | urdf_rs::JointType::Spherical if balls.contains(&j.name) => JointKind::Ball,
            urdf_rs::JointType::Floating if !robot.joints.iter().any(|k| k.child.link == j.parent.link) => JointKind::Free,
            urdf_rs::JointType::Floating => {
                return Err(cx.err(node, &el, "a floating joint is supported only as a ball joint (add <wb:ball joint=\"…\"/>) or from the root (a car's free chassis)"))
            }
            ref t => return Err(cx.err(node, &el, format!("joint type {t:?} is not supported (revolute, continuous, prismatic, fixed, floating as <wb:ball>)"))),
        };
        if matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
        ) && (j.limit.lower.is_nan() || j.limit.upper.is_nan() || j.limit.lower > j.limit.upper)
        {
            return Err(cx.err(
                node,
                &el,
                format!(
                    "<limit lower=\"{}\" upper=\"{}\">: lower must not exceed upper",
                    j.limit.lower, j.limit.upper
                ),
            ));
        }
        let ax = Vector3::from(j.axis.xyz.0);
        if matches!(kind, JointKind::Revolute | JointKind::Prismatic) && ax.norm() < 1e-9 {
            return Err(cx.err(node, &el, "the axis is zero"));
        }
        tree.push((j, p, c, kind));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_of[i].is_none())
        .collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        let n = roots.get(1).and_then(|&i| lnode(&robot.links[i].name));
        return Err(cx.err(
            n,
            "<robot>",
            format!(
                "the tree must have exactly one root link; found {}: {}",
                names.len(),
                names.join(", ")
            ),
        ));
    }
    let root_idx = roots[0];
    // Cycles: every link must reach the root.
    for start in 0..robot.links.len() {
        let (mut i, mut steps) = (start, 0);
        while let Some(p) = parent_of[i] {
            i = p;
            steps += 1;
            if steps > robot.links.len() {
                let name = &robot.links[start].name;
                return Err(cx.err(
                    lnode(name),
                    format!("<link name=\"{name}\">"),
                    "the joints form a cycle through this link",
                ));
            }
        }
    }

    // Design poses by walking the tree from the root.
    let n = robot.links.len();
    let mut origin = vec![Vector3::zeros(); n];
    let mut rot = vec![Rotation3::identity(); n];
    let mut done = vec![false; n];
    done[root_idx] = true;
    let mut joints = Vec::new();
    while joints.len() < tree.len() {
        let before = joints.len();
        for (j, p, c, kind) in &tree {
            if done[*p] && !done[*c] {
                let o = Vector3::from(j.origin.xyz.0);
                origin[*c] = origin[*p] + rot[*p] * o;
                rot[*c] = rot[*p] * rpy_rot(j.origin.rpy.0);
                done[*c] = true;
                let ax = Vector3::from(j.axis.xyz.0);
                let axis = if ax.norm() > 0.0 {
                    rot[*c] * ax.normalize()
                } else {
                    Vector3::z()
                };
                // A continuous joint has no limits; URDF's default <limit> is 0..0 (none).
                let limits = matches!(
                    j.joint_type,
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
                )
                .then_some((j.limit.lower, j.limit.upper))
                .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi);
                joints.push(Joint {
                    name: j.name.clone(),
                    kind: *kind,
                    parent: *p,
                    child: *c,
                    point: origin[*c],
                    axis,
                    limits,
                });
            }
        }
        if joints.len() == before {
            break;
        }
    }
    Ok(Tree {
        root: root_idx,
        origin,
        rot,
        joints,
    })
}

/// The links at the design position: mass, inertia (world frame, about the centre of mass)
/// and visuals, each checked (finite; a mass above zero, or none for the fixed root; for
/// every link with a mass, the root too, positive definite inertia within the triangle
/// inequality); `origin` and `rot` are the link frames from the tree's poses.
fn read_links<'a, 'i: 'a>(
    cx: &Ctx,
    robot: &urdf_rs::Robot,
    lnode: impl Fn(&str) -> Option<Node<'a, 'i>>,
    root_idx: usize,
    origin: &[Vector3<f64>],
    rot: &[Rotation3<f64>],
) -> Result<Vec<Link>, Error> {
    let mut links = Vec::new();
    for (i, l) in robot.links.iter().enumerate() {
        let node = lnode(&l.name);
        let el = format!("<link name=\"{}\">", l.name);
        let m = l.inertial.mass.value;
        let inr = &l.inertial.inertia;
        let vals = [m, inr.ixx, inr.ixy, inr.ixz, inr.iyy, inr.iyz, inr.izz];
        if vals.iter().any(|v| !v.is_finite())
            || !finite3(&l.inertial.origin.xyz)
            || !finite3(&l.inertial.origin.rpy)
        {
            return Err(cx.err(
                node,
                &el,
                "mass, inertia and inertial origin must be finite numbers",
            ));
        }
        if i == root_idx {
            // A root with a mass is a corner's chassis (the loader puts it on the rig); one
            // without (no <inertial>: urdf-rs reads mass 0) is the fixed ground.
            if m < 0.0 {
                return Err(cx.err(
                    node,
                    &el,
                    format!("mass {m} kg is not physical: the root link is the fixed ground (no mass) or a corner's chassis (a mass above zero)"),
                ));
            }
        } else if m.is_nan() || m <= 0.0 {
            return Err(cx.err(
                node,
                &el,
                format!("mass {m} kg is not physical: every moving link needs a mass above zero"),
            ));
        }
        let il = Matrix3::new(
            inr.ixx, inr.ixy, inr.ixz, inr.ixy, inr.iyy, inr.iyz, inr.ixz, inr.iyz, inr.izz,
        );
        let ri = rot[i] * rpy_rot(l.inertial.origin.rpy.0);
        let iw = ri.matrix() * il * ri.matrix().transpose();
        // Every link with a mass, the root too (a corner's chassis): only a massless root,
        // the fixed ground, carries no inertia to check.
        if i != root_idx || m > 0.0 {
            let eig = il.symmetric_eigenvalues();
            let (a, b, c) = (eig[0], eig[1], eig[2]);
            if a <= 0.0 || b <= 0.0 || c <= 0.0 {
                return Err(cx.err(node, &el, format!("inertia is not positive definite (principal moments {a:.4e}, {b:.4e}, {c:.4e} kg·m²)")));
            }
            let tol = 1e-9 * (a + b + c);
            if a + b < c - tol || a + c < b - tol || b + c < a - tol {
                return Err(cx.err(node, &el, format!("inertia violates the triangle inequality (principal moments {a:.4e}, {b:.4e}, {c:.4e} kg·m²)")));
            }
        }
        let com = origin[i] + rot[i] * Vector3::from(l.inertial.origin.xyz.0);
        let mut visuals = Vec::new();
        for v in &l.visual {
            let shape = match &v.geometry {
                urdf_rs::Geometry::Box { size } => VisualShape::Box { size: size.0 },
                urdf_rs::Geometry::Cylinder { radius, length } => VisualShape::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Capsule { radius, length } => VisualShape::Capsule {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Sphere { radius } => VisualShape::Sphere { radius: *radius },
                urdf_rs::Geometry::Mesh { filename, scale } => VisualShape::Mesh {
                    filename: filename.clone(),
                    scale: scale.map(|s| s.0).unwrap_or([1.0; 3]),
                },
            };
            visuals.push(Visual {
                origin: Vector3::from(v.origin.xyz.0),
                rot: rpy_rot(v.origin.rpy.0),
                shape,
            });
        }
        links.push(Link {
            name: l.name.clone(),
            mass: m,
            frame_origin: origin[i],
            frame_rot: rot[i],
            com,
            inertia: iw,
            visuals,
        });
    }
    Ok(links)
}

/// The `wb` extension's elements into `mech`: each element checked against the table of its
/// attributes ([`EXTENSION`]) and the links it names, the loops, springs, dampers, stops,
/// anti-roll bars, actuator, tyres, rack and hardpoints added.
fn extension(cx: &Ctx, mech: &mut Mechanism, wb: &[Node]) -> Result<(), Error> {
    // Springs given as wb:spring: the first is the corner's main spring when there is no
    // coilover, the rest are elements (they need their own free length or preload).
    let mut springs: Vec<(Node, LineElement, Rate, Option<Curve>, Preload)> = Vec::new();
    for node in wb {
        let el = describe(*node);
        let tag = node.tag_name().name();
        let Some((_, allowed)) = EXTENSION.iter().find(|(name, _)| *name == tag) else {
            let names: Vec<&str> = EXTENSION.iter().map(|(n, _)| *n).collect();
            return Err(cx.err(
                Some(*node),
                &el,
                format!("unknown extension element wb:{tag} ({})", names.join(", ")),
            ));
        };
        for a in node.attributes() {
            if !allowed.contains(&a.name()) {
                return Err(cx.err(
                    Some(*node),
                    &el,
                    format!(
                        "unknown attribute '{}'; expected {}",
                        a.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let attr = |k: &str| attr_of(cx, *node, &el, k);
        let link = |k: &str| -> Result<usize, Error> {
            let name = attr(k)?;
            mech.link(name).ok_or_else(|| {
                cx.err(
                    Some(*node),
                    &el,
                    format!("{k} names a link '{name}' that does not exist"),
                )
            })
        };
        let point = |k: &str| -> Result<Vector3<f64>, Error> {
            parse3(attr(k)?).ok_or_else(|| {
                cx.err(
                    Some(*node),
                    &el,
                    format!("{k} must be three finite numbers"),
                )
            })
        };
        let number = |k: &str, allow_zero: bool| number_of(cx, *node, &el, k, allow_zero);
        let line = || -> Result<LineElement, Error> {
            let (l1, l2) = (link("link1")?, link("link2")?);
            if l1 == l2 {
                return Err(cx.err(Some(*node), &el, "link1 and link2 must differ"));
            }
            let (p1, p2) = (point("xyz1")?, point("xyz2")?);
            if (p1 - p2).norm() < 1e-6 {
                return Err(cx.err(
                    Some(*node),
                    &el,
                    "xyz1 and xyz2 coincide: the element has no line of action",
                ));
            }
            Ok(LineElement {
                name: node.attribute("name").unwrap_or("").into(),
                link1: l1,
                link2: l2,
                point1: p1,
                point2: p2,
            })
        };
        let table = |k: &str| table_of(cx, *node, &el, k);
        // A spring's preload: its free length (m) or its force at the design length (N).
        let preload = || -> Result<Preload, Error> {
            match (
                node.has_attribute("free_length"),
                node.has_attribute("preload"),
            ) {
                (false, false) => Ok(Preload::Static),
                (true, false) => Ok(Preload::FreeLength(number("free_length", false)?)),
                (false, true) => Ok(Preload::Force(number("preload", true)?)),
                (true, true) => {
                    Err(cx.err(Some(*node), &el, "give free_length or preload, not both"))
                }
            }
        };
        let unique = |name: &str| -> Result<(), Error> {
            if name.is_empty() {
                return Err(cx.err(
                    Some(*node),
                    &el,
                    "needs name=\"…\" (its signals are named after it)",
                ));
            }
            let taken = mech.elements.iter().any(|e| e.line.name == name)
                || mech.coilover.as_ref().is_some_and(|c| c.line.name == name)
                || springs.iter().any(|s| s.1.name == name);
            if taken {
                return Err(cx.err(
                    Some(*node),
                    &el,
                    format!("a second force element named '{name}'"),
                ));
            }
            Ok(())
        };
        match node.tag_name().name() {
            "ball" => {}
            "rack" => {
                let name = attr("joint")?;
                let j = mech
                    .joints
                    .iter()
                    .position(|j| j.name == name)
                    .ok_or_else(|| {
                        cx.err(
                            Some(*node),
                            &el,
                            format!("names a joint '{name}' that does not exist"),
                        )
                    })?;
                let jt = &mech.joints[j];
                let on_chassis = mech
                    .parent_joint(jt.parent)
                    .is_some_and(|p| p.parent == mech.root && p.kind == JointKind::Prismatic);
                if jt.kind != JointKind::Prismatic || !on_chassis {
                    return Err(cx.err(Some(*node), &el, format!("joint '{name}' must be a prismatic joint from the chassis (the link on the rig's slide) to be a rack")));
                }
                let carries_tie_rod = mech
                    .joints
                    .iter()
                    .any(|k| k.parent == jt.child && k.kind == JointKind::Ball);
                if !carries_tie_rod {
                    return Err(cx.err(Some(*node), &el, format!("the rack's link '{}' carries no ball joint: the tie rod's inner ball must sit on it", mech.links[jt.child].name)));
                }
                if mech.rack.is_some() {
                    return Err(cx.err(Some(*node), &el, "only one rack is supported"));
                }
                mech.rack = Some(j);
            }
            "loop" => {
                let (l1, l2) = (link("link1")?, link("link2")?);
                if l1 == l2 {
                    return Err(cx.err(Some(*node), &el, "link1 and link2 must differ"));
                }
                let p = if node.has_attribute("xyz") {
                    point("xyz")?
                } else {
                    // Points given in each link's frame must meet at the design position.
                    let (a, b) = (point("xyz1")?, point("xyz2")?);
                    let pa = mech.links[l1].frame_origin + mech.links[l1].frame_rot * a;
                    let pb = mech.links[l2].frame_origin + mech.links[l2].frame_rot * b;
                    if (pa - pb).norm() > COINCIDE_M {
                        return Err(cx.err(
                            Some(*node),
                            &el,
                            format!(
                                "the loop's points are {:.3e} m apart at the design position",
                                (pa - pb).norm()
                            ),
                        ));
                    }
                    pa
                };
                mech.loops.push(LoopClosure {
                    name: attr("name")?.into(),
                    link1: l1,
                    link2: l2,
                    point: p,
                });
            }
            "coilover" => {
                let l = line()?;
                let rate = match (node.has_attribute("wheel_rate"), node.has_attribute("stiffness")) {
                    (true, false) => Rate::AtWheel { stiffness: number("wheel_rate", false)?, damping: number("wheel_damping", true)? },
                    (false, true) => Rate::AtSpring { stiffness: number("stiffness", false)?, damping: number("damping", true)? },
                    _ => return Err(cx.err(Some(*node), &el, "give either stiffness and damping (at the spring) or wheel_rate and wheel_damping")),
                };
                if mech.coilover.is_some() {
                    return Err(cx.err(Some(*node), &el, "only one coilover is supported"));
                }
                mech.coilover = Some(Coilover {
                    line: l,
                    rate,
                    table: None,
                    preload: preload()?,
                });
            }
            "spring" => {
                let l = line()?;
                unique(&l.name)?;
                let given = ["stiffness", "wheel_rate", "table"].map(|k| node.has_attribute(k));
                let (rate, curve) = match given {
                    [true, false, false] => (Rate::AtSpring { stiffness: number("stiffness", false)?, damping: 0.0 }, None),
                    [false, true, false] => (Rate::AtWheel { stiffness: number("wheel_rate", false)?, damping: 0.0 }, None),
                    [false, false, true] => {
                        let t = table("table")?;
                        if let Curve::Table(p) = &t {
                            if p[0] != (0.0, 0.0) {
                                return Err(cx.err(Some(*node), &el, "table: a spring's table starts at \"0 0\" (deflection from its free length, m, and force, N)"));
                            }
                            if p.windows(2).any(|w| w[1].1 <= w[0].1) {
                                return Err(cx.err(Some(*node), &el, "table: a spring's force must rise with every point"));
                            }
                        }
                        (Rate::AtSpring { stiffness: t.slope(0.0), damping: 0.0 }, Some(t))
                    }
                    _ => return Err(cx.err(Some(*node), &el, "give one of stiffness (N/m at the spring), wheel_rate (N/m at the wheel) or table (\"0 0, x1 F1, …\": deflection from free length, m, and N)")),
                };
                springs.push((*node, l, rate, curve, preload()?));
            }
            "damper" | "bumpstop" | "reboundstop" => {
                let l = line()?;
                unique(&l.name)?;
                let kind = if node.tag_name().name() == "damper" {
                    let has = |k: &str| node.has_attribute(k);
                    // Digressive: c up to the knee, c_high past it, in each direction.
                    let digressive = |c: &str, high: &str| -> Result<Curve, Error> {
                        let c1 = number(c, true)?;
                        if !has("knee") {
                            return Ok(Curve::Rate(c1));
                        }
                        let knee = number("knee", false)?;
                        let c2 = number(high, true)?;
                        Ok(Curve::Table(vec![
                            (0.0, 0.0),
                            (knee, c1 * knee),
                            (2.0 * knee, c1 * knee + c2 * knee),
                        ]))
                    };
                    if has("damping") {
                        if ["bump", "rebound", "knee", "bump_table", "rebound_table"]
                            .iter()
                            .any(|k| has(k))
                        {
                            return Err(cx.err(Some(*node), &el, "give damping (one coefficient), or bump and rebound (and knee with bump_high and rebound_high), or bump_table and rebound_table"));
                        }
                        let c = number("damping", true)?;
                        ElementKind::Damper {
                            bump: Curve::Rate(c),
                            rebound: Curve::Rate(c),
                        }
                    } else if has("bump_table") || has("rebound_table") {
                        ElementKind::Damper {
                            bump: table("bump_table")?,
                            rebound: table("rebound_table")?,
                        }
                    } else {
                        ElementKind::Damper {
                            bump: digressive("bump", "bump_high")?,
                            rebound: digressive("rebound", "rebound_high")?,
                        }
                    }
                } else {
                    let clearance = number("clearance", true)?;
                    if clearance == 0.0 {
                        return Err(cx.err(Some(*node), &el, "clearance = 0: the stop would be engaged at the design position (its clearance used up); give the travel before it engages, m"));
                    }
                    let curve = match (node.has_attribute("stiffness"), node.has_attribute("table")) {
                        (true, false) => Curve::Rate(number("stiffness", false)?),
                        (false, true) => table("table")?,
                        _ => return Err(cx.err(Some(*node), &el, "give stiffness (N/m) or table (\"x1 F1, x2 F2, …\", m and N past the clearance)")),
                    };
                    if node.tag_name().name() == "bumpstop" {
                        ElementKind::BumpStop { clearance, curve }
                    } else {
                        ElementKind::ReboundStop { clearance, curve }
                    }
                };
                mech.elements.push(Element { line: l, kind });
            }
            // Read once every joint, loop, tyre and the rack are known (below).
            "bushing" => {}
            "actuator" => {
                if mech.actuator.is_some() {
                    return Err(cx.err(Some(*node), &el, "only one actuator is supported"));
                }
                mech.actuator = Some(line()?);
            }
            "tire" => {
                let l = link("link")?;
                if mech.tires.iter().any(|t| t.link == l) {
                    return Err(cx.err(Some(*node), &el, "a second tire on this link"));
                }
                let t = Tire {
                    link: l,
                    radius: number("radius", false)?,
                    stiffness: number("stiffness", false)?,
                    damping: number("damping", true)?,
                };
                if mech.tire.is_none() {
                    mech.tire = Some(t.clone());
                }
                mech.tires.push(t);
            }
            "antirollbar" => {
                let l = line()?;
                unique(&l.name)?;
                let chassis = link("chassis")?;
                mech.antiroll_bars.push(AntiRollBar {
                    name: l.name,
                    chassis,
                    link1: l.link1,
                    link2: l.link2,
                    point1: l.point1,
                    point2: l.point2,
                    rate_nm_per_rad: number("rate", false)?,
                    lever_m: number("lever", false)?,
                });
            }
            _ => {
                let name = attr("name")?;
                if mech.hardpoints.iter().any(|h| h.name == name) {
                    return Err(cx.err(
                        Some(*node),
                        &el,
                        format!("a second hardpoint named '{name}'"),
                    ));
                }
                mech.hardpoints.push(Hardpoint {
                    name: name.into(),
                    point: point("xyz")?,
                });
            }
        }
    }
    for (k, (node, line, rate, table, preload)) in springs.into_iter().enumerate() {
        let el = describe(node);
        if k == 0 && mech.coilover.is_none() {
            mech.coilover = Some(Coilover {
                line,
                rate,
                table,
                preload,
            });
            continue;
        }
        let curve = match (rate, table) {
            (_, Some(t)) => t,
            (Rate::AtSpring { stiffness, .. }, None) => Curve::Rate(stiffness),
            (Rate::AtWheel { .. }, None) => {
                return Err(cx.err(Some(node), &el, "wheel_rate is for the corner's main spring (the coilover or the first wb:spring): give this one stiffness or table at the spring"));
            }
        };
        let l0 = (line.point1 - line.point2).norm();
        let design_deflection = match preload {
            Preload::FreeLength(lf) => lf - l0,
            Preload::Force(f) => curve.inverse(f).ok_or_else(|| {
                cx.err(
                    Some(node),
                    &el,
                    format!("preload = {f} N is beyond what the spring can give"),
                )
            })?,
            Preload::Static => {
                return Err(cx.err(Some(node), &el, "only the corner's main spring takes its preload from static equilibrium: give this one free_length (m) or preload (N)"));
            }
        };
        mech.elements.push(Element {
            line,
            kind: ElementKind::Spring {
                curve,
                design_deflection,
            },
        });
    }
    for node in wb.iter().filter(|n| n.tag_name().name() == "bushing") {
        let b = bushing(cx, mech, *node, &describe(*node))?;
        mech.bushings.push(b);
    }
    // A pivot held by two bushings turns about the line through them: that is its bushings'
    // axis (a joint's written axis agrees with it only to its digits).
    for i in 0..mech.bushings.len() {
        let b = &mech.bushings[i];
        let far = mech
            .bushings
            .iter()
            .filter(|o| o.at == b.at)
            .map(|o| o.point - b.point)
            .max_by(|x, y| x.norm().total_cmp(&y.norm()));
        if let (super::bushing::Bushed::Joint(_), Some(d)) = (b.at, far) {
            if d.norm() > 1e-3 {
                let a = d.normalize();
                mech.bushings[i].axis = a * a.dot(&b.axis).signum();
            }
        }
    }
    for (i, lp) in mech.loops.iter().enumerate() {
        if mech.loops[..i].iter().any(|o| o.name == lp.name) {
            let n = wb
                .iter()
                .copied()
                .filter(|n| n.tag_name().name() == "loop")
                .nth(i);
            return Err(cx.err(
                n,
                format!("<wb:loop name=\"{}\">", lp.name),
                "a second loop with this name",
            ));
        }
    }
    Ok(())
}

/// An attribute of an extension element, or the error that names it.
fn attr_of<'a>(cx: &Ctx, node: Node<'a, '_>, el: &str, k: &str) -> Result<&'a str, Error> {
    node.attribute(k)
        .ok_or_else(|| cx.err(Some(node), el, format!("needs {k}=\"…\"")))
}

/// A number attribute: finite, not negative, and above zero unless `allow_zero`.
fn number_of(cx: &Ctx, node: Node, el: &str, k: &str, allow_zero: bool) -> Result<f64, Error> {
    let attr = |k: &str| attr_of(cx, node, el, k);
    let s = attr(k)?;
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| cx.err(Some(node), el, format!("{k}=\"{s}\" is not a number")))?;
    if !v.is_finite() || v < 0.0 || (!allow_zero && v == 0.0) {
        return Err(cx.err(
            Some(node),
            el,
            format!(
                "{k} = {v} is not physical: it must be {}",
                if allow_zero {
                    "zero or more"
                } else {
                    "above zero"
                }
            ),
        ));
    }
    Ok(v)
}

/// A table "x1 F1, x2 F2, …": x from 0 increasing, F finite and not decreasing.
fn table_of(cx: &Ctx, node: Node, el: &str, k: &str) -> Result<Curve, Error> {
    let attr = |k: &str| attr_of(cx, node, el, k);
    let text = attr(k)?;
    let bad = |m: String| cx.err(Some(node), el, format!("{k}: {m}"));
    let mut pts = Vec::new();
    for (i, pair) in text.split(',').enumerate() {
        let v: Vec<f64> = pair
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                bad(format!(
                    "point {} '{}' is not two numbers",
                    i + 1,
                    pair.trim()
                ))
            })?;
        if v.len() != 2 || !v.iter().all(|x| x.is_finite()) {
            return Err(bad(format!(
                "point {} '{}' is not two finite numbers",
                i + 1,
                pair.trim()
            )));
        }
        pts.push((v[0], v[1]));
    }
    if pts.len() < 2 {
        return Err(bad("needs at least two points".into()));
    }
    if pts[0].0 < 0.0 || pts[0].1 < 0.0 {
        return Err(bad("starts below zero: give |x| and |F| from 0".into()));
    }
    if let Some(w) = pts
        .windows(2)
        .position(|w| w[1].0 <= w[0].0 || w[1].0.is_nan())
    {
        return Err(bad(format!("x must increase: point {} does not", w + 2)));
    }
    if let Some(w) = pts.windows(2).position(|w| w[1].1 < w[0].1) {
        return Err(bad(format!("F must not decrease: point {} does", w + 2)));
    }
    Ok(Curve::Table(pts))
}

/// A `<wb:bushing>`: the joint or loop it makes compliant, its centre and axis, a rate or
/// a table for each direction the joint holds (and optionally for the ones it leaves free),
/// and damping.
fn bushing(
    cx: &Ctx,
    mech: &Mechanism,
    node: Node,
    el: &str,
) -> Result<super::bushing::Bushing, Error> {
    use super::bushing::{Bushed, Bushing, Direction};
    let number = |k: &str, allow_zero: bool| number_of(cx, node, el, k, allow_zero);
    let table = |k: &str| table_of(cx, node, el, k);
    let bad = |m: String| cx.err(Some(node), el, m);
    let name = node
        .attribute("joint")
        .ok_or_else(|| bad("needs joint=\"…\" (the joint or wb:loop it makes compliant)".into()))?;
    let (at, link1, link2, point, axis, holds_rotation) = if let Some(j) =
        mech.joints.iter().position(|j| j.name == name)
    {
        let jt = &mech.joints[j];
        let spin = mech.tires.iter().any(|t| t.link == jt.child);
        let rig = jt.parent == mech.root;
        let rack = mech.rack == Some(j);
        match jt.kind {
                _ if rig => return Err(bad(format!("joint '{name}' holds the chassis to the ground (the rig or the car's free joint): a bushing belongs on a suspension joint"))),
                _ if rack => return Err(bad(format!("joint '{name}' is the steering rack: a bushing belongs on a suspension joint"))),
                JointKind::Revolute if spin => return Err(bad(format!("joint '{name}' is a wheel's spin joint: a bushing belongs on a suspension joint"))),
                JointKind::Revolute => (Bushed::Joint(j), jt.parent, jt.child, jt.point, Some(jt.axis.normalize()), true),
                JointKind::Ball => (Bushed::Joint(j), jt.parent, jt.child, jt.point, None, false),
                k => return Err(bad(format!("joint '{name}' is {k:?}: bushings make revolute and ball joints (and wb:loop ball joints) compliant"))),
            }
    } else if let Some(l) = mech.loops.iter().position(|l| l.name == name) {
        let lp = &mech.loops[l];
        (Bushed::Loop(l), lp.link1, lp.link2, lp.point, None, false)
    } else {
        return Err(bad(format!(
            "names a joint '{name}' that does not exist (neither a <joint> nor a <wb:loop>)"
        )));
    };
    let point = match node.attribute("xyz") {
        None => point,
        Some(s) => {
            let p = parse3(s).ok_or_else(|| bad("xyz must be three finite numbers".into()))?;
            match axis {
                // A pivot's bushings sit on its axis (front and rear of an arm).
                Some(a) if (p - point).cross(&a).norm() > 1e-4 => {
                    return Err(bad(format!("xyz is {:.2e} m off the axis of joint '{name}': a pivot's bushings sit on its axis", (p - point).cross(&a).norm())))
                }
                None if (p - point).norm() > COINCIDE_M => {
                    return Err(bad(format!("xyz is {:.2e} m from the ball joint '{name}': a ball joint's bushing sits at its centre", (p - point).norm())))
                }
                _ => p,
            }
        }
    };
    let axis = match (axis, node.attribute("axis")) {
        (Some(_), Some(_)) => return Err(bad(format!("a revolute joint's bushing takes the joint's axis: leave axis out (joint '{name}')"))),
        (Some(a), None) => a,
        (None, Some(s)) => parse3(s)
            .and_then(|a| a.try_normalize(1e-12))
            .ok_or_else(|| bad("axis must be three finite numbers, not all zero".into()))?,
        (None, None) => return Err(bad(format!("a ball joint's bushing needs axis=\"x y z\" (the direction of its axial rate; joint '{name}')"))),
    };
    let mut rates: [Option<Curve>; 4] = Default::default();
    let mut damping = [0.0; 4];
    for dir in Direction::ALL {
        let (k, t) = (dir.name(), format!("{}_table", dir.name()));
        let held = match dir {
            Direction::Radial | Direction::Axial => true,
            Direction::Conical => holds_rotation,
            Direction::Torsional => false,
        };
        rates[dir.index()] = match (node.has_attribute(k), node.has_attribute(t.as_str())) {
            (true, true) => return Err(bad(format!("give {k} or {t}, not both"))),
            (true, false) => {
                let v = number(k, true)?;
                if v == 0.0 {
                    return Err(bad(if held {
                        format!("{k} = 0 is not physical: a direction the joint holds needs a rate above zero ({})", dir.unit())
                    } else {
                        format!("{k} = 0: leave {k} out to keep the direction free")
                    }));
                }
                Some(Curve::Rate(v))
            }
            (false, true) => {
                let c = table(&t)?;
                if let Curve::Table(p) = &c {
                    if p[0] != (0.0, 0.0) {
                        return Err(bad(format!("{t}: a bushing's table starts at \"0 0\" (deflection, {}, and its force or moment)", if matches!(dir, Direction::Radial | Direction::Axial) { "m" } else { "rad" })));
                    }
                    if p.windows(2).any(|w| w[1].1 <= w[0].1) {
                        return Err(bad(format!(
                            "{t}: the force must rise with every point (a monotonic table)"
                        )));
                    }
                }
                Some(c)
            }
            (false, false) if held => {
                return Err(bad(format!(
                    "needs {k} ({}) or {t}: the joint holds this direction",
                    dir.unit()
                )))
            }
            (false, false) => None,
        };
        let dk = format!("{}_damping", dir.name());
        if node.has_attribute(dk.as_str()) {
            damping[dir.index()] = number(&dk, true)?;
        }
    }
    let name = match node.attribute("name") {
        Some(n) if !n.is_empty() => n.to_string(),
        _ => {
            let k = mech.bushings.iter().filter(|b| b.at == at).count();
            if k == 0 {
                format!("{name}_bushing")
            } else {
                format!("{name}_bushing{}", k + 1)
            }
        }
    };
    if mech.bushings.iter().any(|b| b.name == name) {
        return Err(bad(format!("a second bushing named '{name}'")));
    }
    Ok(Bushing {
        name,
        at,
        link1,
        link2,
        point,
        axis,
        rates,
        damping,
    })
}

/// Hardpoints with GUIDE names must agree with the joints, loops and force elements.
fn check_hardpoints(cx: &Ctx, m: &Mechanism, wb: &[Node]) -> Result<(), Error> {
    let node_of = |name: &str| {
        wb.iter()
            .copied()
            .find(|n| n.tag_name().name() == "hardpoint" && n.attribute("name") == Some(name))
    };
    let at_point = |p: &Vector3<f64>| {
        m.joints
            .iter()
            .any(|j| j.kind != JointKind::Fixed && (j.point - p).norm() <= COINCIDE_M)
            || m.loops.iter().any(|l| (l.point - p).norm() <= COINCIDE_M)
    };
    for h in &m.hardpoints {
        let el = format!("<wb:hardpoint name=\"{}\">", h.name);
        let bad = |what: &str| {
            cx.err(
                node_of(&h.name),
                &el,
                format!("{what} at the design position"),
            )
        };
        use HardpointId as H;
        match HardpointId::from_name(&h.name) {
            Some(H::LcaU | H::UcaU | H::TierodC | H::TierodU | H::Spindle)
                if !at_point(&h.point) =>
            {
                return Err(bad("is not at any joint or loop closure"));
            }
            Some(H::LcaF | H::LcaB | H::UcaF | H::UcaB) => {
                let on_axis = m
                    .joints
                    .iter()
                    .filter(|j| j.kind == JointKind::Revolute)
                    .any(|j| (h.point - j.point).cross(&j.axis).norm() <= 1e-4);
                if !on_axis {
                    return Err(bad("is not on any revolute joint's axis (within 0.1 mm)"));
                }
            }
            Some(H::SpringC | H::SpringA | H::ShockC | H::ShockA) => {
                // A shock's points belong to the first separate damper when there is one,
                // else to the coilover, which is spring and shock on one line.
                let damper = m
                    .elements
                    .iter()
                    .find(|e| matches!(e.kind, ElementKind::Damper { .. }))
                    .map(|e| (&e.line, "damper"));
                let line = if h.name.starts_with("SHOCK") && damper.is_some() {
                    damper
                } else {
                    m.coilover.as_ref().map(|c| (&c.line, "coilover"))
                };
                if let Some((l, what)) = line {
                    let p = if h.name.ends_with("_C") {
                        l.point1
                    } else {
                        l.point2
                    };
                    if (p - h.point).norm() > COINCIDE_M {
                        return Err(bad(&format!("differs from the {what}'s end")));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// A rotation from ISO-frame roll/pitch/yaw angles (for callers that build frames).
pub fn rotation_rpy(r: f64, p: f64, y: f64) -> Rotation3<f64> {
    rpy_rot([r, p, y])
}
