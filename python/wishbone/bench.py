"""Per-step overhead from Python, measured against the library's own stepping in the same run:

    python -m wishbone.bench [--seconds 2] [--copies 256] [--threads 2] [--before PYTHON]

For the 2-DOF quarter car, the multibody corner (fast level), the whole car and the handling
car: the library's loop stepping alone (one call for many steps, the CLI's loop), one Python
call per step, and the Gymnasium environment as ``gym.make`` gives it (its wrappers
included) at its decimation of 10, twice: **before**, each step in numpy over the plant's
signals (``wishbone.envs._PythonStep``: how the environments stepped before their core moved
to Rust; wrapped as ``gym.make`` wraps), and **after**, one call into the Rust core
(``EnvCore``). For the 2-DOF also the vectorised environment (``--copies`` copies), before
(``Batch.step`` and the numpy formulas) and after (the core), on one thread and on
``--threads``. Every rate is physics steps per
second (agent steps × 10; summed over the copies), the agent steps per second beside the
environments'; ratios are to the library's loop, and after over before, in this run.

The in-process "before" shares this build's extension, whose ``Simulation`` and ``Batch`` now
take and return numpy arrays (no list per call): it is the old per-step Python, not the old
wheel. ``--before PYTHON`` (an interpreter with an earlier wheel installed) runs that wheel's
own ``python -m wishbone.bench`` right after, in the same invocation, for the whole old path
(its environment column is the unwrapped environment).
"""

import argparse
import subprocess
import time

import gymnasium as gym
import numpy as np

from . import Simulation, _wishbone
from . import envs  # noqa: F401  (registers the environments)
from .envs import SuspensionEnv, _PythonStep

IDS = {
    "quarter_car": ("wishbone/QuarterCar-v0", {}),
    "corner": ("wishbone/Corner-v0", {}),
    "car": ("wishbone/Car-v0", {}),
    "handling": ("wishbone/Car-v0", {"handling": True}),
}


def _rate(fn, seconds):
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        n += fn()
    return n / (time.perf_counter() - t0)


class _BeforeEnv(SuspensionEnv):
    """The environment stepped as before its core moved to Rust (``_PythonStep``)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self._ref = _PythonStep(self)

    def reset(self, *, seed=None, options=None):
        gym.Env.reset(self, seed=seed)
        road_seed = int(self.np_random.integers(1, 2**31 - 1)) if seed is None else int(seed) + 1
        return self._ref.reset(road_seed), {}

    def step(self, action):
        return self._ref.step(action)


def _wrapped(env):
    """``env`` wrapped as ``gym.make`` wraps an environment (the passive checker inside, the
    order enforcer outside)."""
    return gym.wrappers.OrderEnforcing(gym.wrappers.PassiveEnvChecker(env))


def _vector_before(env_id, copies):
    """The vectorised 2-DOF stepped as before: ``Batch.step`` with the actions and offsets
    flattened, the numpy formulas on its signals; every copy rebuilt at its run's end."""
    venv = gym.make_vec(env_id, num_envs=copies, vectorization_mode="vector_entry_point", duration_s=60.0)
    u = venv.unwrapped
    L = u._layout
    batch = _wishbone.Batch(u._scene, [[f"road.seed={i + 1}"] for i in range(copies)])
    nsig = len(batch.names)
    static = L.static_tyre(np.asarray(batch.values()).reshape(copies, nsig))
    offsets = L.offsets(static).reshape(-1).tolist()
    act = np.zeros((copies, 1))
    watch = L.watch

    def step():
        if batch.steps_left(0) < u.decimation:
            for i in range(copies):
                batch.reset(i, [f"road.seed={i + 1}"])
        a = np.clip(np.asarray(act, dtype=np.float64).reshape(copies, 1), -1.0, 1.0)
        vals, ms, status = batch.step((a * L.max_force_n).reshape(-1).tolist(), [u.decimation] * copies, watch,
                                      offsets, [False] * copies)
        v = np.asarray(vals).reshape(copies, nsig)
        ms = np.asarray(ms).reshape(copies, len(watch))
        L.over(v)
        -L.cost(ms, a, static)
        L.obs(v, static, None)
        return copies * u.decimation

    venv.close()
    return step


