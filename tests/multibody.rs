//! The rapier multibody against independent references: the Newton solution of the same
//! hardpoints (kinematics), the 2-DOF quarter car with equivalent parameters (frequencies),
//! energy conservation, static equilibrium, loop closure and determinism.

mod common;
use common::*;

use std::path::Path;
use std::sync::Arc;

use nalgebra::Vector3;
use wishbone::kinematics::linkage::{self, Geometry, Solver};
use wishbone::model::params::Accuracy;
use wishbone::model::params::QuarterCar;
use wishbone::plant::multibody::{MultibodyPlant, Options};
use wishbone::plant::{quarter_car, Integrator, Plant};
use wishbone::road::{Mode, Road, Shape, Table, Track};

/// The plant's options at an accuracy level (substeps and PGS iterations as the scene key).
fn at_level(level: Accuracy) -> Options {
    let (steps, pgs) = level.solver();
    Options::corner(steps, pgs)
}

const LEVELS: [Accuracy; 3] = [Accuracy::Reference, Accuracy::Fast, Accuracy::Draft];

#[test]
fn still_road_stays_still() {
    for level in LEVELS {
        let m = Arc::new(mech("urdf/quarter_car_double_wishbone.urdf"));
        let mut p = MultibodyPlant::new(m, at_level(level)).unwrap();
        let road = Road::with_track(Mode::Time, Shape::Flat, Track::Both).bind(p.wheel_sites());
        let mut worst = 0.0f64;
        run(&mut p, &road, 1e-3, 10_000, |_, p| {
            worst = worst.max(sig(p, "body_z_m").abs())
        });
        eprintln!("{level:?}: body drift over 10 s: {worst:e} m");
        assert!(
            worst < 1e-6,
            "{level:?}: body drifts {worst:e} m from the design equilibrium"
        );
    }
}

/// The faster levels against the reference on two shipped scenes: NRMSE of body acceleration
/// and wheel motion (RMS difference over the reference's peak-to-peak), and every level's loop
/// gaps (the manual's table).
#[test]
fn accuracy_levels_agree_with_the_reference() {
    let largest = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    // The reference level's loop gaps on the two scenes: measured 2.6e-7 and 1.2e-6 m (the
    // 20 mm step opens its loops past the 1e-6 m goal; the manual says so).
    let scenes = [
        ("scenes/seed002_wishbone_bump.toml", "passive", 3.5e-7),
        ("scenes/multibody_bump.toml", "passive", 1.4e-6),
    ];
    let references: Vec<_> = scenes
        .iter()
        .map(|(scene, case, bound)| {
            let r = run_case(scene, case, &["model.accuracy=\"reference\""]);
            let gap = largest(r.record.get("loop_error_m").unwrap());
            eprintln!("Reference on {scene}: loop gap {gap:.2e} m");
            assert!(gap < *bound, "Reference {scene}: loop gap {gap:e}");
            r
        })
        .collect();
    // (level, bound on body acceleration NRMSE, on wheel motion NRMSE, on the loop gap of each
    // scene): the manual's figures (loop gaps measured 4.2e-7/1.3e-6 and 4.7e-7/2.1e-6 m).
    for (level, b_az, b_wz, b_gap) in [
        (Accuracy::Fast, 0.005, 0.005, [5.5e-7, 1.6e-6]),
        (Accuracy::Draft, 0.01, 0.005, [6e-7, 2.5e-6]),
    ] {
        for (((scene, case, _), reference), b_gap) in scenes.iter().zip(&references).zip(b_gap) {
            let set = format!("model.accuracy=\"{}\"", format!("{level:?}").to_lowercase());
            let r = run_case(scene, case, &[&set]);
            let get = |r: &wishbone::experiment::simulate::CaseResult, s: &str| {
                r.record.get(s).unwrap().to_vec()
            };
            let az = nrmse(&get(reference, "body_az_mps2"), &get(&r, "body_az_mps2"));
            let wz = nrmse(&get(reference, "wheel_z_m"), &get(&r, "wheel_z_m"));
            let gap = largest(&get(&r, "loop_error_m"));
            eprintln!(
                "{level:?} on {scene}: NRMSE body_az {:.3} %, wheel_z {:.3} %, loop gap {gap:.2e} m",
                100.0 * az,
                100.0 * wz
            );
            assert!(az < b_az && wz < b_wz, "{level:?} {scene}: {az} {wz}");
            assert!(gap < b_gap, "{level:?} {scene}: loop gap {gap:e}");
        }
    }
}

