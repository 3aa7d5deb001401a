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
``observation_names`` lists them, ``observation_scales`` their typical sizes (g = 9.81 m/s²
for accelerations, 1 m/s for velocities, ``travel_limit_m`` for deflections, the static tyre
load for its change, 0.1 rad for pitch and roll, 1 rad/s for their rates, 0.1 m for the
road ahead). The observation space is finite: each entry within ±10 of its scale, the values
clipped to it (a state beyond it is far outside the plant's range: the travel limit ends an
episode at 1). With ``normalize_obs=True`` the entries are divided by their scales, within
±10 (Stable-Baselines3's advice: observations of order one).

**Action**: one entry per actuator in ``[-1, 1]``, the force as a fraction of
``max_force_n`` (positive extends): action ``a`` applies ``a · max_force_n`` N (values beyond
±1 are clipped).

**Reward** per agent step, the negative of a weighted sum (weights ``w_comfort``, ``w_travel``,
``w_tyre``, ``w_effort``, defaults 1, 1, 1, 0.01): the mean square body acceleration
(m²/s⁴, each corner's body, or the car's at its centre of gravity; ISO 2631 weighting needs
a filter of the whole history, so the unweighted acceleration stands in for comfort), the mean square deflection over ``travel_limit_m``², the
mean square tyre-load change over the static load², and the mean square force over
``max_force_n``².

**Termination**: a deflection beyond ``travel_limit_m`` (default 0.08 m) or a diverged plant
(reward −100 for that step); **truncation** when the scene's run ends, at ``duration_s``: the
plant's ``round(duration_s / dt)`` steps, the last agent step shorter when ``decimation`` does
not divide them (``episode_steps`` agent steps in all, ``ceil`` of the quotient). A step after
the truncation without ``reset()`` raises :class:`wishbone.WishboneError`, as
:meth:`wishbone.Simulation.step` past the end does.

**Copies**: the vectorised form holds at most ``MAX_ENVS[model]`` copies (4096 2-DOF, 1024
corners, 256 cars; each copy its own plant and road, built and held in memory before the first
step), the count checked before anything is built.
"""

from __future__ import annotations

import math
import numbers
import os
import shutil
import tempfile
import weakref
from typing import Optional, Sequence

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover
    raise ImportError("wishbone.envs needs gymnasium: pip install gymnasium") from e

from . import DivergedError, Simulation, WishboneError, _wishbone

_MODELS = ("quarter_car", "corner", "car")

#: The most copies the vectorised environment holds, per plant (see the module's text).
MAX_ENVS = {"quarter_car": 4096, "corner": 1024, "car": 256}

#: An observation's bound in units of its scale (``observation_scales``).
OBS_LIMIT = 10.0

#: Standard gravity, m/s²: the scale of an observed acceleration.
_G = 9.81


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

    def __init__(self, names, n_wheels, preview_s, weights, travel_limit_m, max_force_n, normalize_obs=False):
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
        self.normalize_obs = bool(normalize_obs)
        self.scales = None

    def set_scales(self, static_tyre):
        """Each observation's scale (see the module's text), the tyre's from its static load
        ``static_tyre`` (N, one per corner), and the observation space's bounds."""
        tyre = iter(np.asarray(static_tyre, dtype=np.float64).reshape(-1))
        out = []
        for n in self.names:
            if n.endswith("_az_mps2"):
                out.append(_G)
            elif n.endswith("_vz_mps") or n.endswith("_rate_radps"):
                out.append(1.0)
            elif n.endswith("susp_defl_m"):
                out.append(self.travel_limit_m)
            elif n.endswith("tire_force_change_n"):
                out.append(float(next(tyre)))
            elif n.endswith("_rad"):
                out.append(0.1)
            else:  # the road ahead, m
                out.append(0.1)
        self.scales = np.array(out, dtype=np.float64)
        self.high = OBS_LIMIT * (np.ones_like(self.scales) if self.normalize_obs else self.scales)

    def space(self):
        """The observation space of one copy: finite, ±``OBS_LIMIT`` scales."""
        return spaces.Box(-self.high, self.high, dtype=np.float64)

    def finish(self, o):
        """Observations in the space: normalised when asked, non-finite values (a diverged
        plant) at their bound or 0, clipped to the bounds."""
        if self.normalize_obs:
            o = o / self.scales
        o = np.nan_to_num(o, nan=0.0, posinf=OBS_LIMIT * 1e3, neginf=-OBS_LIMIT * 1e3)
        return np.clip(o, -self.high, self.high)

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
        o = np.concatenate([o] + [ahead(t) for t in self.preview_s], axis=-1).astype(np.float64)
        return self.finish(o)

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


class _Folder:
    """A temporary folder for an environment's scene, removed by ``cleanup()`` (``close()``)
    or, for an environment never closed, when it is collected or at exit — quietly, not
    with the ResourceWarning of ``tempfile.TemporaryDirectory``."""

    def __init__(self):
        self.name = tempfile.mkdtemp(prefix="wishbone-gym-")
        self._finalizer = weakref.finalize(self, shutil.rmtree, self.name, ignore_errors=True)

    def cleanup(self):
        self._finalizer()


