//! `wishbone converge`: a case at dt, dt/2, … against its finest level.

use std::path::PathBuf;
use std::process::ExitCode;

use wishbone::experiment::{converge, simulate};
use wishbone::scene::Scene;
use wishbone::Result;

use super::SetArgs;

/// Run a case at its time step halved again and again; print each level's error against the
/// finest (NRMSE per signal) and the observed order.
///
/// The finest level stands in for the converged answer: a figure that claims accuracy at the
/// scene's dt is read from this table. Output samples are the scene's own at every level.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  wishbone converge scenes/multibody_bump.toml --halvings 4\n  wishbone converge scenes/car_bump_one_side.toml --halvings 3 --json\n  wishbone converge scenes/multibody_bump.toml --halvings 2 --csv out/converge.csv"
)]
pub struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Case to study (default: the first).
    #[arg(long)]
    case: Option<String>,
    /// How many times to halve dt (the finest level is dt/2^halvings), 1 to 6.
    #[arg(long, default_value_t = 4)]
    halvings: usize,
    /// Signals to compare, comma-separated (default: attitude, tyre forces, deflections).
    #[arg(long, value_delimiter = ',')]
    signals: Vec<String>,
    /// Print the study as JSON.
    #[arg(long)]
    json: bool,
    /// Write the study as a CSV table: one row per level and signal (dt_s, signal, nrmse,
    /// nrmse_std, order, steps_per_s).
    #[arg(long)]
    csv: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let sc = Scene::load(&a.scene, &a.set.sets)?;
    simulate::validate(&sc)?;
    let k = match &a.case {
        Some(n) => sc.case_index(n)?,
        None => 0,
    };
    super::check_outputs(a.csv.iter(), a.json)?;
    let s = converge::run(&sc.cases[k], a.halvings, &a.signals)?;
    if let Some(p) = &a.csv {
        let header: Vec<String> = [
            "dt_s",
            "signal",
            "nrmse",
            "nrmse_std",
            "order",
            "steps_per_s",
        ]
        .map(String::from)
        .to_vec();
        let mut rows = Vec::new();
        for (i, l) in s.levels.iter().enumerate() {
            for (j, name) in s.signals.iter().enumerate() {
                rows.push(vec![
                    l.dt_s.to_string(),
                    name.clone(),
                    l.nrmse[j].to_string(),
                    l.nrmse_std[j].to_string(),
                    s.order(i, j).map_or(String::new(), |o| o.to_string()),
                    l.steps_per_s.to_string(),
                ]);
            }
        }
        wishbone::output::csv::write_table(p, &header, &rows)?;
    }
    if a.json {
        super::print_json(&serde_json::to_value(&s).unwrap_or_default());
        return Ok(ExitCode::SUCCESS);
    }
    say!(
        "{}: case '{}', NRMSE against dt = {} s (% of the finest's peak-to-peak, and of its standard deviation); order = log2 of the ratio to the next level",
        sc.path.display(),
        s.case,
        s.levels.last().map_or(0.0, |l| l.dt_s)
    );
    let w = s.signals.iter().map(|n| n.len()).max().unwrap_or(6).max(6);
    let mut head = format!("{:<w$}", "dt [s]");
    for l in &s.levels[..s.levels.len() - 1] {
        head.push_str(&format!(
            "  {:>9}  {:>5}  {:>8}",
            format!("{}", l.dt_s),
            "order",
            "(÷ std)"
        ));
    }
    say!("{head}");
    for (j, name) in s.signals.iter().enumerate() {
        let mut row = format!("{name:<w$}");
        for (i, l) in s.levels[..s.levels.len() - 1].iter().enumerate() {
            let order = s.order(i, j).map_or("—".to_string(), |o| format!("{o:.2}"));
            row.push_str(&format!(
                "  {:>8.4}%  {:>5}  ({:.3}%)",
                100.0 * l.nrmse[j],
                order,
                100.0 * l.nrmse_std[j]
            ));
        }
        say!("{row}");
    }
    let mut speed = format!("{:<w$}", "steps/s");
    for l in &s.levels {
        speed.push_str(&format!("  {:>9.0}  {:>5}  {:>8}", l.steps_per_s, "", ""));
    }
    say!("{speed}");
    Ok(ExitCode::SUCCESS)
}
