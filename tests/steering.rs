//! The steering rack: the multibody's toe against the Newton kinematics at the same rack and
//! wheel travel, the rack force at rest against virtual work, and bad input.

mod common;
use common::*;

use std::sync::Arc;

use nalgebra::Vector3;

use wishbone::experiment::kinematics::{rack_sweep, solve_steered};
use wishbone::kinematics::linkage::{camber_deg, toe_deg, Geometry, Solver};
use wishbone::model::mechanism::Mechanism;
use wishbone::plant::multibody::{MultibodyPlant, Options};
use wishbone::plant::Plant;
use wishbone::road::{Mode, Road, Shape, Track};

const URDF: &str = "urdf/corner_separate_damper.urdf";

fn mech() -> Mechanism {
    wishbone::model::urdf::load(&root().join(URDF)).expect("URDF loads")
}

fn idx(p: &dyn Plant, n: &str) -> usize {
    p.signals().iter().position(|s| s == n).unwrap()
}

/// A 25 mm, 0.5 Hz sine on the rack: every 10 ms the multibody's toe and camber equal the
/// Newton solution at the rack travel and wheel travel the multibody has then, to 5e-4° (measured 1.5e-4° toe, 1.8e-4° camber: the loops close to ~4e-7 m).
#[test]
fn rack_travel_gives_the_newton_toe() {
    let m = mech();
    let eq = wishbone::kinematics::statics::solve(&m, 9.81).unwrap();
    let g = Geometry::from_mechanism(&m).unwrap();
    let design_gap = g.spindle.z - m.links[m.rig_chassis().unwrap()].frame_origin.z;
    let mut solver = Solver::new(g);
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    p.set_steering(Shape::Sine {
        amplitude: 0.025,
        frequency: 0.5,
        at: 0.1,
    })
    .unwrap();
    let road = Road::with_track(Mode::Time, Shape::Flat, Track::Both).bind(p.wheel_sites());
    let (ir, iw, ib, it, ic) = (
        idx(&p, "rack_m"),
        idx(&p, "wheel_z_m"),
        idx(&p, "body_z_m"),
        idx(&p, "toe_deg"),
        idx(&p, "camber_deg"),
    );
    let (mut worst_toe, mut worst_camber, mut span, mut n): (f64, f64, f64, usize) =
        (0.0, 0.0, 0.0, 0);
    wishbone::experiment::simulate::step_loop(&mut p, &road, 1e-3, 2100, &mut [], |at, _, p, _| {
        if let wishbone::experiment::simulate::At::Step(k) = at {
            if k % 10 == 9 {
                let rack = p.signal(ir);
                // Wheel travel from design relative to the chassis (the chassis only heaves).
                let start_gap = design_gap + eq.travel_m;
                let travel = start_gap + p.signal(iw) - p.signal(ib) - design_gap;
                let newton = solve_steered(&mut solver, rack, travel)
                    .unwrap_or_else(|e| panic!("{e} at rack {rack} travel {travel}"));
                worst_toe = worst_toe.max((p.signal(it) - toe_deg(&newton.spin_axis)).abs());
                worst_camber =
                    worst_camber.max((p.signal(ic) - camber_deg(&newton.spin_axis)).abs());
                span = span.max(p.signal(it).abs());
                n += 1;
            }
        }
        Ok(())
    })
    .unwrap();
    eprintln!(
        "{n} samples, toe to ±{span:.2}°: worst toe gap {worst_toe:.2e}°, camber gap {worst_camber:.2e}°"
    );
    assert!(span > 9.0, "the rack steers the wheel ({span}°)");
    assert!(worst_toe <= 5e-4, "{worst_toe}°");
    assert!(worst_camber <= 5e-4, "{worst_camber}°");
}

/// At rest the rack holds the force that virtual work on the Newton kinematics gives.
#[test]
fn the_rack_force_at_rest_matches_virtual_work() {
    let m = mech();
    let eq = wishbone::kinematics::statics::solve(&m, 9.81).unwrap();
    let want = eq.rack_force_n.expect("the corner has a rack");
    // The signal is the rack spring's actual force, K·(rest − x) − C·v: at rest it is what
    // holds the rack, whatever the plant preset.
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(Mode::Time, Shape::Flat, Track::Both).bind(p.wheel_sites());
    let i = idx(&p, "rack_force_n");
    let mut last = f64::NAN;
    wishbone::experiment::simulate::step_loop(&mut p, &road, 1e-3, 500, &mut [], |_, _, p, _| {
        last = p.signal(i);
        Ok(())
    })
    .unwrap();
    eprintln!("rack force at rest {last:.6} N (multibody) vs {want:.6} N (virtual work)");
    assert!(want.abs() > 10.0, "the load pushes on the rack ({want} N)");
    // Measured 3.4e-6 of the force: the rack holds the loops closed to ~4e-7 m.
    assert!((last - want).abs() < 2e-5 * want.abs(), "{last} vs {want}");
}

