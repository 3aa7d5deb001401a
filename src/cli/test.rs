//! `wishbone test`: the scripted expectations of scenes.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::expect;
use wishbone::output::rerun::visual_dt;
use wishbone::Result;

use super::ViewArgs;

/// Run the expectations of scenes (files or folders of .toml).
///
/// One PASS/FAIL line per expectation and case, then `N passed, M failed`; exit 1 if any
/// failed, 2 on bad input. `--junit FILE` also writes the outcomes as JUnit XML for CI systems.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone test scenes\n  wishbone test scenes/seed002_wishbone_bump.toml scenes/quarter_car_bump.toml\n  wishbone test scenes --junit out/wishbone-junit.xml"
)]
pub struct Args {
    /// Scene files or folders (default: scenes).
    paths: Vec<PathBuf>,
    /// Write the outcomes as a JUnit XML report (`-` for stdout).
    #[arg(long, value_name = "FILE.xml")]
    junit: Option<PathBuf>,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    super::check_outputs(a.junit.iter(), false)?;
    let (sink, sink_err) = a.view.open()?;
    let paths = if a.paths.is_empty() {
        vec![PathBuf::from("scenes")]
    } else {
        a.paths
    };
    let files = expect::scene_files(&paths)?;
    // Each scene's 3D frames within its recording's frame budget.
    let visual_dt = |sc: &wishbone::scene::Scene| sink.as_ref().map(|_| visual_dt(sc));
    // Each scene's mechanisms first, then its runs stream in as they compute.
    let live_for = |sc: &wishbone::scene::Scene| -> wishbone::Result<_> {
        let Some(s) = &sink else { return Ok(None) };
        let prefix = format!("{}/", sc.name);
        s.scene_before(sc, &prefix)?;
        Ok(Some(
            Box::new(s.live(&prefix)) as Box<dyn wishbone::experiment::simulate::Live + '_>
        ))
    };
    let outcomes = expect::run_suite_live(&files, visual_dt, live_for, |sc, results, outcomes| {
        if let Some(s) = &sink {
            s.scene_after(sc, &format!("{}/", sc.name), results)?;
        }
        for o in outcomes {
            say!("{}", o.line());
        }
        Ok(())
    })?;
    if let Some(path) = &a.junit {
        wishbone::output::junit::write(path, &outcomes)?;
    }
    let passed = outcomes.iter().filter(|o| o.passed).count();
    let failed = outcomes.len() - passed;
    say!("{passed} passed, {failed} failed");
    drop(sink);
    super::finish(sink_err)?;
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