#[test]
fn loops_stay_closed_through_seed002_bump() {
    for case in ["passive", "active"] {
        let r = run_case("scenes/seed002_wishbone_bump.toml", case, &[]);
        let gap = r
            .record
            .get("loop_error_m")
            .unwrap()
            .iter()
            .copied()
            .fold(0.0, f64::max);
        eprintln!("seed 002 {case}: largest loop-closure gap {gap:e} m");
        assert!(gap <= 1e-6, "{case}: gap {gap:e} m");
    }
}

#[test]
fn kinematics_match_the_newton_solver() {
    let m = mech("urdf/quarter_car_double_wishbone.urdf");
    let g = Geometry::from_mechanism(&m).unwrap();
    let roles = linkage::Roles::find(&m, &g).unwrap();
    let mut solver = Solver::new(g.clone());
    let opts = Options {
        fixed_chassis: true,
        ..Options::default()
    };
    let mut p = MultibodyPlant::new(Arc::new(m.clone()), opts).unwrap();
    // The post goes down 100 mm, up to +100 mm, and back, over 6 s.
    let prof = Table::new(vec![0.0, 1.5, 4.5, 6.0], vec![0.0, -0.1, 0.1, 0.0]);
    let road = Road::with_track(Mode::Time, Shape::Table(prof), Track::Both).bind(p.wheel_sites());
    let (mut worst_pos, mut worst_cam, mut worst_toe, mut worst_cas) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    let design_k = g.uca_u - g.lca_u;
    run(&mut p, &road, 1e-3, 6000, |k, p| {
        if k % 50 != 0 {
            return;
        }
        let (wc, _) = p.link_pose(roles.wheel);
        let travel = wc.z - g.spindle.z;
        lo = lo.min(travel);
        hi = hi.max(travel);
        let pose = solver.solve_travel(travel).unwrap();
        worst_pos = worst_pos.max((wc - pose.spindle).norm());
        worst_cam =
            worst_cam.max((sig(p, "camber_deg") - linkage::camber_deg(&pose.spin_axis)).abs());
        worst_toe = worst_toe.max((sig(p, "toe_deg") - linkage::toe_deg(&pose.spin_axis)).abs());
        let (_, ur) = p.link_pose(roles.upright);
        let caster = |kp: Vector3<f64>| (-kp.x).atan2(kp.z).to_degrees();
        worst_cas = worst_cas.max((caster(ur * design_k) - caster(pose.rot * design_k)).abs());
    });
    eprintln!(
        "travel {lo:.4} to {hi:.4} m: wheel centre {worst_pos:e} m, camber {worst_cam:e}°, toe {worst_toe:e}°, caster {worst_cas:e}°"
    );
    assert!(
        lo < -0.08 && hi > 0.08,
        "the sweep must cover ±80 mm: {lo} to {hi}"
    );
    // Measured 3.1e-7 m and 5–8e-5°, at the loop-closure gap (~3e-7 m) and the Newton
    // solver's tolerance; the bounds leave a factor of ~3 for platform noise, so a real
    // kinematic regression (a hardpoint off by a millimetre is 1e-3 m) fails.
    assert!(worst_pos < 1e-6, "wheel centre {worst_pos} m");
    assert!(
        worst_cam < 2.5e-4 && worst_toe < 2.5e-4 && worst_cas < 2.5e-4,
        "{worst_cam} {worst_toe} {worst_cas}"
    );
}

