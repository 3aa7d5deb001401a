//! The kinematics-and-compliance rig (`wishbone kc`): a corner, or a whole car with its chassis
//! held, on wheel pads ([`crate::kinematics::compliance`]). Its kinematic curves over wheel
//! travel (the pads raised and lowered, the linkage and its bushings in equilibrium under the
//! static load) beside the rigid linkage's, and its compliance gradients: small loads at each
//! contact patch, by central differences of the equilibrium, held against the linear
//! elastokinematics of the tangent stiffness (the second formulation).
//!
//! Conventions (ISO 8855 and SAE J670): x forward, y left, z up; loads on the tyre from the
//! road. Steer δ turns the wheel's heading to the left (positive about z, seen from above);
//! toe is positive toe-in (a left wheel toe-in steers right); camber positive with the wheel's
//! top leaning outboard; recession positive rearward. A lateral force is along +y (left: for a
//! left wheel outboard, for a right wheel inboard, as on every wheel of a car turning left); a
//! braking force acts rearward at the contact patch with the brake holding the wheel; a
//! traction force forward at the wheel centre (an inboard drive shaft); an aligning moment
//! about +z at the patch.

use nalgebra::Vector3;
use serde::Serialize;

use crate::kinematics::compliance::{Pad, Rig, Solution, TyreLoad, Wheel};
use crate::kinematics::linkage::{camber_deg, toe_deg, Construction};
use crate::model::mechanism::Mechanism;

/// The K&C rig's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Wheel travel range of the kinematic sweep, m from the static position (bump +).
    pub travel_m: (f64, f64),
    /// Points of the kinematic sweep (and of a car's roll sweep).
    pub points: usize,
    /// Travels at which the compliance gradients are taken again, over the same range.
    pub compliance_points: usize,
    /// The small loads of the central differences: force (N) and moment (N·m).
    pub force_n: f64,
    pub moment_nm: f64,
    /// Body roll range of a car's roll sweep, rad (either way).
    pub roll_rad: f64,
    /// Whether the linkage carries its static load (gravity, its springs, the tyres' loads on
    /// the pads); without it the rig holds the design position and only the test loads act
    /// (the bushings' compliance alone, with no preload's geometric stiffness).
    pub loaded: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            travel_m: (-0.08, 0.08),
            points: 33,
            compliance_points: 9,
            force_n: 500.0,
            moment_nm: 50.0,
            roll_rad: 3f64.to_radians(),
            loaded: true,
        }
    }
}

/// A wheel's attitude and position on the rig, in its own side's sense.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct WheelState {
    /// Wheel-centre travel from the static position, m (bump +).
    pub travel_m: f64,
    pub steer_deg: f64,
    pub toe_deg: f64,
    pub camber_deg: f64,
    /// Wheel centre's x and y change from static, m (x forward, y left).
    pub dx_m: f64,
    pub dy_m: f64,
    /// Contact point's y change from static, m.
    pub contact_dy_m: f64,
    /// The pad's vertical force, N (up).
    pub pad_n: f64,
}

/// A wheel's steer (deg, ISO 8855: its heading turned left), toe (toe-in +) and camber (top
/// outboard +) from its outboard spin axis; `right` for a wheel on the car's right.
pub fn angles(axis: &Vector3<f64>, right: bool) -> (f64, f64, f64) {
    let own = if right {
        Vector3::new(axis.x, -axis.y, axis.z)
    } else {
        *axis
    };
    let toe = toe_deg(&own);
    let steer = if right { toe } else { -toe };
    (steer, toe, camber_deg(&own))
}

/// The compliance gradients of one wheel at one state (per kN or kN·m of load; see the
/// module's conventions).
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct Gradients {
    /// Wheel-centre travel from static, m, where they were taken.
    pub travel_m: f64,
    pub lateral_steer_deg_per_kn: f64,
    pub lateral_toe_deg_per_kn: f64,
    pub lateral_camber_deg_per_kn: f64,
    /// Lateral force over the contact point's lateral displacement, N/mm (infinite for a
    /// rigid linkage).
    pub lateral_stiffness_n_per_mm: f64,
    pub braking_steer_deg_per_kn: f64,
    pub braking_toe_deg_per_kn: f64,
    pub braking_camber_deg_per_kn: f64,
    /// Wheel centre's rearward displacement per kN of braking, mm/kN.
    pub braking_recession_mm_per_kn: f64,
    pub traction_steer_deg_per_kn: f64,
    pub traction_toe_deg_per_kn: f64,
    /// Wheel centre's forward displacement per kN of traction, mm/kN.
    pub traction_compliance_mm_per_kn: f64,
    pub aligning_steer_deg_per_knm: f64,
    pub aligning_toe_deg_per_knm: f64,
    pub aligning_camber_deg_per_knm: f64,
}

