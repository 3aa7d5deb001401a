//! The quasi-static wheel-travel sweep of a double-wishbone corner and the usual suspension
//! characteristics, from the Newton solution of [`crate::kinematics::linkage`]. Angles are for a left
//! wheel (ISO 8855): camber positive top out, toe positive toe-in, caster positive with the
//! upper ball joint behind the lower, KPI positive with it inboard.

use serde::Serialize;

pub use crate::kinematics::linkage::{camber_deg, contact_point, toe_deg, Geometry, Pose, Solver};
use crate::model::mechanism::{Mechanism, Rate};

/// Suspension characteristics at one travel (left wheel; see module docs for signs).
#[derive(Debug, Clone, Serialize)]
pub struct Characteristics {
    pub travel_m: f64,
    pub wheel_x_m: f64,
    pub wheel_y_m: f64,
    pub wheel_z_m: f64,
    pub camber_deg: f64,
    pub toe_deg: f64,
    pub caster_deg: f64,
    pub kpi_deg: f64,
    pub scrub_radius_m: f64,
    pub caster_trail_m: f64,
    /// Wheel-centre recession (x change, positive rearward), m.
    pub recession_m: f64,
    pub track_change_m: f64,
    /// dL_spring/dz_wheel (spring compression per wheel travel).
    pub spring_motion_ratio: f64,
    pub damper_motion_ratio: f64,
    /// Wheel rate k_spring·MR², N/m (when the spring rate is known).
    pub wheel_rate_n_per_m: f64,
    /// Roll-centre height of the mirrored pair above the ground, m.
    pub roll_centre_z_m: f64,
}

pub const COLUMNS: [&str; 16] = [
    "travel_m",
    "wheel_x_m",
    "wheel_y_m",
    "wheel_z_m",
    "camber_deg",
    "toe_deg",
    "caster_deg",
    "kpi_deg",
    "scrub_radius_m",
    "caster_trail_m",
    "recession_m",
    "track_change_m",
    "spring_motion_ratio",
    "damper_motion_ratio",
    "wheel_rate_n_per_m",
    "roll_centre_z_m",
];

impl Characteristics {
    pub fn values(&self) -> [f64; 16] {
        [
            self.travel_m,
            self.wheel_x_m,
            self.wheel_y_m,
            self.wheel_z_m,
            self.camber_deg,
            self.toe_deg,
            self.caster_deg,
            self.kpi_deg,
            self.scrub_radius_m,
            self.caster_trail_m,
            self.recession_m,
            self.track_change_m,
            self.spring_motion_ratio,
            self.damper_motion_ratio,
            self.wheel_rate_n_per_m,
            self.roll_centre_z_m,
        ]
    }
}

/// Characteristics of a pose (without the motion ratios, which need neighbours).
fn characteristics(s: &Solver, p: &Pose, travel: f64) -> Characteristics {
    let v = crate::kinematics::curves::values(&s.g, p);
    Characteristics {
        travel_m: travel,
        wheel_x_m: p.spindle.x,
        wheel_y_m: p.spindle.y,
        wheel_z_m: p.spindle.z,
        camber_deg: v[0],
        toe_deg: v[1],
        caster_deg: v[2],
        kpi_deg: v[3],
        scrub_radius_m: v[4],
        caster_trail_m: v[5],
        roll_centre_z_m: v[6],
        track_change_m: v[7],
        recession_m: v[8],
        spring_motion_ratio: f64::NAN,
        damper_motion_ratio: f64::NAN,
        wheel_rate_n_per_m: f64::NAN,
    }
}

fn spring_length(s: &Solver, p: &Pose) -> Option<f64> {
    let (c, _) = s.g.spring?;
    Some((p.spring_a? - c).norm())
}

