"""Gymnasium environments: active suspension control on Wishbone's plants.

Registered on import (``import wishbone.envs``) and through Gymnasium's plug-in entry point:

- ``wishbone/QuarterCar-v0``: the 2-DOF quarter car (the passenger preset), one actuator;
- ``wishbone/Corner-v0``: the 3D multibody double-wishbone corner in rapier (the fast level),
  one actuator between chassis and lower arm;
- ``wishbone/Car-v0``: the whole multibody car, four actuators (one per corner).

Each drives over a random ISO 8608 road (class ``road_class``, default C) at ``speed_kmh``
(default 60), a new realisation per ``reset(seed=…)``; an episode lasts ``duration_s``
(default 5 s) at the plant's 1 ms step, every ``decimation``-th step seen by the agent (the
action held in between).

**Observation** (``float64``): for each corner what the plant reports of the body's vertical
acceleration (m/s²) and velocity (m/s), the wheel's vertical velocity (m/s), the suspension
deflection (m, body minus wheel from static) and the tyre force's change from static (N); for
the car also its vertical acceleration at the centre of gravity, pitch and roll (rad) and their
rates (rad/s); with ``preview_s``, the road height under each wheel at those times ahead (m).
``observation_names`` lists them.

**Action**: the actuator forces, N, each in ``[-max_force_n, max_force_n]`` (positive
extends).

**Reward** per agent step, the negative of a weighted sum (weights ``w_comfort``, ``w_travel``,
``w_tyre``, ``w_effort``, defaults 1, 1, 1, 0.01): the mean square body acceleration
(m²/s⁴, each corner's body, or the car's at its centre of gravity; ISO 2631 weighting needs
a filter of the whole history, so the unweighted acceleration stands in for comfort), the mean square deflection over ``travel_limit_m``², the
mean square tyre-load change over the static load², and the mean square force over
``max_force_n``².

**Termination**: a deflection beyond ``travel_limit_m`` (default 0.08 m) or a diverged plant
(reward −100 for that step); **truncation** at ``duration_s``.
"""

from __future__ import annotations

import os
import tempfile
from typing import Optional, Sequence

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover
    raise ImportError("wishbone.envs needs gymnasium: pip install gymnasium") from e

from . import DivergedError, Simulation, _wishbone

_MODELS = ("quarter_car", "corner", "car")


def _scene_text(model: str, folder: str, road_class: str, speed_kmh: float, duration_s: float) -> str:
    corner, car = _wishbone.builtin_files()
    urdf_dir = os.path.join(folder, "urdf")
    os.makedirs(urdf_dir, exist_ok=True)
    os.makedirs(os.path.join(folder, "cars"), exist_ok=True)
    with open(os.path.join(urdf_dir, "quarter_car_double_wishbone.urdf"), "w") as f:
        f.write(corner)
    with open(os.path.join(folder, "cars", "passenger.toml"), "w") as f:
        f.write(car)
    if model == "quarter_car":
        m = '[model]\ntype = "quarter_car"\npreset = "passenger"\n'
    elif model == "corner":
        m = '[model]\ntype = "multibody"\nurdf = "urdf/quarter_car_double_wishbone.urdf"\naccuracy = "fast"\n'
    else:
        m = '[model]\ntype = "car"\ncar = "cars/passenger.toml"\n'
    return (
        f'name = "gym_{model}"\n{m}'
        f"[sim]\nduration_s = {float(duration_s)}\ndt_s = 0.001\n"
        f'[road]\ntype = "iso8608"\nclass = "{road_class}"\nspeed_kmh = {float(speed_kmh)}\nseed = 1\n'
        '[[case]]\nname = "agent"\n'
    )