impl Gradients {
    /// The gradient a name of [`Gradients::named`] gives.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.named()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
    }

    /// Every gradient's name, in [`Gradients::named`]'s order.
    pub fn names() -> [&'static str; 14] {
        Gradients::default().named().map(|(n, _)| n)
    }

    /// Every gradient with its name, in this order (the CSV's and the table's).
    pub fn named(&self) -> [(&'static str, f64); 14] {
        [
            ("lateral_steer_deg_per_kn", self.lateral_steer_deg_per_kn),
            ("lateral_toe_deg_per_kn", self.lateral_toe_deg_per_kn),
            ("lateral_camber_deg_per_kn", self.lateral_camber_deg_per_kn),
            (
                "lateral_stiffness_n_per_mm",
                self.lateral_stiffness_n_per_mm,
            ),
            ("braking_steer_deg_per_kn", self.braking_steer_deg_per_kn),
            ("braking_toe_deg_per_kn", self.braking_toe_deg_per_kn),
            ("braking_camber_deg_per_kn", self.braking_camber_deg_per_kn),
            (
                "braking_recession_mm_per_kn",
                self.braking_recession_mm_per_kn,
            ),
            ("traction_steer_deg_per_kn", self.traction_steer_deg_per_kn),
            ("traction_toe_deg_per_kn", self.traction_toe_deg_per_kn),
            (
                "traction_compliance_mm_per_kn",
                self.traction_compliance_mm_per_kn,
            ),
            (
                "aligning_steer_deg_per_knm",
                self.aligning_steer_deg_per_knm,
            ),
            ("aligning_toe_deg_per_knm", self.aligning_toe_deg_per_knm),
            (
                "aligning_camber_deg_per_knm",
                self.aligning_camber_deg_per_knm,
            ),
        ]
    }
}

/// One wheel's K&C.
#[derive(Debug, Clone, Serialize)]
pub struct WheelKc {
    /// `corner`, or the car's `fl`, `fr`, `rl`, `rr`.
    pub name: String,
    pub right: bool,
    /// Static load on the pad, N, and the wheel's static attitude (deg).
    pub static_load_n: f64,
    pub static_toe_deg: f64,
    pub static_camber_deg: f64,
    /// Kinematic gradients at static: bump steer and camber per metre of wheel travel, and the
    /// wheel rate at the pad (N/m; a car's axle in bounce: its bars idle).
    pub bump_steer_deg_per_m: f64,
    pub bump_toe_deg_per_m: f64,
    pub bump_camber_deg_per_m: f64,
    pub wheel_rate_n_per_m: f64,
    /// The same of the rigid linkage (every bushing taken out), deg/m.
    pub rigid_bump_toe_deg_per_m: f64,
    pub rigid_bump_camber_deg_per_m: f64,
    /// Compliance at static: the nonlinear statics and the linear elastokinematics.
    pub compliance: Gradients,
    pub linear: Gradients,
    /// The kinematic sweep (with bushings, under the load the pads carry), and the rigid
    /// linkage's toe and camber at the same travels.
    pub sweep: Vec<WheelState>,
    pub rigid_sweep: Vec<WheelState>,
    /// The compliance gradients along the travel.
    pub compliance_sweep: Vec<Gradients>,
}

