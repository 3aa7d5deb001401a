"""A linear policy for the multibody corner environment, trained by basic random search (ARS,
Mania et al. 2018) — no GPU or deep-learning stack, about a minute on two cores.

    python python/examples/random_search_corner.py [--iterations 30] [--episode-s 1.0]

The policy is a = clip(θ · o / scale, −1, 1), o the environment's observation (body
acceleration and velocity, wheel velocity, deflection, tyre-load change), each scaled by a
fixed typical size, and a the action: the force as a fraction of the actuator's limit. Each iteration tries ±δ along random directions on the same road seeds and steps θ
along the better ones. Prints the return of passive (θ = 0) and of the trained policy on
roads it did not train on.
"""

import argparse
import sys

import gymnasium as gym
import numpy as np

import wishbone.envs  # noqa: F401  (registers the environments)

SCALE = np.array([5.0, 0.2, 0.5, 0.02, 500.0])  # m/s², m/s, m/s, m, N


def episode(env, theta, seed):
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        # The action is the force as a fraction of the actuator's limit (max_force_n).
        u = np.clip(theta @ (obs / SCALE), -1.0, 1.0)
        obs, r, term, trunc, _ = env.step(np.array([u]))
        total += r
        if term or trunc:
            return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--directions", type=int, default=8)
    ap.add_argument("--episode-s", type=float, default=1.0)
    args = ap.parse_args()
    env = gym.make("wishbone/Corner-v0", duration_s=args.episode_s, road_class="C", speed_kmh=72.0)
    rng = np.random.default_rng(0)
    theta = np.zeros(len(SCALE))
    step, delta, top = 0.02, 0.05, max(1, args.directions // 2)
    for it in range(args.iterations):
        seeds = [int(s) for s in rng.integers(0, 10_000, size=2)]
        dirs = rng.standard_normal((args.directions, len(theta)))
        plus = np.array([np.mean([episode(env, theta + delta * d, s) for s in seeds]) for d in dirs])
        minus = np.array([np.mean([episode(env, theta - delta * d, s) for s in seeds]) for d in dirs])
        best = np.argsort(-np.maximum(plus, minus))[:top]
        sigma = np.std(np.concatenate([plus[best], minus[best]])) + 1e-12
        theta = theta + step / (top * sigma) * ((plus[best] - minus[best]) @ dirs[best])
        if it % 5 == 0 or it == args.iterations - 1:
            print(f"iteration {it:3d}: mean return of the tries {np.mean(np.concatenate([plus, minus])):9.3f}")
    test = range(50_000, 50_005)
    passive = np.mean([episode(env, np.zeros_like(theta), s) for s in test])
    trained = np.mean([episode(env, theta, s) for s in test])
    print("θ (per scaled observation):", np.array2string(theta, precision=3))
    print(f"return on 5 unseen roads: passive {passive:.3f}, trained linear policy {trained:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
