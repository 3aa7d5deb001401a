//! The co-simulation core an FMU wraps (`experiment::cosim`), in process: fed a scene's road
//! step through its inputs it reproduces `simulate::run_case` of that scene; a communication
//! step of several internal steps changes nothing; a saved state set back, and a serialised
//! state replayed, repeat the samples; a non-finite input and a divergence are errors.

mod common;

use std::sync::Arc;

use wishbone::experiment::cosim::{Causality, CoSim, Interface};

const SCENE: &str = "scenes/seed002_wishbone_bump.toml";
/// The step of the test: 20 mm at an odd millisecond, so that `simulate`'s CSV at 2 ms holds
/// no sample at the jump (the FMU's output there is the left limit, read before the master
/// sets the new height; the CSV's is the right limit).
const SETS: [&str; 3] = [
    "road.at_s=0.301",
    "sim.duration_s=0.8",
    "sim.output_dt_s=0.002",
];
const STEP_AT: f64 = 0.301;
const HEIGHT: f64 = 0.02;

fn iface(case: &str) -> Arc<Interface> {
    let sets: Vec<String> = SETS.iter().map(|s| s.to_string()).collect();
    Arc::new(Interface::load(&common::root().join(SCENE), Some(case), &sets).expect("interface"))
}

fn vr(i: &Interface, name: &str) -> u32 {
    i.variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name} is a variable"))
        .value_reference
}

