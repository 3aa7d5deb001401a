#!/usr/bin/env python3
"""Independent reference solutions of the lumped models, written from their free-body
diagrams (not from wishbone's code) and integrated with scipy's solve_ivp (DOP853,
rtol 1e-10, atol 1e-12). Writes the CSV fixtures in tests/reference/fixtures/, which are
committed; the Rust tests hold wishbone's results to them.

    python3 tests/reference/lumped_reference.py

Conventions as in wishbone: z up from the free-length position, gravity included, results
reported from the static equilibrium; pitch positive nose down, roll positive left side up.
"""
import csv
import math
import os

import numpy as np
from scipy.integrate import solve_ivp

G = 9.81
OPTS = dict(method="DOP853", rtol=1e-10, atol=1e-12)
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "fixtures")


def write(name, header, rows):
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, name), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow(["%.12g" % v for v in r])


def cosine_bump(xi, h, at, length):
    """(1 - cos) bump: height and slope dz/dxi."""
    if xi <= at or xi >= at + length:
        return 0.0, 0.0
    p = 2 * math.pi * (xi - at) / length
    return 0.5 * h * (1 - math.cos(p)), 0.5 * h * math.sin(p) * 2 * math.pi / length


def half_sine(t, h, at, length):
    if t <= at or t >= at + length:
        return 0.0
    return h * math.sin(math.pi * (t - at) / length)


# --- Seed 001: quarter car, 0.1 m step at t = 1 s ----------------------------------------
def quarter_step():
    mb, mw, k, c, kt, ct = 241.5, 41.5, 6000.0, 1000.0, 14000.0, 1500.0
    h, t0, T = 0.1, 1.0, 10.0

    def rhs(t, x, zr):
        zb, vb, zw, vw = x
        fs = k * (zw - zb) + c * (vw - vb)      # suspension force, up on the body
        ft = kt * (zr - zw) + ct * (0.0 - vw)   # tyre force, up on the wheel (road still)
        return [vb, (fs - mb * G) / mb, vw, (-fs + ft - mw * G) / mw]

    # Static equilibrium: the tyre carries both masses, the spring the body.
    zw0 = -(mb + mw) * G / kt
    zb0 = zw0 - mb * G / k
    x0 = [zb0, 0.0, zw0, 0.0]
    te = np.round(np.arange(0.0, T + 1e-9, 0.01), 10)
    a = solve_ivp(rhs, (0, t0), x0, t_eval=te[te <= t0], args=(0.0,), **OPTS)
    # The road velocity is h·δ(t − t0): the tyre damper gives the wheel an impulse ct·h.
    x1 = a.y[:, -1].copy()
    x1[3] += ct * h / mw
    b = solve_ivp(rhs, (t0, T), x1, t_eval=te[te > t0], args=(h,), **OPTS)
    rows = []
    for t, x in list(zip(a.t, a.y.T)) + list(zip(b.t, b.y.T)):
        rows.append([t, x[0] - zb0, x[1], x[2] - zw0, x[3]])
    write("seed001_step.csv", ["time_s", "body_z_m", "body_vz_mps", "wheel_z_m", "wheel_vz_mps"], rows)


# --- The quarter car with characteristics at the wheel: scenes/quarter_car_stops.toml ----
def pwl(rows, x):
    """Piecewise-linear through the rows, extended along the end segments."""
    xs = [r[0] for r in rows]
    i = 1
    while i < len(xs) - 1 and x > xs[i]:
        i += 1
    (x0, f0), (x1, f1) = rows[i - 1], rows[i]
    return f0 + (f1 - f0) * (x - x0) / (x1 - x0)


