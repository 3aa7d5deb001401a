//! The car from corners: assembled from cars/passenger.toml, written as one URDF that ROS
//! check_urdf and rerun's URDF importer load, read back by our loader to the same mechanism,
//! the right side the mirror of the left.

mod common;
use common::*;

use std::process::Command;

use nalgebra::Vector3;
use wishbone::model::car;
use wishbone::model::mechanism::{JointKind, Mechanism};

fn assembled() -> Mechanism {
    wishbone::kinematics::car::load(&root().join("cars/passenger.toml")).expect("the car assembles")
}

fn mirror(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, v.z)
}

#[test]
fn the_car_has_four_corners_on_a_free_chassis() {
    let m = assembled();
    let corner =
        wishbone::model::urdf::load(&root().join("urdf/quarter_car_double_wishbone.urdf")).unwrap();
    assert_eq!(m.tires.len(), 4);
    assert_eq!(m.antiroll_bars.len(), 2);
    assert_eq!(m.free_chassis(), Some(1));
    // Each corner keeps its mobility less the rig's heave; the chassis adds six.
    assert_eq!(m.dof(), 6 + 4 * (corner.dof() - 1));
    // The mass: the car's chassis and four corners without their quarter chassis.
    let corner_mass: f64 = corner.links.iter().map(|l| l.mass).sum::<f64>()
        - corner.links[corner.rig_chassis().unwrap()].mass;
    let total: f64 = m.links.iter().map(|l| l.mass).sum();
    assert!(
        (total - (1250.0 + 4.0 * corner_mass)).abs() < 1e-9,
        "{total}"
    );
    // The axles by the wheelbase about the CG: front 1.15 m ahead, rear 1.55 m behind.
    let wheel = |p: &str| m.links[m.link(&format!("{p}_wheel")).unwrap()].frame_origin;
    assert!((wheel("fl").x - 1.15).abs() < 1e-12 && (wheel("rr").x + 1.55).abs() < 1e-12);
    // The right side mirrors the left: hardpoints, link frames, the arms' axes.
    for (l, r) in [("FL", "FR"), ("RL", "RR")] {
        for h in ["LCA_F", "LCA_U", "UCA_U", "TIEROD_C", "SPINDLE"] {
            let a = m.hardpoint(&format!("{l}_{h}")).unwrap();
            let b = m.hardpoint(&format!("{r}_{h}")).unwrap();
            assert!(
                (mirror(&a) - b).norm() < 1e-12,
                "{l}_{h} {a} vs {r}_{h} {b}"
            );
        }
    }
    let joint = |n: &str| m.joints.iter().find(|j| j.name == n).unwrap();
    let (a, b) = (joint("fl_lower_pivot"), joint("fr_lower_pivot"));
    assert_eq!(a.kind, JointKind::Revolute);
    assert!((-mirror(&a.axis) - b.axis).norm() < 1e-12);
    assert_eq!(a.limits, b.limits);
}