/// Peak frequency of a signal (Hz): Hann-windowed FFT, parabolic interpolation of the
/// largest bin within [f_lo, f_hi].
fn peak_hz(x: &[f64], fs: f64, f_lo: f64, f_hi: f64) -> f64 {
    use rustfft::{num_complex::Complex, FftPlanner};
    let n = x.len().next_power_of_two() * 4;
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut buf: Vec<Complex<f64>> = (0..n)
        .map(|i| {
            if i < x.len() {
                let w = 0.5
                    - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / (x.len() - 1) as f64).cos();
                Complex::new((x[i] - mean) * w, 0.0)
            } else {
                Complex::new(0.0, 0.0)
            }
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let df = fs / n as f64;
    let (k0, k1) = ((f_lo / df) as usize, (f_hi / df) as usize);
    let k = (k0..k1)
        .max_by(|a, b| buf[*a].norm().total_cmp(&buf[*b].norm()))
        .unwrap();
    let (a, b, c) = (
        buf[k - 1].norm().ln(),
        buf[k].norm().ln(),
        buf[k + 1].norm().ln(),
    );
    (k as f64 + 0.5 * (a - c) / (a - 2.0 * b + c)) * df
}

#[test]
fn small_amplitude_frequencies_match_the_equivalent_two_dof() {
    let m = undamped(mech("urdf/quarter_car_double_wishbone.urdf"));
    let eq = wishbone::reduce::equivalent::equivalent(&m, 9.81).unwrap();
    let mut p = MultibodyPlant::new(Arc::new(m), Options::default()).unwrap();
    let road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.002,
            at: 0.01,
            rise: 0.0,
        },
        Track::Both,
    )
    .bind(p.wheel_sites());
    let (mut zb, mut zw) = (Vec::new(), Vec::new());
    run(&mut p, &road, 1e-3, 60_000, |_, p| {
        zb.push(sig(p, "body_z_m"));
        zw.push(sig(p, "wheel_z_m") - sig(p, "body_z_m"));
    });
    let qc = QuarterCar {
        sprung_mass_kg: eq.sprung_mass_kg,
        unsprung_mass_kg: eq.unsprung_mass_kg,
        spring_n_per_m: eq.effective_wheel_rate_n_per_m,
        damper_ns_per_m: 0.0,
        tire_n_per_m: eq.tire_n_per_m,
        tire_damping_ns_per_m: 0.0,
        gravity_mps2: 9.81,
        actuator_ratio: 1.0,
        ..QuarterCar::linear()
    };
    let modes = quarter_car::build(&qc, Integrator::Rk4).unwrap().modes();
    let (fb, fw) = (modes[0].freq_hz, modes[1].freq_hz);
    let mb_b = peak_hz(&zb, 1000.0, 0.3, 4.0);
    let mb_w = peak_hz(&zw, 1000.0, 6.0, 30.0);
    eprintln!("bounce: multibody {mb_b:.4} Hz, 2-DOF {fb:.4} Hz; wheel hop: multibody {mb_w:.4} Hz, 2-DOF {fw:.4} Hz");
    assert!((mb_b / fb - 1.0).abs() < 0.01, "bounce {mb_b} vs {fb}");
    assert!((mb_w / fw - 1.0).abs() < 0.01, "wheel hop {mb_w} vs {fw}");
}

#[test]
fn energy_is_conserved_without_dampers() {
    // A 10 mm road step (no tyre damper, so no impulse) sets the undamped corner ringing.
    // Drift: the change of the mean energy between the first and the last second after the
    // step, relative to the energy of the motion (symplectic schemes oscillate about it).
    // Bounds per level: the manual's figures (0.27 %, 1.23 %, 1.10 %) with a margin, and
    // its loop gaps (8.1e-7, 1.05e-6, 1.8e-6 m).
    for (level, bound, b_gap) in [
        (Accuracy::Reference, 0.005, 1e-6),
        (Accuracy::Fast, 0.015, 1.3e-6),
        (Accuracy::Draft, 0.015, 2.2e-6),
    ] {
        let m = undamped(mech("urdf/quarter_car_double_wishbone.urdf"));
        let mut p = MultibodyPlant::new(Arc::new(m), at_level(level)).unwrap();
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
        let mut energy = EnergyDrift::new(10.01);
        let mut gap = 0.0f64;
        run(&mut p, &road, 1e-3, 11_000, |k, p| {
            energy.record((k + 1) as f64 * 1e-3, p.energy().unwrap());
            gap = gap.max(sig(p, "loop_error_m"));
        });
        let (motion, change, drift) = energy.result();
        eprintln!(
            "{level:?}: energy of the motion {motion:.3} J; mean-energy drift over 10 s {change:.3e} J = {:.3} %; loop gap {gap:.2e} m",
            100.0 * drift
        );
        assert!(motion > 1.0, "the step must excite the suspension");
        assert!(gap < b_gap, "{level:?}: loop gap {gap:e} m");
        assert!(
            drift.abs() < bound,
            "{level:?}: energy drift {:.3} %",
            100.0 * drift
        );
    }
}

