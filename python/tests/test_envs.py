"""The Gymnasium environments: Gymnasium's own checker, the stated spaces, reward and
termination, and random roads by seed."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wishbone
import wishbone.envs  # noqa: F401  (registers the environments)

IDS = ["wishbone/QuarterCar-v0", "wishbone/Corner-v0", "wishbone/Car-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_the_environment_passes_gymnasiums_checker(env_id):
    env = gym.make(env_id, duration_s=1.0)
    check_env(env.unwrapped, skip_render_check=True)
    u = env.unwrapped
    n_act = 4 if env_id == "wishbone/Car-v0" else 1
    assert env.action_space.shape == (n_act,)
    assert np.all(env.action_space.high == u.max_force_n)
    assert env.observation_space.shape == (len(u.observation_names),)
    env.close()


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
        obs, r, term, trunc, info = env.step(np.array([5000.0]))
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
    actions = rng.uniform(-500, 500, size=(20, n, 1))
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
