//! A car from corners: a front and a rear left-corner URDF placed by wheelbase (their own
//! lateral coordinates give the tracks), mirrored for the right side, on one chassis with its
//! mass, centre of gravity and inertia, with anti-roll bars between the sides; and the car as
//! one standard URDF with the `wb` extension.
//!
//! Car axes: ISO 8855, origin on the ground under the centre of gravity. Each corner keeps its
//! links, joints, loops and force elements; its rig (root and chassis slide) is replaced by the
//! car's chassis, its main spring becomes a spring with the free length its own static
//! position gives (so the car's ride height can follow from the car's weight), its damper a
//! damper on the same line. Not carried over yet: actuators; a steering rack is locked.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use super::mechanism::*;
use crate::error::{Error, Location};

/// An anti-roll bar of an axle: its rate and lever, and where its drop links meet the arms.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AntiRollSpec {
    /// Bar rate, N·m/rad.
    pub rate_nm_per_rad: f64,
    /// Lever arm from the drop link to the bar's axis, m.
    pub lever_m: f64,
    /// The corner's hardpoint where the drop link meets the lower arm (default SPRING_A).
    #[serde(default)]
    pub at: Option<String>,
}

/// A car description (`cars/*.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarSpec {
    pub name: Option<String>,
    /// Left-corner URDFs (relative to the car file).
    pub front: PathBuf,
    pub rear: PathBuf,
    pub wheelbase_m: f64,
    /// From the centre of gravity forward to the front axle, m.
    pub cg_to_front_axle_m: f64,
    pub cg_height_m: f64,
    pub chassis_mass_kg: f64,
    /// Roll, pitch and yaw inertia of the chassis about its centre of gravity, kg·m²
    /// (exactly three, checked on reading).
    pub inertia_kg_m2: Vec<f64>,
    #[serde(default)]
    pub front_antiroll: Option<AntiRollSpec>,
    #[serde(default)]
    pub rear_antiroll: Option<AntiRollSpec>,
}

/// The corners' prefixes, in order: front left, front right, rear left, rear right.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// Read a car file and the corners it names, and assemble the car.
pub fn load(path: &Path) -> Result<Mechanism, Error> {
    let (spec, front, rear) = read(path)?;
    assemble(&spec, &front, &rear).map_err(|m| Error::input(Location::file(path), m))
}

/// Read and check a car file and the corners it names.
pub fn read(path: &Path) -> Result<(CarSpec, Mechanism, Mechanism), Error> {
    use super::source::{line_of_offset, parse_path, Source};
    let (src, _) = Source::read(path)?;
    let spec: CarSpec = toml::from_str(&src.text).map_err(|e: toml::de::Error| {
        // The line the error's span starts on, and the key written there.
        let line = e.span().map(|r| line_of_offset(&src.text, r.start));
        let key = line
            .and_then(|l| src.text.lines().nth(l - 1))
            .and_then(|t| t.split_once('='))
            .map(|(k, _)| k.trim())
            .filter(|k| {
                !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_.\"".contains(c))
            });
        let mut loc = Location::file(path).with_line(line);
        if let Some(k) = key {
            loc = loc.with_element(k);
        }
        Error::input(loc, e.message())
    })?;
    let at_key = |k: &str, m: String| src.error(&parse_path(k), m);
    let num = |v: f64| {
        if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    };
    // Physical ranges: a chassis between 50 kg and 20 t, lengths between 1 mm and 20 m.
    let range = |k: &str, v: f64, lo: f64, hi: f64, unit: &str| {
        (!(v.is_finite() && v >= lo && v <= hi)).then(|| {
            at_key(
                k,
                format!("{} {unit} must lie in [{lo}, {hi}] {unit}", num(v)),
            )
        })
    };
    for (k, v, lo, hi, unit) in [
        ("wheelbase_m", spec.wheelbase_m, 0.3, 20.0, "m"),
        ("cg_height_m", spec.cg_height_m, 0.01, 5.0, "m"),
        (
            "chassis_mass_kg",
            spec.chassis_mass_kg,
            50.0,
            20_000.0,
            "kg",
        ),
    ] {
        if let Some(e) = range(k, v, lo, hi, unit) {
            return Err(e);
        }
    }
    if spec.inertia_kg_m2.len() != 3 {
        return Err(at_key(
            "inertia_kg_m2",
            format!(
                "{} values where three are needed: roll, pitch and yaw, kg·m²",
                spec.inertia_kg_m2.len()
            ),
        ));
    }
    let i = &spec.inertia_kg_m2;
    if let Some(e) = (0..3).find_map(|j| range("inertia_kg_m2", i[j], 1.0, 1e6, "kg·m²")) {
        return Err(e);
    }
    // Principal moments of a rigid body obey the triangle inequality.
    if i[0] > i[1] + i[2] || i[1] > i[0] + i[2] || i[2] > i[0] + i[1] {
        return Err(at_key(
            "inertia_kg_m2",
            format!(
                "[{}, {}, {}] kg·m² is no rigid body's: each moment must be at most the sum of the other two",
                i[0], i[1], i[2]
            ),
        ));
    }
    let a = spec.cg_to_front_axle_m;
    if !(a.is_finite() && a > 0.0 && a < spec.wheelbase_m) {
        return Err(at_key(
            "cg_to_front_axle_m",
            format!(
                "{a} m: the centre of gravity must lie between the axles (0 to {} m)",
                spec.wheelbase_m
            ),
        ));
    }
    for (k, arb) in [
        ("front_antiroll", &spec.front_antiroll),
        ("rear_antiroll", &spec.rear_antiroll),
    ] {
        if let Some(b) = arb {
            if let Some(e) = range(
                &format!("{k}.rate_nm_per_rad"),
                b.rate_nm_per_rad,
                1e-3,
                1e7,
                "N·m/rad",
            )
            .or_else(|| range(&format!("{k}.lever_m"), b.lever_m, 0.01, 2.0, "m"))
            {
                return Err(e);
            }
        }
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let front = super::urdf::load(&base.join(&spec.front))?;
    let rear = super::urdf::load(&base.join(&spec.rear))?;
    Ok((spec, front, rear))
}