def quarter_stops():
    mb, mw, kt, ct = 350.0, 40.0, 200000.0, 100.0
    spring = [(-0.1, -1800.0), (0.0, 0.0), (0.05, 1000.0), (0.1, 2400.0)]
    bump = [(0.0, 0.0), (0.1, 150.0), (0.5, 450.0), (1.5, 900.0)]
    rebound = [(0.0, 0.0), (0.1, 300.0), (1.0, 1200.0), (2.0, 1700.0)]
    stop = [(0.0, 0.0), (0.01, 800.0), (0.02, 3000.0), (0.03, 8000.0)]
    c_bump, c_reb, k_reb = 0.04, 0.06, 150000.0
    h, at, length, T = 0.12, 0.2, 0.1, 2.0
    W = (mb + mw) * G

    def road(t):
        if t <= at or t >= at + length:
            return 0.0, 0.0
        p = 2 * math.pi * (t - at) / length
        return 0.5 * h * (1 - math.cos(p)), 0.5 * h * math.sin(p) * 2 * math.pi / length

    def rhs(t, x):
        zb, vb, zw, vw = x  # from the static position, up
        s, v = zw - zb, vw - vb  # compression and its rate
        f = pwl(spring, s)
        f += pwl(bump, v) if v >= 0 else -pwl(rebound, -v)
        if s > c_bump:
            f += pwl(stop, s - c_bump)
        if -s > c_reb:
            f -= k_reb * (-s - c_reb)
        zr, vr = road(t)
        ft = max(0.0, W + kt * (zr - zw) + ct * (vr - vw))
        return [vb, f / mb, vw, (-f + ft - W) / mw]

    te = np.round(np.arange(0.0, T + 1e-9, 0.001), 10)
    rows = []
    x = [0.0, 0.0, 0.0, 0.0]
    for a, b in [(0.0, at), (at, at + length), (at + length, T)]:
        sel = te[(te >= a) & (te <= b)] if a == 0.0 else te[(te > a) & (te <= b)]
        r = solve_ivp(rhs, (a, b), x, t_eval=sel, max_step=2e-4, **OPTS)
        for t, y in zip(r.t, r.y.T):
            rows.append([t, y[0], y[1], y[2], y[3]])
        assert abs(r.t[-1] - b) < 1e-12  # each piece ends on a sample: the next starts there
        x = r.y[:, -1]
    write("quarter_stops.csv", ["time_s", "body_z_m", "body_vz_mps", "wheel_z_m", "wheel_vz_mps"], rows)


# --- Seed 003: half car (2-DOF) on a bump with a braking pulse --------------------------
def half_car_bump():
    M, I, Lf, Lr = 1200.0, 2100.0, 0.9, 1.2
    kf, kr, cf, cr, n, hcg = 28000.0, 21000.0, 2500.0, 2000.0, 2.0, 0.5
    v, hb, at, length = 10.0, 0.02, 10.0, 1.0
    T = 6.0

    def rhs(t, x):
        Z, vZ, th, vth = x
        zf, szf = cosine_bump(v * t, hb, at, length)
        zr, szr = cosine_bump(v * t - (Lf + Lr), hb, at, length)
        Ff = n * kf * (zf - (Z - Lf * th)) + n * cf * (v * szf - (vZ - Lf * vth))
        Fr = n * kr * (zr - (Z + Lr * th)) + n * cr * (v * szr - (vZ + Lr * vth))
        ax = half_sine(t, -2.943, 3.0, 1.5)
        My = -M * hcg * ax  # tyre forces at the ground, h below the CG
        return [vZ, (Ff + Fr - M * G) / M, vth, (-Lf * Ff + Lr * Fr + My) / I]

    # Equilibrium: Ff + Fr = M g and Lf Ff = Lr Fr.
    Ff0 = M * G * Lr / (Lf + Lr)
    Fr0 = M * G * Lf / (Lf + Lr)
    zf0 = -Ff0 / (n * kf)  # body height over each axle
    zr0 = -Fr0 / (n * kr)
    th0 = (zr0 - zf0) / (Lf + Lr)
    Z0 = zf0 + Lf * th0
    te = np.round(np.arange(0.0, T + 1e-9, 0.01), 10)
    s = solve_ivp(rhs, (0, T), [Z0, 0.0, th0, 0.0], t_eval=te, max_step=1e-3, **OPTS)
    rows = [[t, x[0] - Z0, x[1], x[2] - th0, x[3]] for t, x in zip(s.t, s.y.T)]
    write("halfcar_bump.csv", ["time_s", "body_z_m", "body_vz_mps", "pitch_rad", "pitch_rate_radps"], rows)


