//! The corner's exact linearisation (reduce::linearised, plant::linearised) against the rapier
//! multibody it is derived from — never read back from it: its eigenvalues against a
//! finite-difference linearisation of the multibody's step map (experiment::identify), its
//! response against the multibody's own at vanishing amplitude, the classic 2-DOF as its
//! special case, and `compare --explain`'s coupling rung on a corner with (almost) massless
//! arms.

mod common;
use common::*;

use nalgebra::Complex;
use wishbone::experiment::{explain, identify, simulate};
use wishbone::plant::linearised::{self, Effects};
use wishbone::plant::Integrator;
use wishbone::scene::{Case, LinearisedSpec, ModelSpec, Scene};

fn case(scene: &str, sets: &[&str]) -> Case {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load(&root().join(scene), &sets).unwrap().cases[0].clone()
}

fn corner(c: &Case) -> wishbone::reduce::linearised::Linearised {
    let ModelSpec::Multibody(m) = &c.model else {
        panic!("a multibody case")
    };
    wishbone::reduce::linearised::linearise(&m.mechanism, m.params.gravity_mps2).unwrap()
}

/// The oscillatory eigenvalues (Im > 0), by ascending frequency.
fn upper(mut e: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    e.retain(|l| l.im > 0.0);
    e.sort_by(|a, b| a.im.total_cmp(&b.im));
    e
}

fn identified(c: &Case, dt: f64) -> Vec<Complex<f64>> {
    let mut p = simulate::build_plant(c).unwrap();
    let id = identify::identify(p.as_mut(), dt, 1.0, 1e-5, 1e5, &identify::CORNER_STATES).unwrap();
    assert!(id.residual < 1e-5, "fit residual {}", id.residual);
    upper(id.eigenvalues)
}

/// The identification itself: on a plant whose eigenvalues are known (the linearisation's
/// own state space), the step map's finite differences give them back to 1e-9.
#[test]
fn identification_recovers_a_known_plant_s_eigenvalues() {
    let c = case("scenes/multibody_bump.toml", &[]);
    let l = corner(&c);
    let (sys, _) = linearised::system(&l, Effects::LINEAR).unwrap();
    let want = upper(sys.eigenvalues().unwrap());
    let mut p = linearised::build(&l, Effects::LINEAR, Integrator::Zoh).unwrap();
    let id =
        identify::identify(p.as_mut(), 1e-3, 1.0, 1e-5, 1e5, &identify::CORNER_STATES).unwrap();
    let got = upper(id.eigenvalues);
    assert_eq!(got.len(), 2);
    for (a, b) in want.iter().zip(&got) {
        assert!((a - b).norm() / a.norm() < 1e-9, "{a} vs {b}");
    }
}

/// The linearisation's eigenvalues are those of a finite-difference linearisation of the
/// multibody about its static position, to 0.1 %: seed 002's corner at its scene's 1 ms, the
/// passenger corner (its hop at 12.7 Hz, ζ 0.34) converged in the multibody's step (dt/4 and
/// dt/8 extrapolated to dt → 0 at first order, the order rapier's error falls with).
#[test]
fn eigenvalues_equal_the_multibody_s_finite_difference_linearisation() {
    let s002 = case("scenes/seed002_wishbone_bump.toml", &[]);
    let lin = upper(
        linearised::system(&corner(&s002), Effects::LINEAR)
            .unwrap()
            .0
            .eigenvalues()
            .unwrap(),
    );
    let mb = identified(&s002, 1e-3);
    for (a, b) in lin.iter().zip(&mb) {
        let rel = (a - b).norm() / b.norm();
        eprintln!("seed 002: linearised {a:.6}, multibody {b:.6}: {rel:.2e}");
        assert!(rel < 1e-3, "{a} vs {b}");
    }
    let pass = case("scenes/multibody_bump.toml", &[]);
    let lin = upper(
        linearised::system(&corner(&pass), Effects::LINEAR)
            .unwrap()
            .0
            .eigenvalues()
            .unwrap(),
    );
    let (m4, m8) = (identified(&pass, 2.5e-4), identified(&pass, 1.25e-4));
    for k in 0..2 {
        let x = 2.0 * m8[k] - m4[k];
        let (e4, e8, ex) = (
            (lin[k] - m4[k]).norm() / lin[k].norm(),
            (lin[k] - m8[k]).norm() / lin[k].norm(),
            (lin[k] - x).norm() / lin[k].norm(),
        );
        eprintln!(
            "passenger mode {}: linearised {:.5}, multibody dt/4 {:.5} ({e4:.2e}), dt/8 {:.5} ({e8:.2e}), extrapolated {x:.5} ({ex:.2e})",
            k + 1,
            lin[k],
            m4[k],
            m8[k]
        );
        assert!(ex < 1e-3, "mode {k}: {ex}");
        // What is left at a finite step is the multibody's own: it falls as the step does.
        assert!(
            e8 <= e4 + 1e-5,
            "mode {k}: {e8} at dt/8 against {e4} at dt/4"
        );
    }
}

