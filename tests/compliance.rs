//! The K&C rig's statics (`kinematics::compliance`: maximal coordinates, the bushings as
//! forces, the rigid joints as constraints) against the Newton linkage (`kinematics::linkage`:
//! the loop equations in reduced coordinates), and its compliance against the linear
//! elastokinematics of the bushings' rates, and the properties a compliance must have.

mod common;

use wishbone::experiment::kc::{self, Report, Settings};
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

fn kc(m: &wishbone::model::mechanism::Mechanism, compliance_points: usize) -> Report {
    kc_with(m, compliance_points, true)
}

fn kc_with(
    m: &wishbone::model::mechanism::Mechanism,
    compliance_points: usize,
    loaded: bool,
) -> Report {
    let set = Settings {
        compliance_points,
        points: 9,
        loaded,
        ..Settings::default()
    };
    kc::run(m, 9.81, &set).expect("the K&C rig runs")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Every compliance gradient at static, by the nonlinear statics at ±500 N (±50 N·m) central
/// differences, equals the linear elastokinematics of the tangent stiffness (written apart,
/// term by term) to 0.5 %: the bushed corner's and each wheel of the bushed car's.
#[test]
fn small_load_compliance_is_the_linear_elastokinematics() {
    let car = wishbone::kinematics::car::assemble_file(
        &common::root().join("cars/passenger_bushed.toml"),
    )
    .expect("the car assembles");
    for m in [corner("urdf/quarter_car_bushed.urdf"), car] {
        let r = kc(&m, 0);
        let mut worst = (0.0f64, String::new());
        for w in &r.wheels {
            for ((name, a), (_, b)) in w.compliance.named().iter().zip(w.linear.named()) {
                let e = rel(*a, b);
                if e > worst.0 {
                    worst = (
                        e,
                        format!("{} {name}: statics {a:.6e}, linear {b:.6e}", w.name),
                    );
                }
            }
        }
        eprintln!(
            "{}: worst statics against linear {:.3} % ({})",
            r.name,
            100.0 * worst.0,
            worst.1
        );
        assert!(worst.0 < 5e-3, "{}: {}", r.name, worst.1);
    }
}

/// Every compliance gradient doubles (the lateral stiffness halves) within 1 % when every
/// bushing rate is halved, at small loads on the unloaded linkage (the design position, no
/// gravity, spring or pad load). Under the static load the preloads' geometric stiffness and
/// the coil spring, which do not halve, take a share: printed, not held (braking camber,
/// the smallest, doubles by 1.91).
#[test]
fn halving_every_rate_doubles_every_compliance() {
    let m = corner("urdf/quarter_car_bushed.urdf");
    let mut soft = m.clone();
    soft.bushings = m.bushings.iter().map(|b| b.scaled(0.5)).collect();
    for loaded in [false, true] {
        let (a, b) = (kc_with(&m, 0, loaded), kc_with(&soft, 0, loaded));
        let (ga, gb) = (
            a.wheels[0].compliance.named(),
            b.wheels[0].compliance.named(),
        );
        for ((name, x), (_, y)) in ga.iter().zip(gb) {
            let ratio = if name.contains("stiffness") {
                x / y
            } else {
                y / x
            };
            eprintln!(
                "{}: {name}: {x:.5e} -> {y:.5e} (ratio {ratio:.5})",
                if loaded { "loaded" } else { "unloaded" }
            );
            if !loaded {
                assert!((ratio - 2.0).abs() < 0.02, "{name}: ratio {ratio}");
            }
        }
    }
}

/// Zero load (the unloaded rig) and stiff bushings (every held direction at 1e9, their
/// torsion as shipped) give the rigid linkage's kinematics to 1e-4 deg over the sweep; under
/// the static load the stiff rubber's deflection shows (printed).
#[test]
fn stiff_bushings_give_the_rigid_kinematics() {
    use wishbone::model::curve::Curve;
    let mut m = corner("urdf/quarter_car_bushed.urdf");
    for b in &mut m.bushings {
        for r in b.rates.iter_mut().take(3) {
            *r = Some(Curve::Rate(1e9));
        }
    }
    for loaded in [false, true] {
        let r = kc_with(&m, 0, loaded);
        let w = &r.wheels[0];
        let worst = w
            .sweep
            .iter()
            .zip(&w.rigid_sweep)
            .map(|(a, b)| {
                (a.toe_deg - b.toe_deg)
                    .abs()
                    .max((a.camber_deg - b.camber_deg).abs())
            })
            .fold(0.0, f64::max);
        eprintln!(
            "stiff bushings against the rigid linkage ({}): {worst:.3e} deg",
            if loaded { "static load" } else { "no load" }
        );
        if !loaded {
            assert!(worst < 1e-4, "{worst:e} deg");
        }
    }
}

/// The symmetric car's left and right wheels mirror: under the same load along +y the
/// mirror turns steer and the lateral force both over, so each wheel's steer per lateral kN
/// is the same, its camber (each in its own sense) per kN opposite; under braking and
/// traction (mirror-free) steer is opposite, toe, camber and recession the same; the aligning
/// moment turns over with the steer. All to 1e-9 of their size.
#[test]
fn a_symmetric_car_mirrors_its_compliance() {
    let car = wishbone::kinematics::car::assemble_file(
        &common::root().join("cars/passenger_bushed.toml"),
    )
    .expect("the car assembles");
    let r = kc(&car, 3);
    for (l, rt) in [(0, 1), (2, 3)] {
        let (a, b) = (&r.wheels[l], &r.wheels[rt]);
        for (ga, gb) in std::iter::once((&a.compliance, &b.compliance))
            .chain(a.compliance_sweep.iter().zip(&b.compliance_sweep))
        {
            for ((name, x), (_, y)) in ga.named().iter().zip(gb.named()) {
                let same = matches!(
                    *name,
                    "lateral_steer_deg_per_kn"
                        | "lateral_stiffness_n_per_mm"
                        | "braking_toe_deg_per_kn"
                        | "braking_camber_deg_per_kn"
                        | "braking_recession_mm_per_kn"
                        | "traction_toe_deg_per_kn"
                        | "traction_compliance_mm_per_kn"
                        | "aligning_steer_deg_per_knm"
                );
                let want = if same { *x } else { -*x };
                assert!(
                    (y - want).abs() <= 1e-9 * x.abs().max(1e-6),
                    "{} / {} {name}: {x:.12e} against {y:.12e}",
                    a.name,
                    b.name
                );
            }
        }
    }
}