/// A car's axle in roll (opposite wheel travel, the chassis held).
#[derive(Debug, Clone, Serialize)]
pub struct AxleKc {
    pub name: String,
    /// Track at static, m.
    pub track_m: f64,
    /// Ride rate per wheel in bounce (both wheels up), N/mm; roll stiffness with the bars,
    /// N·m/deg of body roll.
    pub ride_rate_n_per_mm: f64,
    pub roll_stiffness_nm_per_deg: f64,
    /// Steer and camber (relative to the ground) per degree of body roll, left then right
    /// wheel; roll positive left side up (ISO 8855).
    pub roll_steer_deg_per_deg: [f64; 2],
    pub roll_camber_deg_per_deg: [f64; 2],
    /// The sweep: body roll (rad) and the roll centre (y, z, m) the construction lines give,
    /// and each wheel's steer (deg).
    pub roll_sweep: Vec<RollPoint>,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct RollPoint {
    pub roll_deg: f64,
    pub roll_centre_y_m: Option<f64>,
    pub roll_centre_z_m: Option<f64>,
    pub left_steer_deg: f64,
    pub right_steer_deg: f64,
    pub left_camber_ground_deg: f64,
    pub right_camber_ground_deg: f64,
    pub roll_moment_nm: f64,
}

/// A K&C report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub name: String,
    /// `corner` or `car`.
    pub kind: String,
    pub bushings: usize,
    pub wheels: Vec<WheelKc>,
    pub axles: Vec<AxleKc>,
    /// Rig equilibria solved, and the wall time they took, s.
    pub solves: usize,
    pub seconds: f64,
}

/// What a mechanism on the rig is: its rig, the static pads, each wheel's side and name.
struct Setup {
    rig: Rig,
    /// The rigid linkage's rig (bushings taken out), for the kinematic comparison.
    rigid: Rig,
    base: Vec<TyreLoad>,
    names: Vec<String>,
    right: Vec<bool>,
    static_sol: Solution,
    static_wheels: Vec<Wheel>,
    solves: usize,
}

impl Setup {
    fn solve(&mut self, loads: &[TyreLoad]) -> Result<Solution, String> {
        self.solves += 1;
        self.rig.solve(loads)
    }

    fn state(&self, s: &Solution, k: usize, w0: &Wheel) -> WheelState {
        wheel_state(&self.rig, self.right[k], s, k, w0)
    }

    /// The pads holding every contact point where it is in `s`.
    fn held_at(&self, s: &Solution) -> Vec<TyreLoad> {
        let (now, design) = (self.rig.wheels(s), self.rig.design_wheels());
        now.iter()
            .zip(&design)
            .map(|(w, d)| TyreLoad::pad(Pad::Height(w.contact.z - d.contact.z)))
            .collect()
    }
}

/// Wheel `k`'s state in a solution of `rig`, from its static state `w0`.
fn wheel_state(rig: &Rig, right: bool, s: &Solution, k: usize, w0: &Wheel) -> WheelState {
    let w = rig.wheels(s)[k];
    let (steer, toe, camber) = angles(&w.axis, right);
    WheelState {
        travel_m: w.centre.z - w0.centre.z,
        steer_deg: steer,
        toe_deg: toe,
        camber_deg: camber,
        dx_m: w.centre.x - w0.centre.x,
        dy_m: w.centre.y - w0.centre.y,
        contact_dy_m: w.contact.y - w0.contact.y,
        pad_n: s.pad_n[k],
    }
}

/// A mechanism set on the rig at its static load: a corner with its tyre carrying the whole
/// weight (the chassis held), a car with each tyre carrying its share (from the car standing on
/// its tyres).
fn setup(m: &Mechanism, gravity: f64, loaded: bool) -> Result<Setup, String> {
    let car = m.free_chassis().is_some();
    let (names, right): (Vec<String>, Vec<bool>) = if car {
        m.tires
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let name = crate::model::car::CORNERS
                    .get(k)
                    .map_or_else(|| format!("wheel{k}"), |c| c.to_string());
                (name, m.links[t.link].frame_origin.y < 0.0)
            })
            .unzip()
    } else {
        (vec!["corner".into()], vec![false])
    };
    let (main, loads, gravity) = if !loaded {
        (None, Vec::new(), 0.0)
    } else if car {
        let mut ground = Rig::on_ground(m, gravity)?;
        let s = ground.solve(
            &m.tires
                .iter()
                .map(|t| {
                    TyreLoad::pad(Pad::Tyre {
                        ground_z_m: 0.0,
                        stiffness: t.stiffness,
                    })
                })
                .collect::<Vec<_>>(),
        )?;
        (None, s.pad_n, gravity)
    } else {
        let eq = crate::kinematics::statics::solve(m, gravity)?;
        (
            Some((eq.spring_curve.clone(), eq.spring_free_length_m)),
            vec![eq.tire_load_n],
            gravity,
        )
    };
    let mut rig = Rig::new(m, gravity, main.clone(), 0.0)?;
    let mut rigid_m = m.clone();
    rigid_m.bushings.clear();
    let rigid = Rig::new(&rigid_m, gravity, main, 0.0)?;
    let static_pads: Vec<TyreLoad> = if loaded {
        loads.iter().map(|&f| TyreLoad::pad(Pad::Load(f))).collect()
    } else {
        m.tires
            .iter()
            .map(|_| TyreLoad::pad(Pad::Height(0.0)))
            .collect()
    };
    let static_sol = rig.solve(&static_pads)?;
    let static_wheels = rig.wheels(&static_sol);
    let mut st = Setup {
        rig,
        rigid,
        base: Vec::new(),
        names,
        right,
        static_sol,
        static_wheels,
        solves: 1,
    };
    st.base = st.held_at(&st.static_sol.clone());
    Ok(st)
}

