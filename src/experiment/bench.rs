//! Built-in benchmarks: steps per second of each plant, and whole simulated runs.

use std::time::Instant;

use serde::Serialize;

use crate::control::ControllerSpec;
use crate::model::params::{FullCar, HalfCar, QuarterCar};
use crate::plant::Integrator;
use crate::road::{Mode, Road, Shape, Track};
use crate::scene::{Case, ModelSpec, SimSpec};

/// One benchmark result.
#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub name: String,
    /// Integration steps per wall-clock second (stepping only, no recording).
    pub steps_per_s: f64,
    /// Wall-clock seconds for a whole recorded 10 s run at 1 kHz (stepping, outputs, metrics).
    pub run_10s_s: f64,
    /// Wall-clock seconds per simulated second of the whole run.
    pub s_per_sim_s: f64,
    /// Time relative to the 2-DOF quarter car with RK4 in the same run.
    pub ratio_to_quarter_car_rk4: f64,
}

fn case(model: ModelSpec, integrator: Integrator, road: Road) -> Case {
    Case {
        name: "bench".into(),
        model,
        sim: SimSpec {
            duration_s: 10.0,
            dt_s: 1e-3,
            output_dt_s: None,
            integrator,
        },
        road,
        step: None,
        accel_x: Shape::Flat,
        accel_y: Shape::Flat,
        steer: Shape::Flat,
        steer_wheel: None,
        speed: None,
        controller: ControllerSpec::Passive,
    }
}

/// Best-of-`reps` wall time of `f`, s.
fn best(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The baseline of the lumped rows: seed 001's 2-DOF written out as a plain loop (the state in
/// four locals, the road step inline, RK4 at 1 kHz, nothing else per step), what a C loop of
/// the same model does; seconds for `n` steps, best of `reps`.
fn plain_quarter_car(reps: usize, n: usize) -> f64 {
    let q = QuarterCar::seed001();
    let (ms, mu) = (q.sprung_mass_kg, q.unsprung_mass_kg);
    let (ks, cs, kt, ct) = (
        q.spring_n_per_m,
        q.damper_ns_per_m,
        q.tire_n_per_m,
        q.tire_damping_ns_per_m,
    );
    let h = 1e-3;
    let f = |x: [f64; 4], zr: f64| {
        let fs = ks * (x[1] - x[0]) + cs * (x[3] - x[2]);
        let ft = kt * (zr - x[1]) - ct * x[3];
        [x[2], x[3], fs / ms, (ft - fs) / mu]
    };
    best(reps, || {
        let mut x = std::hint::black_box([0.0f64; 4]);
        for k in 0..n {
            let t = k as f64 * h;
            let road = |t: f64| if t >= 1.0 { 0.1 } else { 0.0 };
            let (r0, rm, r1) = (road(t), road(t + 0.5 * h), road(t + h));
            let k1 = f(x, r0);
            let k2 = f(std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]), rm);
            let k3 = f(std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]), rm);
            let k4 = f(std::array::from_fn(|i| x[i] + h * k3[i]), r1);
            for i in 0..4 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
        }
        std::hint::black_box(x);
    })
}

/// The benchmark cases: name and case.
pub fn cases() -> Vec<(String, Case)> {
    let step = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.1,
            at: 1.0,
            rise: 0.0,
        },
        Track::Both,
    );
    let bump = Road::with_track(
        Mode::Distance { speed_mps: 10.0 },
        Shape::Cosine {
            height: 0.05,
            at: 5.0,
            length: 1.0,
        },
        Track::Left,
    );
    vec![
        (
            "quarter_car".into(),
            case(
                ModelSpec::QuarterCar(QuarterCar::seed001()),
                Integrator::Rk4,
                step.clone(),
            ),
        ),
        (
            "quarter_car_zoh".into(),
            case(
                ModelSpec::QuarterCar(QuarterCar::seed001()),
                Integrator::Zoh,
                step.clone(),
            ),
        ),
        (
            "half_car".into(),
            case(
                ModelSpec::HalfCar(HalfCar::seed003()),
                Integrator::Rk4,
                step.clone(),
            ),
        ),
        (
            "half_car_4dof".into(),
            case(
                ModelSpec::HalfCar4(HalfCar::seed003()),
                Integrator::Rk4,
                step,
            ),
        ),
        (
            "full_car".into(),
            case(
                ModelSpec::FullCar(FullCar::ikenaga2000()),
                Integrator::Rk4,
                bump.clone(),
            ),
        ),
        (
            "full_car_zoh".into(),
            case(
                ModelSpec::FullCar(FullCar::ikenaga2000()),
                Integrator::Zoh,
                bump,
            ),
        ),
    ]
}

