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
    super::check_outputs([&a.urdf])?;
    let m = car::load(&a.car)?;
    let text = car::write_urdf(&m);
    wishbone::output::write_atomic(&a.urdf, |w| w.write_all(text.as_bytes()))?;
    let mass: f64 = m.links.iter().map(|l| l.mass).sum();
    println!(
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
    Ok(ExitCode::SUCCESS)
}
