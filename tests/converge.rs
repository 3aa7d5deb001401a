//! Accuracy against a converged answer, not against the code at other settings of its own
//! solver: the car and the corner at their shipped dt held against the same scene at dt/16
//! (output samples the same), with `wishbone converge`'s error (RMS difference over the
//! converged signal's standard deviation).

mod common;
use common::*;

use wishbone::experiment::{converge, simulate};
use wishbone::scene::Scene;

fn strings(s: &[&str]) -> Vec<String> {
    s.iter().map(|s| s.to_string()).collect()
}

fn case(scene: &str, sets: &[&str]) -> wishbone::scene::Case {
    Scene::load(&root().join(scene), &strings(sets))
        .unwrap()
        .cases[0]
        .clone()
}

const ATTITUDE: [&str; 3] = ["heave_m", "pitch_rad", "roll_rad"];
const TYRES: [&str; 4] = [
    "fl_tire_force_n",
    "fr_tire_force_n",
    "rl_tire_force_n",
    "rr_tire_force_n",
];

/// The one-side bump (40 mm under the left wheels at 36 km/h): the car's default (the tree)
/// and its maximal formulation at dt 1 ms against the tree at dt/16, the converged answer
/// (MuJoCo on the same URDF agrees with it: `tests/mujoco.rs`). The goal: attitude within
/// 0.3 %, tyre forces within 1 %. Measured: the tree 0.006–0.017 % and 0.012–0.026 % (at 2
/// rapier steps of 2 substeps, the default before, 0.025–0.056 % and 0.047–0.091 %); the
/// maximal formulation 0.010–0.014 % and 0.014–0.025 % (before the tree's link velocities were
/// brought to the step's end the tree read 0.29–0.37 % and 0.95–1.74 % here, against a
/// reference of its own that was 0.1 % off). Bounds: each figure with its margin.
#[test]
fn the_car_at_1_ms_against_the_converged_answer() {
    let scene = "scenes/car_bump_one_side.toml";
    let fine = case(
        scene,
        &[
            "model.formulation=\"reduced\"",
            "sim.dt_s=0.0000625",
            "sim.output_dt_s=0.001",
        ],
    );
    let reference = simulate::run_case(&fine).unwrap().record;
    for (formulation, b_att, b_tyre) in [("maximal", 3e-4, 5e-4), ("reduced", 4e-4, 6e-4)] {
        let c = case(scene, &[&format!("model.formulation=\"{formulation}\"")]);
        let r = simulate::run_case(&c).unwrap().record;
        for (names, bound) in [(&ATTITUDE[..], b_att), (&TYRES[..], b_tyre)] {
            for n in names {
                let e = nrmse_std(reference.get(n).unwrap(), r.get(n).unwrap());
                eprintln!(
                    "{formulation} at 1 ms: {n} {:.3} % of the converged",
                    100.0 * e
                );
                assert!(e < bound, "{formulation}: {n} {e}");
            }
        }
    }
}

/// `wishbone converge`'s study of the default car (the tree): each halving of dt brings it
/// nearer the finest level (dt/4 here), and the 1 ms level is where the manual puts it:
/// heave 0.013 %, roll 0.006 %, front-left tyre 0.011 % of the finest (bounds 4e-4, 4e-4,
/// 6e-4; at 2 rapier steps of 2 substeps, the default before, 0.044 %, 0.021 %, 0.062 %).
#[test]
fn the_study_of_the_default_car_converges() {
    let c = case("scenes/car_bump_one_side.toml", &[]);
    let names = strings(&["heave_m", "roll_rad", "fl_tire_force_n"]);
    let s = converge::run(&c, 2, &names).unwrap();
    assert_eq!(s.levels.len(), 3);
    for (j, n) in names.iter().enumerate() {
        let (a, b) = (s.levels[0].nrmse_std[j], s.levels[1].nrmse_std[j]);
        eprintln!(
            "{n}: {:.4} % at 1 ms, {:.4} % at 0.5 ms",
            100.0 * a,
            100.0 * b
        );
        assert!(b < a, "{n}: {b} after {a}");
        let bound = if n.ends_with("_n") { 6e-4 } else { 4e-4 };
        assert!(a < bound, "{n}: {a}");
        assert_eq!(s.levels[2].nrmse[j], 0.0);
    }
}

