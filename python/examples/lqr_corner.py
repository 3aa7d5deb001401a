"""An LQR designed on the corner's equivalent 2-DOF, run on the 3D multibody corner against
passive and the built-in skyhook, over the default scene's 40 mm bump.

    python python/examples/lqr_corner.py [SCENE] [--plot lqr.png]

The 2-DOF is the one `wishbone compare` derives from the URDF (sprung and unsprung mass, the
effective wheel rate and damping, the tyre, the coilover's motion ratio). The LQR's state is
(suspension deflection, body velocity, tyre deflection, wheel velocity), its cost weighs body
acceleration, deflection and tyre deflection against the force at the wheel; the multibody
gives the same four quantities as signals, and the actuator along the coilover applies the
wheel force divided by the motion ratio. Needs numpy (and matplotlib for --plot).
"""

import argparse
import os
import sys

import numpy as np

import wishbone

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))


def expm(a):
    """Matrix exponential by scaling and squaring of a Taylor series (small matrices)."""
    s = max(0, int(np.ceil(np.log2(max(np.linalg.norm(a, 1), 1e-16)))) + 1)
    a = a / 2**s
    out, term = np.eye(len(a)), np.eye(len(a))
    for k in range(1, 20):
        term = term @ a / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def dlqr(a, b, q, r, n=None, iters=20000):
    """Discrete LQR gain for x' = A x + B u and cost Σ xᵀQx + 2xᵀNu + uᵀRu (Riccati iteration)."""
    n = np.zeros((len(a), b.shape[1])) if n is None else n
    p = q.copy()
    for _ in range(iters):
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a + n.T)
        p_next = q + a.T @ p @ a - (a.T @ p @ b + n) @ k
        if np.max(np.abs(p_next - p)) <= 1e-12 * np.max(np.abs(p)):
            return k
        p = p_next
    return k


def design(eq, dt, w_acc=1.0, w_defl=1e4, w_tyre=1e5, w_u=1e-6):
    ms, mu = eq["sprung_mass_kg"], eq["unsprung_mass_kg"]
    k, c = eq["effective_wheel_rate_n_per_m"], eq["wheel_damping_ns_per_m"]
    kt, ct = eq["tire_n_per_m"], eq["tire_damping_ns_per_m"]
    # x = (zs − zu, vs, zu − zr, vu), u = force at the wheel (N, pushes body up, wheel down).
    a = np.array([
        [0, 1, 0, -1],
        [-k / ms, -c / ms, 0, c / ms],
        [0, 0, 0, 1],
        [k / mu, c / mu, -kt / mu, -(c + ct) / mu],
    ])
    b = np.array([[0], [1 / ms], [0], [-1 / mu]])
    # Body acceleration a_s = C x + D u; cost w_acc a_s² + w_defl x1² + w_tyre x3² + w_u u².
    cz = a[1:2, :]
    dz = b[1:2, :]
    q = w_acc * cz.T @ cz + np.diag([w_defl, 0, w_tyre, 0])
    n = w_acc * cz.T @ dz
    r = w_acc * dz.T @ dz + w_u
    # Zero-order hold at the plant's step (the force is held over each step).
    m = np.zeros((5, 5))
    m[:4, :4], m[:4, 4:] = a * dt, b * dt
    e = expm(m)
    # Continuous cost weights used as the per-step ones times dt (fine at dt ≪ 1/f).
    return dlqr(e[:4, :4], e[:4, 4:], q * dt, r * dt, n * dt)


def run(scene, case, gain=None, ratio=1.0, limit=3000.0):
    sim = wishbone.Simulation(scene, case=case)
    idx = {s: sim.names.index(s) for s in ("susp_defl_m", "body_vz_mps", "wheel_z_m", "road_z_m", "wheel_vz_mps")}
    rows = [sim.values]
    for _ in range(int(round(sim.duration / sim.dt))):
        if gain is None:
            sim.step()
        else:
            v = sim.values
            x = np.array([v[idx["susp_defl_m"]], v[idx["body_vz_mps"]],
                          v[idx["wheel_z_m"]] - v[idx["road_z_m"]], v[idx["wheel_vz_mps"]]])
            f_wheel = float(-(gain @ x)[0])
            sim.step([np.clip(f_wheel / ratio, -limit, limit)])
        rows.append(sim.values)
    return sim.names, np.array(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "scenes", "default.toml"))
    ap.add_argument("--plot", help="write a PNG of body acceleration and deflection")
    args = ap.parse_args()
    _, summary = wishbone.compare(args.scene, {"sim.duration_s": 0.01})
    eq = summary["equivalent"]
    dt = wishbone.Simulation(args.scene).dt
    gain = design(eq, dt)
    print(f"2-DOF from the URDF: ms {eq['sprung_mass_kg']:.1f} kg, mu {eq['unsprung_mass_kg']:.1f} kg, "
          f"wheel rate {eq['effective_wheel_rate_n_per_m']:.0f} N/m, motion ratio {eq['motion_ratio']:.4f}")
    print("LQR gain (defl, v_body, tyre defl, v_wheel):", np.array2string(gain[0], precision=1))
    cases = wishbone.cases(args.scene)
    results = {}
    results["passive"] = run(args.scene, cases[0])
    if "skyhook" in cases:
        results["skyhook"] = run(args.scene, "skyhook")
    results["lqr"] = run(args.scene, cases[0], gain, ratio=eq["motion_ratio"])
    print(f"{'case':<10}{'rms a_body m/s²':>18}{'peak a_body':>14}{'peak defl mm':>14}{'rms ΔF_tyre N':>15}{'peak F_act N':>14}")
    for name, (names, x) in results.items():
        az, d = x[:, names.index("body_az_mps2")], x[:, names.index("susp_defl_m")]
        ft, fa = x[:, names.index("tire_force_n")], x[:, names.index("actuator_force_n")]
        print(f"{name:<10}{np.sqrt(np.mean(az**2)):>18.3f}{np.max(np.abs(az)):>14.3f}"
              f"{1e3 * np.max(np.abs(d)):>14.2f}{np.std(ft):>15.1f}{np.max(np.abs(fa)):>14.1f}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for name, (names, x) in results.items():
            t = np.arange(len(x)) * dt
            ax[0].plot(t, x[:, names.index("body_az_mps2")], label=name)
            ax[1].plot(t, 1e3 * x[:, names.index("susp_defl_m")], label=name)
        ax[0].set_ylabel("body acceleration, m/s²")
        ax[1].set_ylabel("deflection, mm")
        ax[1].set_xlabel("time, s")
        ax[0].legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print("plot:", args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