/// Every output at every communication point of `h` internal steps, the road stepping to
/// `HEIGHT` at `STEP_AT` as a master sets it (before the step from that point).
fn run(sim: &mut CoSim, steps: usize, h: usize) -> Vec<(f64, Vec<f64>)> {
    let i = sim.interface().clone();
    let (dt, z) = (i.dt_s, vr(&i, "in.road_z_m"));
    let outs: Vec<u32> = i
        .of_causality(Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    let mut rows = Vec::new();
    let mut k = 0;
    let sample =
        |sim: &mut CoSim| -> Vec<f64> { outs.iter().map(|&o| sim.get(o).unwrap()).collect() };
    rows.push((0.0, sample(sim)));
    while k < steps {
        let t = k as f64 * dt;
        if t >= STEP_AT - 1e-9 {
            sim.set(z, HEIGHT).unwrap();
        }
        sim.do_step(t, h as f64 * dt).unwrap();
        k += h;
        rows.push((k as f64 * dt, sample(sim)));
    }
    rows
}

fn start(i: &Arc<Interface>) -> CoSim {
    let (inputs, params) = i.starts();
    CoSim::start(i.clone(), &params, &inputs).expect("starts")
}

#[test]
fn fed_the_scenes_road_it_repeats_simulate() {
    for case in ["passive", "active"] {
        let i = iface(case);
        let reference = common::run_case(SCENE, case, &SETS).record;
        let mut sim = start(&i);
        let rows = run(&mut sim, 800, 1);
        let mut worst: f64 = 0.0;
        for (j, name) in reference.names.iter().enumerate() {
            let col = &reference.columns[j];
            let peak = col.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
            let o = i
                .variables
                .iter()
                .position(|v| &v.name == name)
                .expect("an output");
            for (r, t) in reference.time.iter().enumerate() {
                let k = (t / i.dt_s).round() as usize;
                assert!((rows[k].0 - t).abs() < 1e-12);
                let e = (rows[k].1[o] - col[r]).abs() / peak;
                worst = worst.max(e);
                assert!(
                    e <= 1e-12,
                    "{case}: {name} at {t} s: {} against {}",
                    rows[k].1[o],
                    col[r]
                );
            }
        }
        println!("{case}: worst difference {worst:e} of a signal's peak");
    }
}

#[test]
fn a_longer_communication_step_changes_nothing() {
    let i = iface("passive");
    let fine = run(&mut start(&i), 602, 1);
    let coarse = run(&mut start(&i), 602, 7);
    for (t, row) in &coarse {
        let k = (t / i.dt_s).round() as usize;
        assert_eq!(&fine[k].1, row, "at {t} s");
    }
}

#[test]
fn saved_and_serialised_states_repeat_the_run() {
    let i = iface("active");
    let mut sim = start(&i);
    let _ = run(&mut sim, 320, 1);
    let saved = sim.save().unwrap();
    let bytes = sim.serialize();
    let ahead = |s: &mut CoSim| -> Vec<Vec<f64>> {
        (0..50)
            .map(|k| {
                let t = (320 + k) as f64 * i.dt_s;
                s.do_step(t, i.dt_s).unwrap();
                (1..=i.n_outputs as u32)
                    .map(|o| s.get(o).unwrap())
                    .collect()
            })
            .collect()
    };
    let first = ahead(&mut sim);
    let mut back = saved;
    assert_eq!(ahead(&mut back), first, "a saved state repeats");
    let mut replayed = CoSim::deserialize(i.clone(), &bytes).unwrap();
    assert_eq!(ahead(&mut replayed), first, "a serialised state repeats");
}

#[test]
fn bad_inputs_and_divergence_are_errors() {
    let i = iface("passive");
    let mut sim = start(&i);
    let e = sim.set(vr(&i, "in.road_z_m"), f64::NAN).unwrap_err();
    assert!(
        e.contains("in.road_z_m") && e.contains("not a finite number"),
        "{e}"
    );
    let e = sim.do_step(0.0, 1.5 * i.dt_s).unwrap_err();
    assert!(e.contains("whole multiple"), "{e}");
    let e = sim.set(vr(&i, "model.chassis_mass_kg"), 300.0).unwrap_err();
    assert!(e.contains("fixed parameter"), "{e}");
    // A force that no corner carries: the run stops with the time and a cause.
    sim.set(vr(&i, "in.actuator_force_n"), 5e7).unwrap();
    let e = (0..200)
        .find_map(|k| sim.do_step(k as f64 * i.dt_s, i.dt_s).err())
        .expect("diverges");
    assert!(
        e.contains("diverged at t =") && e.contains("likely cause"),
        "{e}"
    );
    assert!(
        sim.do_step(1.0, i.dt_s).is_err(),
        "no step after a divergence"
    );
}

#[test]
fn a_fixed_parameter_rebuilds_the_plant() {
    let i = iface("passive");
    let (inputs, mut params) = i.starts();
    let m = i
        .of_causality(Causality::Parameter)
        .position(|v| v.name == "model.chassis_mass_kg")
        .unwrap();
    params[m] *= 1.5;
    let mut heavy = CoSim::start(i.clone(), &params, &inputs).unwrap();
    let reference = common::run_case(
        SCENE,
        "passive",
        &[
            SETS.as_slice(),
            &[&format!("model.chassis_mass_kg={:?}", params[m])],
        ]
        .concat(),
    )
    .record;
    let rows = run(&mut heavy, 400, 1);
    let body = reference.get("body_z_m").unwrap();
    let o = vr(&i, "body_z_m") as usize - 1;
    for (r, t) in reference.time.iter().enumerate().take(200) {
        let k = (t / i.dt_s).round() as usize;
        assert_eq!(rows[k].1[o], body[r], "at {t} s");
    }
}

#[test]
fn the_car_fed_its_post_rig_repeats_simulate() {
    let scene = "tests/scenes/fmu_car_step.toml";
    let i = Arc::new(Interface::load(&common::root().join(scene), None, &[]).unwrap());
    let reference = common::run_case(scene, "skyhook", &[]).record;
    let (inputs, params) = i.starts();
    let mut sim = CoSim::start(i.clone(), &params, &inputs).unwrap();
    let left: Vec<u32> = ["in.fl_road_z_m", "in.rl_road_z_m"]
        .iter()
        .map(|n| vr(&i, n))
        .collect();
    let outs = i.n_outputs as u32;
    let mut rows = vec![(1..=outs).map(|o| sim.get(o).unwrap()).collect::<Vec<_>>()];
    for k in 0..500 {
        let t = k as f64 * i.dt_s;
        if t >= 0.201 - 1e-9 {
            for &w in &left {
                sim.set(w, 0.02).unwrap();
            }
        }
        sim.do_step(t, i.dt_s).unwrap();
        rows.push((1..=outs).map(|o| sim.get(o).unwrap()).collect());
    }
    for (j, name) in reference.names.iter().enumerate() {
        let o = vr(&i, name) as usize - 1;
        let col = &reference.columns[j];
        let peak = col.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for (r, t) in reference.time.iter().enumerate() {
            let k = (t / i.dt_s).round() as usize;
            let e = (rows[k][o] - col[r]).abs() / peak;
            assert!(
                e <= 1e-12,
                "{name} at {t} s: {} against {}",
                rows[k][o],
                col[r]
            );
        }
    }
}
