//! How the kinematic curves move when a hardpoint moves: the derivatives of every curve at a
//! wheel travel with respect to hardpoint coordinates, by the implicit-function theorem on
//! the linkage's closure equations G(x, p) = 0 (x the pose's state, p the coordinates):
//! dx/dp = −G_x⁻¹·G_p and dc/dp = c_x·dx/dp + c_p. The partial derivatives are central
//! differences of pure functions (no re-solving), so one solve per travel point serves
//! every coordinate.

use nalgebra::{SMatrix, SVector};

use super::curves;
use super::linkage::{Geometry, Solver};
use crate::model::mechanism::HardpointId;

/// The points the linkage is solved from: what a design study may move.
pub const LINKAGE_POINTS: [HardpointId; 9] = [
    HardpointId::LcaF,
    HardpointId::LcaB,
    HardpointId::LcaU,
    HardpointId::UcaF,
    HardpointId::UcaB,
    HardpointId::UcaU,
    HardpointId::TierodC,
    HardpointId::TierodU,
    HardpointId::Spindle,
];

/// One coordinate of a hardpoint, world frame at design (axis 0 = x, 1 = y, 2 = z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Coord {
    pub point: HardpointId,
    pub axis: usize,
}

impl Coord {
    /// Written `TIEROD_C.z`.
    pub fn name(&self) -> String {
        format!("{}.{}", self.point, ["x", "y", "z"][self.axis.min(2)])
    }

    /// Read `TIEROD_C.z`; `None` when the point is not one the linkage is solved from.
    pub fn from_name(s: &str) -> Option<Coord> {
        let (p, a) = s.rsplit_once('.')?;
        let point = HardpointId::from_name(p).filter(|h| LINKAGE_POINTS.contains(h))?;
        let axis = ["x", "y", "z"].iter().position(|x| *x == a)?;
        Some(Coord { point, axis })
    }

    /// Its value in a geometry, m.
    pub fn get(&self, g: &Geometry) -> f64 {
        g.point(self.point).map_or(f64::NAN, |p| p[self.axis])
    }

    /// Set it, m (no effect for a point the linkage is not solved from).
    pub fn set(&self, g: &mut Geometry, v: f64) {
        if let Some(p) = g.point_mut(self.point) {
            p[self.axis] = v;
        }
    }
}

/// Every coordinate of every linkage point, in [`LINKAGE_POINTS`] order, x y z.
pub fn all_coords() -> Vec<Coord> {
    LINKAGE_POINTS
        .iter()
        .flat_map(|&point| (0..3).map(move |axis| Coord { point, axis }))
        .collect()
}

/// The curves at one wheel travel and their derivatives.
#[derive(Debug, Clone)]
pub struct Sensitivity {
    /// Wheel travel from design, m.
    pub travel_m: f64,
    /// The solved pose.
    pub pose: super::linkage::Pose,
    /// Every curve ([`curves::CurveId::ALL`] order).
    pub values: [f64; 10],
    /// Per coordinate (the order asked for), each curve's derivative per metre of the
    /// coordinate (deg/m for angles, m/m for lengths).
    pub d: Vec<[f64; 10]>,
}

type M5 = SMatrix<f64, 5, 5>;

const STEP: f64 = super::step::COORDINATE;

/// The curves and their derivatives at each wheel travel (m, from design) with the rack at
/// `rack` (m), for the coordinates `coords`. An error when the linkage cannot reach a travel.
pub fn sweep(
    g: &Geometry,
    travels: &[f64],
    rack: f64,
    coords: &[Coord],
) -> Result<Vec<Sensitivity>, String> {
    let mut s = Solver::new(g.clone());
    s.set_rack(rack)?;
    // Each coordinate's geometry nudged either way, and its solver (for the closures and
    // poses at a fixed state), built once for all travels.
    let nudged: Vec<(Solver, Solver)> = coords
        .iter()
        .map(|c| {
            let side = |sign: f64| {
                let mut gp = g.clone();
                c.set(&mut gp, c.get(g) + sign * STEP);
                let mut sp = Solver::new(gp);
                sp.set_rack(rack).map(|_| sp)
            };
            Ok((side(1.0)?, side(-1.0)?))
        })
        .collect::<Result<_, String>>()?;
    travels
        .iter()
        .map(|&t| {
            let pose = s.solve_travel(t)?;
            let x = Solver::state(&pose);
            let values = curves::values(g, &pose);
            // ∂G/∂x and ∂c/∂x.
            let mut gx = M5::zeros();
            let mut cx = SMatrix::<f64, 10, 5>::zeros();
            for k in 0..5 {
                let (mut xp, mut xm) = (x, x);
                xp[k] += STEP;
                xm[k] -= STEP;
                let dg = (SVector::from(s.closure(&xp, t)) - SVector::from(s.closure(&xm, t)))
                    / (2.0 * STEP);
                gx.set_column(k, &dg);
                let dc = (SVector::from(curves::values(g, &s.pose_at(&xp)))
                    - SVector::from(curves::values(g, &s.pose_at(&xm))))
                    / (2.0 * STEP);
                cx.set_column(k, &dc);
            }
            let lu = gx.lu();
            let d = nudged
                .iter()
                .map(|(sp, sm)| {
                    let gp = (SVector::from(sp.closure(&x, t)) - SVector::from(sm.closure(&x, t)))
                        / (2.0 * STEP);
                    let cp = (SVector::from(curves::values(&sp.g, &sp.pose_at(&x)))
                        - SVector::from(curves::values(&sm.g, &sm.pose_at(&x))))
                        / (2.0 * STEP);
                    let dx = lu
                        .solve(&(-gp))
                        .ok_or_else(|| format!("the linkage is singular at {t} m of travel"))?;
                    let dc = cx * dx + cp;
                    Ok(std::array::from_fn(|i| dc[i]))
                })
                .collect::<Result<_, String>>()?;
            Ok(Sensitivity {
                travel_m: t,
                pose,
                values,
                d,
            })
        })
        .collect()
}

/// The curves alone at each travel (m) with the rack at `rack` (m).
pub fn curves_at(g: &Geometry, travels: &[f64], rack: f64) -> Result<Vec<[f64; 10]>, String> {
    let mut s = Solver::new(g.clone());
    s.set_rack(rack)?;
    travels
        .iter()
        .map(|&t| Ok(curves::values(g, &s.solve_travel(t)?)))
        .collect()
}