/// A corner case at `dt` (outputs at 1 ms) with the road step's height `h`.
fn at(scene: &str, h: f64, dt: f64) -> Case {
    case(
        scene,
        &[
            &format!("road.height_m={h}"),
            &format!("sim.dt_s={dt}"),
            "sim.output_dt_s=0.001",
        ],
    )
}

/// NRMSE of body acceleration (interval means) and travel of the linearisation against the
/// multibody's response to a step of `h` at `dt`: the run with the step less the run without
/// (what the multibody does by itself — its start's residual imbalance — cancels), over the
/// response's range.
fn response_gap(scene: &str, h: f64, dt: f64, rest: &simulate::CaseResult) -> [f64; 2] {
    let c = at(scene, h, dt);
    let mb = simulate::run_case(&c).unwrap();
    let ModelSpec::Multibody(m) = &c.model else {
        panic!()
    };
    let mut lc = at(scene, h, 1e-3);
    lc.model = ModelSpec::Linearised(Box::new(LinearisedSpec::of(m, Effects::LINEAR).unwrap()));
    let lin = simulate::run_case(&lc).unwrap();
    let mean = wishbone::experiment::compare::interval_mean;
    ["body_az_mps2", "susp_defl_m"].map(|s| {
        let (a, z, b) = (
            mean(&mb.record, s),
            mean(&rest.record, s),
            mean(&lin.record, s),
        );
        let resp: Vec<f64> = a.iter().zip(&z).map(|(x, y)| x - y).collect();
        wishbone::metrics::nrmse(&resp, &b)
    })
}

/// At vanishing amplitude the linearisation is the multibody's own linear response: against
/// the multibody converged in its step (dt/8, 0.125 ms; its change from dt/8 to dt/32 is
/// 0.005 % on the passenger corner), seed 002's step and the passenger corner's within 0.1 %
/// NRMSE (body acceleration and travel) at 0.2 mm; seed 002's NRMSE falls from 2 mm to 0.2 mm
/// (the kinematic nonlinearity going) and does not grow as the amplitude vanishes (0.02 mm:
/// nothing of the multibody's own start, which the run without the step takes out, is left
/// to dominate). What stays, 0.02 % on seed 002, is a modelling floor: the multibody's
/// eigenvalues sit 4–5e-5 off the linearisation's at any step (see the eigenvalue test).
#[test]
fn at_vanishing_amplitude_the_linearisation_is_the_multibody_s_response() {
    let s = "scenes/seed002_wishbone_bump.toml";
    let p = "scenes/multibody_bump.toml";
    let rest = |scene: &str, dt: f64| simulate::run_case(&at(scene, 0.0, dt)).unwrap();
    let dt = 1.25e-4;
    let (r8, rp) = (rest(s, dt), rest(p, dt));
    let g2 = response_gap(s, 2e-3, dt, &r8);
    let g02 = response_gap(s, 2e-4, dt, &r8);
    let g002 = response_gap(s, 2e-5, dt, &r8);
    let gp = response_gap(p, 2e-4, dt, &rp);
    for (what, g) in [
        ("seed 002, 2 mm", g2),
        ("seed 002, 0.2 mm", g02),
        ("seed 002, 0.02 mm", g002),
        ("passenger, 0.2 mm", gp),
    ] {
        eprintln!(
            "{what}: NRMSE body acceleration {:.4} %, travel {:.4} %",
            100.0 * g[0],
            100.0 * g[1]
        );
    }
    for g in [g02, gp, g002] {
        assert!(g[0] <= 1e-3 && g[1] <= 1e-3, "{g:?}");
    }
    for k in 0..2 {
        assert!(g02[k] < g2[k], "{k}: {g2:?} {g02:?}");
        assert!(g002[k] <= 1.05 * g02[k], "{k}: {g02:?} {g002:?}");
    }
}

