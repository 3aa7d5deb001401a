//! Work and precision of the whole car (cars/passenger.toml, built in, in rapier) against
//! MuJoCo's on the same assembled URDF, stepping natively in its own loop
//! (`tests/reference/mujoco_car_posts.py`: the tyres vertical tendon spring-dampers to mocap
//! posts, the anti-roll bars fixed tendons over the arms' hinges linearised at design). The
//! input: the posts under the left wheels jump 20 mm at t = 1 s together (heave, roll and
//! pitch). Signals: heave, front-left suspension travel and the four tyre forces; the
//! equal-error comparison is on the largest of the heave's and the four tyre forces' errors.
//! Otherwise the corner's study ([`super::work_precision::study`]).

use super::bench;
use super::work_precision::{self as wp, Mujoco, Report, Run, Settings, Spec};
use crate::road::{Mode, Road, Shape, Track};

/// The signals compared, in this order everywhere (our car plant's names).
pub const SIGNALS: [&str; 6] = [
    "heave_m",
    "fl_susp_defl_m",
    "fl_tire_force_n",
    "fr_tire_force_n",
    "rl_tire_force_n",
    "rr_tire_force_n",
];
/// The signals whose largest error is the equal-error comparison's: heave and the tyre forces.
pub const COMPARED: [usize; 5] = [0, 2, 3, 4, 5];
/// The jump of the left posts, m, and its time, s.
const JUMP_M: f64 = 0.02;
const JUMP_S: f64 = 1.0;

/// The car's default settings: our car at its one accuracy (the default) at 4 … 0.25 ms, its
/// converged answer at 1/64 ms (checked at 1/128 ms); MuJoCo's steps as the corner's.
pub fn settings() -> Settings {
    Settings {
        ours_dt_s: vec![4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4],
        ..Settings::default()
    }
}

/// Our car at step `dt`: the trajectory and (with `reps` > 0) the cost of stepping alone.
fn ours(dt: f64, set: &Settings, reps: usize) -> crate::Result<Run> {
    let mut c = bench::multibody_car_case(true)?;
    c.road = Road::with_track(
        Mode::Time,
        Shape::Step {
            height: JUMP_M,
            at: JUMP_S,
            rise: 0.0,
        },
        Track::Left,
    );
    wp::ours_case(c, SIGNALS.as_slice(), dt, set, reps)
}

/// MuJoCo on the built-in car's assembled URDF through the built-in scripts.
fn mujoco() -> crate::Result<std::result::Result<Mujoco, String>> {
    if let Err(why) = wp::mujoco_available() {
        return Ok(Err(why));
    }
    let dir = tempfile::tempdir().map_err(|e| crate::Error::usage(e.to_string()))?;
    let io = |e: std::io::Error| crate::Error::usage(format!("work-precision: {e}"));
    let car = bench::builtin_car(true)?;
    let mech = crate::kinematics::car::assemble(&car.spec, &car.front, &car.rear)
        .map_err(crate::Error::usage)?;
    let (script, urdf) = (
        dir.path().join("mujoco_car_posts.py"),
        dir.path().join("car.urdf"),
    );
    std::fs::write(&script, MUJOCO_CAR_POSTS_SCRIPT).map_err(io)?;
    // The posts' script builds on mujoco_car.py's tree beside it.
    std::fs::write(dir.path().join("mujoco_car.py"), bench::MUJOCO_CAR_SCRIPT).map_err(io)?;
    std::fs::write(&urdf, crate::model::car::write_urdf(&mech)).map_err(io)?;
    let args = vec![
        script.display().to_string(),
        urdf.display().to_string(),
        "--height".into(),
        JUMP_M.to_string(),
        "--at".into(),
        JUMP_S.to_string(),
        "--track".into(),
        "left".into(),
        "--gravity".into(),
        crate::model::params::G.to_string(),
    ];
    Ok(Ok(Mujoco {
        dir,
        args,
        signals: SIGNALS.len(),
    }))
}

/// The native MuJoCo car script, built in.
const MUJOCO_CAR_POSTS_SCRIPT: &str = include_str!("../../tests/reference/mujoco_car_posts.py");

/// Run the car's study; `progress` hears each run as it starts.
pub fn run(set: &Settings, progress: impl FnMut(&str)) -> crate::Result<Report> {
    let spec = Spec {
        case: "cars/passenger.toml (built in, reduced coordinates), 20 mm jump of the left posts at 1 s"
            .into(),
        title: "the car, 20 mm jump under the left wheels".into(),
        signals: SIGNALS.as_slice(),
        compared: COMPARED.to_vec(),
        compared_in_words: "worst (heave, tyre forces)".into(),
        ours_methods: vec!["default"],
        ours: &|_, dt, reps| ours(dt, set, reps),
        mujoco: &mujoco,
    };
    wp::study(set, &spec, progress)
}