def main():
    ap = argparse.ArgumentParser(description="Wishbone's Python overhead beside its own stepping")
    ap.add_argument("--seconds", type=float, default=2.0, help="time per measurement, s")
    ap.add_argument("--copies", type=int, default=256, help="copies of the vectorised 2-DOF")
    ap.add_argument("--threads", type=int, default=2, help="threads of the last vectorised column")
    ap.add_argument("--before", help="a Python with an earlier wheel: its own bench run after this one")
    a = ap.parse_args()
    cols = ("library loop", "python step", "env before", "env after", "vec before", "vec after",
            f"vec {a.threads} thr")
    print(f"{'plant':<12}" + "".join(f"{c:>14}" for c in cols) + "   (physics steps/s)")
    for model, (env_id, kw) in IDS.items():
        dur = 60.0
        after = gym.make(env_id, duration_s=dur, **kw)
        before = _wrapped(_BeforeEnv(model="car" if model == "handling" else model, duration_s=dur, **kw))
        sim = Simulation(after.unwrapped._scene)
        m = len(sim.actuators)
        zero = np.zeros(m)
        chunk = {"quarter_car": 2000, "corner": 200, "car": 20, "handling": 20}[model]

        def lib():
            if sim.steps_left < chunk:
                sim.reset()
            sim.run(chunk, zero)
            return chunk

        def py():
            if sim.steps_left < chunk:
                sim.reset()
            for _ in range(chunk):
                sim.step(zero)
            return chunk

        def stepper(env):
            env.reset(seed=1)
            act = np.zeros(env.action_space.shape)
            dec = env.unwrapped.decimation

            def go():
                _, _, term, trunc, _ = env.step(act)
                if term or trunc:
                    env.reset()
                return dec

            return go

        r_lib = _rate(lib, a.seconds)
        r_py = _rate(py, a.seconds)
        r_before = _rate(stepper(before), a.seconds)
        r_after = _rate(stepper(after), a.seconds)
        r_vb = r_va = r_vt = float("nan")
        if model == "quarter_car":
            r_vb = _rate(_vector_before(env_id, a.copies), a.seconds)
            act = np.zeros((a.copies, 1))
            for threads in (1, a.threads):
                venv = gym.make_vec(env_id, num_envs=a.copies, vectorization_mode="vector_entry_point", duration_s=dur,
                                    num_threads=threads)
                venv.reset(seed=1)
                r = _rate(lambda: (venv.step(act), a.copies * 10)[1], a.seconds)
                venv.close()
                if threads == 1:
                    r_va = r
                else:
                    r_vt = r
        rates = (r_lib, r_py, r_before, r_after, r_vb, r_va, r_vt)
        print(f"{model:<12}" + "".join(f"{r:>14.4g}" for r in rates))
        print(f"{'':<12}" + "".join(f"{r / r_lib:>14.3f}" for r in rates) + "   (ratio to the loop)")
        agent = (r_before / 10, r_after / 10, r_vb / 10, r_va / 10, r_vt / 10)
        print(f"{'':<12}{'':>28}" + "".join(f"{r:>14.4g}" for r in agent) + "   (agent steps/s)")
        print(f"{'':<12}{'':>28}{'':>14}{r_after / r_before:>14.3f}{'':>14}{r_va / r_vb:>14.3f}   (after / before)")
        after.close()
        before.close()
    if a.before:
        print(f"\nthe earlier wheel ({a.before} -m wishbone.bench --seconds {a.seconds:g}):", flush=True)
        subprocess.run([a.before, "-m", "wishbone.bench", "--seconds", f"{a.seconds:g}"], check=True, cwd="/")


if __name__ == "__main__":
    main()