# --- Seed 000: 7-DOF full car, a bump under the left wheels ------------------------------
def full_car_bump():
    M, Ixx, Iyy, a, b = 1460.0, 460.0, 2460.0, 1.011, 1.803
    tf = tr = 1.52
    ks = [19960.0, 19960.0, 17500.0, 17500.0]
    cs = [1290.0, 1290.0, 1620.0, 1620.0]
    mu = [40.0, 40.0, 35.5, 35.5]
    kt = [175500.0] * 4
    xy = [(a, tf / 2), (a, -tf / 2), (-b, tr / 2), (-b, -tr / 2)]
    v, hb, at, length = 10.0, 0.05, 5.0, 1.0
    T = 4.0

    def road(t, i):
        if xy[i][1] < 0:  # the bump is under the left track only
            return 0.0, 0.0
        xi = v * t + (xy[i][0] - a)  # front axle at v t, rear a + b behind
        z, s = cosine_bump(xi, hb, at, length)
        return z, v * s

    def rhs(t, x):
        Z, th, ph = x[0], x[1], x[2]
        zw = x[3:7]
        vZ, vth, vph = x[7], x[8], x[9]
        vw = x[10:14]
        acc = np.zeros(7)
        FZ = -M * G
        My = 0.0
        Mx = 0.0
        for i in range(4):
            xi, yi = xy[i]
            zb = Z - xi * th + yi * ph
            vb = vZ - xi * vth + yi * vph
            F = ks[i] * (zw[i] - zb) + cs[i] * (vw[i] - vb)  # up on the body
            zr, _ = road(t, i)
            Ft = kt[i] * (zr - zw[i])
            FZ += F
            My += -xi * F
            Mx += yi * F
            acc[3 + i] = (-F + Ft - mu[i] * G) / mu[i]
        acc[0] = FZ / M
        acc[1] = My / Iyy
        acc[2] = Mx / Ixx
        return np.concatenate([x[7:14], acc])

    # Equilibrium by Newton on the static equations (linear: one solve of K q = Q_g).
    def static_res(q):
        x = np.concatenate([q, np.zeros(7)])
        return rhs(0.0, x)[7:14]

    q = np.zeros(7)
    J = np.zeros((7, 7))
    r0 = static_res(q)
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = 1e-3
        J[:, j] = (static_res(q + dq) - r0) / 1e-3
    q = q - np.linalg.solve(J, r0)
    te = np.round(np.arange(0.0, T + 1e-9, 0.01), 10)
    s = solve_ivp(rhs, (0, T), np.concatenate([q, np.zeros(7)]), t_eval=te, max_step=1e-3, **OPTS)
    rows = []
    for t, x in zip(s.t, s.y.T):
        d = x[:7] - q
        rows.append([t, d[0], d[1], d[2], d[3], d[4], d[5], d[6]])
    write(
        "fullcar_bump.csv",
        ["time_s", "body_z_m", "pitch_rad", "roll_rad", "fl_wheel_z_m", "fr_wheel_z_m", "rl_wheel_z_m", "rr_wheel_z_m"],
        rows,
    )


