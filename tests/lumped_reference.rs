//! The lumped models against an independent solver: tests/reference/lumped_reference.py
//! (scipy solve_ivp, DOP853, rtol 1e-10) wrote the fixtures from the free-body equations.

mod common;
use common::*;

#[test]
fn quarter_car_seed001_step_matches_scipy() {
    let r = run_case("scenes/seed001_quarter_step.toml", "passive", &[]);
    let (h, rows) = fixture("seed001_step.csv");
    for s in ["body_z_m", "wheel_z_m"] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("{s}: max error {e:e}");
        assert!(e < 1e-6, "{s}: max error {e:e} m");
    }
    // Velocities jump at t = 1 s (the tyre damper's impulse): compare away from it.
    for s in ["body_vz_mps", "wheel_vz_mps"] {
        let e = max_error(&r.record, &h, &rows, s, &[1.0]);
        eprintln!("{s}: max error {e:e}");
        assert!(e < 1e-5, "{s}: max error {e:e} m/s");
    }
}

#[test]
fn quarter_car_zoh_is_exact_on_a_step() {
    let r = run_case(
        "scenes/seed001_quarter_step.toml",
        "passive",
        &["sim.integrator=\"zoh\""],
    );
    let (h, rows) = fixture("seed001_step.csv");
    for s in ["body_z_m", "wheel_z_m"] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("{s}: max error {e:e}");
        assert!(e < 1e-8, "{s}: max error {e:e} m");
    }
}

#[test]
fn half_car_bump_matches_scipy() {
    let r = run_case("scenes/seed003_halfcar_weights.toml", "mass_1200kg", &[]);
    let (h, rows) = fixture("halfcar_bump.csv");
    let e = max_error(&r.record, &h, &rows, "body_z_m", &[]);
    eprintln!("half car body_z_m: max error {e:e}");
    assert!(e < 1e-6, "body_z_m: {e:e} m");
    let e = max_error(&r.record, &h, &rows, "pitch_rad", &[]);
    eprintln!("half car pitch_rad: max error {e:e}");
    assert!(e < 1e-6, "pitch_rad: {e:e} rad");
    for (sig, unit) in [("body_vz_mps", "m/s"), ("pitch_rate_radps", "rad/s")] {
        let e = max_error(&r.record, &h, &rows, sig, &[]);
        eprintln!("half car {sig}: max error {e:e}");
        assert!(e < 1e-5, "{sig}: {e:e} {unit}");
    }
}

#[test]
fn half_car_4dof_matches_scipy() {
    let r = run_case("scenes/seed003_halfcar_4dof.toml", "mass_1200kg", &[]);
    let (h, rows) = fixture("halfcar4_bump.csv");
    for (sig, bound) in [
        ("body_z_m", 1e-6),
        ("pitch_rad", 1e-6),
        ("front_wheel_z_m", 1e-6),
        ("rear_wheel_z_m", 1e-6),
        ("body_vz_mps", 1e-5),
        ("pitch_rate_radps", 1e-5),
    ] {
        let e = max_error(&r.record, &h, &rows, sig, &[]);
        eprintln!("4-DOF half car {sig}: max error {e:e}");
        assert!(e < bound, "{sig}: {e:e}");
    }
}

#[test]
fn full_car_with_tyre_damping_antiroll_bars_and_skyhook_matches_scipy() {
    let r = run_case("tests/scenes/ref_fullcar_arb_skyhook.toml", "skyhook", &[]);
    let (h, rows) = fixture("fullcar_arb_skyhook.csv");
    for (sig, bound) in [
        ("body_z_m", 1e-6),
        ("pitch_rad", 1e-6),
        ("roll_rad", 1e-6),
        ("fl_wheel_z_m", 1e-6),
        ("fr_wheel_z_m", 1e-6),
        ("rl_wheel_z_m", 1e-6),
        ("rr_wheel_z_m", 1e-6),
        ("body_vz_mps", 1e-5),
        ("pitch_rate_radps", 1e-5),
        ("roll_rate_radps", 1e-5),
        // 1500 N·s/m × 1e-5 m/s.
        ("fl_actuator_force_n", 2e-2),
    ] {
        let e = max_error(&r.record, &h, &rows, sig, &[]);
        eprintln!("7-DOF with ARB and skyhook {sig}: max error {e:e}");
        assert!(e < bound, "{sig}: {e:e}");
    }
    // The case exercises what it says: the bars and the actuators carry load.
    let roll = r.record.get("roll_rad").unwrap();
    assert!(roll.iter().fold(0.0f64, |m, v| m.max(v.abs())) > 1e-3);
}

#[test]
fn full_car_bump_matches_scipy() {
    let r = run_case("tests/scenes/ref_fullcar_bump.toml", "passive", &[]);
    let (h, rows) = fixture("fullcar_bump.csv");
    for s in [
        "body_z_m",
        "fl_wheel_z_m",
        "fr_wheel_z_m",
        "rl_wheel_z_m",
        "rr_wheel_z_m",
    ] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("{s}: max error {e:e}");
        assert!(e < 1e-6, "{s}: {e:e} m");
    }
    for s in ["pitch_rad", "roll_rad"] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("{s}: max error {e:e}");
        assert!(e < 1e-6, "{s}: {e:e} rad");
    }
}

#[test]
fn rk4_is_fourth_order() {
    let (h, rows) = fixture("seed001_step.csv");
    let errs: Vec<f64> = [0.005, 0.0025, 0.00125]
        .iter()
        .map(|dt| {
            let set = format!("sim.dt_s={dt}");
            let r = run_case("scenes/seed001_quarter_step.toml", "passive", &[&set]);
            max_error(&r.record, &h, &rows, "body_z_m", &[])
        })
        .collect();
    eprintln!("RK4 errors at dt 0.005, 0.0025, 0.00125 s: {errs:?}");
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "halving dt divides the error by {ratio} (errors {errs:?})"
        );
    }
}

/// The quarter car with a spring table, a digressive damper, both stops and tyre lift-off
/// (scenes/quarter_car_stops.toml) against scipy on the same equations.
#[test]
fn quarter_car_with_stops_matches_scipy() {
    let r = run_case("scenes/quarter_car_stops.toml", "passive", &[]);
    let (h, rows) = fixture("quarter_stops.csv");
    for s in ["body_z_m", "wheel_z_m"] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("stops {s}: max error {e:e}");
        assert!(e < 1e-6, "{s}: max error {e:e} m");
    }
    for s in ["body_vz_mps", "wheel_vz_mps"] {
        let e = max_error(&r.record, &h, &rows, s, &[]);
        eprintln!("stops {s}: max error {e:e}");
        assert!(e < 1e-4, "{s}: max error {e:e} m/s");
    }
    // The run goes through every branch: bump stop, rebound stop and lift-off.
    let max = |s: &str| {
        r.record
            .get(s)
            .unwrap()
            .iter()
            .cloned()
            .fold(f64::MIN, f64::max)
    };
    let min = |s: &str| {
        r.record
            .get(s)
            .unwrap()
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min)
    };
    assert!(max("bumpstop_force_n") > 1000.0);
    assert!(min("reboundstop_force_n") < -100.0);
    assert_eq!(min("tire_force_n"), 0.0);
}