#[test]
fn the_car_urdf_loads_in_check_urdf_rerun_and_back_in_wishbone() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = wishbone(
        &[
            "assemble",
            root().join("cars/passenger.toml").to_str().unwrap(),
            "--urdf",
            "car.urdf",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 tyres, 2 anti-roll bars"), "{out}");
    let path = dir.path().join("car.urdf");
    if let Some(tool) = check_urdf() {
        let o = Command::new(tool).arg(&path).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && text.contains("Successfully Parsed"),
            "{text}"
        );
        assert!(text.contains("child(1):  chassis"), "{text}");
    }
    // Read back: the same links where they were, the same joints, loops, tyres and bars.
    let a = assembled();
    let b = wishbone::model::urdf::load(&path).expect("our loader reads the car back");
    assert_eq!(a.links.len(), b.links.len());
    for (x, y) in a.links.iter().zip(&b.links) {
        assert_eq!(x.name, y.name);
        assert!(
            (x.frame_origin - y.frame_origin).norm() < 1e-9,
            "{}",
            x.name
        );
        assert!(
            (x.frame_rot.matrix() - y.frame_rot.matrix()).norm() < 1e-9,
            "{}",
            x.name
        );
        assert!((x.com - y.com).norm() < 1e-9 && (x.mass - y.mass).abs() < 1e-12);
        assert!((x.inertia - y.inertia).norm() < 1e-9, "{}", x.name);
    }
    for (x, y) in a.joints.iter().zip(&b.joints) {
        assert_eq!((x.name.as_str(), x.kind), (y.name.as_str(), y.kind));
        assert!((x.point - y.point).norm() < 1e-9 && (x.axis - y.axis).norm() < 1e-9);
    }
    assert_eq!(a.loops.len(), b.loops.len());
    assert_eq!(b.tires.len(), 4);
    assert_eq!(b.antiroll_bars.len(), 2);
    assert!((b.antiroll_bars[0].stiffness() - 900.0 / 0.04).abs() < 1e-9);
    // The first spring is the main one; the other seven elements follow it.
    assert_eq!(b.elements.len() + 1, a.elements.len());
    // rerun's URDF importer (the Python SDK's data loader) logs every link's visual.
    let script = format!(
        "import rerun as rr\nrr.init('car')\nrr.save('{}')\nrr.log_file_from_path('{}')\n",
        dir.path().join("car.rrd").display(),
        path.display()
    );
    match Command::new("python3").args(["-c", &script]).output() {
        Ok(o) if o.status.success() => {
            let st = Command::new("rerun")
                .args(["rrd", "stats"])
                .arg(dir.path().join("car.rrd"))
                .output()
                .expect("the rerun CLI beside its SDK");
            let text = String::from_utf8_lossy(&st.stdout);
            for l in [
                "chassis",
                "fl_wheel",
                "fr_wheel",
                "rl_upright",
                "rr_lower_arm",
            ] {
                assert!(
                    text.contains(&format!("/passenger_car/visual_geometries/{l}/")),
                    "{l} missing from rerun's import:\n{text}"
                );
            }
        }
        other => {
            assert!(
                std::env::var("CI").is_err(),
                "rerun-sdk is missing under CI: scripts/test installs it ({other:?})"
            );
            eprintln!("rerun-sdk not installed: its import skipped outside CI");
        }
    }
}

/// Bad car files: one line naming the file, exit 2.
#[test]
fn bad_car_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(root().join("cars/passenger.toml"))
        .unwrap()
        .replace("../urdf/", &format!("{}/", root().join("urdf").display()));
    for (bad, needle) in [
        (
            good.replace("cg_to_front_axle_m = 1.15", "cg_to_front_axle_m = 3.0"),
            "between the axles",
        ),
        (
            good.replace("chassis_mass_kg = 1250.0", "chassis_mass_kg = -1.0"),
            "chassis_mass_kg: -1 kg must lie in [50, 20000] kg",
        ),
        (
            good.replace(
                "inertia_kg_m2 = [480.0, 2100.0, 2300.0]",
                "inertia_kg_m2 = [1.0, 1.0, 100.0]",
            ),
            "no rigid body's",
        ),
        (
            good.replace(
                "inertia_kg_m2 = [480.0, 2100.0, 2300.0]",
                "inertia_kg_m2 = [480.0, 2100.0, 2300.0, 5.0]",
            ),
            "4 values where three are needed",
        ),
        (
            good.replace("lever_m = 0.20", "lever_m = 1e-300"),
            "front_antiroll.lever_m: 1e-300 m must lie in",
        ),
        (
            good.replace("wheelbase_m = 2.70", "wheelbase_m = true"),
            "bad.toml:7:",
        ),
        (
            good.replace("wheelbase_m", "wheel_base_m"),
            "unknown field `wheel_base_m`",
        ),
        (
            good.replace(
                "quarter_car_double_wishbone.urdf\"\nrear",
                "nope.urdf\"\nrear",
            ),
            "cannot read",
        ),
        (
            good.replace("lever_m = 0.20", "lever_m = 0.0"),
            "front_antiroll.lever_m",
        ),
    ] {
        std::fs::write(dir.path().join("bad.toml"), &bad).unwrap();
        let (code, _, err) = wishbone(&["assemble", "bad.toml", "--urdf", "car.urdf"], dir.path());
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(needle), "{needle} missing: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            !dir.path().join("car.urdf").exists(),
            "no half-written output"
        );
    }
}

