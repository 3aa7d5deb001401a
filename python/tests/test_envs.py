"""The Gymnasium environments: Gymnasium's own checker with its warnings as errors, the
stated spaces (actions in [-1, 1], finite observation bounds), reward, termination and
truncation at the scene's end, the vectorised form's bound on copies, and random roads by
seed."""

import time
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wishbone
import wishbone.envs  # noqa: F401  (registers the environments)

IDS = ["wishbone/QuarterCar-v0", "wishbone/Corner-v0", "wishbone/Car-v0"]


@pytest.mark.parametrize("normalize_obs", [False, True])
@pytest.mark.parametrize("env_id", IDS)
def test_the_environment_passes_gymnasiums_checker_without_a_warning(env_id, normalize_obs):
    """Gymnasium's checker, every warning an error (the action box in newtons and the
    unbounded observation box warned on all three): on the environment itself, and on the
    ``gym.make`` form (its passive checker too), less the one notice that it is wrapped."""
    env = gym.make(env_id, duration_s=0.2, normalize_obs=normalize_obs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*is different from the unwrapped version")
        check_env(env, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wrapped = gym.make(env_id, duration_s=0.2, normalize_obs=normalize_obs)
        wrapped.reset(seed=3)
        wrapped.step(wrapped.action_space.sample())
        wrapped.close()
    u = env.unwrapped
    n_act = 4 if env_id == "wishbone/Car-v0" else 1
    assert env.action_space.shape == (n_act,)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    assert env.observation_space.shape == (len(u.observation_names),)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    env.close()


def test_actions_are_fractions_of_the_actuator_limit_and_observations_stay_in_bounds():
    """Action a applies a · max_force_n N (clipped to ±1); the observation space is ±10 of each
    quantity's stated scale, every observation of an episode inside it, and the normalised
    form is the physical one over the scales."""
    env = gym.make("wishbone/QuarterCar-v0", duration_s=0.3, max_force_n=1500.0).unwrapped
    norm = gym.make("wishbone/QuarterCar-v0", duration_s=0.3, max_force_n=1500.0, normalize_obs=True).unwrapped
    names = env.observation_names
    scales = dict(zip(names, env.observation_scales))
    assert scales["body_az_mps2"] == 9.81 and scales["body_vz_mps"] == 1.0
    assert scales["susp_defl_m"] == env.travel_limit_m
    static = env._sim["tire_force_n"]
    assert static > 1000.0 and scales["tire_force_change_n"] == static
    assert np.array_equal(env.observation_space.high, 10.0 * env.observation_scales)
    assert np.array_equal(norm.observation_space.high, np.full(len(names), 10.0))
    o, _ = env.reset(seed=4)
    on, _ = norm.reset(seed=4)
    rng = np.random.default_rng(1)
    for a in rng.uniform(-1.3, 1.3, size=(30, 1)):
        o, _, term, trunc, _ = env.step(a)
        on, *_ = norm.step(a)
        assert env._sim.forces[0] == float(np.clip(a[0], -1, 1)) * 1500.0
        assert o in env.observation_space and on in norm.observation_space
        assert np.allclose(on, o / env.observation_scales, rtol=1e-12, atol=0.0)
        if term or trunc:
            break
    # An action of the wrong shape or not a number is refused in one line before any step,
    # in the vectorised form too (a NaN there read as a copy's divergence, reward -100).
    for bad in ([0.0, 0.0], [np.nan], "x"):
        with pytest.raises(wishbone.WishboneError, match="action"):
            env.step(bad)
    venv = gym.make_vec("wishbone/QuarterCar-v0", num_envs=2, vectorization_mode="vector_entry_point", duration_s=0.3)
    venv.reset(seed=1)
    t = venv.unwrapped._core.time(0)
    for bad in (np.zeros((3, 1)), np.array([[0.0], [np.nan]]), [["a"], ["b"]]):
        with pytest.raises(wishbone.WishboneError, match="action"):
            venv.step(bad)
    assert venv.unwrapped._core.time(0) == t
    venv.close()
    # A diverged or wild state is clipped into the bounds, NaN to 0.
    wild = np.array([[np.nan, np.inf, -np.inf, 1e9, -1e9]])
    L = env._layout
    clipped = L.finish(wild)
    assert np.all(np.isfinite(clipped)) and np.all(np.abs(clipped) <= L.high)
    assert clipped[0, 0] == 0.0 and clipped[0, 1] == L.high[1] and clipped[0, 4] == -L.high[4]


@pytest.mark.parametrize("decimation", [10, 7])
def test_truncation_is_the_scenes_end(decimation):
    """An episode ends where the scene's run does (0.1 s: 100 plant steps), its last agent step
    taking the plant steps left when the decimation does not divide them; a step after it
    raises as the simulation past its end does. The vectorised form agrees."""
    env = gym.make("wishbone/QuarterCar-v0", duration_s=0.1, decimation=decimation).unwrapped
    assert env.episode_steps == -(-100 // decimation)
    env.reset(seed=2)
    steps, trunc, info = 0, False, {}
    while not trunc:
        _, _, term, trunc, info = env.step(np.array([0.0]))
        steps += 1
        assert not term and steps <= env.episode_steps
    assert steps == env.episode_steps and info["time_s"] == pytest.approx(env._sim.duration)
    assert env._sim.steps_left == 0
    with pytest.raises(wishbone.WishboneError, match="go past the run's end"):
        env.step(np.array([0.0]))
    env.reset(seed=2)
    assert env._sim.steps_left == 100
    venv = gym.make_vec(
        "wishbone/QuarterCar-v0", num_envs=3, vectorization_mode="vector_entry_point", duration_s=0.1, decimation=decimation
    )
    venv.reset(seed=2)
    truncs = [venv.step(np.zeros((3, 1)))[3] for _ in range(env.episode_steps)]
    assert truncs[-1].all() and not np.any(truncs[:-1])
    assert all(venv.unwrapped._core.time(i) == pytest.approx(0.1) for i in range(3))
    venv.close()


@pytest.mark.parametrize("num_envs", [10**9, 10**30, 4097, 0, -1, 2.5, True, "8"])
def test_the_number_of_copies_is_bounded_before_anything_is_built(num_envs):
    """``make_vec(num_envs=10**9)`` allocated for ever (issue 36): every count outside 1 …
    MAX_ENVS is refused in one line before a copy is built."""
    t0 = time.perf_counter()
    with pytest.raises(wishbone.WishboneError, match="num_envs") as e:
        gym.make_vec("wishbone/QuarterCar-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    assert time.perf_counter() - t0 < 1.0
    assert "\n" not in str(e.value)
    with pytest.raises(wishbone.WishboneError, match="from 1 to 256"):
        gym.make_vec("wishbone/Car-v0", num_envs=257, vectorization_mode="vector_entry_point")


def test_a_seed_is_a_road():
    env = gym.make("wishbone/QuarterCar-v0", duration_s=1.0, preview_s=(0.05, 0.1)).unwrapped
    assert env.observation_names[-2:] == ["road_ahead_0.05s_wheel0_m", "road_ahead_0.1s_wheel0_m"]

    def rollout(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(20):
            obs, r, term, trunc, _ = env.step(np.array([0.0]))
            out.append(obs)
        return np.array(out)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    # The preview is the road the wheel meets later: 0.1 s ahead now is under the wheel then.
    names = env.observation_names
    i_ahead = names.index("road_ahead_0.1s_wheel0_m")
    env.reset(seed=7)
    ahead = env._obs(env._sim.values)[i_ahead]
    for _ in range(10):  # 10 agent steps of 10 ms
        env.step(np.array([0.0]))
    assert env._sim.road_ahead(0.0)[0] == pytest.approx(ahead, abs=1e-12)


def test_reward_and_termination():
    env = gym.make("wishbone/Corner-v0", duration_s=0.5, w_travel=0.0, w_tyre=0.0, w_effort=0.0).unwrapped
    env.reset(seed=1)
    # Comfort alone: the reward is minus the mean square body acceleration over the agent step.
    obs, r, term, trunc, info = env.step(np.array([0.0]))
    assert r < 0 and not term
    assert r == pytest.approx(-np.mean(np.square(_replay_az(env, 1))), rel=1e-12)
    # Truncation at the duration (0.5 s at 10 ms per agent step).
    steps = 1
    while not (term or trunc):
        obs, r, term, trunc, info = env.step(np.array([0.0]))
        steps += 1
    assert trunc and not term and steps == 50 and info["time_s"] == pytest.approx(0.5)
    # A hard pull beyond what the travel allows ends the episode on the travel limit.
    env = gym.make("wishbone/QuarterCar-v0", travel_limit_m=0.02, max_force_n=5000.0).unwrapped
    env.reset(seed=1)
    term = False
    for _ in range(100):
        obs, r, term, trunc, info = env.step(np.array([1.0]))
        if term:
            break
    assert term
    assert np.max(np.abs(obs[[env.observation_names.index("susp_defl_m")]])) > 0.02


def _replay_az(env, agent_steps):
    """The body accelerations of the last agent steps, re-run from the same seed."""
    sim = wishbone.Simulation(env._scene, overrides=[f"road.seed={env._last_road_seed}"])
    i = sim.names.index("body_az_mps2")
    out = []
    for _ in range(agent_steps * env.decimation):
        sim.step([0.0])
        out.append(sim.values[i])
    return out


def test_the_vector_form_is_the_single_environment_in_one_call():
    """Copy i of the vectorised 2-DOF on seed s is the single environment on seed s + i, step
    for step (observation and reward equal), and next-step autoreset after truncation."""
    n = 8
    venv = gym.make_vec("wishbone/QuarterCar-v0", num_envs=n, vectorization_mode="vector_entry_point", duration_s=0.2)
    assert venv.observation_space.shape[0] == n and venv.action_space.shape == (n, 1)
    single = gym.make("wishbone/QuarterCar-v0", duration_s=0.2).unwrapped
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.25, 0.25, size=(20, n, 1))
    vo, _ = venv.reset(seed=10)
    for i in (0, 3, 7):
        so, _ = single.reset(seed=10 + i)
        assert np.array_equal(vo[i], so)
    vobs, vrew, vtrunc = [], [], []
    for a in actions:
        o, r, te, tr, _ = venv.step(a)
        vobs.append(o)
        vrew.append(r)
        vtrunc.append(tr)
        assert not te.any()
    for i in (0, 3, 7):
        single.reset(seed=10 + i)
        for k in range(20):
            o, r, te, tr, _ = single.step(actions[k, i])
            assert np.array_equal(vobs[k][i], o) and vrew[k][i] == r and vtrunc[k][i] == tr
            if tr:
                break
    # 0.2 s at 10 ms per agent step: truncated at the 20th step.
    assert vtrunc[19].all() and not np.any(vtrunc[:19])
    o, r, te, tr, _ = venv.step(actions[0])  # the autoreset step: reward 0, a fresh start
    assert np.all(r == 0.0) and not te.any() and not tr.any()
    # The fresh start is a reset's observation: at rest, the tyre at its static load.
    i_defl = venv.unwrapped.observation_names.index("susp_defl_m")
    i_tyre = venv.unwrapped.observation_names.index("tire_force_change_n")
    assert np.all(o[:, i_defl] == 0.0) and np.all(o[:, i_tyre] == 0.0)
    venv.close()