/// The classic 2-DOF is the linearisation's special case (the tyre on the wheel centre with
/// its rate, m_c = m_u): the same response as the quarter car built from the equivalent to
/// 1e-9 of its range; and the frozen-kinematics plant, which steps the element laws by RK4,
/// gives the state-space linearisation's response on a corner whose laws are linear.
#[test]
fn the_classic_2dof_and_the_frozen_corner_are_the_linearisation_s_special_cases() {
    let c = case("scenes/multibody_bump.toml", &[]);
    let ModelSpec::Multibody(m) = &c.model else {
        panic!()
    };
    let run = |fx: Effects| {
        let mut lc = c.clone();
        lc.model = ModelSpec::Linearised(Box::new(LinearisedSpec::of(m, fx).unwrap()));
        simulate::run_case(&lc).unwrap()
    };
    let classic = run(Effects::CLASSIC);
    let (qc, _) = wishbone::experiment::compare::equivalent_case(&c).unwrap();
    let qc = simulate::run_case(&qc).unwrap();
    let lin = run(Effects::LINEAR);
    let laws = run(Effects {
        element_laws: true,
        ..Effects::LINEAR
    });
    for s in [
        "body_z_m",
        "body_az_mps2",
        "wheel_z_m",
        "susp_defl_m",
        "tire_force_n",
    ] {
        let g = wishbone::metrics::nrmse(qc.record.get(s).unwrap(), classic.record.get(s).unwrap());
        let f = wishbone::metrics::nrmse(lin.record.get(s).unwrap(), laws.record.get(s).unwrap());
        eprintln!(
            "{s}: classic against the quarter car {g:.2e}, frozen against the state space {f:.2e}"
        );
        assert!(g < 1e-9, "{s}: {g}");
        assert!(f < 1e-7, "{s}: {f}");
    }
}

