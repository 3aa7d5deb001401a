//! The tyre in the road's plane: the Magic Formula 6.1 against an implementation written apart
//! from the published equations (tests/reference/magic_formula.py, its committed fixture), the
//! `.tir` reader's refusals as a user meets them (one line, the file and the key, exit 2), and
//! the relaxed law: its steady state is the formula's, it holds still at standstill, a
//! frictionless road gives nothing, and the two sides of a car mirror.

mod common;
use common::*;

use nalgebra::Vector3;
use std::process::Command;
use wishbone::model::tire::{read_tir, LinearTire, TireModel};
use wishbone::plant::tire::magic_formula::{evaluate_mounted, MfInput};
use wishbone::plant::tire::{Kinematics, Tire};

const TIR: &str = "tires/205_60R15_mf61.tir";

#[test]
fn the_magic_formula_equals_an_implementation_written_apart() {
    let p = read_tir(&root().join(TIR)).unwrap();
    let (head, rows) = fixture("mf61_205_60R15.csv");
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let outs = [
        "fx_n",
        "fy_n",
        "mz_nm",
        "fx0_n",
        "fy0_n",
        "kxk_n",
        "kya_n_per_rad",
        "sigma_kappa_m",
        "sigma_alpha_m",
    ];
    // Each output's scale: its largest magnitude over the grid.
    let scale: Vec<f64> = outs
        .iter()
        .map(|o| rows.iter().map(|r| r[col(o)].abs()).fold(0.0, f64::max))
        .collect();
    let mut worst = vec![0.0f64; outs.len()];
    for r in &rows {
        let o = evaluate_mounted(
            &p,
            r[col("left")] == 1.0,
            &MfInput {
                fz: r[col("fz_n")],
                kappa: r[col("kappa")],
                alpha: r[col("alpha_rad")],
                gamma: r[col("gamma_rad")],
                vcx: r[col("vcx_mps")],
                vc: r[col("vc_mps")],
            },
        );
        let ours = [
            o.fx,
            o.fy,
            o.mz,
            o.fx0,
            o.fy0,
            o.kxk,
            o.kya,
            o.sigma_kappa,
            o.sigma_alpha,
        ];
        for (k, v) in ours.iter().enumerate() {
            worst[k] = worst[k].max((v - r[col(outs[k])]).abs() / scale[k]);
        }
        // The stiffnesses alone, as the relaxed law reads them, are the formula's.
        let (kxk, kya, sk, sa) = wishbone::plant::tire::magic_formula::stiffness(
            &p,
            r[col("fz_n")],
            if r[col("left")] == 1.0 { 1.0 } else { -1.0 } * r[col("gamma_rad")],
        );
        assert_eq!(
            [kxk, kya, sk, sa],
            [o.kxk, o.kya, o.sigma_kappa, o.sigma_alpha]
        );
    }
    for (k, o) in outs.iter().enumerate() {
        println!(
            "{o}: largest difference {:.2e} of its scale {:.4e} over {} points",
            worst[k],
            scale[k],
            rows.len()
        );
        assert!(worst[k] <= 1e-9, "{o}: {:.3e} of its scale", worst[k]);
    }
}

/// `wishbone check` on the shipped file with `edit` applied: exit code and stderr.
fn check_edited(edit: impl Fn(&str) -> String) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.tir");
    let good = std::fs::read_to_string(root().join(TIR)).unwrap();
    std::fs::write(&p, edit(&good)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["check", p.to_str().unwrap()])
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn refused(edit: impl Fn(&str) -> String, needles: &[&str]) {
    let (code, err) = check_edited(edit);
    assert_eq!(code, 2, "{needles:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains("bad.tir"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' missing from: {err}");
    }
}

