//! Scripted tests and the physical-vs-mathematical comparison, run as a user runs them.

mod common;
use common::*;

const SCENE: &str = r#"
[model]
type = "quarter_car"
preset = "seed001"
[sim]
duration_s = 5.0
dt_s = 0.001
[road]
type = "step"
height_m = 0.1
at_s = 1.0
[[expect]]
metric = "steady_state_error_m"
max = 0.001
"#;

#[test]
fn a_broken_expectation_fails_the_run() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("good.toml"), SCENE).unwrap();
    std::fs::write(
        dir.path().join("broken.toml"),
        SCENE.replace("max = 0.001", "max = 1e-12"),
    )
    .unwrap();
    let (code, out, err) = wishbone(&["test", dir.path().to_str().unwrap()], dir.path());
    assert_eq!(code, 1, "{out}{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.last().copied(), Some("1 passed, 1 failed"), "{out}");
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("FAIL broken/passive steady_state_error_m")),
        "{out}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("PASS good/passive steady_state_error_m")),
        "{out}"
    );
    let (code, out, _) = wishbone(
        &["test", dir.path().join("good.toml").to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(code, 0);
    assert!(out.ends_with("1 passed, 0 failed\n"), "{out}");
}

#[test]
fn bad_input_to_test_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        SCENE.replace("steady_state_error_m", "no_such_metric"),
    )
    .unwrap();
    let (code, _, err) = wishbone(&["test", dir.path().to_str().unwrap()], dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("unknown metric 'no_such_metric'"),
        "{err}"
    );
}

#[test]
fn shipped_scenes_pass_their_expectations() {
    let (code, out, err) = wishbone(&["test", "scenes"], &root());
    assert_eq!(code, 0, "{out}{err}");
    // Every [[expect]] of every shipped scene, once per case it names (all cases when it
    // names none), counted from the files themselves.
    let mut expected = 0;
    for e in std::fs::read_dir(root().join("scenes")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let t: toml::Table = std::fs::read_to_string(&p).unwrap().parse().unwrap();
        let cases = t
            .get("case")
            .and_then(|c| c.as_array())
            .map_or(1, |c| c.len());
        for x in t
            .get("expect")
            .and_then(|c| c.as_array())
            .into_iter()
            .flatten()
        {
            expected += if x.get("case").is_some() { 1 } else { cases };
        }
    }
    let last = out.lines().last().unwrap();
    assert_eq!(last, format!("{expected} passed, 0 failed"), "{out}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("PASS ")).count(),
        expected
    );
}