/// Folding the wheel into its upright is exact: the same run with the spin DoF kept.
#[test]
fn folding_the_wheel_changes_nothing() {
    let road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.02,
            at: 0.1,
            rise: 0.0,
        },
        Track::Both,
    );
    let runs: Vec<Vec<(f64, f64)>> = [true, false]
        .into_iter()
        .map(|merge_wheel| {
            let m = Arc::new(mech("urdf/quarter_car_double_wishbone.urdf"));
            let opts = Options {
                merge_wheel,
                ..Options::default()
            };
            let mut p = MultibodyPlant::new(m, opts).unwrap();
            assert_eq!(p.wheel_folded(), merge_wheel, "{:?}", p.wheel_spin_kept);
            let road = road.bind(p.wheel_sites());
            let mut out = Vec::new();
            run(&mut p, &road, 1e-3, 2000, |_, p| {
                out.push((sig(p, "body_z_m"), sig(p, "camber_deg")))
            });
            out
        })
        .collect();
    let (mut dz, mut dc) = (0.0f64, 0.0f64);
    for (a, b) in runs[0].iter().zip(&runs[1]) {
        dz = dz.max((a.0 - b.0).abs());
        dc = dc.max((a.1 - b.1).abs());
    }
    // The two differ by the solver's own tolerance (loop gaps of ~3e-7 m): 1.6e-7 m and
    // 2.6e-5° measured. Folding with the wheel's spin inertia left in (wrong: a free wheel
    // does not turn with the upright about its axis) gives 7.3e-7 m and 1.0e-4°, and fails.
    eprintln!("folded against spinning wheel: body_z within {dz:e} m, camber {dc:e}°");
    assert!(dz < 4e-7 && dc < 5e-5, "{dz:e} m {dc:e}°");
}

#[test]
fn two_runs_give_identical_csv() {
    let a = run_case("scenes/seed002_wishbone_bump.toml", "active", &[]);
    let b = run_case("scenes/seed002_wishbone_bump.toml", "active", &[]);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    wishbone::output::csv::write_to(&mut x, &[&a.record]).unwrap();
    wishbone::output::csv::write_to(&mut y, &[&b.record]).unwrap();
    assert!(x == y, "the CSV differs between two runs");
}

/// Built, the rapier bodies stand where the URDF puts them: each link's frame against the
/// chain of its joints' `<origin>` (xyz, then roll-pitch-yaw about fixed axes) read here with
/// urdf-rs alone, relative to the root, for the corners whose static position is the design
/// one (a wheel rate, no free length). The start is the Newton kinematics at that travel, so
/// it carries Newton's tolerance: the ball-ended tie rod turns by 2.1e-8 rad.
#[test]
fn design_position_is_the_urdf_geometry() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    for file in [
        "urdf/quarter_car_double_wishbone.urdf",
        "urdf/seed002_double_wishbone.urdf",
    ] {
        let robot = urdf_rs::read_file(root().join(file)).unwrap();
        let origin = |o: &urdf_rs::Pose| {
            Isometry3::from_parts(
                Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
                UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
            )
        };
        // Each link's pose in its root's frame: the product of the joint origins above it.
        let mut pose: std::collections::HashMap<String, Isometry3<f64>> = Default::default();
        let children: std::collections::HashSet<&str> =
            robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        for l in &robot.links {
            if !children.contains(l.name.as_str()) {
                pose.insert(l.name.clone(), Isometry3::identity());
            }
        }
        while pose.len() < robot.links.len() {
            let before = pose.len();
            for j in &robot.joints {
                if let (Some(&up), false) =
                    (pose.get(&j.parent.link), pose.contains_key(&j.child.link))
                {
                    pose.insert(j.child.link.clone(), up * origin(&j.origin));
                }
            }
            assert!(pose.len() > before, "{file}: the joints form a tree");
        }
        let m = mech(file);
        let p = MultibodyPlant::new(Arc::new(m.clone()), Options::default()).unwrap();
        assert_eq!(p.eq.equilibrium.travel_m, 0.0, "{file} rests at its design");
        let (o_root, r_root) = p.link_pose(m.root);
        let mut worst: f64 = 0.0;
        // The file's links (not the ground of the rig the loader adds under the corner).
        for (i, l) in m.written().0.iter().enumerate() {
            let want = pose[&l.name];
            let (o, r) = p.link_pose(i);
            let got_o = r_root.inverse() * (o - o_root);
            let got_r = r_root.inverse() * r;
            let d_o = (got_o - want.translation.vector).norm();
            let d_r = (got_r.matrix() - want.rotation.to_rotation_matrix().matrix()).norm();
            worst = worst.max(d_o).max(d_r);
            assert!(
                d_o < 1e-9 && d_r < 1e-7,
                "{file}: {} off by {d_o:e} m, {d_r:e} rad",
                l.name
            );
        }
        eprintln!("{file}: link frames within {worst:.1e} of the URDF's joint chain");
    }
    let _ = Path::new(".");
}

