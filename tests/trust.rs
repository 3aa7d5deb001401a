//! The defences against silent wrong answers: the car is its own mirror, no signal comes from
//! a split step's remainder, bad numbers are refused where they enter, constraints are checked
//! at the answer, merge verifies its parts.

mod common;
use common::*;

use std::collections::BTreeMap;

/// The mirror partner of a signal: the same corner on the other side (fl ↔ fr, rl ↔ rr),
/// and whether the mirror negates it (lateral and roll quantities, read in the car's frame).
fn mirrored(name: &str) -> (String, f64) {
    let swapped = [
        ("fl_", "fr_"),
        ("fr_", "fl_"),
        ("rl_", "rr_"),
        ("rr_", "rl_"),
    ]
    .iter()
    .find_map(|(a, b)| name.strip_prefix(a).map(|rest| format!("{b}{rest}")))
    .unwrap_or_else(|| name.to_string());
    let lateral = name.contains("roll")
        || name.contains("yaw")
        || name.ends_with("_dy_m")
        || name.ends_with("_fy_n")
        || name.starts_with("accel_y");
    (swapped, if lateral { -1.0 } else { 1.0 })
}

/// A bump under the left track and the same bump under the right: every signal of one run
/// equals its mirror partner's in the other (generic over the names, so a new signal is
/// covered), and at rest the two sides read the same in each wheel's own sense.
#[test]
fn the_car_under_a_mirrored_input_gives_mirrored_signals() {
    let run = |track: &str| {
        run_case(
            "scenes/car_bump_one_side.toml",
            "left_bump",
            &["sim.duration_s=0.8", &format!("road.track={track}")],
        )
        .record
    };
    let (l, r) = (run("left"), run("right"));
    assert_eq!(l.names, r.names);
    assert!(l.names.len() > 40, "the car reports its corners' signals");
    let mut all: Vec<(f64, f64, String)> = Vec::new();
    for name in &l.names {
        let (partner, sign) = mirrored(name);
        let a = l.get(name).unwrap();
        let b = r
            .get(&partner)
            .unwrap_or_else(|| panic!("{partner} is recorded"));
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-3);
        let e = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - sign * y).abs())
            .fold(0.0f64, f64::max);
        all.push((e / scale, e, name.clone()));
    }
    all.sort_by(|x, y| y.0.total_cmp(&x.0));
    for (rel, abs, n) in all.iter().take(8) {
        println!("mirror mismatch {n}: {abs:.3e} ({rel:.2e} of its peak)");
    }
    let worst = (all[0].0, all[0].2.clone());
    // The bound: 2e-5 of each signal's peak. Measured 1.3e-5 (toe, 8e-7 deg; loop gap
    // 7.2e-9 m): the order in which rapier's solver visits the loops of the two sides, far
    // inside the loops' own 6e-7 m gap. A sign or frame error is of order 1.
    assert!(
        worst.0 <= 2e-5,
        "{} differs from its mirror by {:.2e} of its peak",
        worst.1,
        worst.0
    );
    // At rest (t = 0) the two sides read the same in their own sense; toe and camber are small.
    for name in l
        .names
        .iter()
        .filter(|n| n.starts_with("fl_") || n.starts_with("rl_"))
    {
        let (partner, sign) = mirrored(name);
        let col = l.get(name).unwrap();
        let peak = col.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-3);
        let (a, b) = (col[0], l.get(&partner).unwrap()[0]);
        assert!(
            (a - sign * b).abs() <= 2e-5 * peak,
            "at rest {name} = {a} but {partner} = {b}"
        );
    }
    for c in ["fl", "fr", "rl", "rr"] {
        for s in ["toe_deg", "camber_deg"] {
            let v = l.get(&format!("{c}_{s}")).unwrap()[0];
            assert!(v.abs() < 1.0, "{c}_{s} = {v} at rest");
        }
    }
}

/// A tidy CSV of one case: its header and rows, less the `case` column.
fn tidy_csv(p: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').skip(1).map(|c| c.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// The numeric leaves of a JSON value, by path.
fn leaves(v: &serde_json::Value, at: String, out: &mut BTreeMap<String, f64>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                leaves(x, format!("{at}/{k}"), out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{at}/{i}"), out);
            }
        }
        serde_json::Value::Number(n) => {
            out.insert(at, n.as_f64().unwrap());
        }
        _ => {}
    }
}

