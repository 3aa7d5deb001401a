//! Studies over a scene: the `[sweep]` grid and the `[optimize]` bounds.

use super::*;

/// A passive-parameter optimisation (`[optimize]`): model keys and their bounds, searched by
/// the GA at each speed.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeSpec {
    pub speeds_kmh: Vec<f64>,
    pub objective: String,
    /// Largest peak suspension deflection allowed (every corner), m.
    pub max_susp_defl_m: Option<f64>,
    /// Largest RMS dynamic tyre load over static load (every wheel).
    pub max_dyn_tire_ratio: Option<f64>,
    /// (model key, min, max).
    pub bounds: Vec<(String, f64, f64)>,
}

/// One swept parameter: a scene key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    pub key: String,
    pub values: Vec<f64>,
}

/// A parameter grid (`[sweep]`): the Cartesian product of its axes.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub axes: Vec<SweepAxis>,
    /// Metrics to report (default: RMS and peak body acceleration, peak deflection).
    pub metrics: Vec<String>,
    /// Models to run for a multibody scene: `multibody` and/or `quarter_car` (its equivalent).
    pub models: Vec<String>,
}

impl SweepSpec {
    /// The Monte-Carlo axis (`road.seed`), when the grid has one.
    pub fn seed_axis(&self) -> Option<usize> {
        self.axes.iter().position(|a| a.key == SEED_KEY)
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RangeSpec {
    from: f64,
    to: f64,
    /// Default 1 (a run of road seeds: `{ from = 1, to = 200 }`).
    #[serde(default = "unit_step")]
    step: f64,
}

fn unit_step() -> f64 {
    1.0
}

/// The sweep key that draws a new road realisation per value: a Monte-Carlo axis.
pub const SEED_KEY: &str = "road.seed";

/// The keys of `[optimize]`.
pub const OPTIMIZE_KEYS: [&str; 5] = [
    "speeds_kmh",
    "objective",
    "max_susp_defl_m",
    "max_dyn_tire_ratio",
    "bounds",
];

/// The keys of `[sweep]` that are not axes (an axis is `"section.key" = [values…]`).
pub const SWEEP_KEYS: [&str; 2] = ["metrics", "models"];

pub(super) fn parse_optimize(src: &Source, t: &toml::Table) -> Result<OptimizeSpec> {
    let at = |k: &str| vec![key("optimize"), key(k)];
    for k in t.keys() {
        if !OPTIMIZE_KEYS.contains(&k.as_str()) {
            return Err(src.error(
                &at(k),
                format!("unknown key; expected one of {}", OPTIMIZE_KEYS.join(", ")),
            ));
        }
    }
    let num = |v: &toml::Value| {
        v.as_float()
            .or(v.as_integer().map(|i| i as f64))
            .filter(|x| x.is_finite())
    };
    let speeds_kmh = match t.get("speeds_kmh") {
        Some(toml::Value::Array(a)) => a
            .iter()
            .map(|v| num(v).filter(|x| *x > 0.0))
            .collect::<Option<Vec<f64>>>()
            .filter(|v| !v.is_empty())
            .ok_or_else(|| src.error(&at("speeds_kmh"), "must be a list of speeds above zero"))?,
        _ => return Err(src.error(&[key("optimize")], "needs speeds_kmh = [...]")),
    };
    let objective = t
        .get("objective")
        .and_then(|v| v.as_str())
        .unwrap_or("wk_rms_body_az_mps2")
        .to_string();
    if ![
        "rms_body_az_mps2",
        "wk_rms_body_az_mps2",
        "rms_cg_az_mps2",
        "wk_rms_cg_az_mps2",
    ]
    .contains(&objective.as_str())
    {
        return Err(src.error(
            &at("objective"),
            format!(
                "unknown objective '{objective}'; expected rms_body_az_mps2 or wk_rms_body_az_mps2 (a car: rms_cg_az_mps2 or wk_rms_cg_az_mps2)"
            ),
        ));
    }
    let limit = |k: &str| -> Result<Option<f64>> {
        match t.get(k) {
            None => Ok(None),
            Some(v) => num(v)
                .filter(|x| *x > 0.0)
                .map(Some)
                .ok_or_else(|| src.error(&at(k), "must be a number above zero")),
        }
    };
    let bt = match t.get("bounds") {
        Some(toml::Value::Table(b)) => b,
        _ => {
            return Err(src.error(
                &[key("optimize")],
                "needs a [optimize.bounds] table of key = [min, max]",
            ))
        }
    };
    let mut bounds = Vec::new();
    for (k, v) in bt {
        let p = vec![key("optimize"), key("bounds"), key(k)];
        let pair = match v {
            toml::Value::Array(a) if a.len() == 2 => (num(&a[0]), num(&a[1])),
            _ => (None, None),
        };
        let (Some(lo), Some(hi)) = pair else {
            return Err(src.error(&p, "must be [min, max] with finite numbers"));
        };
        if lo >= hi {
            return Err(src.error(&p, format!("min {lo} must be below max {hi}")));
        }
        bounds.push((k.clone(), lo, hi));
    }
    if bounds.is_empty() {
        return Err(src.error(&at("bounds"), "names no parameter"));
    }
    Ok(OptimizeSpec {
        speeds_kmh,
        objective,
        max_susp_defl_m: limit("max_susp_defl_m")?,
        max_dyn_tire_ratio: limit("max_dyn_tire_ratio")?,
        bounds,
    })
}

/// The `[sweep]` table; `random_road` says whether any case drives a random road (what a
/// `road.seed` axis varies).
pub(super) fn parse_sweep(
    src: &Source,
    t: &toml::Table,
    cases: &[Case],
    random_road: bool,
) -> Result<SweepSpec> {
    let at = |k: &str| vec![key("sweep"), key(k)];
    let strings = |k: &str| -> Result<Option<Vec<String>>> {
        match t.get(k) {
            None => Ok(None),
            Some(toml::Value::Array(a)) => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(String::from)
                        .ok_or_else(|| src.error(&at(k), "must be a list of strings"))
                })
                .collect::<Result<Vec<_>>>()
                .map(Some),
            Some(_) => Err(src.error(&at(k), "must be a list of strings")),
        }
    };
    let metrics = strings("metrics")?.unwrap_or_else(|| {
        vec![
            "rms_body_az_mps2".into(),
            "peak_body_az_mps2".into(),
            "peak_susp_defl_m".into(),
        ]
    });
    let multibody = cases
        .iter()
        .any(|c| matches!(c.model, ModelSpec::Multibody(_)));
    let models = strings("models")?.unwrap_or_else(|| {
        if multibody {
            vec!["multibody".into(), "quarter_car".into()]
        } else {
            vec!["lumped".into()]
        }
    });
    for m in &models {
        let ok = if multibody {
            m == "multibody" || m == "quarter_car"
        } else {
            m == "lumped"
        };
        if !ok {
            return Err(src.error(
                &at("models"),
                format!(
                    "unknown model '{m}'; expected {}",
                    if multibody {
                        "multibody, quarter_car"
                    } else {
                        "lumped"
                    }
                ),
            ));
        }
    }
    let mut axes = Vec::new();
    for (k, v) in t {
        if SWEEP_KEYS.contains(&k.as_str()) {
            continue;
        }
        let top = k.split('.').next().unwrap_or_default();
        if !["model", "sim", "road", "longitudinal", "steering"].contains(&top) {
            return Err(src.error(&at(k), format!("a swept key must be a model, sim, road, longitudinal or steering key, e.g. \"model.spring_n_per_m\" (or one of {})", SWEEP_KEYS.join(", "))));
        }
        let values = match v {
            toml::Value::Array(a) => a
                .iter()
                .map(|x| {
                    x.as_float()
                        .or(x.as_integer().map(|i| i as f64))
                        .filter(|f| f.is_finite())
                })
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(|| src.error(&at(k), "the values must be finite numbers"))?,
            toml::Value::Table(_) => {
                let r: RangeSpec = typed(src, &at(k), v.clone())?;
                if ![r.from, r.to, r.step].iter().all(|x| x.is_finite()) {
                    return Err(src.error(&at(k), "from, to and step must be finite numbers"));
                }
                if r.step <= 0.0 {
                    return Err(src.error(&at(k), format!("step {} must be above zero", r.step)));
                }
                if r.to < r.from {
                    return Err(src.error(&at(k), format!("to {} is below from {}", r.to, r.from)));
                }
                let n = ((r.to - r.from) / r.step + 1e-9).floor() as usize + 1;
                if n > 10_000 {
                    return Err(src.error(&at(k), format!("{n} values: at most 10000 per axis")));
                }
                (0..n).map(|i| r.from + i as f64 * r.step).collect()
            }
            _ => return Err(src.error(&at(k), "give a list of values or { from, to, step }")),
        };
        if values.is_empty() {
            return Err(src.error(&at(k), "no values"));
        }
        if let Some(d) = values
            .iter()
            .enumerate()
            .find(|(i, v)| values[..*i].contains(v))
        {
            return Err(src.error(
                &at(k),
                format!("{} is given twice: each grid point runs once", d.1),
            ));
        }
        if k == SEED_KEY && !random_road {
            return Err(src.error(
                &at(k),
                "the road has no randomness to vary (a road.seed axis needs type = \"iso8608\")",
            ));
        }
        if k == SEED_KEY
            && values
                .iter()
                .any(|v| *v < 0.0 || v.fract() != 0.0 || *v > 2f64.powi(53))
        {
            return Err(src.error(&at(k), "road seeds must be whole numbers from 0"));
        }
        axes.push(SweepAxis {
            key: k.clone(),
            values,
        });
    }
    if axes.is_empty() {
        return Err(src.error(&[key("sweep")], "names no parameter to sweep"));
    }
    Ok(SweepSpec {
        axes,
        metrics,
        models,
    })
}