#[test]
fn surface_contact_envelops_a_step_by_the_tyre_radius() {
    // A wheel rolling onto a step of height h rides on the edge at its loaded radius
    // R' = R − δ (δ the static tyre deflection): its centre rises by
    // max(0, h + sqrt(R'² − d²) − R'), d the distance to the edge. A stiff tyre at walking pace,
    // the chassis held, follows that envelope.
    use wishbone::plant::multibody::Contact;
    let mut m = mech("urdf/quarter_car_double_wishbone.urdf");
    m.tire.as_mut().unwrap().stiffness = 2.0e6;
    let r = m.tire.as_ref().unwrap().radius;
    let opts = Options {
        fixed_chassis: true,
        contact: Contact::Surface,
        ..Options::default()
    };
    let wheel = m.tire.as_ref().unwrap().link;
    let x0 = m.links[wheel].frame_origin.x;
    let mut p = MultibodyPlant::new(Arc::new(m), opts).unwrap();
    let (h, edge, v) = (0.02, 0.5, 1.0 / 3.6);
    let road = Road::with_track(
        Mode::Distance { speed_mps: v },
        Shape::Step {
            height: h,
            at: edge,
            rise: 0.0,
        },
        Track::Both,
    )
    .bind(p.wheel_sites());
    let dt = 2e-4;
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    let kt = 2.0e6;
    let mut r_loaded = None;
    run(&mut p, &road, dt, 14_000, |k, p| {
        let r = *r_loaded.get_or_insert_with(|| r - sig(p, "tire_force_n") / kt);
        // The wheel centre's own fore-aft motion (recession) counts too.
        let x = p.link_pose(wheel).0.x - x0;
        let xi = (k + 1) as f64 * dt * v + x;
        let d = edge - xi;
        if !(-0.05..r).contains(&d) {
            return;
        }
        let expect = step_envelope(h, r, d);
        let rise = sig(p, "wheel_z_m");
        peak = peak.max(rise);
        worst = worst.max((rise - expect).abs());
    });
    eprintln!("step envelope: largest difference from the loaded-radius envelope {worst:e} m (peak rise {peak:.4} m)");
    assert!(peak > 0.9 * h, "the wheel climbs the step: {peak}");
    // What is left is the tyre's compliance under the changing load (ΔF/k_t, up to 0.2 mm
    // from the spring alone) and the tilt of the force at the edge: within 1 mm. A post that
    // followed the road height would jump the full 20 mm at the edge.
    assert!(worst < 1e-3, "{worst} m from the envelope");
}