/// A road jump at offsets 0, 1e-12 s, dt/2 and dt − 1e-12 s within a step moves every
/// metric by less than 1 % (a quantity differenced over the split remainder once gave
/// 10¹³ m/s²): on the corner and on the car.
#[test]
fn a_jump_anywhere_in_a_step_changes_no_metric() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let car = root().join("cars/passenger.toml");
    let scenes = [
        format!(
            "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 0.6\ndt_s = 0.001\n\
             [road]\ntype = \"step\"\nheight_m = 0.05\nat_s = AT\n[[case]]\nname = \"corner\"\n",
            urdf.display()
        ),
        format!(
            "[model]\ntype = \"car\"\ncar = \"{}\"\n[sim]\nduration_s = 0.5\ndt_s = 0.001\n\
             [road]\ntype = \"step\"\nheight_m = 0.03\nat_s = AT\ntrack = \"right\"\n\
             [[case]]\nname = \"car\"\n",
            car.display()
        ),
    ];
    for text in scenes {
        let mut runs = Vec::new();
        let mut samples = Vec::new();
        for off in [0.0, 1e-12, 0.5e-3, 1e-3 - 1e-12] {
            let at = 0.1 + off;
            std::fs::write(d.join("s.toml"), text.replace("AT", &format!("{at:.15}"))).unwrap();
            let (code, out, err) =
                wishbone(&["simulate", "s.toml", "--json", "--csv", "run.csv"], d);
            assert_eq!(code, 0, "{err}");
            samples.push(tidy_csv(&d.join("run.csv")));
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            let mut m = BTreeMap::new();
            leaves(&v, String::new(), &mut m);
            runs.push((off, m));
        }
        let (_, base) = &runs[0];
        let peak = base
            .iter()
            .filter(|(k, _)| k.contains("peak_") && k.contains("az_mps2"))
            .map(|(_, v)| *v)
            .fold(0.0f64, f64::max);
        assert!(
            peak > 0.5 && peak < 200.0,
            "a 3–5 cm step gives a peak acceleration of a few m/s², not {peak}"
        );
        let mut bad = Vec::new();
        for (off, m) in &runs[1..] {
            for (k, v0) in base {
                let v = m[k];
                // 1 %, with a floor of 1e-6 (in the metric's unit) for those near zero.
                let tol = 0.01 * v0.abs() + 1e-6;
                // A tyre on a post steps with the road: its force is discontinuous at the
                // jump, and which sample lands first after it moves the RMS of N samples by
                // up to one sample's share, |Δ(rms²)| <= F²/N with F its largest dynamic
                // force. That is the sampling, not the physics: held to that bound.
                // (`rms_dyn_tire_force_n` on a corner, `rms_dyn_fl_tire_force_n` on a car.)
                let wheel = k
                    .rsplit('/')
                    .next()
                    .and_then(|m| m.strip_prefix("rms_dyn_"))
                    .and_then(|m| m.strip_suffix("tire_force_n"));
                if let Some(w) = wheel {
                    // F: the largest dynamic force sampled in any of the runs.
                    let (mut f, mut n) = (0.0f64, 0.0);
                    for (head, rows) in &samples {
                        let col = head
                            .iter()
                            .position(|h| *h == format!("{w}tire_force_n"))
                            .expect("the tyre's force is recorded");
                        let f0 = rows[0][col];
                        f = rows.iter().map(|r| (r[col] - f0).abs()).fold(f, f64::max);
                        n = rows.len() as f64;
                    }
                    // The sampling's share and the 1 % together: a jump on a sample
                    // moves the RMS by the whole share, and the physics after it by a little.
                    if (v * v - v0 * v0).abs() > f * f / n + 2.0 * v0.abs() * tol {
                        bad.push(format!(
                            "jump at +{off:e} s: {k} = {v}, at +0: {v0} (one sample's share: \
                             {:.1})",
                            (v0 * v0 + f * f / n).sqrt() - v0
                        ));
                    }
                    continue;
                }
                if (v - v0).abs() > tol {
                    bad.push(format!("jump at +{off:e} s: {k} = {v}, at +0: {v0}"));
                }
            }
        }
        assert!(bad.is_empty(), "{}", bad.join("\n"));
    }
}