class _Layout:
    """What an environment observes and scores, found from the plant's signal names. Every
    method takes one copy's arrays or a batch of them (copies along the first axis)."""

    def __init__(self, names, n_wheels, preview_s, weights, travel_limit_m, max_force_n):
        self.corners = [n[: -len("susp_defl_m")] for n in names if n.endswith("susp_defl_m")]
        if not self.corners:
            raise ValueError("the plant reports no suspension deflection")
        # Per corner, what the plant reports of these; then the body's own motion (a car).
        per_corner = ("body_az_mps2", "body_vz_mps", "wheel_vz_mps", "susp_defl_m", "tire_force_n")
        body = ("cg_az_mps2", "pitch_rad", "roll_rad", "pitch_rate_radps", "roll_rate_radps")
        self.obs_idx, self.names = [], []
        for p in self.corners:
            for sfx in per_corner:
                if p + sfx in names:
                    self.obs_idx.append(names.index(p + sfx))
                    self.names.append(p + sfx.replace("tire_force_n", "tire_force_change_n"))
        for n in body:
            if n in names:
                self.obs_idx.append(names.index(n))
                self.names.append(n)
        self.defl = [names.index(p + "susp_defl_m") for p in self.corners]
        self.tyre = [names.index(p + "tire_force_n") for p in self.corners]
        # Comfort: each corner's body acceleration, or the car's at its centre of gravity.
        self.az = [names.index(p + "body_az_mps2") for p in self.corners if p + "body_az_mps2" in names]
        if not self.az:
            self.az = [names.index("cg_az_mps2")]
        self.tyre_pos = [self.obs_idx.index(i) for i in self.tyre]
        self.watch = self.az + self.defl + self.tyre
        self.preview_s = [float(p) for p in preview_s]
        for t in self.preview_s:
            self.names += [f"road_ahead_{t:g}s_wheel{w}_m" for w in range(n_wheels)]
        self.weights = weights
        self.travel_limit_m = travel_limit_m
        self.max_force_n = max_force_n

    def static_tyre(self, values):
        """The tyre loads the changes are taken from (at least 1 N)."""
        return np.maximum(values[..., self.tyre], 1.0)

    def offsets(self, static_tyre):
        """The watched signals' offsets: 0 for accelerations and deflections, static loads."""
        zeros = np.zeros(static_tyre.shape[:-1] + (len(self.az) + len(self.defl),))
        return np.concatenate([zeros, static_tyre], axis=-1)

    def obs(self, values, static_tyre, ahead):
        """``values`` the plant's signals, ``ahead(t)`` the road under each wheel t s ahead."""
        o = values[..., self.obs_idx]
        o[..., self.tyre_pos] -= static_tyre
        return np.concatenate([o] + [ahead(t) for t in self.preview_s], axis=-1).astype(np.float64)

    def cost(self, ms, u, static_tyre):
        """The weighted cost of one agent step from the watched mean squares ``ms``."""
        wc, wt, wy, we = self.weights
        na, nd = len(self.az), len(self.defl)
        return (
            wc * np.mean(ms[..., :na], axis=-1)
            + wt * np.mean(ms[..., na : na + nd], axis=-1) / self.travel_limit_m**2
            + wy * np.mean(ms[..., na + nd :] / static_tyre**2, axis=-1)
            + we * np.mean((u / self.max_force_n) ** 2, axis=-1)
        )

    def over(self, values):
        """Whether a deflection is beyond the travel limit."""
        return np.any(np.abs(values[..., self.defl]) > self.travel_limit_m, axis=-1)


def _scene_for(env, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene=None):
    """Check the settings every environment shares, keep them on ``env`` and write its scene
    (with the built-in corner and car) into a temporary folder, unless ``scene`` is given."""
    if model not in _MODELS:
        raise ValueError(f"model '{model}': expected one of {', '.join(_MODELS)}")
    if decimation < 1 or max_force_n <= 0 or travel_limit_m <= 0 or duration_s <= 0:
        raise ValueError("decimation ≥ 1, max_force_n, travel_limit_m and duration_s > 0")
    env.model = model
    env.decimation = int(decimation)
    env.max_force_n = float(max_force_n)
    env.travel_limit_m = float(travel_limit_m)
    env._dir = tempfile.TemporaryDirectory(prefix="wishbone-gym-")
    if scene is None:
        scene = os.path.join(env._dir.name, "scene.toml")
        with open(scene, "w") as f:
            f.write(_scene_text(model, env._dir.name, road_class, speed_kmh, duration_s))
    env._scene = scene
    return scene