/// The shipped passenger-car corner's URDF, built into the binary so that `bench` (and a
/// front end without the source tree) runs anywhere.
pub const CORNER_URDF: &str = include_str!("../../urdf/quarter_car_double_wishbone.urdf");

/// The same corner with rubber in its arms' pivots (`urdf/quarter_car_bushed.urdf`), built in.
pub const BUSHED_CORNER_URDF: &str = include_str!("../../urdf/quarter_car_bushed.urdf");

/// The multibody benchmark case: the passenger-car corner (built in) at an accuracy level,
/// optionally with `substeps` instead of the level's and the wheel's spin DoF kept; 10 s at
/// 1 ms, a 20 mm step.
pub fn multibody_case(
    accuracy: crate::model::params::Accuracy,
    substeps: Option<usize>,
    fold_wheel: bool,
) -> crate::Result<Case> {
    corner_case(
        "urdf/quarter_car_double_wishbone.urdf",
        CORNER_URDF,
        accuracy,
        substeps,
        fold_wheel,
    )
}

/// [`multibody_case`] of a corner given as its file's name and text (built in).
fn corner_case(
    file: &str,
    text: &str,
    accuracy: crate::model::params::Accuracy,
    substeps: Option<usize>,
    fold_wheel: bool,
) -> crate::Result<Case> {
    let path = std::path::PathBuf::from(format!("{file} (built in)"));
    let mech = crate::model::urdf::parse(&path, text)?;
    let params = crate::model::params::Multibody {
        urdf: path.display().to_string(),
        wheel_rate_n_per_m: None,
        wheel_damping_ns_per_m: None,
        tire_n_per_m: None,
        tire_damping_ns_per_m: None,
        chassis_mass_kg: None,
        accuracy,
        solver_iterations: substeps,
        pgs_iterations: None,
        fold_wheel,
        road_contact: Default::default(),
        gravity_mps2: crate::model::params::G,
    };
    let spec = crate::scene::MultibodySpec {
        params,
        urdf_path: path,
        mechanism: std::sync::Arc::new(mech),
    };
    let step = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: 0.02,
            at: 1.0,
            rise: 0.0,
        },
        Track::Both,
    );
    Ok(case(
        ModelSpec::Multibody(Box::new(spec)),
        Integrator::Rk4,
        step,
    ))
}

/// The shipped car, built in with its corner.
pub const CAR_TOML: &str = include_str!("../../cars/passenger.toml");

/// The car benchmark's road: a (1 − cos) bump under the left wheels, height, start and
/// length (m), driven at `CAR_SPEED_MPS`.
const CAR_BUMP_M: [f64; 3] = [0.04, 3.0, 0.6];
const CAR_SPEED_MPS: f64 = 10.0;

/// The passenger car (built in, both axles on the built-in corner) in reduced coordinates
/// (`reduced`, the default: the multibody tree, `plant::car::tree_options`) or maximal
/// (`plant::car::maximal_options`).
pub(crate) fn builtin_car(reduced: bool) -> crate::Result<crate::scene::CarModel> {
    let path = std::path::PathBuf::from("cars/passenger.toml (built in)");
    let spec: crate::model::car::CarSpec = toml::from_str(CAR_TOML)
        .map_err(|e| crate::Error::usage(format!("{}: {e}", path.display())))?;
    let corner_path = std::path::PathBuf::from("urdf/quarter_car_double_wishbone.urdf (built in)");
    let corner = std::sync::Arc::new(crate::model::urdf::parse(&corner_path, CORNER_URDF)?);
    Ok(crate::scene::CarModel {
        car_path: path,
        spec,
        front: corner.clone(),
        rear: corner,
        solver_iterations: None,
        pgs_iterations: None,
        force_steps: None,
        reduced,
        gravity_mps2: crate::model::params::G,
        patch: None,
        surface: false,
        tire: None,
        linear_tires: false,
        road_friction: 1.0,
        rigid_kinematics: false,
    })
}

/// The whole-car benchmark case: [`builtin_car`], 10 s at 1 ms over a 40 mm bump under the
/// left wheels at 36 km/h.
pub fn multibody_car_case(reduced: bool) -> crate::Result<Case> {
    let [height, at, length] = CAR_BUMP_M;
    let bump = Road::with_track(
        Mode::Distance {
            speed_mps: CAR_SPEED_MPS,
        },
        Shape::Cosine { height, at, length },
        Track::Left,
    );
    let model = builtin_car(reduced)?;
    Ok(case(ModelSpec::Car(Box::new(model)), Integrator::Rk4, bump))
}

