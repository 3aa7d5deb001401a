"""Per-step overhead from Python, measured against the library's own stepping in the same run:

    python -m wishbone.bench [--seconds 2]

For the 2-DOF quarter car, the multibody corner (fast level) and the whole car: the library's
loop stepping alone (one call for many steps, the CLI's loop), one Python call per step, the
Gymnasium environment (physics steps per second at its decimation of 10) and, for the 2-DOF,
the vectorised environment (256 copies). Ratios are to the library's loop in this run.
"""

import argparse
import time

import gymnasium as gym
import numpy as np

from . import Simulation
from . import envs  # noqa: F401  (registers the environments)

IDS = {"quarter_car": "wishbone/QuarterCar-v0", "corner": "wishbone/Corner-v0", "car": "wishbone/Car-v0"}


def _rate(fn, seconds):
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        n += fn()
    return n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description="Wishbone's Python overhead beside its own stepping")
    ap.add_argument("--seconds", type=float, default=2.0, help="time per measurement, s")
    a = ap.parse_args()
    print(f"{'plant':<12}{'library loop':>14}{'python step':>14}{'env':>14}{'vector env':>14}   (physics steps/s)")
    for model, env_id in IDS.items():
        env = gym.make(env_id, duration_s=10.0).unwrapped
        sim: Simulation = env._sim
        m = len(sim.actuators)
        zero = [0.0] * m
        chunk = {"quarter_car": 2000, "corner": 200, "car": 20}[model]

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

        env.reset(seed=1)

        def envstep():
            _, _, term, trunc, _ = env.step(np.zeros(m))
            if term or trunc:
                env.reset()
            return env.decimation

        r_lib = _rate(lib, a.seconds)
        r_py = _rate(py, a.seconds)
        r_env = _rate(envstep, a.seconds)
        r_vec = float("nan")
        if model == "quarter_car":
            venv = gym.make_vec(env_id, num_envs=256, vectorization_mode="vector_entry_point")
            venv.reset(seed=1)
            act = np.zeros((256, 1))
            r_vec = _rate(lambda: (venv.step(act), 256 * 10)[1], a.seconds)
            venv.close()
        print(f"{model:<12}{r_lib:>14.4g}{r_py:>14.4g}{r_env:>14.4g}{r_vec:>14.4g}")
        print(f"{'':<12}{'1':>14}{r_py / r_lib:>14.3f}{r_env / r_lib:>14.3f}{r_vec / r_lib:>14.3f}   (ratio to the loop)")
        env.close()


if __name__ == "__main__":
    main()
