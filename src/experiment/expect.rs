//! Scripted tests: every expectation of a scene, evaluated on its cases.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::experiment::simulate::{self, CaseResult};
use crate::metrics;
use crate::scene::Scene;

/// The outcome of one expectation on one case.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub scene: String,
    pub case: String,
    pub metric: String,
    pub value: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub passed: bool,
}

impl Outcome {
    /// One line: `PASS scene/case metric = value (bounds)`.
    pub fn line(&self) -> String {
        let bounds = match (self.min, self.max) {
            (Some(a), Some(b)) => format!("within [{a}, {b}]"),
            (Some(a), None) => format!(">= {a}"),
            (None, Some(b)) => format!("<= {b}"),
            (None, None) => String::new(),
        };
        let v = self
            .value
            .map_or("not available".to_string(), |v| format!("{v:.6e}"));
        format!(
            "{} {}/{} {} = {v} (expected {bounds})",
            if self.passed { "PASS" } else { "FAIL" },
            self.scene,
            self.case,
            self.metric
        )
    }
}

/// Evaluate a scene's expectations on its results (in case order).
pub fn evaluate(scene: &Scene, results: &[CaseResult]) -> Vec<Outcome> {
    let mut out = Vec::new();
    for (_, e) in &scene.expects {
        for r in results {
            if e.case.as_deref().is_some_and(|c| c != r.record.case) {
                continue;
            }
            let value = metrics::evaluate(&e.metric, &r.record, &r.ctx);
            let passed = value
                .is_some_and(|v| e.min.is_none_or(|lo| v >= lo) && e.max.is_none_or(|hi| v <= hi));
            out.push(Outcome {
                scene: scene.name.clone(),
                case: r.record.case.clone(),
                metric: e.metric.clone(),
                value,
                min: e.min,
                max: e.max,
                passed,
            });
        }
    }
    out
}

/// The scene files named by `paths`: files as given, folders by their `.toml` files in name
/// order.
pub fn scene_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| Error::usage(format!("{}: cannot read folder: {e}", p.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "toml"))
                .collect();
            v.sort();
            files.extend(v);
        } else {
            files.push(p.clone());
        }
    }
    Ok(files)
}

/// Run a test suite: every scene of `files` is loaded and validated first (bad input fails
/// before anything runs), then each scene with expectations is run and its outcomes
/// evaluated. `on_scene` sees each scene's results and outcomes (to record or print them) as
/// they come.
pub fn run_suite(
    files: &[impl AsRef<Path>],
    visual_dt: Option<f64>,
    on_scene: impl FnMut(&Scene, &[CaseResult], &[Outcome]) -> Result<()>,
) -> Result<Vec<Outcome>> {
    run_suite_live(files, |_| visual_dt, |_| Ok(None), on_scene)
}

/// [`run_suite`], each scene's runs handed as they compute to the live consumer that
/// `live_for(scene)` gives (if any), its 3D frames every `visual_dt(scene)` s (none: no frames).
pub fn run_suite_live<'a>(
    files: &[impl AsRef<Path>],
    visual_dt: impl Fn(&Scene) -> Option<f64>,
    live_for: impl Fn(&Scene) -> Result<Option<Box<dyn simulate::Live + 'a>>>,
    mut on_scene: impl FnMut(&Scene, &[CaseResult], &[Outcome]) -> Result<()>,
) -> Result<Vec<Outcome>> {
    let scenes: Vec<Scene> = files
        .iter()
        .map(|f| {
            let sc = Scene::load(f.as_ref(), &[])?;
            simulate::validate(&sc)?;
            Ok(sc)
        })
        .collect::<Result<_>>()?;
    let mut out = Vec::new();
    for sc in scenes.iter().filter(|s| !s.expects.is_empty()) {
        let live = live_for(sc)?;
        let results = simulate::run_scene_live(sc, visual_dt(sc), live.as_deref())?;
        let outcomes = evaluate(sc, &results);
        on_scene(sc, &results, &outcomes)?;
        out.extend(outcomes);
    }
    Ok(out)
}