/// The handling car (cars/passenger_handling.toml) and its tyre, built in.
pub const HANDLING_CAR_TOML: &str = include_str!("../../cars/passenger_handling.toml");
pub const TIRE_TIR: &str = include_str!("../../tires/205_60R15_mf61.tir");

/// The handling benchmark: [`HANDLING_CAR_TOML`] (the built-in corner front and rear, a rack
/// added at the front, the built-in Magic Formula tyre) through ISO 7401's step steer of
/// 27° at 80 km/h, 5 s at 1 ms (scenes/handling_step_steer.toml's left case, a second longer).
pub fn car_step_steer_case() -> crate::Result<Case> {
    let path = std::path::PathBuf::from("cars/passenger_handling.toml (built in)");
    let mut spec: crate::model::car::CarSpec = toml::from_str(HANDLING_CAR_TOML)
        .map_err(|e| crate::Error::usage(format!("{}: {e}", path.display())))?;
    let tir = crate::model::tire::parse_tir(
        std::path::Path::new("tires/205_60R15_mf61.tir (built in)"),
        TIRE_TIR,
    )?;
    spec.tire_model = Some(crate::model::tire::TireModel::MagicFormula(Box::new(tir)));
    let corner_path = std::path::PathBuf::from("urdf/quarter_car_double_wishbone.urdf (built in)");
    let corner = crate::model::urdf::parse(&corner_path, CORNER_URDF)?;
    let front =
        crate::model::car::with_rack(&corner, 0.5 * crate::model::car::DEFAULT_RACK_MASS_KG)
            .map_err(crate::Error::usage)?;
    let model = crate::scene::CarModel {
        car_path: path,
        tire: spec.tire_model.clone(),
        spec,
        front: std::sync::Arc::new(front),
        rear: std::sync::Arc::new(corner),
        solver_iterations: None,
        pgs_iterations: None,
        force_steps: None,
        reduced: true,
        gravity_mps2: crate::model::params::G,
        patch: None,
        surface: false,
        linear_tires: false,
        road_friction: 1.0,
        rigid_kinematics: false,
    };
    let mut c = case(
        ModelSpec::Car(Box::new(model)),
        Integrator::Rk4,
        Road::with_track(Mode::Time, Shape::Flat, Track::Both),
    );
    c.sim.duration_s = 5.0;
    c.steer_wheel = Some(crate::plant::car::Steering::Wheel(Shape::Step {
        height: 27f64.to_radians(),
        at: 1.0,
        rise: 0.1,
    }));
    let v = 80.0 / 3.6;
    c.speed = Some((
        Shape::Table(crate::road::Table::new(vec![0.0, 1.0], vec![v, v])),
        false,
    ));
    Ok(c)
}

/// Run the benchmarks; `reps` repetitions each (best taken).
pub fn run(reps: usize) -> crate::Result<Vec<BenchResult>> {
    let mut out: Vec<BenchResult> = Vec::new();
    let mut all = cases();
    use crate::model::params::Accuracy;
    all.push((
        "multibody_reference".into(),
        multibody_case(Accuracy::Reference, None, true)?,
    ));
    all.push(("multibody_full_car".into(), multibody_car_case(true)?));
    all.push(("car_step_steer".into(), car_step_steer_case()?));
    all.push((
        "multibody_full_car_maximal".into(),
        multibody_car_case(false)?,
    ));
    all.push((
        "multibody_reference_spin".into(),
        multibody_case(Accuracy::Reference, None, false)?,
    ));
    all.push((
        "multibody_fast".into(),
        multibody_case(Accuracy::Fast, None, true)?,
    ));
    all.push((
        "multibody_draft".into(),
        multibody_case(Accuracy::Draft, None, true)?,
    ));
    all.push((
        "multibody_8_substeps".into(),
        multibody_case(Accuracy::Reference, Some(8), true)?,
    ));
    for (name, c) in all {
        let reps = if name.starts_with("multibody") || name.starts_with("car_") {
            reps.min(2)
        } else {
            reps
        };
        let mut plant = super::simulate::build_plant(&c).map_err(crate::Error::usage)?;
        let road = c.road.bind(plant.wheel_sites());
        let n = c.sim.steps();
        let dt = c.sim.dt_s;
        // Stepping alone: the shared loop (jumps, guards) with nothing recorded.
        let mut err = None;
        let step_time = best(reps, || {
            let r =
                super::simulate::step_loop(plant.as_mut(), &road, dt, n, &mut [], |_, _, _, _| {
                    Ok(())
                });
            if let Err(h) = r {
                err = Some(crate::Error::usage(format!("bench {name}: stopped: {h:?}")));
            }
            std::hint::black_box(plant.signal(0));
        });
        let run_time = best(reps, || {
            if let Err(e) = super::simulate::run(&c, plant.as_mut()) {
                err = Some(e);
            }
        });
        if let Some(e) = err {
            return Err(e);
        }
        let base = out.first().map_or(run_time, |b: &BenchResult| b.run_10s_s);
        let first = out.is_empty();
        out.push(BenchResult {
            name,
            steps_per_s: n as f64 / step_time,
            run_10s_s: run_time,
            s_per_sim_s: run_time / c.sim.duration_s,
            ratio_to_quarter_car_rk4: run_time / base,
        });
        if first {
            // The plain loop of the same model beside it, in this run.
            let t = plain_quarter_car(reps, n);
            out.push(BenchResult {
                name: "plain_loop_quarter_car".into(),
                steps_per_s: n as f64 / t,
                run_10s_s: t,
                s_per_sim_s: t / c.sim.duration_s,
                ratio_to_quarter_car_rk4: t / run_time,
            });
        }
    }
    Ok(out)
}