/// Mirror a point or vector across the car's centre plane (y → −y).
fn mirror(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

/// Where corner `k` (fl, fr, rl, rr) of a car goes: its template (the front or rear left
/// corner), whether it is mirrored to the right side, its shift along x that puts its wheel
/// centre on its axle, and its axle's anti-roll bar.
pub struct Placement<'a> {
    pub template: &'a Mechanism,
    pub flip: bool,
    pub dx: Vector3<f64>,
    pub antiroll: Option<&'a AntiRollSpec>,
}

impl<'a> Placement<'a> {
    pub fn of(
        spec: &'a CarSpec,
        front: &'a Mechanism,
        rear: &'a Mechanism,
        k: usize,
    ) -> Result<Self, String> {
        let (template, axle_x, antiroll) = if k < 2 {
            (front, spec.cg_to_front_axle_m, spec.front_antiroll.as_ref())
        } else {
            (
                rear,
                spec.cg_to_front_axle_m - spec.wheelbase_m,
                spec.rear_antiroll.as_ref(),
            )
        };
        let tire = template
            .tire
            .as_ref()
            .ok_or_else(|| format!("{}: the corner has no tyre", CORNERS[k]))?;
        let spindle_x = template.links[tire.link].frame_origin.x;
        Ok(Placement {
            template,
            flip: k % 2 == 1,
            dx: Vector3::new(axle_x - spindle_x, 0.0, 0.0),
            antiroll,
        })
    }

    /// A point (or a link frame's origin) of the template, in the car.
    pub fn point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.vector(p) + self.dx
    }

    /// A direction of the template, in the car (mirrored, not shifted).
    pub fn vector(&self, a: &Vector3<f64>) -> Vector3<f64> {
        if self.flip {
            mirror(a)
        } else {
            *a
        }
    }

    /// A rotation of the template, in the car: M·R·M on the mirrored side.
    pub fn rotation(&self, r: &Rotation3<f64>) -> Rotation3<f64> {
        if self.flip {
            let m = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
            Rotation3::from_matrix_unchecked(m * r.matrix() * m)
        } else {
            *r
        }
    }

    /// The template's hardpoint where the anti-roll bar's drop link meets the lower arm
    /// (SPRING_A unless the bar names another), when the axle has a bar.
    pub fn antiroll_hardpoint(&self) -> Option<&'a str> {
        self.antiroll.map(|a| a.at.as_deref().unwrap_or("SPRING_A"))
    }
}

