//! Bushings in the rapier corner: stiff rubber is the rigid corner, an undamped bushed corner
//! keeps its energy, a bushed corner starts at rest, and bad bushing data is refused.

mod common;

use std::sync::Arc;

use common::{mech, run, sig, undamped};
use wishbone::model::curve::Curve;
use wishbone::model::mechanism::Mechanism;
use wishbone::plant::multibody::{MultibodyPlant, Options};
use wishbone::plant::Plant;
use wishbone::road::{Mode, Road, Shape, Track};

/// Every constrained direction of every bushing at 1e9 (N/m, N·m/rad), the free directions
/// free, no damping.
fn stiff(mut m: Mechanism) -> Mechanism {
    for b in &mut m.bushings {
        for (d, r) in b.rates.iter_mut().enumerate() {
            // Torsion is a revolute's own freedom: left free.
            // 1e10 N/m (N·m/rad): at 1e9 the bushings' own compliance moved camber by 0.085 %
            // (NRMSE over its standard deviation, falling as 1/rate), above the rigid corner's
            // own error at 1 ms (0.024 %) once its step became second order.
            *r = if d == 3 {
                None
            } else {
                Some(Curve::Rate(1e10))
            };
        }
        b.damping = [0.0; 4];
    }
    m
}

/// The passive corner over a 20 mm step at `dt` (the reference level), its body and wheel
/// travel, tyre force and camber sampled every millisecond.
fn bump(m: Mechanism, dt: f64) -> Vec<[f64; 4]> {
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.02,
            at: 0.1,
            rise: 0.01,
        },
        Track::Both,
    )
    .bind(p.wheel_sites());
    let every = (1e-3 / dt).round() as usize;
    let mut out = Vec::new();
    run(&mut p, &road, dt, (1.5 / dt) as usize, |k, p| {
        if (k + 1) % every == 0 {
            out.push([
                sig(p, "body_z_m"),
                sig(p, "wheel_z_m"),
                sig(p, "tire_force_n"),
                sig(p, "camber_deg"),
            ]);
        }
    });
    out
}

fn nrmse(a: &[[f64; 4]], b: &[[f64; 4]], i: usize) -> f64 {
    let x: Vec<f64> = a.iter().map(|v| v[i]).collect();
    let y: Vec<f64> = b.iter().map(|v| v[i]).collect();
    common::nrmse_std(&x, &y)
}

/// Stiff bushings reproduce the rigid corner within the rigid corner's own accuracy at its
/// reference level: for body and wheel travel, tyre force and camber, their NRMSE against the
/// rigid corner at 1 ms is below the rigid corner's against itself at 1/8 ms.
#[test]
fn stiff_bushings_are_the_rigid_corner() {
    let rigid = bump(mech("urdf/quarter_car_double_wishbone.urdf"), 1e-3);
    let fine = bump(mech("urdf/quarter_car_double_wishbone.urdf"), 1.25e-4);
    let bushed = bump(stiff(mech("urdf/quarter_car_bushed.urdf")), 1e-3);
    for (i, name) in ["body_z", "wheel_z", "tire_force", "camber"]
        .iter()
        .enumerate()
    {
        let own = nrmse(&fine, &rigid, i);
        let stiff = nrmse(&rigid, &bushed, i);
        eprintln!(
            "{name}: stiff bushings vs rigid {:.4} %, rigid at 1 ms vs 1/8 ms {:.4} %",
            100.0 * stiff,
            100.0 * own
        );
        assert!(
            stiff < own,
            "{name}: {stiff:.3e} against the rigid corner's own {own:.3e}"
        );
    }
}

/// An undamped bushed corner (no damping anywhere: coilover, tyre, bushings) keeps its energy
/// as the rigid one does at the reference level (tests/multibody.rs: 0.5 % over 10 s after a
/// 10 mm step).
#[test]
fn an_undamped_bushed_corner_keeps_its_energy() {
    let mut m = undamped(mech("urdf/quarter_car_bushed.urdf"));
    for b in &mut m.bushings {
        b.damping = [0.0; 4];
    }
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.01,
            at: 0.0055,
            rise: 0.0,
        },
        Track::Both,
    )
    .bind(p.wheel_sites());
    let mut energy = common::EnergyDrift::new(10.01);
    run(&mut p, &road, 1e-3, 11_000, |k, p| {
        energy.record((k + 1) as f64 * 1e-3, p.energy().unwrap());
    });
    let (motion, change, drift) = energy.result();
    eprintln!(
        "bushed, undamped: energy of the motion {motion:.3} J, mean-energy drift over 10 s {change:.3e} J = {:.3} %",
        100.0 * drift
    );
    assert!(motion > 1.0, "the step must excite the suspension");
    assert!(drift.abs() < 0.005, "energy drift {:.3} %", 100.0 * drift);
}

/// A bushed corner starts at its static position (the rig's equilibrium with the bushings
/// deflected): on a flat road nothing moves by more than 1 µm in a second.
#[test]
fn a_bushed_corner_starts_at_rest() {
    let m = mech("urdf/quarter_car_bushed.urdf");
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(Mode::Time, Shape::Flat, Track::Both).bind(p.wheel_sites());
    let mut worst = 0.0f64;
    run(&mut p, &road, 1e-3, 1000, |_, p| {
        worst = worst
            .max(sig(p, "body_z_m").abs())
            .max(sig(p, "wheel_z_m").abs());
    });
    eprintln!("bushed corner at rest: largest travel {worst:.3e} m");
    assert!(worst < 1e-6, "{worst:e} m");
}