/// The recording-overhead row: the multibody case run and recorded by `record` (which runs
/// the case itself and logs it) against the same case run alone, best of two each. Its ratio
/// column is recorded / unrecorded, measured in this run.
pub fn recording_overhead(
    mut record: impl FnMut(&Case) -> crate::Result<()>,
) -> crate::Result<BenchResult> {
    let case = multibody_case(crate::model::params::Accuracy::Reference, None, true)?;
    let best2 = |f: &mut dyn FnMut() -> crate::Result<()>| -> crate::Result<f64> {
        let mut b = f64::INFINITY;
        for _ in 0..2 {
            let t = Instant::now();
            f()?;
            b = b.min(t.elapsed().as_secs_f64());
        }
        Ok(b)
    };
    let plain = best2(&mut || super::simulate::run_case(&case).map(|_| ()))?;
    let recorded = best2(&mut || record(&case))?;
    Ok(BenchResult {
        name: "multibody_recorded_rrd".into(),
        steps_per_s: case.sim.steps() as f64 / recorded,
        run_10s_s: recorded,
        s_per_sim_s: recorded / case.sim.duration_s,
        ratio_to_quarter_car_rk4: recorded / plain,
    })
}

/// The co-simulation benchmark's scene: the built-in corner of [`multibody_case`] at the
/// reference level, 10 s at 1 ms, written with its URDF into `dir` (an FMU's resources).
/// Returns the scene's path. Its road is the scene's 20 mm step; a master feeds it through
/// the road input instead.
pub fn cosim_scene(dir: &std::path::Path) -> crate::Result<std::path::PathBuf> {
    let io = |e: std::io::Error| crate::Error::usage(format!("bench: {}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(io)?;
    std::fs::write(dir.join("corner.urdf"), CORNER_URDF).map_err(io)?;
    let scene = dir.join("cosim_bench.toml");
    std::fs::write(
        &scene,
        "name = \"cosim_bench\"\n[model]\ntype = \"multibody\"\nurdf = \"corner.urdf\"\n\
         accuracy = \"reference\"\n[sim]\nduration_s = 10.0\ndt_s = 0.001\n[road]\n\
         type = \"step\"\nheight_m = 0.02\nat_s = 1.0\n",
    )
    .map_err(io)?;
    Ok(scene)
}

/// The library loop's step of the corner at the reference level (the `multibody_reference`
/// row's stepping: [`super::simulate::step_loop`], nothing recorded), s, best of `reps` (at
/// most 2).
pub fn library_step_s(reps: usize) -> crate::Result<f64> {
    let c = multibody_case(crate::model::params::Accuracy::Reference, None, true)?;
    let mut plant = super::simulate::build_plant(&c).map_err(crate::Error::usage)?;
    let road = c.road.bind(plant.wheel_sites());
    let (n, dt) = (c.sim.steps(), c.sim.dt_s);
    let mut err = None;
    let t = best(reps.clamp(1, 2), || {
        if let Err(h) =
            super::simulate::step_loop(plant.as_mut(), &road, dt, n, &mut [], |_, _, _, _| Ok(()))
        {
            err = Some(crate::Error::usage(format!("bench: stopped: {h:?}")));
        }
        std::hint::black_box(plant.signal(0));
    });
    match err {
        Some(e) => Err(e),
        None => Ok(t / n as f64),
    }
}

/// The co-simulation core on [`cosim_scene`], as an FMU steps it: per 1 ms communication
/// step the road input set (the 20 mm step at 1 s), one step, every output read; 10 s, best
/// of `reps`. Its ratio column is its time per step over `library_step_s` (the library loop's
/// step of the same corner at the same level measured beside it).
pub fn cosim_corner(reps: usize, library_step_s: f64) -> crate::Result<BenchResult> {
    use super::cosim::{CoSim, Interface};
    let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
    let scene = cosim_scene(dir.path())?;
    let iface = std::sync::Arc::new(Interface::load(&scene, None, &[])?);
    let (inputs, params) = iface.starts();
    let road = iface
        .variables
        .iter()
        .find(|v| v.name == "in.road_z_m")
        .map(|v| v.value_reference)
        .ok_or_else(|| crate::Error::usage("bench: the corner has no road input"))?;
    let (n, dt) = (10_000usize, iface.dt_s);
    let mut out = vec![0.0; iface.n_outputs];
    let mut err = None;
    let t = best(reps.min(2), || {
        let mut run = || -> std::result::Result<(), String> {
            let mut sim = CoSim::start(iface.clone(), &params, &inputs)?;
            for k in 0..n {
                sim.set(road, if k >= 1000 { 0.02 } else { 0.0 })?;
                sim.do_step(k as f64 * dt, dt)?;
                for (i, o) in out.iter_mut().enumerate() {
                    *o = sim.get(i as u32 + 1)?;
                }
            }
            Ok(())
        };
        if let Err(e) = run() {
            err = Some(crate::Error::usage(format!("bench cosim: {e}")));
        }
        std::hint::black_box(&out);
    });
    if let Some(e) = err {
        return Err(e);
    }
    Ok(BenchResult {
        name: "cosim_corner_reference".into(),
        steps_per_s: n as f64 / t,
        run_10s_s: t,
        s_per_sim_s: t / 10.0,
        ratio_to_quarter_car_rk4: (t / n as f64) / library_step_s,
    })
}

/// The independent engine's script, built in (it builds the corner from the URDF).
pub(crate) const MUJOCO_SCRIPT: &str = include_str!("../../tests/reference/mujoco_corner.py");

/// MuJoCo stepping the built-in corner (the same URDF, spring, preload, damping and tyre
/// load), run by `python3` in this run: steps per second, or why it was skipped (no Python,
/// no `mujoco` module).
pub fn mujoco_corner(reps: usize) -> crate::Result<std::result::Result<BenchResult, String>> {
    let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
    let (script, urdf) = (
        dir.path().join("mujoco_corner.py"),
        dir.path().join("corner.urdf"),
    );
    let io = |e: std::io::Error| crate::Error::usage(format!("bench: {e}"));
    std::fs::write(&script, MUJOCO_SCRIPT).map_err(io)?;
    std::fs::write(&urdf, CORNER_URDF).map_err(io)?;
    let mech = crate::model::urdf::parse(&urdf, CORNER_URDF)?;
    let eq = crate::reduce::equivalent::equivalent(&mech, crate::model::params::G)
        .map_err(crate::Error::usage)?;
    let steps = 10_000;
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&urdf)
        .args(["--spring-rate", &eq.spring_rate_n_per_m.to_string()])
        .args(["--preload", &eq.spring_preload_n.to_string()])
        .args(["--damping", &eq.damper_ns_per_m.to_string()])
        .args(["--tire-load", &eq.tire_load_n.to_string()])
        .args([
            "--steps",
            &steps.to_string(),
            "--reps",
            &reps.max(1).to_string(),
        ])
        .output();
    engine_row("mujoco_corner", steps, out)
}

/// The independent engine's car script, built in (it builds the car from the assembled URDF).
pub(crate) const MUJOCO_CAR_SCRIPT: &str = include_str!("../../tests/reference/mujoco_car.py");

/// MuJoCo stepping the built-in car (the assembled URDF of [`builtin_car`]) through the
/// same 10 s at 1 ms over the same bump, with its recommended integrator (`implicitfast`) and
/// the anti-roll bars and tyres applied by the script's Python callback at every step; run by
/// `python3` in this run: steps per second, or why it was skipped.
pub fn mujoco_full_car(reps: usize) -> crate::Result<std::result::Result<BenchResult, String>> {
    let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
    let (script, urdf) = (
        dir.path().join("mujoco_car.py"),
        dir.path().join("car.urdf"),
    );
    let io = |e: std::io::Error| crate::Error::usage(format!("bench: {e}"));
    let car = builtin_car(true)?;
    let mech = crate::kinematics::car::assemble(&car.spec, &car.front, &car.rear)
        .map_err(crate::Error::usage)?;
    std::fs::write(&script, MUJOCO_CAR_SCRIPT).map_err(io)?;
    std::fs::write(&urdf, crate::model::car::write_urdf(&mech)).map_err(io)?;
    let (steps, dt) = (10_000, 1e-3);
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&urdf)
        .args(["--speed", &CAR_SPEED_MPS.to_string(), "--track", "left"])
        .args(["--height", &CAR_BUMP_M[0].to_string()])
        .args(["--at", &CAR_BUMP_M[1].to_string()])
        .args(["--length", &CAR_BUMP_M[2].to_string()])
        .args(["--duration", &(steps as f64 * dt).to_string()])
        .args(["--dt", &dt.to_string(), "--integrator", "implicitfast"])
        .args(["--gravity", &crate::model::params::G.to_string()])
        .args(["--reps", &reps.max(1).to_string()])
        .output();
    engine_row("mujoco_full_car", steps, out)
}