/// The travel at which the bump stop engages, quasi-statically (chassis held, the post rising
/// 10 mm/s), against the Newton solution of the damper line's length at its clearance, both
/// from the static position.
#[test]
fn the_bump_stop_engages_where_the_kinematics_put_its_clearance() {
    use wishbone::model::mechanism::ElementKind;
    let m = mech("urdf/corner_separate_damper.urdf");
    let stop = m
        .elements
        .iter()
        .find(|e| matches!(e.kind, ElementKind::BumpStop { .. }))
        .unwrap()
        .clone();
    let ElementKind::BumpStop { clearance, .. } = stop.kind else {
        unreachable!()
    };
    // Newton: the wheel travel at which the line is `clearance` shorter than at design.
    let g = Geometry::from_mechanism(&m).unwrap();
    let roles = linkage::Roles::find(&m, &g).unwrap();
    let mut solver = Solver::new(g.clone());
    let l0 = (stop.line.point1 - stop.line.point2).norm();
    let mut len = |travel: f64| {
        let p = solver.solve_travel(travel).unwrap();
        let at = |l: usize, x: &Vector3<f64>| roles.motion(l, &g, &p).map_or(*x, |mo| mo.apply(x));
        (at(stop.line.link1, &stop.line.point1) - at(stop.line.link2, &stop.line.point2)).norm()
    };
    let (mut lo, mut hi) = (0.0, 0.12);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if l0 - len(mid) < clearance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // From the static position, where the multibody starts (the corner's spring has a free
    // length: it settles 9 mm into bump).
    let settled = wishbone::kinematics::statics::solve(&m, 9.81)
        .unwrap()
        .travel_m;
    assert!(
        settled > 0.005,
        "the corner settles into bump ({settled} m)"
    );
    let newton = 0.5 * (lo + hi) - settled;
    // The multibody, chassis held, the post rising slowly.
    let opts = Options {
        fixed_chassis: true,
        ..Options::default()
    };
    let mut p = MultibodyPlant::new(Arc::new(m), opts).unwrap();
    let prof = Table::new(vec![0.0, 12.0], vec![0.0, 0.12]);
    let road = Road::with_track(Mode::Time, Shape::Table(prof), Track::Both).bind(p.wheel_sites());
    let mut engaged_at = None;
    run(&mut p, &road, 1e-3, 12_000, |_, p| {
        if engaged_at.is_none() && sig(p, "bumpstop_engaged") > 0.5 {
            engaged_at = Some(sig(p, "wheel_z_m"));
        }
    });
    let rapier = engaged_at.expect("the stop engages");
    eprintln!(
        "bump stop engages at {:.3} mm of travel (multibody), {:.3} mm (Newton, clearance {} m)",
        1e3 * rapier,
        1e3 * newton,
        clearance
    );
    // A step of the post is 10 µm and the engagement is seen at the first sample after it
    // (up to one step late); the tyre adds no lag at 10 mm/s. Measured 8 µm.
    assert!((rapier - newton).abs() < 2e-5, "{rapier} vs {newton}");
}

/// Energy is conserved with the dampers off, the stops included: the wheel bounces on the
/// bump stop after a 50 mm post step.
#[test]
fn energy_is_conserved_with_the_stops_in_play() {
    use wishbone::model::mechanism::{Curve, ElementKind};
    const DT: f64 = 2.5e-4;
    let mut m = undamped(mech("urdf/corner_separate_damper.urdf"));
    for e in &mut m.elements {
        if let ElementKind::Damper { bump, rebound } = &mut e.kind {
            (*bump, *rebound) = (Curve::Rate(0.0), Curve::Rate(0.0));
        }
    }
    let opts = Options {
        force_steps: 16,
        ..Options::default()
    };
    let mut p = MultibodyPlant::new(Arc::new(m), opts).unwrap();
    let road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.05,
            at: 0.0055,
            rise: 0.0,
        },
        Track::Both,
    )
    .bind(p.wheel_sites());
    let (mut energy, mut hits, mut was) = (EnergyDrift::new(5.01), 0, false);
    run(&mut p, &road, DT, (5.5 / DT) as usize, |k, p| {
        energy.record((k + 1) as f64 * DT, p.energy().unwrap());
        let on = sig(p, "bumpstop_engaged") > 0.5;
        if on && !was {
            hits += 1;
        }
        was = on;
    });
    let (motion, _, drift) = energy.result();
    eprintln!(
        "stops in play ({hits} hits): energy of the motion {motion:.2} J, drift over 5 s {:.3} %",
        100.0 * drift
    );
    assert!(hits >= 2, "the wheel must hit the stop repeatedly ({hits})");
    // Measured −0.03 % (16 rapier steps of 0.25 ms); bound 0.1 %.
    assert!(drift.abs() < 1e-3, "energy drift {:.3} %", 100.0 * drift);
}

