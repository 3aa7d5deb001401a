//! The car as one mechanism from its corners: links, joints, loops and elements placed and
//! mirrored, the main springs carried with the free lengths of their corners' static positions.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{mirror, CarSpec, CornerAtRest, Placement, CORNERS};
use crate::model::mechanism::*;

/// Assemble a car from its front and rear left corners, each with what its kinematics gives
/// ([`CornerAtRest`], front then rear; `kinematics::car::assemble` finds them).
pub fn assemble(
    spec: &CarSpec,
    front: &Mechanism,
    rear: &Mechanism,
    at_rest: &[CornerAtRest; 2],
) -> Result<Mechanism, String> {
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
        bushings: Vec::new(),
        rack: None,
        root: 0,
        loader_rig: false,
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
        let rest = &at_rest[k / 2];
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
        let mut joint_map = vec![usize::MAX; corner.joints.len()];
        for (ji, j) in corner.joints.iter().enumerate() {
            if j.child == chassis {
                continue;
            }
            joint_map[ji] = car.joints.len();
            // A rack slides when the car steers with it (the front's), else it is locked.
            let locked = corner.rack == Some(ji) && !(k < 2 && spec.steering.is_some());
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
        let loop_base = car.loops.len();
        for l in &corner.loops {
            car.loops.push(LoopClosure {
                name: format!("{prefix}_{}", l.name),
                link1: map[l.link1],
                link2: map[l.link2],
                point: place(&l.point),
            });
        }
        for b in &corner.bushings {
            use crate::model::bushing::{Bushed, Bushing};
            car.bushings.push(Bushing {
                name: format!("{prefix}_{}", b.name),
                at: match b.at {
                    Bushed::Joint(j) => Bushed::Joint(joint_map[j]),
                    Bushed::Loop(l) => Bushed::Loop(loop_base + l),
                },
                link1: map[b.link1],
                link2: map[b.link2],
                point: place(&b.point),
                axis: if flip { mirror(&b.axis) } else { b.axis },
                ..b.clone()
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
                curve: rest.spring_curve.clone(),
                design_deflection: rest.spring_free_length_m - l0,
            },
        });
        if rest.damper_ns_per_m > 0.0 {
            car.elements.push(Element {
                line: line(&co.line, &format!("{name}_damper")),
                kind: ElementKind::Damper {
                    bump: Curve::Rate(rest.damper_ns_per_m),
                    rebound: Curve::Rate(rest.damper_ns_per_m),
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
        let point = match pl.antiroll_hardpoint() {
            Some(at) => Some(corner.hardpoint(at).map(|p| place(&p)).ok_or_else(|| {
                format!("{prefix}: the anti-roll bar's drop link meets hardpoint {at}, which the corner does not have")
            })?),
            None => None,
        };
        lower_arms.push((map[rest.lower_arm], point));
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
