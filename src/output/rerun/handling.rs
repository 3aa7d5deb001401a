//! The top view of a car that handles, under `top/<case>/` (world axes, ISO 8855, looked at
//! down the road's normal by the layout's top view, which follows the first case's car):
//!
//! - `path`: the chassis's path so far, a line strip in the case's colour: the car's centre of
//!   gravity at the start (`Frame3d::body`) moved by the recorded `x_m`, `y_m` (the chassis's
//!   centre of mass from its start), on the road;
//! - `car`: a transform at that point turned by `yaw_rad`, holding the car's footprint
//!   (`car/body`: the box over its four contact patches, 0.4 m beyond the axles and 0.1 m
//!   beyond the tracks, as the attitude view's) and a point at its centre (`car/cg`);
//! - `follow`: invisible points about the car's centre, which the top view's camera tracks
//!   ([`follow_top`]);
//! - per corner `<fl|fr|rl|rr>`: a transform at the contact point (the frame's) turned to the
//!   tyre's heading (yaw ∓ the recorded toe: the left wheel's toe-in turns it right, the
//!   right's left), so that its children are in the tyre's axes (x heading, y left, z the
//!   road's normal): `tyre` (the wheel seen from above: its diameter by the contact patch's
//!   width), `force` (the tyre's in-plane force on the wheel, the recorded `tire_fx_n`,
//!   `tire_fy_n`, times [`FORCE_SCALE_M_PER_N`]), `load` (the normal load `tire_force_n`
//!   along +z at the same scale: a dot from straight above, an arrow when the view is tilted)
//!   and `ellipse` (the friction ellipse: semi-axes the recorded `peak_fx_n` along x and
//!   `peak_fy_n` along y at the same scale, [`ELLIPSE_POINTS`] points from +x counter-
//!   clockwise, closed).
//!
//! The car's front three-quarter view tracks `world/<case>/follow` ([`follow_3d`]), invisible
//! points about the same centre. A sink only: everything drawn is a recorded signal or a
//! frame's point.

use super::*;

/// The top view's force scale, m per N: 1 kN is drawn 0.15 m long (a loaded front tyre's
/// ellipse, about 0.6 m across the car, stays clear of its neighbour's).
pub const FORCE_SCALE_M_PER_N: f64 = 1.5e-4;

/// The points of a friction ellipse's outline, the first repeated at the end to close it.
pub const ELLIPSE_POINTS: usize = 36;

/// The half sizes (m, along the world's x and y) of the rectangle of invisible points the top
/// view's camera tracks ([`follow_top`]): rerun's tracking eye looks at a tracked entity's
/// bounding box from 1.5 times its bounding sphere's radius, 9 m here.
pub const FOLLOW_TOP_HALF_M: [f64; 2] = [5.0, 3.35];

/// The half size (m, each axis) of the box the front three-quarter view tracks
/// ([`follow_3d`]): a 4 m eye distance, as the car's three-quarter camera stands.
pub const FOLLOW_3D_HALF_M: f64 = 1.54;

/// The entity the top view's camera tracks for case `case`: four invisible points at the
/// car's centre ± [`FOLLOW_TOP_HALF_M`] (world axes: the box does not turn with the car, so
/// the eye's distance does not depend on the heading the viewer opens at).
pub fn follow_top(case: &str) -> String {
    format!("top/{case}/follow")
}

/// The entity the car's three-quarter view tracks for case `case`: eight invisible points,
/// the corners of a cube of half size [`FOLLOW_3D_HALF_M`] about the car's centre (at 0.45 of
/// its centre of gravity's start height, where that camera looks).
pub fn follow_3d(case: &str) -> String {
    format!("world/{case}/follow")
}

/// The path keeps a point every this many frames (and the car's point now).
const PATH_EVERY: usize = 5;

