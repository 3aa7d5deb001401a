#!/usr/bin/env python3
"""MuJoCo stepping an assembled car (`wishbone assemble CAR --urdf car.urdf`) natively, in its
own loop, for `wishbone bench --work-precision`'s car: no Python between its steps.

The tree, the loop closures (stiff `connect` equalities) and the springs and dampers (spatial
tendons) are mujoco_car.py's `build` (beside this file), written from the URDF, the `wb`
extension's reference (docs/src/reference/urdf.md) and MuJoCo's documentation. What
mujoco_car.py does in its Python callback is done here by MuJoCo's own elements:
- each <wb:tire> a vertical tendon spring-damper from the rim's lowest point (a site there at
  design on the wheel's upright) to a post (a mocap body) far below it (see DROP), as
  tests/reference/mujoco_corner.py's tyre: F = k·(z_post − z_cp) − c·ż_cp, two-sided (the trajectory's smallest tyre force says whether a tyre would have left
  the road: it must stay positive);
- each <wb:antirollbar> a fixed tendon over the two arms' hinge joints (the joints that carry
  its two links from the chassis), L = r₁·θ₁ − r₂·θ₂ with rᵢ the rise of the bar's point in
  the chassis frame per radian of its hinge at design (the hinge's axis × the lever from the
  hinge to the point, its vertical component), stiffness rate/lever², spring length 0: the
  bar's F = rate/lever²·(rise₁ − rise₂) linearised at design.
The car settles on level posts first (implicitfast at 1 ms for --settle s, then 0.3 s at the
run's integrator and step); time restarts at 0 from that state. At --at s the posts under the
chosen track step up --height m; a teleported mocap post has no velocity, so the tyre damper's
impulse c·height is applied to the wheel as a force over the next step.

    python3 tests/reference/mujoco_car_posts.py CAR.urdf --dt 1e-3 --integrator RK4 \
        --steps 3000 [--reps 3] [--height 0.02 --at 1 --track left] [--trajectory CSV]

Prints one JSON object: steps_per_s (1 ms of simulated time per wall second, best of --reps,
stepping only: mj_step with nstep from the settled state, the posts moved between), dof, the
bars' stiffness and coefficients, and with --trajectory the smallest tyre force (N) and the
largest loop gap (m) over it. The trajectory CSV on the 1 ms grid (every step when dt ≥ 1 ms):
time_s, heave_m (the chassis's centre of mass from the start), fl_susp_defl_m (the front left
wheel centre's height in the chassis frame from the start, negated: compression negative,
body − wheel), and the four tyre forces fl, fr, rl, rr (N).
"""
import argparse
import json
import math
import os
import sys
import time
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_car as mc  # noqa: E402