/// The car's static position: the tyres carry the whole weight, left = right, the front
/// share is the centre of gravity's place between the contact patches (moments about the
/// rear ones: F_front/W = (x_cg − x_rear)/(x_front − x_rear)), no roll; and the car settles
/// nose down, since its corners' springs were cut for 3.8 kN each and the CG sits ahead of
/// mid-wheelbase.
#[test]
fn the_static_wheel_loads_balance_the_car() {
    let (spec, front, rear) = car::read(&root().join("cars/passenger.toml")).unwrap();
    let st = wishbone::kinematics::car::statics(&spec, &front, &rear, 9.81).unwrap();
    let w = st.mass_kg * 9.81;
    let sum: f64 = st.tire_load_n.iter().sum();
    let f = &st.tire_load_n;
    eprintln!(
        "static loads {f:?} N (sum {sum:.3} of {w:.3}), pitch {:.4}°, roll {:.2e} rad, heave {:.3} mm, CG {:?}",
        st.pitch_rad.to_degrees(),
        st.roll_rad,
        1e3 * st.heave_m,
        st.cg_m
    );
    assert!((sum - w).abs() < 1e-3 * w * 1e-3, "{sum} vs {w}");
    assert!((f[0] - f[1]).abs() < 1e-6 * f[0] && (f[2] - f[3]).abs() < 1e-6 * f[2]);
    assert!(st.roll_rad.abs() < 1e-9, "{}", st.roll_rad);
    let (xf, xr) = (st.contact_m[0][0], st.contact_m[2][0]);
    let share = (st.cg_m[0] - xr) / (xf - xr);
    let got = (f[0] + f[1]) / sum;
    eprintln!(
        "front share {:.5} % vs (x_cg − x_r)/(x_f − x_r) {:.5} %",
        100.0 * got,
        100.0 * share
    );
    assert!((got - share).abs() < 1e-3 * share, "{got} vs {share}");
    assert!(st.pitch_rad > 0.0, "nose down: {}", st.pitch_rad);
}

fn car_plant() -> wishbone::plant::car::CarPlant {
    let (spec, front, rear) = car::read(&root().join("cars/passenger.toml")).unwrap();
    wishbone::plant::car::CarPlant::new(
        &spec,
        &front,
        &rear,
        wishbone::plant::car::tree_options(9.81),
    )
    .expect("the car builds")
}

fn run_car(
    p: &mut wishbone::plant::car::CarPlant,
    road: wishbone::road::Road,
    steps: usize,
    mut f: impl FnMut(&wishbone::plant::car::CarPlant),
) {
    use wishbone::plant::Plant;
    let wr = road.bind(p.wheel_sites());
    wishbone::experiment::simulate::step_loop(p, &wr, 1e-3, steps, &mut [], |_, _, p, _| {
        f(p);
        Ok(())
    })
    .expect("the car runs");
}

fn sig_of(p: &dyn wishbone::plant::Plant, name: &str) -> f64 {
    let i = p.signals().iter().position(|s| s == name).unwrap();
    p.signal(i)
}

/// Started at its static position the rapier car stays there: 10 s on level ground move the
/// body by at most a micrometre (rad) and the tyres carry the loads the statics gave.
#[test]
fn the_car_starts_still_on_level_ground() {
    use wishbone::road::{Mode, Road, Shape, Track};
    let mut p = car_plant();
    let loads = p.statics.tire_load_n;
    let mut still = Stillness::default();
    run_car(
        &mut p,
        Road::with_track(Mode::Time, Shape::Flat, Track::Both),
        10_000,
        |p| still.record(p),
    );
    let (f, worst) = (still.start_loads.unwrap(), still.drift);
    eprintln!("largest drift over 10 s: {worst:.2e}; loads at start {f:?} vs statics {loads:?}");
    assert_start_loads(&f, &loads);
    assert!(worst <= 1e-6, "{worst}");
}

