"""Wishbone from Python: scenes, kinematics, hardpoint design and step-level control.

The same library as the ``wishbone`` command: ``simulate`` returns the CLI's tidy columns
(``case``, ``time_s``, then every signal named with its unit) as a pandas DataFrame,
``kinematics`` the sweep's columns, ``design`` a study's outcome. ``Simulation`` steps one case
an output step at a time with the CLI's stepping loop (road jumps, guards), the actuator forces
from the case's controller or from your own. Bad input raises :class:`WishboneError` (a
``ValueError``) with the CLI's one-line message; a diverged run raises :class:`DivergedError`
with its time (``.time_s``) and cause (``.cause``).

Units are SI (m, s, N, rad; degrees in the kinematic angles), axes ISO 8855 (x forward, y left,
z up), displacements from static equilibrium, positive up.
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

from . import _wishbone
from ._wishbone import DivergedError as _Diverged
from ._wishbone import WishboneError

__all__ = [
    "WishboneError",
    "DivergedError",
    "Simulation",
    "simulate",
    "metrics",
    "cases",
    "compare",
    "assemble",
    "kinematics",
    "check",
    "design",
]


class DivergedError(RuntimeError):
    """The simulation diverged: ``str(e)`` is the CLI's message, ``time_s`` when (s) and
    ``cause`` what happened, with its likely cause."""

    def __init__(self, message: str, time_s: float, cause: str):
        super().__init__(message)
        self.time_s = time_s
        self.cause = cause


@contextmanager
def _diverged_as_ours():
    """The extension's divergence raised as :class:`DivergedError` with its attributes."""
    try:
        yield
    except _Diverged as e:
        raise DivergedError(*e.args) from None


def _forces(forces):
    """Forces as the extension takes them: a float64 numpy array read in place, anything else
    (a number, a list) converted there once."""
    return forces


def _sets(overrides) -> List[str]:
    """``{"model.sprung_mass_kg": 300}``, ``["model.sprung_mass_kg=300"]`` or one such string
    as ``--set`` strings."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, dict):
        out = []
        for k, v in overrides.items():
            if isinstance(v, bool):
                v = "true" if v else "false"
            elif isinstance(v, str):
                v = json.dumps(v)
            out.append(f"{k}={v}")
        return out
    return [str(s) for s in overrides]


def _run(scene, overrides):
    with _diverged_as_ours():
        return _wishbone.simulate(os.fspath(scene), _sets(overrides))


def _tidy(runs) -> pd.DataFrame:
    frames = []
    for case, model, names, cols, _ in runs:
        df = pd.DataFrame({n: np.asarray(c, dtype=float) for n, c in zip(names, cols)})
        df.insert(0, "case", case)
        df.insert(1, "model", model)
        frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    if out["model"].nunique() == 1:
        out = out.drop(columns="model")
    return out


def simulate(scene, overrides=None) -> pd.DataFrame:
    """Run every case of ``scene`` (a TOML path; ``overrides`` as ``--set``: a dict of
    ``"section.key": value`` or a list of ``"section.key=value"``) and return the tidy
    table the CLI's ``--csv`` writes: ``case`` (and ``model`` when several), ``time_s``, then
    every signal."""
    return _tidy(_run(scene, overrides))


def compare(scene, overrides=None) -> Tuple[pd.DataFrame, dict]:
    """Physical against mathematical (``wishbone compare``): every case of a multibody corner
    scene against its equivalent 2-DOF, or of a car scene against its 7-DOF. Returns both
    models' runs as one tidy DataFrame (column ``model``: ``multibody`` and ``quarter_car`` or
    ``full_car``) and the comparison (NRMSE per signal, the equivalent's parameters, worst
    gaps) as the dict the CLI's ``--json`` prints."""
    with _diverged_as_ours():
        runs, summary = _wishbone.compare(os.fspath(scene), _sets(overrides))
    return _tidy(runs), json.loads(summary)


def assemble(car, urdf_out=None) -> dict:
    """Assemble a car file (``cars/*.toml``; ``wishbone assemble``): links, joints, DoF, mass,
    the static position on level ground (``statics``: heave m, pitch and roll rad, per-corner
    travel m and tyre load N) and the K&C gradients (deg/g), as the CLI's ``--json``; with
    ``urdf_out`` the car's URDF is written there."""
    return json.loads(_wishbone.assemble(os.fspath(car), None if urdf_out is None else os.fspath(urdf_out)))


def metrics(scene, overrides=None) -> pd.DataFrame:
    """The metrics of every case (RMS and peak body acceleration, deflections, tyre loads …):
    one row per case, one column per metric (NaN where a metric does not apply)."""
    rows = []
    for case, _, _, _, m in _run(scene, overrides):
        row = {"case": case}
        row.update({k: (np.nan if v is None else v) for k, v in m.items()})
        rows.append(row)
    return pd.DataFrame(rows)


def cases(scene, overrides=None) -> List[str]:
    """The names of a scene's cases."""
    return _wishbone.cases(os.fspath(scene), _sets(overrides))


def kinematics(
    urdf,
    travel: Tuple[float, float] = (-0.08, 0.08),
    points: int = 33,
    rack: Optional[Tuple[float, float]] = None,
    at_travel: float = 0.0,
) -> pd.DataFrame:
    """The quasi-static sweep of a URDF corner (``wishbone kinematics``): over wheel travel
    ``travel`` (m), or with ``rack`` over rack travel (m) with the wheel at ``at_travel``. The
    columns are the CLI's (``travel_m``, ``camber_deg``, ``toe_deg`` … or ``rack_m``,
    ``steer_deg`` …), left wheel: camber + top out, toe + in."""
    names, cols = _wishbone.kinematics(
        os.fspath(urdf), tuple(travel), int(points), None if rack is None else tuple(rack), float(at_travel)
    )
    return pd.DataFrame({n: np.asarray(c, dtype=float) for n, c in zip(names, cols)})