/// Motion ratio dL/dz (spring compression per unit wheel travel) at a travel, by central
/// differences of ±0.5 mm.
pub fn motion_ratio(s: &mut Solver, travel: f64) -> Result<f64, String> {
    let h = crate::kinematics::step::TRAVEL_M;
    let lp = s.solve_travel(travel + h)?;
    let lm = s.solve_travel(travel - h)?;
    match (spring_length(s, &lp), spring_length(s, &lm)) {
        (Some(a), Some(b)) => Ok(-(a - b) / (2.0 * h)),
        _ => Ok(f64::NAN),
    }
}

/// The most points a sweep takes (a solve of the linkage each, a few tens of microseconds):
/// a count beyond it is refused before anything is allocated (10**9 aborted on the
/// allocation).
pub const MAX_POINTS: usize = 10001;

/// `n` as a sweep's number of points: from 2 to [`MAX_POINTS`].
pub fn check_points(n: usize) -> Result<usize, String> {
    if (2..=MAX_POINTS).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{n} points: between 2 and {MAX_POINTS}"))
    }
}

/// Sweep wheel travel from `min` to `max` (m) in `n` points (2 to [`MAX_POINTS`]).
pub fn sweep(m: &Mechanism, min: f64, max: f64, n: usize) -> Result<Vec<Characteristics>, String> {
    let n = check_points(n)?;
    let mut s = Solver::new(Geometry::from_mechanism(m)?);
    let mut out = Vec::with_capacity(n);
    let design_mr = motion_ratio(&mut s, 0.0)?;
    for travel in crate::kinematics::grid(min, max, n) {
        let at = |e: String| {
            if e.contains("wheel travel") {
                e
            } else {
                format!("at {travel} m of wheel travel: {e}")
            }
        };
        let p = s.solve_travel(travel).map_err(at)?;
        let mut ch = characteristics(&s, &p, travel);
        let mr = motion_ratio(&mut s, travel).map_err(at)?;
        ch.spring_motion_ratio = mr;
        ch.damper_motion_ratio = mr;
        ch.wheel_rate_n_per_m = match s.g.spring_rate {
            Some(Rate::AtSpring { stiffness, .. }) => stiffness * mr * mr,
            Some(Rate::AtWheel { stiffness, .. }) => stiffness / (design_mr * design_mr) * mr * mr,
            None => f64::NAN,
        };
        out.push(ch);
    }
    Ok(out)
}

/// The characteristics at the design position.
pub fn design(m: &Mechanism) -> Result<Characteristics, String> {
    Ok(sweep(m, -1e-9, 1e-9, 2)?.remove(0))
}

/// The linkage's pose at each travel of a sweep (for a 3D view of it).
pub fn poses(
    m: &Mechanism,
    rows: &[Characteristics],
) -> Result<(Geometry, Vec<(f64, Pose)>), String> {
    let g = Geometry::from_mechanism(m)?;
    let mut solver = Solver::new(g.clone());
    let poses = rows
        .iter()
        .map(|r| solver.solve_travel(r.travel_m).map(|p| (r.travel_m, p)))
        .collect::<Result<_, String>>()?;
    Ok((g, poses))
}

/// A sweep as a record on the travel axis (m), one column per characteristic.
pub fn record(rows: &[Characteristics]) -> crate::record::Record {
    table_record("sweep", &COLUMNS, rows.iter().map(|r| r.values()))
}

/// Rows whose first column is the sweep's axis as a record on that axis.
fn table_record<const N: usize>(
    name: &str,
    columns: &[&str; N],
    rows: impl Iterator<Item = [f64; N]>,
) -> crate::record::Record {
    let mut rec = crate::record::Record::new(
        name,
        "kinematics",
        columns[1..].iter().map(|s| s.to_string()).collect(),
    );
    for v in rows {
        rec.push(v[0], &v[1..]);
    }
    rec
}