/// Assemble a car from its front and rear left corners.
pub fn assemble(spec: &CarSpec, front: &Mechanism, rear: &Mechanism) -> Result<Mechanism, String> {
    let m_flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let mut car = Mechanism {
        name: spec.name.clone().unwrap_or_else(|| "car".into()),
        links: vec![
            Link {
                name: "ground".into(),
                mass: 0.0,
                frame_origin: Vector3::zeros(),
                frame_rot: Rotation3::identity(),
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                visuals: vec![],
            },
            Link {
                name: "chassis".into(),
                mass: spec.chassis_mass_kg,
                frame_origin: Vector3::new(0.0, 0.0, spec.cg_height_m),
                frame_rot: Rotation3::identity(),
                com: Vector3::new(0.0, 0.0, spec.cg_height_m),
                inertia: Matrix3::from_diagonal(&Vector3::from_column_slice(&spec.inertia_kg_m2)),
                visuals: vec![Visual {
                    origin: Vector3::zeros(),
                    rot: Rotation3::identity(),
                    shape: VisualShape::Box {
                        size: [spec.wheelbase_m + 0.8, 1.2, 0.4],
                    },
                }],
            },
        ],
        joints: vec![Joint {
            name: "chassis_free".into(),
            kind: JointKind::Free,
            parent: 0,
            child: 1,
            point: Vector3::new(0.0, 0.0, spec.cg_height_m),
            axis: Vector3::x(),
            limits: None,
        }],
        loops: vec![],
        coilover: None,
        actuator: None,
        tire: None,
        tires: vec![],
        antiroll_bars: vec![],
        elements: vec![],
        hardpoints: vec![],
        rack: None,
        root: 0,
    };
    let mut lower_arms = Vec::new();
    for (k, prefix) in CORNERS.iter().enumerate() {
        let pl = Placement::of(spec, front, rear, k)?;
        let (corner, flip) = (pl.template, pl.flip);
        let chassis = corner
            .rig_chassis()
            .ok_or_else(|| format!("{prefix}: the corner has no chassis on a rig slide"))?;
        let tire = corner.tire.as_ref().ok_or("no tyre")?;
        let place = |p: &Vector3<f64>| pl.point(p);
        let turn = |r: &Rotation3<f64>| pl.rotation(r);
        let eq = crate::linkage::equivalent(corner, crate::model::params::G)
            .map_err(|e| format!("{prefix}: {e}"))?;
        // Corner link → car link.
        let mut map = vec![usize::MAX; corner.links.len()];
        map[chassis] = 1;
        for (i, l) in corner.links.iter().enumerate() {
            if i == corner.root || i == chassis {
                continue;
            }
            map[i] = car.links.len();
            car.links.push(Link {
                name: format!("{prefix}_{}", l.name),
                mass: l.mass,
                frame_origin: place(&l.frame_origin),
                frame_rot: turn(&l.frame_rot),
                com: place(&l.com),
                inertia: if flip {
                    m_flip * l.inertia * m_flip
                } else {
                    l.inertia
                },
                visuals: l
                    .visuals
                    .iter()
                    .map(|v| Visual {
                        origin: if flip { mirror(&v.origin) } else { v.origin },
                        rot: turn(&v.rot),
                        shape: v.shape.clone(),
                    })
                    .collect(),
            });
        }
        for (ji, j) in corner.joints.iter().enumerate() {
            if j.child == chassis {
                continue;
            }
            let locked = corner.rack == Some(ji);
            let axis = match (flip, j.kind) {
                // A rotation mirrors into the opposite rotation about the mirrored axis.
                (true, JointKind::Revolute) => -mirror(&j.axis),
                (true, _) => mirror(&j.axis),
                (false, _) => j.axis,
            };
            car.joints.push(Joint {
                name: format!("{prefix}_{}", j.name),
                kind: if locked { JointKind::Fixed } else { j.kind },
                parent: map[j.parent],
                child: map[j.child],
                point: place(&j.point),
                axis,
                limits: if locked { None } else { j.limits },
            });
        }
        for l in &corner.loops {
            car.loops.push(LoopClosure {
                name: format!("{prefix}_{}", l.name),
                link1: map[l.link1],
                link2: map[l.link2],
                point: place(&l.point),
            });
        }
        let line = |l: &LineElement, name: &str| LineElement {
            name: format!("{prefix}_{name}"),
            link1: map[l.link1],
            link2: map[l.link2],
            point1: place(&l.point1),
            point2: place(&l.point2),
        };
        let co = corner
            .coilover
            .as_ref()
            .ok_or_else(|| format!("{prefix}: the corner has no spring"))?;
        let name = if co.line.name.is_empty() {
            "spring"
        } else {
            &co.line.name
        };
        let l0 = (co.line.point1 - co.line.point2).norm();
        car.elements.push(Element {
            line: line(&co.line, name),
            kind: ElementKind::Spring {
                curve: eq.equilibrium.spring_curve.clone(),
                design_deflection: eq.equilibrium.spring_free_length_m - l0,
            },
        });
        if eq.damper_ns_per_m > 0.0 {
            car.elements.push(Element {
                line: line(&co.line, &format!("{name}_damper")),
                kind: ElementKind::Damper {
                    bump: Curve::Rate(eq.damper_ns_per_m),
                    rebound: Curve::Rate(eq.damper_ns_per_m),
                },
            });
        }
        for e in &corner.elements {
            car.elements.push(Element {
                line: line(&e.line, &e.line.name),
                kind: e.kind.clone(),
            });
        }
        car.tires.push(Tire {
            link: map[tire.link],
            ..tire.clone()
        });
        for h in &corner.hardpoints {
            car.hardpoints.push(Hardpoint {
                name: format!("{}_{}", prefix.to_uppercase(), h.name),
                point: place(&h.point),
            });
        }
        let g = crate::linkage::Geometry::from_mechanism(corner)
            .map_err(|e| format!("{prefix}: {e}"))?;
        let roles =
            crate::linkage::Roles::find(corner, &g).map_err(|e| format!("{prefix}: {e}"))?;
        let point = match pl.antiroll_hardpoint() {
            Some(at) => Some(corner.hardpoint(at).map(|p| place(&p)).ok_or_else(|| {
                format!("{prefix}: the anti-roll bar's drop link meets hardpoint {at}, which the corner does not have")
            })?),
            None => None,
        };
        lower_arms.push((map[roles.lower], point));
    }
    car.tire = car.tires.first().cloned();
    for (axle, spec_arb, (l, r)) in [
        ("front", &spec.front_antiroll, (0, 1)),
        ("rear", &spec.rear_antiroll, (2, 3)),
    ] {
        if let Some(a) = spec_arb {
            let (Some(p1), Some(p2)) = (lower_arms[l].1, lower_arms[r].1) else {
                continue;
            };
            car.antiroll_bars.push(AntiRollBar {
                name: format!("{axle}_antiroll"),
                chassis: 1,
                link1: lower_arms[l].0,
                link2: lower_arms[r].0,
                point1: p1,
                point2: p2,
                rate_nm_per_rad: a.rate_nm_per_rad,
                lever_m: a.lever_m,
            });
        }
    }
    Ok(car)
}

fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn rpy(r: &Rotation3<f64>) -> String {
    let (a, b, c) = r.euler_angles();
    format!("{a} {b} {c}")
}

fn curve_attr(c: &Curve, rate: &str, table: &str) -> String {
    match c {
        Curve::Rate(k) => format!("{rate}=\"{k}\""),
        Curve::Table(t) => {
            let pts: Vec<String> = t.iter().map(|(x, f)| format!("{x} {f}")).collect();
            format!("{table}=\"{}\"", pts.join(", "))
        }
    }
}

/// A mechanism as one URDF with the `wb` extension (links and joints as standard tags,
/// everything else in the extension, points in the world frame at the design position).
pub fn write_urdf(m: &Mechanism) -> String {
    let mut o = String::new();
    o.push_str("<?xml version=\"1.0\"?>\n");
    o.push_str(&format!(
        "<!-- Written by wishbone: the car '{}' from its corners (ISO 8855 axes, SI units, origin on the ground under the centre of gravity). -->\n",
        m.name
    ));
    o.push_str(&format!(
        "<robot name=\"{}\" xmlns:wb=\"{}\">\n",
        m.name,
        super::urdf::WB_NS
    ));
    for (i, l) in m.links.iter().enumerate() {
        if i == m.root {
            o.push_str(&format!("  <link name=\"{}\"/>\n", l.name));
            continue;
        }
        let rinv = l.frame_rot.inverse();
        let com = rinv * (l.com - l.frame_origin);
        let inertia = rinv.matrix() * l.inertia * rinv.matrix().transpose();
        o.push_str(&format!("  <link name=\"{}\">\n", l.name));
        o.push_str(&format!(
            "    <inertial>\n      <origin xyz=\"{}\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>\n",
            v3(&com),
            l.mass,
            inertia[(0, 0)],
            inertia[(0, 1)],
            inertia[(0, 2)],
            inertia[(1, 1)],
            inertia[(1, 2)],
            inertia[(2, 2)]
        ));
        for v in &l.visuals {
            let geom = match &v.shape {
                VisualShape::Box { size } => {
                    format!("<box size=\"{} {} {}\"/>", size[0], size[1], size[2])
                }
                VisualShape::Cylinder { radius, length } => {
                    format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>")
                }
                VisualShape::Sphere { radius } => format!("<sphere radius=\"{radius}\"/>"),
                VisualShape::Capsule { radius, length } => {
                    format!("<capsule radius=\"{radius}\" length=\"{length}\"/>")
                }
                VisualShape::Mesh { filename, scale } => format!(
                    "<mesh filename=\"{filename}\" scale=\"{} {} {}\"/>",
                    scale[0], scale[1], scale[2]
                ),
            };
            o.push_str(&format!(
                "    <visual>\n      <origin xyz=\"{}\" rpy=\"{}\"/>\n      <geometry>{geom}</geometry>\n    </visual>\n",
                v3(&v.origin),
                rpy(&v.rot)
            ));
        }
        o.push_str("  </link>\n");
    }
    for j in &m.joints {
        let (p, c) = (&m.links[j.parent], &m.links[j.child]);
        let ty = match j.kind {
            JointKind::Revolute if j.limits.is_some() => "revolute",
            JointKind::Revolute => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
            JointKind::Ball | JointKind::Free => "floating",
        };
        let rel = p.frame_rot.inverse() * c.frame_rot;
        let xyz = p.frame_rot.inverse() * (c.frame_origin - p.frame_origin);
        o.push_str(&format!(
            "  <joint name=\"{}\" type=\"{ty}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n",
            j.name,
            p.name,
            c.name,
            v3(&xyz),
            rpy(&rel)
        ));
        if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
            o.push_str(&format!(
                "    <axis xyz=\"{}\"/>\n",
                v3(&(c.frame_rot.inverse() * j.axis))
            ));
            match j.limits {
                Some((lo, hi)) => o.push_str(&format!(
                    "    <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"100000\" velocity=\"100\"/>\n"
                )),
                None if j.kind == JointKind::Prismatic => o.push_str(
                    "    <limit lower=\"-1\" upper=\"1\" effort=\"100000\" velocity=\"100\"/>\n",
                ),
                None => {}
            }
        }
        o.push_str("  </joint>\n");
    }
    let ln = |i: usize| &m.links[i].name;
    for j in m.joints.iter().filter(|j| j.kind == JointKind::Ball) {
        o.push_str(&format!("  <wb:ball joint=\"{}\"/>\n", j.name));
    }
    for l in &m.loops {
        o.push_str(&format!(
            "  <wb:loop name=\"{}\" link1=\"{}\" link2=\"{}\" xyz=\"{}\"/>\n",
            l.name,
            ln(l.link1),
            ln(l.link2),
            v3(&l.point)
        ));
    }
    for e in &m.elements {
        let l = &e.line;
        let head = format!(
            "name=\"{}\" link1=\"{}\" link2=\"{}\" xyz1=\"{}\" xyz2=\"{}\"",
            l.name,
            ln(l.link1),
            ln(l.link2),
            v3(&l.point1),
            v3(&l.point2)
        );
        let l0 = (l.point1 - l.point2).norm();
        let body = match &e.kind {
            ElementKind::Spring {
                curve,
                design_deflection,
            } => format!(
                "<wb:spring {head} {} free_length=\"{}\"/>",
                curve_attr(curve, "stiffness", "table"),
                l0 + design_deflection
            ),
            ElementKind::Damper { bump, rebound } => match (bump, rebound) {
                (Curve::Rate(a), Curve::Rate(b)) if a == b => {
                    format!("<wb:damper {head} damping=\"{a}\"/>")
                }
                _ => {
                    let t = |c: &Curve| match c {
                        Curve::Rate(k) => Curve::Table(vec![(0.0, 0.0), (1.0, *k)]),
                        t => t.clone(),
                    };
                    format!(
                        "<wb:damper {head} {} {}/>",
                        curve_attr(&t(bump), "", "bump_table"),
                        curve_attr(&t(rebound), "", "rebound_table")
                    )
                }
            },
            ElementKind::BumpStop { clearance, curve } => format!(
                "<wb:bumpstop {head} clearance=\"{clearance}\" {}/>",
                curve_attr(curve, "stiffness", "table")
            ),
            ElementKind::ReboundStop { clearance, curve } => format!(
                "<wb:reboundstop {head} clearance=\"{clearance}\" {}/>",
                curve_attr(curve, "stiffness", "table")
            ),
        };
        o.push_str(&format!("  {body}\n"));
    }
    for b in &m.antiroll_bars {
        o.push_str(&format!(
            "  <wb:antirollbar name=\"{}\" chassis=\"{}\" link1=\"{}\" link2=\"{}\" xyz1=\"{}\" xyz2=\"{}\" rate=\"{}\" lever=\"{}\"/>\n",
            b.name,
            ln(b.chassis),
            ln(b.link1),
            ln(b.link2),
            v3(&b.point1),
            v3(&b.point2),
            b.rate_nm_per_rad,
            b.lever_m
        ));
    }
    for t in &m.tires {
        o.push_str(&format!(
            "  <wb:tire link=\"{}\" radius=\"{}\" stiffness=\"{}\" damping=\"{}\"/>\n",
            ln(t.link),
            t.radius,
            t.stiffness,
            t.damping
        ));
    }
    for h in &m.hardpoints {
        o.push_str(&format!(
            "  <wb:hardpoint name=\"{}\" xyz=\"{}\"/>\n",
            h.name,
            v3(&h.point)
        ));
    }
    o.push_str("</robot>\n");
    o
}