# --- Seed 000's car with tyre damping, anti-roll bars and a skyhook per corner -----------
def full_car_arb_skyhook():
    """The 7-DOF of full_car_bump with c_t = 500 N·s/m per tyre (on the road velocity too),
    anti-roll bars of 20000 and 10000 N·m/rad (front, rear) and an ideal skyhook actuator
    of 1500 N·s/m at each corner, sampled and held over each 1 ms step as a digital
    controller is: f_a,i = −c_sky · (vertical velocity of the body over corner i) at the
    start of the step, pushing the body up and the wheel down.

    An anti-roll bar of K N·m/rad twists by the left-right difference of the corner
    deflections over the track, (δ_l − δ_r)/t with δ_i = z_body,i − z_wheel,i: its energy
    is ½ K ((δ_l − δ_r)/t)², so it pushes the left body corner down and the left wheel up
    with K (δ_l − δ_r)/t², and the right side the other way."""
    M, Ixx, Iyy, a, b = 1460.0, 460.0, 2460.0, 1.011, 1.803
    tf = tr = 1.52
    ks = [19960.0, 19960.0, 17500.0, 17500.0]
    cs = [1290.0, 1290.0, 1620.0, 1620.0]
    mu = [40.0, 40.0, 35.5, 35.5]
    kt = [175500.0] * 4
    ct = 500.0
    karb = [(20000.0, tf, 0, 1), (10000.0, tr, 2, 3)]
    csky = 1500.0
    xy = [(a, tf / 2), (a, -tf / 2), (-b, tr / 2), (-b, -tr / 2)]
    v, hb, at, length = 10.0, 0.05, 5.0, 1.0
    T, dt = 4.0, 1e-3

    def road(t, i):
        if xy[i][1] < 0:
            return 0.0, 0.0
        z, s = cosine_bump(v * t + (xy[i][0] - a), hb, at, length)
        return z, v * s

    def corner(x, i):
        xi, yi = xy[i]
        return x[0] - xi * x[1] + yi * x[2], x[7] - xi * x[8] + yi * x[9]

    def rhs(t, x, fa):
        zw, vw = x[3:7], x[10:14]
        F = np.zeros(4)  # up on the body corner, down on the wheel
        for i in range(4):
            zb, vb = corner(x, i)
            F[i] = ks[i] * (zw[i] - zb) + cs[i] * (vw[i] - vb) + fa[i]
        for K, t_, l, r in karb:
            dl = corner(x, l)[0] - zw[l]
            dr = corner(x, r)[0] - zw[r]
            f = K * (dl - dr) / t_ ** 2
            F[l] -= f
            F[r] += f
        acc = np.zeros(7)
        acc[0] = (F.sum() - M * G) / M
        acc[1] = sum(-xy[i][0] * F[i] for i in range(4)) / Iyy
        acc[2] = sum(xy[i][1] * F[i] for i in range(4)) / Ixx
        for i in range(4):
            zr, vr = road(t, i)
            Ft = kt[i] * (zr - zw[i]) + ct * (vr - vw[i])
            acc[3 + i] = (-F[i] + Ft - mu[i] * G) / mu[i]
        return np.concatenate([x[7:14], acc])

    # Static equilibrium: the equations are linear in the positions; solve K q = Q_g.
    def static_res(q):
        return rhs(0.0, np.concatenate([q, np.zeros(7)]), np.zeros(4))[7:14]

    r0 = static_res(np.zeros(7))
    J = np.zeros((7, 7))
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = 1e-3
        J[:, j] = (static_res(dq) - r0) / 1e-3
    q = -np.linalg.solve(J, r0)
    x = np.concatenate([q, np.zeros(7)])
    n = int(round(T / dt))
    rows = []
    every = 10
    fa = [0.0] * 4  # the force held over the step that just ended (none before t = 0)
    for k in range(n + 1):
        t = k * dt
        if k % every == 0:
            d = x[:7] - q
            rows.append([t, d[0], x[7], d[1], x[8], d[2], x[9], d[3], d[4], d[5], d[6], fa[0]])
        if k == n:
            break
        fa = [-csky * corner(x, i)[1] for i in range(4)]
        s = solve_ivp(rhs, (t, t + dt), x, args=(fa,), **OPTS)
        x = s.y[:, -1]
    write(
        "fullcar_arb_skyhook.csv",
        ["time_s", "body_z_m", "body_vz_mps", "pitch_rad", "pitch_rate_radps", "roll_rad",
         "roll_rate_radps", "fl_wheel_z_m", "fr_wheel_z_m", "rl_wheel_z_m", "rr_wheel_z_m",
         "fl_actuator_force_n"],
        rows,
    )


