//! Hardpoints moved in a URDF's text: only the attributes that place a moved point change,
//! every other byte stays as written.
//!
//! A joint at a moved point carries its child's frame with it (the joint's `<origin>` in its
//! parent's frame), and the child's own joints, inertial, visual and collision origins are
//! shifted back so that nothing else moves in the world; the tyre's link alone rides with its
//! spindle. A revolute joint whose pivot hardpoints move gets the new pivot line as its
//! `<axis>`. Extension elements (`wb:loop`, `wb:hardpoint`, force-element ends) at a moved
//! point get the new point.

use nalgebra::Vector3;
use roxmltree::{Document, Node};

use super::mechanism::{HardpointId, JointKind, Mechanism};

/// Points closer than this are the same point, m (as the URDF reader takes them).
const SAME_M: f64 = 1e-6;
/// A hardpoint this close to a revolute joint's line lies on its axis, m (the reader's test).
const ON_AXIS_M: f64 = 1e-4;

/// The URDF text with the hardpoints in `moves` at their new places (world frame at design,
/// m). `m` is the mechanism read from `text`. An error names what cannot be moved.
pub fn move_hardpoints(
    text: &str,
    m: &Mechanism,
    moves: &[(HardpointId, Vector3<f64>)],
) -> Result<String, String> {
    let moved: Vec<(HardpointId, Vector3<f64>, Vector3<f64>)> = moves
        .iter()
        .map(|&(h, new)| {
            m.hardpoint_at(h)
                .map(|old| (h, old, new))
                .ok_or_else(|| format!("the URDF has no hardpoint {h}"))
        })
        .collect::<Result<_, String>>()?;
    let new_place = |p: &Vector3<f64>| {
        moved
            .iter()
            .find(|(_, old, _)| (old - p).norm() <= SAME_M)
            .map(|(_, _, new)| *new)
    };
    // The file's joints and links (the rig the loader adds under a corner is not in it).
    let (links, joints) = m.written();
    // How far each link's frame moves: with the joint at its origin.
    let mut frame = vec![Vector3::zeros(); m.links.len()];
    for j in joints {
        if let Some(new) = new_place(&j.point) {
            frame[j.child] = new - j.point;
        }
    }
    let tyre_link = m.tire.as_ref().map(|t| t.link);
    let doc = Document::parse(text).map_err(|e| format!("malformed XML: {e}"))?;
    let robot = doc.root_element();
    let named = |tag: &str, name: &str| {
        robot
            .children()
            .find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    };
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for j in joints {
        let node =
            named("joint", &j.name).ok_or_else(|| format!("no <joint name=\"{}\">", j.name))?;
        let shift = m.links[j.parent].frame_rot.inverse() * (frame[j.child] - frame[j.parent]);
        shift_xyz(&mut edits, child(node, "origin"), &shift, &j.name)?;
        if j.kind == JointKind::Revolute {
            if let Some(axis) = new_axis(m, j, &frame, &new_place)? {
                let local = m.links[j.child].frame_rot.inverse() * axis;
                let a = child(node, "axis").and_then(|n| n.attribute_node("xyz"));
                let a = a.ok_or_else(|| {
                    format!("<joint name=\"{}\"> has no <axis xyz> to turn", j.name)
                })?;
                edits.push((a.range_value(), triple(&local, 1e-12)));
            }
        }
    }
    for (i, l) in links.iter().enumerate() {
        let stay = if Some(i) == tyre_link {
            Vector3::zeros()
        } else {
            -frame[i]
        };
        if stay == Vector3::zeros() {
            continue;
        }
        let shift = l.frame_rot.inverse() * stay;
        let node =
            named("link", &l.name).ok_or_else(|| format!("no <link name=\"{}\">", l.name))?;
        for part in node.children().filter(|n| {
            ["inertial", "visual", "collision"]
                .iter()
                .any(|t| n.has_tag_name(*t))
        }) {
            shift_xyz(&mut edits, child(part, "origin"), &shift, &l.name)?;
        }
    }
    for n in doc
        .descendants()
        .filter(|n| n.tag_name().namespace() == Some(super::urdf::WB_NS))
    {
        for a in n.attributes() {
            if !a.name().starts_with("xyz") {
                continue;
            }
            if let Some(new) = parse3(a.value()).and_then(|p| new_place(&p)) {
                edits.push((a.range_value(), triple(&new, 1e-9)));
            }
        }
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    Ok(out)
}

/// The new unit axis of a revolute joint whose pivot hardpoints moved (`None` when none did):
/// the line through its pivots' new places, pointing as before.
fn new_axis(
    m: &Mechanism,
    j: &crate::model::mechanism::Joint,
    frame: &[Vector3<f64>],
    new_place: &dyn Fn(&Vector3<f64>) -> Option<Vector3<f64>>,
) -> Result<Option<Vector3<f64>>, String> {
    // The pivot hardpoints on its line other than the one at the joint's point.
    let others: Vec<Vector3<f64>> = m
        .hardpoints
        .iter()
        .map(|h| h.point)
        .filter(|p| (p - j.point).cross(&j.axis).norm() <= ON_AXIS_M)
        .filter(|p| (p - j.point).norm() > SAME_M)
        .collect();
    let origin = j.point + frame[j.child];
    let news: Vec<Vector3<f64>> = others.iter().map(|p| new_place(p).unwrap_or(*p)).collect();
    if !others.iter().any(|p| new_place(p).is_some()) && frame[j.child] == Vector3::zeros() {
        return Ok(None);
    }
    let Some(far) = news
        .iter()
        .max_by(|a, b| (*a - origin).norm().total_cmp(&(*b - origin).norm()))
        .copied()
    else {
        // Only the joint's own point lies on its axis: it moves, the axis keeps its direction.
        return Ok(None);
    };
    if (far - origin).norm() < 1e-3 {
        return Err(format!(
            "<joint name=\"{}\">: its pivots would come within 1 mm of each other",
            j.name
        ));
    }
    let mut axis = (far - origin).normalize();
    if axis.dot(&j.axis) < 0.0 {
        axis = -axis;
    }
    if let Some(p) = news
        .iter()
        .find(|p| (*p - origin).cross(&axis).norm() > ON_AXIS_M)
    {
        return Err(format!(
            "<joint name=\"{}\">: its pivots would no longer lie on one line ({:.4?} is off it)",
            j.name,
            p.as_slice()
        ));
    }
    Ok(Some(axis))
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(tag))
}

