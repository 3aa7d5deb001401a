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

**Handling** (``wishbone/Car-v0`` with ``handling=True``): the car with tyres in the road's
plane (``cars/passenger_handling.toml``: the passenger car, a 16:1 steering, the 205/60 R15
Magic Formula tyre) on the same random road, driving along the x axis from the start (the
lane's centreline) at ``speed_kmh`` held by its speed controller. The action gains a
steering entry after the four actuators: ``a`` turns the steering wheel to
``a · max_steer_rad`` rad (default π/2, 90°; left positive, the car turning left), held over
the agent step (the racks' target at each plant step's end); with ``drive=True`` a last entry
``a`` applies ``a · max_drive_n`` N at the wheels (default 5000 N; positive drives forward,
negative brakes) in place of the speed controller. The observation gains the yaw rate
(rad/s, left positive; scale 1), the lateral acceleration (m/s², left positive; scale g),
the sideslip (rad; scale 0.1), the forward speed (m/s; scale the set speed), the lane error
(``lane_error_m``: the centre of gravity's lateral offset from the lane's centreline, left
positive; scale ``lane_limit_m``) and the heading error (``heading_error_rad``: yaw from the
lane's direction; scale 0.1). The reward subtracts ``w_lane`` (default 1) times the mean
square lane error over ``lane_limit_m``² and ``w_steer`` (default 0.01) times the square
steering fraction; the episode also terminates when the lane error passes ``lane_limit_m``
(default 1.75 m: half a 3.5 m lane).

**Speed**: the step runs in Rust (``wishbone._wishbone.EnvCore``): the action read from its
numpy array in place, the observation, reward, termination and truncation filled in Rust,
no Python list per step; ``_Layout``'s numpy formulas below are the reference it is held to
(``tests/test_envs.py``).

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


def _scene_text(model: str, folder: str, road_class: str, speed_kmh: float, duration_s: float,
                handling: bool = False) -> str:
    corner, car = _wishbone.builtin_files()
    urdf_dir = os.path.join(folder, "urdf")
    os.makedirs(urdf_dir, exist_ok=True)
    os.makedirs(os.path.join(folder, "cars"), exist_ok=True)
    with open(os.path.join(urdf_dir, "quarter_car_double_wishbone.urdf"), "w") as f:
        f.write(corner)
    with open(os.path.join(folder, "cars", "passenger.toml"), "w") as f:
        f.write(car)
    if handling:
        hcar, tir = _wishbone.builtin_handling_files()
        os.makedirs(os.path.join(folder, "tires"), exist_ok=True)
        with open(os.path.join(folder, "cars", "passenger_handling.toml"), "w") as f:
            f.write(hcar)
        with open(os.path.join(folder, "tires", "205_60R15_mf61.tir"), "w") as f:
            f.write(tir)
        m = '[model]\ntype = "car"\ncar = "cars/passenger_handling.toml"\n'
        m += f"[speed]\nspeed_kmh = {float(speed_kmh)}\n"
    elif model == "quarter_car":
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


#: What the handling car adds to the observation: (signal, observation name).
_HANDLING_OBS = (
    ("yaw_rate_radps", "yaw_rate_radps"),
    ("lat_accel_mps2", "lat_accel_mps2"),
    ("sideslip_rad", "sideslip_rad"),
    ("speed_mps", "speed_mps"),
    ("y_m", "lane_error_m"),
    ("yaw_rad", "heading_error_rad"),
)


class _Handling:
    """The handling car's options (``handling=True``): the steering and drive actions' limits,
    the lane and its reward weights."""

    def __init__(self, drive, max_steer_rad, max_drive_n, lane_limit_m, w_lane, w_steer, speed_kmh):
        self.drive = bool(drive)
        self.max_steer_rad = _positive(max_steer_rad, "max_steer_rad")
        self.max_drive_n = _positive(max_drive_n, "max_drive_n")
        self.lane_limit_m = _positive(lane_limit_m, "lane_limit_m")
        self.w_lane, self.w_steer = _weights((w_lane, w_steer), ("w_lane", "w_steer"))
        self.speed_mps = float(speed_kmh) / 3.6


class _Layout:
    """What an environment observes and scores, found from the plant's signal names. The core
    (``EnvCore``, in Rust) computes the observation, reward and termination from what this
    lays out (``core_args``); the methods below are the same formulas in numpy, its
    reference. Every method takes one copy's arrays or a batch of them (copies along the first
    axis)."""

    def __init__(self, names, n_wheels, preview_s, weights, travel_limit_m, max_force_n, normalize_obs=False,
                 handling=None):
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
        self.handling = handling
        if handling is not None:
            for sig, obs in _HANDLING_OBS:
                if sig not in names:
                    raise WishboneError(f"handling: the plant reports no {sig} (a car with tyres in the road's plane does)")
                self.obs_idx.append(names.index(sig))
                self.names.append(obs)
        self.defl = [names.index(p + "susp_defl_m") for p in self.corners]
        self.tyre = [names.index(p + "tire_force_n") for p in self.corners]
        # Comfort: each corner's body acceleration, or the car's at its centre of gravity.
        self.az = [names.index(p + "body_az_mps2") for p in self.corners if p + "body_az_mps2" in names]
        if not self.az:
            self.az = [names.index("cg_az_mps2")]
        self.tyre_pos = [self.obs_idx.index(i) for i in self.tyre]
        self.lane = [names.index("y_m")] if handling is not None else []
        self.watch = self.az + self.defl + self.tyre + self.lane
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
        h = self.handling
        out = []
        for n in self.names:
            if n == "speed_mps":
                out.append(max(h.speed_mps, 1.0))
            elif n == "lane_error_m":
                out.append(h.lane_limit_m)
            elif n.endswith("_az_mps2") or n == "lat_accel_mps2":
                out.append(_G)
            elif n.endswith("_vz_mps") or n.endswith("_rate_radps") or n.endswith("rate_radps"):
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

    def n_action(self):
        """The action's entries: one per actuator, then the steering and drive (handling)."""
        h = self.handling
        return len(self.corners) + (0 if h is None else 1 + int(h.drive))

    def core_args(self, n_force):
        """The layout as ``EnvCore`` takes it (keyword arguments)."""
        wc, wt, wy, we = self.weights
        h = self.handling
        terms = [(len(self.az), wc, 1.0), (len(self.defl), wt, self.travel_limit_m), (len(self.tyre), wy, None)]
        limits = [(i, self.travel_limit_m) for i in self.defl]
        if h is not None:
            terms.append((1, h.w_lane, h.lane_limit_m))
            limits.append((self.lane[0], h.lane_limit_m))
        return dict(
            n_force=n_force,
            max_force_n=self.max_force_n,
            steer_rad=None if h is None else h.max_steer_rad,
            drive_n=None if h is None or not h.drive else h.max_drive_n,
            obs_idx=list(self.obs_idx),
            obs_tyre=list(self.tyre_pos),
            tyre=list(self.tyre),
            preview_s=list(self.preview_s),
            scales=[float(x) for x in self.scales],
            high=[float(x) for x in self.high],
            normalize=self.normalize_obs,
            watch=list(self.watch),
            terms=terms,
            w_effort=we,
            w_steer=0.0 if h is None else h.w_steer,
            limits=limits,
        )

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
        """The watched signals' offsets: 0 for accelerations, deflections and the lane error,
        static loads for the tyres."""
        zeros = np.zeros(static_tyre.shape[:-1] + (len(self.az) + len(self.defl),))
        lane = np.zeros(static_tyre.shape[:-1] + (len(self.lane),))
        return np.concatenate([zeros, static_tyre, lane], axis=-1)

    def obs(self, values, static_tyre, ahead):
        """``values`` the plant's signals, ``ahead(t)`` the road under each wheel t s ahead."""
        o = values[..., self.obs_idx]
        o[..., self.tyre_pos] -= static_tyre
        o = np.concatenate([o] + [ahead(t) for t in self.preview_s], axis=-1).astype(np.float64)
        return self.finish(o)

    def cost(self, ms, a, static_tyre):
        """The weighted cost of one agent step from the watched mean squares ``ms`` and the
        clipped action ``a`` (fractions)."""
        wc, wt, wy, we = self.weights
        na, nd, ny = len(self.az), len(self.defl), len(self.tyre)
        nf = len(self.corners)
        u = a[..., :nf] * self.max_force_n
        c = (
            wc * np.mean(ms[..., :na], axis=-1)
            + wt * np.mean(ms[..., na : na + nd], axis=-1) / self.travel_limit_m**2
            + wy * np.mean(ms[..., na + nd : na + nd + ny] / static_tyre**2, axis=-1)
            + we * np.mean((u / self.max_force_n) ** 2, axis=-1)
        )
        h = self.handling
        if h is not None:
            c = c + h.w_lane * ms[..., -1] / h.lane_limit_m**2 + h.w_steer * a[..., nf] ** 2
        return c

    def over(self, values):
        """Whether a deflection is beyond the travel limit (or the car beyond its lane)."""
        out = np.any(np.abs(values[..., self.defl]) > self.travel_limit_m, axis=-1)
        if self.handling is not None:
            out = out | (np.abs(values[..., self.lane[0]]) > self.handling.lane_limit_m)
        return out


class _CopyView:
    """Copy ``i`` of an environment's core seen as a :class:`wishbone.Simulation` is (its
    signals, forces, time and road ahead), for inspection."""

    def __init__(self, core, names, dt, duration, i=0):
        self._core, self._i = core, i
        self.names = list(names)
        self._index = {n: k for k, n in enumerate(self.names)}
        self.dt, self.duration = dt, duration

    @property
    def values(self) -> np.ndarray:
        return self._core.values(self._i)

    def __getitem__(self, name):
        return float(self._core.values(self._i)[self._index[name]])

    @property
    def forces(self) -> np.ndarray:
        return self._core.forces(self._i)

    @property
    def time(self) -> float:
        return self._core.time(self._i)

    @property
    def steps_left(self) -> int:
        return self._core.steps_left(self._i)

    def road_ahead(self, ahead_s):
        return self._core.road_ahead(self._i, float(ahead_s))


class _PythonStep:
    """The per-step path in Python: a :class:`wishbone.Simulation` of the environment's scene
    stepped by ``run_watch`` and ``_Layout``'s numpy formulas, as the environments stepped
    before their core moved to Rust. The reference the core is held to (``tests/test_envs.py``)
    and the "before" of ``wishbone.bench``."""

    def __init__(self, env):
        self.L = env._layout
        self.decimation = env.decimation
        self.sim = Simulation(env._scene, overrides=[f"road.seed={env._last_road_seed}"])
        self.static = self.L.static_tyre(self.sim.values)

    def reset(self, seed):
        self.sim.reset(seed=seed)
        self.static = self.L.static_tyre(self.sim.values)
        return self.L.obs(self.sim.values, self.static, self.sim.road_ahead)

    def step(self, action):
        L = self.L
        a = _actions(action, (L.n_action(),))
        nf = len(L.corners)
        u = a[:nf] * L.max_force_n
        h = L.handling
        if h is not None:
            self.sim.set_driver(steer_rad=a[nf] * h.max_steer_rad,
                                drive_n=a[nf + 1] * h.max_drive_n if h.drive else None)
        n = min(self.decimation, self.sim.steps_left) or self.decimation
        try:
            ms = np.asarray(self.sim.run_watch(n, u, L.watch, L.offsets(self.static)))
        except DivergedError as e:
            return L.obs(self.sim.values, self.static, self.sim.road_ahead), -100.0, True, False, {"diverged": str(e)}
        values = self.sim.values
        over = bool(L.over(values))
        truncated = self.sim.steps_left == 0 and not over
        return (L.obs(values, self.static, self.sim.road_ahead), -float(L.cost(ms, a, self.static)), over, truncated,
                {"time_s": self.sim.time})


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


def _weights(w, names=("w_comfort", "w_travel", "w_tyre", "w_effort")):
    """The reward's weights, each a finite number ≥ 0."""
    out = []
    for name, x in zip(names, w):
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


def _scene_for(env, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene=None,
               handling=None):
    """Check the settings every environment shares, keep them on ``env`` and write its scene
    (with the built-in corner and car) into a temporary folder, unless ``scene`` is given;
    ``handling`` (``{"drive": …, "max_steer_rad": …}``, the car only) makes the car handle."""
    if model not in _MODELS:
        raise WishboneError(f"model {model!r}: expected one of {', '.join(_MODELS)}")
    decimation = _whole(decimation, "decimation", 1)
    max_force_n = _positive(max_force_n, "max_force_n")
    travel_limit_m = _positive(travel_limit_m, "travel_limit_m")
    duration_s = _positive(duration_s, "duration_s")
    speed_kmh = _positive(speed_kmh, "speed_kmh")
    if not isinstance(road_class, str):
        raise WishboneError(f"road_class = {road_class!r}: an ISO 8608 class letter, A to H")
    if handling is not None and model != "car":
        raise WishboneError(f"handling=True: the car drives with tyres in the road's plane, not the {model}")
    env.model = model
    env.decimation = int(decimation)
    env.max_force_n = float(max_force_n)
    env.travel_limit_m = float(travel_limit_m)
    env.handling = None if handling is None else _Handling(speed_kmh=speed_kmh, **handling)
    env._dir = _Folder()
    if scene is None:
        scene = os.path.join(env._dir.name, "scene.toml")
        with open(scene, "w") as f:
            f.write(_scene_text(model, env._dir.name, road_class, speed_kmh, duration_s, handling is not None))
    env._scene = scene
    return scene


def _handling_kwargs(handling, drive, max_steer_rad, max_drive_n, lane_limit_m, w_lane, w_steer):
    """The handling options as ``_scene_for`` takes them (None without ``handling``)."""
    if not isinstance(handling, (bool, np.bool_)):
        raise WishboneError(f"handling = {handling!r}: True or False")
    if not isinstance(drive, (bool, np.bool_)):
        raise WishboneError(f"drive = {drive!r}: True or False")
    if not handling:
        if drive:
            raise WishboneError("drive=True: the drive action needs handling=True (the car with tyres in the road's plane)")
        return None
    return dict(drive=drive, max_steer_rad=max_steer_rad, max_drive_n=max_drive_n, lane_limit_m=lane_limit_m,
                w_lane=w_lane, w_steer=w_steer)


def _core(env, sets, sim, preview_s, normalize_obs):
    """The environment's layout and its core (``EnvCore``) of one copy per entry of ``sets``;
    ``sim`` the scene's case as built (checked) at its own road seed, the scales' reference."""
    env._layout = _Layout(sim.names, len(sim.road_ahead(0.0)), preview_s, env.weights, env.travel_limit_m,
                          env.max_force_n, normalize_obs, env.handling)
    env._layout.set_scales(env._layout.static_tyre(sim.values))
    return _wishbone.EnvCore(env._scene, sets, decimation=env.decimation, validate=False,
                             **env._layout.core_args(len(sim.actuators)))


class SuspensionEnv(gym.Env):
    """Active suspension on a Wishbone plant (see the module's documentation): actions in
    ``[-1, 1]`` (fractions of ``max_force_n``; with ``handling=True`` on the car, then the
    steering-wheel angle as a fraction of ``max_steer_rad`` and, with ``drive=True``, the
    drive force as a fraction of ``max_drive_n``), finite observation bounds
    (``normalize_obs`` for observations of order one), truncation where the scene's run ends.
    Each step is one call into Rust (``EnvCore``)."""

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
        handling: bool = False,
        drive: bool = False,
        max_steer_rad: float = math.pi / 2,
        max_drive_n: float = 5000.0,
        lane_limit_m: float = 1.75,
        w_lane: float = 1.0,
        w_steer: float = 0.01,
    ):
        hk = _handling_kwargs(handling, drive, max_steer_rad, max_drive_n, lane_limit_m, w_lane, w_steer)
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m, scene,
                           hk)
        self.weights = _weights((w_comfort, w_travel, w_tyre, w_effort))
        preview_s = _previews(preview_s)
        self._last_road_seed = 1
        sim = Simulation(scene)
        self._core = _core(self, [["road.seed=1"]], sim, preview_s, normalize_obs)
        self._sim = _CopyView(self._core, sim.names, sim.dt, sim.duration)
        L = self._layout
        self.preview_s = L.preview_s
        self.normalize_obs = L.normalize_obs
        self.observation_names = list(L.names)
        self.observation_scales = L.scales.copy()
        self._static_tyre = self._core.static_tyre(0)
        self.observation_space = L.space()
        self.action_space = spaces.Box(-1.0, 1.0, shape=(L.n_action(),), dtype=np.float64)
        #: Agent steps in a whole episode: the plant's steps over ``decimation``, rounded up.
        self.episode_steps = -(-self._sim.steps_left // self.decimation)

    def _obs(self, values):
        """The observation of ``values`` by ``_Layout``'s reference formulas."""
        return self._layout.obs(values, self._static_tyre, self._sim.road_ahead)

    def reset(self, *, seed: Optional[int] = None, options=None):
        super().reset(seed=seed)
        road_seed = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1
        obs = self._core.reset(0, [f"road.seed={road_seed}"])
        self._last_road_seed = road_seed
        self._static_tyre = self._core.static_tyre(0)
        return obs, {"time_s": self._core.time(0), "road_seed": road_seed}

    def step(self, action):
        # The last agent step of a run takes the plant's steps that are left (the run's end is
        # the scene's); none left: the run is over and the core refuses (WishboneError).
        obs, reward, terminated, truncated, diverged = self._core.step1(action)
        if diverged is not None:
            return obs, reward, terminated, truncated, {"diverged": diverged, "time_s": self._core.time(0)}
        return obs, reward, terminated, truncated, {"time_s": self._core.time(0)}

    def close(self):
        self._dir.cleanup()


class SuspensionVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of :class:`SuspensionEnv` stepped together in one call into Rust
    (each its own plant and random road), with Gymnasium's next-step autoreset: the step
    after a copy ends resets it (reward 0). Same observation, action, reward, termination and
    truncation as the single environment, for every plant (the 2-DOF, the corner, the car
    and the handling car); at most ``MAX_ENVS[model]`` copies, checked before anything is
    built. ``num_threads`` (default 1) spreads the copies' physics over that many threads,
    the results the same."""

    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 16, model: str = "quarter_car", road_class: str = "C",
                 speed_kmh: float = 60.0, duration_s: float = 5.0, decimation: int = 10,
                 max_force_n: float = 2000.0, travel_limit_m: float = 0.08,
                 preview_s: Sequence[float] = (), w_comfort: float = 1.0, w_travel: float = 1.0,
                 w_tyre: float = 1.0, w_effort: float = 0.01, normalize_obs: bool = False,
                 handling: bool = False, drive: bool = False, max_steer_rad: float = math.pi / 2,
                 max_drive_n: float = 5000.0, lane_limit_m: float = 1.75, w_lane: float = 1.0,
                 w_steer: float = 0.01, num_threads: int = 1):
        if model not in _MODELS:
            raise WishboneError(f"model {model!r}: expected one of {', '.join(_MODELS)}")
        # Before anything is built: the copies' list and plants grow with the count.
        self.num_envs = _whole(num_envs, f"num_envs (copies of the {model} environment)", 1, MAX_ENVS[model])
        self.num_threads = _whole(num_threads, "num_threads", 1, 64)
        hk = _handling_kwargs(handling, drive, max_steer_rad, max_drive_n, lane_limit_m, w_lane, w_steer)
        scene = _scene_for(self, model, road_class, speed_kmh, duration_s, decimation, max_force_n, travel_limit_m,
                           handling=hk)
        self.weights = _weights((w_comfort, w_travel, w_tyre, w_effort))
        preview_s = _previews(preview_s)
        sim = Simulation(scene)
        sets = [[f"road.seed={i + 1}"] for i in range(self.num_envs)]
        self._core = _core(self, sets, sim, preview_s, normalize_obs)
        self._core.threads = self.num_threads
        L = self._layout
        self.normalize_obs = L.normalize_obs
        self.observation_names = list(L.names)
        self.observation_scales = L.scales.copy()
        self.single_observation_space = L.space()
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(L.n_action(),), dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._total = self._core.steps_left(0)
        self.episode_steps = -(-self._total // self.decimation)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._any_ended = False

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        for i in range(self.num_envs):
            s = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1 + i
            self._core.reset(i, [f"road.seed={s}"])
        self._ended[:] = False
        self._any_ended = False
        return self._core.observe(), {}

    def step(self, actions):
        if self._any_ended:
            # Gymnasium's next-step autoreset: each copy that ended is rebuilt on a new road
            # and held for this step (reward 0, its fresh start observed); a bad action is
            # refused before any copy is touched.
            self._core.check_actions(actions)
            for i in np.flatnonzero(self._ended):
                self._core.reset(int(i), [f"road.seed={int(self.np_random.integers(1, 2**31 - 1))}"], True)
        obs, rewards, terminated, truncated, status = self._core.step(actions)
        self._ended = terminated | truncated
        self._any_ended = bool(self._ended.any())
        return obs, rewards, terminated, truncated, {}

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
