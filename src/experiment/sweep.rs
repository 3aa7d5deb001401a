//! Parameter sweeps: every point of a scene's `[sweep]` grid × every case × every model,
//! in parallel, with results in a fixed order (identical whatever the thread count).

use super::{compare, simulate};
use crate::error::{Error, Result};
use crate::metrics;
use crate::model::scene::{Scene, SweepSpec};

/// One point × case × model.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub point: usize,
    /// Value of each swept key at this point.
    pub values: Vec<f64>,
    pub case: String,
    pub model: String,
    /// The sweep's metrics, in its order.
    pub metrics: Vec<Option<f64>>,
}

/// The grid's points: the Cartesian product of the axes, last axis fastest.
pub fn points(spec: &SweepSpec) -> Vec<Vec<f64>> {
    let mut pts = vec![Vec::new()];
    for ax in &spec.axes {
        pts = pts
            .into_iter()
            .flat_map(|p| {
                ax.values
                    .iter()
                    .map(move |v| [p.clone(), vec![*v]].concat())
            })
            .collect();
    }
    pts
}

/// Run the sweep of `scene` (loaded again at each point with the point's keys set, after
/// `sets`). `threads` None: all cores.
pub fn run(
    scene: &Scene,
    sets: &[String],
    threads: Option<usize>,
    progress: bool,
) -> Result<(SweepSpec, Vec<Row>)> {
    use rayon::prelude::*;
    let spec = scene.sweep.clone().ok_or_else(|| {
        Error::usage(format!(
            "{}: the scene has no [sweep] table",
            scene.path.display()
        ))
    })?;
    let pts = points(&spec);
    // Every point's scene, validated up front: bad values fail before any run.
    let scenes: Vec<Scene> = pts
        .iter()
        .map(|p| {
            let mut s: Vec<String> = sets.to_vec();
            s.extend(
                spec.axes
                    .iter()
                    .zip(p)
                    .map(|(a, v)| format!("{}={v}", a.key)),
            );
            Scene::load(&scene.path, &s)
        })
        .collect::<Result<_>>()?;
    let signals = simulate::signal_names(&scenes[0].cases[0])?;
    for m in &spec.metrics {
        if !metrics::is_known(m, &signals) {
            return Err(Error::usage(format!(
                "{}: sweep.metrics: unknown metric '{m}'",
                scene.path.display()
            )));
        }
    }
    let mut jobs = Vec::new();
    for (i, sc) in scenes.iter().enumerate() {
        for c in &sc.cases {
            for m in &spec.models {
                jobs.push((i, c.clone(), m.clone()));
            }
        }
    }
    let bar = if progress {
        indicatif::ProgressBar::new(jobs.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let work = || {
        jobs.par_iter()
            .map(|(i, case, model)| {
                let r = if model == "quarter_car" {
                    simulate::run_case(&compare::equivalent_case(case)?.0)?
                } else {
                    simulate::run_case(case)?
                };
                bar.inc(1);
                Ok(Row {
                    point: *i,
                    values: pts[*i].clone(),
                    case: case.name.clone(),
                    model: model.clone(),
                    metrics: spec
                        .metrics
                        .iter()
                        .map(|m| metrics::evaluate(m, &r.record, &r.ctx))
                        .collect(),
                })
            })
            .collect::<Result<Vec<Row>>>()
    };
    let rows = match threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::usage(format!("--threads: {e}")))?
            .install(work)?,
        None => work()?,
    };
    bar.finish_and_clear();
    Ok((spec, rows))
}

/// The (case, model) pairs of a sweep's rows, in first-seen order.
pub fn groups(rows: &[Row]) -> Vec<(String, String)> {
    let mut g: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.case.clone(), r.model.clone());
        if !g.contains(&k) {
            g.push(k);
        }
    }
    g
}

/// The grid axes of a table or heat map: columns from the last axis, rows from the first
/// (one row for a one-axis sweep).
pub fn grid_axes(spec: &SweepSpec) -> (Vec<f64>, Vec<f64>) {
    match spec.axes.len() {
        1 => (spec.axes[0].values.clone(), vec![0.0]),
        _ => (spec.axes[1].values.clone(), spec.axes[0].values.clone()),
    }
}

/// Metric `m` of one (case, model) over the grid: `grid[row][column]` as [`grid_axes`].
pub fn grid(
    spec: &SweepSpec,
    rows: &[Row],
    case: &str,
    model: &str,
    m: usize,
) -> Vec<Vec<Option<f64>>> {
    let (xs, ys) = grid_axes(spec);
    let at = |axis: usize, v: f64| spec.axes[axis].values.iter().position(|x| *x == v);
    let mut g = vec![vec![None; xs.len()]; ys.len()];
    for r in rows.iter().filter(|r| r.case == case && r.model == model) {
        let cell = if spec.axes.len() == 1 {
            at(0, r.values[0]).map(|i| (i, 0))
        } else {
            at(1, r.values[1]).zip(at(0, r.values[0]))
        };
        if let Some((i, j)) = cell {
            g[j][i] = r.metrics[m];
        }
    }
    g
}