/// The gradients at the state the pads `base` hold (its solution `s0`) for wheel `k`.
fn gradients(
    st: &mut Setup,
    base: &[TyreLoad],
    s0: &Solution,
    k: usize,
    set: &Settings,
    linear: bool,
) -> Result<Gradients, String> {
    let w0 = st.rig.wheels(s0)[k];
    let (f, m) = (set.force_n, set.moment_nm);
    // Each load case: the load on wheel k per unit (kN or kN·m), and its size.
    let unit_loads: [(Vector3<f64>, Vector3<f64>, f64, f64); 4] = [
        (Vector3::new(0.0, 1.0, 0.0), Vector3::zeros(), 0.0, f),
        (Vector3::new(-1.0, 0.0, 0.0), Vector3::zeros(), 0.0, f),
        (Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), 0.0, f),
        (Vector3::zeros(), Vector3::zeros(), 1.0, m),
    ];
    let mut out = [WheelState::default(); 4];
    for (i, &(patch, centre, mz, size)) in unit_loads.iter().enumerate() {
        let load = |sign: f64| {
            let mut l = base.to_vec();
            l[k].patch_n = patch * sign * size;
            l[k].centre_n = centre * sign * size;
            l[k].aligning_nm = mz * sign * size;
            l
        };
        let d = if linear {
            // The response to 1 N (N·m), read off the pose it gives: the angles' readout is
            // itself nonlinear, so read it where that is negligible.
            let u = st.rig.linear_response(s0, base, &load(1.0))? / size;
            let s = st.rig.apply_response(s0, &u);
            let a = st.state(&s, k, &w0);
            let b = st.state(s0, k, &w0);
            diff(&a, &b, 1.0)
        } else {
            let a = st.solve(&load(1.0))?;
            let b = st.solve(&load(-1.0))?;
            let (a, b) = (st.state(&a, k, &w0), st.state(&b, k, &w0));
            diff(&a, &b, 0.5 / size)
        };
        out[i] = d;
    }
    // Per kN (kN·m): the differences are per N (N·m).
    let kn = 1e3;
    let [lat, brk, tra, ali] = out;
    Ok(Gradients {
        travel_m: w0.centre.z - st.static_wheels[k].centre.z,
        lateral_steer_deg_per_kn: kn * lat.steer_deg,
        lateral_toe_deg_per_kn: kn * lat.toe_deg,
        lateral_camber_deg_per_kn: kn * lat.camber_deg,
        lateral_stiffness_n_per_mm: if lat.contact_dy_m.abs() > 1e-15 {
            1e-3 / lat.contact_dy_m
        } else {
            f64::INFINITY
        },
        braking_steer_deg_per_kn: kn * brk.steer_deg,
        braking_toe_deg_per_kn: kn * brk.toe_deg,
        braking_camber_deg_per_kn: kn * brk.camber_deg,
        braking_recession_mm_per_kn: -kn * 1e3 * brk.dx_m,
        traction_steer_deg_per_kn: kn * tra.steer_deg,
        traction_toe_deg_per_kn: kn * tra.toe_deg,
        traction_compliance_mm_per_kn: kn * 1e3 * tra.dx_m,
        aligning_steer_deg_per_knm: kn * ali.steer_deg,
        aligning_toe_deg_per_knm: kn * ali.toe_deg,
        aligning_camber_deg_per_knm: kn * ali.camber_deg,
    })
}

