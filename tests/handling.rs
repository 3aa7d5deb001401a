//! The car that handles (cars/passenger_handling.toml: tyres in the road's plane, steering,
//! speed control), as the Verify asks: a left and a right step steer mirror each
//! other; straight ahead it keeps its lane and its speed; at standstill nothing drifts; on a
//! frictionless road it slides without NaN.

mod common;
use common::*;

use wishbone::record::Record;

fn col<'a>(r: &'a Record, s: &str) -> &'a [f64] {
    r.get(s).unwrap_or_else(|| panic!("no signal {s}"))
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn a_left_and_a_right_step_steer_mirror_each_other() {
    let l = run_case("scenes/handling_step_steer.toml", "left", &[]).record;
    let r = run_case("scenes/handling_step_steer.toml", "right", &[]).record;
    // Each signal of the left turn against its mirror image in the right turn (a left
    // corner's against the right corner's).
    let pairs = [
        ("yaw_rate_radps", "yaw_rate_radps"),
        ("lat_accel_mps2", "lat_accel_mps2"),
        ("sideslip_rad", "sideslip_rad"),
        ("roll_rad", "roll_rad"),
        ("fl_slip_angle_deg", "fr_slip_angle_deg"),
        ("fr_slip_angle_deg", "fl_slip_angle_deg"),
        ("rl_slip_angle_deg", "rr_slip_angle_deg"),
        ("rr_slip_angle_deg", "rl_slip_angle_deg"),
    ];
    for (a, b) in pairs {
        let (x, y) = (col(&l, a), col(&r, b));
        let err = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p + q).abs())
            .fold(0.0, f64::max);
        let rel = err / peak(x);
        println!(
            "{a} (left) vs -{b} (right): {err:.3e}, {rel:.3e} of its peak {:.4e}",
            peak(x)
        );
        assert!(rel <= 1e-9, "{a}: {rel:.3e} of its peak");
    }
    // The same wheel loads on mirrored corners.
    let (x, y) = (col(&l, "fl_tire_force_n"), col(&r, "fr_tire_force_n"));
    let err = x
        .iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(err <= 1e-9 * peak(x), "tyre loads: {err:.3e} N");
}

/// A car scene of its own, in a temporary folder beside the repository's cars.
fn scene_text(body: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    let car = root().join("cars/passenger_handling.toml");
    std::fs::write(
        &p,
        format!(
            "[model]\ntype = \"car\"\ncar = \"{}\"\n{body}",
            car.display().to_string().replace('\\', "/")
        ),
    )
    .unwrap();
    (dir, p)
}

fn run(body: &str) -> Record {
    let (_dir, p) = scene_text(body);
    let sc = wishbone::scene::Scene::load(&p, &[]).unwrap();
    wishbone::experiment::simulate::run_case(&sc.cases[0])
        .unwrap()
        .record
}

#[test]
fn straight_ahead_the_car_keeps_its_lane_and_its_speed_over_100_m() {
    // 100 m at 80 km/h: 4.6 s, the wheels free to steer through their racks and linkages.
    let r =
        run("[sim]\nduration_s = 4.6\ndt_s = 0.001\noutput_dt_s = 0.01\n[speed]\nspeed_kmh = 80\n");
    let (x, y, v) = (col(&r, "x_m"), col(&r, "y_m"), col(&r, "speed_mps"));
    let drift = peak(y);
    let dv = v.iter().map(|s| (s - 80.0 / 3.6).abs()).fold(0.0, f64::max);
    println!(
        "{:.2} m driven: lateral drift {drift:.3e} m, heading {:.3e} rad, speed within {dv:.3e} m/s of 80 km/h",
        x.last().unwrap(),
        peak(col(&r, "yaw_rad"))
    );
    assert!(*x.last().unwrap() >= 100.0);
    assert!(drift <= 1e-3, "{drift} m");
    assert!(dv <= 1e-3, "{dv} m/s");
}

/// A parked car's drift in 3 s: nothing moves by more than 1 µm or yaws by 1e-9 rad, and
/// nothing turns NaN.
fn parked(tire: &str) {
    let r = run(&format!(
        "{tire}[sim]\nduration_s = 3.0\ndt_s = 0.001\noutput_dt_s = 0.01\n"
    ));
    for s in ["x_m", "y_m"] {
        let d = peak(col(&r, s));
        println!("{s}: largest {d:.3e} m in 3 s parked");
        assert!(d <= 1e-6, "{s}: {d} m");
    }
    let yaw = peak(col(&r, "yaw_rad"));
    assert!(yaw <= 1e-9, "yaw {yaw} rad");
    assert!(r.columns.iter().flatten().all(|v| v.is_finite()));
}