/// The corner's force–travel curve quasi-statically (chassis held, the post rising 5 mm/s
/// from the static position into the bump stop, dampers off) against the elements' curves
/// through their lines on the Newton kinematics: F_tyre·dz_c/ds = Σ m g dz_i/ds −
/// Σ F_e dL_e/ds, every term written here from the hardpoints.
#[test]
fn the_force_travel_curve_is_the_elements_through_their_lines() {
    use wishbone::model::mechanism::{Curve, ElementKind};
    let mut m = mech("urdf/corner_separate_damper.urdf");
    for e in &mut m.elements {
        if let ElementKind::Damper { bump, rebound } = &mut e.kind {
            (*bump, *rebound) = (Curve::Rate(0.0), Curve::Rate(0.0));
        }
    }
    let eq = wishbone::kinematics::statics::solve(&m, 9.81).unwrap();
    let g = Geometry::from_mechanism(&m).unwrap();
    let roles = linkage::Roles::find(&m, &g).unwrap();
    let mut solver = Solver::new(g.clone());
    let co = m.coilover.clone().unwrap();
    let free = eq.spring_free_length_m;
    let curve = eq.spring_curve.clone();
    let mut reference = |s: f64| -> f64 {
        let h = 1e-4;
        let (pu, pd, p0) = (
            solver.solve_travel(s + h).unwrap(),
            solver.solve_travel(s - h).unwrap(),
            solver.solve_travel(s).unwrap(),
        );
        let at = |p: &linkage::Pose, l: usize, x: &Vector3<f64>| {
            roles.motion(l, &g, p).map_or(*x, |mo| mo.apply(x))
        };
        let len = |p: &linkage::Pose, l: &wishbone::model::mechanism::LineElement| {
            (at(p, l.link1, &l.point1) - at(p, l.link2, &l.point2)).norm()
        };
        let d = |f: &dyn Fn(&linkage::Pose) -> f64| (f(&pu) - f(&pd)) / (2.0 * h);
        let mut q = 0.0;
        for (i, l) in m.links.iter().enumerate() {
            q += l.mass * 9.81 * d(&|p| at(p, i, &l.com).z);
        }
        let fs = curve.force((free - len(&p0, &co.line)).max(0.0));
        q -= fs * d(&|p| len(p, &co.line));
        for e in &m.elements {
            let l0 = (e.line.point1 - e.line.point2).norm();
            let f = e.force(l0 - len(&p0, &e.line), 0.0).0;
            q -= f * d(&|p| len(p, &e.line));
        }
        let zc =
            |p: &linkage::Pose| linkage::contact_point(&p.spindle, &p.spin_axis, g.tire_radius).z;
        q / d(&zc)
    };
    let opts = Options {
        fixed_chassis: true,
        ..Options::default()
    };
    let mut p = MultibodyPlant::new(Arc::new(m.clone()), opts).unwrap();
    let prof = Table::new(vec![0.0, 0.5, 14.5], vec![0.0, 0.0, 0.07]);
    let road = Road::with_track(Mode::Time, Shape::Table(prof), Track::Both).bind(p.wheel_sites());
    let (mut worst, mut peak, mut engaged) = (0.0f64, 0.0f64, false);
    run(&mut p, &road, 1e-3, 14_000, |k, p| {
        if k % 100 == 99 && k > 1000 {
            let s = eq.travel_m + sig(p, "wheel_z_m") - sig(p, "body_z_m");
            let ft = sig(p, "tire_force_n");
            let want = reference(s);
            worst = worst.max((ft - want).abs() / want);
            peak = peak.max(ft);
            engaged |= sig(p, "bumpstop_engaged") > 0.5;
        }
    });
    eprintln!(
        "force–travel to {peak:.0} N (bump stop engaged: {engaged}): worst gap {:.3} %",
        100.0 * worst
    );
    assert!(engaged, "the sweep reaches the bump stop");
    assert!(worst < 2e-3, "{:.3} %", 100.0 * worst);
}