/// A tuning limit that no gains can meet is exit 1, naming the limit, its value at the best
/// gains found and by how much it misses; a limit that holds is said to hold.
#[test]
fn an_infeasible_tuning_limit_is_not_reported_as_tuned() {
    let dir = tempfile::tempdir().unwrap();
    let s = root().join("scenes/seed001_quarter_step.toml");
    let s = s.to_str().unwrap();
    let (code, out, err) = wishbone(
        &[
            "tune",
            s,
            "--max-defl",
            "0.001",
            "--iterations",
            "8",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("no gains found within the limits"), "{err}");
    assert!(
        err.contains("peak_susp_defl_m <= 1.0000e-3") && err.contains("misses by"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let c = &v["constraints"][0];
    assert_eq!(c["holds"], false);
    let (value, limit) = (c["value"].as_f64().unwrap(), c["limit"].as_f64().unwrap());
    assert!(value > limit, "{value} against {limit}");
    assert_eq!(
        value,
        v["after"]["peak_susp_defl_m"].as_f64().unwrap(),
        "the constraint is held against the tuned run itself"
    );
    // A generous limit holds, and says so.
    let (code, out, err) = wishbone(
        &["tune", s, "--max-defl", "0.5", "--iterations", "8"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("limit peak_susp_defl_m <= 5.0000e-1") && out.contains("(holds)"),
        "{out}"
    );
}

const GRID: &str = r#"
name = "grid"
[model]
type = "quarter_car"
preset = "passenger"
[sim]
duration_s = 0.5
dt_s = 0.001
integrator = "zoh"
[road]
type = "step"
height_m = 0.02
at_s = 0.2
[[case]]
name = "passive"
[sweep]
"model.spring_n_per_m" = [15000.0, 25000.0, 35000.0]
"#;

/// merge verifies what it is given: a manifest's shard outside its count, a count of 0, a
/// grid size that is not the scene's, a cell edited, set to NaN or emptied: each refused with
/// one line naming the part (exit 2), never a panic.
#[test]
fn merge_refuses_parts_that_do_not_hold_together() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("g.toml"), GRID).unwrap();
    for i in 0..2 {
        let (code, _, err) = wishbone(
            &[
                "sweep",
                "g.toml",
                "--shard",
                &format!("{i}/2"),
                "--csv",
                &format!("p{i}.csv"),
            ],
            d,
        );
        assert_eq!(code, 0, "{err}");
    }
    let merge = || wishbone(&["merge", "p0.csv", "p1.csv", "--csv", "m.csv"], d);
    let (code, _, err) = merge();
    assert_eq!(code, 0, "{err}");
    let manifest = std::fs::read_to_string(d.join("p1.csv.manifest.json")).unwrap();
    let csv = std::fs::read_to_string(d.join("p1.csv")).unwrap();
    let restore = || {
        std::fs::write(d.join("p1.csv.manifest.json"), &manifest).unwrap();
        std::fs::write(d.join("p1.csv"), &csv).unwrap();
    };
    let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    let with = |k: &str, sub: Option<&str>, v: serde_json::Value| {
        let mut m = m.clone();
        match sub {
            Some(s) => m[k][s] = v,
            None => m[k] = v,
        }
        serde_json::to_string(&m).unwrap()
    };
    let last_row = csv.lines().last().unwrap().to_string();
    let cells: Vec<&str> = last_row.split(',').collect();
    let edit = |cell: &str| {
        let mut c = cells.clone();
        let n = c.len();
        c[n - 1] = cell;
        csv.replace(&last_row, &c.join(","))
    };
    let bumped = format!("{}1", cells[cells.len() - 1]);
    for (manifest_text, csv_text, needle) in [
        (
            with("shard", Some("index"), 5.into()),
            csv.clone(),
            "p1.csv.manifest.json: corrupt manifest: shard 5/2",
        ),
        (
            with("shard", Some("count"), 0.into()),
            csv.clone(),
            "corrupt manifest",
        ),
        (
            with("total_points", None, 1_000_000_000_000u64.into()),
            csv.clone(),
            "2 shards of 1000000000000 points (not 2 of 3)",
        ),
        (
            manifest.clone(),
            edit(&bumped),
            "p1.csv: shard 1/2 is corrupt: its rows changed",
        ),
        (
            manifest.clone(),
            edit("NaN"),
            "'NaN' is not a finite number",
        ),
        (
            manifest.clone(),
            edit(""),
            "p1.csv: shard 1/2 is corrupt: its rows changed",
        ),
    ] {
        std::fs::write(d.join("p1.csv.manifest.json"), &manifest_text).unwrap();
        std::fs::write(d.join("p1.csv"), &csv_text).unwrap();
        let (code, _, err) = merge();
        assert_eq!(code, 2, "{needle}: {err}");
        assert!(err.contains(needle), "{needle} missing: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        restore();
    }
}

/// Numbers that no suspension has, refused where they enter with one line and exit 2.
#[test]
fn absurd_numbers_are_refused_where_they_enter() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let urdf = urdf.to_str().unwrap();
    let iso = root().join("scenes/multibody_iso_c_80.toml");
    let iso = iso.to_str().unwrap();
    for (args, needle) in [
        (
            vec![
                "simulate",
                iso,
                "--set",
                "road.speed_kmh=9223372036854775807",
            ],
            "km/h must be above zero and at most 500",
        ),
        (
            vec!["simulate", iso, "--set", "road.speed_kmh=1e12"],
            "km/h must be above zero and at most 500",
        ),
        (
            vec!["kinematics", urdf, "--travel=-1e20:1e20"],
            "cannot reach",
        ),
        (
            vec!["kinematics", urdf, "--travel=-0.08:5"],
            "m of wheel travel",
        ),
    ] {
        let (code, out, err) = wishbone(&args, d);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains(needle), "{needle} missing: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

/// A URDF that would be misread: limits the wrong way round, a rack slider that no
/// <wb:rack> drives, a mistyped extension namespace. Each refused naming the element.
#[test]
fn urdfs_that_would_be_misread_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(root().join("urdf/corner_separate_damper.urdf")).unwrap();
    let rack = text
        .lines()
        .find(|l| l.contains("<wb:rack"))
        .expect("the real corner has a rack")
        .to_string();
    let limit = text
        .lines()
        .find(|l| l.contains("<limit") && l.contains("lower=\"") && !l.contains("lower=\"0\""))
        .expect("a joint with limits")
        .to_string();
    // The value of attribute `name` in `text` (its first occurrence).
    let attr = |text: &str, name: &str| {
        let after = text
            .split(&format!("{name}=\""))
            .nth(1)
            .expect("the attribute");
        after.split('"').next().unwrap().to_string()
    };
    let (lo, hi) = (attr(&limit, "lower"), attr(&limit, "upper"));
    let swapped = limit
        .replace(&format!("lower=\"{lo}\""), "lower=\"@@\"")
        .replace(&format!("upper=\"{hi}\""), &format!("upper=\"{lo}\""))
        .replace("lower=\"@@\"", &format!("lower=\"{hi}\""));
    let ns = attr(&text, "xmlns:wb");
    for (bad, needle) in [
        (
            text.replace(&limit, &swapped),
            "lower must not exceed upper",
        ),
        (text.replace(&rack, ""), "that no <wb:rack> drives"),
        (
            text.replace(
                &format!("xmlns:wb=\"{ns}\""),
                &format!("xmlns:wb=\"{ns}x\""),
            ),
            "not wishbone's: declare xmlns:wb",
        ),
    ] {
        std::fs::write(d.join("bad.urdf"), &bad).unwrap();
        let (code, out, err) = wishbone(&["check", "bad.urdf"], d);
        assert_eq!(code, 2, "{needle}: {out}{err}");
        assert!(
            err.contains(needle) && err.contains("bad.urdf:"),
            "{needle} missing: {err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

/// Studies that mean nothing: a seed given twice, a seed axis over a road with no randomness.
#[test]
fn meaningless_studies_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (axis, needle) in [
        (
            "\"model.spring_n_per_m\" = [15000.0, 25000.0, 15000.0]",
            "15000 is given twice",
        ),
        ("\"road.seed\" = [1, 2]", "the road has no randomness"),
    ] {
        let text = GRID.replace(
            "\"model.spring_n_per_m\" = [15000.0, 25000.0, 35000.0]",
            axis,
        );
        std::fs::write(d.join("s.toml"), text).unwrap();
        let (code, _, err) = wishbone(&["check", "s.toml"], d);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(needle), "{needle} missing: {err}");
    }
}
