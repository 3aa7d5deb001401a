//! `wishbone design`: move a corner's hardpoints to meet target kinematic curves, or print
//! how each curve moves with each hardpoint.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::design::{self, Problem, Study};
use wishbone::kinematics::curves::CurveId;
use wishbone::kinematics::linkage::Geometry;
use wishbone::output;
use wishbone::{Error, Result};

use super::{OutputArgs, ViewArgs};

/// Move hardpoints and bushing rates within bounds so that kinematic curves and compliance
/// gradients meet targets.
///
/// The study file names the corner's URDF, the free coordinates and their bounds (mm) and the
/// free bushing rates (N/m, N·m/rad or a factor), the targets (values, slopes, bands, tables or
/// another corner's curve over a travel range; K&C compliance gradients such as compliance
/// steer in deg/kN and lateral stiffness in N/mm) and the limits (reach beyond the range,
/// ball-joint swing, link lengths, packaging boxes). Exit 1 when the targets cannot all be met.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone design studies/bump_steer.toml --urdf out/designed.urdf --plot out/curves.png\n  wishbone design studies/roll_centre.toml --sensitivity --json\n  wishbone design studies/compliance_steer.toml --urdf out/bushed.urdf"
)]
pub struct Args {
    /// Design study file (TOML).
    study: PathBuf,
    /// Print the sensitivity table instead (every hardpoint coordinate against the study's
    /// target curves over its travel range), and do not solve.
    #[arg(long)]
    sensitivity: bool,
    /// Write the corner's URDF with the moved hardpoints and the free bushing rates (nothing
    /// else changed).
    #[arg(long, value_name = "FILE.urdf")]
    urdf: Option<PathBuf>,
    /// CSV: the curves before and after; plot: the target curves before and after; JSON:
    /// the outcome (or the sensitivity table).
    #[command(flatten)]
    out: OutputArgs,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let study = Study::load(&a.study)?;
    let urdf_err = |e: String| Error::usage(format!("{}: {e}", study.urdf.display()));
    let (m, g) = design::corner(&study)?;
    let mut curves: Vec<CurveId> = Vec::new();
    for t in &study.targets {
        if !curves.contains(&t.curve) {
            curves.push(t.curve);
        }
    }
    if a.sensitivity {
        super::check_outputs(std::iter::empty(), a.out.json)?;
        let t = design::sensitivity_table(&g, &curves, study.travel_m, study.points, study.rack_m)
            .map_err(urdf_err)?;
        if a.out.json {
            super::print_json(&serde_json::to_value(&t).unwrap_or_default());
        } else {
            for l in output::design::sensitivity(&t) {
                say!("{l}");
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    a.out.check(&a.view)?;
    if let Some(p) = &a.urdf {
        output::check_writable(p)?;
    }
    let study_err = |e: String| Error::usage(format!("{}: {e}", a.study.display()));
    let p = Problem::new(&study, g).map_err(study_err)?;
    let o = design::solve(&p).map_err(study_err)?;
    if let Some(path) = &a.urdf {
        let new = design::moved_urdf(&study, &m, &o)?;
        output::write_atomic(path, |w| w.write_all(new.as_bytes()))?;
    }
    if let Some(path) = &a.out.csv {
        let (h, rows) = output::design::table(&o);
        output::csv::write_table(path, &h, &rows)?;
    }
    if let Some(path) = &a.out.plot {
        let (before, after) = output::design::records(&o);
        let sigs: Vec<String> = curves.iter().map(|c| c.name().to_string()).collect();
        output::plot::series(
            path,
            &format!("{}: design study {}", m.name, a.study.display()),
            "travel_m",
            &[&before, &after],
            &sigs,
        )?;
    }
    let (sink, sink_err) = a.view.open()?;
    if let Some(s) = &sink {
        let rows: Vec<f64> = o.travel_m.clone();
        let poses = |g: &Geometry| -> Result<Vec<(f64, wishbone::kinematics::linkage::Pose)>> {
            let mut sv = wishbone::kinematics::linkage::Solver::new(g.clone());
            sv.set_rack(study.rack_m).map_err(urdf_err)?;
            rows.iter()
                .map(|&t| sv.solve_travel(t).map(|p| (t, p)).map_err(urdf_err))
                .collect()
        };
        let after = poses(&o.geometry)?;
        let before = poses(&p.base)?;
        s.design(&m, &study, &o, &before, &after, &p.base)?;
    }
    drop(sink);
    if a.out.json {
        super::print_json(&serde_json::to_value(&o).unwrap_or_default());
    } else {
        for l in output::design::report(&o, &study.urdf.display().to_string()) {
            say!("{l}");
        }
    }
    if let Some(e) = sink_err {
        return Err(e);
    }
    if !o.feasible {
        let missed: Vec<&str> = o
            .targets
            .iter()
            .filter(|t| !t.met)
            .map(|t| t.target.as_str())
            .collect();
        return Err(Error::Expectation(format!(
            "{}: infeasible: {}",
            a.study.display(),
            if missed.is_empty() {
                "a limit is violated".to_string()
            } else {
                format!("{} missed", missed.join(", "))
            }
        )));
    }
    Ok(ExitCode::SUCCESS)
}
