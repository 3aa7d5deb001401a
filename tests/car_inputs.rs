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
/// every signal has an NRMSE, and the two models agree in their statistics to a few percent
/// on seed 000's road.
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
    let eq = wishbone::car_equivalent::derive(&spec, &front, &rear, 9.81).unwrap();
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
        assert!(n.is_finite() && n > 0.0 && n < 0.6, "{s}");
    }
    let m = |model: &str, k: &str| c[model][k].as_f64().unwrap();
    for k in ["rms_roll_acc_radps2", "rms_pitch_acc_radps2"] {
        let (a, b) = (m("multibody", k), m("full_car", k));
        assert!((a - b).abs() < 0.1 * a, "{k}: {a} vs {b}");
    }
    assert!(c["causes"].as_array().unwrap().len() >= 3);
}
