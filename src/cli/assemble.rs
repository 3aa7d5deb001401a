//! `wishbone assemble`: a car from its corners, written as one URDF, and its static position.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use wishbone::experiment::assemble::Report;
use wishbone::model::car;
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

/// The summary lines; `written` names where the URDF went.
pub fn say(r: &Report, written: Option<&Path>) {
    let (m, st) = (&r.mech, &r.level);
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
    let (roll, pitch) = r.gradients();
    say!(
        "  on a K&C rig (patches held, steady 0.1 g): roll gradient {:.3} deg/g (front tyres {:+.1}/{:+.1} N); braking pitch gradient {:.3} deg/g (front tyres {:+.1} N each)",
        roll,
        r.lateral.tire_load_n[0] - st.tire_load_n[0],
        r.lateral.tire_load_n[1] - st.tire_load_n[1],
        pitch,
        r.braking.tire_load_n[0] - st.tire_load_n[0],
    );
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
        say(&r, a.urdf.as_deref());
    }
    Ok(ExitCode::SUCCESS)
}