WB = mc.WB
CORNERS = ["fl", "fr", "rl", "rr"]
# The posts' depth below the wheels, m: a compressed tendon is an inverted pendulum (its
# horizontal stiffness −F/DROP would topple the free car at 1 m); at 10 km it is −0.4 N/m per
# tyre, an e-folding time of half a minute on the car, and the tendon's horizontal force at a
# wheel's few millimetres of sideways travel under a millinewton. Lengths stay resolved to
# 1e-12 m in double precision.
DROP = 1e4


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def native(urdf, dt, gravity, integrator):
    """The MJCF text with the tyres and bars as MuJoCo elements; the tyres (link, side) and the
    bars' linearisation."""
    xml, mtires, _, chassis = mc.build(urdf, dt, gravity, integrator)
    axis_of = {t["link"]: t["axis"] for t in mtires}
    root = ET.parse(urdf).getroot()
    _, parent_of, _, pose = mc.design_tree(root)
    mj = ET.fromstring(xml)
    bodies = {b.get("name"): b for b in mj.iter("body")}
    world = mj.find("worldbody")
    tendon = mj.find("tendon")
    tires = []
    for k, t in enumerate(root.findall(WB + "tire")):
        link = t.get("link")
        c = pose[link][0]
        name = CORNERS[k] if k < 4 else "t%d" % k
        # The tyre acts under the rim's lowest point (the centre less the radius along the
        # wheel plane's steepest descent), as wb:tire says: a site there at design on the
        # body that carries the wheel (its upright: on the spinning wheel a point below the
        # axis pushed up is an inverted pendulum about the spin axis). A camber or steer
        # change turns the site and that point alike, to first order.
        carrier = parent_of[link].find("parent").get("link")
        a = mc.qrot(pose[link][1], axis_of[link])
        down = [-a[0] * a[2], -a[1] * a[2], 1.0 - a[2] * a[2]]
        n = math.sqrt(sum(x * x for x in down))
        r = float(t.get("radius"))
        cp = [c[i] - r * down[i] / n for i in range(3)]
        cq, co = pose[carrier][1], pose[carrier][0]
        off = mc.qrot([cq[0], -cq[1], -cq[2], -cq[3]], [cp[i] - co[i] for i in range(3)])
        ET.SubElement(bodies[carrier], "site", name=name + "_hub",
                      pos="%.15g %.15g %.15g" % tuple(off))
        post = ET.SubElement(world, "body", name=name + "_post", mocap="true",
                             pos="%.15g %.15g %.15g" % (cp[0], cp[1], -DROP))
        ET.SubElement(post, "site", name=name + "_road", pos="0 0 0")
        # The tendon's length is z_cp − z_post (vertical, DROP long): the tyre's deflection
        # z_road − z_cp at rest length DROP.
        sp = ET.SubElement(tendon, "spatial", name=name + "_tyre",
                           stiffness="%.15g" % float(t.get("stiffness")),
                           springlength="%.15g" % DROP,
                           damping="%.15g" % float(t.get("damping") or 0.0))
        ET.SubElement(sp, "site", site=name + "_hub")
        ET.SubElement(sp, "site", site=name + "_road")
        tires.append(dict(name=name, link=link, left=c[1] > 0.0))
    bars = []
    for b in root.findall(WB + "antirollbar"):
        ch = b.get("chassis")
        up = mc.qrot(pose[ch][1], [0.0, 0.0, 1.0])
        coefs = []
        for link, xyz in ((b.get("link1"), b.get("xyz1")), (b.get("link2"), b.get("xyz2"))):
            j = parent_of[link]
            if j.get("type") not in ("revolute", "continuous") or j.find("parent").get("link") != ch:
                sys.exit("anti-roll bar %s: %s is not hinged to the chassis" % (b.get("name"), link))
            ax = mc.floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0")
            a = mc.qrot(pose[link][1], ax)
            p, o = mc.floats(xyz), pose[link][0]
            dp = cross(a, [p[i] - o[i] for i in range(3)])
            coefs.append((j.get("name"), sum(dp[i] * up[i] for i in range(3))))
        k = float(b.get("rate")) / float(b.get("lever")) ** 2
        fx = ET.SubElement(tendon, "fixed", name=b.get("name"), stiffness="%.15g" % k, springlength="0")
        ET.SubElement(fx, "joint", joint=coefs[0][0], coef="%.15g" % coefs[0][1])
        ET.SubElement(fx, "joint", joint=coefs[1][0], coef="%.15g" % -coefs[1][1])
        bars.append(dict(name=b.get("name"), stiffness_n_per_m=k,
                         rise_per_rad_m=[coefs[0][1], coefs[1][1]]))
    return ET.tostring(mj, encoding="unicode"), tires, bars, chassis


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf")
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--integrator", choices=["Euler", "implicitfast", "RK4"], default="RK4")
    ap.add_argument("--steps", type=int, default=3000, help="simulated time in ms")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--height", type=float, default=0.02)
    ap.add_argument("--at", type=float, default=1.0)
    ap.add_argument("--track", choices=["left", "right", "both"], default="left")
    ap.add_argument("--gravity", type=float, default=9.81)
    ap.add_argument("--settle", type=float, default=8.0)
    ap.add_argument("--trajectory")
    a = ap.parse_args()
    try:
        import mujoco
        import numpy as np
    except ImportError:
        print(json.dumps({"skipped": "MuJoCo is not installed (pip install mujoco)"}))
        return
    xml, tires, bars, chassis = native(a.urdf, a.dt, a.gravity, a.integrator)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    ch = m.body(chassis).id
    wheel = [m.body(t["link"]).id for t in tires]
    tyre = [m.tendon(t["name"] + "_tyre").id for t in tires]
    post = [m.body(t["name"] + "_post").mocapid[0] for t in tires]
    on = [a.track == "both" or (a.track == "left") == t["left"] for t in tires]
    kt = [float(m.tendon_stiffness[i]) for i in tyre]
    ct = [float(m.tendon_damping[i]) for i in tyre]
    rest = [float(m.tendon_lengthspring[i][0]) for i in tyre]

    # Settle on level posts, then 0.3 s at the run's integrator and step.
    fine = (m.opt.integrator, m.opt.timestep)
    m.opt.integrator, m.opt.timestep = mujoco.mjtIntegrator.mjINT_IMPLICITFAST, 1e-3
    mujoco.mj_step(m, d, round(a.settle / 1e-3))
    m.opt.integrator, m.opt.timestep = fine
    mujoco.mj_step(m, d, round(0.3 / a.dt))
    d.time = 0.0
    mujoco.mj_forward(m, d)
    saved = (d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.mocap_pos.copy())

    def start():
        d.qpos[:], d.qvel[:], d.qacc_warmstart[:], d.mocap_pos[:] = saved
        d.time = 0.0
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)

    def jump_posts():
        for k in range(len(tires)):
            if on[k]:
                d.mocap_pos[post[k]][2] += a.height
                d.xfrc_applied[wheel[k]][2] = ct[k] * a.height / a.dt

    def state():
        mujoco.mj_forward(m, d)
        r = d.xmat[ch].reshape(3, 3)
        w = r.T @ (d.xpos[wheel[0]] - d.xpos[ch])
        f = [kt[k] * (rest[k] - d.ten_length[tyre[k]]) - ct[k] * d.ten_velocity[tyre[k]]
             for k in range(len(tires))]
        return [float(d.xipos[ch][2]), -float(w[2])] + [float(x) for x in f]

    def loop_gap():
        gap = 0.0
        for i in range(m.neq):
            b1, b2 = m.eq_obj1id[i], m.eq_obj2id[i]
            p1 = d.xpos[b1] + d.xmat[b1].reshape(3, 3) @ m.eq_data[i][0:3]
            p2 = d.xpos[b2] + d.xmat[b2].reshape(3, 3) @ m.eq_data[i][3:6]
            gap = max(gap, float(np.linalg.norm(p1 - p2)))
        return gap

    n = max(1, round(a.steps * 1e-3 / a.dt))
    jump = min(n, round(a.at / a.dt))
    every = max(1, round(1e-3 / a.dt))
    out = {"dof": int(m.nv), "mujoco": mujoco.__version__, "integrator": a.integrator, "bars": bars}
    if a.trajectory:
        start()
        s0 = state()
        rows = [[0.0, 0.0, 0.0] + s0[2:]]
        low, gap = min(s0[2:]), loop_gap()
        for j in range(n):
            mujoco.mj_step(m, d)
            d.xfrc_applied[:] = 0.0
            if j + 1 == jump:
                # The posts step at the end of the step that reaches --at, so that the row at
                # --at has them stepped (the road's jumps are applied at their instant).
                jump_posts()
            if (j + 1) % every == 0:
                s = state()
                rows.append([(j + 1) * a.dt, s[0] - s0[0], s[1] - s0[1]] + s[2:])
                low, gap = min(low, min(s[2:])), max(gap, loop_gap())
            if not np.all(np.isfinite(d.qpos)):
                break
        with open(a.trajectory, "w") as f:
            f.write("time_s,heave_m,fl_susp_defl_m," + ",".join(t["name"] + "_tire_force_n" for t in tires) + "\n")
            for r in rows:
                f.write(",".join("%.12g" % x for x in r) + "\n")
        out["min_tire_force_n"] = low
        out["max_loop_gap_m"] = gap
    best = math.inf
    for _ in range(a.reps):
        start()
        t0 = time.perf_counter()
        if jump > 0:
            mujoco.mj_step(m, d, jump)
        jump_posts()
        if n > jump:
            mujoco.mj_step(m, d)
            d.xfrc_applied[:] = 0.0
        if n > jump + 1:
            mujoco.mj_step(m, d, n - jump - 1)
        best = min(best, time.perf_counter() - t0)
    if a.reps > 0:
        out["steps_per_s"] = a.steps / best
    print(json.dumps(out))


if __name__ == "__main__":
    main()
