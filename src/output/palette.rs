//! The colours of the plots, shared by the PNG plots and the viewer: case k of a run (in the
//! scene's order) is `case(k)` everywhere it is drawn, and a kinematic quantity drawn by
//! quantity (the kinematics, rack and design recordings, which put several curves in one
//! plot) is `quantity(name)` in every recording kind.

/// Eight distinct colours (Tableau 10's first eight), sRGB.
pub const CASES: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// The colour of the `k`-th case (cycling after eight).
pub fn case(k: usize) -> [u8; 3] {
    CASES[k % CASES.len()]
}

/// Each kinematic quantity's colour (sRGB), by its column name: the curves that share a plot
/// differ (camber and toe, caster and kingpin inclination, scrub radius and caster trail, the
/// wheel's x, y and z), so one quantity is one colour in a kinematics sweep, a rack sweep and a
/// design study.
pub const QUANTITIES: [(&str, [u8; 3]); 18] = [
    ("camber_deg", [255, 127, 14]),
    ("toe_deg", [148, 103, 189]),
    ("steer_deg", [214, 39, 40]),
    ("caster_deg", [140, 86, 75]),
    ("kpi_deg", [227, 119, 194]),
    ("scrub_radius_m", [23, 190, 207]),
    ("caster_trail_m", [31, 119, 180]),
    ("roll_centre_z_m", [44, 160, 44]),
    ("track_change_m", [214, 39, 40]),
    ("recession_m", [188, 189, 34]),
    ("side_view_angle_deg", [31, 119, 180]),
    ("spring_motion_ratio", [188, 189, 34]),
    ("damper_motion_ratio", [140, 86, 75]),
    ("wheel_rate_n_per_m", [23, 190, 207]),
    ("rack_ratio_mm_per_deg", [31, 119, 180]),
    ("wheel_x_m", [31, 119, 180]),
    ("wheel_y_m", [214, 39, 40]),
    ("wheel_z_m", [44, 160, 44]),
];

/// The colour of kinematic quantity `name` (a column name with its unit, `camber_deg`); a
/// quantity not in [`QUANTITIES`] is grey.
pub fn quantity(name: &str) -> [u8; 3] {
    QUANTITIES
        .iter()
        .find(|(n, _)| *n == name)
        .map_or([127, 127, 127], |q| q.1)
}

/// A quantity's colour for its curve before a change (a design study's original linkage):
/// the colour halfway to mid grey, so the two curves read as one quantity, the moved one
/// stronger.
pub fn before(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| ((u16::from(v) + 128) / 2) as u8)
}

/// The colour of a target drawn among the curves (its markers): a neutral mid grey, apart
/// from every quantity's colour and visible on the viewer's light and dark plots and on the
/// line it sits on.
pub const TARGET: [u8; 3] = [110, 110, 110];

/// The top view's colours of a handling car's tyres (`output::rerun::handling`), one per
/// quantity: the in-plane force (red), the normal load (green) and the friction ellipse the
/// force stays inside (grey).
pub const TYRE_FORCE: [u8; 3] = [214, 39, 40];
pub const NORMAL_LOAD: [u8; 3] = [44, 160, 44];
pub const FRICTION_ELLIPSE: [u8; 3] = [170, 170, 170];

/// A sequential colour map (viridis, sampled at nine stops) at `t` in [0, 1]: dark blue (low)
/// to yellow (high), ordered in lightness so a heat map reads in grey too.
pub fn sequential(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 45.0, 123.0],
        [61.0, 82.0, 139.0],
        [49.0, 111.0, 142.0],
        [38.0, 140.0, 141.0],
        [32.0, 168.0, 132.0],
        [74.0, 193.0, 109.0],
        [159.0, 217.0, 57.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    [c(0), c(1), c(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The curves that share a plot of a recording have colours apart; every kinematic
    /// column has its own entry.
    #[test]
    fn quantities_that_share_a_plot_differ() {
        for group in [
            &["camber_deg", "toe_deg"][..],
            &["caster_deg", "kpi_deg"],
            &["scrub_radius_m", "caster_trail_m"],
            &["wheel_x_m", "wheel_y_m", "wheel_z_m"],
        ] {
            for (i, a) in group.iter().enumerate() {
                for b in &group[i + 1..] {
                    assert_ne!(quantity(a), quantity(b), "{a} and {b}");
                }
            }
        }
        for c in crate::kinematics::curves::CurveId::ALL {
            assert!(QUANTITIES.iter().any(|q| q.0 == c.name()), "{}", c.name());
        }
        for c in crate::experiment::kinematics::COLUMNS[1..]
            .iter()
            .chain(&crate::experiment::kinematics::RACK_COLUMNS[1..])
        {
            assert!(QUANTITIES.iter().any(|q| q.0 == *c), "{c}");
        }
        assert_ne!(before(quantity("toe_deg")), quantity("toe_deg"));
    }
}
