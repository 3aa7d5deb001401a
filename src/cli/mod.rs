//! The command line: one module per subcommand, each with its arguments and a short `run`
//! that loads, calls an experiment and hands the results to outputs. Option groups shared by
//! several subcommands (viewer targets, `--set`) are defined here once.

/// A line of a report (table, summary): to stdout, or to stderr when an output went to `-`.
macro_rules! say {
    ($($t:tt)*) => {
        if $crate::cli::quiet() {} else if $crate::cli::stdout_is_data() { eprintln!($($t)*) } else { println!($($t)*) }
    };
}

/// A progress note to stderr, silenced by `--quiet`.
macro_rules! note {
    ($($t:tt)*) => {
        if !$crate::cli::quiet() { eprintln!($($t)*) }
    };
}

/// [`say!`] without the newline.
macro_rules! say_part {
    ($($t:tt)*) => {
        if $crate::cli::quiet() {} else if $crate::cli::stdout_is_data() { eprint!($($t)*) } else { print!($($t)*) }
    };
}

pub mod assemble;
pub mod bench;
pub mod check;
pub mod compare;
pub mod converge;
pub mod design;
pub mod fmu;
pub mod kc;
pub mod kinematics;
pub mod merge;
pub mod optimize;
pub mod simulate;
pub mod sweep;
pub mod test;
pub mod tune;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use wishbone::output::rerun::{Sink, Target};
use wishbone::{Error, Result};

#[derive(Parser)]
#[command(
    name = "wishbone",
    version,
    about = "Double-wishbone suspension simulator: multibody and lumped quarter/half/full-car models"
)]
#[command(
    after_help = "Examples:\n  wishbone simulate scenes/default.toml --plot out.png\n  wishbone simulate scenes/seed001_quarter_step.toml --csv out.csv --json\n  wishbone simulate scenes/seed003_halfcar_weights.toml --set sim.dt_s=0.0005\n  wishbone check scenes/seed000_fullcar.toml\n  wishbone bench --bushings-only"
)]
pub struct Cli {
    /// Print no report (tables, summaries, progress): only errors and the outputs asked for
    /// (--csv, --json, --plot …).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(Subcommand)]
pub enum Cmd {
    Simulate(simulate::Args),
    Test(test::Args),
    Compare(compare::Args),
    Converge(converge::Args),
    Sweep(sweep::Args),
    Merge(merge::Args),
    Tune(tune::Args),
    Optimize(optimize::Args),
    Check(check::Args),
    Kinematics(kinematics::Args),
    Kc(kc::Args),
    Design(design::Args),
    Bench(bench::Args),
    Assemble(assemble::Args),
    Fmu(fmu::Args),
}

impl Cmd {
    pub fn run(self) -> Result<ExitCode> {
        match self {
            Cmd::Simulate(a) => simulate::run(a),
            Cmd::Test(a) => test::run(a),
            Cmd::Compare(a) => compare::run(a),
            Cmd::Converge(a) => converge::run(a),
            Cmd::Sweep(a) => sweep::run(a),
            Cmd::Merge(a) => merge::run(a),
            Cmd::Tune(a) => tune::run(a),
            Cmd::Optimize(a) => optimize::run(a),
            Cmd::Check(a) => check::run(a),
            Cmd::Kinematics(a) => kinematics::run(a),
            Cmd::Kc(a) => kc::run(a),
            Cmd::Design(a) => design::run(a),
            Cmd::Bench(a) => bench::run(a),
            Cmd::Assemble(a) => assemble::run(a),
            Cmd::Fmu(a) => fmu::run(a),
        }
    }
}

/// The files and the format a command writes its results to.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct OutputArgs {
    /// Write the results as a tidy CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a PNG plot of the results.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `--set KEY=VALUE`, for every case of a scene.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SetArgs {
    /// Override a scene key for every case, e.g. --set model.sprung_mass_kg=300.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Where to send a rerun recording.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ViewArgs {
    /// Save a rerun recording (.rrd).
    #[arg(long, value_name = "FILE.rrd")]
    rrd: Option<PathBuf>,
    /// Start a rerun viewer (needs `rerun` 0.36 on PATH: pip install "rerun-sdk==0.36.*").
    #[arg(long)]
    spawn: bool,
    /// Stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "rerun+http://127.0.0.1:9876/proxy")]
    connect: Option<String>,
}