class SuspensionEnv(gym.Env):
    """Active suspension on a Wishbone plant (see the module's documentation)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        model: str = "quarter_car",
        road_class: str = "C",
        speed_kmh: float = 60.0,
        duration_s: float = 5.0,
        decimation: int = 10,
        max_force_n: float = 2000.0,
        travel_limit_m: float = 0.08,
        preview_s: Sequence[float] = (),
        w_comfort: float = 1.0,
        w_travel: float = 1.0,
        w_tyre: float = 1.0,
        w_effort: float = 0.01,
        scene: Optional[str] = None,
    ):
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene)
        self.weights = (float(w_comfort), float(w_travel), float(w_tyre), float(w_effort))
        self._sim = Simulation(scene)
        self._layout = _Layout(
            self._sim.names, len(self._sim.road_ahead(0.0)), preview_s, self.weights, self.travel_limit_m, self.max_force_n
        )
        self.preview_s = self._layout.preview_s
        self.observation_names = list(self._layout.names)
        self._static_tyre = self._layout.static_tyre(self._sim.values)
        n_act = len(self._sim.actuators)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(self.observation_names),), dtype=np.float64)
        self.action_space = spaces.Box(-self.max_force_n, self.max_force_n, shape=(n_act,), dtype=np.float64)
        self._steps = 0
        self._last_road_seed = 1
        self._max_steps = int(round(self._sim.duration / self._sim.dt)) // self.decimation

    def _obs(self, values):
        return self._layout.obs(values, self._static_tyre, self._sim.road_ahead)

    def reset(self, *, seed: Optional[int] = None, options=None):
        super().reset(seed=seed)
        road_seed = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1
        self._sim.reset(seed=road_seed)
        self._last_road_seed = road_seed
        values = self._sim.values
        self._static_tyre = self._layout.static_tyre(values)
        self._steps = 0
        return self._obs(values), {"time_s": self._sim.time, "road_seed": road_seed}

    def step(self, action):
        u = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -self.max_force_n, self.max_force_n)
        L = self._layout
        try:
            ms = np.asarray(self._sim.run_watch(self.decimation, u, L.watch, L.offsets(self._static_tyre)))
        except DivergedError as e:
            return self._obs(self._sim.values), -100.0, True, False, {"diverged": str(e), "time_s": self._sim.time}
        self._steps += 1
        values = self._sim.values
        over = bool(L.over(values))
        truncated = self._steps >= self._max_steps and not over
        return self._obs(values), -float(L.cost(ms, u, self._static_tyre)), over, truncated, {"time_s": self._sim.time}

    def close(self):
        self._dir.cleanup()


class SuspensionVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of :class:`SuspensionEnv` stepped together in one call into Rust
    (each its own plant and random road), with Gymnasium's next-step autoreset: the step
    after a copy ends resets it (reward 0). Same observation, action, reward and
    termination as the single environment."""

    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, model: str = "quarter_car", road_class: str = "C",
                 speed_kmh: float = 60.0, duration_s: float = 5.0, decimation: int = 10,
                 max_force_n: float = 2000.0, travel_limit_m: float = 0.08,
                 preview_s: Sequence[float] = (), w_comfort: float = 1.0, w_travel: float = 1.0,
                 w_tyre: float = 1.0, w_effort: float = 0.01):
        if num_envs < 1:
            raise ValueError("num_envs ≥ 1")
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m)
        self.num_envs = int(num_envs)
        self.weights = (float(w_comfort), float(w_travel), float(w_tyre), float(w_effort))
        self._batch = _wishbone.Batch(scene, [[f"road.seed={i + 1}"] for i in range(self.num_envs)])
        names = list(self._batch.names)
        self._nsig = len(names)
        self._layout = _Layout(
            names, len(self._batch.road_ahead(0, 0.0)), preview_s, self.weights, self.travel_limit_m, self.max_force_n
        )
        self.observation_names = list(self._layout.names)
        self._n_act = len(self._batch.actuators)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(len(self.observation_names),), dtype=np.float64)
        self.single_action_space = spaces.Box(-self.max_force_n, self.max_force_n, shape=(self._n_act,), dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._max_steps = int(round(self._batch.duration / self._batch.dt)) // self.decimation
        self._steps = np.zeros(self.num_envs, dtype=int)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._static = np.ones((self.num_envs, len(self._layout.tyre)))
        self._offsets = None

    def _values(self):
        return np.asarray(self._batch.values()).reshape(self.num_envs, self._nsig)

    def _ahead(self, t):
        return np.array([self._batch.road_ahead(i, t) for i in range(self.num_envs)])

    def _reset_one(self, i, rng_seed):
        self._batch.reset(i, [f"road.seed={rng_seed}"])
        self._steps[i] = 0
        self._ended[i] = False

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        for i in range(self.num_envs):
            s = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1 + i
            self._reset_one(i, s)
        v = self._values()
        self._static = self._layout.static_tyre(v)
        self._offsets = None
        return self._layout.obs(v, self._static, self._ahead), {}

    def step(self, actions):
        u = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, self._n_act),
                    -self.max_force_n, self.max_force_n)
        ended = self._ended.copy()
        for i in np.flatnonzero(ended):
            self._reset_one(i, int(self.np_random.integers(1, 2**31 - 1)))
        L = self._layout
        if ended.any():
            self._static[ended] = L.static_tyre(self._values()[ended])
        if ended.any() or self._offsets is None:
            self._offsets = L.offsets(self._static).reshape(-1).tolist()
        vals, ms, status = self._batch.step(
            u.reshape(-1).tolist(), self.decimation, L.watch, self._offsets, ended.tolist()
        )
        v = np.asarray(vals).reshape(self.num_envs, self._nsig)
        ms = np.asarray(ms).reshape(self.num_envs, len(L.watch))
        diverged = np.array([m != "" for m in status]) if any(status) else np.zeros(self.num_envs, dtype=bool)
        self._steps[~ended] += 1
        terminated = (L.over(v) | diverged) & ~ended
        truncated = (self._steps >= self._max_steps) & ~terminated & ~ended
        rewards = np.where(diverged, -100.0, -L.cost(ms, u, self._static))
        rewards[ended] = 0.0
        self._ended = terminated | truncated
        return L.obs(v, self._static, self._ahead), rewards, terminated, truncated, {}

    def close_extras(self, **kwargs):
        self._dir.cleanup()


def register_envs() -> None:
    """Register the three environments with Gymnasium (idempotent)."""
    for name, model in (("QuarterCar", "quarter_car"), ("Corner", "corner"), ("Car", "car")):
        env_id = f"wishbone/{name}-v0"
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="wishbone.envs:SuspensionEnv",
                vector_entry_point="wishbone.envs:SuspensionVectorEnv",
                kwargs={"model": model},
            )


register_envs()
