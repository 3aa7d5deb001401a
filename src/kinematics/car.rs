//! The car's static position (a minimum of its potential over chassis heave, pitch, roll and
//! the four travels, each corner on its own Newton kinematics) and its assembly from corners
//! at their own static positions.

use nalgebra::Vector3;

use crate::kinematics::linkage::{contact_point, Geometry, Pose, Roles, Solver};
use crate::kinematics::statics;
use crate::model::car::{CarSpec, CornerAtRest, Placement, CORNERS};
use crate::model::mechanism::*;

/// Read a car file and the corners it names, and assemble the car.
pub fn load(path: &std::path::Path) -> Result<Mechanism, crate::error::Error> {
    use crate::error::{Error, Location};
    let (spec, front, rear) = crate::model::car::read(path)?;
    assemble(&spec, &front, &rear).map_err(|m| Error::input(Location::file(path), m))
}

/// Assemble a car from its front and rear left corners, each corner's main spring given the
/// free length that puts it at its own static position on its rig (standard gravity).
pub fn assemble(spec: &CarSpec, front: &Mechanism, rear: &Mechanism) -> Result<Mechanism, String> {
    let rest = |m: &Mechanism| -> Result<CornerAtRest, String> {
        let name = || m.name.clone();
        let at =
            statics::solve(m, crate::model::params::G).map_err(|e| format!("{}: {e}", name()))?;
        let co = m
            .coilover
            .as_ref()
            .ok_or_else(|| format!("{}: the corner has no spring", name()))?;
        let g = Geometry::from_mechanism(m).map_err(|e| format!("{}: {e}", name()))?;
        let roles = Roles::find(m, &g).map_err(|e| format!("{}: {e}", name()))?;
        Ok(CornerAtRest {
            damper_ns_per_m: match co.rate {
                Rate::AtSpring { damping, .. } => damping,
                Rate::AtWheel { damping, .. } => damping / at.design_motion_ratio.powi(2),
            },
            spring_curve: at.spring_curve,
            spring_free_length_m: at.spring_free_length_m,
            lower_arm: roles.lower,
        })
    };
    crate::model::car::assemble(spec, front, rear, &[rest(front)?, rest(rear)?])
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
    g: Geometry,
    roles: Roles,
    solver: Solver,
    /// The travels solved so far and their poses: the gradient's and the Hessian's
    /// differences move one coordinate at a time, so a corner sees few distinct travels.
    solved: Vec<(f64, Pose)>,
    chassis: usize,
    spring: (LineElement, Curve, f64),
    tire: Tire,
    arb_point: Option<Vector3<f64>>,
    /// The wheel's upright and the template's design contact point (fixed on it).
    upright: usize,
    pad_point: Vector3<f64>,
}

impl Placed<'_> {
    /// The linkage at a wheel travel (m), solved once per distinct travel: the last
    /// [`SOLVED`] travels are kept.
    fn pose(&mut self, travel: f64) -> Result<Pose, String> {
        if let Some((_, p)) = self.solved.iter().find(|(t, _)| *t == travel) {
            return Ok(p.clone());
        }
        let p = self.solver.solve_travel(travel)?;
        if self.solved.len() == SOLVED {
            self.solved.remove(0);
        }
        self.solved.push((travel, p.clone()));
        Ok(p)
    }
}

