//! `wishbone merge`: put a sharded sweep's parts back together.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::output::shard;
use wishbone::Result;

use super::sweep::{report, Outputs};

/// Merge the parts of a sharded sweep into exactly what the unsharded run writes.
///
/// Each part is a CSV written by `wishbone sweep --shard I/N --csv PART.csv` with its manifest
/// beside it. The parts must come from one scene (unchanged since), one set of overrides and
/// one wishbone version; every shard must be there once. A missing or corrupt part is named
/// with its points (exit 2).
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  wishbone sweep scenes/seed002_sweep.toml --shard 0/2 --csv p0.csv\n  wishbone sweep scenes/seed002_sweep.toml --shard 1/2 --csv p1.csv\n  wishbone merge p0.csv p1.csv --csv sweep.csv --plot sweep.png"
)]
pub struct Args {
    /// The parts' CSV files.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    #[command(flatten)]
    out: Outputs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let o = &a.out;
    o.check()?;
    let t0 = std::time::Instant::now();
    let m = shard::merge(&a.parts)?;
    report(&m.scene, &m.spec, &m.rows, o, t0.elapsed().as_secs_f64())
}
