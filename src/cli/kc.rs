//! `wishbone kc`: the kinematics-and-compliance rig of a corner or a car.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use wishbone::experiment::kc;
use wishbone::model::mechanism::Mechanism;
use wishbone::output;
use wishbone::{Error, Result};

use super::{OutputArgs, ViewArgs};

/// The kinematics-and-compliance rig: a corner URDF, a car file or an assembled car URDF with
/// its chassis held and its wheels on pads.
///
/// Kinematic curves over wheel travel with the bushings under the static load, beside the
/// rigid linkage's; compliance gradients at the contact patch (lateral force steer, camber and
/// stiffness; braking steer and recession; traction steer; aligning-moment steer) at static
/// and along the travel, by the nonlinear statics and by the linear elastokinematics; for a
/// car, each axle's ride and roll rates, roll steer and camber and the roll centre's migration.
/// Signs: ISO 8855 and SAE J670 (see the manual's "Bushings and the K&C rig").
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone kc urdf/quarter_car_bushed.urdf\n  wishbone kc urdf/quarter_car_bushed.urdf --csv kc.csv --plot kc.png --json\n  wishbone kc cars/passenger_bushed.toml --rrd kc.rrd"
)]
pub struct Args {
    /// A corner URDF, a car file (.toml) or an assembled car URDF.
    file: PathBuf,
    /// Wheel travel range MIN:MAX of the sweeps, m from static (bump +).
    #[arg(long, default_value = "-0.08:0.08", allow_hyphen_values = true)]
    travel: String,
    /// Points of the kinematic sweep (odd: one at static).
    #[arg(long, default_value_t = 33)]
    points: usize,
    /// Travels at which the compliance gradients are taken again (0: at static only).
    #[arg(long, default_value_t = 9)]
    compliance_points: usize,
    /// The small force of the compliance gradients' central differences, N.
    #[arg(long, default_value_t = 500.0)]
    force: f64,
    /// The small aligning moment, N·m.
    #[arg(long, default_value_t = 50.0)]
    moment: f64,
    /// Without the static load (no gravity, springs or pad loads: the design position and
    /// the test loads alone): the bushings' compliance with no preload in the linkage.
    #[arg(long)]
    unloaded: bool,
    /// CSV: every sweep and gradient (tidy); plot: the report page; JSON: the whole report.
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    view: ViewArgs,
}

/// The mechanism a K&C file describes.
pub fn mechanism(file: &Path) -> Result<Mechanism> {
    if file.extension().is_some_and(|e| e == "urdf") {
        return wishbone::model::urdf::load(file);
    }
    wishbone::kinematics::car::assemble_file(file)
}

/// The folder the mechanism's URDF meshes are found from: the URDF's, or a car file's front
/// corner's.
fn urdf_dir(file: &Path) -> Result<PathBuf> {
    let dir = |p: &Path| p.parent().map(Path::to_path_buf).unwrap_or_default();
    if file.extension().is_some_and(|e| e == "urdf") {
        return Ok(dir(file));
    }
    let (spec, ..) = wishbone::model::car::read(file)?;
    Ok(dir(&dir(file).join(&spec.front)))
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (lo, hi) = super::kinematics::range("--travel", &a.travel, "-0.08:0.08")?;
    if a.points < 3 {
        return Err(Error::usage("--points: at least 3"));
    }
    if a.compliance_points == 1 {
        return Err(Error::usage(
            "--compliance-points: 0 (at static only) or at least 2",
        ));
    }
    for (flag, v) in [("--force", a.force), ("--moment", a.moment)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::usage(format!("{flag} {v}: a load above zero")));
        }
    }
    a.out.check(&a.view)?;
    let m = mechanism(&a.file)?;
    let set = kc::Settings {
        travel_m: (lo, hi),
        points: a.points,
        compliance_points: a.compliance_points,
        force_n: a.force,
        moment_nm: a.moment,
        loaded: !a.unloaded,
        ..kc::Settings::default()
    };
    let bad = |e: String| Error::usage(format!("{}: {e}", a.file.display()));
    let r = kc::run(&m, wishbone::model::params::G, &set).map_err(bad)?;
    let (sink, sink_err) = a.view.open()?;
    if let Some(s) = &sink {
        let steps = kc::recording(&m, wishbone::model::params::G, &set).map_err(bad)?;
        let dir = urdf_dir(&a.file)?;
        s.kc(&m, &steps, &dir)?;
    }
    drop(sink);
    if let Some(p) = &a.out.csv {
        let (head, rows) = output::kc::csv(&r);
        output::csv::write_table(p, &head, &rows)?;
    }
    if let Some(p) = &a.out.plot {
        let recs = output::kc::records(&r);
        let refs: Vec<&wishbone::record::Record> = recs.iter().collect();
        let sigs: Vec<String> = output::kc::PAGE.iter().map(|s| s.to_string()).collect();
        output::plot::series(
            p,
            &format!("{}: K&C rig (dashed: the rigid linkage)", r.name),
            "travel_m",
            &refs,
            &sigs,
        )?;
    }
    if a.out.json {
        super::print_json(&serde_json::to_value(&r).unwrap_or_default());
    } else {
        for l in output::kc::lines(&r) {
            say!("{l}");
        }
    }
    super::finish(sink_err)
}