/// A reference engine's bench row from its script's run of `steps` 1 ms steps (10 s), or why
/// there is none.
fn engine_row(
    name: &str,
    steps: usize,
    out: std::io::Result<std::process::Output>,
) -> crate::Result<std::result::Result<BenchResult, String>> {
    let v = match python_json(out)? {
        Ok(v) => v,
        Err(why) => return Ok(Err(why)),
    };
    let sps = v["steps_per_s"].as_f64().unwrap_or(f64::NAN);
    let run = steps as f64 / sps;
    Ok(Ok(BenchResult {
        name: name.into(),
        steps_per_s: sps,
        run_10s_s: run,
        s_per_sim_s: run / 10.0,
        ratio_to_quarter_car_rk4: f64::NAN,
    }))
}

/// A reference script's JSON, or why there is none (it failed, python3 is missing, or it
/// skipped itself for want of its module).
pub(crate) fn python_json(
    out: std::io::Result<std::process::Output>,
) -> crate::Result<std::result::Result<serde_json::Value, String>> {
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            return Ok(Err(format!(
                "the MuJoCo script failed: {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            )))
        }
        Err(e) => return Ok(Err(format!("python3 cannot be run: {e}"))),
    };
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| crate::Error::usage(format!("bench: the MuJoCo script's output: {e}")))?;
    if let Some(why) = v["skipped"].as_str() {
        return Ok(Err(why.to_string()));
    }
    Ok(Ok(v))
}

