//! A left corner's wheel angles in the road's plane as its linkage moves: the steer angle
//! (rad, ISO 8855: positive turning left, the opposite of toe-in) and the inclination to the
//! ground against rack travel and wheel travel, and their slopes: the rack's steering gain,
//! the bump steer and the camber gain that the car's roll turns into roll steer and roll
//! camber (for the bicycle model and the understeer budget).

use super::linkage::{camber_deg, toe_deg, Geometry, Solver};
use crate::model::mechanism::Mechanism;

/// A left corner's linkage, solved at rack and wheel travels.
pub struct CornerAngles {
    solver: Solver,
}

/// The slopes of a left corner's wheel angles at one travel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AngleSlopes {
    /// Steer angle per rack travel along the rack's axis, rad/m (0 without a rack).
    pub steer_per_rack: f64,
    /// Steer angle per wheel travel (bump positive), rad/m: bump steer.
    pub steer_per_travel: f64,
    /// Camber (top out positive) per wheel travel, rad/m: camber gain.
    pub camber_per_travel: f64,
}

impl CornerAngles {
    pub fn new(m: &Mechanism) -> Result<Self, String> {
        Ok(CornerAngles {
            solver: Solver::new(Geometry::from_mechanism(m)?),
        })
    }

    /// Steer angle (rad, left positive) and camber (rad, top out positive) at rack travel
    /// `rack` (m; 0 when the corner has no rack) and wheel travel `travel` (m, bump
    /// positive).
    pub fn at(&mut self, rack: f64, travel: f64) -> Result<(f64, f64), String> {
        if rack != 0.0 {
            self.solver.set_rack(rack)?;
        }
        let p = self.solver.solve_travel(travel);
        if rack != 0.0 {
            self.solver.set_rack(0.0)?;
        }
        let a = p?.spin_axis;
        Ok((-toe_deg(&a).to_radians(), camber_deg(&a).to_radians()))
    }

    /// The slopes at wheel travel `travel` with the rack at zero (central differences).
    pub fn slopes(&mut self, travel: f64, has_rack: bool) -> Result<AngleSlopes, String> {
        use super::step::{central, RACK_M, TRAVEL_M};
        let steer_per_rack = if has_rack {
            central(|x| self.at(x, travel).map(|a| a.0), 0.0, RACK_M)?
        } else {
            0.0
        };
        let steer_per_travel = central(|s| self.at(0.0, s).map(|a| a.0), travel, TRAVEL_M)?;
        let camber_per_travel = central(|s| self.at(0.0, s).map(|a| a.1), travel, TRAVEL_M)?;
        Ok(AngleSlopes {
            steer_per_rack,
            steer_per_travel,
            camber_per_travel,
        })
    }
}