#[test]
fn seed002_multibody_against_its_equivalent_two_dof() {
    let (code, out, err) = wishbone(
        &["compare", "scenes/seed002_wishbone_bump.toml", "--json"],
        &root(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let eq = &v["equivalent"];
    // The URDF's masses: 245.5 kg moving, ≈40 kg unsprung by kinetic energy.
    assert!((eq["total_mass_kg"].as_f64().unwrap() - 245.5).abs() < 1e-9);
    let mu = eq["unsprung_mass_kg"].as_f64().unwrap();
    assert!((38.0..41.0).contains(&mu), "m_u {mu}");
    // The soft seed-002 spring loses 17 % of its rate to its preload acting through the
    // falling motion ratio and the tyre load through the contact point's curvature.
    let (k, keff) = (
        eq["wheel_rate_n_per_m"].as_f64().unwrap(),
        eq["effective_wheel_rate_n_per_m"].as_f64().unwrap(),
    );
    assert!(
        (k - 1500.0).abs() < 1e-6 && keff < 0.95 * k && keff > 0.8 * k,
        "{k} {keff}"
    );
    for case in ["passive", "active"] {
        let c = &v[case];
        let (az, z) = (
            c["nrmse_body_az"].as_f64().unwrap(),
            c["nrmse_body_z"].as_f64().unwrap(),
        );
        eprintln!(
            "seed 002 {case}: NRMSE body_az {:.2} %, body_z {:.2} %",
            100.0 * az,
            100.0 * z
        );
        // Measured 3.17 % and 1.21 % passive, 3.21 % and 1.23 % active (3.96 % and 5.28 %
        // before the accelerations were compared as interval means and the tyre load's term
        // moved into the wheel rate): hold them with a margin.
        assert!(az < 0.035 && z < 0.015, "{case}: {az} {z}");
        assert!(c["multibody"]["rms_body_az_mps2"].as_f64().unwrap() > 0.0);
        assert!(c["quarter_car"]["mode1_freq_hz"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn compare_writes_one_tidy_csv_with_both_models() {
    let dir = tempfile::tempdir().unwrap();
    let s = root().join("scenes/multibody_bump.toml");
    let (code, _, err) = wishbone(
        &[
            "compare",
            s.to_str().unwrap(),
            "--csv",
            "c.csv",
            "--plot",
            "c.png",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let mut r = csv::Reader::from_path(dir.path().join("c.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(&h[..3], ["case", "model", "time_s"]);
    let models: std::collections::BTreeSet<String> =
        r.records().map(|x| x.unwrap()[1].to_string()).collect();
    assert_eq!(
        models.into_iter().collect::<Vec<_>>(),
        ["multibody", "quarter_car"]
    );
    let (code, _, err) = wishbone(
        &[
            "compare",
            root()
                .join("scenes/seed001_quarter_step.toml")
                .to_str()
                .unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("compare needs a multibody model"), "{err}");
}

const SWEEP: &str = r#"
[model]
type = "quarter_car"
preset = "seed001"
[sim]
duration_s = 3.0
dt_s = 0.001
[road]
type = "step"
height_m = 0.05
at_s = 0.5
[[case]]
name = "passive"
[[case]]
name = "skyhook"
controller = { type = "skyhook", c_sky_ns_per_m = 1500.0 }
[sweep]
"model.spring_n_per_m" = { from = 5000.0, to = 7000.0, step = 1000.0 }
"model.damper_ns_per_m" = [800.0, 1000.0, 1200.0]
metrics = ["rms_body_az_mps2", "peak_susp_defl_m"]
"#;

#[test]
fn sweep_results_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("sweep.toml");
    std::fs::write(&p, SWEEP).unwrap();
    let sc = wishbone::scene::Scene::load(&p, &[]).unwrap();
    let (_, one) = wishbone::experiment::sweep::run(&sc, &[], Some(1), None, false).unwrap();
    let (_, two) = wishbone::experiment::sweep::run(&sc, &[], Some(2), None, false).unwrap();
    assert_eq!(one.len(), 9 * 2);
    assert_eq!(one, two);
    // A stiffer spring passes more of the step to the body.
    let rms = |k: f64, c: f64| {
        one.iter()
            .find(|r| r.case == "passive" && r.values == [k, c])
            .unwrap()
            .metrics[0]
            .unwrap()
    };
    assert!(rms(7000.0, 1000.0) > rms(5000.0, 1000.0));
}

#[test]
fn sweep_bad_grids_are_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (bad, needle) in [
        (
            SWEEP.replace("step = 1000.0", "step = 0.0"),
            "sweep.model.spring_n_per_m",
        ),
        (
            SWEEP.replace("step = 1000.0", "step = -1000.0"),
            "must be above zero",
        ),
        (SWEEP.replace("to = 7000.0", "to = 1000.0"), "is below from"),
        (
            SWEEP.replace("\"peak_susp_defl_m\"", "\"peak_nothing\""),
            "unknown metric 'peak_nothing'",
        ),
        (
            SWEEP.replace("\"model.damper_ns_per_m\"", "\"wheels.x\""),
            "a swept key must be",
        ),
    ] {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, &bad).unwrap();
        let (code, _, err) = wishbone(
            &["sweep", p.to_str().unwrap(), "--csv", "s.csv"],
            dir.path(),
        );
        assert_eq!(code, 2, "{needle}: {err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!dir.path().join("s.csv").exists());
    }
}

#[test]
fn sweep_writes_csv_and_heat_map() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sweep.toml"), SWEEP).unwrap();
    let (code, out, err) = wishbone(
        &["sweep", "sweep.toml", "--csv", "s.csv", "--plot", "s.png"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("9 points"), "{out}");
    let (h, records) = {
        let mut r = csv::Reader::from_path(dir.path().join("s.csv")).unwrap();
        let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<String>> = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        (h, rows)
    };
    let rows = records.len();
    // The grid is the product of the two axes, each point with both cases.
    let mut grid: Vec<(f64, f64)> = records
        .iter()
        .map(|r| (r[1].parse().unwrap(), r[2].parse().unwrap()))
        .collect();
    grid.sort_by(|a, b| a.partial_cmp(b).unwrap());
    grid.dedup();
    let want: Vec<(f64, f64)> = [5000.0, 6000.0, 7000.0]
        .iter()
        .flat_map(|&k| [800.0, 1000.0, 1200.0].map(|c| (k, c)))
        .collect();
    assert_eq!(grid, want);
    // Each row is what `simulate` gives for that point: two corners of the grid, both cases.
    for (k, c) in [(5000.0, 800.0), (7000.0, 1200.0)] {
        let (code, out, err) = wishbone(
            &[
                "simulate",
                "sweep.toml",
                "--json",
                "--set",
                &format!("model.spring_n_per_m={k}"),
                "--set",
                &format!("model.damper_ns_per_m={c}"),
            ],
            dir.path(),
        );
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let at: Vec<&Vec<String>> = records
            .iter()
            .filter(|r| r[1].parse::<f64>().unwrap() == k && r[2].parse::<f64>().unwrap() == c)
            .collect();
        assert_eq!(at.len(), 2, "both cases at ({k}, {c})");
        for r in at {
            for (j, metric) in [(5, "rms_body_az_mps2"), (6, "peak_susp_defl_m")] {
                let (swept, alone) = (
                    r[j].parse::<f64>().unwrap(),
                    v[&r[3]][metric].as_f64().unwrap(),
                );
                assert!(
                    (swept - alone).abs() <= 1e-12 * alone.abs(),
                    "{} at ({k}, {c}): {metric} swept {swept} vs simulated {alone}",
                    r[3]
                );
            }
        }
    }
    assert_eq!(
        h,
        [
            "point",
            "spring_n_per_m",
            "damper_ns_per_m",
            "case",
            "model",
            "rms_body_az_mps2",
            "peak_susp_defl_m"
        ]
    );
    assert_eq!(rows, 18);
    assert_eq!(
        &std::fs::read(dir.path().join("s.png")).unwrap()[1..4],
        b"PNG"
    );
}

#[test]
fn tune_lowers_body_acceleration_within_the_limits() {
    let dir = tempfile::tempdir().unwrap();
    let scene = SCENE.replace(
        "[[expect]]",
        "[[case]]\nname = \"active\"\ncontroller = { type = \"pid\", kp = 1.0, ki = 1.0, kd = 0.0, derivative_filter_s = 0.01 }\n[[expect]]",
    );
    std::fs::write(dir.path().join("t.toml"), scene).unwrap();
    let (code, out, err) = wishbone(
        &[
            "tune",
            "t.toml",
            "--case",
            "active",
            "--max-force",
            "800",
            "--max-defl",
            "0.1",
            // Comfort alone (the wheel's hop is held by default: 0.79 of passive then; the
            // test below holds the wheel).
            "--max-wheel-hop",
            "none",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (p, a) = (&v["passive"], &v["after"]);
    let ratio = a["objective"].as_f64().unwrap() / p["objective"].as_f64().unwrap();
    eprintln!("tuned / passive RMS body acceleration: {ratio:.3}");
    assert!(ratio < 0.75, "{ratio}");
    assert!(a["peak_actuator_force_n"].as_f64().unwrap() <= 800.0 + 1e-9);
    assert!(a["peak_susp_defl_m"].as_f64().unwrap() <= 0.1);
    let (code, _, err) = wishbone(&["tune", "t.toml", "--max-force", "nan"], dir.path());
    assert_eq!(code, 2, "{err}");
}

/// `tune` holds the wheel: by default the tuned gains' RMS dynamic tyre load is no more than
/// the passive case's (seed 002 tuned on its 2-DOF and checked on the multibody); without the
/// limit Nelder–Mead finds the shipped scene's old gains again, which hold the body still
/// while the wheel hops (its tyre load varies more than passive's), and the report flags it.
#[test]
fn tune_holds_the_wheel_hop_to_the_passive_case_s() {
    let scene = root().join("scenes/seed002_wishbone_bump.toml");
    let s = scene.to_str().unwrap();
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "tune",
            s,
            "--case",
            "active",
            "--max-force",
            "500",
            "--max-defl",
            "0.1",
            "--on-equivalent",
            "--json",
        ];
        a.extend_from_slice(extra);
        a
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |a: Vec<&str>| {
        let (code, out, err) = wishbone(&a, dir.path());
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let hop = |v: &serde_json::Value, k: &str| v[k]["rms_dyn_tire_force_n"].as_f64().unwrap();
    let held = run(args(&[]));
    let free = run(args(&["--max-wheel-hop", "none"]));
    eprintln!(
        "seed 002 tuned: RMS dynamic tyre load {:.1} N held, {:.1} N free, passive {:.1} N; body acceleration {:.4} / {:.4} m/s²",
        hop(&held, "after"),
        hop(&free, "after"),
        hop(&held, "passive"),
        held["after"]["objective"].as_f64().unwrap(),
        free["after"]["objective"].as_f64().unwrap()
    );
    assert!(hop(&held, "after") <= hop(&held, "passive"));
    assert_eq!(held["wheel_hop_grew"], false);
    let c = held["constraints"].as_array().unwrap();
    assert!(
        c.iter()
            .any(|c| c["name"] == "rms_dyn_tire_force_n" && c["holds"] == true),
        "{c:?}"
    );
    assert!(
        held["after"]["objective"].as_f64().unwrap()
            < held["passive"]["objective"].as_f64().unwrap()
    );
    assert!(hop(&free, "after") > hop(&free, "passive"));
    assert_eq!(free["wheel_hop_grew"], true);
    let text: Vec<&str> = args(&["--max-wheel-hop", "none"])
        .into_iter()
        .filter(|a| *a != "--json")
        .collect();
    let (code, out, _) = wishbone(&text, dir.path());
    assert_eq!(code, 0);
    assert!(
        out.contains("FLAG: the tuned gains' wheel hops more than passive's"),
        "{out}"
    );
}

const OPT: &str = r#"
[model]
type = "quarter_car"
preset = "passenger"
[sim]
duration_s = 4.0
dt_s = 0.001
integrator = "zoh"
[road]
type = "iso8608"
class = "C"
speed_kmh = 60.0
seed = 2
[optimize]
speeds_kmh = [40.0, 80.0]
objective = "rms_body_az_mps2"
max_susp_defl_m = 0.05
[optimize.bounds]
"model.damper_ns_per_m" = [200.0, 6000.0]
"#;

#[test]
fn optimize_improves_on_the_baseline_and_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("o.toml"), OPT).unwrap();
    let args = [
        "optimize",
        "o.toml",
        "--population",
        "12",
        "--generations",
        "8",
        "--seed",
        "5",
        "--json",
        "--plot",
        "ga.png",
    ];
    let (code, out, err) = wishbone(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for speed in ["40", "80"] {
        let (b, o) = (
            v[speed]["baseline_objective"].as_f64().unwrap(),
            v[speed]["best_objective"].as_f64().unwrap(),
        );
        assert!(o <= b, "{speed} km/h: best {o} above baseline {b}");
        assert!(v[speed]["best_peak_susp_defl_m"].as_f64().unwrap() <= 0.05 * 1.05);
    }
    let (_, again, _) = wishbone(&args, dir.path());
    assert_eq!(out, again, "a fixed seed gives identical results");
    assert_eq!(
        &std::fs::read(dir.path().join("ga.png")).unwrap()[1..4],
        b"PNG"
    );
}

#[test]
fn optimize_bad_input_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (bad, extra, needle) in [
        (
            OPT.replace("[200.0, 6000.0]", "[6000.0, 200.0]"),
            "",
            "must be below max",
        ),
        (
            OPT.replace("rms_body_az_mps2", "rms_nothing"),
            "",
            "unknown objective 'rms_nothing'",
        ),
        (
            OPT.replace("model.damper_ns_per_m", "model.no_such_key"),
            "",
            "not a parameter of this model",
        ),
        (OPT.to_string(), "1", "--population 1"),
    ] {
        std::fs::write(dir.path().join("b.toml"), &bad).unwrap();
        let pop = if extra.is_empty() { "4" } else { extra };
        let (code, _, err) = wishbone(
            &[
                "optimize",
                "b.toml",
                "--population",
                pop,
                "--generations",
                "1",
            ],
            dir.path(),
        );
        assert_eq!(code, 2, "{needle}: {err}");
        assert!(err.contains(needle), "{needle}: {err}");
    }
}

#[test]
fn the_multibody_can_be_the_objective() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let scene = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 1.5\ndt_s = 0.001\n[road]\ntype = \"iso8608\"\nclass = \"C\"\nspeed_kmh = 60.0\n[optimize]\nspeeds_kmh = [60.0]\nobjective = \"rms_body_az_mps2\"\n[optimize.bounds]\n\"model.wheel_damping_ns_per_m\" = [300.0, 5000.0]\n",
        urdf.display()
    );
    std::fs::write(dir.path().join("m.toml"), scene).unwrap();
    let (code, out, err) = wishbone(
        &[
            "optimize",
            "m.toml",
            "--population",
            "6",
            "--generations",
            "3",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (b, o) = (
        v["60"]["baseline_objective"].as_f64().unwrap(),
        v["60"]["best_objective"].as_f64().unwrap(),
    );
    assert!(o < b, "best {o} vs baseline {b}");
    let c = v["60"]["best"]["model.wheel_damping_ns_per_m"]
        .as_f64()
        .unwrap();
    assert!((300.0..=5000.0).contains(&c));
    // The objectives reported are those `simulate` gives at the scene's own damping and at
    // the best one found.
    for (sets, want) in [
        (vec![], b),
        (vec![format!("model.wheel_damping_ns_per_m={c}")], o),
    ] {
        let mut args = vec!["simulate".to_string(), "m.toml".into(), "--json".into()];
        for s in sets {
            args.extend(["--set".into(), s]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, out, err) = wishbone(&args, dir.path());
        assert_eq!(code, 0, "{err}");
        let s: serde_json::Value = serde_json::from_str(&out).unwrap();
        let got = s.as_object().unwrap().values().next().unwrap()["rms_body_az_mps2"]
            .as_f64()
            .unwrap();
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "simulate {got} vs optimize {want}"
        );
    }
}

/// A damper on its own line acts at the wheel as c·MR_damper² (its line's own motion ratio):
/// the real corner with a linear 3410 N·s/m damper on SHOCK_C–SHOCK_A (MR 0.685) and no stops
/// compares with its 2-DOF as closely as the shipped corner with its coilover's 1600 N·s/m.
#[test]
fn a_damper_on_its_own_line_compares_as_well_as_the_coilover() {
    let dir = tempfile::tempdir().unwrap();
    let real = std::fs::read_to_string(root().join("urdf/corner_separate_damper.urdf")).unwrap();
    let mut lin = real.replace(
        "bump=\"3000\" rebound=\"6000\" knee=\"0.1\" bump_high=\"1000\" rebound_high=\"2000\"",
        "damping=\"3410\"",
    );
    for tag in ["<wb:bumpstop", "<wb:reboundstop"] {
        let a = lin.find(tag).unwrap();
        let b = a + lin[a..].find("/>").unwrap() + 2;
        lin.replace_range(a..b, "");
    }
    std::fs::write(dir.path().join("lin.urdf"), &lin).unwrap();
    let step = "[sim]\nduration_s = 3.0\ndt_s = 0.001\n[road]\ntype = \"step\"\nheight_m = 0.02\nat_s = 0.5\n[[case]]\nname = \"passive\"\n";
    std::fs::write(
        dir.path().join("lin.toml"),
        format!("[model]\ntype = \"multibody\"\nurdf = \"lin.urdf\"\n{step}"),
    )
    .unwrap();
    let shipped = root().join("urdf/quarter_car_double_wishbone.urdf");
    std::fs::write(
        dir.path().join("coil.toml"),
        format!(
            "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n{step}",
            shipped.display()
        ),
    )
    .unwrap();
    let run = |scene: &str| -> serde_json::Value {
        let (code, out, err) = wishbone(&["compare", scene, "--json"], dir.path());
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (sep, coil) = (run("lin.toml"), run("coil.toml"));
    let c_sep = sep["passive"]["equivalent"]["wheel_damping_ns_per_m"]
        .as_f64()
        .unwrap();
    let mr = 0.685;
    assert!(
        (c_sep / (3410.0 * mr * mr) - 1.0).abs() < 0.01,
        "c_eq {c_sep}"
    );
    let (a, b) = (
        sep["passive"]["nrmse_body_az"].as_f64().unwrap(),
        coil["passive"]["nrmse_body_az"].as_f64().unwrap(),
    );
    eprintln!(
        "separate damper: c_eq {c_sep:.1} N·s/m, NRMSE body_az {:.2} % (coilover corner {:.2} %)",
        100.0 * a,
        100.0 * b
    );
    assert!(a <= 1.05 * b + 1e-3, "{a} vs {b}");
    assert!(sep["passive"]["equivalent"]["notes"]
        .as_array()
        .unwrap()
        .is_empty());
}

/// The real corner driven into its stops (scenes/real_corner_stops.toml): the 2-DOF with each
/// element mapped to the wheel through its own line (spring and stop tables along the
/// kinematics, dampers through their motion ratios) follows the multibody where the linear
/// 2-DOF cannot.
#[test]
fn stops_and_curves_compare_through_their_own_lines() {
    use wishbone::experiment::{compare, simulate};
    use wishbone::scene::{ModelSpec, Scene};
    let sc = Scene::load(&root().join("scenes/real_corner_stops.toml"), &[]).unwrap();
    for (case, bound) in [("step_up", 0.03), ("pothole", 0.01)] {
        let c = sc.cases.iter().find(|c| c.name == case).unwrap();
        let mb = simulate::run_case(c).unwrap();
        let (nl, eq) = compare::equivalent_case(c).unwrap();
        let ModelSpec::QuarterCar(q) = &nl.model else {
            panic!("a quarter car")
        };
        assert!(q.bump_stop.is_some() && q.rebound_stop.is_some() && q.spring_table.is_some());
        let mut lin = nl.clone();
        lin.model = ModelSpec::QuarterCar(wishbone::model::params::QuarterCar {
            spring_table: None,
            damper_bump_table: None,
            damper_rebound_table: None,
            bump_stop: None,
            rebound_stop: None,
            damper_ns_per_m: eq.wheel_damping_ns_per_m,
            ..q.clone()
        });
        let az = |r: &simulate::CaseResult| r.record.get("body_az_mps2").unwrap().to_vec();
        let (a_mb, a_nl, a_lin) = (
            az(&mb),
            az(&simulate::run_case(&nl).unwrap()),
            az(&simulate::run_case(&lin).unwrap()),
        );
        let (e_nl, e_lin) = (nrmse(&a_mb, &a_nl), nrmse(&a_mb, &a_lin));
        eprintln!(
            "{case}: NRMSE body_az {:.2} % (elements at the wheel) vs {:.2} % (linear 2-DOF)",
            100.0 * e_nl,
            100.0 * e_lin
        );
        assert!(e_nl < bound, "{e_nl}");
        assert!(e_nl < 0.5 * e_lin, "{e_nl} vs {e_lin}");
    }
}