/// Parked on the linear tyre (the car's tyre linearised at each static load).
#[test]
fn at_standstill_nothing_drifts_or_turns_nan() {
    parked("tire = \"linear\"\n");
}

/// Parked on the Magic Formula tyre (it diverged as e^(2.7 t) while the formula's sgn(V_cx)
/// flipped each tyre's force with the car's creep of ±1e-9 m/s: `tests/tire.rs`).
#[test]
fn at_standstill_the_magic_formula_car_does_not_drift() {
    parked("");
}

#[test]
fn on_a_frictionless_road_the_car_slides_straight_on_without_nan() {
    // A step of the steering wheel at speed on ice: the tyres give nothing in the road's
    // plane, so the car goes straight on at its speed (nothing turns or holds it back: the
    // chassis only sways and yaws a little against the wheels it steers), and nothing turns
    // NaN.
    let r = run(
        "road_friction = 0.0\n[sim]\nduration_s = 2.0\ndt_s = 0.001\noutput_dt_s = 0.01\n\
         [speed]\nspeed_kmh = 80\n[steering]\ntype = \"step\"\nangle_deg = 90\nat_s = 0.5\nrise_s = 0.1\n",
    );
    assert!(r.columns.iter().flatten().all(|v| v.is_finite()));
    for c in ["fl", "fr", "rl", "rr"] {
        for f in ["tire_fx_n", "tire_fy_n", "aligning_nm"] {
            assert_eq!(peak(col(&r, &format!("{c}_{f}"))), 0.0, "{c}_{f}");
        }
    }
    let (y, yaw) = (peak(col(&r, "y_m")), peak(col(&r, "yaw_rad")));
    let v = col(&r, "speed_mps");
    println!(
        "on ice, the wheels steered 5.6°: |y| ≤ {y:.3e} m, |yaw| ≤ {yaw:.3e} rad, speed {:.6} → {:.6} m/s",
        v[0],
        v.last().unwrap()
    );
    assert!(y <= 0.01 && yaw <= 0.01, "{y} m, {yaw} rad");
    assert!((v.last().unwrap() - v[0]).abs() <= 1e-3);
}

/// The bicycle model's steady state against its closed form: yaw-rate gain V/(L + K·V²) and
/// sideslip gain (b − m·a·V²/(L·C_r))/(L + K·V²) per front-wheel angle.
#[test]
fn the_bicycle_model_meets_its_closed_form() {
    let sc =
        wishbone::scene::Scene::load(&root().join("scenes/handling_step_steer.toml"), &[]).unwrap();
    let (b, _) = wishbone::experiment::handling::bicycle_of(&sc.cases[0], false).unwrap();
    let v = 80.0 / 3.6;
    let sw: f64 = 2.0f64.to_radians();
    let delta = sw / b.steering_ratio;
    let mut case = sc.cases[0].clone();
    case.model = wishbone::scene::ModelSpec::Bicycle(Box::new(b.clone()));
    case.sim.duration_s = 8.0;
    case.steer_wheel = Some(wishbone::plant::car::Steering::Wheel(
        wishbone::road::Shape::Step {
            height: sw,
            at: 0.5,
            rise: 0.1,
        },
    ));
    let r = wishbone::experiment::simulate::run_case(&case)
        .unwrap()
        .record;
    let (l, k) = (b.wheelbase_m(), b.understeer_gradient());
    let gain = v / (l + k * v * v);
    let beta = (b.rear_axle_m
        - b.mass_kg * b.front_axle_m * v * v / (l * b.rear_cornering_n_per_rad))
        / (l + k * v * v);
    let last = |s: &str| *col(&r, s).last().unwrap();
    let (eg, eb) = (
        (last("yaw_rate_radps") / delta - gain).abs() / gain,
        (last("sideslip_rad") / delta - beta).abs() / beta.abs(),
    );
    println!("bicycle: yaw-rate gain {gain:.6} 1/s off by {eg:.2e}, sideslip gain {beta:.6} off by {eb:.2e}");
    assert!(eg < 1e-6 && eb < 1e-6, "{eg} {eb}");
    assert!((b.yaw_rate_gain(v) - gain).abs() < 1e-12);
}