/// A bump under both tracks rolls the car not at all; a bump under the left track alone rolls
/// it the opposite way to the same bump under the right.
#[test]
fn symmetric_inputs_do_not_roll_and_mirrored_inputs_mirror() {
    use wishbone::road::{Mode, Road, Shape, Track};
    let bump = Shape::Cosine {
        height: 0.03,
        at: 0.2,
        length: 0.3,
    };
    let roll = |track: Track| {
        let mut p = car_plant();
        let mut r = Vec::new();
        run_car(
            &mut p,
            Road::with_track(Mode::Time, bump.clone(), track),
            1500,
            |p| {
                r.push((
                    sig_of(p, "roll_rad"),
                    sig_of(p, "fl_tire_force_n"),
                    sig_of(p, "fr_tire_force_n"),
                ));
            },
        );
        r
    };
    let both = roll(Track::Both);
    let worst = both.iter().map(|x| x.0.abs()).fold(0.0, f64::max);
    eprintln!("roll under a bump on both tracks: {worst:.2e} rad");
    assert!(worst <= 1e-9, "{worst}");
    let (l, r) = (roll(Track::Left), roll(Track::Right));
    let peak = l.iter().map(|x| x.0.abs()).fold(0.0, f64::max);
    let gap = l
        .iter()
        .zip(&r)
        .map(|(a, b)| (a.0 + b.0).abs())
        .fold(0.0, f64::max);
    let load_gap = l
        .iter()
        .zip(&r)
        .map(|(a, b)| (a.1 - b.2).abs())
        .fold(0.0, f64::max);
    eprintln!("left bump: peak roll {peak:.3e} rad; left + right {gap:.2e} rad; FL(left) − FR(right) {load_gap:.2e} N");
    assert!(peak > 1e-3, "the one-sided bump rolls the car");
    // Measured 2.25e-10 rad against a 2.5e-2 rad peak: the order of rapier's solver sweep.
    assert!(gap <= 1e-8 * peak, "{gap}");
}

/// The car in a recording: every link moving on `sim_time`, each tyre as a torus, each spring
/// as a coil, and its heave, pitch and roll plotted.
#[test]
fn the_car_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/car_bump_one_side.toml");
    let (code, _, err) = wishbone(
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--set",
            "sim.duration_s=0.2",
            "--rrd",
            "car.rrd",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let st = match Command::new("rerun")
        .args(["rrd", "stats"])
        .arg(dir.path().join("car.rrd"))
        .output()
    {
        Ok(o) => String::from_utf8_lossy(&o.stdout).to_string(),
        Err(e) => {
            assert!(
                std::env::var("CI").is_err(),
                "the rerun CLI is missing under CI: {e}"
            );
            return;
        }
    };
    for c in ["fl", "fr", "rl", "rr"] {
        for e in [
            format!("/world/left_bump/{c}_wheel/tyre:"),
            format!("/world/left_bump/{c}_upright:"),
            format!("/world/left_bump/lines/{c}_coilover/coil:"),
            format!("/world/left_bump/lines/{c}_coilover_damper/damper:"),
            // Each corner's arms, construction lines, tyre and road strip.
            format!("/world/left_bump/{c}/linkage/arms:"),
            format!("/world/left_bump/{c}/construction/roll_centre:"),
            format!("/world/left_bump/{c}/tire/patch:"),
            format!("/world/left_bump/{c}/tire/force:"),
            format!("/world/left_bump/{c}/road/post:"),
            format!("/world/left_bump/{c}/road/surface:"),
        ] {
            assert!(st.contains(&e), "{e} missing:\n{st}");
        }
    }
    for s in ["heave_mm", "pitch_deg", "roll_deg"] {
        assert!(
            st.contains(&format!("/plots/{s}/left_bump:")),
            "{s} missing:\n{st}"
        );
    }
}