/// The rack sweep's poses are linkages that close (every arm, the upright and the tie rod
/// keep their design lengths, the tie rod's inner end moved by the rack along its axis, the
/// wheel centre at the asked travel), its steer is the ground-plane angle between each pose's
/// spin axis and the one at zero rack, it steers both ways, and its rack ratio is the slope
/// of the steer curve (a central difference over 1 mm here against the sweep's own ±0.1 mm).
#[test]
fn the_rack_sweep_is_a_closed_linkage_and_steers_both_ways() {
    let m = mech();
    let travel = 0.02;
    let rows = rack_sweep(&m, -0.03, 0.03, 61, travel).unwrap();
    let (g, poses) = wishbone::experiment::kinematics::rack_poses(&m, &rows, travel).unwrap();
    let axis = g.rack_axis.unwrap();
    let d = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b).norm();
    let z0 = poses[30].1.spindle.z - travel;
    let (mut worst_len, mut worst_steer): (f64, f64) = (0.0, 0.0);
    for (row, (rack, p)) in rows.iter().zip(&poses) {
        let inner = g.tierod_c + axis * *rack;
        for (now, design) in [
            (d(&p.lca_u, &g.lca_f), d(&g.lca_u, &g.lca_f)),
            (d(&p.lca_u, &g.lca_b), d(&g.lca_u, &g.lca_b)),
            (d(&p.uca_u, &g.uca_f), d(&g.uca_u, &g.uca_f)),
            (d(&p.uca_u, &g.uca_b), d(&g.uca_u, &g.uca_b)),
            (d(&p.lca_u, &p.uca_u), d(&g.lca_u, &g.uca_u)),
            (d(&p.lca_u, &p.tierod_u), d(&g.lca_u, &g.tierod_u)),
            (d(&p.uca_u, &p.tierod_u), d(&g.uca_u, &g.tierod_u)),
            (d(&p.lca_u, &p.spindle), d(&g.lca_u, &g.spindle)),
            (d(&p.uca_u, &p.spindle), d(&g.uca_u, &g.spindle)),
            (d(&p.tierod_u, &p.spindle), d(&g.tierod_u, &g.spindle)),
            (d(&inner, &p.tierod_u), d(&g.tierod_c, &g.tierod_u)),
        ] {
            worst_len = worst_len.max((now - design).abs());
        }
        assert!(
            (p.spindle.z - z0 - travel).abs() < 1e-9,
            "travel at rack {rack}"
        );
        let (a0, a) = (poses[30].1.spin_axis, p.spin_axis);
        let steer = (a0.x * a.y - a0.y * a.x)
            .atan2(a0.x * a.x + a0.y * a.y)
            .to_degrees();
        worst_steer = worst_steer.max((steer - row.steer_deg).abs());
    }
    eprintln!("rack sweep: lengths kept to {worst_len:.1e} m, steer to {worst_steer:.1e}°");
    assert!(worst_len < 1e-9, "a length off by {worst_len} m");
    assert!(worst_steer < 1e-9, "steer off by {worst_steer}°");
    let mid = &rows[30];
    assert!(mid.steer_deg.abs() < 1e-12);
    assert!(rows[0].steer_deg > 10.0 && rows[60].steer_deg < -10.0);
    for i in [5, 30, 55] {
        let slope = (rows[i + 1].rack_m - rows[i - 1].rack_m) * 1e3
            / (rows[i + 1].steer_deg - rows[i - 1].steer_deg);
        assert!(
            (slope / rows[i].rack_ratio_mm_per_deg - 1.0).abs() < 1e-3,
            "at {} m: slope {slope} vs {}",
            rows[i].rack_m,
            rows[i].rack_ratio_mm_per_deg
        );
    }
}

/// A steering input needs a rack; a rack sweep too. One line each, exit 2.
#[test]
fn steering_without_a_rack_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 0.1\ndt_s = 0.001\n[steering]\ntype = \"step\"\nheight_m = 0.01\nat_s = 0.05\n[[case]]\nname = \"a\"\n",
        root().join("urdf/quarter_car_double_wishbone.urdf").display()
    );
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let (code, _, err) = wishbone(&["simulate", "s.toml"], dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("s.toml") && err.contains("steering") && err.contains("rack"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let (code, _, err) = wishbone(
        &["kinematics", urdf.to_str().unwrap(), "--rack=-0.02:0.02"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no steering rack"), "{err}");
    let real = root().join(URDF);
    let (code, _, err) = wishbone(
        &["kinematics", real.to_str().unwrap(), "--rack=0.02:-0.02"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--rack"), "{err}");
}