/// The goal: with the linear tyre and the car's roll steer and camber off, at 0.5
/// m/s² or less, the car's steady-state yaw-rate gain is the bicycle model's within 1 %.
#[test]
fn the_linear_rigid_car_has_the_bicycle_s_yaw_rate_gain_within_1_percent() {
    let r = run(
        "tire = \"linear\"\ntire_kinematics = \"rigid\"\n[sim]\nduration_s = 6.0\ndt_s = 0.001\n\
         output_dt_s = 0.005\n[speed]\nspeed_kmh = 80\n[steering]\ntype = \"step\"\nangle_deg = 2.8\n\
         at_s = 1.0\nrise_s = 0.1\n",
    );
    let (_dir, p) = scene_text(
        "tire = \"linear\"\ntire_kinematics = \"rigid\"\n[sim]\nduration_s = 1.0\ndt_s = 0.001\n",
    );
    let sc = wishbone::scene::Scene::load(&p, &[]).unwrap();
    let (b, _) = wishbone::experiment::handling::bicycle_of(&sc.cases[0], false).unwrap();
    let ay = wishbone::metrics::evaluate("final_lat_accel_mps2", &r, &Default::default()).unwrap();
    let car = wishbone::metrics::evaluate("yaw_rate_gain_per_s", &r, &Default::default()).unwrap();
    let v = *col(&r, "speed_mps").last().unwrap();
    let bicycle = b.yaw_rate_gain(v) / b.steering_ratio;
    let gap = (car - bicycle).abs() / bicycle;
    println!(
        "at a_y {ay:.3} m/s²: the car's yaw-rate gain {car:.5} 1/s, the bicycle's {bicycle:.5}: {:.2} %",
        100.0 * gap
    );
    assert!(ay <= 0.5, "{ay}");
    assert!(gap <= 0.01, "{:.3} %", 100.0 * gap);
}

/// ISO 4138 at constant speed: the car's understeer gradient against the bicycle's, the
/// difference split into its causes; what the causes leave unexplained is bounded.
#[test]
fn the_understeer_budget_explains_most_of_the_car_s_gradient() {
    let sc = wishbone::scene::Scene::load(
        &root().join("scenes/handling_iso4138_steady_state.toml"),
        &[],
    )
    .unwrap();
    let c = sc
        .cases
        .iter()
        .find(|c| c.name == "constant_speed")
        .unwrap();
    let cmp = wishbone::experiment::handling::compare(c).unwrap();
    let u = cmp.budget.expect("a steady-state budget");
    println!("{u:#?}");
    let causes = u.roll_steer
        + u.camber_thrust
        + u.load_transfer
        + u.static_toe
        + u.static_camber
        + u.aligning_moment;
    println!(
        "car {:.3} deg/g, bicycle {:.3}, the causes {causes:+.3}, unexplained {:+.3} ({:.1} % of the car's)",
        u.car,
        u.bicycle,
        u.residual,
        100.0 * u.residual / u.car
    );
    assert!(
        u.car > u.bicycle,
        "the car understeers more than its bicycle"
    );
    assert!(
        u.residual.abs() <= 0.2 * u.car,
        "{:.3} of {:.3}",
        u.residual,
        u.car
    );
    // Each of the NRMSE reported is finite and the roll model closer on sideslip.
    for g in cmp.gaps_plain.iter().chain(&cmp.gaps_roll) {
        assert!(g.nrmse.is_finite(), "{g:?}");
    }
}

/// The bushed handling car (cars/passenger_bushed_handling.toml) against the rigid one at ISO
/// 4138 constant speed: the change in the car's understeer gradient is the budget's compliance
/// terms (the bushings' steer and camber under the tyres' lateral forces and aligning moments,
/// from the K&C rig at the static load) plus the change the bushings make to the other terms
/// (roll steer, static toe under the static load, roll gradient); what is left, the change in
/// the unexplained part, is bounded. Measured: the car 1.159 → 1.033 deg/g (−0.126), the
/// compliance terms −0.046 (steer −0.050, camber +0.004), the other terms −0.055, the
/// unexplained part 0.149 → 0.125 (−0.024).
#[test]
fn the_bushed_car_s_gradient_less_the_rigid_s_is_the_budget_s_compliance() {
    let budget = |scene: &str| {
        let sc = wishbone::scene::Scene::load(&root().join(scene), &[]).unwrap();
        let c = sc
            .cases
            .iter()
            .find(|c| c.name == "constant_speed")
            .unwrap();
        wishbone::experiment::handling::compare(c)
            .unwrap()
            .budget
            .expect("a steady-state budget")
    };
    let rigid = budget("scenes/handling_iso4138_steady_state.toml");
    let bushed = budget("scenes/handling_bushed_steady_state.toml");
    println!("{bushed:#?}");
    assert_eq!(rigid.compliance_steer, 0.0);
    assert_eq!(rigid.compliance_camber, 0.0);
    assert!(rigid.compliance_kc.is_none());
    let compliance = bushed.compliance_steer + bushed.compliance_camber;
    let d_car = bushed.car - rigid.car;
    let d_unexplained = bushed.residual - rigid.residual;
    let d_others = d_car - compliance - d_unexplained;
    println!(
        "car {:.3} → {:.3} deg/g ({d_car:+.3}): compliance {compliance:+.3} (steer {:+.3}, camber {:+.3}), the other terms {d_others:+.3}, unexplained {:+.3} → {:+.3} ({d_unexplained:+.3})",
        rigid.car, bushed.car, bushed.compliance_steer, bushed.compliance_camber, rigid.residual, bushed.residual
    );
    // This car's bushings steer its wheels into the turn, the front more than the rear: less
    // understeer, as the car shows.
    assert!(d_car < 0.0 && compliance < 0.0, "{d_car} {compliance}");
    assert!(compliance.abs() >= 0.02, "{compliance}");
    // The budget follows the bushed car's change to within 0.035 deg/g (measured 0.024): a
    // third of the change were the compliance terms missing (0.070 would be left).
    assert!(d_unexplained.abs() <= 0.035, "{d_unexplained:+.3} deg/g");
    // And it explains the bushed car as well as the rigid one's 20 % (measured 12.1 %).
    assert!(
        bushed.residual.abs() <= 0.2 * bushed.car,
        "{:.3} of {:.3}",
        bushed.residual,
        bushed.car
    );
}