/// The corner's step is second order: rapier's symplectic Euler leaves velocities half a step
/// behind the positions, and the dampers and the tyre damper are fed the velocity carried to
/// the state's time (`plant::multibody`'s `vel_at`). On the 20 mm post step smoothed over
/// 50 ms (`road.rise_s`), each accuracy level's wheel travel and tyre force against the same
/// scene at dt/16: the observed order from 1 to 0.5 ms and from 0.5 to 0.25 ms at least 1.8
/// (the goal; measured 2.1–2.6; with the velocities as rapier leaves them, 1.1–1.2).
/// Body travel stays nearer first order at a far smaller error (measured 1.1–1.3 at
/// 2e-6–9e-6 of its peak-to-peak at 1 ms), so it is not held to the order.
#[test]
fn the_corner_s_step_is_second_order_on_a_smooth_input() {
    let names = strings(&["wheel_z_m", "tire_force_n"]);
    for level in ["reference", "fast", "draft"] {
        let c = case(
            "scenes/multibody_bump.toml",
            &["road.rise_s=0.05", &format!("model.accuracy=\"{level}\"")],
        );
        let s = converge::run(&c, 4, &names).unwrap();
        for (j, n) in names.iter().enumerate() {
            for i in 0..2 {
                let o = s.order(i, j).unwrap();
                eprintln!(
                    "{level}: {n} {:.5} % at {} ms, order {o:.2} to the next",
                    100.0 * s.levels[i].nrmse[j],
                    1e3 * s.levels[i].dt_s
                );
                assert!(o >= 1.8, "{level}: {n} order {o} at level {i}");
            }
        }
    }
}

/// The corner on the bench's 20 mm post step (an exact jump) at 1 ms against dt/16: the
/// jump's step takes the mean of the post's spring before and after (rapier's step read as a
/// leapfrog's kick), and the tyre damper's impulse c_t·Δz over it. Measured at the reference
/// level: body 0.013 %, wheel 0.005 %, tyre 0.032 % (NRMSE over the standard deviation;
/// before the velocity at the state's time and the mean spring, 0.067, 0.21 and 1.2 %).
/// Bounds: each with its margin.
#[test]
fn the_corner_at_1_ms_on_a_jump_against_the_converged_answer() {
    let names = strings(&["body_z_m", "wheel_z_m", "tire_force_n"]);
    let c = case("scenes/multibody_bump.toml", &[]);
    let s = converge::run(&c, 4, &names).unwrap();
    for (j, (n, bound)) in names.iter().zip([2.5e-4, 1e-4, 6e-4]).enumerate() {
        let e = s.levels[0].nrmse_std[j];
        eprintln!(
            "reference at 1 ms on the jump: {n} {:.4} % of the converged",
            100.0 * e
        );
        assert!(e < bound, "{n}: {e}");
    }
}

/// The car on its posts, the left two stepping up 20 mm at 0.5 s (`scenes/car_post_step.toml`,
/// an exact jump), at 1 ms against dt/16. The default tree takes 3 rapier steps of one substep
/// a step: rapier's own substeps hold our forces through them, a first-order error (2 steps of
/// 2 substeps, the default before, gave 0.075 % heave and 0.64 % tyre force here at the same
/// cost). A jump's step takes the mean tyre spring of the post before and after and carries no
/// velocity across the impulse (without them, at 3 × 1: 0.883 % tyre force). Measured: heave /
/// pitch / roll 0.019 / 0.035 / 0.015 %, tyre forces 0.031–0.047 % (NRMSE over the standard
/// deviation). Bounds: each with its margin (the old default fails both).
#[test]
fn the_car_at_1_ms_on_a_post_jump_against_the_converged_answer() {
    let names: Vec<String> = ATTITUDE
        .iter()
        .chain(&TYRES)
        .map(|s| s.to_string())
        .collect();
    let c = case("scenes/car_post_step.toml", &[]);
    let s = converge::run(&c, 4, &names).unwrap();
    for (j, n) in names.iter().enumerate() {
        let e = s.levels[0].nrmse_std[j];
        eprintln!(
            "the car at 1 ms on the jump: {n} {:.4} % of the converged",
            100.0 * e
        );
        let bound = if n.ends_with("_n") { 8e-4 } else { 6e-4 };
        assert!(e < bound, "{n}: {e}");
    }
}

/// The car's step is second order where the input is smooth: the same post step over 50 ms,
/// from 2 ms to dt/16. The left tyres (the side that steps) at least 1.8 from 2 to 1 ms and
/// from 1 to 0.5 ms (measured 2.13 / 2.19 front, 2.00 / 2.02 rear). The attitude and the right
/// tyres stay nearer first order (1.1–1.4) at a far smaller error (0.0004–0.003 % of their
/// peak-to-peak at 1 ms), as the corner's body travel, so they are not held to the order.
#[test]
fn the_car_s_step_is_second_order_on_a_smooth_input() {
    let names = strings(&["fl_tire_force_n", "rl_tire_force_n"]);
    let c = case(
        "scenes/car_post_step.toml",
        &[
            "road.rise_s=0.05",
            "sim.dt_s=0.002",
            "sim.output_dt_s=0.002",
        ],
    );
    let s = converge::run(&c, 4, &names).unwrap();
    for (j, n) in names.iter().enumerate() {
        for i in 0..2 {
            let o = s.order(i, j).unwrap();
            eprintln!(
                "the car: {n} {:.5} % at {} ms, order {o:.2} to the next",
                100.0 * s.levels[i].nrmse[j],
                1e3 * s.levels[i].dt_s
            );
            assert!(o >= 1.8, "{n} order {o} at level {i}");
        }
    }
}