/// One design benchmark: wall seconds (best of the repetitions) and the ratio to the
/// baseline measured in the same run, a 41-point kinematics sweep of the same corner.
#[derive(Debug, Clone, Serialize)]
pub struct DesignBench {
    pub name: String,
    pub seconds: f64,
    pub ratio_to_kinematics_sweep: f64,
    /// What the run did (iterations, evaluations, whether it converged).
    pub detail: String,
}

/// The design benchmarks on the built-in corner: the kinematics sweep (baseline), the
/// sensitivity table of every hardpoint coordinate for four curves over ±60 mm (41 points),
/// and a study of eight free coordinates recovering the corner's camber, toe, caster and
/// roll-centre curves (41 points) after six of its hardpoints were moved 3–6 mm.
pub fn design(reps: usize) -> crate::Result<Vec<DesignBench>> {
    use crate::experiment::design::{self as d, Free, Goal, Limits, Problem, Study, Target};
    use crate::kinematics::curves::CurveId;
    use crate::kinematics::linkage::Geometry;
    use crate::kinematics::sensitivity::{curves_at, Coord};
    use crate::model::mechanism::HardpointId as H;
    let path = std::path::PathBuf::from("urdf/quarter_car_double_wishbone.urdf (built in)");
    let mech = crate::model::urdf::parse(&path, CORNER_URDF)?;
    let e = |e: String| crate::Error::usage(format!("bench design: {e}"));
    let g0 = Geometry::from_mechanism(&mech).map_err(e)?;
    let base = best(reps, || {
        std::hint::black_box(crate::experiment::kinematics::sweep(&mech, -0.06, 0.06, 41).ok());
    });
    let curves = [
        CurveId::Camber,
        CurveId::Toe,
        CurveId::Caster,
        CurveId::RollCentreZ,
    ];
    let table = best(reps, || {
        std::hint::black_box(d::sensitivity_table(&g0, &curves, (-0.06, 0.06), 41, 0.0).ok());
    });
    let mut g = g0.clone();
    for (h, dv) in [
        (H::LcaB, [0.0, 0.0, -0.004]),
        (H::LcaU, [0.0, 0.0, 0.005]),
        (H::UcaF, [0.0, 0.0, 0.004]),
        (H::UcaU, [0.0, 0.005, -0.003]),
        (H::TierodC, [0.0, 0.0, 0.006]),
        (H::TierodU, [0.0, 0.0, -0.004]),
    ] {
        if let Some(p) = g.point_mut(h) {
            *p += nalgebra::Vector3::from(dv);
        }
    }
    let grid = crate::kinematics::grid(-0.06, 0.06, 41);
    let want = curves_at(&g0, &grid, 0.0).map_err(e)?;
    let coord = |s: &str| Coord::from_name(s).ok_or_else(|| e(format!("no coordinate {s}")));
    let free = [
        "LCA_B.z",
        "LCA_U.z",
        "UCA_F.z",
        "UCA_U.y",
        "UCA_U.z",
        "TIEROD_C.z",
        "TIEROD_U.z",
        "TIEROD_U.y",
    ]
    .iter()
    .map(|c| {
        Ok(Free {
            coords: vec![coord(c)?],
            scale: vec![1.0],
            lo_mm: -15.0,
            hi_mm: 15.0,
        })
    })
    .collect::<crate::Result<Vec<_>>>()?;
    let targets = curves
        .iter()
        .map(|&c| {
            let i = CurveId::ALL.iter().position(|x| *x == c).unwrap_or(0);
            Target {
                curve: c,
                goal: Goal::Table(
                    grid.iter()
                        .zip(&want)
                        .map(|(t, v)| (t * 1e3, v[i]))
                        .collect(),
                ),
                range_mm: (-60.0, 60.0),
                at_mm: None,
                rack_mm: None,
                weight: 1.0,
                tolerance: if c.is_angle() { 1e-5 } else { 1e-7 },
                label: c.name().into(),
            }
        })
        .collect();
    let study = Study {
        path: "bench".into(),
        urdf: path.clone(),
        travel_m: (-0.06, 0.06),
        points: 41,
        rack_m: 0.0,
        free,
        rates: vec![],
        targets,
        compliance: vec![],
        limits: Limits {
            travel_margin_m: 0.01,
            ball_cone_deg: None,
            lengths: [None; 3],
            boxes: vec![],
        },
        starts: 8,
        seed: 0,
        ga: None,
    };
    let problem = Problem::new(&study, g).map_err(e)?;
    let mut detail = String::new();
    let solve = best(reps, || match d::solve(&problem) {
        Ok(o) => {
            detail = format!(
                "{} start(s), {} iterations, {} evaluations, targets {}",
                o.starts_run,
                o.iterations,
                o.evaluations,
                if o.feasible { "met" } else { "MISSED" }
            )
        }
        Err(x) => detail = format!("failed: {x}"),
    });
    let row = |name: &str, s: f64, detail: String| DesignBench {
        name: name.into(),
        seconds: s,
        ratio_to_kinematics_sweep: s / base,
        detail,
    };
    Ok(vec![
        row(
            "kinematics_sweep_41",
            base,
            "the baseline: 41 travels, motion ratios".into(),
        ),
        row(
            "design_sensitivity_27x4x41",
            table,
            "every hardpoint coordinate, 4 curves, 41 travels".into(),
        ),
        row("design_study_8x4x41", solve, detail),
    ])
}

