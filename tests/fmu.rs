//! The FMU as an importing tool sees it: `wishbone fmu` writes FMI 2.0 and 3.0 FMUs of a scene,
//! and fmpy (PyPI, installed by scripts/test; tests/reference/fmu_fmpy.py) validates them,
//! simulates them with the scene's road step given as its input table against
//! `wishbone simulate`'s CSV of the same scene, steps two instances alternately, sets a saved
//! and a serialised state back, and feeds a NaN and a divergence. Under CI a missing fmpy is a
//! failure, not a skip. The command's own errors (no library, a scene it cannot carry) are
//! held here too.

mod common;
use common::*;

use std::process::Command;

fn wishbone() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wishbone"))
}

/// Whether fmpy can be run; under CI its absence fails the test.
fn have_fmpy() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import fmpy"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "fmpy is missing under CI: scripts/test installs it (pip install fmpy)"
        );
        eprintln!("fmpy not installed: skipped outside CI (run scripts/test)");
    }
    ok
}

fn run(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().expect("runs");
    assert!(
        out.status.success(),
        "{:?} failed:\n{}{}",
        cmd,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// fmpy's figures for the FMUs of `scene`'s case `case` with `sets`, the road stepping by
/// `height` at `at` s over `stop` s.
fn fmpy_figures(
    scene: &str,
    case: &str,
    sets: &[&str],
    at: f64,
    height: f64,
    stop: f64,
) -> serde_json::Value {
    let lib = fmu_library();
    let dir = tempfile::tempdir().unwrap();
    let f2 = dir.path().join("x2.fmu");
    let f3 = dir.path().join("x3.fmu");
    let csv = dir.path().join("x.csv");
    let set_args: Vec<String> = sets
        .iter()
        .flat_map(|s| ["--set".into(), s.to_string()])
        .collect();
    for (f, v) in [(&f2, "2"), (&f3, "3")] {
        run(wishbone()
            .arg("fmu")
            .arg(root().join(scene))
            .args(["--case", case, "--fmi", v, "--lib"])
            .arg(&lib)
            .args(&set_args)
            .arg("--out")
            .arg(f));
    }
    run(wishbone()
        .arg("simulate")
        .arg(root().join(scene))
        .args(&set_args)
        .arg("--csv")
        .arg(&csv)
        .arg("-q"));
    let out = run(Command::new("python3")
        .arg(root().join("tests/reference/fmu_fmpy.py"))
        .args([&f2, &f3, &csv])
        .arg(case)
        .args([at.to_string(), height.to_string(), stop.to_string()]));
    let text = String::from_utf8_lossy(&out.stdout);
    let last = text.lines().last().expect("fmpy printed its figures");
    serde_json::from_str(last).expect("JSON")
}

/// Every figure fmpy measures, held to its bound.
fn check(fig: &serde_json::Value) {
    let f = |path: &[&str]| -> f64 {
        let mut v = fig;
        for p in path {
            v = &v[*p];
        }
        v.as_f64().unwrap_or_else(|| panic!("{path:?} in {fig}"))
    };
    for v in ["fmi2", "fmi3"] {
        assert_eq!(
            fig["validate"][v],
            serde_json::json!([]),
            "validate_fmu reports problems"
        );
        // simulate_fmu with the step as fmpy's input table: every signal within 1e-12 of its
        // peak of `wishbone simulate`'s CSV. (fmpy interpolates its table as (1 − w)·a + w·b,
        // which moves a held height by an ulp: the FMU takes that as a jump of ~1e-18 m.)
        let worst = f(&["reproduce", v, "worst"]);
        println!(
            "{v}: simulate_fmu against simulate's CSV: worst {worst:.2e} of a signal's peak \
             ({}, {} rows × {} signals)",
            fig["reproduce"][v]["signal"],
            fig["reproduce"][v]["rows"],
            fig["reproduce"][v]["signals"]
        );
        assert!(worst <= 1e-12, "{v}: {worst:e} of a signal's peak");
        assert!(f(&["reproduce", v, "rows"]) >= 200.0);
        // Two instances in one process stepped alternately repeat two separate runs.
        let two = &format!("{v}_two_instances");
        assert_eq!(f(&[two, "worst"]), 0.0, "{v}: two instances interfere");
        assert!(
            f(&[two, "a_vs_b"]) > 1.0,
            "{v}: the two runs differ (their forces do)"
        );
        // A state set back, and a serialised state, repeat the steps after it.
        let st = &format!("{v}_state");
        assert_eq!(f(&[st, "set_back"]), 0.0, "{v}: a state set back");
        assert_eq!(f(&[st, "serialised"]), 0.0, "{v}: a serialised state");
        // A NaN input: fmi2Error / fmi3Error (3), its message through the logger.
        let nan = &format!("{v}_nan");
        assert_eq!(f(&[nan, "status"]), 3.0, "{v}: a NaN input");
        let msg = fig[nan]["messages"][0].as_str().unwrap_or_default();
        assert!(
            msg.contains("in.road_z_m") && msg.contains("not a finite number"),
            "{v}: {msg}"
        );
        // A divergence: an error status, the time and a likely cause through the logger.
        let dv = &format!("{v}_diverged");
        assert_eq!(f(&[dv, "status"]), 3.0, "{v}: a divergence");
        let msg = fig[dv]["messages"][0].as_str().unwrap_or_default();
        assert!(
            msg.contains("diverged at t =") && msg.contains("likely cause"),
            "{v}: {msg}"
        );
    }
    // FMI 2.0 and 3.0 give the same numbers.
    assert_eq!(f(&["fmi2_vs_fmi3"]), 0.0);
    // A communication step of 7 internal steps: the same samples at its points.
    let c = f(&["coarse_step", "worst"]);
    println!("a 7-step communication step against 1-step: worst {c:.2e}");
    assert!(c <= 1e-15, "{c:e}");
}

#[test]
fn fmpy_validates_simulates_and_drives_the_corner() {
    if !have_fmpy() {
        return;
    }
    // The corner of seed 002, its step moved to an odd millisecond and the CSV at 2 ms, so that
    // the CSV has no sample at the jump (the FMU's output there is read before the master sets
    // the new height: the left limit; the CSV gives the right limit).
    let fig = fmpy_figures(
        "scenes/seed002_wishbone_bump.toml",
        "passive",
        &[
            "road.at_s=0.301",
            "sim.duration_s=0.8",
            "sim.output_dt_s=0.002",
        ],
        0.301,
        0.02,
        0.8,
    );
    check(&fig);
}

#[test]
fn a_missing_library_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.fmu");
    let out = wishbone()
        .arg("fmu")
        .arg(root().join("scenes/seed002_wishbone_bump.toml"))
        .arg("--out")
        .arg(&out_path)
        .env("WISHBONE_FMU_LIB", dir.path().join("nowhere.so"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("nowhere.so") && err.contains("cargo build --release -p wishbone-fmu"),
        "{err}"
    );
    assert!(!out_path.exists(), "no FMU written");
}

#[test]
fn scenes_an_fmu_cannot_carry_are_refused() {
    let lib = fmu_library();
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.fmu");
    // The tyre on the scene's road as a surface: the road comes from the inputs instead.
    let out = wishbone()
        .arg("fmu")
        .arg(root().join("scenes/default.toml"))
        .arg("--lib")
        .arg(&lib)
        .arg("--out")
        .arg(&out_path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("road_contact") && err.contains("--set model.road_contact=post"),
        "{err}"
    );
    assert!(!out_path.exists());
    // A file named by an absolute path: the FMU would not carry it.
    let scene = dir.path().join("abs.toml");
    let text = std::fs::read_to_string(root().join("scenes/seed002_wishbone_bump.toml"))
        .unwrap()
        .replace(
            "../urdf/seed002_double_wishbone.urdf",
            root()
                .join("urdf/seed002_double_wishbone.urdf")
                .to_str()
                .unwrap(),
        );
    std::fs::write(&scene, text).unwrap();
    let out = wishbone()
        .arg("fmu")
        .arg(&scene)
        .arg("--lib")
        .arg(&lib)
        .arg("--out")
        .arg(&out_path)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("outside its own tree"), "{err}");
    assert!(!out_path.exists());
}

/// The manual's fmpy example (docs/src/fmu.md, "## In fmpy") runs as written, on the FMU the
/// chapter's first commands write.
#[test]
fn the_chapter_s_fmpy_example_runs() {
    if !have_fmpy() {
        return;
    }
    fmu_library();
    let text = std::fs::read_to_string(root().join("docs/src/fmu.md")).unwrap();
    let block = |from: usize, fence: &str| -> String {
        let a = from + text[from..].find(fence).unwrap() + fence.len();
        let b = a + text[a..].find("```").unwrap();
        text[a..b].to_string()
    };
    let sh = block(0, "```sh\n");
    let at = text.find("## In fmpy").expect("an fmpy section");
    let py = block(at, "```python\n");
    let dir = tempfile::tempdir().unwrap();
    for d in ["scenes", "urdf", "cars"] {
        let to = dir.path().join(d);
        std::fs::create_dir_all(&to).unwrap();
        for e in std::fs::read_dir(root().join(d)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let fmu_lines: Vec<&str> = sh.lines().filter(|l| l.starts_with("$W fmu ")).collect();
    assert!(fmu_lines.len() >= 2, "{sh}");
    for line in fmu_lines {
        let line = line.split(" #").next().unwrap();
        run(Command::new("sh")
            .arg("-c")
            .arg(format!("W='{}'; {line}", env!("CARGO_BIN_EXE_wishbone")))
            .current_dir(dir.path()));
    }
    let out = run(Command::new("python3")
        .args(["-c", &py])
        .current_dir(dir.path()));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("[]"), "validate_fmu: {text}");
    assert!(text.contains("peak body travel"), "{text}");
    println!("{text}");
}
