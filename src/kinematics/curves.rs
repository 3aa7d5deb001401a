//! The kinematic curves of a double wishbone at a pose, each a pure function of the geometry
//! and the pose: what the kinematics report prints and what a design study targets. Left
//! wheel, ISO 8855: camber positive top out, toe positive toe-in, caster positive with the
//! upper ball joint behind the lower, KPI positive with it inboard.

use super::linkage::{camber_deg, toe_deg, Construction, Geometry, Pose};

/// One kinematic curve (a value at each wheel travel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CurveId {
    Camber,
    Toe,
    Caster,
    Kpi,
    /// Contact patch to the kingpin axis's ground point, lateral, m (positive when the
    /// axis meets the ground inboard of the patch).
    ScrubRadius,
    /// Kingpin ground point ahead of the contact patch, m.
    CasterTrail,
    /// Roll-centre height of the mirrored pair above the ground, m.
    RollCentreZ,
    /// Wheel-centre lateral motion from design, m (positive outboard for a left wheel).
    TrackChange,
    /// Wheel-centre rearward motion from design, m.
    Recession,
    /// Side-view angle of the line from the contact patch to the side-view instant centre,
    /// deg (the anti-dive or anti-lift angle).
    SideViewAngle,
}

impl CurveId {
    pub const ALL: [CurveId; 10] = [
        CurveId::Camber,
        CurveId::Toe,
        CurveId::Caster,
        CurveId::Kpi,
        CurveId::ScrubRadius,
        CurveId::CasterTrail,
        CurveId::RollCentreZ,
        CurveId::TrackChange,
        CurveId::Recession,
        CurveId::SideViewAngle,
    ];

    /// The column name (unit in the name, as the kinematics report writes it).
    pub fn name(self) -> &'static str {
        match self {
            CurveId::Camber => "camber_deg",
            CurveId::Toe => "toe_deg",
            CurveId::Caster => "caster_deg",
            CurveId::Kpi => "kpi_deg",
            CurveId::ScrubRadius => "scrub_radius_m",
            CurveId::CasterTrail => "caster_trail_m",
            CurveId::RollCentreZ => "roll_centre_z_m",
            CurveId::TrackChange => "track_change_m",
            CurveId::Recession => "recession_m",
            CurveId::SideViewAngle => "side_view_angle_deg",
        }
    }

    pub fn from_name(name: &str) -> Option<CurveId> {
        CurveId::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the curve is an angle in degrees (else a length in metres).
    pub fn is_angle(self) -> bool {
        self.name().ends_with("_deg")
    }

    fn index(self) -> usize {
        CurveId::ALL.iter().position(|&c| c == self).unwrap_or(0)
    }
}

/// Every curve at a pose, in [`CurveId::ALL`]'s order (NaN for a roll centre when the arms
/// are parallel in front view).
pub fn values(g: &Geometry, p: &Pose) -> [f64; 10] {
    let cons = Construction::at(g, p);
    let c = cons.contact;
    let k = p.uca_u - p.lca_u;
    let kg = cons.kingpin_ground;
    [
        camber_deg(&p.spin_axis),
        toe_deg(&p.spin_axis),
        (-k.x).atan2(k.z).to_degrees(),
        (-k.y).atan2(k.z).to_degrees(),
        c.y - kg.y,
        kg.x - c.x,
        cons.roll_centre.map_or(f64::NAN, |r| r.z),
        p.spindle.y - g.spindle.y,
        -(p.spindle.x - g.spindle.x),
        cons.side_view_angle_deg,
    ]
}

/// One curve's value at a pose.
pub fn value(g: &Geometry, p: &Pose, c: CurveId) -> f64 {
    values(g, p)[c.index()]
}

/// The ball joints whose articulation [`ball_articulation_deg`] reports, in its order.
pub const BALL_JOINTS: [crate::model::mechanism::HardpointId; 4] = [
    crate::model::mechanism::HardpointId::LcaU,
    crate::model::mechanism::HardpointId::UcaU,
    crate::model::mechanism::HardpointId::TierodC,
    crate::model::mechanism::HardpointId::TierodU,
];

/// How far each ball joint has swung from its design angle, deg: the angle between a line
/// carried by one of its bodies and the same line carried by the other — the kingpin axis
/// for the two upright balls (arm against upright), the tie rod's line for its two ends (rod
/// against chassis or rack, rod against upright). Order: [`BALL_JOINTS`].
pub fn ball_articulation_deg(g: &Geometry, p: &Pose) -> [f64; 4] {
    use nalgebra::{Rotation3, Unit};
    let about = |a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>, th: f64| {
        Rotation3::from_axis_angle(&Unit::new_normalize(a - b), th)
    };
    let lower = about(&g.lca_f, &g.lca_b, p.theta_lower);
    let upper = about(&g.uca_f, &g.uca_b, p.theta_upper);
    let c = g.tierod_c + g.rack_axis.unwrap_or_else(nalgebra::Vector3::zeros) * p.rack;
    let rod0 = g.tierod_u - g.tierod_c;
    let rod =
        Rotation3::rotation_between(&rod0, &(p.tierod_u - c)).unwrap_or_else(Rotation3::identity);
    let k0 = g.uca_u - g.lca_u;
    let angle = |a: nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>| a.angle(&b).to_degrees();
    [
        angle(p.rot * k0, lower * k0),
        angle(p.rot * k0, upper * k0),
        angle(rod * rod0, rod0),
        angle(rod * rod0, p.rot * rod0),
    ]
}

/// The lengths that fix the linkage, m: lower and upper arm (ball joint to pivot axis) and
/// tie rod (ball to ball).
pub fn link_lengths(g: &Geometry) -> [f64; 3] {
    let to_axis =
        |p: &nalgebra::Vector3<f64>, a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>| {
            (p - a).cross(&(b - a).normalize()).norm()
        };
    [
        to_axis(&g.lca_u, &g.lca_f, &g.lca_b),
        to_axis(&g.uca_u, &g.uca_f, &g.uca_b),
        (g.tierod_u - g.tierod_c).norm(),
    ]
}