def _whole(x, what: str, lo: int, hi: Optional[int] = None) -> int:
    """``x`` as a whole number in ``[lo, hi]``, else a one-line :class:`WishboneError`."""
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        raise WishboneError(f"{what} = {x!r}: a whole number")
    if x < lo or (hi is not None and x > hi):
        raise WishboneError(f"{what} = {x}: " + (f"from {lo} to {hi}" if hi is not None else f"at least {lo}"))
    return int(x)


def _positive(x, what: str) -> float:
    """``x`` as a finite number above zero, else a one-line :class:`WishboneError`."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise WishboneError(f"{what} = {x!r}: a number") from None
    if not (math.isfinite(v) and v > 0):
        raise WishboneError(f"{what} = {x!r}: a finite number above zero")
    return v


def _weights(w):
    """The reward's weights, each a finite number ≥ 0."""
    out = []
    for name, x in zip(("w_comfort", "w_travel", "w_tyre", "w_effort"), w):
        try:
            v = float(x)
        except (TypeError, ValueError):
            raise WishboneError(f"{name} = {x!r}: a number") from None
        if not (math.isfinite(v) and v >= 0):
            raise WishboneError(f"{name} = {x!r}: a finite number ≥ 0")
        out.append(v)
    return tuple(out)


def _previews(preview_s):
    """The preview times, s, each finite and ≥ 0."""
    try:
        ts = [float(t) for t in preview_s]
    except (TypeError, ValueError):
        raise WishboneError(f"preview_s = {preview_s!r}: a sequence of times, s") from None
    if not all(math.isfinite(t) and t >= 0 for t in ts):
        raise WishboneError(f"preview_s = {preview_s!r}: times ≥ 0 s")
    return ts