/// (a − b)·scale, field by field.
fn diff(a: &WheelState, b: &WheelState, scale: f64) -> WheelState {
    WheelState {
        travel_m: (a.travel_m - b.travel_m) * scale,
        steer_deg: (a.steer_deg - b.steer_deg) * scale,
        toe_deg: (a.toe_deg - b.toe_deg) * scale,
        camber_deg: (a.camber_deg - b.camber_deg) * scale,
        dx_m: (a.dx_m - b.dx_m) * scale,
        dy_m: (a.dy_m - b.dy_m) * scale,
        contact_dy_m: (a.contact_dy_m - b.contact_dy_m) * scale,
        pad_n: (a.pad_n - b.pad_n) * scale,
    }
}

/// The pads of `base` with the wheels in `which` moved by `dz` (m) each.
fn raised(base: &[TyreLoad], which: &[(usize, f64)]) -> Vec<TyreLoad> {
    let mut l = base.to_vec();
    for &(k, dz) in which {
        if let Pad::Height(h) = l[k].pad {
            l[k].pad = Pad::Height(h + dz);
        }
    }
    l
}

/// The axles of a car: the pairs of wheels that share an x (front, rear).
fn axles(st: &Setup) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    let w = &st.static_wheels;
    for l in 0..w.len() {
        if st.right[l] {
            continue;
        }
        if let Some(r) =
            (0..w.len()).find(|&r| st.right[r] && (w[r].centre.x - w[l].centre.x).abs() < 0.05)
        {
            let name = if out.is_empty() { "front" } else { "rear" };
            out.push((name.to_string(), l, r));
        }
    }
    out
}

/// The roll centre of an axle from each side's front-view construction: the lines from the
/// contact patches through the instant centres, met.
fn roll_centre(
    m: &Mechanism,
    s: &Solution,
    sides: [(usize, bool); 2],
    wheels: &[Wheel],
) -> Option<(f64, f64)> {
    let mut lines = Vec::new();
    for (k, right) in sides {
        let prefix = if m.free_chassis().is_some() {
            format!("{}_", crate::model::car::CORNERS.get(k)?.to_uppercase())
        } else {
            String::new()
        };
        let hp = |n: &str| m.hardpoint(&format!("{prefix}{n}"));
        let up = m.parent_joint(m.tires.get(k)?.link)?.parent;
        let mo = &s.motions[up];
        let flip = |v: Vector3<f64>| {
            if right {
                Vector3::new(v.x, -v.y, v.z)
            } else {
                v
            }
        };
        let c = Construction::of(
            [hp("LCA_F")?, hp("LCA_B")?, hp("UCA_F")?, hp("UCA_B")?].map(flip),
            &flip(mo.apply(&hp("LCA_U")?)),
            &flip(mo.apply(&hp("UCA_U")?)),
            &flip(wheels[k].centre),
            &flip(wheels[k].axis),
            (wheels[k].centre - wheels[k].contact).norm(),
        );
        let ic = flip(c.instant_centre?);
        lines.push(((wheels[k].contact.y, wheels[k].contact.z), (ic.y, ic.z)));
    }
    let ((p1, p2), (q1, q2)) = (lines[0], lines[1]);
    let (d1, d2) = ((p2.0 - p1.0, p2.1 - p1.1), (q2.0 - q1.0, q2.1 - q1.1));
    let den = d1.0 * d2.1 - d1.1 * d2.0;
    if den.abs() < 1e-14 {
        return None;
    }
    let t = ((q1.0 - p1.0) * d2.1 - (q1.1 - p1.1) * d2.0) / den;
    Some((p1.0 + t * d1.0, p1.1 + t * d1.1))
}

/// The compliance gradients of wheel `k` (a corner's only wheel is 0) at wheel travels from
/// its static position on the rig (m, bump +), by the nonlinear statics: at 0 the report's
/// `compliance` at static ([`run`]), elsewhere its `compliance_sweep`'s at that travel — the
/// same rig, loads and central differences, without the report's sweeps (a design study's
/// compliance targets).
pub fn compliance_at(
    m: &Mechanism,
    gravity: f64,
    set: &Settings,
    k: usize,
    travels_m: &[f64],
) -> Result<Vec<Gradients>, String> {
    let mut st = setup(m, gravity, set.loaded)?;
    if k >= st.static_wheels.len() {
        return Err(format!("no wheel {k} on the rig"));
    }
    let base = st.base.clone();
    travels_m
        .iter()
        .map(|&z| {
            let b = raised(&base, &[(k, z)]);
            st.rig.reset();
            let s = st.solve(&b)?;
            gradients(&mut st, &b, &s, k, set, false)
        })
        .collect()
}