/// The car's static position on level ground: chassis heave, pitch and roll, and each
/// corner's travel and tyre load.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CarStatics {
    /// Chassis heave of the CG from design (m, up), pitch (rad, ISO 8855: positive nose down)
    /// and roll (rad, positive left side up).
    pub heave_m: f64,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    /// Per corner (fl, fr, rl, rr): wheel travel from design relative to the chassis (m,
    /// bump positive), tyre load (N) and contact point (world, m).
    pub travel_m: [f64; 4],
    pub tire_load_n: [f64; 4],
    pub contact_m: [[f64; 3]; 4],
    /// Per corner, the point of the upright at the contact patch (the one a pad holds when
    /// the brakes are locked; world, m): the design contact point carried by the upright.
    pub pad_points_m: [[f64; 3]; 4],
    /// Total mass, kg, and its centre of gravity at the static position (world, m).
    pub mass_kg: f64,
    pub cg_m: [f64; 3],
}

/// One corner of the car for the statics: its template (a left corner) and where it goes.
struct Placed<'a> {
    pl: Placement<'a>,
    g: crate::linkage::Geometry,
    roles: crate::linkage::Roles,
    solver: crate::linkage::Solver,
    chassis: usize,
    spring: (LineElement, Curve, f64),
    tire: Tire,
    arb_point: Option<Vector3<f64>>,
    /// The wheel's upright and the template's design contact point (fixed on it).
    upright: usize,
    pad_point: Vector3<f64>,
}