impl OutputArgs {
    /// [`check_outputs`] for these outputs and the recording's (see [`ViewArgs::to_stdout`]).
    pub fn check(&self, view: &ViewArgs) -> Result<()> {
        view.target()?;
        check_outputs(
            self.csv.iter().chain(&self.plot).chain(view.to_stdout()),
            self.json,
        )
    }
}

impl ViewArgs {
    /// The recording's path when it goes to stdout (`--rrd -`), for the stdout check. Other
    /// recording paths are checked when the recording opens, so that its errors leave the
    /// run's other outputs written.
    pub fn to_stdout(&self) -> Option<&PathBuf> {
        self.rrd.as_ref().filter(|p| p.as_os_str() == "-")
    }

    fn target(&self) -> Result<Option<Target>> {
        let n = self.rrd.is_some() as u8 + self.spawn as u8 + self.connect.is_some() as u8;
        if n > 1 {
            return Err(Error::usage("choose one of --rrd, --spawn and --connect"));
        }
        Ok(if let Some(p) = &self.rrd {
            Some(Target::Save(p.clone()))
        } else if self.spawn {
            wishbone::output::rerun::can_spawn()?;
            Some(Target::Spawn)
        } else {
            self.connect.as_ref().map(|a| Target::Connect(a.clone()))
        })
    }

    /// Open the recording; a failure is kept so the run's other outputs are still written.
    pub fn open(&self) -> Result<(Option<Sink>, Option<Error>)> {
        Ok(match self.target()? {
            None => (None, None),
            Some(t) => match Sink::open("wishbone", &t) {
                Ok(s) => (Some(s), None),
                Err(e) => (None, Some(e)),
            },
        })
    }
}

/// Exit 0, or the recording's error kept while the other outputs were written.
pub fn finish(sink_err: Option<Error>) -> Result<ExitCode> {
    match sink_err {
        Some(e) => Err(e),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// Whether reports are silenced (`--quiet`).
static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `--quiet` was given: no reports, no progress bars.
pub fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

/// Silence the reports (`--quiet`).
pub fn set_quiet(q: bool) {
    QUIET.store(q, std::sync::atomic::Ordering::Relaxed)
}

/// Whether a progress bar should show: stderr is a terminal and not `--quiet`.
pub fn progress() -> bool {
    use std::io::IsTerminal;
    !quiet() && std::io::stderr().is_terminal()
}

/// Whether stdout carries an output's data (a `-` path), so reports go to stderr.
static STDOUT_DATA: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether an output was sent to `-` (stdout).
pub fn stdout_is_data() -> bool {
    STDOUT_DATA.load(std::sync::atomic::Ordering::Relaxed)
}

/// Check that each output file can be written before a long run; at most one output (or
/// `--json`) may go to stdout (`-`), and then the reports go to stderr.
pub fn check_outputs<'a>(paths: impl IntoIterator<Item = &'a PathBuf>, json: bool) -> Result<()> {
    let mut to_stdout: Vec<String> = Vec::new();
    if json {
        to_stdout.push("--json".into());
    }
    for p in paths {
        wishbone::output::check_writable(p)?;
        if p.as_os_str() == "-" {
            to_stdout.push("an output to '-'".into());
        }
    }
    if to_stdout.len() > 1 {
        return Err(Error::usage(format!(
            "{} all want stdout: send all but one to files",
            to_stdout.join(" and ")
        )));
    }
    if to_stdout.len() == 1 && !json {
        STDOUT_DATA.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    Ok(())
}

/// Pretty JSON on stdout.
pub fn print_json(v: &serde_json::Value) {
    println!("{}", serde_json::to_string_pretty(v).unwrap_or_default());
}
