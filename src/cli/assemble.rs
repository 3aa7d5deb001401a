//! `wishbone assemble`: a car from its corners, written as one URDF, and its static position.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;

use wishbone::kinematics::car::{statics, statics_under, CarStatics, RigLoad};
use wishbone::model::car;
use wishbone::model::mechanism::Mechanism;
use wishbone::Result;

/// Assemble a car (cars/*.toml: front and rear left corners, wheelbase, chassis mass, CG and
/// inertia, anti-roll bars), print its static position and its K&C gradients, and write it as
/// one URDF with the wb extension (--urdf).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone assemble cars/passenger.toml\n  wishbone assemble cars/passenger.toml --urdf car.urdf && check_urdf car.urdf\n  wishbone assemble cars/passenger.toml --json"
)]
pub struct Args {
    /// Car file (TOML).
    car: PathBuf,
    /// Where to write the car's URDF (`-` for stdout).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Print the statics as JSON instead.
    #[arg(long)]
    json: bool,
}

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
        let bad = |e: String| wishbone::Error::input(wishbone::error::Location::file(file), e);
        let mech = wishbone::kinematics::car::assemble(&spec, &front, &rear).map_err(bad)?;
        let g = wishbone::model::params::G;
        let level = statics(&spec, &front, &rear, g).map_err(bad)?;
        let under = |ax: f64, ay: f64| {
            statics_under(
                &spec,
                &front,
                &rear,
                g,
                Some(RigLoad {
                    accel_mps2: [ax * g, ay * g],
                    pad_stiffness: wishbone::scene::DEFAULT_PATCH_STIFFNESS,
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

    /// The summary lines; `written` names where the URDF went.
    pub fn say(&self, written: Option<&Path>) {
        let (m, st) = (&self.mech, &self.level);
        let mass: f64 = m.links.iter().map(|l| l.mass).sum();
        say!(
            "car '{}': {} links, {} joints, {} loop closures, {} DoF, {} tyres, {} anti-roll bars, {:.1} kg{}",
            m.name,
            m.links.len(),
            m.joints.len(),
            m.loops.len(),
            m.dof(),
            m.tires.len(),
            m.antiroll_bars.len(),
            mass,
            written.map(|p| format!("; written to {}", p.display())).unwrap_or_default()
        );
        say!(
            "  static on level ground: heave {:+.2} mm, pitch {:+.4}°, roll {:+.4}°; tyre loads fl {:.1}, fr {:.1}, rl {:.1}, rr {:.1} N (front {:.2} %); travels {:+.2}, {:+.2}, {:+.2}, {:+.2} mm",
            1e3 * st.heave_m,
            st.pitch_rad.to_degrees(),
            st.roll_rad.to_degrees(),
            st.tire_load_n[0],
            st.tire_load_n[1],
            st.tire_load_n[2],
            st.tire_load_n[3],
            100.0 * (st.tire_load_n[0] + st.tire_load_n[1]) / st.tire_load_n.iter().sum::<f64>(),
            1e3 * st.travel_m[0],
            1e3 * st.travel_m[1],
            1e3 * st.travel_m[2],
            1e3 * st.travel_m[3]
        );
        let (roll, pitch) = self.gradients();
        say!(
            "  on a K&C rig (patches held, steady 0.1 g): roll gradient {:.3} deg/g (front tyres {:+.1}/{:+.1} N); braking pitch gradient {:.3} deg/g (front tyres {:+.1} N each)",
            roll,
            self.lateral.tire_load_n[0] - st.tire_load_n[0],
            self.lateral.tire_load_n[1] - st.tire_load_n[1],
            pitch,
            self.braking.tire_load_n[0] - st.tire_load_n[0],
        );
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    super::check_outputs(a.urdf.iter(), a.json)?;
    let r = Report::of(&a.car)?;
    if let Some(path) = &a.urdf {
        let text = car::write_urdf(&r.mech);
        wishbone::output::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    }
    if a.json {
        super::print_json(&r.json(&a.car));
    } else {
        say_part!("{}: ", a.car.display());
        r.say(a.urdf.as_deref());
    }
    Ok(ExitCode::SUCCESS)
}
