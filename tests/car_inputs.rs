//! The car's scene inputs: inertial loads need held patches, bad patch settings are one line
//! and exit 2, and `compare` on a car scene runs the 7-DOF derived from it.

mod common;
use common::*;

fn scene(dir: &std::path::Path, model_extra: &str, tail: &str) -> std::path::PathBuf {
    let car = root().join("cars/passenger.toml");
    let p = dir.join("s.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"t\"\n[model]\ntype = \"car\"\ncar = \"{}\"\n{model_extra}\n[sim]\nduration_s = 0.2\ndt_s = 0.001\n[road]\ntype = \"flat\"\n{tail}\n[[case]]\nname = \"a\"\n",
            car.display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn inertial_loads_need_held_patches_and_bad_patch_settings_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let lateral = "[lateral]\ntype = \"ramp\"\nheight_m = 3.0\nat_s = 0.0\nlength_s = 0.1\n";
    for (extra, tail, want) in [
        ("", lateral, "contact_patch = \"held\""),
        ("contact_patch = \"stuck\"", "", "\"free\" or \"held\""),
        ("patch_stiffness_n_per_m = 1e5", "", "free contact patches have no stiffness"),
        (
            "contact_patch = \"held\"\npatch_stiffness_n_per_m = -3.0",
            "",
            "patch_stiffness_n_per_m",
        ),
        (
            "contact_patch = \"held\"",
            "[lateral]\ntype = \"ramp\"\nheight_m = 3.0\nspeed_kmh = 20.0\nat_m = 1.0\nlength_m = 1.0\n",
            "profile in time",
        ),
        ("road_contact = \"rubber\"", "", "\"post\" or \"surface\""),
        // The flat road of `scene` has no speed: nothing to drive over.
        ("road_contact = \"surface\"", "", "the road needs speed_kmh"),
    ] {
        let p = scene(dir.path(), extra, tail);
        let (code, out, err) = wishbone(&["simulate", p.to_str().unwrap()], dir.path());
        assert_eq!(code, 2, "{extra} / {tail}: {out} {err}");
        assert!(err.contains(want), "{extra}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("s.toml"), "{err}");
    }
    // The same lateral load with the patches held runs, and rolls the car left side up.
    let expect = format!("{lateral}[[expect]]\nmetric = \"final_roll_rad\"\nmin = 1e-4\n");
    let p = scene(dir.path(), "contact_patch = \"held\"", &expect);
    let (code, out, err) = wishbone(&["test", p.to_str().unwrap()], dir.path());
    assert_eq!(code, 0, "{out} {err}");
    assert!(out.contains("PASS t/a final_roll_rad"), "{out}");
}

/// `compare` on a car scene: the 7-DOF's parameters are those `car_equivalent::derive` gives,
/// every signal has an NRMSE under 5 %, and the two models agree in their statistics to a few
/// percent on seed 000's road.
#[test]
fn compare_on_a_car_scene_runs_the_derived_seven_dof() {
    let dir = tempfile::tempdir().unwrap();
    let sc = root().join("scenes/car_iso_c_72kmh.toml");
    let (code, out, err) = wishbone(
        &[
            "compare",
            sc.to_str().unwrap(),
            "--json",
            "--set",
            "sim.duration_s=4",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let c = &v["passive"];
    let (spec, front, rear) =
        wishbone::model::car::read(&root().join("cars/passenger.toml")).unwrap();
    let eq = wishbone::reduce::car_equivalent::derive(&spec, &front, &rear, 9.81).unwrap();
    let fc = &c["equivalent"]["full_car"];
    assert!(
        (fc["body_mass_kg"].as_f64().unwrap() - eq.full_car.body_mass_kg).abs() < 1e-9,
        "{fc}"
    );
    assert!(fc["roll_axis_height_m"].as_f64().is_some(), "{fc}");
    let sigs = c["signals"].as_array().unwrap();
    assert_eq!(sigs.len(), 7);
    for s in sigs {
        let n = s["nrmse"].as_f64().unwrap();
        // Measured 0.4–2.0 % over these 4 s; a road met at different times by the two models
        // (the car's wheel sites once measured from the CG, the 7-DOF's from the front axle)
        // gave 15–24 %.
        assert!(n.is_finite() && n > 0.0 && n < 0.05, "{s}");
    }
    let m = |model: &str, k: &str| c[model][k].as_f64().unwrap();
    for k in ["rms_roll_acc_radps2", "rms_pitch_acc_radps2"] {
        let (a, b) = (m("multibody", k), m("full_car", k));
        assert!((a - b).abs() < 0.1 * a, "{k}: {a} vs {b}");
    }
    assert!(c["causes"].as_array().unwrap().len() >= 3);
}

/// The car file's chassis mass and each axle's coilover at the wheel can be set from the
/// scene (what `optimize` and seed 003's weights on the car use); bad values are one line.
#[test]
fn car_overrides_reach_the_car_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, want) in [
        ("chassis_mass_kg = -3.0", "chassis_mass_kg"),
        (
            "front_wheel_rate_n_per_m = \"soft\"",
            "front_wheel_rate_n_per_m",
        ),
        ("formulation = \"lagrange\"", "\"reduced\" or \"maximal\""),
    ] {
        let p = scene(dir.path(), extra, "");
        let (code, _, err) = wishbone(&["check", p.to_str().unwrap()], dir.path());
        assert_eq!(code, 2, "{extra}: {err}");
        assert!(
            err.contains(want) && err.trim().lines().count() == 1,
            "{err}"
        );
    }
    // A heavier chassis and stiffer front springs: the scene's car carries the new weight.
    let p = scene(
        dir.path(),
        "chassis_mass_kg = 1400.0\nfront_wheel_rate_n_per_m = 30000.0",
        "",
    );
    let sc = wishbone::scene::Scene::load(&p, &[]).unwrap();
    let wishbone::scene::ModelSpec::Car(c) = &sc.cases[0].model else {
        panic!("not a car")
    };
    let st = wishbone::kinematics::car::statics(&c.spec, &c.front, &c.rear, 9.81).unwrap();
    let corners = st.mass_kg - 1400.0;
    let (spec, front, rear) =
        wishbone::model::car::read(&root().join("cars/passenger.toml")).unwrap();
    let base = wishbone::kinematics::car::statics(&spec, &front, &rear, 9.81).unwrap();
    assert!((corners - (base.mass_kg - spec.chassis_mass_kg)).abs() < 1e-9);
    let w: f64 = st.tire_load_n.iter().sum();
    assert!((w - st.mass_kg * 9.81).abs() < 1e-6 * w, "{w}");
    let eq = wishbone::reduce::equivalent::equivalent(&c.front, 9.81).unwrap();
    assert!(
        (eq.wheel_rate_n_per_m - 30000.0).abs() < 1e-6 * 30000.0,
        "{}",
        eq.wheel_rate_n_per_m
    );
}

/// `optimize` runs its GA on the multibody car (maximal coordinates) and finds nothing worse
/// than the baseline it starts from.
#[test]
fn optimize_runs_on_the_car() {
    let dir = tempfile::tempdir().unwrap();
    let sc = root().join("scenes/car_optimize.toml");
    let (code, out, err) = wishbone(
        &[
            "optimize",
            sc.to_str().unwrap(),
            "--population",
            "4",
            "--generations",
            "2",
            "--json",
            "--set",
            "sim.duration_s=2",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let r = v.as_object().unwrap().values().next().unwrap();
    let (b, best) = (
        r["baseline_objective"].as_f64().unwrap(),
        r["best_objective"].as_f64().unwrap(),
    );
    assert!(best.is_finite() && best <= b + 1e-12, "{best} vs {b}");
    assert_eq!(r["best"].as_object().unwrap().len(), 4);
    // The best point's objective is what `simulate` gives with its four values set.
    let objective = std::fs::read_to_string(&sc).unwrap();
    let objective = objective
        .lines()
        .find_map(|l| l.strip_prefix("objective = "))
        .unwrap()
        .trim_matches('"')
        .to_string();
    let mut args: Vec<String> = vec![
        "simulate".into(),
        sc.to_str().unwrap().into(),
        "--json".into(),
        "--set".into(),
        "sim.duration_s=2".into(),
    ];
    // Each value as printed (serde_json's parser may move a float by an ulp, and the GA's
    // objective on this road is not smooth at that scale).
    for k in r["best"].as_object().unwrap().keys() {
        let at = out.find(&format!("\"{k}\": ")).unwrap() + k.len() + 4;
        let v = &out[at..at + out[at..].find([',', '\n', '}']).unwrap()];
        args.extend(["--set".into(), format!("{k}={}", v.trim())]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = wishbone(&args, dir.path());
    assert_eq!(code, 0, "{err}");
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    let got = s.as_object().unwrap().values().next().unwrap()[&objective]
        .as_f64()
        .unwrap();
    assert!(
        (got - best).abs() <= 1e-9 * best,
        "{objective}: simulate {got} vs optimize {best}"
    );
}