/// How many solved travels a corner keeps: more than the distinct travels of one Newton
/// iteration (the point, ± the gradient's step, ± the Hessian's, and their sums).
const SOLVED: usize = 16;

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
        let eq = statics::solve(m, gravity)?;
        let co = m.coilover.as_ref().ok_or("a corner has no spring")?;
        let g = Geometry::from_mechanism(m)?;
        let roles = Roles::find(m, &g)?;
        let arb_point = pl.antiroll_hardpoint().and_then(|at| m.hardpoint(at));
        let upright = m
            .parent_joint(tire.link)
            .ok_or("a corner's wheel has no joint")?
            .parent;
        let p0 = Solver::new(g.clone()).solve_travel(0.0)?;
        let pad_point = contact_point(&p0.spindle, &p0.spin_axis, tire.radius);
        corners.push(Placed {
            solver: Solver::new(g.clone()),
            solved: Vec::new(),
            g,
            roles,
            chassis: m.rig_chassis().ok_or("a corner has no rig chassis")?,
            spring: (
                co.line.clone(),
                eq.spring_curve.clone(),
                eq.spring_free_length_m,
            ),
            tire,
            arb_point,
            upright,
            pad_point,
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
        let rot = crate::model::car::attitude(x[2], x[1], x[9]);
        let to_world = |p: &Vector3<f64>| c0 + Vector3::new(x[7], x[8], x[0]) + rot * (p - c0);
        let mut v = spec.chassis_mass_kg * field.dot(&to_world(&c0));
        let mut moment = spec.chassis_mass_kg * to_world(&c0);
        let mut rise = [0.0; 4];
        let mut loads = [0.0; 4];
        let mut contacts = [[0.0; 3]; 4];
        let mut pads = [[0.0; 3]; 4];
        for (k, c) in corners.iter_mut().enumerate() {
            let p = c.pose(x[3 + k]).map_err(|e| {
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
            // Bushings, on the rigid linkage: the arms' swing twists their pivots' rubber.
            for b in &c.pl.template.bushings {
                let mo = |l: usize| {
                    c.roles
                        .motion(l, &c.g, &p)
                        .map_or((nalgebra::Rotation3::identity(), Vector3::zeros()), |m| {
                            (m.rot, m.trans)
                        })
                };
                let (m1, m2) = (mo(b.link1), mo(b.link2));
                v += b.energy(&b.deflection((&m1.0, &m1.1), (&m2.0, &m2.1)));
            }
            let axis = rot * c.pl.vector(&p.spin_axis);
            let cp = contact_point(&to_world(&place(&p.spindle)), &axis, c.tire.radius);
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
            let h = super::step::CAR_GRADIENT;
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
            let h = super::step::CAR_HESSIAN;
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
    // The car is its own mirror (the right corners are the left ones mirrored, the CG on the
    // centreline): under a load without a lateral part it rests on its mirror plane, and
    // what the search leaves off it (roll ~1e-11 rad, left and right travels ~3e-11 m apart)
    // is the differences' rounding. Put on the plane, a symmetric run starts symmetric.
    if load.is_none_or(|l| l.accel_mps2[1] == 0.0) {
        (x[2], x[8], x[9]) = (0.0, 0.0, 0.0);
        for (l, r) in [(3, 4), (5, 6)] {
            let mean = 0.5 * (x[l] + x[r]);
            (x[l], x[r]) = (mean, mean);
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

/// The static position of a car on bushed corners (an assembled car, [`assemble`]): the car
/// standing on its tyres on level ground, every link a body of its own and every bushing
/// deflected under its load ([`super::compliance::Rig::on_ground`]). Beside it, every link's
/// motion from design.
pub fn statics_with_bushings(
    car: &Mechanism,
    gravity: f64,
) -> Result<(CarStatics, Vec<super::linkage::Motion>), String> {
    use super::compliance::{Pad, Rig, TyreLoad};
    let mut rig = Rig::on_ground(car, gravity)?;
    let loads: Vec<TyreLoad> = car
        .tires
        .iter()
        .map(|t| {
            TyreLoad::pad(Pad::Tyre {
                ground_z_m: 0.0,
                stiffness: t.stiffness,
            })
        })
        .collect();
    let s = rig
        .solve(&loads)
        .map_err(|e| format!("the car's static position with its bushings: {e}"))?;
    let chassis = car.free_chassis().ok_or("the car has no free chassis")?;
    let mc = s.motions[chassis];
    let c0 = car.links[chassis].frame_origin;
    let (roll, pitch, _) = mc.rot.euler_angles();
    let (wheels, design) = (rig.wheels(&s), rig.design_wheels());
    let mut st = CarStatics {
        heave_m: mc.apply(&c0).z - c0.z,
        pitch_rad: pitch,
        roll_rad: roll,
        travel_m: [0.0; 4],
        tire_load_n: [0.0; 4],
        contact_m: [[0.0; 3]; 4],
        pad_points_m: [[0.0; 3]; 4],
        mass_kg: car.moving_mass(),
        cg_m: [0.0; 3],
    };
    for (k, t) in car.tires.iter().enumerate().take(4) {
        let local = mc.rot.inverse() * (wheels[k].centre - mc.apply(&c0));
        st.travel_m[k] = local.z - (design[k].centre - c0).z;
        st.tire_load_n[k] = s.pad_n[k];
        let c = wheels[k].contact;
        st.contact_m[k] = [c.x, c.y, c.z];
        let up = car.parent_joint(t.link).map_or(t.link, |j| j.parent);
        let p = s.motions[up].apply(&design[k].contact);
        st.pad_points_m[k] = [p.x, p.y, p.z];
    }
    let cg: Vector3<f64> = car
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| s.motions[i].apply(&l.com) * l.mass)
        .sum::<Vector3<f64>>()
        / st.mass_kg;
    st.cg_m = [cg.x, cg.y, cg.z];
    Ok((st, s.motions))
}

/// The car a car file describes, assembled ([`assemble`]); errors name the file.
pub fn assemble_file(path: &std::path::Path) -> Result<Mechanism, crate::Error> {
    let (spec, front, rear) = crate::model::car::read(path)?;
    assemble(&spec, &front, &rear)
        .map_err(|e| crate::Error::input(crate::error::Location::file(path), e))
}