/// A bushings benchmark: what it times, the seconds (or steps per second) and its ratio.
#[derive(Debug, Clone, Serialize)]
pub struct BushingBench {
    pub name: String,
    /// Wall seconds of a K&C report, or steps per second of a corner.
    pub value: f64,
    pub unit: String,
    /// A corner's steps per second against the rigid corner's at the same level, measured in
    /// turn in this run (0 for the K&C rows).
    pub ratio_to_rigid: f64,
    pub detail: String,
}

/// The bushings' benchmarks: the K&C report of the bushed corner and of the car on bushed
/// corners (the defaults of `wishbone kc`: 33-point sweeps, 9 compliance travels), and the
/// bushed corner's steps per second against the rigid one at the reference level on the 20 mm
/// step, measured in turn (best of `reps`).
pub fn bushings(reps: usize) -> crate::Result<Vec<BushingBench>> {
    use crate::model::params::Accuracy;
    let mut out = Vec::new();
    let corner_path = std::path::PathBuf::from("urdf/quarter_car_bushed.urdf (built in)");
    let corner = crate::model::urdf::parse(&corner_path, BUSHED_CORNER_URDF)?;
    let spec: crate::model::car::CarSpec = toml::from_str(CAR_TOML)
        .map_err(|e| crate::Error::usage(format!("cars/passenger.toml (built in): {e}")))?;
    let car =
        crate::kinematics::car::assemble(&spec, &corner, &corner).map_err(crate::Error::usage)?;
    let set = super::kc::Settings::default();
    for (name, m) in [("kc_corner_bushed", &corner), ("kc_car_bushed", &car)] {
        let mut solves = 0;
        let mut err = None;
        let t = best(reps.min(3), || {
            match super::kc::run(m, crate::model::params::G, &set) {
                Ok(r) => solves = r.solves,
                Err(e) => err = Some(e),
            }
        });
        if let Some(e) = err {
            return Err(crate::Error::usage(format!("bench {name}: {e}")));
        }
        out.push(BushingBench {
            name: name.into(),
            value: t,
            unit: "s".into(),
            ratio_to_rigid: 0.0,
            detail: format!("{solves} equilibria"),
        });
    }
    let rigid = multibody_case(Accuracy::Reference, None, true)?;
    let bushed = corner_case(
        "urdf/quarter_car_bushed.urdf",
        BUSHED_CORNER_URDF,
        Accuracy::Reference,
        None,
        true,
    )?;
    let mut plants = Vec::new();
    for c in [&rigid, &bushed] {
        let p = super::simulate::build_plant(c).map_err(crate::Error::usage)?;
        let road = c.road.bind(p.wheel_sites());
        plants.push((p, road, c.sim.steps(), c.sim.dt_s));
    }
    // In turn, best of each: the ratio of two rates measured side by side.
    let mut times = [f64::INFINITY; 2];
    for _ in 0..reps.clamp(1, 3) {
        for (k, (p, road, n, dt)) in plants.iter_mut().enumerate() {
            let t = Instant::now();
            super::simulate::step_loop(p.as_mut(), road, *dt, *n, &mut [], |_, _, _, _| Ok(()))
                .map_err(|h| crate::Error::usage(format!("bench bushed corner: stopped: {h:?}")))?;
            times[k] = times[k].min(t.elapsed().as_secs_f64());
        }
    }
    let n = rigid.sim.steps() as f64;
    for (name, k) in [
        ("multibody_reference_rigid", 0),
        ("multibody_reference_bushed", 1),
    ] {
        out.push(BushingBench {
            name: name.into(),
            value: n / times[k],
            unit: "steps/s".into(),
            ratio_to_rigid: times[0] / times[k],
            detail: "the reference level on the 20 mm step, 10 s at 1 ms".into(),
        });
    }
    Ok(out)
}

