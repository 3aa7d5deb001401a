//! The static position of a corner whose spring has a free length: the library's virtual-work
//! solve against a minimum of the potential written here, and the rapier multibody started
//! there, which must not move.

mod common;
use common::*;

use std::sync::Arc;

use nalgebra::Vector3;
use wishbone::kinematics::linkage::{contact_point, Geometry, Roles, Solver};
use wishbone::model::mechanism::{Curve, Mechanism, Preload};
use wishbone::plant::multibody::{MultibodyPlant, Options};
use wishbone::plant::Plant;
use wishbone::road::{Mode, Road, Shape, Track};

const G: f64 = 9.81;

fn mech(file: &str) -> Mechanism {
    wishbone::model::urdf::load(&root().join(file)).expect("URDF loads")
}

/// Potential of the corner on the rig at wheel travel `s` (chassis held; the tyre carries the
/// whole weight W, so it enters as −W·z_contact): the spring's energy from its free length,
/// gravity on every link, and each stop's and further spring's energy.
fn potential(m: &Mechanism, solver: &mut Solver, s: f64, spring: &Curve, free: f64) -> f64 {
    let g = solver.g.clone();
    let roles = Roles::find(m, &g).unwrap();
    let p = solver.solve_travel(s).unwrap();
    let at = |l: usize, x: &Vector3<f64>| roles.motion(l, &g, &p).map_or(*x, |mo| mo.apply(x));
    let len =
        |a: usize, pa: &Vector3<f64>, b: usize, pb: &Vector3<f64>| (at(a, pa) - at(b, pb)).norm();
    let co = m.coilover.as_ref().unwrap();
    let l = len(
        co.line.link1,
        &co.line.point1,
        co.line.link2,
        &co.line.point2,
    );
    let mut v = spring.energy((free - l).max(0.0));
    let w: f64 = m.links.iter().map(|l| l.mass).sum::<f64>() * G;
    for (i, link) in m.links.iter().enumerate() {
        v += link.mass * G * at(i, &link.com).z;
    }
    v -= w * contact_point(&p.spindle, &p.spin_axis, g.tire_radius).z;
    for e in &m.elements {
        let l0 = (e.line.point1 - e.line.point2).norm();
        let le = len(e.line.link1, &e.line.point1, e.line.link2, &e.line.point2);
        v += e.energy(l0 - le);
    }
    v
}

