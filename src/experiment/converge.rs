//! Convergence in the time step: one case run at dt, dt/2, … dt/2^k on the same output
//! samples, each level's error against the finest per signal, and the observed order.
//! Accuracy figures are read against this converged answer, never against the code at
//! other settings of its own solver.

use std::time::Instant;

use super::simulate;
use crate::error::{Error, Result};
use crate::metrics;
use crate::record::Record;
use crate::scene::Case;

/// Signals studied by default, those of them the record has (else every signal).
const PREFERRED: [&str; 17] = [
    "heave_m",
    "pitch_rad",
    "roll_rad",
    "fl_tire_force_n",
    "fr_tire_force_n",
    "rl_tire_force_n",
    "rr_tire_force_n",
    "fl_susp_defl_m",
    "rl_susp_defl_m",
    "body_z_m",
    "body_az_mps2",
    "wheel_z_m",
    "tire_force_n",
    "susp_defl_m",
    "front_force_n",
    "rear_force_n",
    "cg_az_mps2",
];

/// One level of the study.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Level {
    /// Integration step, s.
    pub dt_s: f64,
    /// Per signal (in [`Study::signals`] order): RMS difference from the finest level over
    /// the finest's peak-to-peak (NRMSE, a fraction; 0 at the finest).
    pub nrmse: Vec<f64>,
    /// The same RMS difference over the finest's standard deviation (the stricter
    /// normalisation for a short event in a quiet record: a bump's tyre force).
    pub nrmse_std: Vec<f64>,
    /// Steps per second of wall time (the whole run, recording included).
    pub steps_per_s: f64,
}

/// A convergence study of one case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Study {
    pub case: String,
    pub signals: Vec<String>,
    /// Coarsest first; the last is the reference.
    pub levels: Vec<Level>,
}

impl Study {
    /// The observed order of signal `s` between levels `i` and `i + 1`: log2 of the ratio
    /// of their errors against the finest (None for the last two levels, or a zero error).
    pub fn order(&self, i: usize, s: usize) -> Option<f64> {
        let (a, b) = (
            self.levels.get(i)?.nrmse[s],
            self.levels.get(i + 1)?.nrmse[s],
        );
        (i + 2 < self.levels.len() && a > 0.0 && b > 0.0).then(|| (a / b).log2())
    }
}

/// Run `case` at its dt halved `halvings` times (output samples at the case's own output
/// interval for every level) and compare each level with the finest on `signals` (empty:
/// the preferred signals the record has).
pub fn run(case: &Case, halvings: usize, signals: &[String]) -> Result<Study> {
    if !(1..=6).contains(&halvings) {
        return Err(Error::usage(format!(
            "--halvings {halvings}: must be 1 to 6 (dt/2 to dt/64)"
        )));
    }
    let out_dt = case.sim.dt_s * case.sim.decimation() as f64;
    let mut records: Vec<(f64, Record, f64)> = Vec::new();
    for i in 0..=halvings {
        let mut c = case.clone();
        c.sim.dt_s = case.sim.dt_s / f64::from(1u32 << i);
        c.sim.output_dt_s = Some(out_dt);
        let t = Instant::now();
        let r = simulate::run_case(&c)?;
        let wall = t.elapsed().as_secs_f64();
        records.push((c.sim.dt_s, r.record, c.sim.steps() as f64 / wall.max(1e-9)));
    }
    let finest = &records.last().expect("levels").1;
    let names: Vec<String> = if signals.is_empty() {
        let mut v: Vec<String> = PREFERRED
            .iter()
            .filter(|s| finest.get(s).is_some())
            .map(|s| s.to_string())
            .collect();
        if v.is_empty() {
            v = finest.names.clone();
        }
        v
    } else {
        let unknown: Vec<&String> = signals.iter().filter(|s| finest.get(s).is_none()).collect();
        if !unknown.is_empty() {
            return Err(Error::usage(format!(
                "--signals: {} not a signal of case '{}'; its signals: {}",
                unknown
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                case.name,
                finest.names.join(", ")
            )));
        }
        signals.to_vec()
    };
    let levels = records
        .iter()
        .map(|(dt, rec, sps)| {
            if rec.time.len() != finest.time.len() {
                return Err(Error::usage(format!(
                    "case '{}': dt {dt} s gives {} samples, the finest {}: sim.output_dt_s must be a whole number of steps at every level",
                    case.name,
                    rec.time.len(),
                    finest.time.len()
                )));
            }
            let pairs = || {
                names
                    .iter()
                    .map(|s| (finest.get(s).unwrap_or(&[]), rec.get(s).unwrap_or(&[])))
            };
            Ok(Level {
                dt_s: *dt,
                nrmse: pairs().map(|(f, x)| metrics::nrmse(f, x)).collect(),
                nrmse_std: pairs().map(|(f, x)| metrics::nrmse_std(f, x)).collect(),
                steps_per_s: *sps,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Study {
        case: case.name.clone(),
        signals: names,
        levels,
    })
}
