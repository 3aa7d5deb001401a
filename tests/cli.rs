//! The binary as a user runs it: outputs, and one clear line with exit code 2 on bad input.

mod common;
use common::*;

use std::path::Path;

fn scene(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

const GOOD: &str = r#"
[model]
type = "quarter_car"
preset = "seed001"

[sim]
duration_s = 2.0
dt_s = 0.001

[road]
type = "step"
height_m = 0.05
at_s = 0.5
"#;

/// Run a bad scene: exit 2, one line on stderr that contains every `needle`, no panic, and
/// no CSV left behind.
fn rejects(text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "bad.toml", text);
    let (code, _, err) = wishbone(&["simulate", &s, "--csv", "out.csv"], dir.path());
    assert_eq!(code, 2, "exit code for {needles:?}: stderr {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' missing from: {err}");
    }
    assert!(
        err.contains("bad.toml") || err.contains("--set") || err.contains("case"),
        "names the file: {err}"
    );
    assert!(
        !dir.path().join("out.csv").exists(),
        "no output file on error"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".wishbone"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn malformed_toml() {
    rejects("[model\ntype = 1", &["bad.toml:1", "malformed TOML"]);
}

#[test]
fn unknown_model_road_and_key() {
    rejects(
        &GOOD.replace("quarter_car", "tricycle"),
        &["bad.toml:3", "model.type", "unknown model 'tricycle'"],
    );
    rejects(
        &GOOD.replace("type = \"step\"", "type = \"cobbles\""),
        &["road.type", "unknown road 'cobbles'"],
    );
    rejects(
        &GOOD.replace(
            "preset = \"seed001\"",
            "preset = \"seed001\"\nsprung_mas_kg = 3",
        ),
        &["model.sprung_mas_kg", "unknown field"],
    );
    rejects(
        &format!("{GOOD}\n[wheels]\nx = 1\n"),
        &["bad.toml:15", "wheels", "unknown key"],
    );
}

#[test]
fn non_physical_numbers() {
    rejects(
        &GOOD.replace(
            "preset = \"seed001\"",
            "preset = \"seed001\"\nsprung_mass_kg = -3",
        ),
        &["bad.toml:5", "model.sprung_mass_kg", "not physical"],
    );
    rejects(
        &GOOD.replace(
            "preset = \"seed001\"",
            "preset = \"seed001\"\ntire_n_per_m = nan",
        ),
        &["model.tire_n_per_m", "not a finite number"],
    );
    rejects(
        &GOOD.replace("dt_s = 0.001", "dt_s = 0"),
        &["bad.toml:8", "sim.dt_s", "above zero"],
    );
    rejects(&GOOD.replace("dt_s = 0.001", "dt_s = -0.01"), &["sim.dt_s"]);
}

#[test]
fn step_too_large_for_the_stiffest_mode() {
    let text = GOOD
        .replace("preset = \"seed001\"", "preset = \"passenger\"")
        .replace("dt_s = 0.001", "dt_s = 0.05");
    rejects(&text, &["sim.dt_s", "stability limit"]);
}

#[test]
fn unreadable_profile_and_files() {
    let text = GOOD.replace(
        "type = \"step\"\nheight_m = 0.05\nat_s = 0.5",
        "type = \"csv\"\nfile = \"missing.csv\"",
    );
    rejects(
        &text,
        &[
            "bad.toml:12",
            "road.file",
            "missing.csv",
            "cannot read profile",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = wishbone(&["simulate", "nope.toml"], dir.path());
    assert_eq!(code, 2);
    assert!(
        err.contains("nope.toml") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn bad_profile_csv_names_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("p.csv"),
        "time_s,road_z_m\n0,0\n1,0.1\n0.5,x\n",
    )
    .unwrap();
    let text = GOOD.replace(
        "type = \"step\"\nheight_m = 0.05\nat_s = 0.5",
        "type = \"csv\"\nfile = \"p.csv\"",
    );
    let s = scene(dir.path(), "bad.toml", &text);
    let (code, _, err) = wishbone(&["simulate", &s], dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("p.csv:4"), "{err}");
}

#[test]
fn bad_case_and_expectations() {
    rejects(
        &format!("{GOOD}\n[[expect]]\ncase = \"nobody\"\nmetric = \"rms_body_az_mps2\"\nmax = 1\n"),
        &["expect[0].case", "unknown case 'nobody'"],
    );
    rejects(
        &format!("{GOOD}\n[[expect]]\nmetric = \"rms_nothing_m\"\nmax = 1\n"),
        &[
            "bad.toml:15",
            "expect[0].metric",
            "unknown metric 'rms_nothing_m'",
        ],
    );
    rejects(&format!("{GOOD}\n[[case]]\nname = \"a\"\ncontroller = {{ type = \"pid\", kp = nan, ki = 0, kd = 0 }}\n"), &["case[0].controller.kp"]);
    rejects(&format!("{GOOD}\n[[case]]\nname = \"a\"\ncontroller = {{ type = \"pid\", kp = 1, ki = 0, kd = 0, signal = \"nope\" }}\n"), &["'nope'"]);
}

#[test]
fn unwritable_output_is_an_error_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "good.toml", GOOD);
    let (code, _, err) = wishbone(
        &["simulate", &s, "--csv", "no/such/dir/out.csv"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such/dir/out.csv"), "{err}");
}

#[test]
fn csv_is_tidy_and_json_has_metrics_and_statics() {
    let dir = tempfile::tempdir().unwrap();
    let s = root().join("scenes/seed001_quarter_step.toml");
    let (code, out, err) = wishbone(
        &[
            "simulate",
            s.to_str().unwrap(),
            "--csv",
            "o.csv",
            "--plot",
            "o.png",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON on stdout");
    for case in ["passive", "active"] {
        let c = &v[case];
        assert!(c["rms_body_az_mps2"].as_f64().unwrap() > 0.0);
        // Static equilibrium: the spring carries the body, the tyre both masses.
        let sf = c["static"]["spring_force_n"].as_f64().unwrap();
        assert!((sf - 241.5 * 9.81).abs() < 1e-9, "{sf}");
        let tf = c["static"]["tire_force_n"].as_f64().unwrap();
        assert!((tf - 283.0 * 9.81).abs() < 1e-9, "{tf}");
        assert!(
            (c["static"]["spring_deflection_m"].as_f64().unwrap() - 241.5 * 9.81 / 6000.0).abs()
                < 1e-12
        );
    }
    let mut r = csv::Reader::from_path(dir.path().join("o.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(&h[..3], ["case", "time_s", "road_z_m"]);
    for s in [
        "body_z_m",
        "body_vz_mps",
        "body_az_mps2",
        "wheel_z_m",
        "susp_defl_m",
        "tire_force_n",
        "actuator_force_n",
    ] {
        assert!(h.iter().any(|x| x == s), "{s} missing");
    }
    let cases: std::collections::BTreeSet<String> =
        r.records().map(|x| x.unwrap()[0].to_string()).collect();
    assert_eq!(cases.into_iter().collect::<Vec<_>>(), ["active", "passive"]);
    let png = std::fs::read(dir.path().join("o.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

/// `check` accepts every shipped scene and reports what the file holds: its model type, its
/// number of cases and expectations, its duration and step (read here from the TOML alone).
#[test]
fn check_accepts_every_shipped_scene() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("scenes")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let (code, out, err) = wishbone(&["check", p.to_str().unwrap()], &root());
            assert_eq!(code, 0, "{}: {err}", p.display());
            let t: toml::Table = std::fs::read_to_string(&p).unwrap().parse().unwrap();
            let count = |k: &str| t.get(k).and_then(|v| v.as_array()).map_or(0, |a| a.len());
            let ty = t["model"]["type"].as_str().unwrap();
            let sim = t["sim"].as_table().unwrap();
            let num = |k: &str| {
                sim[k]
                    .as_float()
                    .or(sim[k].as_integer().map(|i| i as f64))
                    .unwrap()
            };
            let want = format!(
                ": ok: scene '{}', model {ty}, {} case(s), {} s at dt {} s, {} expectation(s)",
                t["name"].as_str().unwrap(),
                count("case").max(1),
                num("duration_s"),
                num("dt_s"),
                count("expect")
            );
            assert!(out.contains(&want), "{}: {out} lacks {want}", p.display());
            n += 1;
        }
    }
    assert!(n >= 20, "{n} scenes");
}

#[test]
fn set_overrides_and_rejects_bad_paths() {
    let s = root().join("scenes/seed001_quarter_step.toml");
    let (code, out, _) = wishbone(
        &[
            "simulate",
            s.to_str().unwrap(),
            "--json",
            "--set",
            "model.sprung_mass_kg=300",
        ],
        &root(),
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        (v["passive"]["static"]["spring_force_n"].as_f64().unwrap() - 300.0 * 9.81).abs() < 1e-9
    );
    let (code, _, err) = wishbone(
        &[
            "simulate",
            s.to_str().unwrap(),
            "--set",
            "model.sprung_mass_kg",
        ],
        &root(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("KEY=VALUE"), "{err}");
    // A value of the wrong type names its key, not itself (issue 36's Python fuzzing found
    // `road.-1` and `sim.3`).
    for (set, want) in [
        ("road.seed=-1", "road.seed: invalid value: integer `-1`"),
        (
            "road.seed=2.5",
            "road.seed: invalid type: floating point `2.5`",
        ),
        ("sim.dt_s=true", "sim.dt_s: invalid type: boolean `true`"),
        ("sim=3", "sim: invalid type: integer `3`"),
    ] {
        let (code, _, err) = wishbone(&["simulate", s.to_str().unwrap(), "--set", set], &root());
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(want), "{set}: {err}");
    }
}

#[test]
fn multibody_scene_errors() {
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let base = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 1.0\ndt_s = 0.001\n",
        urdf.display()
    );
    rejects(
        &base.replace(&urdf.display().to_string(), "nope.urdf"),
        &["bad.toml:3", "model.urdf", "cannot read"],
    );
    rejects(
        &format!("{base}[road]\ntype = \"step\"\nheight_m = 0.01\nat_s = 0.5\n")
            .replace("[sim]", "road_contact = \"surface\"\n[sim]"),
        &["model.road_contact", "needs speed_kmh"],
    );
    rejects(
        &base.replace("dt_s = 0.001", "dt_s = 0.02"),
        &["sim.dt_s", "too large for the tyre stiffness"],
    );
    rejects(
        &base.replace("[sim]", "wheel_rate_n_per_m = -5\n[sim]"),
        &["model.wheel_rate_n_per_m", "not physical"],
    );
    rejects(
        &base.replace("[sim]", "preset = \"seed001\"\n[sim]"),
        &["model.preset", "no preset"],
    );
    rejects(
        &base.replace("[sim]", "accuracy = \"turbo\"\n[sim]"),
        &[
            "bad.toml:4",
            "model.accuracy",
            "unknown variant `turbo`",
            "`fast`",
        ],
    );
    rejects(
        &base.replace("[sim]", "pgs_iterations = 0\n[sim]"),
        &["model.pgs_iterations", "from 1 to 1000"],
    );
}

/// The quarter car's characteristics: bad tables and stops name the key.
#[test]
fn quarter_car_characteristic_errors() {
    let base = "[model]\ntype = \"quarter_car\"\npreset = \"passenger\"\n[sim]\nduration_s = 1.0\ndt_s = 0.001\n";
    let with = |k: &str| base.replace("[sim]", &format!("{k}\n[sim]"));
    rejects(
        &with("spring_table = [[0.0, 0.0], [0.1, 100.0], [0.05, 200.0]]"),
        &["model.spring_table", "x must increase: row 3"],
    );
    rejects(
        &with("spring_table = [[0.01, 0.0], [0.1, 100.0]]"),
        &["model.spring_table", "through [0, 0]"],
    );
    rejects(
        &with("damper_bump_table = [[0.0, 0.0], [0.1, 100.0], [0.2, 50.0]]"),
        &["model.damper_bump_table", "F must not fall: row 3"],
    );
    rejects(
        &with("bump_stop = { clearance_m = 0.0, stiffness_n_per_m = 1e5 }"),
        &["model.bump_stop.clearance_m", "more than zero"],
    );
    rejects(
        &with("rebound_stop = { clearance_m = 0.05 }"),
        &["model.rebound_stop", "stiffness_n_per_m or table"],
    );
    rejects(
        &with("bump_stop = { clearance_m = 0.05, stiffness = 1e5 }"),
        &["model.bump_stop", "unknown field `stiffness`"],
    );
    rejects(
        &with("bump_stop = { clearance_m = 0.04, stiffness_n_per_m = 1e5 }")
            .replace("[sim]\n", "[sim]\nintegrator = \"zoh\"\n"),
        &["integrates by RK4"],
    );
}

/// The options every command shares: `--quiet` silences the report but not the outputs asked
/// for; `check` reads car files and speaks JSON; `assemble` prints the statics without writing
/// a URDF; `test --junit` writes a report CI systems read, one test case per PASS/FAIL line.
#[test]
fn the_command_line_behaves_the_same_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = |p: &str| root().join(p).to_string_lossy().into_owned();
    // --quiet: nothing on stdout, the CSV still written.
    let csv = d.join("q.csv");
    let (code, out, err) = wishbone(
        &[
            "simulate",
            &r("scenes/seed001_quarter_step.toml"),
            "--csv",
            csv.to_str().unwrap(),
            "--quiet",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.is_empty() && err.is_empty(),
        "--quiet printed: {out}{err}"
    );
    assert!(std::fs::read_to_string(&csv)
        .unwrap()
        .starts_with("case,time_s,"));
    let (_, loud, _) = wishbone(&["simulate", &r("scenes/seed001_quarter_step.toml")], d);
    assert!(loud.contains("metric"), "{loud}");

    // check: a car file (its statics), as text and JSON, against the library's statics.
    let (code, out, err) = wishbone(&["check", &r("cars/passenger.toml")], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("static on level ground") && out.contains("roll gradient"),
        "{out}"
    );
    let (code, out, err) = wishbone(&["check", &r("cars/passenger.toml"), "--json"], d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["kind"], "car");
    let (spec, front, rear) =
        wishbone::model::car::read(&root().join("cars/passenger.toml")).unwrap();
    let st = wishbone::kinematics::car::statics(&spec, &front, &rear, wishbone::model::params::G)
        .unwrap();
    for k in 0..4 {
        let got = v["statics"]["tire_load_n"][k].as_f64().unwrap();
        assert!(
            (got - st.tire_load_n[k]).abs() < 1e-9,
            "{got} vs {}",
            st.tire_load_n[k]
        );
    }
    // check --json of a URDF and of a scene.
    let (code, out, err) = wishbone(
        &[
            "check",
            &r("urdf/quarter_car_double_wishbone.urdf"),
            "--json",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["kind"], "corner_urdf");
    assert_eq!(v["loops"], 2);
    let eq = wishbone::reduce::equivalent::equivalent(
        &wishbone::model::urdf::load(&root().join("urdf/quarter_car_double_wishbone.urdf"))
            .unwrap(),
        wishbone::model::params::G,
    )
    .unwrap();
    assert_eq!(
        v["equivalent"]["tire_load_n"].as_f64().unwrap(),
        eq.tire_load_n
    );
    let (code, out, err) = wishbone(&["check", &r("scenes/default.toml"), "--json"], d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["kind"], "scene");
    assert_eq!(v["cases"], serde_json::json!(["passive", "skyhook"]));

    // assemble without --urdf prints the statics and writes nothing.
    let (code, out, err) = wishbone(&["assemble", &r("cars/passenger.toml")], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("static on level ground") && !out.contains("written to"),
        "{out}"
    );
    // … and --urdf - writes the URDF to stdout, the report to stderr.
    let (code, out, err) = wishbone(&["assemble", &r("cars/passenger.toml"), "--urdf", "-"], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("<?xml") && err.contains("static on level ground"),
        "{err}"
    );

    // test --junit: one test case per outcome line, a failure for each FAIL.
    let scene_path = d.join("fails.toml");
    std::fs::write(
        &scene_path,
        read_scene_with_expect(
            "[[expect]]\ncase = \"passive\"\nmetric = \"rms_body_az_mps2\"\nmax = 1e-9\n",
        ),
    )
    .unwrap();
    let xml = d.join("report.xml");
    let (code, out, err) = wishbone(
        &[
            "test",
            &r("scenes/quarter_car_bump.toml"),
            scene_path.to_str().unwrap(),
            "--junit",
            xml.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(code, 1, "one expectation fails: {out}{err}");
    let text = std::fs::read_to_string(&xml).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the JUnit report is XML");
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    let failures = doc
        .descendants()
        .filter(|n| n.has_tag_name("failure"))
        .count();
    let (pass, fail) = (
        out.lines().filter(|l| l.starts_with("PASS")).count(),
        out.lines().filter(|l| l.starts_with("FAIL")).count(),
    );
    assert_eq!(
        (cases.len(), failures),
        (pass + fail, fail),
        "{out}\n{text}"
    );
    assert_eq!(fail, 1, "{out}");
    let suites = doc
        .descendants()
        .filter(|n| n.has_tag_name("testsuite"))
        .count();
    assert_eq!(suites, 2, "{text}");
}

/// The quarter-car bump scene with `expect` appended (its paths need no rewriting).
fn read_scene_with_expect(expect: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenes/quarter_car_bump.toml")).unwrap();
    let text = text.replacen("name = \"", "name = \"failing_", 1);
    format!("{text}\n{expect}")
}

/// tune, optimize and converge write CSV too: tune the case's runs passive, before and
/// tuned; optimize a row per case and speed with the best parameters; converge a row per
/// level and signal.
#[test]
fn studies_write_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = |p: &str| root().join(p).to_string_lossy().into_owned();
    let csv = d.join("ga.csv");
    let (code, _, err) = wishbone(
        &[
            "optimize",
            &r("scenes/seed000_optimize.toml"),
            "--population",
            "6",
            "--generations",
            "2",
            "--csv",
            csv.to_str().unwrap(),
            "--quiet",
        ],
        d,
    );
    assert!(code == 0 || code == 1, "{err}");
    let (head, rows) = read_plain_csv(&csv);
    assert_eq!(
        &head[..4],
        ["case", "speed_kmh", "baseline_objective", "best_objective"]
    );
    assert!(head.iter().any(|h| h.starts_with("model.")), "{head:?}");
    assert!(!rows.is_empty());
    let conv = d.join("conv.csv");
    let (code, _, err) = wishbone(
        &[
            "converge",
            &r("scenes/seed001_quarter_step.toml"),
            "--halvings",
            "2",
            "--csv",
            conv.to_str().unwrap(),
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    let (head, rows) = read_plain_csv(&conv);
    assert_eq!(
        head,
        [
            "dt_s",
            "signal",
            "nrmse",
            "nrmse_std",
            "order",
            "steps_per_s"
        ]
    );
    // The finest level's error against itself is zero.
    let finest: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "0.00025").collect();
    assert!(!finest.is_empty(), "{rows:?}");
    assert!(finest.iter().all(|r| r[2].parse::<f64>().unwrap() == 0.0));
    let tune = d.join("tune.csv");
    let (code, _, err) = wishbone(
        &[
            "tune",
            &r("scenes/seed002_wishbone_bump.toml"),
            "--case",
            "active",
            "--on-equivalent",
            "--iterations",
            "10",
            "--csv",
            tune.to_str().unwrap(),
            "--quiet",
        ],
        d,
    );
    assert!(code == 0 || code == 1, "{err}");
    let text = std::fs::read_to_string(&tune).unwrap();
    for case in ["passive", "before", "tuned"] {
        assert!(
            text.lines().any(|l| l.starts_with(&format!("{case},"))),
            "no {case} rows"
        );
    }
}

fn read_plain_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (head, rows)
}
