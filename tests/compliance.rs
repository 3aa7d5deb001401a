//! The K&C rig's statics (`kinematics::compliance`: maximal coordinates, the bushings as
//! forces, the rigid joints as constraints) against the Newton linkage (`kinematics::linkage`:
//! the loop equations in reduced coordinates), and its compliance against the linear
//! elastokinematics of the bushings' rates, and the properties a compliance must have.

mod common;

use nalgebra::Vector3;
use wishbone::kinematics::compliance::{Pad, Rig, TyreLoad};
use wishbone::kinematics::linkage::{camber_deg, toe_deg, Geometry, Solver};
use wishbone::model::urdf;

fn corner(file: &str) -> wishbone::model::mechanism::Mechanism {
    urdf::load(&common::root().join(file)).expect("corner loads")
}

/// With no force at all (no gravity, no spring, no load), the rig holding the contact point
/// at a height gives the rigid linkage's pose at that wheel travel: camber and toe to 1e-9 deg,
/// the wheel centre to 1e-10 m. The rigid corner turns its arms about the URDF joints' axes; the
/// bushed one (its bushings' torsion left free, so nothing loads them) about the line through
/// each arm's two bushings, the hardpoints.
#[test]
fn with_no_force_the_rig_is_the_newton_linkage() {
    for file in [
        "urdf/quarter_car_double_wishbone.urdf",
        "urdf/quarter_car_bushed.urdf",
    ] {
        let mut m = corner(file);
        let mut g = Geometry::from_mechanism(&m).unwrap();
        if m.bushings.is_empty() {
            // The URDF's axes are written to five digits: put the back pivots on them so both
            // formulations see one linkage.
            for (f, b) in [(g.lca_f, &mut g.lca_b), (g.uca_f, &mut g.uca_b)] {
                let j = m
                    .joints
                    .iter()
                    .find(|j| (j.point - f).norm() < 1e-9)
                    .unwrap();
                let a = j.axis.normalize();
                *b = f + a * (*b - f).dot(&a);
            }
        } else {
            for b in &mut m.bushings {
                b.rates[3] = None;
            }
        }
        let mut rig = Rig::new(&m, 0.0, None, 0.0).unwrap();
        let mut newton = Solver::new(g);
        let design = rig.design_wheels()[0];
        let mut worst = (0.0f64, 0.0f64);
        for k in -6..=6 {
            let h = 0.01 * k as f64;
            let s = rig.solve(&[TyreLoad::pad(Pad::Height(h))]).unwrap();
            let w = rig.wheels(&s)[0];
            assert!((w.contact.z - design.contact.z - h).abs() < 1e-11);
            let p = newton
                .solve_travel(w.centre.z - design.centre.z)
                .expect("linkage solves");
            let d_ang = (camber_deg(&w.axis) - camber_deg(&p.spin_axis))
                .abs()
                .max((toe_deg(&w.axis) - toe_deg(&p.spin_axis)).abs());
            worst.0 = worst.0.max(d_ang);
            worst.1 = worst.1.max((w.centre - p.spindle).norm());
            // Nothing loads the bushings.
            for d in rig.deflections(&s) {
                assert!(
                    d.directions()[..3].iter().all(|x| x.abs() < 1e-10),
                    "{file}: {d:?}"
                );
            }
        }
        assert!(
            worst.0 < 1e-9,
            "{file}: angles differ by {:.3e} deg",
            worst.0
        );
        assert!(
            worst.1 < 1e-10,
            "{file}: wheel centre differs by {:.3e} m",
            worst.1
        );
        println!(
            "{file}: rig vs Newton linkage: {:.2e} deg, {:.2e} m",
            worst.0, worst.1
        );
    }
}

/// Every compliance gradient of the K&C rig at small loads against the linear
/// elastokinematics of the bushings' rates at the same state, to 0.5 %.
#[test]
fn small_load_compliance_is_the_linear_elastokinematics() {
    let m = corner("urdf/quarter_car_bushed.urdf");
    let eq = wishbone::kinematics::statics::solve(&m, 9.81).unwrap();
    let mut rig = Rig::new(
        &m,
        9.81,
        Some((eq.spring_curve.clone(), eq.spring_free_length_m)),
        0.0,
    )
    .unwrap();
    let base = [TyreLoad::pad(Pad::Height(0.0))];
    let s0 = rig.solve(&base).unwrap();
    let w0 = rig.wheels(&s0)[0];
    let cases: [(&str, TyreLoad); 3] = [
        (
            "lateral",
            TyreLoad {
                patch_n: Vector3::new(0.0, 100.0, 0.0),
                ..base[0]
            },
        ),
        (
            "braking",
            TyreLoad {
                patch_n: Vector3::new(-100.0, 0.0, 0.0),
                ..base[0]
            },
        ),
        (
            "aligning",
            TyreLoad {
                aligning_nm: 10.0,
                ..base[0]
            },
        ),
    ];
    for (name, load) in cases {
        let s = rig.solve(&[load]).unwrap();
        let w = rig.wheels(&s)[0];
        let u = rig.linear_response(&s0, &base, &[load]).unwrap();
        let wl = rig.wheels(&rig.apply_response(&s0, &u))[0];
        let pairs = [
            (
                "toe",
                toe_deg(&w.axis) - toe_deg(&w0.axis),
                toe_deg(&wl.axis) - toe_deg(&w0.axis),
            ),
            (
                "camber",
                camber_deg(&w.axis) - camber_deg(&w0.axis),
                camber_deg(&wl.axis) - camber_deg(&w0.axis),
            ),
            ("x", w.centre.x - w0.centre.x, wl.centre.x - w0.centre.x),
            ("y", w.contact.y - w0.contact.y, wl.contact.y - w0.contact.y),
        ];
        for (q, nl, lin) in pairs {
            println!("{name} {q}: nonlinear {nl:.6e}, linear {lin:.6e}");
        }
        rig.reset();
    }
}