/// Static equilibrium of the car on level ground, by a minimum of its potential (springs,
/// stops, tyres, anti-roll bars, gravity) over chassis heave, pitch and roll and the four
/// travels, each corner on its own Newton kinematics (the right ones mirrored). Newton's
/// method on the potential's gradient, both by central differences.
pub fn statics(
    spec: &CarSpec,
    front: &Mechanism,
    rear: &Mechanism,
    gravity: f64,
) -> Result<CarStatics, String> {
    statics_under(spec, front, rear, gravity, None)
}

/// A steady load on a kinematics-and-compliance rig: a longitudinal and a lateral
/// acceleration (m/s², ISO 8855) as d'Alembert forces −m·a on every mass, the contact patches
/// held in x and y by pads of `pad_stiffness` N/m where they stood unloaded.
#[derive(Debug, Clone, Copy)]
pub struct RigLoad {
    pub accel_mps2: [f64; 2],
    pub pad_stiffness: f64,
}

/// [`statics`] under a steady rig load: the chassis also free to move in x, y and yaw
/// against the pads, which hold a point of each upright at its patch: a longitudinal force
/// reaches the upright there (brakes locked, the rapier car's a_x < 0); the rapier car's
/// drive case (a_x > 0, the moment through the chassis) is not this.
pub fn statics_under(
    spec: &CarSpec,
    front: &Mechanism,
    rear: &Mechanism,
    gravity: f64,
    load: Option<RigLoad>,
) -> Result<CarStatics, String> {
    // The pads hold the patches' material points (on the uprights: the brakes are locked)
    // where they stood unloaded.
    let anchors = match load {
        Some(_) => Some(statics_under(spec, front, rear, gravity, None)?.pad_points_m),
        None => None,
    };
    let mut corners = Vec::new();
    for k in 0..4 {
        let pl = Placement::of(spec, front, rear, k)?;
        let m = pl.template;
        let tire = m.tire.clone().ok_or("a corner has no tyre")?;
        let eq = crate::linkage::equivalent(m, gravity)?;
        let co = m.coilover.as_ref().ok_or("a corner has no spring")?;
        let g = crate::linkage::Geometry::from_mechanism(m)?;
        let roles = crate::linkage::Roles::find(m, &g)?;
        let arb_point = pl.antiroll_hardpoint().and_then(|at| m.hardpoint(at));
        corners.push(Placed {
            solver: crate::linkage::Solver::new(g.clone()),
            g,
            roles,
            chassis: m.rig_chassis().ok_or("a corner has no rig chassis")?,
            spring: (
                co.line.clone(),
                eq.equilibrium.spring_curve.clone(),
                eq.equilibrium.spring_free_length_m,
            ),
            tire,
            arb_point,
            upright: m
                .parent_joint(m.tire.as_ref().ok_or("a corner has no tyre")?.link)
                .ok_or("a corner's wheel has no joint")?
                .parent,
            pad_point: {
                let t = m.tire.as_ref().ok_or("a corner has no tyre")?;
                let p0 = crate::linkage::Solver::new(crate::linkage::Geometry::from_mechanism(m)?)
                    .solve_travel(0.0)?;
                crate::linkage::contact_point(&p0.spindle, &p0.spin_axis, t.radius)
            },
            pl,
        });
    }
    let c0 = Vector3::new(0.0, 0.0, spec.cg_height_m);
    let mass: f64 = spec.chassis_mass_kg
        + corners
            .iter()
            .map(|c| {
                c.pl.template
                    .links
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != c.pl.template.root && *i != c.chassis)
                    .map(|(_, l)| l.mass)
                    .sum::<f64>()
            })
            .sum::<f64>();
    // Potential (J) at x = [heave, pitch, roll, s_fl, s_fr, s_rl, s_rr] and, under a rig
    // load, [x, y, yaw]; also the loads and contacts. The d'Alembert forces −m·a have the
    // potential m·a·r.
    type Out = ([f64; 4], [[f64; 3]; 4], Vector3<f64>, [[f64; 3]; 4]);
    let n = if load.is_some() { 10 } else { 7 };
    let field = load.map_or(Vector3::new(0.0, 0.0, gravity), |l| {
        Vector3::new(l.accel_mps2[0], l.accel_mps2[1], gravity)
    });
    let mut eval = |x: &[f64; 10], out: Option<&mut Out>| -> Result<f64, String> {
        let rot = Rotation3::from_euler_angles(x[2], x[1], x[9]);
        let to_world = |p: &Vector3<f64>| c0 + Vector3::new(x[7], x[8], x[0]) + rot * (p - c0);
        let mut v = spec.chassis_mass_kg * field.dot(&to_world(&c0));
        let mut moment = spec.chassis_mass_kg * to_world(&c0);
        let mut rise = [0.0; 4];
        let mut loads = [0.0; 4];
        let mut contacts = [[0.0; 3]; 4];
        let mut pads = [[0.0; 3]; 4];
        for (k, c) in corners.iter_mut().enumerate() {
            let p = c.solver.solve_travel(x[3 + k]).map_err(|e| {
                format!(
                    "corner {}: the search for the static position left the linkage: {e} (a spring too soft for its load?)",
                    CORNERS[k]
                )
            })?;
            let place = |q: &Vector3<f64>| c.pl.point(q);
            let at = |l: usize, q: &Vector3<f64>| {
                c.roles.motion(l, &c.g, &p).map_or(*q, |mo| mo.apply(q))
            };
            for (i, l) in c.pl.template.links.iter().enumerate() {
                if i == c.pl.template.root || i == c.chassis {
                    continue;
                }
                let r = to_world(&place(&at(i, &l.com)));
                v += l.mass * field.dot(&r);
                moment += l.mass * r;
            }
            let (line, curve, free) = &c.spring;
            let len = c.roles.line_length(&c.g, &p, line);
            v += curve.energy((free - len).max(0.0));
            for e in &c.pl.template.elements {
                let l0 = (e.line.point1 - e.line.point2).norm();
                v += e.energy(l0 - c.roles.line_length(&c.g, &p, &e.line));
            }
            let axis = rot * c.pl.vector(&p.spin_axis);
            let cp =
                crate::linkage::contact_point(&to_world(&place(&p.spindle)), &axis, c.tire.radius);
            let depth = (-cp.z).max(0.0);
            v += 0.5 * c.tire.stiffness * depth * depth;
            let pad = to_world(&place(&at(c.upright, &c.pad_point)));
            pads[k] = [pad.x, pad.y, pad.z];
            if let (Some(l), Some(a)) = (load, anchors) {
                let (dx, dy) = (pad.x - a[k][0], pad.y - a[k][1]);
                v += 0.5 * l.pad_stiffness * (dx * dx + dy * dy);
            }
            loads[k] = c.tire.stiffness * depth;
            contacts[k] = [cp.x, cp.y, cp.z];
            if let Some(q) = c.arb_point {
                rise[k] = at(c.roles.lower, &q).z - q.z;
            }
        }
        for (l, r, arb) in [(0, 1, &spec.front_antiroll), (2, 3, &spec.rear_antiroll)] {
            if let Some(a) = arb {
                let k = a.rate_nm_per_rad / (a.lever_m * a.lever_m);
                v += 0.5 * k * (rise[l] - rise[r]).powi(2);
            }
        }
        if let Some(o) = out {
            *o = (loads, contacts, moment, pads);
        }
        Ok(v)
    };
    let grad = |x: &[f64; 10],
                eval: &mut dyn FnMut(&[f64; 10]) -> Result<f64, String>|
     -> Result<[f64; 10], String> {
        let mut gr = [0.0; 10];
        for i in 0..n {
            let h = 1e-6;
            let (mut a, mut b) = (*x, *x);
            a[i] += h;
            b[i] -= h;
            gr[i] = (eval(&a)? - eval(&b)?) / (2.0 * h);
        }
        Ok(gr)
    };
    let mut x = [0.0; 10];
    let mut f = |x: &[f64; 10]| eval(x, None);
    for _ in 0..30 {
        let g0 = grad(&x, &mut f)?;
        if g0.iter().all(|v| v.abs() < 1e-7) {
            break;
        }
        let mut hess = nalgebra::DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            let h = 1e-5;
            let (mut a, mut b) = (x, x);
            a[j] += h;
            b[j] -= h;
            let (ga, gb) = (grad(&a, &mut f)?, grad(&b, &mut f)?);
            for i in 0..n {
                hess[(i, j)] = (ga[i] - gb[i]) / (2.0 * h);
            }
        }
        let hess = 0.5 * (&hess + hess.transpose());
        // The coordinate with the least stiffness names what holds nothing.
        let soft = (0..n)
            .min_by(|&a, &b| hess[(a, a)].abs().total_cmp(&hess[(b, b)].abs()))
            .unwrap_or(0);
        let what = match soft {
            0 => "heave".to_string(),
            1 => "pitch".into(),
            2 => "roll".into(),
            3..=6 => format!("corner {}'s wheel travel", CORNERS[soft - 3]),
            _ => "the rig's hold".into(),
        };
        let step = hess
            .clone()
            .lu()
            .solve(&(-nalgebra::DVector::<f64>::from_row_slice(&g0[..n])))
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                format!(
                    "the car's static position is singular: nothing holds {what} (stiffness {:.3e})",
                    hess[(soft, soft)]
                )
            })?;
        for i in 0..n {
            x[i] += step[i];
        }
    }
    let mut lc = ([0.0; 4], [[0.0; 3]; 4], Vector3::zeros(), [[0.0; 3]; 4]);
    eval(&x, Some(&mut lc))?;
    let cg = lc.2 / mass;
    Ok(CarStatics {
        heave_m: x[0],
        pitch_rad: x[1],
        roll_rad: x[2],
        travel_m: [x[3], x[4], x[5], x[6]],
        tire_load_n: lc.0,
        contact_m: lc.1,
        pad_points_m: lc.3,
        mass_kg: mass,
        cg_m: [cg.x, cg.y, cg.z],
    })
}
