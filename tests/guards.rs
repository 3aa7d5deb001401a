//! No silent wrong answers: each failure found in review reproduced, now refused or right.
//! Runs that leave what the model can represent stop with the time and a cause (exit 1);
//! options a model cannot honour are refused (exit 2); partial results are named.

mod common;
use common::*;

use std::path::Path;

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

fn urdf() -> String {
    root()
        .join("urdf/quarter_car_double_wishbone.urdf")
        .display()
        .to_string()
}

/// Ten minutes of driving on an ISO class C surface at 80 km/h (the review's run fell
/// through the road at 120.5 s): the wheel stays on the road, the body near its ride height.
#[test]
fn ten_minutes_on_a_surface_road_stay_on_the_road() {
    let r = run_case(
        "scenes/multibody_iso_c_80.toml",
        "passive",
        &["sim.duration_s=600", "sim.output_dt_s=0.01"],
    );
    let t = &r.record.time;
    assert!((t[t.len() - 1] - 600.0).abs() < 1e-9, "ran to the end");
    let peak = |s: &str| {
        r.record
            .get(s)
            .unwrap()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let defl = peak("susp_defl_m");
    // The body follows the road's long waves: hold it to the road under it.
    let bz = r
        .record
        .get("body_z_m")
        .unwrap()
        .iter()
        .zip(r.record.get("road_z_m").unwrap())
        .fold(0.0f64, |m, (b, z)| m.max((b - z).abs()));
    let tire = r.record.get("tire_force_n").unwrap();
    // The tyre carries the corner all the way: its mean is the static load (3.3 kN here)
    // in every minute, which it is not once the wheel has left the road.
    for minute in tire.chunks_exact(6000) {
        let mean = minute.iter().sum::<f64>() / minute.len() as f64;
        assert!(
            (mean / tire[0] - 1.0).abs() < 0.02,
            "mean tyre force {mean} N, static {} N",
            tire[0]
        );
    }
    eprintln!("600 s on ISO C at 80 km/h: peak |body_z − road_z| {bz:.4} m, |defl| {defl:.4} m");
    // Measured 0.05 m and 0.047 m; a wheel through the road falls metres.
    assert!(bz < 0.1 && defl < 0.08, "{bz} {defl}");
}

/// A sampled road shorter than the run is refused before anything runs, naming the case.
#[test]
fn a_profile_shorter_than_the_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "p.csv", "time_s,road_z_m\n0,0\n1,0.01\n2,0.0\n");
    write(
        dir.path(),
        "s.toml",
        "[model]\ntype = \"quarter_car\"\npreset = \"seed001\"\n[sim]\nduration_s = 5.0\ndt_s = 0.001\n[road]\ntype = \"csv\"\nfile = \"p.csv\"\n",
    );
    let (code, _, err) = wishbone(&["simulate", "s.toml"], dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("s.toml") && err.contains("road") && err.contains("ends at t = 2.000 s"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // Within its range the same profile runs.
    let (code, _, err) = wishbone(
        &["simulate", "s.toml", "--set", "sim.duration_s=2"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
}

/// Travel beyond the URDF's joint limits stops the run with the joint, the time and a cause.
#[test]
fn travel_beyond_the_joint_limits_stops_the_run() {
    let (code, _, err) = wishbone(
        &[
            "simulate",
            "scenes/multibody_step_10cm.toml",
            "--set",
            "road.height_m=0.3",
            "--set",
            "road.rise_s=0.1",
        ],
        &root(),
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("diverged at t = 0.5")
            && err.contains("beyond its URDF limits [-0.6, 0.6] rad")
            && err.contains("likely cause"),
        "{err}"
    );
}

/// An instantaneous post step higher than the tyre can deflect: the wheel would be under the
/// road, so the run stops at the step.
#[test]
fn a_wheel_under_the_road_stops_the_run() {
    let (code, _, err) = wishbone(
        &[
            "simulate",
            "scenes/multibody_step_10cm.toml",
            "--set",
            "road.height_m=0.4",
        ],
        &root(),
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("t = 0.500000 s") && err.contains("below the road surface"),
        "{err}"
    );
}

/// `tune --max-defl` on a half car holds both corners to the limit (it was NaN, then 0).
#[test]
fn tune_holds_every_corner_of_a_half_car() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::read_to_string(root().join("scenes/seed003_halfcar_4dof.toml"))
        .unwrap()
        .replace(
            "name = \"mass_1200kg\"",
            "name = \"active\"\ncontroller = { type = \"pid\", kp = 50.0, ki = 2000.0, kd = 0.0, derivative_filter_s = 0.01 }",
        )
        .replace("duration_s = 6.0", "duration_s = 2.0");
    write(dir.path(), "h.toml", &scene);
    let (code, out, err) = wishbone(
        &[
            "tune",
            "h.toml",
            "--max-defl",
            "0.02",
            "--max-force",
            "2000",
            "--iterations",
            "15",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The reported deflection is the larger of the two corners', from the run itself:
    // simulate the tuned gains and read both corners from the CSV.
    let after = &v["after"];
    let defl = after["peak_susp_defl_m"]
        .as_f64()
        .expect("a number, not NaN");
    let pid = format!(
        "controller = {{ type = \"pid\", kp = {}, ki = {}, kd = {}, derivative_filter_s = 0.01, limit_n = 2000.0 }}",
        after["kp"], after["ki"], after["kd"]
    );
    let check = scene.replace(
        "controller = { type = \"pid\", kp = 50.0, ki = 2000.0, kd = 0.0, derivative_filter_s = 0.01 }",
        &pid,
    );
    write(dir.path(), "c.toml", &check);
    let (code, _, err) = wishbone(&["simulate", "c.toml", "--csv", "c.csv"], dir.path());
    assert_eq!(code, 0, "{err}");
    let mut r = csv::Reader::from_path(dir.path().join("c.csv")).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let cols: Vec<usize> = ["front_susp_defl_m", "rear_susp_defl_m"]
        .iter()
        .map(|c| head.iter().position(|h| h == c).unwrap())
        .collect();
    let mut peak = 0.0f64;
    for rec in r.records() {
        let rec = rec.unwrap();
        for &c in &cols {
            peak = peak.max(rec[c].parse::<f64>().unwrap().abs());
        }
    }
    eprintln!("tuned half car: reported {defl} m, both corners' peak {peak} m");
    assert!((defl - peak).abs() < 1e-9, "{defl} vs {peak}");
}

const OPT2: &str = r#"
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
seed = 2
[[case]]
name = "light"
set = { "model.sprung_mass_kg" = 250.0 }
[[case]]
name = "heavy"
set = { "model.sprung_mass_kg" = 450.0 }
[optimize]
speeds_kmh = [60.0]
objective = "rms_body_az_mps2"
[optimize.bounds]
"model.damper_ns_per_m" = [200.0, 6000.0]
"#;

/// `optimize` works on every case (it optimised the first only), or on the one named.
#[test]
fn optimize_covers_every_case_or_the_one_named() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "o.toml", OPT2);
    let args = [
        "optimize",
        "o.toml",
        "--population",
        "8",
        "--generations",
        "4",
        "--json",
    ];
    let (code, out, err) = wishbone(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let best = |c: &str| {
        v[c]["60"]["best"]["model.damper_ns_per_m"]
            .as_f64()
            .unwrap()
    };
    let base = |c: &str| v[c]["60"]["baseline_objective"].as_f64().unwrap();
    // Each case is its own problem: the heavier body has its own baseline and optimum.
    assert!(base("light") != base("heavy"), "{v}");
    assert!(best("light") != best("heavy"), "{v}");
    assert_eq!(v["light"]["60"]["failed_evaluations"].as_u64(), Some(0));
    let (code, out, err) = wishbone(&[&args[..], &["--case", "heavy"]].concat(), dir.path());
    assert_eq!(code, 0, "{err}");
    let one: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(one["60"]["best"], v["heavy"]["60"]["best"]);
    let (code, _, err) = wishbone(&[&args[..], &["--case", "nope"]].concat(), dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("--case nope: no such case"), "{err}");
}

/// GA evaluations that fail are counted; a run where most fail is an error, not a result.
#[test]
fn optimize_fails_when_most_evaluations_fail() {
    let dir = tempfile::tempdir().unwrap();
    // Tyres this stiff need a far smaller step than RK4 at 1 ms: every evaluation is refused.
    let bad = OPT2
        .replace("integrator = \"zoh\"", "integrator = \"rk4\"")
        .replace(
            "\"model.damper_ns_per_m\" = [200.0, 6000.0]",
            "\"model.tire_n_per_m\" = [1e9, 1e10]",
        );
    write(dir.path(), "b.toml", &bad);
    let (code, _, err) = wishbone(
        &[
            "optimize",
            "b.toml",
            "--case",
            "light",
            "--population",
            "4",
            "--generations",
            "1",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("of 8 GA evaluations failed") && err.contains("sim.dt_s"),
        "{err}"
    );
}

/// `compare` derives the equivalent 2-DOF of each case from that case (it printed the first
/// case's for every case).
#[test]
fn compare_gives_each_case_its_own_equivalent() {
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 0.5\ndt_s = 0.001\n[road]\ntype = \"step\"\nheight_m = 0.01\nat_s = 0.1\n[[case]]\nname = \"light\"\nset = {{ \"model.chassis_mass_kg\" = 250.0 }}\n[[case]]\nname = \"heavy\"\nset = {{ \"model.chassis_mass_kg\" = 450.0 }}\n",
        urdf()
    );
    write(dir.path(), "c.toml", &scene);
    let (code, out, err) = wishbone(&["compare", "c.toml", "--json"], dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ms = |c: &str| v[c]["equivalent"]["sprung_mass_kg"].as_f64().unwrap();
    // The chassis masses differ by 200 kg; so do the derived sprung masses.
    assert!(
        (ms("heavy") - ms("light") - 200.0).abs() < 1e-6,
        "{} {}",
        ms("light"),
        ms("heavy")
    );
    assert!(
        v.get("equivalent").is_none(),
        "no single equivalent to show"
    );
    let (code, out, _) = wishbone(&["compare", "c.toml"], dir.path());
    assert_eq!(code, 0);
    assert_eq!(
        out.matches("equivalent 2-DOF from the URDF").count(),
        2,
        "{out}"
    );
}

/// `bench` runs from an installed binary in any folder (it read the source tree's URDF), and
/// gives the rows the manual's table names (read from its Performance chapter here), each
/// with its time ratio to the first row of the same run.
#[test]
fn bench_runs_from_an_installed_binary() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("wishbone");
    std::fs::copy(env!("CARGO_BIN_EXE_wishbone"), &bin).unwrap();
    // Installed with its FMU library beside it (the fmu_corner_reference row loads it).
    std::fs::copy(fmu_library(), dir.path().join("libwishbone_fmu.so")).unwrap();
    let out = std::process::Command::new(&bin)
        .args(["bench", "--reps", "1", "--json"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let manual = std::fs::read_to_string(root().join("docs/src/performance.md")).unwrap();
    let table: Vec<&str> = manual
        .lines()
        .skip_while(|l| !l.starts_with("| plant | steps/s"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| l[2..].split([' ', '|']).next().unwrap())
        .collect();
    assert!(table.len() >= 10, "the manual's bench table: {table:?}");
    let mut rows: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    rows.retain(|r| {
        ![
            "multibody_recorded_rrd",
            "ratio_to_mujoco",
            "ratio_to_library_step",
            "design",
            "bushings",
            "explain",
        ]
        .contains(r)
    });
    let mut named = table.clone();
    named.sort();
    rows.sort();
    assert_eq!(rows, named, "bench rows against the manual's table");
    let base = v["quarter_car"]["run_10s_s"].as_f64().unwrap();
    for row in &table {
        let r = &v[*row];
        assert!(r["steps_per_s"].as_f64().unwrap() > 0.0, "{row}: {r}");
        if let Some(ratio) = r["ratio_to_quarter_car_rk4"].as_f64() {
            let run = r["run_10s_s"].as_f64().unwrap();
            assert!((ratio * base / run - 1.0).abs() < 1e-9, "{row}: {r}");
        }
    }
    assert!(v["multibody_recorded_rrd"]["steps_per_s"].as_f64().unwrap() > 0.0);
    // The car's rows against MuJoCo's car, the corner's against MuJoCo's corner.
    let ratios = v["ratio_to_mujoco"].as_object().unwrap();
    assert!(
        ratios.contains_key("multibody_full_car") && ratios.contains_key("multibody_reference")
    );
    for (row, ratio) in ratios {
        let engine = if row.starts_with("multibody_full_car") {
            "mujoco_full_car"
        } else {
            "mujoco_corner"
        };
        let mujoco = v[engine]["steps_per_s"].as_f64().unwrap();
        let sps = v[row]["steps_per_s"].as_f64().unwrap();
        assert!(
            (ratio.as_f64().unwrap() * mujoco / sps - 1.0).abs() < 1e-9,
            "{row}"
        );
    }
    // The design rows: the manual's second table, each ratio to its baseline in this run, and
    // the study converged.
    let design_table: Vec<&str> = manual
        .lines()
        .skip_while(|l| !l.starts_with("| benchmark | seconds"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| l[2..].split([' ', '|']).next().unwrap())
        .collect();
    let d = v["design"].as_array().unwrap();
    let names: Vec<&str> = d.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names, design_table,
        "design bench rows against the manual's table"
    );
    let base = d[0]["seconds"].as_f64().unwrap();
    for r in d {
        let ratio = r["ratio_to_kinematics_sweep"].as_f64().unwrap();
        assert!(
            (ratio * base / r["seconds"].as_f64().unwrap() - 1.0).abs() < 1e-9,
            "{r}"
        );
    }
    assert!(
        d[2]["detail"].as_str().unwrap().ends_with("targets met"),
        "{}",
        d[2]
    );
    // The bushings' rows: the manual's third table, the bushed corner's ratio to the rigid
    // one measured in this run.
    let bushings_table: Vec<&str> = manual
        .lines()
        .skip_while(|l| !l.starts_with("| bushings benchmark"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| l[2..].split([' ', '|']).next().unwrap())
        .collect();
    let b = v["bushings"].as_array().unwrap();
    let names: Vec<&str> = b.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names, bushings_table,
        "bushings bench rows against the manual's table"
    );
    let rigid = b
        .iter()
        .find(|r| r["name"] == "multibody_reference_rigid")
        .unwrap();
    for r in b.iter().filter(|r| r["unit"] == "steps/s") {
        let ratio = r["ratio_to_rigid"].as_f64().unwrap();
        let want = r["value"].as_f64().unwrap() / rigid["value"].as_f64().unwrap();
        assert!((ratio / want - 1.0).abs() < 1e-9, "{r}");
    }
    // The explain rows: the manual's third table, each ratio to compare in this run.
    let explain_table: Vec<&str> = manual
        .lines()
        .skip_while(|l| !l.starts_with("| benchmark | seconds | ratio to compare"))
        .skip(2)
        .take_while(|l| l.starts_with("| "))
        .map(|l| l[2..].split([' ', '|']).next().unwrap())
        .collect();
    let e = v["explain"].as_array().unwrap();
    let names: Vec<&str> = e.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names, explain_table,
        "explain bench rows against the manual's table"
    );
    let base = e[0]["seconds"].as_f64().unwrap();
    for r in e {
        let ratio = r["ratio_to_compare"].as_f64().unwrap();
        assert!(
            (ratio * base / r["seconds"].as_f64().unwrap() - 1.0).abs() < 1e-9,
            "{r}"
        );
    }
}

/// A small deterministic generator for the mutations below (no test randomness).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Mutate a text: a number pushed to an extreme, a line dropped or doubled, or the file cut.
fn mutate(text: &str, rng: &mut Lcg) -> String {
    const EXTREMES: [&str; 9] = [
        "0", "-1", "1e308", "-1e308", "nan", "inf", "1e-300", "3", "-0.5",
    ];
    let lines: Vec<&str> = text.lines().collect();
    match rng.below(4) {
        0 => {
            // Replace one number.
            let spans: Vec<(usize, usize)> = {
                let b = text.as_bytes();
                let mut v = Vec::new();
                let mut i = 0;
                while i < b.len() {
                    if b[i].is_ascii_digit() {
                        let s = i;
                        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                            i += 1;
                        }
                        v.push((s, i));
                    }
                    i += 1;
                }
                v
            };
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[rng.below(spans.len())];
            format!(
                "{}{}{}",
                &text[..a],
                EXTREMES[rng.below(EXTREMES.len())],
                &text[b..]
            )
        }
        1 => {
            let k = rng.below(lines.len().max(1));
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        2 => {
            let k = rng.below(lines.len().max(1));
            let mut v = lines.clone();
            if let Some(l) = lines.get(k) {
                v.insert(k, l);
            }
            v.join("\n")
        }
        _ => {
            let mut cut = rng.below(text.len().max(1));
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
    }
}

/// Random mutations of the shipped URDFs, car files and scenes never panic: every run ends in
/// exit 0, 1 or 2, a failure is one line that starts with `error:`, and a run that exits 0
/// reports finite metrics of physical size (no acceleration beyond 1e5 m/s²). Every file a
/// scene reads (the URDFs, the car file) sits beside the mutants, so a mutant fails on its
/// mutation, not on a missing file.
#[test]
fn mutated_inputs_end_in_a_clear_exit() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Lcg(20261214);
    let mut files: Vec<std::path::PathBuf> = ["scenes", "urdf", "cars"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root().join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let mut by_code = [0usize; 3];
    for sub in ["scenes", "urdf", "cars"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
    }
    for sub in ["urdf", "cars"] {
        for e in std::fs::read_dir(root().join(sub)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, dir.path().join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
    for (n, f) in files.iter().cycle().take(12 * files.len()).enumerate() {
        let text = std::fs::read_to_string(f).unwrap();
        let mutant = mutate(&text, &mut rng);
        let ext = f.extension().unwrap().to_str().unwrap();
        let is_car = f.parent().is_some_and(|p| p.ends_with("cars"));
        // Scenes name their URDF or car relative to themselves: keep them beside copies.
        let name = format!("m{n}.{ext}");
        let folder = if is_car {
            "cars"
        } else if ext == "toml" {
            "scenes"
        } else {
            "urdf"
        };
        let path = dir.path().join(folder).join(&name);
        std::fs::write(&path, &mutant).unwrap();
        // A car file is read through a scene that drives it.
        let target = if is_car {
            let s = dir.path().join("scenes").join(format!("car{n}.toml"));
            std::fs::write(
                &s,
                format!(
                    "[model]\ntype = \"car\"\ncar = \"../cars/{name}\"\n[sim]\nduration_s = 0.05\n\
                     dt_s = 0.001\n[road]\ntype = \"step\"\nheight_m = 0.02\nat_s = 0.01\n\
                     [[case]]\nname = \"c\"\n"
                ),
            )
            .unwrap();
            s
        } else {
            path.clone()
        };
        let p = target.to_str().unwrap();
        // `check` for every mutant; a short `simulate` for every third scene and every car.
        let mut runs = vec![vec!["check", p]];
        if (ext == "toml" && n % 3 == 0) || is_car {
            runs.push(vec![
                "simulate",
                p,
                "--set",
                "sim.duration_s=0.05",
                "--json",
            ]);
        }
        for args in runs {
            let (code, out, err) = wishbone(&args, dir.path());
            assert!(
                (0..=2).contains(&code),
                "{args:?} on a mutant of {}: exit {code}\n{err}\n--- mutant ---\n{mutant}",
                f.display()
            );
            assert!(!err.contains("panicked"), "{args:?}: {err}\n{mutant}");
            if code != 0 {
                let last = err.trim_end().lines().last().unwrap_or("");
                assert!(
                    last.starts_with("error: "),
                    "{args:?}: {err}\n--- mutant ---\n{mutant}"
                );
            } else if args[0] == "simulate" {
                let v: serde_json::Value = serde_json::from_str(&out)
                    .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"));
                for (case, m) in v.as_object().unwrap() {
                    for (k, x) in m.as_object().unwrap() {
                        if let Some(x) = x.as_f64() {
                            let sane = x.is_finite() && !(k.contains("az_mps2") && x.abs() > 1e5);
                            assert!(
                                sane,
                                "{args:?}: case {case}: {k} = {x} with exit 0\n--- mutant ---\n{mutant}"
                            );
                        }
                    }
                }
            }
            by_code[code as usize] += 1;
        }
    }
    eprintln!(
        "mutants: exit 0 ×{}, 1 ×{}, 2 ×{}",
        by_code[0], by_code[1], by_code[2]
    );
    assert!(by_code[2] > 0 && by_code[0] > 0, "{by_code:?}");
}

/// The design-study vocabulary: every key (with the table it sits in) and every value of the
/// shipped studies (studies/*.toml), with the study format's other keys
/// (docs/src/design.md) and values at the edges, to build mutants from.
struct StudyWords {
    /// (table header or "" for the top level, key).
    keys: Vec<(String, String)>,
    /// Values as TOML writes them.
    values: Vec<String>,
    headers: Vec<String>,
}

impl StudyWords {
    fn of(texts: &[String]) -> StudyWords {
        fn walk(t: &toml::Table, table: &str, w: &mut StudyWords) {
            for (k, v) in t {
                match v {
                    toml::Value::Table(sub) => {
                        let h = if table.is_empty() {
                            k.clone()
                        } else {
                            format!("{table}.{k}")
                        };
                        w.headers.push(format!("[{h}]"));
                        walk(sub, &h, w);
                    }
                    toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
                        let h = if table.is_empty() {
                            k.clone()
                        } else {
                            format!("{table}.{k}")
                        };
                        w.headers.push(format!("[[{h}]]"));
                        for x in a {
                            walk(x.as_table().unwrap(), &h, w);
                        }
                    }
                    leaf => {
                        w.keys.push((table.to_string(), k.clone()));
                        w.values.push(leaf.to_string());
                        if let toml::Value::Array(a) = leaf {
                            w.values.extend(a.iter().map(|x| x.to_string()));
                        }
                    }
                }
            }
        }
        let mut w = StudyWords {
            keys: Vec::new(),
            values: Vec::new(),
            headers: Vec::new(),
        };
        for t in texts {
            walk(&t.parse::<toml::Table>().unwrap(), "", &mut w);
        }
        // The format's keys the shipped studies leave at their defaults.
        for (table, key) in [
            ("", "rack_mm"),
            ("", "starts"),
            ("", "seed"),
            ("free", "scale"),
            ("target", "travel_mm"),
            ("target", "rack_mm"),
            ("target", "weight"),
            ("target", "table"),
            ("target", "match"),
            ("limits", "lower_arm_mm"),
            ("limits", "upper_arm_mm"),
            ("ga", "population"),
            ("ga", "generations"),
        ] {
            w.keys.push((table.into(), key.into()));
        }
        w.headers.push("[ga]".into());
        w.values.extend(
            [
                "0",
                "-1",
                "1",
                "3",
                "2",
                "64",
                "65",
                "401",
                "402",
                "1e308",
                "-1e308",
                "nan",
                "inf",
                "-inf",
                "1e-300",
                "-0.5",
                "\"\"",
                "[]",
                "[1]",
                "[0, 0]",
                "[1e308, -1e308]",
                "[nan, 1]",
                "[[-50, 0.1], [50, -0.1]]",
                "[[0, 0], [0, 1]]",
                "true",
                "\"../urdf/corner_separate_damper.urdf\"",
                "\"../urdf/seed002_double_wishbone.urdf\"",
                "\"../urdf/missing.urdf\"",
                "\"nope\"",
                "\"LCA_U.w\"",
                "\"SPINDLE\"",
                "[\"LCA_F.z\", \"LCA_F.z\"]",
                "[\"UCA_U.x\"]",
                "{ a = 1 }",
            ]
            .map(String::from),
        );
        w.keys.sort();
        w.keys.dedup();
        w.values.sort();
        w.values.dedup();
        w.headers.sort();
        w.headers.dedup();
        w
    }

    /// One mutation drawn from the vocabulary: a value replaced, a key renamed, a key and
    /// value or a table header inserted, or one of [`mutate`]'s (a number at an extreme, a
    /// line dropped or doubled, the file cut).
    fn mutate(&self, text: &str, rng: &mut Lcg) -> String {
        let lines: Vec<&str> = text.lines().collect();
        let assignments: Vec<usize> = (0..lines.len())
            .filter(|&i| {
                let l = lines[i].trim_start();
                !l.starts_with('#') && !l.starts_with('[') && l.contains('=')
            })
            .collect();
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        let pick = |v: &[String], rng: &mut Lcg| v[rng.below(v.len())].clone();
        // The table line `i` sits in ("" at the top), and a key for it: mostly one of that
        // table's (a mutant the loader reads further), else any.
        let table_at = |i: usize| {
            lines[..i.min(lines.len())]
                .iter()
                .rev()
                .find(|l| l.trim_start().starts_with('['))
                .map_or(String::new(), |h| {
                    h.trim().trim_matches(['[', ']']).to_string()
                })
        };
        let key_for = |table: &str, rng: &mut Lcg| {
            let mine: Vec<&(String, String)> = self.keys.iter().filter(|k| k.0 == table).collect();
            if !mine.is_empty() && rng.below(4) != 0 {
                mine[rng.below(mine.len())].1.clone()
            } else {
                self.keys[rng.below(self.keys.len())].1.clone()
            }
        };
        match rng.below(5) {
            0 if !assignments.is_empty() => {
                let i = assignments[rng.below(assignments.len())];
                let key = out[i].split('=').next().unwrap().trim_end().to_string();
                out[i] = format!("{key} = {}", pick(&self.values, rng));
            }
            1 if !assignments.is_empty() => {
                let i = assignments[rng.below(assignments.len())];
                let value = out[i].split_once('=').unwrap().1.to_string();
                let key = key_for(&table_at(i), rng);
                out[i] = format!("{key} ={value}");
            }
            2 => {
                let at = rng.below(out.len() + 1);
                let key = key_for(&table_at(at), rng);
                out.insert(at, format!("{key} = {}", pick(&self.values, rng)));
            }
            3 => {
                // A table header, with a key and value of that table after it.
                let h = pick(&self.headers, rng);
                let name = h.trim_matches(['[', ']']).to_string();
                let mine: Vec<&(String, String)> =
                    self.keys.iter().filter(|k| k.0 == name).collect();
                let at = rng.below(out.len() + 1);
                let mut block = vec![h];
                if !mine.is_empty() {
                    let (_, key) = mine[rng.below(mine.len())];
                    block.push(format!("{key} = {}", pick(&self.values, rng)));
                }
                for (k, l) in block.into_iter().enumerate() {
                    out.insert(at + k, l);
                }
            }
            _ => return mutate(text, rng),
        }
        out.join("\n")
    }
}

/// Runs `wishbone args` in `dir`, killed (by its process id) and failed after `limit`:
/// (exit code, stdout, stderr, seconds).
fn wishbone_within(args: &[&str], dir: &Path, limit: f64) -> (i32, String, String, f64) {
    use std::io::Read;
    let t0 = std::time::Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes beside the wait (a full pipe would stall the child).
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = so.read_to_string(&mut s);
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = se.read_to_string(&mut s);
        s
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed().as_secs_f64() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?}: still running after {limit} s (killed)");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    let code = status.code().unwrap_or(-1);
    (
        code,
        out.join().unwrap(),
        err.join().unwrap(),
        t0.elapsed().as_secs_f64(),
    )
}

/// Mutants of the shipped design studies built from the design-study vocabulary (their own
/// keys and values, the format's other keys, values at the edges; 400 cases, more than the
/// 360 of the URDF and scene mutants above) never panic, hang or crash: every run ends within
/// 30 s in exit 0, 1 or 2, a failure is one line starting `error:`, an exit 1 is a study
/// found infeasible, and an exit 0 is a feasible outcome whose cost and target errors are
/// finite numbers within their tolerances; every fourth mutant's sensitivity table too.
#[test]
fn mutated_design_studies_end_in_a_clear_exit() {
    let dir = tempfile::tempdir().unwrap();
    for sub in ["studies", "urdf"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
    }
    for e in std::fs::read_dir(root().join("urdf")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.path().join("urdf").join(p.file_name().unwrap())).unwrap();
    }
    let mut studies: Vec<std::path::PathBuf> = std::fs::read_dir(root().join("studies"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    studies.sort();
    let texts: Vec<String> = studies
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let words = StudyWords::of(&texts);
    assert!(
        words.keys.len() > 20 && words.values.len() > 40,
        "{} keys",
        words.keys.len()
    );
    let mut rng = Lcg(20270113);
    let mut by_code = [0usize; 3];
    let (mut slowest, mut total) = (0.0f64, 0.0f64);
    const CASES: usize = 400;
    for n in 0..CASES {
        let text = &texts[n % texts.len()];
        let mut mutant = words.mutate(text, &mut rng);
        if rng.below(4) == 0 {
            mutant = words.mutate(&mutant, &mut rng);
        }
        let name = format!("studies/m{n}.toml");
        std::fs::write(dir.path().join(&name), &mutant).unwrap();
        let mut runs = vec![vec!["design", name.as_str(), "--json"]];
        if n % 4 == 0 {
            runs.push(vec!["design", name.as_str(), "--sensitivity", "--json"]);
        }
        for args in runs {
            let (code, out, err, secs) = wishbone_within(&args, dir.path(), 30.0);
            slowest = slowest.max(secs);
            total += secs;
            let show = format!("{args:?}: exit {code}\n{err}\n--- mutant ---\n{mutant}");
            assert!((0..=2).contains(&code), "{show}");
            assert!(!err.contains("panicked"), "{show}");
            if code != 0 {
                let last = err.trim_end().lines().last().unwrap_or("");
                assert!(last.starts_with("error: "), "{show}");
                assert_eq!(err.trim_end().lines().count(), 1, "{show}");
                if code == 1 {
                    assert!(err.contains("infeasible"), "{show}");
                }
            } else if !args.contains(&"--sensitivity") {
                let v: serde_json::Value = serde_json::from_str(&out)
                    .unwrap_or_else(|e| panic!("not JSON ({e}): {out}\n{show}"));
                assert_eq!(v["feasible"], true, "exit 0 on an infeasible study\n{show}");
                assert!(v["cost"].as_f64().is_some_and(f64::is_finite), "{show}");
                for t in v["targets"].as_array().unwrap() {
                    let e = t["error"].as_f64().filter(|e| e.is_finite());
                    let tol = t["tolerance"].as_f64().unwrap();
                    assert!(e.is_some_and(|e| e <= tol), "{t}\n{show}");
                }
            } else {
                serde_json::from_str::<serde_json::Value>(&out)
                    .unwrap_or_else(|e| panic!("not JSON ({e}): {out}\n{show}"));
            }
            by_code[code as usize] += 1;
        }
    }
    eprintln!(
        "design mutants: exit 0 ×{}, 1 ×{}, 2 ×{}; slowest run {slowest:.2} s, all {total:.1} s",
        by_code[0], by_code[1], by_code[2]
    );
    assert!(by_code[2] > 0 && by_code[0] > 0, "{by_code:?}");
}

/// `bench --work-precision --json` (a short 1.5 s run, one repetition): the JSON's structure
/// and its internal consistency, no timing asserted. Each of our levels' errors falls as its
/// step falls; the converged answers are converged by their own check (halving the step
/// changes them by less than a tenth of the smallest error reported against them); each
/// observed order is the log-log slope of the reported points; each ratio at equal error is
/// the quotient of the two reported costs; the goal's verdict follows from the ratios. MuJoCo's
/// rows are skipped with a reason when it is missing, except under CI.
#[test]
fn the_work_precision_study_is_consistent() {
    let have_mujoco = std::process::Command::new("python3")
        .args(["-c", "import mujoco"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(
        have_mujoco || std::env::var("CI").is_err(),
        "MuJoCo is missing under CI: scripts/test installs it (pip install mujoco)"
    );
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("wp.png");
    let (code, out, err) = wishbone(
        &[
            "bench",
            "--work-precision",
            "--study",
            "corner",
            "--duration",
            "1.5",
            "--reps",
            "1",
            "--json",
            "--plot",
            png.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["signals"],
        serde_json::json!(["body_z_m", "wheel_z_m", "tire_force_n"])
    );
    assert!(v["car"].is_null(), "--study corner runs the corner's alone");
    assert_eq!(
        &std::fs::read(&png).unwrap()[1..4],
        b"PNG",
        "the plot is a PNG"
    );
    let points = v["points"].as_array().unwrap();
    let of = |engine: &str, method: &str| -> Vec<&serde_json::Value> {
        points
            .iter()
            .filter(|p| p["engine"] == engine && p["method"] == method)
            .collect()
    };
    let err_of = |p: &serde_json::Value, s: usize| p["error"][s].as_f64();
    for level in ["reference", "fast", "draft"] {
        let pts = of("wishbone", level);
        assert!(pts.len() >= 4, "{level}: {pts:?}");
        for w in pts.windows(2) {
            assert!(
                w[1]["dt_s"].as_f64() < w[0]["dt_s"].as_f64(),
                "coarsest first"
            );
            for s in 0..3 {
                let (a, b) = (err_of(w[0], s).unwrap(), err_of(w[1], s).unwrap());
                assert!(b < a && b > 0.0, "{level} signal {s}: {a} then {b}");
            }
        }
        for p in &pts {
            assert!(p["sim_s_per_wall_s"].as_f64().unwrap() > 0.0, "{p}");
        }
    }
    let mut engines = vec!["wishbone"];
    if have_mujoco {
        assert!(v["mujoco_skipped"].is_null(), "{}", v["mujoco_skipped"]);
        engines.push("mujoco");
        for integrator in ["Euler", "implicitfast", "RK4"] {
            assert!(of("mujoco", integrator).len() >= 4, "{integrator}");
        }
        let a = v["agreement"].as_array().unwrap();
        assert!(a.len() == 3 && a.iter().all(|x| x.as_f64().unwrap().is_finite()));
    } else {
        assert!(v["mujoco_skipped"].as_str().is_some());
        assert!(v["agreement"].is_null());
    }
    // The converged answers and their checks.
    let conv = v["converged"].as_array().unwrap();
    assert_eq!(conv.len(), engines.len());
    for c in conv {
        let engine = c["engine"].as_str().unwrap();
        assert!(engines.contains(&engine));
        assert!(c["check_dt_s"].as_f64().unwrap() < c["dt_s"].as_f64().unwrap());
        for s in 0..3 {
            let smallest = points
                .iter()
                .filter(|p| p["engine"] == engine)
                .filter_map(|p| err_of(p, s))
                .filter(|e| *e > 0.0)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(c["smallest_error"][s].as_f64().unwrap(), smallest);
            let change = c["change"][s].as_f64().unwrap();
            assert!(change < 0.1 * smallest, "{engine} signal {s}: {change}");
        }
        assert_eq!(c["converged"], true);
    }
    // Each observed order is the slope of its points.
    for o in v["orders"].as_array().unwrap() {
        let pts = of(o["engine"].as_str().unwrap(), o["method"].as_str().unwrap());
        for s in 0..3 {
            let xy: Vec<(f64, f64)> = pts
                .iter()
                .filter_map(|p| Some((p["dt_s"].as_f64()?.ln(), err_of(p, s)?.ln())))
                .collect();
            let n = xy.len() as f64;
            let (mx, my) = (
                xy.iter().map(|q| q.0).sum::<f64>() / n,
                xy.iter().map(|q| q.1).sum::<f64>() / n,
            );
            let slope = xy.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum::<f64>()
                / xy.iter().map(|q| (q.0 - mx).powi(2)).sum::<f64>();
            let got = o["order"][s].as_f64().unwrap();
            assert!((got - slope).abs() < 1e-9 * slope.abs().max(1.0), "{o}");
        }
    }
    // The ratios at equal error.
    let eq = v["equal_error"].as_array().unwrap();
    let errors: Vec<f64> = eq.iter().map(|q| q["error"].as_f64().unwrap()).collect();
    assert_eq!(errors, [3e-4, 1e-3, 3e-3, 1e-2]);
    let mut all_met = true;
    for q in eq {
        match (
            q["ours_sim_s_per_wall_s"].as_f64(),
            q["mujoco_sim_s_per_wall_s"].as_f64(),
        ) {
            (Some(o), Some(m)) => {
                let r = q["ratio"].as_f64().unwrap();
                assert!((r - o / m).abs() <= 1e-9 * r.abs(), "{q}");
                all_met &= r >= v["goal_ratio"].as_f64().unwrap();
            }
            _ => {
                assert!(q["ratio"].is_null(), "{q}");
                all_met = false;
            }
        }
        if !have_mujoco {
            assert!(q["mujoco_sim_s_per_wall_s"].is_null());
        }
    }
    assert_eq!(v["goal_met"], all_met);
}

/// The car's work-precision study in reduced form (1.5 s, three steps a method, one
/// repetition, converged answers at coarser steps than the bench's): each engine's converged
/// answer passes its own check; every method's error falls as its step falls, at least at
/// first order (the post's jump is an impulse delivered over one step; measured: ours
/// 1.30–1.45, MuJoCo's 0.82–1.41); the ratios are the quotients of the costs; and the two
/// engines' converged answers agree within 3× what was measured (heave 0.039 %, front-left
/// travel 0.065 %, the left tyres 0.11 % and 0.23 %, the right ones, barely excited, 0.49 % and
/// 0.56 %; MuJoCo's bars are linearised at design; with its tyres at the wheel centres instead
/// of under the rims' lowest points the left tyres settled 25 N apart and agreed to 5 %).
/// Skipped without MuJoCo, except under CI.
#[test]
fn the_cars_work_precision_study_is_consistent() {
    use wishbone::experiment::{work_precision as wp, work_precision_car as car};
    if wp::mujoco_available().is_err() {
        assert!(std::env::var("CI").is_err(), "MuJoCo is missing under CI");
        eprintln!("skipped: MuJoCo is not installed");
        return;
    }
    let set = wp::Settings {
        duration_s: 1.5,
        reps: 1,
        ours_dt_s: vec![2e-3, 1e-3, 5e-4],
        ours_converged_dt_s: 1e-3 / 32.0,
        mujoco_dt_s: vec![1e-3, 5e-4, 2.5e-4],
        mujoco_rk4_dt_s: vec![2e-3, 1e-3, 5e-4],
        mujoco_converged_dt_s: 2.5e-5,
    };
    let r = car::run(&set, |_| {}).unwrap();
    assert_eq!(r.signals, car::SIGNALS);
    assert!(r.mujoco_skipped.is_none(), "{:?}", r.mujoco_skipped);
    assert_eq!(r.converged.len(), 2);
    for c in &r.converged {
        assert!(c.converged, "{c:?}");
    }
    for (engine, method) in [
        ("wishbone", "default"),
        ("mujoco", "Euler"),
        ("mujoco", "implicitfast"),
        ("mujoco", "RK4"),
    ] {
        let pts: Vec<&wp::Point> = r
            .points
            .iter()
            .filter(|p| p.engine == engine && p.method == method)
            .collect();
        assert_eq!(pts.len(), 3, "{engine} {method}");
        for w in pts.windows(2) {
            for s in 0..car::SIGNALS.len() {
                let (a, b) = (w[0].error[s].unwrap(), w[1].error[s].unwrap());
                assert!(
                    b < a && b > 0.0,
                    "{engine} {method} signal {s}: {a} then {b}"
                );
            }
        }
        let o = r
            .orders
            .iter()
            .find(|o| o.engine == engine && o.method == method)
            .unwrap();
        for (s, q) in o.order.iter().enumerate() {
            let q = q.unwrap();
            eprintln!("{engine} {method} {}: order {q:.2}", car::SIGNALS[s]);
            assert!(q >= 0.8, "{engine} {method} signal {s}: order {q}");
        }
    }
    let measured = [0.00039, 0.00065, 0.0011, 0.0049, 0.0023, 0.0056];
    let a = r.agreement.as_ref().unwrap();
    eprintln!("agreement: {a:?}");
    for (s, (got, m)) in a.iter().zip(measured).enumerate() {
        assert!(*got < 3.0 * m, "agreement of {}: {got}", car::SIGNALS[s]);
    }
    for q in &r.equal_error {
        if let (Some(o), Some(m)) = (q.ours_sim_s_per_wall_s, q.mujoco_sim_s_per_wall_s) {
            assert!((q.ratio.unwrap() - o / m).abs() <= 1e-9 * o / m, "{q:?}");
        } else {
            assert!(q.ratio.is_none());
        }
    }
}