/// The car's arms as drawn (the 3D frame's corners) against the Newton kinematics: while a
/// bump under the left track rolls the car, each corner's outer ball joints and tie-rod end,
/// taken into the chassis's frame, are where the corner's own solver puts them at the travel
/// its wheel centre shows, placed (and mirrored) as assembled.
#[test]
fn the_drawn_arms_follow_the_kinematics() {
    use wishbone::road::{Mode, Road, Shape, Track};
    let (spec, front, rear) = car::read(&root().join("cars/passenger.toml")).unwrap();
    let mech = wishbone::kinematics::car::assemble(&spec, &front, &rear).unwrap();
    let mut p = car_plant();
    let (o_d, r_d) = (mech.links[1].frame_origin, mech.links[1].frame_rot);
    let road = Road::with_track(
        Mode::Distance { speed_mps: 10.0 },
        Shape::Cosine {
            height: 0.04,
            at: 1.0,
            length: 0.6,
        },
        Track::Left,
    );
    let (mut k, mut worst, mut most_travel) = (0, 0.0f64, [0.0f64; 4]);
    run_car(&mut p, road, 600, |p| {
        k += 1;
        if k % 25 != 0 {
            return;
        }
        let f = wishbone::plant::Draw3d::frame3d(p);
        let ch = f.links.iter().find(|l| l.0 == mech.links[1].name).unwrap();
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            ch.2[3], ch.2[0], ch.2[1], ch.2[2],
        ));
        let t = Vector3::from(ch.1);
        // A world point in the car's design frame (the chassis's).
        let unmove = |v: [f64; 3]| o_d + r_d * (q.inverse() * (Vector3::from(v) - t));
        for (c, (name, cf)) in f.corners.iter().enumerate() {
            assert_eq!(name, ["fl", "fr", "rl", "rr"][c]);
            let l = cf.linkage.expect("the corner's arms are drawn");
            let pl = car::Placement::of(&spec, &front, &rear, c).unwrap();
            let back = |v: [f64; 3]| {
                let a = unmove(v) - pl.dx;
                if pl.flip {
                    mirror(&a)
                } else {
                    a
                }
            };
            let g = wishbone::kinematics::linkage::Geometry::from_mechanism(pl.template).unwrap();
            let travel = back(l.spindle).z - g.spindle.z;
            most_travel[c] = most_travel[c].max(travel.abs());
            let pose = wishbone::kinematics::linkage::Solver::new(g.clone())
                .solve_travel(travel)
                .unwrap();
            for (drawn, solved) in [
                (l.lca_u, pose.lca_u),
                (l.uca_u, pose.uca_u),
                (l.tierod_u, pose.tierod_u),
                (l.lca_f, g.lca_f),
                (l.uca_b, g.uca_b),
            ] {
                worst = worst.max((back(drawn) - solved).norm());
            }
            let rc = cf.construction.as_ref().unwrap();
            assert!(rc.roll_centre.is_some(), "{name}: a roll centre");
        }
    });
    eprintln!(
        "drawn arms against the Newton kinematics: largest gap {worst:.2e} m over travels up to {most_travel:?} m"
    );
    assert!(
        most_travel[0] > 0.01,
        "the bump moves the front left: {most_travel:?}"
    );
    // The drawn arms are the rapier links; their loops close to ~6e-7 m. Measured 5.0e-7 m.
    assert!(worst < 1e-6, "{worst} m");
}

/// A spring too soft to carry its corner is one line naming the car file and the corner
/// whose linkage the static search cannot keep closed (exit 2), never a panic or a car at
/// rest on its arms.
#[test]
fn a_corner_that_cannot_carry_the_car_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let sc = root().join("scenes/car_bump_one_side.toml");
    for rate in ["500", "2000"] {
        let (code, _, err) = wishbone(
            &[
                "simulate",
                sc.to_str().unwrap(),
                "--set",
                &format!("model.rear_wheel_rate_n_per_m={rate}"),
                "--set",
                "sim.duration_s=0.01",
            ],
            dir.path(),
        );
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("passenger.toml")
                && (err.contains("corner rl") || err.contains("corner rr"))
                && err.contains("too soft"),
            "{err}"
        );
    }
}
