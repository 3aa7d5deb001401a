//! `wishbone assemble`: a car from its corners, written as one URDF.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::model::car;
use wishbone::Result;

/// Assemble a car (cars/*.toml: front and rear left corners, wheelbase, chassis mass, CG and
/// inertia, anti-roll bars) and write it as one URDF with the wb extension.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone assemble cars/passenger.toml --urdf car.urdf && check_urdf car.urdf"
)]
pub struct Args {
    /// Car file (TOML).
    car: PathBuf,
    /// Where to write the car's URDF.
    #[arg(long)]
    urdf: PathBuf,
}

pub fn run(a: Args) -> Result<ExitCode> {
    super::check_outputs([&a.urdf], false)?;
    let (spec, front, rear) = car::read(&a.car)?;
    let bad = |e: String| wishbone::Error::input(wishbone::error::Location::file(&a.car), e);
    let m = wishbone::kinematics::car::assemble(&spec, &front, &rear).map_err(bad)?;
    let st = wishbone::kinematics::car::statics(&spec, &front, &rear, wishbone::model::params::G)
        .map_err(bad)?;
    let text = car::write_urdf(&m);
    wishbone::output::write_atomic(&a.urdf, |w| w.write_all(text.as_bytes()))?;
    let mass: f64 = m.links.iter().map(|l| l.mass).sum();
    say!(
        "{}: car '{}': {} links, {} joints, {} loop closures, {} DoF, {} tyres, {} anti-roll bars, {:.1} kg; written to {}",
        a.car.display(),
        m.name,
        m.links.len(),
        m.joints.len(),
        m.loops.len(),
        m.dof(),
        m.tires.len(),
        m.antiroll_bars.len(),
        mass,
        a.urdf.display()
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
    // The rig's gradients from the statics under a steady 0.1 g (patches held by 200 kN/m).
    let g = wishbone::model::params::G;
    let under = |ax: f64, ay: f64| {
        wishbone::kinematics::car::statics_under(
            &spec,
            &front,
            &rear,
            g,
            Some(wishbone::kinematics::car::RigLoad {
                accel_mps2: [ax * g, ay * g],
                pad_stiffness: wishbone::scene::DEFAULT_PATCH_STIFFNESS,
            }),
        )
        .map_err(bad)
    };
    let (lat, brake) = (under(0.0, 0.1)?, under(-0.1, 0.0)?);
    say!(
        "  on a K&C rig (patches held, steady 0.1 g): roll gradient {:.3} deg/g (front tyres {:+.1}/{:+.1} N); braking pitch gradient {:.3} deg/g (front tyres {:+.1} N each)",
        10.0 * (lat.roll_rad - st.roll_rad).to_degrees(),
        lat.tire_load_n[0] - st.tire_load_n[0],
        lat.tire_load_n[1] - st.tire_load_n[1],
        10.0 * (brake.pitch_rad - st.pitch_rad).to_degrees(),
        brake.tire_load_n[0] - st.tire_load_n[0],
    );
    Ok(ExitCode::SUCCESS)
}