/// Add `shift` (m, in the element's frame) to an `<origin xyz>`.
fn shift_xyz(
    edits: &mut Vec<(std::ops::Range<usize>, String)>,
    origin: Option<Node>,
    shift: &Vector3<f64>,
    owner: &str,
) -> Result<(), String> {
    if shift.norm() < 1e-12 {
        return Ok(());
    }
    let a = origin
        .and_then(|o| o.attribute_node("xyz"))
        .ok_or_else(|| {
            format!("\"{owner}\" has an element without <origin xyz> that would have to move")
        })?;
    let old = parse3(a.value()).ok_or_else(|| format!("\"{owner}\": unreadable xyz"))?;
    edits.push((a.range_value(), triple(&(old + shift), 1e-9)));
    Ok(())
}

fn parse3(s: &str) -> Option<Vector3<f64>> {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| x.parse().ok())
        .collect::<Option<_>>()?;
    (v.len() == 3).then(|| Vector3::new(v[0], v[1], v[2]))
}

/// Three numbers rounded to `quantum`, written shortest.
fn triple(v: &Vector3<f64>, quantum: f64) -> String {
    v.iter()
        .map(|x| {
            let r = (x / quantum).round() * quantum;
            let r = if r.abs() < quantum / 2.0 { 0.0 } else { r };
            // Printing the rounded value divided back out keeps it short (0.35, not
            // 0.35000000000000003).
            let digits = (-quantum.log10()).round() as usize;
            let s = format!("{r:.digits$}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" {
                "0".to_string()
            } else {
                s.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The URDF text with the bushings' rates and damping written in where they differ from those
/// of `m` (the mechanism read from `text`): a direction's `radial="…"` or `radial_table="…"`
/// and its `radial_damping="…"`, each number written so that it reads back exactly; every
/// other byte stays as written. A bushing is found by the name the reader gives it.
pub fn set_bushing_rates(
    text: &str,
    m: &Mechanism,
    bushings: &[super::bushing::Bushing],
) -> Result<String, String> {
    use super::bushing::Direction;
    use super::curve::Curve;
    let doc = Document::parse(text).map_err(|e| format!("malformed XML: {e}"))?;
    // The <wb:bushing> elements by the reader's names: its own, or `<joint>_bushing`,
    // `<joint>_bushing2` … in the file's order.
    let mut per_joint: Vec<(String, usize)> = Vec::new();
    let mut nodes: Vec<(String, Node)> = Vec::new();
    for n in doc.descendants().filter(|n| {
        n.tag_name().namespace() == Some(super::urdf::WB_NS) && n.tag_name().name() == "bushing"
    }) {
        let joint = n.attribute("joint").unwrap_or_default().to_string();
        let k = match per_joint.iter_mut().find(|(j, _)| *j == joint) {
            Some((_, k)) => {
                *k += 1;
                *k - 1
            }
            None => {
                per_joint.push((joint.clone(), 1));
                0
            }
        };
        let name = match n.attribute("name") {
            Some(s) if !s.is_empty() => s.to_string(),
            _ if k == 0 => format!("{joint}_bushing"),
            _ => format!("{joint}_bushing{}", k + 1),
        };
        nodes.push((name, n));
    }
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for b in bushings {
        let old = m
            .bushings
            .iter()
            .find(|o| o.name == b.name)
            .ok_or_else(|| format!("no bushing '{}'", b.name))?;
        let node = nodes
            .iter()
            .find(|(n, _)| *n == b.name)
            .map(|(_, n)| *n)
            .ok_or_else(|| format!("no <wb:bushing> for '{}'", b.name))?;
        let attr = |k: &str| {
            node.attribute_node(k)
                .map(|a| a.range_value())
                .ok_or_else(|| format!("<wb:bushing name=\"{}\"> has no {k} to change", b.name))
        };
        for d in Direction::ALL {
            let i = d.index();
            if old.rates[i] != b.rates[i] {
                match &b.rates[i] {
                    Some(Curve::Rate(k)) => edits.push((attr(d.name())?, format!("{k}"))),
                    Some(Curve::Table(t)) => {
                        let pts: Vec<String> = t.iter().map(|(x, f)| format!("{x} {f}")).collect();
                        edits.push((attr(&format!("{}_table", d.name()))?, pts.join(", ")));
                    }
                    None => {
                        return Err(format!(
                            "bushing '{}': its {} direction cannot be made free here",
                            b.name,
                            d.name()
                        ))
                    }
                }
            }
            if old.damping[i] != b.damping[i] {
                let k = format!("{}_damping", d.name());
                edits.push((attr(&k)?, format!("{}", b.damping[i])));
            }
        }
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    Ok(out)
}
