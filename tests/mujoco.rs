//! The multibody against an outside engine: MuJoCo (PyPI `mujoco`, installed by scripts/test)
//! steps the same URDF corner (tests/reference/mujoco_corner.py builds its MJCF from the URDF:
//! the tree as nested bodies, the loops as connect equalities, the coilover as a tendon
//! spring-damper with wishbone's rate, preload and damping, the tyre as a tendon to a post)
//! through the same 20 mm post step, and each accuracy level's body and wheel motion is held
//! to it; and the same assembled car URDF (tests/reference/mujoco_car.py: springs and dampers
//! as tendons, the anti-roll bars and one-sided post tyres as forces at every stage of RK4)
//! over the one-side bump, the converged answer the car's formulations are held to. Under CI
//! a missing MuJoCo is a failure, not a skip.

mod common;
use common::*;

use std::process::Command;
use wishbone::experiment::{bench, simulate};
use wishbone::model::params::Accuracy;

/// Whether MuJoCo can be run; under CI its absence fails the test.
fn have_mujoco() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import mujoco"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "MuJoCo is missing under CI: scripts/test installs it (pip install mujoco)"
        );
        eprintln!("mujoco not installed: skipped outside CI (run scripts/test)");
    }
    ok
}

#[test]
fn every_accuracy_level_agrees_with_mujoco_on_the_same_urdf() {
    if !have_mujoco() {
        return;
    }
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let mech = wishbone::model::urdf::load(&urdf).unwrap();
    let eq = wishbone::reduce::equivalent::equivalent(&mech, wishbone::model::params::G).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("mujoco.csv");
    let out = Command::new("python3")
        .arg(root().join("tests/reference/mujoco_corner.py"))
        .arg(&urdf)
        .args(["--spring-rate", &eq.spring_rate_n_per_m.to_string()])
        .args(["--preload", &eq.spring_preload_n.to_string()])
        .args(["--damping", &eq.damper_ns_per_m.to_string()])
        .args(["--tire-load", &eq.tire_load_n.to_string()])
        // RK4 at 0.1 ms: the converged answer (MuJoCo's own Euler at 1 ms is as far from it
        // as our levels are).
        .args(["--dt", "1e-4", "--integrator", "RK4"])
        .args(["--reps", "1", "--trajectory", traj.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (head, rows) = read_csv(&traj);
    let col = |name: &str| -> Vec<f64> {
        let i = head.iter().position(|h| h == name).unwrap();
        rows.iter().map(|r| r[i]).collect()
    };
    let (mz, mw) = (col("body_z_m"), col("wheel_z_m"));
    // (level, dt, bound on body motion NRMSE, on wheel motion NRMSE), against MuJoCo's RK4 at
    // 0.1 ms. Our corner at dt/16 (converged: the converge study's finest levels agree to
    // 0.004 %) meets it at 0.060 % body and 0.009 % wheel: the two models differ by that much
    // (MuJoCo's tyre is a two-sided tendon from the hub to the post, ours a post under the
    // rim's lowest point), so the body bounds are that gap with a margin. At 1 ms, measured:
    // reference 0.051/0.037 %, fast 0.042/0.073 %, draft 0.029/0.147 %.
    for (level, dt, bb, bw) in [
        (Accuracy::Reference, 1e-3 / 16.0, 8e-4, 2e-4),
        (Accuracy::Reference, 1e-3, 8e-4, 6e-4),
        (Accuracy::Fast, 1e-3, 8e-4, 1e-3),
        (Accuracy::Draft, 1e-3, 8e-4, 2e-3),
    ] {
        let mut c = bench::multibody_case(level, None, true).unwrap();
        c.sim.dt_s = dt;
        c.sim.output_dt_s = Some(1e-3);
        let r = simulate::run_case(&c).unwrap();
        let (z, w) = (
            r.record.get("body_z_m").unwrap(),
            r.record.get("wheel_z_m").unwrap(),
        );
        assert_eq!(z.len(), mz.len(), "the same 10 s at 1 ms");
        let (eb, ew) = (nrmse(z, &mz), nrmse(w, &mw));
        eprintln!(
            "{level:?} at dt {dt:e} s against MuJoCo: NRMSE body_z {:.3} %, wheel_z {:.3} %",
            100.0 * eb,
            100.0 * ew
        );
        assert!(eb < bb && ew < bw, "{level:?} at {dt} s: {eb} {ew}");
    }
}

/// The whole car on the one-side bump (`scenes/car_bump_one_side.toml`: 40 mm under the left
/// wheels at 36 km/h) against MuJoCo stepping the same assembled URDF with RK4 at 0.1 ms, its
/// bars and tyres evaluated at every stage (the converged answer: RK4 at 1 ms is already within
/// 0.04 % of it). Heave, pitch and roll from the start and the four tyre forces, NRMSE over
/// the reference's standard deviation. Measured: the maximal formulation at dt/8 agrees with it
/// to 0.006 % (heave), 0.001 % (pitch, roll, tyres) — two engines written apart on one answer;
/// at the shipped 1 ms the maximal formulation is 0.010–0.015 % / 0.013–0.025 % off it and the
/// default tree (3 rapier steps of one substep) 0.007–0.020 % / 0.012–0.026 % (the goal: 0.3 %
/// and 1 %; at 2 rapier steps of 2 substeps 0.03–0.06 % / 0.05–0.09 %; before its links'
/// velocities were brought to the step's end, 0.31–0.41 % / 1.02–1.85 %). Bounds: each figure
/// with its margin.
#[test]
fn the_car_agrees_with_mujoco_on_a_one_side_bump() {
    if !have_mujoco() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (urdf, traj) = (dir.path().join("car.urdf"), dir.path().join("mujoco.csv"));
    let car = wishbone::kinematics::car::load(&root().join("cars/passenger.toml")).unwrap();
    std::fs::write(&urdf, wishbone::model::car::write_urdf(&car)).unwrap();
    let out = Command::new("python3")
        .arg(root().join("tests/reference/mujoco_car.py"))
        .arg(&urdf)
        .args(["--speed", "10", "--track", "left"])
        .args(["--height", "0.04", "--at", "3", "--length", "0.6"])
        .args(["--duration", "1.5", "--dt", "1e-4", "--out", "1e-3"])
        .args(["--integrator", "RK4"])
        .args(["--gravity", &wishbone::model::params::G.to_string()])
        .args(["--trajectory", traj.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    eprintln!("MuJoCo: {v}");
    let (head, rows) = read_csv(&traj);
    let col = |name: &str| -> Vec<f64> {
        let i = head.iter().position(|h| h == name).unwrap();
        rows.iter().map(|r| r[i]).collect()
    };
    let names = [
        "heave_m",
        "pitch_rad",
        "roll_rad",
        "fl_tire_force_n",
        "fr_tire_force_n",
        "rl_tire_force_n",
        "rr_tire_force_n",
    ];
    // (label, settings, bound on heave/pitch/roll, bound on the tyre forces).
    for (label, sets, b_att, b_tyre) in [
        (
            "maximal at dt/8",
            vec![
                "model.formulation=\"maximal\"",
                "sim.dt_s=0.000125",
                "sim.output_dt_s=0.001",
            ],
            1.5e-4,
            6e-5,
        ),
        (
            "maximal at 1 ms",
            vec!["model.formulation=\"maximal\""],
            4e-4,
            5e-4,
        ),
        ("the default tree at 1 ms", vec![], 4e-4, 6e-4),
    ] {
        let r = run_case("scenes/car_bump_one_side.toml", "left_bump", &sets).record;
        for n in names {
            let ours = r.get(n).unwrap();
            let theirs = col(n);
            assert_eq!(ours.len(), theirs.len(), "the same 1.5 s at 1 ms samples");
            let e = if n.ends_with("_n") {
                nrmse_std(&theirs, ours)
            } else {
                let o: Vec<f64> = ours.iter().map(|x| x - ours[0]).collect();
                nrmse_std(&theirs, &o)
            };
            eprintln!("{label}: {n} {:.4} % of MuJoCo's", 100.0 * e);
            let bound = if n.ends_with("_n") { b_tyre } else { b_att };
            assert!(e < bound, "{label}: {n} {e}");
        }
    }
}
