"""The environments' per-step core in Rust (``EnvCore``) against the numpy formulas it replaced
(``_PythonStep``: the same plant stepped by ``Simulation.run_watch``), the vectorised form on
the corner and the car, and the handling car's steering and drive actions from Python: a
steering-wheel angle set step by step gives the same yaw rate as the same angles scripted in
the scene (the same plant, the same inputs), and a drive force gives the speed its
impulse."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wishbone
import wishbone.envs  # noqa: F401  (registers the environments)
from wishbone.envs import _PythonStep

CASES = [
    ("wishbone/QuarterCar-v0", {}),
    ("wishbone/QuarterCar-v0", {"normalize_obs": True, "preview_s": (0.05,)}),
    ("wishbone/Corner-v0", {}),
    ("wishbone/Car-v0", {}),
    ("wishbone/Car-v0", {"handling": True}),
    ("wishbone/Car-v0", {"handling": True, "drive": True, "normalize_obs": True}),
]


@pytest.mark.parametrize("env_id, kw", CASES)
def test_the_core_is_the_numpy_formulas(env_id, kw):
    """Observation, reward, termination and truncation of every agent step from the Rust core
    equal the numpy reference on its own copy of the plant (same scene, same road seed, same
    actions): observations to 1e-12 of their bound, rewards to 1e-12 relative."""
    env = gym.make(env_id, duration_s=0.15, **kw).unwrapped
    obs, _ = env.reset(seed=5)
    ref = _PythonStep(env)
    assert np.array_equal(obs, ref.reset(env._last_road_seed))
    rng = np.random.default_rng(3)
    steps = 0
    for a in rng.uniform(-1.2, 1.2, size=(env.episode_steps, env.action_space.shape[0])):
        o, r, te, tr, _ = env.step(a)
        ro, rr, rte, rtr, _ = ref.step(a)
        assert np.allclose(o, ro, rtol=0.0, atol=1e-12 * np.max(env.observation_space.high))
        assert r == pytest.approx(rr, rel=1e-12) and r < 0.0
        assert (te, tr) == (rte, rtr)
        steps += 1
        if te or tr:
            break
    assert steps == env.episode_steps and tr
    env.close()


@pytest.mark.parametrize("kw", [{}, {"handling": True}, {"handling": True, "drive": True}])
def test_the_handling_car_passes_gymnasiums_checker_without_a_warning(kw):
    """The car with steering (and drive) actions: Gymnasium's checker with every warning an
    error, on the environment and on the ``gym.make`` form; the action is the four actuators,
    the steering and the drive, each in [-1, 1]; the observation adds the handling signals."""
    env = gym.make("wishbone/Car-v0", duration_s=0.1, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version")
        check_env(env, skip_render_check=True)
    n = 4 + int(kw.get("handling", False)) + int(kw.get("drive", False))
    assert env.action_space.shape == (n,)
    names = env.unwrapped.observation_names
    if kw:
        for name in ("yaw_rate_radps", "lat_accel_mps2", "sideslip_rad", "speed_mps", "lane_error_m",
                     "heading_error_rad"):
            assert name in names
    env.close()


@pytest.mark.parametrize("env_id, n, kw", [("wishbone/Corner-v0", 3, {}), ("wishbone/Car-v0", 2, {}),
                                          ("wishbone/Car-v0", 2, {"handling": True})])
def test_the_vector_form_of_the_corner_and_the_car_is_the_single_environment(env_id, n, kw):
    """Copy i of the vectorised corner or car on seed s is the single environment on seed
    s + i, step for step, through its truncation and the autoreset step after it."""
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", duration_s=0.05, **kw)
    single = gym.make(env_id, duration_s=0.05, **kw).unwrapped
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1.0, 1.0, size=(5, n) + single.action_space.shape)
    vo, _ = venv.reset(seed=20)
    out = [venv.step(a) for a in actions]
    for i in range(n):
        so, _ = single.reset(seed=20 + i)
        assert np.array_equal(vo[i], so)
        for k in range(5):
            o, r, te, tr, _ = single.step(actions[k, i])
            assert np.array_equal(out[k][0][i], o) and out[k][1][i] == r
            assert out[k][2][i] == te and out[k][3][i] == tr
    assert out[4][3].all()
    o, r, te, tr, _ = venv.step(actions[0])
    assert np.all(r == 0.0) and not te.any() and not tr.any()
    venv.close()
    single.close()


def test_the_vector_form_on_two_threads_is_the_same():
    """``num_threads=2`` spreads the copies over two threads: the same observations, rewards,
    terminations and truncations as one thread, bit for bit, through an autoreset."""
    runs = []
    for threads in (1, 2):
        venv = gym.make_vec("wishbone/QuarterCar-v0", num_envs=7, vectorization_mode="vector_entry_point",
                            duration_s=0.1, num_threads=threads)
        assert venv.unwrapped._core.threads == threads
        rng = np.random.default_rng(4)
        out = [venv.reset(seed=3)[0]]
        for _ in range(15):
            o, r, te, tr, _ = venv.step(rng.uniform(-1, 1, size=(7, 1)))
            out += [o, r, te, tr]
        runs.append(out)
        venv.close()
    assert all(np.array_equal(x, y) for x, y in zip(*runs))
    with pytest.raises(wishbone.WishboneError, match="num_threads"):
        gym.make_vec("wishbone/QuarterCar-v0", num_envs=2, vectorization_mode="vector_entry_point", num_threads=0)


def _handling_scene(tmp_path, steering=""):
    """A handling car on the level road at 80 km/h for 0.6 s, with ``steering`` (a TOML
    ``[steering]`` table) or none."""
    car, tir = wishbone._wishbone.builtin_handling_files()
    corner, _ = wishbone._wishbone.builtin_files()
    for sub, name, text in (("cars", "passenger_handling.toml", car), ("tires", "205_60R15_mf61.tir", tir),
                            ("urdf", "quarter_car_double_wishbone.urdf", corner)):
        (tmp_path / sub).mkdir(exist_ok=True)
        (tmp_path / sub / name).write_text(text)
    scene = tmp_path / ("scripted.toml" if steering else "free.toml")
    scene.write_text(
        'name = "steer"\n[model]\ntype = "car"\ncar = "cars/passenger_handling.toml"\n'
        "[sim]\nduration_s = 0.6\ndt_s = 0.001\n[speed]\nspeed_kmh = 80\n" + steering + '[[case]]\nname = "a"\n'
    )
    return scene


def test_a_steering_angle_set_from_python_is_the_same_angle_scripted(tmp_path):
    """The strong test of the steering input: a random sequence of steering-wheel angles,
    each held over 50 ms, set from Python before the steps it holds for, against the same
    angles in the scene (a table whose changes fall between two steps, so that each step's
    end sees the angle held, as the input's zero-order hold): the same plant under the same
    inputs, so the yaw rate (and every other signal) agrees to 1e-9 at every step. The
    steering turns the car (a yaw rate beyond 0.05 rad/s), and a car without it does not."""
    dt, hold, n = 0.001, 50, 600
    rng = np.random.default_rng(7)
    angles_deg = np.round(rng.uniform(-30.0, 30.0, size=n // hold), 3)
    angles_deg[0] = 0.0
    times, table = [0.0], [0.0]
    for j in range(1, n // hold):
        t = j * hold * dt  # the step from t holds angle j at its end, t + dt
        times += [t + 0.2 * dt, t + 0.8 * dt]
        table += [float(angles_deg[j - 1]), float(angles_deg[j])]
    times.append(10.0)
    table.append(float(angles_deg[-1]))
    steering = ('[steering]\ntype = "table"\ntimes_s = [' + ", ".join(repr(t) for t in times) + "]\n"
                "angles_deg = [" + ", ".join(repr(a) for a in table) + "]\n")
    scripted = wishbone.Simulation(_handling_scene(tmp_path, steering))
    free = wishbone.Simulation(_handling_scene(tmp_path))
    still = wishbone.Simulation(_handling_scene(tmp_path))
    i = free.names.index("yaw_rate_radps")
    zero = np.zeros(4)
    worst, peak, peak_still = 0.0, 0.0, 0.0
    for k in range(n):
        if k % hold == 0:
            # Held from the step that ends at (k + 1)·dt on: the table's angle j from t - 0.2 dt.
            free.set_driver(steer_rad=math.radians(float(angles_deg[k // hold])))
        scripted.step(zero)
        free.step(zero)
        still.step(zero)
        worst = max(worst, float(np.max(np.abs(free.values - scripted.values))))
        peak = max(peak, abs(free.values[i]))
        peak_still = max(peak_still, abs(still.values[i]))
    assert worst <= 1e-9, worst
    assert peak > 0.05 and peak_still < 1e-3, (peak, peak_still)
    # Reset gives the steering back to the scene (straight ahead).
    free.reset()
    free.run(100, zero)
    assert abs(free["yaw_rate_radps"]) < 1e-3


def test_a_steer_step_from_the_environment_is_the_scripted_step(tmp_path):
    """Car-v0 with handling: steering action 1 from the 20th agent step on (max_steer_rad
    27°) against the environment's own scene with that step scripted: the yaw rate agrees to
    1e-9 at every agent step, and rises beyond 0.05 rad/s."""
    env = gym.make("wishbone/Car-v0", handling=True, duration_s=0.5, max_steer_rad=math.radians(27.0),
                   w_lane=0.0).unwrapped
    env.reset(seed=0)
    text = open(env._scene).read()
    t = 20 * env.decimation * 0.001
    scripted_scene = tmp_path / "scene.toml"
    scripted_scene.write_text(text.replace("[[case]]", '[steering]\ntype = "table"\n'
                                           f"times_s = [0.0, {t + 0.0002!r}, {t + 0.0008!r}, 10.0]\n"
                                           "angles_deg = [0.0, 0.0, 27.0, 27.0]\n[[case]]"))
    # The environment's files beside it (the car, the tyre, the corner).
    import shutil
    for sub in ("cars", "tires", "urdf"):
        shutil.copytree(f"{env._dir.name}/{sub}", tmp_path / sub)
    sim = wishbone.Simulation(scripted_scene, overrides=[f"road.seed={env._last_road_seed}"])
    i = sim.names.index("yaw_rate_radps")
    worst, peak = 0.0, 0.0
    for k in range(env.episode_steps):
        a = np.zeros(5)
        a[4] = 1.0 if k >= 20 else 0.0
        env.step(a)
        sim.run(env.decimation, np.zeros(4))
        worst = max(worst, abs(env._sim["yaw_rate_radps"] - sim.values[i]))
        peak = max(peak, abs(sim.values[i]))
    assert worst <= 1e-9 and peak > 0.05, (worst, peak)
    env.close()


def test_the_drive_force_pushes_the_car_and_the_brake_slows_it(tmp_path):
    """A drive force from Python in place of the speed controller: 3000 N for 0.3 s gains the
    speed F·t/m within 15 % (the wheels' spin and the tyres' slip take a little), 3000 N of
    brake loses as much; without a drive input the speed controller holds the set speed."""
    scene = _handling_scene(tmp_path)
    m = wishbone.assemble(tmp_path / "cars/passenger_handling.toml")["mass_kg"]
    dv = {}
    for f in (3000.0, -3000.0, None):
        sim = wishbone.Simulation(scene)
        v0 = sim["speed_mps"]
        sim.set_driver(drive_n=f)
        sim.run(300, np.zeros(4))
        dv[f] = sim["speed_mps"] - v0
        if f is not None:
            assert sim["drive_force_n"] == f
    expect = 3000.0 * 0.3 / m
    assert 0.85 * expect < dv[3000.0] <= 1.0 * expect, (dv, expect)
    assert -1.0 * expect <= dv[-3000.0] < -0.85 * expect, (dv, expect)
    assert abs(dv[None]) < 0.05 * expect


def test_bad_driver_inputs_are_refused_in_one_line(tmp_path, root):
    """A NaN steering angle or drive force, a steering input on a plant without tyres in the
    road's plane, a NaN steering action: each one WishboneError, no step taken."""
    sim = wishbone.Simulation(_handling_scene(tmp_path))
    for kw in ({"steer_rad": float("nan")}, {"drive_n": float("inf")}):
        with pytest.raises(wishbone.WishboneError, match="not finite") as e:
            sim.set_driver(**kw)
        assert "\n" not in str(e.value)
    assert sim.time == 0.0
    quarter = wishbone.Simulation(root / "scenes/default.toml")
    with pytest.raises(wishbone.WishboneError, match="takes no steering"):
        quarter.set_driver(steer_rad=0.1)
    env = gym.make("wishbone/Car-v0", handling=True, duration_s=0.1).unwrapped
    env.reset(seed=1)
    with pytest.raises(wishbone.WishboneError, match="action"):
        env.step(np.array([0.0, 0.0, 0.0, 0.0, np.nan]))
    with pytest.raises(wishbone.WishboneError, match="action"):
        env.step(np.zeros(4))
    assert env._sim.time == 0.0
    with pytest.raises(wishbone.WishboneError, match="handling"):
        gym.make("wishbone/Corner-v0", handling=True)
    with pytest.raises(wishbone.WishboneError, match="drive"):
        gym.make("wishbone/Car-v0", drive=True)
    env.close()