/// The K&C report of a corner or a car mechanism.
pub fn run(m: &Mechanism, gravity: f64, set: &Settings) -> Result<Report, String> {
    let t0 = std::time::Instant::now();
    let mut st = setup(m, gravity, set.loaded)?;
    let n = st.static_wheels.len();
    let (lo, hi) = set.travel_m;
    // An odd count puts a point at the static position (the roll sweep's slope is taken
    // about it).
    let points = set.points.max(3) | 1;
    let travels = crate::kinematics::grid(lo, hi, points);
    let car_axles = axles(&st);
    // The kinematic sweeps: a corner's pad, a car's axles in bounce (both pads together).
    let moved: Vec<Vec<usize>> = (0..n)
        .map(|k| {
            car_axles
                .iter()
                .find(|(_, l, r)| *l == k || *r == k)
                .map_or(vec![k], |(_, l, r)| vec![*l, *r])
        })
        .collect();
    let base = st.base.clone();
    // The sweeps of each group of pads moved together (a corner's pad, a car's axle), solved
    // once for every wheel of the group, with the bushings and without.
    let mut sweeps: Vec<(Vec<usize>, Vec<Solution>, Vec<Solution>)> = Vec::new();
    for g in &moved {
        if sweeps.iter().any(|(h, ..)| h == g) {
            continue;
        }
        st.rig.reset();
        st.rigid.reset();
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for &z in &travels {
            let loads = raised(&base, &g.iter().map(|&j| (j, z)).collect::<Vec<_>>());
            with.push(st.solve(&loads)?);
            st.solves += 1;
            without.push(st.rigid.solve(&loads)?);
        }
        sweeps.push((g.clone(), with, without));
    }
    let mut wheels = Vec::new();
    for (k, mk) in moved.iter().enumerate().take(n) {
        let w0 = st.static_wheels[k];
        let (_, with, without) = sweeps
            .iter()
            .find(|(g, ..)| g == mk)
            .ok_or("a wheel's sweep is missing")?;
        let sweep: Vec<WheelState> = with.iter().map(|s| st.state(s, k, &w0)).collect();
        let rigid_sweep: Vec<WheelState> = without
            .iter()
            .map(|r| wheel_state(&st.rigid, st.right[k], r, k, &w0))
            .collect();
        // Gradients at static by central differences of ±0.5 mm at the pads.
        let h = crate::kinematics::step::TRAVEL_M;
        let probe = |st: &mut Setup, rig_rigid: bool, dz: f64| -> Result<WheelState, String> {
            let loads = raised(
                &base,
                &moved[k].iter().map(|&j| (j, dz)).collect::<Vec<_>>(),
            );
            st.solves += 1;
            Ok(if rig_rigid {
                let r = st.rigid.solve(&loads)?;
                wheel_state(&st.rigid, st.right[k], &r, k, &w0)
            } else {
                let s = st.rig.solve(&loads)?;
                st.state(&s, k, &w0)
            })
        };
        let (a, b) = (probe(&mut st, false, h)?, probe(&mut st, false, -h)?);
        let dz = a.travel_m - b.travel_m;
        let (ra, rb) = (probe(&mut st, true, h)?, probe(&mut st, true, -h)?);
        let rdz = ra.travel_m - rb.travel_m;
        st.rig.reset();
        let s0 = st.solve(&base)?;
        let compliance = gradients(&mut st, &base, &s0, k, set, false)?;
        let linear = gradients(&mut st, &base, &s0, k, set, true)?;
        let mut compliance_sweep = Vec::new();
        if set.compliance_points >= 2 {
            for z in crate::kinematics::grid(lo, hi, set.compliance_points) {
                let b = raised(&base, &[(k, z)]);
                let s = st.solve(&b)?;
                compliance_sweep.push(gradients(&mut st, &b, &s, k, set, false)?);
            }
        }
        let (_, toe0, camber0) = angles(&w0.axis, st.right[k]);
        wheels.push(WheelKc {
            name: st.names[k].clone(),
            right: st.right[k],
            static_load_n: st.static_sol.pad_n[k],
            static_toe_deg: toe0,
            static_camber_deg: camber0,
            bump_steer_deg_per_m: (a.steer_deg - b.steer_deg) / dz,
            bump_toe_deg_per_m: (a.toe_deg - b.toe_deg) / dz,
            bump_camber_deg_per_m: (a.camber_deg - b.camber_deg) / dz,
            wheel_rate_n_per_m: (a.pad_n - b.pad_n) / dz,
            rigid_bump_toe_deg_per_m: (ra.toe_deg - rb.toe_deg) / rdz,
            rigid_bump_camber_deg_per_m: (ra.camber_deg - rb.camber_deg) / rdz,
            compliance,
            linear,
            sweep,
            rigid_sweep,
            compliance_sweep,
        });
    }
    let mut axles_out = Vec::new();
    for (name, l, r) in car_axles {
        let (wl, wr) = (st.static_wheels[l], st.static_wheels[r]);
        let track = wl.contact.y - wr.contact.y;
        let mut roll_sweep = Vec::new();
        st.rig.reset();
        for phi in crate::kinematics::grid(-set.roll_rad, set.roll_rad, points) {
            // Body roll φ (left side up) with the chassis held: the left pad down, the right up.
            let dz = 0.5 * track * phi.tan();
            let s = st.solve(&raised(&base, &[(l, -dz), (r, dz)]))?;
            let ws = st.rig.wheels(&s);
            let (sl, _, cl) = angles(&ws[l].axis, false);
            let (sr, _, cr) = angles(&ws[r].axis, true);
            let rc = roll_centre(m, &s, [(l, false), (r, true)], &ws);
            let moment = ws[l].contact.y * s.pad_n[l] + ws[r].contact.y * s.pad_n[r];
            roll_sweep.push(RollPoint {
                roll_deg: phi.to_degrees(),
                roll_centre_y_m: rc.map(|p| p.0),
                roll_centre_z_m: rc.map(|p| p.1),
                left_steer_deg: sl,
                right_steer_deg: sr,
                // Relative to the ground: the body's roll carries a left wheel's top inboard.
                left_camber_ground_deg: cl - phi.to_degrees(),
                right_camber_ground_deg: cr + phi.to_degrees(),
                roll_moment_nm: moment,
            });
        }
        let mid = roll_sweep.len() / 2;
        let slope = |f: &dyn Fn(&RollPoint) -> f64| {
            let (a, b) = (&roll_sweep[mid + 1], &roll_sweep[mid - 1]);
            (f(a) - f(b)) / (a.roll_deg - b.roll_deg)
        };
        let bounce = (wheels[l].wheel_rate_n_per_m + wheels[r].wheel_rate_n_per_m) / 2.0;
        axles_out.push(AxleKc {
            name,
            track_m: track,
            ride_rate_n_per_mm: bounce * 1e-3,
            // The pads' moment about x on the body resists the roll.
            roll_stiffness_nm_per_deg: -slope(&|p| p.roll_moment_nm),
            roll_steer_deg_per_deg: [slope(&|p| p.left_steer_deg), slope(&|p| p.right_steer_deg)],
            roll_camber_deg_per_deg: [
                slope(&|p| p.left_camber_ground_deg),
                slope(&|p| p.right_camber_ground_deg),
            ],
            roll_sweep,
        });
    }
    Ok(Report {
        name: m.name.clone(),
        kind: if m.free_chassis().is_some() {
            "car"
        } else {
            "corner"
        }
        .into(),
        bushings: m.bushings.len(),
        wheels,
        axles: axles_out,
        solves: st.solves,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Default for WheelState {
    fn default() -> Self {
        WheelState {
            travel_m: 0.0,
            steer_deg: 0.0,
            toe_deg: 0.0,
            camber_deg: 0.0,
            dx_m: 0.0,
            dy_m: 0.0,
            contact_dy_m: 0.0,
            pad_n: 0.0,
        }
    }
}

/// One step of the K&C recording: what the rig holds, the mechanism drawn there, and each
/// wheel's state.
#[derive(Debug, Clone)]
pub struct Step {
    /// `bump` (both pads of an axle raised; a corner's pad), `lateral`, `braking`, `traction`
    /// or `aligning` (a load on every tyre at static).
    pub test: &'static str,
    /// The travel (m) or load (N, N·m) of the step.
    pub value: f64,
    pub frame: crate::plant::Frame3d,
    pub wheels: Vec<(String, WheelState)>,
}

/// The K&C recording's steps: the bump sweep over `set.travel_m`, then each load swept from
/// zero to ±3 kN (±300 N·m for the aligning moment) on every tyre at the static position.
pub fn recording(m: &Mechanism, gravity: f64, set: &Settings) -> Result<Vec<Step>, String> {
    let mut st = setup(m, gravity, set.loaded)?;
    let n = st.static_wheels.len();
    let base = st.base.clone();
    let w0 = st.static_wheels.clone();
    let mut steps = Vec::new();
    let mut push = |st: &mut Setup,
                    test: &'static str,
                    value: f64,
                    loads: &[TyreLoad]|
     -> Result<(), String> {
        let s = st.solve(loads)?;
        let wheels = (0..n)
            .map(|k| (st.names[k].clone(), st.state(&s, k, &w0[k])))
            .collect();
        let frame = frame(&st.rig, &s, loads);
        steps.push(Step {
            test,
            value,
            frame,
            wheels,
        });
        Ok(())
    };
    let all: Vec<usize> = (0..n).collect();
    for z in crate::kinematics::grid(set.travel_m.0, set.travel_m.1, set.points.max(3) | 1) {
        let l = raised(&base, &all.iter().map(|&k| (k, z)).collect::<Vec<_>>());
        push(&mut st, "bump", z, &l)?;
    }
    let sweep: Vec<f64> = crate::kinematics::grid(-1.0, 1.0, 21);
    for (test, size, patch, centre, mz) in [
        ("lateral", 3e3, Vector3::y(), Vector3::zeros(), 0.0),
        ("braking", 3e3, -Vector3::x(), Vector3::zeros(), 0.0),
        ("traction", 3e3, Vector3::zeros(), Vector3::x(), 0.0),
        ("aligning", 300.0, Vector3::zeros(), Vector3::zeros(), 1.0),
    ] {
        st.rig.reset();
        for &u in &sweep {
            let l: Vec<TyreLoad> = base
                .iter()
                .map(|b| TyreLoad {
                    patch_n: patch * size * u,
                    centre_n: centre * size * u,
                    aligning_nm: mz * size * u,
                    ..*b
                })
                .collect();
            push(&mut st, test, size * u, &l)?;
        }
    }
    Ok(steps)
}

/// The mechanism on the rig drawn: every link's frame, the springs' lines, each tyre's contact
/// with the pad's force and the load on it, each bushing's two centres.
fn frame(rig: &Rig, s: &Solution, loads: &[TyreLoad]) -> crate::plant::Frame3d {
    let m = rig.mechanism();
    let mut f = crate::plant::Frame3d::default();
    for (i, l) in m.links.iter().enumerate() {
        if i == m.root {
            continue;
        }
        let mo = &s.motions[i];
        let o = mo.apply(&l.frame_origin);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&(mo.rot * l.frame_rot));
        f.links
            .push((l.name.clone(), o.into(), [q.i, q.j, q.k, q.w]));
    }
    let lines = m
        .coilover
        .iter()
        .map(|c| &c.line)
        .chain(m.elements.iter().map(|e| &e.line));
    for line in lines {
        let (a, b) = (
            s.motions[line.link1].apply(&line.point1),
            s.motions[line.link2].apply(&line.point2),
        );
        f.lines.push((line.name.clone(), a.into(), b.into(), 0.0));
        f.line_kinds.push(crate::plant::LineKind::Plain);
    }
    let wheels = rig.wheels(s);
    let corner = |k: usize| {
        let w = &wheels[k];
        let l = &loads[k];
        let mut force = l.patch_n + l.centre_n;
        force.z += s.pad_n[k];
        let mut c = crate::plant::Frame3d {
            contact: Some((w.contact.into(), force.into())),
            ..Default::default()
        };
        c.patch = Some((w.contact.into(), 0.12, 0.2));
        c
    };
    if m.free_chassis().is_some() {
        for k in 0..wheels.len() {
            let name = crate::model::car::CORNERS
                .get(k)
                .map_or_else(|| format!("wheel{k}"), |c| c.to_string());
            f.corners.push((name, corner(k)));
        }
    } else if !wheels.is_empty() {
        let c = corner(0);
        f.contact = c.contact;
        f.patch = c.patch;
    }
    f.bushings = m
        .bushings
        .iter()
        .map(|b| {
            (
                b.name.clone(),
                s.motions[b.link1].apply(&b.point).into(),
                s.motions[b.link2].apply(&b.point).into(),
            )
        })
        .collect();
    f
}