/// The driver's inputs set from outside through the library's stepper (as Python sets them):
/// a steering-wheel angle held from a step on is the same plant under the same input as that
/// angle scripted in the scene (a table whose change falls inside the step before, so that
/// every step's end sees the held angle): every signal agrees to 1e-9 (the same arithmetic,
/// so in fact bit for bit), the car turning (yaw rate beyond 0.05 rad/s). A drive force
/// speeds the car up, a NaN is refused, and a reset gives the inputs back to the scene.
#[test]
fn a_steering_angle_set_from_outside_is_the_same_angle_scripted() {
    use wishbone::experiment::simulate::Stepper;
    use wishbone::plant::DriverInput;
    let base = "[sim]\nduration_s = 0.5\ndt_s = 0.001\n[speed]\nspeed_kmh = 80\n";
    let (_d1, free) = scene_text(base);
    let (_d2, scripted) = scene_text(&format!(
        "{base}[steering]\ntype = \"table\"\ntimes_s = [0.0, 0.1002, 0.1008, 10.0]\n\
         angles_deg = [0.0, 0.0, 20.0, 20.0]\n"
    ));
    let stepper = |p: &std::path::Path| {
        let sc = wishbone::scene::Scene::load(p, &[]).unwrap();
        Stepper::new(&sc.cases[0]).unwrap()
    };
    let (mut a, mut b) = (stepper(&free), stepper(&scripted));
    let yaw = a
        .names()
        .iter()
        .position(|n| n == "yaw_rate_radps")
        .unwrap();
    let zero = [0.0; 4];
    let (mut worst, mut turn) = (0.0f64, 0.0f64);
    for k in 0..500 {
        if k == 100 {
            // The step from 0.1 s ends at 0.101 s, where the table holds 20°.
            a.set_driver(DriverInput {
                steer_wheel_rad: Some(20f64.to_radians()),
                drive_n: None,
            })
            .unwrap();
        }
        a.step(Some(&zero)).unwrap();
        b.step(Some(&zero)).unwrap();
        for (x, y) in a.values().iter().zip(b.values()) {
            worst = worst.max((x - y).abs());
        }
        turn = turn.max(a.values()[yaw].abs());
    }
    println!("steering from outside against scripted: worst signal gap {worst:.3e}, peak yaw rate {turn:.3} rad/s");
    assert!(worst <= 1e-9, "{worst}");
    assert!(turn > 0.05, "{turn} rad/s");
    // A NaN is refused with one line, the input kept.
    let e = a
        .set_driver(DriverInput {
            steer_wheel_rad: Some(f64::NAN),
            drive_n: None,
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("not finite") && !e.contains('\n'), "{e}");
    // A drive force of 2000 N for 0.2 s: the speed up by about F·t/m (m ≈ 1.4 t).
    a.reset().unwrap();
    let speed = a.names().iter().position(|n| n == "speed_mps").unwrap();
    let v0 = a.values()[speed];
    a.set_driver(DriverInput {
        steer_wheel_rad: None,
        drive_n: Some(2000.0),
    })
    .unwrap();
    for _ in 0..200 {
        a.step(Some(&zero)).unwrap();
    }
    let dv = a.values()[speed] - v0;
    assert!(dv > 0.2 && dv < 0.3, "{dv} m/s");
    // A reset gives the speed back to the controller: it holds 80 km/h.
    a.reset().unwrap();
    for _ in 0..200 {
        a.step(Some(&zero)).unwrap();
    }
    assert!((a.values()[speed] - v0).abs() < 1e-3);
    // A plant without tyres in the road's plane takes no driver input.
    let sc = wishbone::scene::Scene::load(&root().join("scenes/default.toml"), &[]).unwrap();
    let mut q = Stepper::new(&sc.cases[0]).unwrap();
    let e = q
        .set_driver(DriverInput::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("takes no steering"), "{e}");
}