/// Seed 002's scene and corner, built in for the `compare --explain` benchmark.
const SEED002_SCENE: &str = include_str!("../../scenes/seed002_wishbone_bump.toml");
const SEED002_URDF: &str = include_str!("../../urdf/seed002_double_wishbone.urdf");

/// One row of the explain benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct ExplainBench {
    pub name: String,
    /// Wall-clock seconds, best of the repetitions.
    pub seconds: f64,
    /// Against `compare` alone on the same scene in this run.
    pub ratio_to_compare: f64,
}

/// `compare` on seed 002's scene (its four cases, 5 s each, multibody and 2-DOF) and
/// `compare --explain` on it (the ladder's rungs, the multibody at half its step and its
/// identified modes too), wall time best of `reps`.
pub fn explain(reps: usize) -> crate::Result<Vec<ExplainBench>> {
    let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
    let io = |e: std::io::Error| crate::Error::usage(format!("bench explain: {e}"));
    std::fs::create_dir_all(dir.path().join("scenes")).map_err(io)?;
    std::fs::create_dir_all(dir.path().join("urdf")).map_err(io)?;
    let scene = dir.path().join("scenes/seed002_wishbone_bump.toml");
    std::fs::write(&scene, SEED002_SCENE).map_err(io)?;
    std::fs::write(
        dir.path().join("urdf/seed002_double_wishbone.urdf"),
        SEED002_URDF,
    )
    .map_err(io)?;
    let sc = crate::scene::Scene::load(&scene, &[])?;
    let mut err = None;
    let compare = best(reps, || {
        if let Err(e) = super::compare::run(&sc, None) {
            err = Some(e);
        }
    });
    let explain = best(reps, || {
        match super::compare::run(&sc, None).and_then(|cmp| super::explain::corner(&cmp, &sc.cases))
        {
            Ok(l) => {
                std::hint::black_box(l);
            }
            Err(e) => err = Some(e),
        }
    });
    if let Some(e) = err {
        return Err(e);
    }
    Ok(vec![
        ExplainBench {
            name: "compare_seed002".into(),
            seconds: compare,
            ratio_to_compare: 1.0,
        },
        ExplainBench {
            name: "compare_explain_seed002".into(),
            seconds: explain,
            ratio_to_compare: explain / compare,
        },
    ])
}