# --- The 4-DOF half car (seed 003 with axle masses) on the half car's bump and pulse ------
def half_car_4dof():
    """Seed 003's body on two axles of n = 2 wheels: each axle of mass n·m_u hangs on its
    suspensions (n k, n c) and stands on its tyres (n k_t, n c_t); the braking pulse puts the
    pitch moment −M h a_x on the body (the tyres' longitudinal forces act h below the CG)."""
    M, I, Lf, Lr = 1200.0, 2100.0, 0.9, 1.2
    kf, kr, cf, cr, n, hcg = 28000.0, 21000.0, 2500.0, 2000.0, 2.0, 0.5
    muf = mur = 40.0
    kt, ct = 200000.0, 300.0
    v, hb, at, length = 10.0, 0.02, 10.0, 1.0
    T = 6.0

    def rhs(t, x):
        Z, vZ, th, vth, zf, vf, zr_, vr_ = x
        rf, srf = cosine_bump(v * t, hb, at, length)
        rr, srr = cosine_bump(v * t - (Lf + Lr), hb, at, length)
        Ff = n * kf * (zf - (Z - Lf * th)) + n * cf * (vf - (vZ - Lf * vth))
        Fr = n * kr * (zr_ - (Z + Lr * th)) + n * cr * (vr_ - (vZ + Lr * vth))
        Tf = n * kt * (rf - zf) + n * ct * (v * srf - vf)
        Tr = n * kt * (rr - zr_) + n * ct * (v * srr - vr_)
        My = -M * hcg * half_sine(t, -2.943, 3.0, 1.5)
        return [vZ, (Ff + Fr - M * G) / M, vth, (-Lf * Ff + Lr * Fr + My) / I,
                vf, (-Ff + Tf - n * muf * G) / (n * muf), vr_, (-Fr + Tr - n * mur * G) / (n * mur)]

    # Equilibrium: tyres carry axle and body shares; suspensions the body's shares.
    Ff0, Fr0 = M * G * Lr / (Lf + Lr), M * G * Lf / (Lf + Lr)
    zf0 = -(Ff0 + n * muf * G) / (n * kt)
    zr0 = -(Fr0 + n * mur * G) / (n * kt)
    bf = zf0 - Ff0 / (n * kf)  # body height over each axle
    br = zr0 - Fr0 / (n * kr)
    th0 = (br - bf) / (Lf + Lr)
    Z0 = bf + Lf * th0
    x0 = [Z0, 0.0, th0, 0.0, zf0, 0.0, zr0, 0.0]
    te = np.round(np.arange(0.0, T + 1e-9, 0.01), 10)
    s = solve_ivp(rhs, (0, T), x0, t_eval=te, max_step=1e-3, **OPTS)
    rows = [[t, x[0] - Z0, x[1], x[2] - th0, x[3], x[4] - zf0, x[6] - zr0] for t, x in zip(s.t, s.y.T)]
    write("halfcar4_bump.csv",
          ["time_s", "body_z_m", "body_vz_mps", "pitch_rad", "pitch_rate_radps", "front_wheel_z_m", "rear_wheel_z_m"],
          rows)


if __name__ == "__main__":
    quarter_step()
    half_car_bump()
    full_car_bump()
    full_car_arb_skyhook()
    quarter_stops()
    half_car_4dof()
    print("fixtures written to", OUT)
