"""Calls of the Python API drawn from its vocabulary, run one after another and reported line
by line (the child process of ``test_fuzz.py``, which watches it for hangs and crashes):

    python fuzz_api.py ROOT SEED CASES OUT_DIR

Each case is one call — a batch function, a ``Simulation`` built and stepped, an environment
made (single or vectorised), reset and stepped — with arguments drawn from what the API takes:
the shipped scenes, corners, car and studies (and each where another is expected, and paths
that are no file), overrides of the scene keys at their edges, counts and numbers at the edges
(0, -1, 10**9, 10**30, 2.5, NaN, ∞, 1e308, a bool, a string, None), forces, signal indices,
seeds, the environments' keyword arguments. Before each call the child prints
``START i <call>``, after it ``END i <seconds> <outcome>``: ``ok``, ``raised <type>: <first
line>`` or ``bad <what>`` for a call that returned something it should not (a non-finite
number where the call gives physics, an observation outside its space). Runs are kept short:
a scene runs 0.05 s unless the drawn override sets its duration, an environment 0.2 s.
"""

from __future__ import annotations

import math
import os
import random
import sys
import time
import traceback

import numpy as np


def main() -> int:
    root, seed, cases, out_dir = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    os.chdir(root)
    import gymnasium as gym

    import wishbone
    import wishbone.envs  # noqa: F401

    rng = random.Random(seed)
    nan, inf = float("nan"), float("inf")

    scenes = [
        "scenes/quarter_car_bump.toml",
        "scenes/default.toml",
        "scenes/seed002_wishbone_bump.toml",
        "scenes/seed003_halfcar_4dof.toml",
        "scenes/seed000_fullcar.toml",
        "scenes/car_bump_one_side.toml",
    ]
    urdfs = [
        "urdf/quarter_car_double_wishbone.urdf",
        "urdf/corner_separate_damper.urdf",
        "urdf/seed002_double_wishbone.urdf",
    ]
    others = ["cars/passenger.toml", "studies/bump_steer.toml", "studies/roll_centre.toml"]
    bad_paths = ["scenes/missing.toml", "scenes", "", "README.md", 5, None, ["scenes/default.toml"]]
    paths = scenes + urdfs + others + bad_paths

    counts = [0, 1, 2, 10, 33, -1, 10**9, 10**30, 2.5, nan, inf, True, None, "3", [], np.int64(7)]
    floats = [0.0, 0.05, -0.05, 1.0, -1.0, 2.5, nan, inf, -inf, 1e308, -1e-300, 10**30, True, None, "x", np.float64(0.1)]
    overrides = [
        None,
        {},
        {"sim.duration_s": 0.05},
        {"sim.duration_s": 0},
        {"sim.duration_s": -1},
        {"sim.duration_s": nan},
        {"sim.duration_s": inf},
        {"sim.duration_s": 1e308},
        {"sim.dt_s": 0},
        {"sim.dt_s": nan},
        {"sim.dt_s": 1.0},
        {"sim.dt_s": -0.001},
        {"sim.output_dt_s": 0.0015},
        {"road.height_m": 1e308},
        {"road.height_m": nan},
        {"road.height_m": 0.5},
        {"road.speed_kmh": 0},
        {"road.seed": -1},
        {"road.seed": 10**30},
        {"road.type": "nope"},
        {"model.sprung_mass_kg": 0},
        {"model.sprung_mass_kg": -1},
        {"model.sprung_mass_kg": 1e308},
        {"model.type": "car"},
        {"nope.key": 1},
        {"sim": 3},
        {"": 1},
        ["sim.duration_s=0.05"],
        ["garbage"],
        ["sim.duration_s"],
        "sim.duration_s=0.05",
        5,
    ]
    forces = [None, [0.0], [100.0], [1e308], [nan], [inf], [0.0, 0.0, 0.0, 0.0], [1.0, 2.0], 5, "x", [[1.0]], np.zeros(1), []]
    env_ids = ["wishbone/QuarterCar-v0", "wishbone/Corner-v0", "wishbone/Car-v0"]
    env_kwargs = {
        "duration_s": [0.2, 0.05, 0, -1, nan, inf, 1e308, "1", None],
        "decimation": [1, 10, 7, 0, -1, 2.5, 10**9, True],
        "max_force_n": [2000.0, 0, -1, nan, inf, 1e308],
        "travel_limit_m": [0.08, 0, -1, nan, 1e-9],
        "preview_s": [(), (0.05,), (-1,), ("a",), None, (1e308,), (nan,)],
        "w_comfort": [1.0, -1, nan, "x"],
        "w_effort": [0.0, 1e308, inf],
        "road_class": ["C", "A", "H", "Z", "", 3, None],
        "speed_kmh": [60.0, 0, -1, nan, 1e308, 1e-9],
        "normalize_obs": [True, False],
        "handling": [True, False, 1, "yes", None],
        "drive": [True, False, 0],
        "max_steer_rad": [1.57, 0, -1, nan, inf, 1e308],
        "max_drive_n": [5000.0, 0, nan, 1e308],
        "lane_limit_m": [1.75, 0, 1e-9, nan],
        "w_lane": [1.0, -1, nan],
    }
    num_envs = [1, 2, 3, 0, -1, 10**9, 10**30, 2.5, True, "2", None]
    seeds = [None, 0, 1, -1, 2**40, 2.5, "s"]
    out_paths = [None, os.path.join(out_dir, "out.urdf"), out_dir, "/nonexistent/dir/x.urdf"]
    travels = [(-0.08, 0.08), (0.1, -0.1), (nan, 1.0), (-1e308, 1e308), (0.0, 0.0), (-1.0, 1.0), "x", None, (1, 2, 3)]
    racks = [None, (-0.03, 0.03), (0.0, 0.0), (nan, nan), (-1e308, 1e308), (-0.3, 0.3)]

    def pick(v):
        return v[rng.randrange(len(v))]

    def draw(good, edge, p_good=0.6):
        """A value that the call takes (``good``, most often) or one at an edge."""
        return pick(good) if rng.random() < p_good else pick(edge)

    def short(ov):
        """The drawn override with a 0.05 s run unless it sets the duration itself."""
        if ov is None:
            return {"sim.duration_s": 0.05}
        if isinstance(ov, dict) and "sim.duration_s" not in ov:
            return {"sim.duration_s": 0.05, **ov}
        if isinstance(ov, list) and not any(str(s).startswith("sim.duration_s") for s in ov):
            return ["sim.duration_s=0.05", *ov]
        return ov

    def finite_frame(df, what):
        num = df.select_dtypes(include=[np.number])
        if np.isinf(num.to_numpy()).any():
            return f"{what}: an infinite value"
        for c in num.columns:
            if c == "time_s" and not np.isfinite(num[c]).all():
                return f"{what}: a non-finite time"
            if c.endswith("az_mps2") and (np.abs(num[c].fillna(0.0)) > 1e5).any():
                return f"{what}: {c} beyond 1e5 m/s²"
        return None

    def finite_tree(x, what):
        if isinstance(x, float) and math.isinf(x):
            return f"{what}: an infinite number"
        if isinstance(x, dict):
            for k, v in x.items():
                r = finite_tree(v, f"{what}.{k}")
                if r:
                    return r
        if isinstance(x, (list, tuple)):
            for i, v in enumerate(x):
                r = finite_tree(v, f"{what}[{i}]")
                if r:
                    return r
        return None

    def sim_state(sim):
        if not np.all(np.isfinite(sim.values)):
            return "Simulation: a non-finite signal after a step that raised nothing"
        return None

    def batch_call():
        f = pick(["simulate", "metrics", "cases", "compare", "assemble", "kinematics", "check", "design"])
        right = {"assemble": ["cars/passenger.toml"], "design": others[1:], "check": urdfs, "kinematics": urdfs}
        p = draw(right.get(f, scenes), paths)
        if f in ("simulate", "metrics", "cases", "compare"):
            ov = short(draw([None, {}], overrides, 0.4))
            desc = f"wishbone.{f}({p!r}, {ov!r})"

            def run():
                r = getattr(wishbone, f)(p, ov)
                if f in ("simulate", "metrics"):
                    return finite_frame(r, f)
                if f == "compare":
                    return finite_frame(r[0], f) or finite_tree(r[1], f)
                return None

            return desc, run
        if f in ("assemble", "design"):
            o = pick(out_paths)
            desc = f"wishbone.{f}({p!r}, {o!r})"
            return desc, lambda: finite_tree(getattr(wishbone, f)(p, o), f)
        if f == "check":
            return f"wishbone.check({p!r})", lambda: finite_tree(wishbone.check(p), f)
        t = draw([(-0.08, 0.08), (-0.05, 0.03)], travels)
        n = draw([2, 5, 33], counts)
        rk = draw([None, None, (-0.03, 0.03)], racks)
        at = draw([0.0, 0.02, -0.03], floats)
        desc = f"wishbone.kinematics({p!r}, travel={t!r}, points={n!r}, rack={rk!r}, at_travel={at!r})"
        return desc, lambda: finite_frame(wishbone.kinematics(p, travel=t, points=n, rack=rk, at_travel=at), f)

    def simulation_call():
        p = draw(scenes, scenes + urdfs[:1] + bad_paths[:2], 0.8)
        case = draw([None], [None, "passive", "skyhook", "nope", 5], 0.7)
        ov = short(draw([None, {}], overrides, 0.5))
        good_forces = [None, [0.0], [100.0], [-250.0]]
        steps = []
        for _ in range(rng.randrange(1, 5)):
            m = pick(["step", "run", "run_watch", "reset", "road_ahead", "getitem", "values"])
            if m == "step":
                steps.append(("step", (draw(good_forces, forces),)))
            elif m == "run":
                steps.append(("run", (draw([1, 10, 40], counts), draw(good_forces, forces))))
            elif m == "run_watch":
                steps.append(("run_watch", (draw([1, 10, 40], counts), draw(good_forces, forces), pick([[], [0], [-1], [10**6], ["a"]]), pick([[], [0.0], [nan], [1, 2, 3]]))))
            elif m == "reset":
                steps.append(("reset", (draw([None, 1, 7], seeds),)))
            elif m == "road_ahead":
                steps.append(("road_ahead", (draw([0.0, 0.05, 0.1], floats),)))
            elif m == "getitem":
                steps.append(("getitem", (pick(["body_az_mps2", "nope", 5, None]),)))
            else:
                steps.append(("values", ()))
        desc = f"wishbone.Simulation({p!r}, case={case!r}, overrides={ov!r}) then {steps!r}"

        def run():
            sim = wishbone.Simulation(p, case=case, overrides=ov)
            for m, args in steps:
                if m == "getitem":
                    sim[args[0]]
                elif m == "values":
                    sim.values, sim.signals, sim.time, sim.steps_left, sim.forces
                elif m == "road_ahead":
                    r = sim.road_ahead(*args)
                    if np.isinf(r).any():
                        return "road_ahead: an infinite height"
                else:
                    getattr(sim, m)(*args)
                    if m in ("step", "run", "run_watch"):
                        bad = sim_state(sim)
                        if bad:
                            return bad
            return None

        return desc, run

    def env_call():
        env_id = pick(env_ids)
        vec = rng.random() < 0.35
        kw = {"duration_s": 0.2}
        for _ in range(pick([0, 0, 1, 2])):
            k = pick(list(env_kwargs))
            kw[k] = draw(env_kwargs[k][:2], env_kwargs[k], 0.5)
        if not vec and rng.random() < 0.1:
            kw["scene"] = pick(["scenes/default.toml", "scenes/missing.toml", "cars/passenger.toml"])
        n = draw([1, 2, 3], num_envs) if vec else None
        seed = draw([None, 0, 1, 2**40], seeds, 0.8)
        actions = [draw(["sample", "sample", [0.5]], ["sample", [0.0], [1.0], [-1.0], [2.0], [nan], [inf], "zeros4", "x", None, [[0.0]]])
                   for _ in range(rng.randrange(0, 6))]
        desc = (f"gym.make_vec({env_id!r}, num_envs={n!r}, vectorization_mode='vector_entry_point', **{kw!r})" if vec
                else f"gym.make({env_id!r}, **{kw!r})") + f" then reset(seed={seed!r}) and steps {actions!r}"

        def run():
            if vec:
                env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
                space, obs_space = env.single_action_space, env.single_observation_space
            else:
                env = gym.make(env_id, **kw)
                space, obs_space = env.action_space, env.observation_space
            try:
                obs, _ = env.reset(seed=seed)
                rows = obs if vec else [obs]
                if not all(r in obs_space for r in rows):
                    return "reset: an observation outside the observation space"
                for a in actions:
                    if a == "sample":
                        a = env.action_space.sample()
                    elif a == "zeros4":
                        a = np.zeros(4)
                    obs, rew, term, trunc, _ = env.step(a)
                    rows = obs if vec else [obs]
                    if not all(r in obs_space for r in rows):
                        return "step: an observation outside the observation space"
                    if not np.all(np.isfinite(rew)):
                        return "step: a non-finite reward"
                    if not vec and (term or trunc):
                        env.reset()
            finally:
                env.close()
            return None

        return desc, run

    # A clear refusal: ours, a divergence, Python's own for a wrong type or an integer no count
    # holds, or Gymnasium's own checks (its seeding refuses a seed that is not an int ≥ 0).
    allowed = (wishbone.WishboneError, wishbone.DivergedError, TypeError, ValueError, KeyError, OverflowError, gym.error.Error)
    for i in range(cases):
        kind = rng.random()
        desc, run = batch_call() if kind < 0.4 else simulation_call() if kind < 0.7 else env_call()
        print(f"START {i} {desc}", flush=True)
        t0 = time.perf_counter()
        try:
            bad = run()
            outcome = f"bad {bad}" if bad else "ok"
        except allowed as e:
            first = str(e).splitlines()[0] if str(e) else ""
            lines = len(str(e).splitlines())
            name = "gymnasium.Error" if isinstance(e, gym.error.Error) else type(e).__name__
            outcome = f"raised {name}: {first}" + (f" [{lines} lines]" if lines > 1 else "")
            if isinstance(e, wishbone.WishboneError) and (lines != 1 or not first):
                outcome = f"bad a WishboneError of {lines} lines: {str(e)!r}"
        except BaseException as e:  # a panic (pyo3's PanicException), an internal error
            tb = traceback.format_exc().replace("\n", " | ")
            outcome = f"bad {type(e).__name__}: {e} :: {tb[-600:]}"
        print(f"END {i} {time.perf_counter() - t0:.3f} {outcome}", flush=True)
    print("DONE", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
