//! The multibody against an outside engine: MuJoCo (PyPI `mujoco`, installed by scripts/test)
//! steps the same URDF corner (tests/reference/mujoco_corner.py builds its MJCF from the URDF:
//! the tree as nested bodies, the loops as connect equalities, the coilover as a tendon
//! spring-damper with wishbone's rate, preload and damping, the tyre as a tendon to a post)
//! through the same 20 mm post step, and each accuracy level's body and wheel motion is held
//! to it. Under CI a missing MuJoCo is a failure, not a skip.

mod common;
use common::*;

use std::process::Command;
use wishbone::experiment::{bench, simulate};
use wishbone::model::params::Accuracy;

#[test]
fn every_accuracy_level_agrees_with_mujoco_on_the_same_urdf() {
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
    // (level, bound on body motion NRMSE, on wheel motion NRMSE): measured 0.039/0.143 %,
    // 0.034/0.194 % and 0.045/0.295 %; the manual's 0.05 % body and 0.2–0.35 % wheel (the
    // two engines' step errors differ, so the margin is what a MuJoCo release may move).
    for (level, bb, bw) in [
        (Accuracy::Reference, 5e-4, 2e-3),
        (Accuracy::Fast, 5e-4, 2.5e-3),
        (Accuracy::Draft, 5e-4, 3.5e-3),
    ] {
        let r = simulate::run_case(&bench::multibody_case(level, None, true).unwrap()).unwrap();
        let (z, w) = (
            r.record.get("body_z_m").unwrap(),
            r.record.get("wheel_z_m").unwrap(),
        );
        assert_eq!(z.len(), mz.len(), "the same 10 s at 1 ms");
        let (eb, ew) = (nrmse(z, &mz), nrmse(w, &mw));
        eprintln!(
            "{level:?} against MuJoCo: NRMSE body_z {:.3} %, wheel_z {:.3} %",
            100.0 * eb,
            100.0 * ew
        );
        assert!(eb < bb && ew < bw, "{level:?}: {eb} {ew}");
    }
}