/// Golden-section search for the potential's minimum on [a, b].
fn argmin(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-9 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

fn check_against_potential(m: &Mechanism) -> f64 {
    let eq = wishbone::kinematics::statics::solve(m, G).expect("an equilibrium");
    let mut solver = Solver::new(Geometry::from_mechanism(m).unwrap());
    let s = argmin(
        |s| potential(m, &mut solver, s, &eq.spring_curve, eq.spring_free_length_m),
        -0.05,
        0.08,
    );
    eprintln!(
        "static travel {:.6} mm (virtual work) vs {:.6} mm (minimum of the potential); ride height {:+.3} mm, spring {:.1} N",
        1e3 * eq.travel_m,
        1e3 * s,
        1e3 * eq.ride_height_change_m,
        eq.spring.force_n
    );
    // The golden-section search finds a flat minimum to about sqrt(2 ε |V| / k) (ε the
    // rounding of the potential, k the wheel rate): a few 1e-9 m here; measured 2e-9 and 9e-9.
    assert!((eq.travel_m - s).abs() < 2.5e-8, "{} vs {s}", eq.travel_m);
    eq.travel_m
}

/// The shipped real corner (linear spring, 545 mm free length) settles 9 mm into bump.
#[test]
fn the_free_length_equilibrium_is_the_potential_minimum() {
    let m = mech("urdf/corner_separate_damper.urdf");
    let s = check_against_potential(&m);
    assert!(s > 0.005 && s < 0.015, "{s}");
}

/// A progressive spring table and a free length long enough to push the corner into
/// rebound.
#[test]
fn a_progressive_spring_settles_where_its_potential_is_least() {
    let mut m = mech("urdf/corner_separate_damper.urdf");
    let co = m.coilover.as_mut().unwrap();
    co.table = Some(Curve::Table(vec![
        (0.0, 0.0),
        (0.05, 1500.0),
        (0.10, 4000.0),
        (0.15, 8000.0),
    ]));
    co.preload = Preload::FreeLength(0.57);
    let s = check_against_potential(&m);
    assert!(
        s < -0.002,
        "the long spring pushes the corner into rebound ({s})"
    );
}

/// A preload in newtons gives the same position as the free length that has it.
#[test]
fn a_preload_and_its_free_length_agree() {
    let m = mech("urdf/corner_separate_damper.urdf");
    let a = wishbone::kinematics::statics::solve(&m, G).unwrap();
    let mut m2 = m.clone();
    let co = m2.coilover.as_mut().unwrap();
    let l_design = (co.line.point1 - co.line.point2).norm();
    let Preload::FreeLength(lf) = co.preload else {
        panic!("the shipped corner gives a free length")
    };
    co.preload = Preload::Force(45000.0 * (lf - l_design));
    let b = wishbone::kinematics::statics::solve(&m2, G).unwrap();
    assert!((a.travel_m - b.travel_m).abs() < 1e-9);
    assert!((a.spring.force_n - b.spring.force_n).abs() < 1e-6);
}

/// Started at the solved position, the multibody stays there: 10 s on a still road move the
/// chassis and the wheel by at most 1 µm. A position off by δ would swing by δ about the true
/// one and settle there.
#[test]
fn the_multibody_starts_still_at_its_ride_height() {
    let m = mech("urdf/corner_separate_damper.urdf");
    let eq = wishbone::kinematics::statics::solve(&m, G).unwrap();
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(Mode::Time, Shape::Flat, Track::Both).bind(p.wheel_sites());
    let dt = 1e-3;
    let idx = |p: &MultibodyPlant, n: &str| p.signals().iter().position(|s| s == n).unwrap();
    let (ib, iw, is) = (
        idx(&p, "body_z_m"),
        idx(&p, "wheel_z_m"),
        idx(&p, "spring_force_n"),
    );
    p.reset(&road, dt).unwrap();
    let f0 = p.signal(is);
    assert!(
        (f0 - eq.spring.force_n).abs() < 1e-6,
        "spring at start {f0} N vs {} N",
        eq.spring.force_n
    );
    let mut worst: f64 = 0.0;
    wishbone::experiment::simulate::step_loop(&mut p, &road, dt, 10_000, &mut [], |_, _, p, _| {
        worst = worst.max(p.signal(ib).abs()).max(p.signal(iw).abs());
        Ok(())
    })
    .unwrap();
    eprintln!("largest drift over 10 s from the solved position: {worst:.2e} m");
    assert!(worst <= 1e-6, "{worst} m");
}

/// A spring too short to carry the corner is one error naming it, not a corner resting on
/// its bump stop or hanging on its limits.
#[test]
fn a_spring_too_soft_is_one_clear_error() {
    let mut m = mech("urdf/corner_separate_damper.urdf");
    m.coilover.as_mut().unwrap().preload = Preload::FreeLength(0.44);
    let e = wishbone::kinematics::statics::solve(&m, G).unwrap_err();
    eprintln!("{e}");
    assert!(
        e.contains("spring 'spring'") && e.contains("stop 'bumpstop' carries"),
        "{e}"
    );
    // Without stops the arm would reach its 0.6 rad limit first.
    m.elements.clear();
    let e = wishbone::kinematics::statics::solve(&m, G).unwrap_err();
    eprintln!("{e}");
    assert!(
        e.contains("spring 'spring'") && e.contains("cannot carry the corner"),
        "{e}"
    );
    assert!(e.contains("of bump balances it"), "{e}");
}