def check(urdf) -> Dict[str, object]:
    """Load and validate a URDF corner or car: its name, links, joints and degrees of freedom."""
    name, links, joints, dof = _wishbone.check_urdf(os.fspath(urdf))
    return {"name": name, "links": links, "joints": joints, "dof": dof}


def design(study, urdf_out=None) -> dict:
    """Run a design study (``wishbone design``): the outcome (``feasible``, moved ``points``,
    ``targets``, ``limits``, ``ill_posed`` …) as a dict; with ``urdf_out`` the moved corner is
    written there."""
    return json.loads(_wishbone.design(os.fspath(study), None if urdf_out is None else os.fspath(urdf_out)))


class Simulation:
    """One case of a scene stepped from Python, an output step at a time, from static
    equilibrium at t = 0.

    ``step(forces)`` applies your actuator forces (N, one per actuator, positive extends) for
    one step; ``step()`` lets the case's own controller act. ``signals`` (a dict) and
    ``values`` (a numpy array in the order of ``names``) are the state after the step.

    A run ends at the scene's ``sim.duration_s`` (``duration``, after ``round(duration /
    dt)`` steps, as the CLI's run): a ``step`` or ``run(n)`` that would go past it raises
    :class:`WishboneError` before taking any step, naming the steps left (``steps_left``);
    ``reset()`` starts again at t = 0, and the ``sim.duration_s`` override sets a longer run.
    """

    def __init__(self, scene, case: Optional[str] = None, overrides=None):
        self._overrides = _sets(overrides)
        self._sim = _wishbone.Simulation(os.fspath(scene), case, self._overrides)
        self.names: List[str] = list(self._sim.names)
        self.actuators: List[str] = list(self._sim.actuators)
        self._index = {n: i for i, n in enumerate(self.names)}

    def reset(self, seed: Optional[int] = None) -> None:
        """Back to t = 0 at static equilibrium; with ``seed``, on a new road realisation (an
        ISO 8608 road's ``road.seed``)."""
        if seed is None:
            self._sim.reset()
        else:
            sets = [s for s in self._overrides if not s.startswith("road.seed=")]
            sets.append(f"road.seed={int(seed)}")
            self._sim.reseed(sets)

    def step(self, forces: Optional[Sequence[float]] = None) -> None:
        """One step with ``forces`` (N, one per actuator, positive extends; a numpy array is
        read in place), or the case's controller."""
        with _diverged_as_ours():
            self._sim.step(_forces(forces))

    def set_driver(self, steer_rad: Optional[float] = None, drive_n: Optional[float] = None) -> None:
        """The driver's inputs of a car with tyres in the road's plane (a car file with
        ``[tire]``), held from the next step on until set again or ``reset()``:
        ``steer_rad`` the steering-wheel angle (rad, left positive: the car turns left; the
        front racks' target at each step's end, held, as a scripted steering whose changes
        fall between steps), ``drive_n`` the drive (positive) or brake (negative) force at
        the wheels (N, summed over them; a drive force shared by the driven wheels, a brake
        force by the static loads) in place of the speed controller. ``None`` gives that input
        back to the scene (its ``[steering]`` and ``[speed]``). Another plant raises
        :class:`WishboneError`."""
        self._sim.set_driver(None if steer_rad is None else float(steer_rad),
                             None if drive_n is None else float(drive_n))

    def run(self, n: int, forces: Optional[Sequence[float]] = None) -> None:
        """``n`` steps with the same forces (or the case's controller). ``n`` beyond
        ``steps_left`` (past the scene's end) raises :class:`WishboneError` before any step:
        ``run(sim.steps_left)`` runs to the end."""
        self.run_watch(n, forces, (), ())

    def run_watch(self, n: int, forces, watch: Sequence[int], offsets: Sequence[float]) -> np.ndarray:
        """``n`` steps with the same forces (``None``: the case's controller); returns, for each
        signal index in ``watch``, the mean over the steps of (value − offset)². ``n`` must be
        a whole number from 0 to ``steps_left``, else :class:`WishboneError` before any step."""
        with _diverged_as_ours():
            return self._sim.run(n, _forces(forces), [int(i) for i in watch], [float(o) for o in offsets])

    @property
    def values(self) -> np.ndarray:
        """Every signal now, in the order of ``names`` (a new float64 array, filled in Rust)."""
        return self._sim.values()

    @property
    def signals(self) -> Dict[str, float]:
        return dict(zip(self.names, self._sim.values().tolist()))

    def __getitem__(self, name: str) -> float:
        try:
            return float(self._sim.values()[self._index[name]])
        except KeyError:
            raise KeyError(f"no signal '{name}'; the plant reports {', '.join(self.names)}") from None

    def road_ahead(self, ahead_s: float) -> np.ndarray:
        """The road height under each wheel ``ahead_s`` seconds from now, m (a preview)."""
        return self._sim.road_ahead(float(ahead_s))

    @property
    def time(self) -> float:
        return self._sim.time

    @property
    def dt(self) -> float:
        return self._sim.dt

    @property
    def duration(self) -> float:
        """The scene's ``sim.duration_s``, s: where the run ends."""
        return self._sim.duration

    @property
    def steps_left(self) -> int:
        """The steps left before the scene's end (0 at the end; ``reset()`` starts again)."""
        return self._sim.steps_left

    @property
    def forces(self) -> np.ndarray:
        """The actuator forces of the last step, N."""
        return self._sim.forces

    @property
    def case(self) -> str:
        return self._sim.case