def _actions(action, shape):
    """``action`` as the array of ``shape`` (fractions of the actuator limit, clipped to ±1),
    else a one-line :class:`WishboneError`."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise WishboneError(f"action {action!r}: numbers in [-1, 1], shape {shape}") from None
    if a.size != int(np.prod(shape)):
        raise WishboneError(f"action of shape {a.shape}: the environment takes {shape} (numbers in [-1, 1])")
    if not np.all(np.isfinite(a)):
        raise WishboneError(f"action {a.tolist()}: not a finite number (numbers in [-1, 1])")
    return np.clip(a.reshape(shape), -1.0, 1.0)


def _scene_for(env, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene=None):
    """Check the settings every environment shares, keep them on ``env`` and write its scene
    (with the built-in corner and car) into a temporary folder, unless ``scene`` is given."""
    if model not in _MODELS:
        raise WishboneError(f"model {model!r}: expected one of {', '.join(_MODELS)}")
    decimation = _whole(decimation, "decimation", 1)
    max_force_n = _positive(max_force_n, "max_force_n")
    travel_limit_m = _positive(travel_limit_m, "travel_limit_m")
    duration_s = _positive(duration_s, "duration_s")
    speed_kmh = _positive(speed_kmh, "speed_kmh")
    if not isinstance(road_class, str):
        raise WishboneError(f"road_class = {road_class!r}: an ISO 8608 class letter, A to H")
    env.model = model
    env.decimation = int(decimation)
    env.max_force_n = float(max_force_n)
    env.travel_limit_m = float(travel_limit_m)
    env._dir = _Folder()
    if scene is None:
        scene = os.path.join(env._dir.name, "scene.toml")
        with open(scene, "w") as f:
            f.write(_scene_text(model, env._dir.name, road_class, speed_kmh, duration_s))
    env._scene = scene
    return scene


class SuspensionEnv(gym.Env):
    """Active suspension on a Wishbone plant (see the module's documentation): actions in
    ``[-1, 1]`` (fractions of ``max_force_n``), finite observation bounds (``normalize_obs``
    for observations of order one), truncation where the scene's run ends."""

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
        normalize_obs: bool = False,
    ):
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene)
        self.weights = _weights((w_comfort, w_travel, w_tyre, w_effort))
        preview_s = _previews(preview_s)
        self._sim = Simulation(scene)
        self._layout = _Layout(
            self._sim.names,
            len(self._sim.road_ahead(0.0)),
            preview_s,
            self.weights,
            self.travel_limit_m,
            self.max_force_n,
            normalize_obs,
        )
        self.preview_s = self._layout.preview_s
        self.normalize_obs = self._layout.normalize_obs
        self.observation_names = list(self._layout.names)
        self._static_tyre = self._layout.static_tyre(self._sim.values)
        self._layout.set_scales(self._static_tyre)
        self.observation_scales = self._layout.scales.copy()
        n_act = len(self._sim.actuators)
        self.observation_space = self._layout.space()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_act,), dtype=np.float64)
        self._last_road_seed = 1
        #: Agent steps in a whole episode: the plant's steps over ``decimation``, rounded up.
        self.episode_steps = -(-self._sim.steps_left // self.decimation)

    def _obs(self, values):
        return self._layout.obs(values, self._static_tyre, self._sim.road_ahead)

    def reset(self, *, seed: Optional[int] = None, options=None):
        super().reset(seed=seed)
        road_seed = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1
        self._sim.reset(seed=road_seed)
        self._last_road_seed = road_seed
        values = self._sim.values
        self._static_tyre = self._layout.static_tyre(values)
        return self._obs(values), {"time_s": self._sim.time, "road_seed": road_seed}

    def step(self, action):
        u = _actions(action, self.action_space.shape) * self.max_force_n
        L = self._layout
        # The last agent step of a run takes the plant's steps that are left (the run's end is
        # the scene's); none left: the run is over and the plant refuses (WishboneError).
        n = min(self.decimation, self._sim.steps_left) or self.decimation
        try:
            ms = np.asarray(self._sim.run_watch(n, u, L.watch, L.offsets(self._static_tyre)))
        except DivergedError as e:
            return self._obs(self._sim.values), -100.0, True, False, {"diverged": str(e), "time_s": self._sim.time}
        values = self._sim.values
        over = bool(L.over(values))
        truncated = self._sim.steps_left == 0 and not over
        return self._obs(values), -float(L.cost(ms, u, self._static_tyre)), over, truncated, {"time_s": self._sim.time}

    def close(self):
        self._dir.cleanup()


class SuspensionVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of :class:`SuspensionEnv` stepped together in one call into Rust
    (each its own plant and random road), with Gymnasium's next-step autoreset: the step
    after a copy ends resets it (reward 0). Same observation, action, reward, termination and
    truncation as the single environment; at most ``MAX_ENVS[model]`` copies, checked before
    anything is built."""

    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, model: str = "quarter_car", road_class: str = "C",
                 speed_kmh: float = 60.0, duration_s: float = 5.0, decimation: int = 10,
                 max_force_n: float = 2000.0, travel_limit_m: float = 0.08,
                 preview_s: Sequence[float] = (), w_comfort: float = 1.0, w_travel: float = 1.0,
                 w_tyre: float = 1.0, w_effort: float = 0.01, normalize_obs: bool = False):
        if model not in _MODELS:
            raise WishboneError(f"model {model!r}: expected one of {', '.join(_MODELS)}")
        # Before anything is built: the copies' list and plants grow with the count.
        self.num_envs = _whole(num_envs, f"num_envs (copies of the {model} environment)", 1, MAX_ENVS[model])
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m)
        self.weights = _weights((w_comfort, w_travel, w_tyre, w_effort))
        preview_s = _previews(preview_s)
        self._batch = _wishbone.Batch(scene, [[f"road.seed={i + 1}"] for i in range(self.num_envs)])
        names = list(self._batch.names)
        self._nsig = len(names)
        self._layout = _Layout(
            names,
            len(self._batch.road_ahead(0, 0.0)),
            preview_s,
            self.weights,
            self.travel_limit_m,
            self.max_force_n,
            normalize_obs,
        )
        self.normalize_obs = self._layout.normalize_obs
        self.observation_names = list(self._layout.names)
        self._n_act = len(self._batch.actuators)
        self._static = self._layout.static_tyre(self._values())
        self._layout.set_scales(self._static[0])
        self.observation_scales = self._layout.scales.copy()
        self.single_observation_space = self._layout.space()
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self._n_act,), dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._total = self._batch.steps_left(0)
        self.episode_steps = -(-self._total // self.decimation)
        self._done = np.zeros(self.num_envs, dtype=int)  # plant steps each copy has run
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._offsets = None

    def _values(self):
        return np.asarray(self._batch.values()).reshape(self.num_envs, self._nsig)

    def _ahead(self, t):
        return np.array([self._batch.road_ahead(i, t) for i in range(self.num_envs)])

    def _reset_one(self, i, rng_seed):
        self._batch.reset(i, [f"road.seed={rng_seed}"])
        self._done[i] = 0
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
        u = _actions(actions, (self.num_envs, self._n_act)) * self.max_force_n
        ended = self._ended.copy()
        for i in np.flatnonzero(ended):
            self._reset_one(i, int(self.np_random.integers(1, 2**31 - 1)))
        L = self._layout
        if ended.any():
            self._static[ended] = L.static_tyre(self._values()[ended])
        if ended.any() or self._offsets is None:
            self._offsets = L.offsets(self._static).reshape(-1).tolist()
        # Each copy's plant steps: the decimation, or the steps left at the end of its run;
        # none for a copy just reset.
        counts = np.minimum(self.decimation, self._total - self._done)
        counts[ended] = 0
        vals, ms, status = self._batch.step(
            u.reshape(-1).tolist(), counts.tolist(), L.watch, self._offsets, ended.tolist()
        )
        v = np.asarray(vals).reshape(self.num_envs, self._nsig)
        ms = np.asarray(ms).reshape(self.num_envs, len(L.watch))
        diverged = np.array([m != "" for m in status]) if any(status) else np.zeros(self.num_envs, dtype=bool)
        self._done += counts
        terminated = (L.over(v) | diverged) & ~ended
        truncated = (self._done >= self._total) & ~terminated & ~ended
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
