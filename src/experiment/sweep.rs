//! Parameter sweeps: every point of a scene's `[sweep]` grid × every case × every model,
//! in parallel, with results in a fixed order (identical whatever the thread count).

use super::{compare, simulate};
use crate::error::{Error, Result};
use crate::metrics;
use crate::scene::{Scene, SweepSpec};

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

/// One of N parts of a grid: the points whose index is `index` modulo `count` (a fixed
/// assignment, so any shard can be run again alone).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parse `I/N` (0 ≤ I < N).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || {
            Error::usage(format!(
                "--shard {s}: expected I/N with 0 <= I < N, e.g. 0/4"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether point `p` belongs to this shard.
    pub fn holds(&self, p: usize) -> bool {
        p % self.count == self.index
    }

    /// The points of a grid of `total` that this shard runs.
    pub fn points(&self, total: usize) -> Vec<usize> {
        (0..total).filter(|p| self.holds(*p)).collect()
    }
}

/// Run the sweep of `scene` (loaded again at each point with the point's keys set, after
/// `sets`), or only the points of `shard`. `threads` None: all cores.
pub fn run(
    scene: &Scene,
    sets: &[String],
    threads: Option<usize>,
    shard: Option<Shard>,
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
        metrics::check_name(m, &signals).map_err(|why| {
            Error::usage(format!("{}: sweep.metrics: {why}", scene.path.display()))
        })?;
    }
    let mut jobs = Vec::new();
    for (i, sc) in scenes.iter().enumerate() {
        if shard.is_some_and(|s| !s.holds(i)) {
            continue;
        }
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

/// The spread of one metric across the road seeds of a Monte-Carlo sweep, at one point of
/// the other axes, for one case and model.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Values of the axes other than the seed, in their order.
    pub values: Vec<f64>,
    pub case: String,
    pub model: String,
    pub metric: String,
    /// Seeds with the metric available.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for one seed).
    pub std: f64,
    /// 5th and 95th percentiles, linear between order statistics (numpy's default).
    pub p5: f64,
    pub p95: f64,
}

/// Percentile `q` (0–100) of sorted values, linear between order statistics at
/// index q/100·(n − 1).
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let h = q / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The Monte-Carlo summary of a sweep with a `road.seed` axis (empty without one): per point
/// of the other axes × case × model × metric, in order of first appearance.
pub fn summary(spec: &SweepSpec, rows: &[Row]) -> Vec<Summary> {
    let Some(seed) = spec.seed_axis() else {
        return Vec::new();
    };
    let others = |r: &Row| -> Vec<f64> {
        r.values
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != seed)
            .map(|(_, v)| *v)
            .collect()
    };
    let mut keys: Vec<(Vec<f64>, String, String)> = Vec::new();
    for r in rows {
        let k = (others(r), r.case.clone(), r.model.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out = Vec::new();
    for (values, case, model) in keys {
        let group: Vec<&Row> = rows
            .iter()
            .filter(|r| others(r) == values && r.case == case && r.model == model)
            .collect();
        for (m, metric) in spec.metrics.iter().enumerate() {
            let mut x: Vec<f64> = group.iter().filter_map(|r| r.metrics[m]).collect();
            if x.is_empty() {
                continue;
            }
            x.sort_by(f64::total_cmp);
            let n = x.len();
            let mean = x.iter().sum::<f64>() / n as f64;
            let std = if n > 1 {
                (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
            } else {
                0.0
            };
            out.push(Summary {
                values: values.clone(),
                case: case.clone(),
                model: model.clone(),
                metric: metric.clone(),
                n,
                mean,
                std,
                p5: percentile(&x, 5.0),
                p95: percentile(&x, 95.0),
            });
        }
    }
    out
}
