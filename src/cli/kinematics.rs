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
    after_help = "Examples:\n  wishbone kinematics urdf/quarter_car_double_wishbone.urdf --travel=-0.08:0.08 --csv kin.csv --plot kin.png\n  wishbone kinematics urdf/corner_separate_damper.urdf --rack=-0.03:0.03 --plot steer.png"
)]
pub struct Args {
    /// URDF file.
    urdf: PathBuf,
    /// Wheel travel range MIN:MAX, m (positive up, bump).
    #[arg(long, default_value = "-0.08:0.08", allow_hyphen_values = true)]
    travel: String,
    /// Sweep the steering rack instead, over MIN:MAX m of rack travel (the wheel at the
    /// design travel, or at --at-travel): toe, steer angle, camber and the rack ratio.
    #[arg(long, allow_hyphen_values = true)]
    rack: Option<String>,
    /// Wheel travel held during a rack sweep, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    at_travel: f64,
    /// Number of points (2 to 10001).
    #[arg(long, default_value_t = 33)]
    points: usize,
    /// CSV: the sweep; plot: the main characteristics; JSON: the design-position values and
    /// the sweep.
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    view: ViewArgs,
}

/// MIN:MAX in metres.
pub fn range(flag: &str, text: &str, example: &str) -> Result<(f64, f64)> {
    text.split_once(':')
        .and_then(|(x, y)| Some((x.trim().parse::<f64>().ok()?, y.trim().parse::<f64>().ok()?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite() && x < y)
        .ok_or_else(|| {
            Error::usage(format!(
                "{flag} {text}: expected MIN:MAX in metres with MIN < MAX, e.g. {example}"
            ))
        })
}

pub fn run(a: Args) -> Result<ExitCode> {
    let (lo, hi) = range("--travel", &a.travel, "-0.08:0.08")?;
    if let Err(e) = kinematics::check_points(a.points) {
        return Err(Error::usage(format!("--points: {e}")));
    }
    if !a.at_travel.is_finite() {
        return Err(Error::usage("--at-travel: a finite number of metres"));
    }
    let m = wishbone::model::urdf::load(&a.urdf)?;
    if let Some(r) = &a.rack {
        let (lo, hi) = range("--rack", r, "-0.03:0.03")?;
        return run_rack(&a, &m, lo, hi);
    }
    a.out.check(&a.view)?;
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
        s.kinematics(&m, &poses, &g, &values, "travel_mm")?;
    }
    drop(sink);
    if let Some(p) = &a.out.csv {
        write_csv(p, &kinematics::COLUMNS, rows.iter().map(|r| r.values()))?;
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
        say!(
            "{}: design position (left wheel; camber + top out, toe + in)",
            m.name
        );
        let v = d.values();
        for (k, x) in kinematics::COLUMNS.iter().zip(v).skip(1) {
            say!("  {k:<22} {}", output::fmt_num(x, 5));
        }
        let (first, last) = (&rows[0], &rows[rows.len() - 1]);
        say!(
            "  over {:+.3} to {:+.3} m: camber {:+.3} to {:+.3} deg, toe {:+.3} to {:+.3} deg",
            lo,
            hi,
            first.camber_deg,
            last.camber_deg,
            first.toe_deg,
            last.toe_deg
        );
    }
    super::finish(sink_err)
}

/// The rack sweep: steer, toe and camber against rack travel, and the rack ratio.
fn run_rack(
    a: &Args,
    m: &wishbone::model::mechanism::Mechanism,
    lo: f64,
    hi: f64,
) -> Result<ExitCode> {
    a.out.check(&a.view)?;
    let kin = |e: String| Error::usage(format!("{}: {e}", a.urdf.display()));
    let rows = kinematics::rack_sweep(m, lo, hi, a.points, a.at_travel).map_err(kin)?;
    let (sink, sink_err) = a.view.open()?;
    if let Some(s) = &sink {
        let (g, poses) = kinematics::rack_poses(m, &rows, a.at_travel).map_err(kin)?;
        let values: Vec<(String, Vec<f64>)> = kinematics::RACK_COLUMNS
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, c)| (c.to_string(), rows.iter().map(|r| r.values()[i]).collect()))
            .collect();
        s.kinematics(m, &poses, &g, &values, "rack_mm")?;
    }
    drop(sink);
    if let Some(p) = &a.out.csv {
        write_csv(
            p,
            &kinematics::RACK_COLUMNS,
            rows.iter().map(|r| r.values()),
        )?;
    }
    if let Some(p) = &a.out.plot {
        let sigs: Vec<String> = [
            "steer_deg",
            "toe_deg",
            "camber_deg",
            "rack_ratio_mm_per_deg",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let rec = kinematics::rack_record(&rows);
        output::plot::series(p, &format!("{} steering", m.name), "rack_m", &[&rec], &sigs)?;
    }
    if a.out.json {
        super::print_json(&serde_json::json!({ "rack_sweep": rows }));
    } else {
        let mid = &rows[rows.len() / 2];
        let (first, last) = (&rows[0], &rows[rows.len() - 1]);
        say!(
            "{}: rack sweep at {:+.3} m of wheel travel (left wheel; steer + left, toe + in)",
            m.name,
            a.at_travel
        );
        say!(
            "  over {:+.3} to {:+.3} m of rack: steer {:+.3} to {:+.3} deg, toe {:+.3} to {:+.3} deg, camber {:+.3} to {:+.3} deg",
            lo, hi, first.steer_deg, last.steer_deg, first.toe_deg, last.toe_deg, first.camber_deg, last.camber_deg
        );
        say!(
            "  rack ratio {:.3} mm/deg at {:+.3} m ({:.3} at {:+.3}, {:.3} at {:+.3})",
            mid.rack_ratio_mm_per_deg,
            mid.rack_m,
            first.rack_ratio_mm_per_deg,
            first.rack_m,
            last.rack_ratio_mm_per_deg,
            last.rack_m
        );
    }
    super::finish(sink_err)
}

/// A sweep's rows as CSV under its column names (written whole or not at all).
fn write_csv<const N: usize>(
    p: &std::path::Path,
    columns: &[&str; N],
    rows: impl Iterator<Item = [f64; N]>,
) -> Result<()> {
    output::write_atomic(p, |w| {
        writeln!(w, "{}", columns.join(","))?;
        for v in rows {
            let v: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
            writeln!(w, "{}", v.join(","))?;
        }
        Ok(())
    })
}
