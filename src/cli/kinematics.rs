//! `wishbone kinematics`: the quasi-static wheel-travel sweep of a URDF corner.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::kinematics;
use wishbone::output;
use wishbone::{Error, Result};

use super::{OutputArgs, ViewArgs};

/// The characteristics plotted by --plot.
const PLOTTED: [&str; 6] = [
    "camber_deg",
    "toe_deg",
    "caster_deg",
    "kpi_deg",
    "spring_motion_ratio",
    "roll_centre_z_m",
];

/// Quasi-static wheel-travel sweep of a double-wishbone URDF.
///
/// Camber, toe, caster, KPI, scrub, trail, recession, motion ratios, wheel rate, roll centre.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone kinematics urdf/quarter_car_double_wishbone.urdf --travel=-0.08:0.08 --csv kin.csv --plot kin.png"
)]
pub struct Args {
    /// URDF file.
    urdf: PathBuf,
    /// Wheel travel range MIN:MAX, m (positive up, bump).
    #[arg(long, default_value = "-0.08:0.08", allow_hyphen_values = true)]
    travel: String,
    /// Number of points.
    #[arg(long, default_value_t = 33)]
    points: usize,
    /// CSV: the sweep; plot: the main characteristics; JSON: the design-position values and
    /// the sweep.
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let travel = &a.travel;
    let (lo, hi) = travel
        .split_once(':')
        .and_then(|(x, y)| Some((x.trim().parse::<f64>().ok()?, y.trim().parse::<f64>().ok()?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite() && x < y)
        .ok_or_else(|| {
            Error::usage(format!(
                "--travel {travel}: expected MIN:MAX in metres with MIN < MAX, e.g. -0.08:0.08"
            ))
        })?;
    if a.points < 2 {
        return Err(Error::usage("--points: at least 2"));
    }
    let m = wishbone::model::urdf::load(&a.urdf)?;
    super::check_outputs(a.out.csv.iter().chain(a.out.plot.iter()))?;
    let kin = |e: String| Error::usage(format!("{}: {e}", a.urdf.display()));
    let d = kinematics::design(&m).map_err(kin)?;
    let rows = kinematics::sweep(&m, lo, hi, a.points).map_err(kin)?;
    let (sink, sink_err) = a.view.open()?;
    if let Some(s) = &sink {
        let (g, poses) = kinematics::poses(&m, &rows).map_err(kin)?;
        let values: Vec<(String, Vec<f64>)> = kinematics::COLUMNS
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, c)| (c.to_string(), rows.iter().map(|r| r.values()[i]).collect()))
            .collect();
        s.kinematics(&m, &poses, &g, &values)?;
    }
    drop(sink);
    if let Some(p) = &a.out.csv {
        output::write_atomic(p, |w| {
            writeln!(w, "{}", kinematics::COLUMNS.join(","))?;
            for r in &rows {
                let v: Vec<String> = r.values().iter().map(|x| format!("{x}")).collect();
                writeln!(w, "{}", v.join(","))?;
            }
            Ok(())
        })?;
    }
    if let Some(p) = &a.out.plot {
        let sigs: Vec<String> = PLOTTED.iter().map(|s| s.to_string()).collect();
        let rec = kinematics::record(&rows);
        output::plot::series(
            p,
            &format!("{} kinematics", m.name),
            "travel_m",
            &[&rec],
            &sigs,
        )?;
    }
    if a.out.json {
        super::print_json(&serde_json::json!({ "design": d, "sweep": rows }));
    } else {
        println!(
            "{}: design position (left wheel; camber + top out, toe + in)",
            m.name
        );
        let v = d.values();
        for (k, x) in kinematics::COLUMNS.iter().zip(v).skip(1) {
            println!("  {k:<22} {}", output::fmt_num(x, 5));
        }
        let (first, last) = (&rows[0], &rows[rows.len() - 1]);
        println!(
            "  over {:+.3} to {:+.3} m: camber {:+.3} to {:+.3} deg, toe {:+.3} to {:+.3} deg",
            lo, hi, first.camber_deg, last.camber_deg, first.toe_deg, last.toe_deg
        );
    }
    super::finish(sink_err)
}