/// Steering characteristics at one rack travel, the wheel held at one travel (left wheel).
#[derive(Debug, Clone, Serialize)]
pub struct RackRow {
    /// Rack travel from design, m along the rack's axis.
    pub rack_m: f64,
    pub toe_deg: f64,
    /// Steer angle: the wheel's yaw from its toe at zero rack, deg (ISO 8855: positive
    /// turning left, so toe-in on this left wheel is negative steer).
    pub steer_deg: f64,
    pub camber_deg: f64,
    pub caster_deg: f64,
    pub kpi_deg: f64,
    pub scrub_radius_m: f64,
    pub caster_trail_m: f64,
    /// Rack ratio: rack travel per degree of steer, mm/deg (local, ±0.1 mm; negative when
    /// rack travel along its axis steers the wheel right).
    pub rack_ratio_mm_per_deg: f64,
}

pub const RACK_COLUMNS: [&str; 9] = [
    "rack_m",
    "toe_deg",
    "steer_deg",
    "camber_deg",
    "caster_deg",
    "kpi_deg",
    "scrub_radius_m",
    "caster_trail_m",
    "rack_ratio_mm_per_deg",
];

impl RackRow {
    pub fn values(&self) -> [f64; 9] {
        [
            self.rack_m,
            self.toe_deg,
            self.steer_deg,
            self.camber_deg,
            self.caster_deg,
            self.kpi_deg,
            self.scrub_radius_m,
            self.caster_trail_m,
            self.rack_ratio_mm_per_deg,
        ]
    }
}

/// The linkage at rack travel `rack` (m) and wheel travel `travel` (m).
pub fn solve_steered(s: &mut Solver, rack: f64, travel: f64) -> Result<Pose, String> {
    s.set_rack(rack)?;
    let p = s.solve_travel(travel);
    s.set_rack(0.0)?;
    p
}

/// Sweep the rack from `min` to `max` (m) in `n` points with the wheel at `travel` (m).
pub fn rack_sweep(
    m: &Mechanism,
    min: f64,
    max: f64,
    n: usize,
    travel: f64,
) -> Result<Vec<RackRow>, String> {
    if m.rack.is_none() {
        return Err("the corner has no steering rack (<wb:rack joint=\"…\"/>)".into());
    }
    let n = check_points(n)?;
    let mut s = Solver::new(Geometry::from_mechanism(m)?);
    let toe0 = toe_deg(&solve_steered(&mut s, 0.0, travel)?.spin_axis);
    crate::kinematics::grid(min, max, n)
        .into_iter()
        .map(|x| {
            let p = solve_steered(&mut s, x, travel)?;
            let c = characteristics(&s, &p, travel);
            let toe = |x: f64| -> Result<f64, String> {
                Ok(toe_deg(&solve_steered(&mut s, x, travel)?.spin_axis))
            };
            let dsteer =
                -crate::kinematics::step::central(toe, x, crate::kinematics::step::RACK_M)?;
            Ok(RackRow {
                rack_m: x,
                toe_deg: c.toe_deg,
                steer_deg: -(c.toe_deg - toe0),
                camber_deg: c.camber_deg,
                caster_deg: c.caster_deg,
                kpi_deg: c.kpi_deg,
                scrub_radius_m: c.scrub_radius_m,
                caster_trail_m: c.caster_trail_m,
                rack_ratio_mm_per_deg: 1e3 / dsteer,
            })
        })
        .collect()
}

/// The linkage's pose at each rack travel of a rack sweep, the wheel at `travel` (m).
pub fn rack_poses(
    m: &Mechanism,
    rows: &[RackRow],
    travel: f64,
) -> Result<(Geometry, Vec<(f64, Pose)>), String> {
    let g = Geometry::from_mechanism(m)?;
    let mut s = Solver::new(g.clone());
    let poses = rows
        .iter()
        .map(|r| solve_steered(&mut s, r.rack_m, travel).map(|p| (r.rack_m, p)))
        .collect::<Result<_, String>>()?;
    Ok((g, poses))
}

/// A rack sweep as a record on the rack axis (m).
pub fn rack_record(rows: &[RackRow]) -> crate::record::Record {
    table_record("rack sweep", &RACK_COLUMNS, rows.iter().map(|r| r.values()))
}
