//! Sharded sweeps and Monte-Carlo roads: parts merged back into exactly the unsharded run,
//! missing and corrupt parts named, summaries against numpy.

mod common;
use common::*;

use std::path::Path;
use std::process::Command;

/// A small lumped grid: 2 × 3 = 6 points × 2 cases.
const GRID: &str = r#"
name = "grid"
[model]
type = "quarter_car"
preset = "passenger"
[sim]
duration_s = 1.0
dt_s = 0.001
integrator = "zoh"
[road]
type = "step"
height_m = 0.02
at_s = 0.2
[[case]]
name = "passive"
[[case]]
name = "skyhook"
controller = { type = "skyhook", c_sky_ns_per_m = 1500.0 }
[sweep]
"model.spring_n_per_m" = [15000.0, 25000.0]
"model.damper_ns_per_m" = { from = 1000.0, to = 3000.0, step = 1000.0 }
"#;

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

/// Stdout without its first line (which carries the wall time).
fn tables(out: &str) -> String {
    out.lines().skip(1).collect::<Vec<_>>().join("\n")
}

#[test]
fn merged_parts_are_byte_identical_to_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "g.toml", GRID);
    let (code, whole, err) = wishbone(
        &[
            "sweep",
            "g.toml",
            "--csv",
            "whole.csv",
            "--plot",
            "whole.png",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let (code, whole_json, _) = wishbone(&["sweep", "g.toml", "--json"], d);
    assert_eq!(code, 0);
    for n in [1usize, 2, 3, 7] {
        let mut parts = Vec::new();
        for i in 0..n {
            let part = format!("n{n}-part-{i}.csv");
            let (code, _, err) = wishbone(
                &[
                    "sweep",
                    "g.toml",
                    "--shard",
                    &format!("{i}/{n}"),
                    "--csv",
                    &part,
                ],
                d,
            );
            assert_eq!(code, 0, "{err}");
            // The shard's log says which points it ran.
            let mine: Vec<String> = (0..6)
                .filter(|p| p % n == i)
                .map(|p| p.to_string())
                .collect();
            assert!(
                err.contains(&format!("shard {i}/{n}: points {}", mine.join(", "))),
                "{err}"
            );
            parts.push(part);
        }
        let merged = format!("merged-{n}.csv");
        let png = format!("merged-{n}.png");
        let mut args = vec!["merge"];
        args.extend(parts.iter().map(|s| s.as_str()));
        args.extend(["--csv", &merged, "--plot", &png]);
        let (code, out, err) = wishbone(&args, d);
        assert_eq!(code, 0, "{n} shards: {err}");
        assert_eq!(
            std::fs::read(d.join("whole.csv")).unwrap(),
            std::fs::read(d.join(&merged)).unwrap(),
            "{n} shards: the merged CSV differs"
        );
        assert_eq!(
            std::fs::read(d.join("whole.png")).unwrap(),
            std::fs::read(d.join(&png)).unwrap(),
            "{n} shards: the heat map differs"
        );
        assert_eq!(
            tables(&whole),
            tables(&out),
            "{n} shards: the tables differ"
        );
        let mut jargs = vec!["merge"];
        jargs.extend(parts.iter().map(|s| s.as_str()));
        jargs.push("--json");
        let (_, json, _) = wishbone(&jargs, d);
        assert_eq!(whole_json, json, "{n} shards: the JSON differs");
    }
}

#[test]
fn missing_doubled_corrupt_and_foreign_parts_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "g.toml", GRID);
    for i in 0..3 {
        let (code, _, err) = wishbone(
            &[
                "sweep",
                "g.toml",
                "--shard",
                &format!("{i}/3"),
                "--csv",
                &format!("p{i}.csv"),
            ],
            d,
        );
        assert_eq!(code, 0, "{err}");
    }
    let merge = |parts: &[&str]| {
        let mut a = vec!["merge"];
        a.extend(parts);
        a.extend(["--csv", "m.csv"]);
        wishbone(&a, d)
    };
    let (code, _, err) = merge(&["p0.csv", "p2.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("shard 1/3 is missing (points 1, 4)"), "{err}");
    assert!(!d.join("m.csv").exists(), "no output from a refused merge");
    let (code, _, err) = merge(&["p0.csv", "p1.csv", "p1.csv", "p2.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("shard 1/3 is given twice"), "{err}");
    // A part cut short (a full disk, a copy interrupted).
    let text = std::fs::read_to_string(d.join("p2.csv")).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    write(d, "p2.csv", &(cut[..cut.len() - 1].join("\n") + "\n"));
    let (code, _, err) = merge(&["p0.csv", "p1.csv", "p2.csv"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("p2.csv: shard 2/3 is corrupt") && err.contains("points 2, 5"),
        "{err}"
    );
    // A part of another scene.
    write(d, "h.toml", &GRID.replace("at_s = 0.2", "at_s = 0.3"));
    let (code, _, err) = wishbone(&["sweep", "h.toml", "--shard", "2/3", "--csv", "q2.csv"], d);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = merge(&["p0.csv", "p1.csv", "q2.csv"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("q2.csv: shard 2/3 belongs to another scene"),
        "{err}"
    );
    // The scene changed after the parts ran.
    let (code, _, _) = wishbone(&["sweep", "g.toml", "--shard", "2/3", "--csv", "p2.csv"], d);
    assert_eq!(code, 0);
    write(
        d,
        "g.toml",
        &GRID.replace("duration_s = 1.0", "duration_s = 1.5"),
    );
    let (code, _, err) = merge(&["p0.csv", "p1.csv", "p2.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("changed since the parts ran"), "{err}");
    // Bad --shard values.
    for bad in ["3/3", "1", "a/b", "0/0"] {
        let (code, _, err) = wishbone(&["sweep", "g.toml", "--shard", bad, "--csv", "x.csv"], d);
        assert_eq!(code, 2, "{bad}");
        assert!(err.contains("expected I/N"), "{err}");
    }
}

/// A shard killed mid-run leaves no part (outputs are written whole or not at all); merging
/// names it, and running it again alone completes the set.
#[test]
fn a_killed_shard_is_named_and_can_be_rerun_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = root().join("scenes/seed002_sweep.toml");
    let s = scene.to_str().unwrap();
    let (code, _, err) = wishbone(&["sweep", s, "--csv", "whole.csv"], d);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = wishbone(&["sweep", s, "--shard", "0/2", "--csv", "p0.csv"], d);
    assert_eq!(code, 0, "{err}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["sweep", s, "--shard", "1/2", "--csv", "p1.csv"])
        .current_dir(d)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!d.join("p1.csv").exists(), "a killed shard leaves no part");
    let (code, _, err) = wishbone(&["merge", "p0.csv", "p1.csv", "--csv", "m.csv"], d);
    assert_eq!(code, 2);
    assert!(err.contains("p1.csv") && err.contains("manifest"), "{err}");
    let (code, _, err) = wishbone(&["merge", "p0.csv", "--csv", "m.csv"], d);
    assert_eq!(code, 2);
    assert!(
        err.contains("shard 1/2 is missing (points 1, 3, 5, 7, 9, 11, 13, 15)"),
        "{err}"
    );
    let (code, _, err) = wishbone(&["sweep", s, "--shard", "1/2", "--csv", "p1.csv"], d);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = wishbone(&["merge", "p0.csv", "p1.csv", "--csv", "m.csv"], d);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(d.join("whole.csv")).unwrap(),
        std::fs::read(d.join("m.csv")).unwrap()
    );
}

/// Mean, sample standard deviation and 5th/95th percentiles across road seeds, against numpy
/// on the same per-seed rows (tests/reference/montecarlo_stats.py).
#[test]
fn monte_carlo_summary_matches_numpy() {
    let ok = Command::new("python3")
        .args(["-c", "import numpy"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "numpy is missing under CI (scripts/test installs it)"
        );
        eprintln!("numpy not installed: skipped outside CI");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "mc.toml",
        r#"
[model]
type = "quarter_car"
preset = "passenger"
[sim]
duration_s = 2.0
dt_s = 0.001
integrator = "zoh"
[road]
type = "iso8608"
class = "C"
speed_kmh = 60.0
[[case]]
name = "passive"
[[case]]
name = "skyhook"
controller = { type = "skyhook", c_sky_ns_per_m = 1500.0 }
[sweep]
"model.damper_ns_per_m" = [1000.0, 2000.0]
"road.seed" = { from = 1, to = 37 }
metrics = ["rms_body_az_mps2", "peak_susp_defl_m"]
"#,
    );
    let (code, out, err) = wishbone(
        &[
            "sweep",
            "mc.toml",
            "--csv",
            "rows.csv",
            "--summary",
            "s.csv",
            "--plot",
            "mc.png",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rms_body_az_mps2 across road seeds"), "{out}");
    let reference = Command::new("python3")
        .arg(root().join("tests/reference/montecarlo_stats.py"))
        .args([d.join("rows.csv").to_str().unwrap(), "seed"])
        .output()
        .unwrap();
    assert!(
        reference.status.success(),
        "{}",
        String::from_utf8_lossy(&reference.stderr)
    );
    let expected: Vec<serde_json::Value> = String::from_utf8_lossy(&reference.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (head, rows) = {
        let mut r = csv::Reader::from_path(d.join("s.csv")).unwrap();
        let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<String>> = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        (head, rows)
    };
    assert_eq!(
        head,
        [
            "damper_ns_per_m",
            "case",
            "model",
            "metric",
            "seeds",
            "mean",
            "std",
            "p5",
            "p95"
        ]
    );
    // 2 damper values × 2 cases × 2 metrics.
    assert_eq!(rows.len(), 8);
    assert_eq!(expected.len(), rows.len());
    for (row, e) in rows.iter().zip(&expected) {
        assert_eq!(row[1], e["case"].as_str().unwrap());
        assert_eq!(row[3], e["metric"].as_str().unwrap());
        assert_eq!(row[4], e["n"].to_string());
        assert_eq!(row[4], "37");
        for (col, k) in [(5, "mean"), (6, "std"), (7, "p5"), (8, "p95")] {
            let (ours, np) = (row[col].parse::<f64>().unwrap(), e[k].as_f64().unwrap());
            assert!(
                (ours - np).abs() <= 1e-12 * np.abs().max(1e-300),
                "{k}: {ours} vs numpy {np} ({row:?})"
            );
        }
    }
    // The seeds are realisations: their spread is real, not zero.
    assert!(rows.iter().all(|r| r[6].parse::<f64>().unwrap() > 0.0));
    // A summary without a seed axis is refused.
    write(d, "g.toml", GRID);
    let (code, _, err) = wishbone(&["sweep", "g.toml", "--summary", "x.csv"], d);
    assert_eq!(code, 2);
    assert!(err.contains("no road.seed axis"), "{err}");
}