/// The signals a top view reads: the car's, then each corner's after its prefix.
const CAR: [&str; 3] = ["x_m", "y_m", "yaw_rad"];
const CORNER: [&str; 6] = [
    "tire_fx_n",
    "tire_fy_n",
    "tire_force_n",
    "toe_deg",
    "peak_fx_n",
    "peak_fy_n",
];

/// The friction ellipse's outline in the tyre's axes (m): semi-axes `ax` along x and `ay`
/// along y (N), scaled by [`FORCE_SCALE_M_PER_N`], from +x counter-clockwise, closed.
pub fn ellipse(ax: f64, ay: f64) -> Vec<[f32; 3]> {
    (0..=ELLIPSE_POINTS)
        .map(|i| {
            let th =
                2.0 * std::f64::consts::PI * (i % ELLIPSE_POINTS) as f64 / ELLIPSE_POINTS as f64;
            [
                (ax * th.cos() * FORCE_SCALE_M_PER_N) as f32,
                (ay * th.sin() * FORCE_SCALE_M_PER_N) as f32,
                0.0,
            ]
        })
        .collect()
}

/// A rotation about +z by `psi` rad (left positive).
fn yaw_quat(psi: f64) -> rerun::Quaternion {
    let h = 0.5 * psi;
    rerun::Quaternion::from_xyzw([0.0, 0.0, h.sin() as f32, h.cos() as f32])
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

impl Sink {
    /// The top view of case `case` for the frames of a run (or of a live batch) and its
    /// record (the same batch's samples): nothing when the record is not a handling car's.
    pub(super) fn top_view(
        &self,
        case: &str,
        rec: &Record,
        frames: &[(f64, Frame3d)],
    ) -> Result<()> {
        use crate::model::car::CORNERS;
        let Some((_, first)) = frames.first() else {
            return Ok(());
        };
        if rec.time.is_empty() || first.corners.len() != CORNERS.len() {
            return Ok(());
        }
        let col = |name: &str| rec.get(name);
        let Some([x, y, yaw]) = CAR
            .iter()
            .map(|s| col(s))
            .collect::<Option<Vec<_>>>()
            .and_then(|v| <[&[f64]; 3]>::try_from(v).ok())
        else {
            return Ok(());
        };
        let mut corner: Vec<[&[f64]; 6]> = Vec::new();
        for c in CORNERS {
            let Some(v) = CORNER
                .iter()
                .map(|s| col(&format!("{c}_{s}")))
                .collect::<Option<Vec<_>>>()
                .and_then(|v| <[&[f64]; 6]>::try_from(v).ok())
            else {
                return Ok(());
            };
            corner.push(v);
        }
        let r = &self.rec;
        let n = frames.len();
        // Each frame's record sample: the one nearest in time.
        let at: Vec<usize> = frames
            .iter()
            .map(|(t, _)| {
                let j = rec.time.partition_point(|s| s < t);
                match (j.checked_sub(1), rec.time.get(j)) {
                    (Some(i), Some(s)) if (t - rec.time[i]) < (s - t) => i,
                    (Some(i), None) => i,
                    _ => j.min(rec.time.len() - 1),
                }
            })
            .collect();
        let cg0 = first.body.map_or([0.0; 3], |b| b.cg0);
        let road_z = |f: &Frame3d| f.corners[0].1.road.map_or(0.0, |r| r.0);
        let centre = |f: &Frame3d, j: usize| [cg0[0] + x[j], cg0[1] + y[j], road_z(f)];
        let times = || self.time_column(frames.iter().map(|f| f.0));
        let path = |p: &str| format!("top/{case}/{p}");
        let colour = self.case_colour(case, 255);
        if self.once(&format!("top:{case}")) {
            r.log_static("top", &rerun::ViewCoordinates::FLU())
                .map_err(err)?;
            // The footprint, from this first frame's contact patches in the car's axes.
            let c = centre(first, at[0]);
            let psi = yaw[at[0]];
            let (cs, sn) = (psi.cos(), psi.sin());
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for (_, cf) in &first.corners {
                let p = cf.contact.map_or(c, |p| p.0);
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                let local = [cs * dx + sn * dy, -sn * dx + cs * dy];
                for i in 0..2 {
                    lo[i] = lo[i].min(local[i]);
                    hi[i] = hi[i].max(local[i]);
                }
            }
            r.log_static(
                path("car/body"),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [[
                        (0.5 * (hi[0] + lo[0])) as f32,
                        (0.5 * (hi[1] + lo[1])) as f32,
                        0.0,
                    ]],
                    [[
                        (0.5 * (hi[0] - lo[0]) + 0.4) as f32,
                        (0.5 * (hi[1] - lo[1]) + 0.1) as f32,
                        0.0,
                    ]],
                )
                .with_colors([colour])
                .with_radii([0.02])
                .with_fill_mode(rerun::FillMode::MajorWireframe)
                .with_labels([case])
                .with_show_labels(false),
            )
            .map_err(err)?;
            r.log_static(
                path("car/cg"),
                &rerun::Points3D::new([[0.0f32, 0.0, 0.0]])
                    .with_colors([colour])
                    .with_radii([0.08]),
            )
            .map_err(err)?;
            for e in [follow_top(case), follow_3d(case)] {
                r.log_static(e, &rerun::Points3D::update_fields().with_radii([0.0]))
                    .map_err(err)?;
            }
            r.log_static(
                path("path"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([colour])
                    .with_radii([0.04]),
            )
            .map_err(err)?;
            for (k, (cn, cf)) in first.corners.iter().enumerate() {
                let radius = match (cf.linkage, cf.contact) {
                    (Some(l), Some(c)) => {
                        let d: f64 = (0..3).map(|i| (l.spindle[i] - c.0[i]).powi(2)).sum();
                        d.sqrt()
                    }
                    _ => 0.3,
                };
                let width = cf.patch.map_or(0.2, |p| p.2);
                let up = CORNERS[k].to_uppercase();
                r.log_static(
                    format!("top/{case}/{cn}/tyre"),
                    &rerun::Boxes3D::from_half_sizes([[radius as f32, 0.5 * width as f32, 0.0]])
                        .with_colors([rerun::Color::from_rgb(40, 40, 45)])
                        .with_fill_mode(rerun::FillMode::Solid),
                )
                .map_err(err)?;
                for (e, what, c) in [
                    (
                        "force",
                        "in-plane force",
                        crate::output::palette::TYRE_FORCE,
                    ),
                    ("load", "normal load", crate::output::palette::NORMAL_LOAD),
                ] {
                    r.log_static(
                        format!("top/{case}/{cn}/{e}"),
                        &rerun::Arrows3D::update_fields()
                            .with_colors([rgb(c)])
                            .with_radii([0.025])
                            .with_labels([format!("{up} {what}")])
                            .with_show_labels(false),
                    )
                    .map_err(err)?;
                }
                r.log_static(
                    format!("top/{case}/{cn}/ellipse"),
                    &rerun::LineStrips3D::update_fields()
                        .with_colors([rgb(crate::output::palette::FRICTION_ELLIPSE)])
                        .with_radii([0.012]),
                )
                .map_err(err)?;
            }
            // The styles ahead of the columns in the recording (as `Sink::plots`).
            r.flush_blocking().map_err(err)?;
        }
        // The car's transform.
        let cols = rerun::Transform3D::update_fields()
            .with_many_translation(
                frames
                    .iter()
                    .zip(&at)
                    .map(|(f, &j)| f3(centre(&f.1, j)))
                    .collect::<Vec<_>>(),
            )
            .with_many_quaternion(at.iter().map(|&j| yaw_quat(yaw[j])).collect::<Vec<_>>())
            .columns_of_unit_batches()
            .map_err(err)?;
        r.send_columns(path("car"), [times()], cols).map_err(err)?;
        // The three-quarter view's box about the car.
        let h = FOLLOW_3D_HALF_M;
        let low = 0.45 * cg0[2];
        let corners: Vec<[f32; 3]> = frames
            .iter()
            .zip(&at)
            .flat_map(|(f, &j)| {
                let c = centre(&f.1, j);
                (0..8).map(move |i| {
                    let s = |b: usize| if i >> b & 1 == 1 { h } else { -h };
                    f3([c[0] + s(0), c[1] + s(1), low + s(2)])
                })
            })
            .collect();
        let cols = rerun::Points3D::update_fields()
            .with_positions(corners)
            .columns(vec![8; n])
            .map_err(err)?;
        r.send_columns(follow_3d(case), [times()], cols)
            .map_err(err)?;
        // The top view's rectangle about it.
        let [a, b] = FOLLOW_TOP_HALF_M;
        let corners: Vec<[f32; 3]> = frames
            .iter()
            .zip(&at)
            .flat_map(|(f, &j)| {
                let c = centre(&f.1, j);
                [[a, b], [-a, b], [-a, -b], [a, -b]].map(|d| f3([c[0] + d[0], c[1] + d[1], c[2]]))
            })
            .collect();
        let cols = rerun::Points3D::update_fields()
            .with_positions(corners)
            .columns(vec![4; n])
            .map_err(err)?;
        r.send_columns(follow_top(case), [times()], cols)
            .map_err(err)?;
        // The path so far, carried across batches.
        {
            let mut history = self.paths.lock().map_err(|_| err("path lock"))?;
            let h = history.entry(format!("top:{case}")).or_default();
            let mut strips = Vec::with_capacity(n);
            for (f, &j) in frames.iter().zip(&at) {
                let p = f3(centre(&f.1, j));
                if h.count_seen % PATH_EVERY == 0 {
                    h.push_back(p);
                }
                h.count_seen += 1;
                let mut s: Vec<[f32; 3]> = h.iter().copied().collect();
                if s.last() != Some(&p) {
                    s.push(p);
                }
                strips.push(s);
            }
            super::frames::send_strips(r, &path("path"), times(), strips, 1, None)?;
        }
        for (k, cn) in CORNERS.iter().enumerate() {
            let [fx, fy, fz, toe, px, py] = corner[k];
            let right = k % 2 == 1;
            let at_contact: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| f.1.corners[k].1.contact.map_or([0.0; 3], |c| f3(c.0)))
                .collect();
            let heading: Vec<rerun::Quaternion> = at
                .iter()
                .map(|&j| {
                    let toe = toe[j].to_radians();
                    yaw_quat(yaw[j] + if right { toe } else { -toe })
                })
                .collect();
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(at_contact)
                .with_many_quaternion(heading)
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("top/{case}/{cn}"), [times()], cols)
                .map_err(err)?;
            let s = FORCE_SCALE_M_PER_N;
            for (e, vecs) in [
                (
                    "force",
                    at.iter()
                        .map(|&j| [(fx[j] * s) as f32, (fy[j] * s) as f32, 0.0])
                        .collect::<Vec<_>>(),
                ),
                (
                    "load",
                    at.iter()
                        .map(|&j| [0.0, 0.0, (fz[j] * s) as f32])
                        .collect::<Vec<_>>(),
                ),
            ] {
                let cols = rerun::Arrows3D::from_vectors(vecs)
                    .with_origins(vec![[0.0f32; 3]; n])
                    .columns_of_unit_batches()
                    .map_err(err)?;
                r.send_columns(format!("top/{case}/{cn}/{e}"), [times()], cols)
                    .map_err(err)?;
            }
            let strips: Vec<Vec<[f32; 3]>> = at.iter().map(|&j| ellipse(px[j], py[j])).collect();
            super::frames::send_strips(
                r,
                &format!("top/{case}/{cn}/ellipse"),
                times(),
                strips,
                1,
                None,
            )?;
        }
        Ok(())
    }
}