/// With the arms (almost) massless — 99 % of each arm's mass moved into the upright (at its
/// centre of mass) and the chassis by the lever rule along the arm — the coupling mass is
/// nearly gone (m_c − m_u from 0.82 kg to 0.04 kg) and so is the ladder's coupling rung: its
/// step and its share of the whole gap at seed 002's 20 mm fall by more than 90 %.
#[test]
fn with_massless_arms_the_coupling_rung_goes_to_zero() {
    let base = case("scenes/seed002_wishbone_bump.toml", &["sim.duration_s=3.0"]);
    let ModelSpec::Multibody(mb) = &base.model else {
        panic!()
    };
    let mut mech = (*mb.mechanism).clone();
    let g = wishbone::kinematics::linkage::Geometry::from_mechanism(&mech).unwrap();
    let roles = wishbone::kinematics::linkage::Roles::find(&mech, &g).unwrap();
    let arms = [
        (roles.lower, g.lca_f, Some(g.lca_b), g.lca_u),
        (roles.upper, g.uca_f, Some(g.uca_b), g.uca_u),
        (roles.tie_rod.unwrap(), g.tierod_c, None, g.tierod_u),
    ];
    for (arm, a, b, outer) in arms {
        // Distance from the arm's chassis axis (or inner ball joint).
        let dist = |p: nalgebra::Vector3<f64>| match b {
            Some(b) => {
                let u = (a - b).normalize();
                ((p - a) - u * u.dot(&(p - a))).norm()
            }
            None => (p - a).norm(),
        };
        let l = mech.links[arm].clone();
        let f = dist(l.com) / dist(outer);
        let moved = 0.99 * l.mass;
        mech.links[roles.upright].mass += f * moved;
        mech.links[roles.chassis].mass += (1.0 - f) * moved;
        mech.links[arm].mass *= 0.01;
        mech.links[arm].inertia *= 0.01;
    }
    let light = {
        let mut c = base.clone();
        let ModelSpec::Multibody(m) = &mut c.model else {
            panic!()
        };
        m.mechanism = std::sync::Arc::new(mech);
        // Light links in the tree: more substeps keep its loops closed.
        m.params.solver_iterations = Some(8);
        c
    };
    let ladder = |c: &Case| {
        let cmp = wishbone::experiment::compare::run(
            &Scene {
                cases: vec![c.clone()],
                ..Scene::load(&root().join("scenes/seed002_wishbone_bump.toml"), &[]).unwrap()
            },
            None,
        )
        .unwrap();
        let l = explain::corner(&cmp, std::slice::from_ref(c)).unwrap();
        l[0].clone()
    };
    let coupling = |l: &explain::Ladder| {
        let r = l.rungs.iter().find(|r| r.key == "classic_2dof").unwrap();
        (r.step[0], r.share[0])
    };
    let (s0, sh0) = coupling(&ladder(&base));
    let (s1, sh1) = coupling(&ladder(&light));
    let lin = |c: &Case| {
        let l = corner(c);
        l.coupling_mass_kg - l.unsprung_mass_kg
    };
    eprintln!(
        "m_c − m_u {:.4} → {:.4} kg; coupling rung: step {:.3} % → {:.3} %, share {:.0} % → {:.0} %",
        lin(&base),
        lin(&light),
        100.0 * s0,
        100.0 * s1,
        100.0 * sh0,
        100.0 * sh1
    );
    assert!(
        s1 < 0.1 * s0 && sh1.abs() < 0.1 * sh0.abs(),
        "{s0} {s1} {sh0} {sh1}"
    );
}

/// The car's ladder (`compare --explain` on a car): on the one-side 40 mm bump, where the front
/// left tyre leaves the road, its nonlinearity rung (the car's own linear response, by finite
/// differences in the road's amplitude) holds most of the gap to the 7-DOF; on a 4 mm bump,
/// where nothing lifts off, that step is a small fraction of it while the 7-DOF's linear step
/// stays what it was (a linear model's relative gap does not depend on the amplitude); at 40 mm
/// the two steps add to the whole gap within 10 %.
#[test]
fn the_car_ladder_parts_nonlinearity_from_the_seven_dof_s_linear_gap() {
    let ladder = |h: f64| {
        let sc = Scene::load(
            &root().join("scenes/car_bump_one_side.toml"),
            &[format!("road.height_m={h}")],
        )
        .unwrap();
        let cmp = wishbone::experiment::compare::run_car(&sc, None, None).unwrap();
        explain::car(&cmp, &sc.cases).unwrap().remove(0)
    };
    let (big, small) = (ladder(0.04), ladder(0.004));
    let step =
        |l: &explain::Ladder, key: &str| l.rungs.iter().find(|r| r.key == key).unwrap().step[0];
    for (h, l) in [("40 mm", &big), ("4 mm", &small)] {
        eprintln!(
            "{h}: cg_az gap {:.3} %: nonlinearity step {:.3} % (share {:.0} %), 7-DOF step {:.3} % (share {:.0} %); steps over the gap {:.0} %",
            100.0 * l.whole[0],
            100.0 * step(l, "linear_response"),
            100.0 * l.rungs[0].share[0],
            100.0 * step(l, "seven_dof"),
            100.0 * l.rungs[1].share[0],
            100.0 * l.step_sum[0]
        );
    }
    assert!(big.rungs[0].share[0] > 0.5, "{:?}", big.rungs[0].share);
    assert!(step(&small, "linear_response") < 0.2 * step(&big, "linear_response"));
    let (a, b) = (step(&big, "seven_dof"), step(&small, "seven_dof"));
    assert!((a / b - 1.0).abs() < 0.3, "{a} {b}");
    assert!((big.step_sum[0] - 1.0).abs() < 0.1, "{:?}", big.step_sum);
}