/// The file with the line of `key` replaced by `line` (or removed).
fn with_line(text: &str, key: &str, line: Option<&str>) -> String {
    text.lines()
        .filter_map(|l| {
            if l.split('=').next().is_some_and(|k| k.trim() == key) {
                line.map(str::to_string)
            } else {
                Some(l.to_string())
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_shipped_tyre_checks() {
    let (code, err) = check_edited(|t| t.to_string());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_tir_file_missing_a_key_is_refused_naming_it() {
    refused(
        |t| with_line(t, "PKY1", None),
        &["[LATERAL_COEFFICIENTS] PKY1", "missing"],
    );
    refused(
        |t| with_line(t, "UNLOADED_RADIUS", None),
        &["UNLOADED_RADIUS", "missing"],
    );
    refused(|t| with_line(t, "FITTYP", None), &["FITTYP", "missing"]);
    refused(
        |t| with_line(t, "LENGTH", None),
        &["[UNITS] LENGTH", "missing"],
    );
}

#[test]
fn a_tir_file_with_nan_or_garbage_is_refused_naming_the_key() {
    refused(
        |t| with_line(t, "PDY1", Some("PDY1 = NaN")),
        &["PDY1", "not a finite number"],
    );
    refused(
        |t| with_line(t, "QBZ1", Some("QBZ1 = twelve")),
        &["QBZ1", "not a number"],
    );
    refused(
        |t| with_line(t, "FNOMIN", Some("FNOMIN = -4000")),
        &["FNOMIN", "above zero"],
    );
    refused(|t| format!("{t}\nPCX1 = 1.6\n"), &["PCX1", "written twice"]);
}

#[test]
fn a_tir_file_in_another_unit_system_or_version_is_refused() {
    refused(
        |t| with_line(t, "LENGTH", Some("LENGTH = 'inch'")),
        &["[UNITS] LENGTH", "'inch'", "SI"],
    );
    refused(
        |t| with_line(t, "FORCE", Some("FORCE = 'pound_force'")),
        &["[UNITS] FORCE", "SI"],
    );
    refused(
        |t| with_line(t, "FITTYP", Some("FITTYP = 52")),
        &["FITTYP", "6.1"],
    );
}

/// A wheel rolling along +x with a slip: the contact's kinematics.
fn rolling(speed: f64, vsx: f64, vsy: f64, fz: f64, left: bool) -> Kinematics {
    let y = if left { 1.0 } else { -1.0 };
    Kinematics {
        normal: Vector3::z(),
        axis_left: Vector3::y(),
        point: Vector3::new(0.0, y, 0.0),
        slip_velocity: Vector3::new(vsx, vsy, 0.0),
        centre_velocity: Vector3::new(speed, vsy, 0.0),
        fz,
    }
}

#[test]
fn the_relaxed_slip_settles_on_the_magic_formula_without_dividing_by_the_speed() {
    let m = TireModel::MagicFormula(Box::new(read_tir(&root().join(TIR)).unwrap()));
    let p = read_tir(&root().join(TIR)).unwrap();
    let (v, vsx, vsy, fz) = (20.0, -0.4, 0.9, 3880.0);
    let mut t = Tire::new(&m, 1.0, true);
    let k = rolling(v, vsx, vsy, fz, true);
    // 2 s at 0.5 ms: many relaxation lengths (σ/V ≈ 0.03 s).
    for _ in 0..4000 {
        t.advance(&k, 5e-4);
    }
    let f = t.force(&k);
    let kappa = -vsx / v;
    let alpha = (vsy / v).atan();
    let o = evaluate_mounted(
        &p,
        true,
        &MfInput {
            fz,
            kappa,
            alpha,
            gamma: 0.0,
            vcx: v,
            vc: v.hypot(vsy),
        },
    );
    println!(
        "relaxed: κ′ {:.9} (κ {kappa:.9}), α′ {:.9} (α {alpha:.9}); Fx {:.6} ({:.6}), Fy {:.6} ({:.6}), Mz {:.6} ({:.6})",
        f.kappa, f.alpha, f.fx, o.fx, f.fy, o.fy, f.mz, o.mz
    );
    assert!((f.kappa - kappa).abs() < 1e-12 && (f.alpha - alpha).abs() < 1e-12);
    assert!((f.fx - o.fx).abs() < 1e-9 * o.fx.abs() && (f.fy - o.fy).abs() < 1e-9 * o.fy.abs());
    assert!((f.mz - o.mz).abs() < 1e-9 * o.mz.abs());
    // The force is in the world's plane at the tyre's axes: +x heading, +y left.
    assert_eq!(f.force, Vector3::new(f.fx, f.fy, 0.0));
}

#[test]
fn at_standstill_the_tyre_is_a_spring_that_neither_creeps_nor_turns_nan() {
    let m = TireModel::MagicFormula(Box::new(read_tir(&root().join(TIR)).unwrap()));
    let mut t = Tire::new(&m, 1.0, true);
    // Pushed sideways at 1 mm/s for 0.5 s, then held still: the deflection stays, and the
    // force holds (no relaxation at zero speed), finite.
    let push = rolling(0.0, 0.0, 1e-3, 3880.0, true);
    for _ in 0..1000 {
        t.advance(&push, 5e-4);
    }
    let held = rolling(0.0, 0.0, 0.0, 3880.0, true);
    let f0 = t.force(&held);
    for _ in 0..20000 {
        t.advance(&held, 5e-4);
    }
    let f1 = t.force(&held);
    println!(
        "held deflection {:?}, force {:.3} N -> {:.3} N after 10 s",
        t.deflections(),
        f0.fy,
        f1.fy
    );
    assert!(f0.fy.is_finite() && f0.fy < -40.0, "{f0:?}");
    assert_eq!(f0, f1);
    // A wheel that is not moving at all feels nothing.
    let mut still = Tire::new(&m, 1.0, true);
    for _ in 0..1000 {
        still.advance(&held, 5e-4);
    }
    let f = still.force(&held);
    assert_eq!((f.fx, f.fy), (0.0, 0.0));
    assert!(f.mz.is_finite());
}

/// The lateral force opposes the contact's lateral deflection whichever way the wheel creeps
/// or rolls: the relaxed slip already carries the rolling direction, so the formula's
/// sgn(V_cx) must not flip it (it did: a parked car's creep of ±1e-9 m/s flipped each tyre's
/// force and the car diverged).
#[test]
fn the_lateral_force_opposes_the_deflection_whichever_way_the_wheel_creeps_or_rolls() {
    let m = TireModel::MagicFormula(Box::new(read_tir(&root().join(TIR)).unwrap()));
    for left in [true, false] {
        let mut t = Tire::new(&m, 1.0, left);
        let push = rolling(0.0, 0.0, 1e-3, 3880.0, left);
        for _ in 0..1000 {
            t.advance(&push, 5e-4);
        }
        let creep = |vx: f64| t.force(&rolling(vx, 0.0, 0.0, 3880.0, left)).fy;
        let (ahead, back) = (creep(1e-9), creep(-1e-9));
        println!("left {left}: deflected 0.5 mm, creeping ahead {ahead:.6} N, back {back:.6} N");
        assert!(ahead < -40.0 && back < -40.0, "{ahead} {back}");
        assert!((ahead - back).abs() <= 1e-6 * ahead.abs(), "{ahead} {back}");
    }
    // Rolling at 10 m/s ahead and astern with the contact sliding left: settled, the force
    // pushes right in both.
    for v in [10.0, -10.0] {
        let mut t = Tire::new(&m, 1.0, true);
        let k = rolling(v, 0.0, 0.2, 3880.0, true);
        for _ in 0..4000 {
            t.advance(&k, 5e-4);
        }
        let f = t.force(&k);
        println!(
            "rolling at {v} m/s sliding left at 0.2 m/s: Fy {:.3} N",
            f.fy
        );
        assert!(f.fy < -500.0, "{v} m/s: {f:?}");
    }
}

#[test]
fn a_frictionless_road_and_a_lifted_wheel_give_nothing_in_the_plane() {
    let m = TireModel::MagicFormula(Box::new(read_tir(&root().join(TIR)).unwrap()));
    let k = rolling(20.0, -3.0, 5.0, 3880.0, true);
    let mut ice = Tire::new(&m, 0.0, true);
    ice.advance(&k, 1e-3);
    assert_eq!(ice.force(&k), Default::default());
    let mut t = Tire::new(&m, 1.0, true);
    for _ in 0..100 {
        t.advance(&k, 1e-3);
    }
    assert!(t.force(&k).fy.abs() > 100.0);
    let lifted = Kinematics { fz: 0.0, ..k };
    t.advance(&lifted, 1e-3);
    assert_eq!(t.force(&lifted), Default::default());
    assert_eq!(t.deflections(), (0.0, 0.0));
}

#[test]
fn the_right_tyre_mirrors_the_left_one() {
    let models = [
        TireModel::MagicFormula(Box::new(read_tir(&root().join(TIR)).unwrap())),
        TireModel::Linear(LinearTire {
            cornering_stiffness_n_per_rad: 60e3,
            longitudinal_stiffness_n: 80e3,
            nominal_load_n: 4000.0,
            relaxation_length_m: 0.4,
            friction: 1.0,
        }),
    ];
    for m in &models {
        let (mut l, mut r) = (Tire::new(m, 1.0, true), Tire::new(m, 1.0, false));
        // The left wheel slides left and leans right; its mirror image slides right and
        // leans left (the right-pointing axis tilts up: its left-pointing one tilts down).
        let lean = 0.03f64;
        let kl = Kinematics {
            axis_left: Vector3::new(0.0, lean.cos(), lean.sin()),
            ..rolling(15.0, -0.2, 0.7, 3500.0, true)
        };
        let kr = Kinematics {
            axis_left: Vector3::new(0.0, lean.cos(), -lean.sin()),
            ..rolling(15.0, -0.2, -0.7, 3500.0, false)
        };
        for _ in 0..500 {
            l.advance(&kl, 1e-3);
            r.advance(&kr, 1e-3);
        }
        let (fl, fr) = (l.force(&kl), r.force(&kr));
        assert_eq!(fl.fx, fr.fx);
        assert_eq!(fl.fy, -fr.fy);
        assert_eq!(fl.mz, -fr.mz);
        assert_eq!(fl.gamma, -fr.gamma);
    }
}

/// The friction ellipse's semi-axes are the law's own peaks: with the curves' shifts taken
/// out of the file (PHX*, PVX*, PHY*, PVY*: the sine form alone), the largest |Fx0| over
/// the slip ratio and |Fy0| over the slip angle are `peak_forces`' D_x and D_y, at three
/// loads, on a road of friction 0.7 (the road's friction scales both); a linear tyre's are
/// its friction circle's, and a frictionless road or a lifted wheel has none.
#[test]
fn the_peak_forces_are_the_pure_slip_curves_maxima() {
    let mut p = read_tir(&root().join(TIR)).unwrap();
    (p.phx1, p.phx2, p.pvx1, p.pvx2) = (0.0, 0.0, 0.0, 0.0);
    (p.phy1, p.phy2, p.pvy1, p.pvy2, p.pvy3, p.pvy4) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mu = 0.7;
    let road = p.on_road(mu);
    let tire = Tire::new(&TireModel::MagicFormula(Box::new(p.clone())), mu, true);
    for fz in [2000.0, 4000.0, 6500.0] {
        let (dx, dy) = tire.peak_forces(fz, 0.0);
        let (mut mx, mut my) = (0.0f64, 0.0f64);
        for i in 0..=20000 {
            let s = -1.0 + 2.0 * i as f64 / 20000.0;
            let at = |kappa: f64, alpha: f64| {
                evaluate_mounted(
                    &road,
                    true,
                    &MfInput {
                        fz,
                        kappa,
                        alpha,
                        gamma: 0.0,
                        vcx: 20.0,
                        vc: 20.0,
                    },
                )
            };
            mx = mx.max(at(s, 0.0).fx0.abs());
            my = my.max(at(0.0, 0.6 * s).fy0.abs());
        }
        assert!(
            (mx - dx).abs() < 1e-4 * dx,
            "fz {fz}: max |Fx0| {mx}, D_x {dx}"
        );
        assert!(
            (my - dy).abs() < 1e-4 * dy,
            "fz {fz}: max |Fy0| {my}, D_y {dy}"
        );
        // On the measured road they are 1/0.7 times larger.
        let dry = Tire::new(&TireModel::MagicFormula(Box::new(p.clone())), 1.0, true);
        let (ux, uy) = dry.peak_forces(fz, 0.0);
        assert!((ux * mu - dx).abs() < 1e-9 * dx && (uy * mu - dy).abs() < 1e-9 * dy);
    }
    let lin = LinearTire {
        cornering_stiffness_n_per_rad: 60000.0,
        longitudinal_stiffness_n: 80000.0,
        nominal_load_n: 4000.0,
        relaxation_length_m: 0.3,
        friction: 0.9,
    };
    let t = Tire::new(&TireModel::Linear(lin.clone()), 0.5, false);
    assert_eq!(t.peak_forces(3000.0, 0.0), (0.45 * 3000.0, 0.45 * 3000.0));
    assert_eq!(t.peak_forces(0.0, 0.0), (0.0, 0.0));
    let ice = Tire::new(&TireModel::Linear(lin), 0.0, false);
    assert_eq!(ice.peak_forces(3000.0, 0.0), (0.0, 0.0));
}
