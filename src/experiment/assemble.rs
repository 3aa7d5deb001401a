//! A car assembled from its corners (`wishbone assemble`): the mechanism, its static position
//! on level ground and under a steady 0.1 g on a K&C rig, and the gradients they give.

use std::path::Path;

use serde_json::json;

use crate::kinematics::car::{statics, statics_under, CarStatics, RigLoad};
use crate::model::car;
use crate::model::mechanism::Mechanism;
use crate::Result;

/// A car assembled, with its statics on level ground and under a steady 0.1 g on a K&C rig.
pub struct Report {
    pub mech: Mechanism,
    pub level: CarStatics,
    /// Under 0.1 g lateral (left), and braking at 0.1 g; patches held by the default pads.
    pub lateral: CarStatics,
    pub braking: CarStatics,
}

impl Report {
    pub fn of(file: &Path) -> Result<Report> {
        let (spec, front, rear) = car::read(file)?;
        let bad = |e: String| crate::Error::input(crate::error::Location::file(file), e);
        let mech = crate::kinematics::car::assemble(&spec, &front, &rear).map_err(bad)?;
        let g = crate::model::params::G;
        let level = statics(&spec, &front, &rear, g).map_err(bad)?;
        let under = |ax: f64, ay: f64| {
            statics_under(
                &spec,
                &front,
                &rear,
                g,
                Some(RigLoad {
                    accel_mps2: [ax * g, ay * g],
                    pad_stiffness: crate::scene::DEFAULT_PATCH_STIFFNESS,
                }),
            )
            .map_err(bad)
        };
        Ok(Report {
            lateral: under(0.0, 0.1)?,
            braking: under(-0.1, 0.0)?,
            mech,
            level,
        })
    }

    /// Roll gradient (deg/g) and braking pitch gradient (deg/g) from the 0.1 g loads.
    pub fn gradients(&self) -> (f64, f64) {
        (
            10.0 * (self.lateral.roll_rad - self.level.roll_rad).to_degrees(),
            10.0 * (self.braking.pitch_rad - self.level.pitch_rad).to_degrees(),
        )
    }

    pub fn json(&self, file: &Path) -> serde_json::Value {
        let m = &self.mech;
        let (roll, pitch) = self.gradients();
        json!({
            "file": file,
            "kind": "car",
            "name": m.name,
            "links": m.links.len(),
            "joints": m.joints.len(),
            "loops": m.loops.len(),
            "dof": m.dof(),
            "tires": m.tires.len(),
            "antiroll_bars": m.antiroll_bars.len(),
            "mass_kg": m.links.iter().map(|l| l.mass).sum::<f64>(),
            "statics": self.level,
            "roll_gradient_deg_per_g": roll,
            "braking_pitch_gradient_deg_per_g": pitch,
            "statics_lateral_0_1g": self.lateral,
            "statics_braking_0_1g": self.braking,
        })
    }
}
