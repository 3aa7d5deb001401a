//! A mechanism written back as one standard URDF with the `wb` extension.

use nalgebra::{Rotation3, Vector3};

use crate::model::mechanism::*;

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
        crate::model::urdf::WB_NS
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
    for b in &m.bushings {
        use crate::model::bushing::{Bushed, Direction};
        let (target, axis) = match b.at {
            Bushed::Joint(j) if m.joints[j].kind == JointKind::Revolute => {
                (m.joints[j].name.as_str(), String::new())
            }
            Bushed::Joint(j) => (
                m.joints[j].name.as_str(),
                format!(" axis=\"{}\"", v3(&b.axis)),
            ),
            Bushed::Loop(l) => (
                m.loops[l].name.as_str(),
                format!(" axis=\"{}\"", v3(&b.axis)),
            ),
        };
        let mut attrs = String::new();
        for d in Direction::ALL {
            if let Some(c) = &b.rates[d.index()] {
                attrs.push(' ');
                attrs.push_str(&curve_attr(c, d.name(), &format!("{}_table", d.name())));
            }
            let c = b.damping[d.index()];
            if c > 0.0 {
                attrs.push_str(&format!(" {}_damping=\"{c}\"", d.name()));
            }
        }
        o.push_str(&format!(
            "  <wb:bushing name=\"{}\" joint=\"{target}\" xyz=\"{}\"{axis}{attrs}/>\n",
            b.name,
            v3(&b.point)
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
