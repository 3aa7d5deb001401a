#!/usr/bin/env python3
"""An independent engine on the same car: MuJoCo (PyPI `mujoco`) steps an assembled car URDF
(`wishbone assemble CAR --urdf car.urdf`) on four posts through a (1 − cos) bump under one
track, driven at a speed, the rear wheels after the wheelbase.

Written from the URDF, the `wb` extension's reference (docs/src/reference/urdf.md) and
MuJoCo's documentation, not from wishbone's code:
- the tree as nested MJCF bodies: the root's floating joint a free joint, a floating joint
  marked <wb:ball> a ball, revolute and continuous joints hinges (the wheels spin);
- each <wb:loop> a `connect` equality, made stiff (MuJoCo's are soft by default);
- each <wb:spring> a spatial tendon spring at its free length, each <wb:damper> a tendon
  damper on its own line;
- each <wb:antirollbar> a force: rate/lever² × the difference of the two points' rise in the
  chassis frame (the points fixed on the arms), down on the side that rose more (vertical in the
  chassis frame), the reaction on the chassis at the same points;
- each <wb:tire> a radial spring-damper that only pushes, under the rim's lowest point (the
  wheel centre less the radius along the wheel plane's steepest descent), against a post at
  the road's height: F = max(0, k·pen + c·(post rate − wheel centre's vertical speed)) when
  pen > 0, vertical, at that point.
The bars and tyres are applied in MuJoCo's control callback, so at every stage of its
integrator (RK4 by default: the reference; its error at dt 1e-4 s is far below the figures
held to it). The car settles on level posts first (`--settle` s), then time restarts at 0
with the front wheels at road coordinate 0; a wheel at contact-patch x sees the road at
v·t + x − (front patches' mean x).

    python3 tests/reference/mujoco_car.py CAR.urdf --height 0.04 --at 3 --length 0.6 \
        --speed 10 --track left --duration 1.5 --dt 1e-4 --out 1e-3 --trajectory car.csv

Prints one JSON object: steps_per_s (stepping with the bars and tyres in Python, best of
--reps), dof, the chassis's largest speed left after settling, static tyre loads (N) and the
largest loop gap (m: at the output samples and at the end). The trajectory CSV: time_s, heave_m (centre of mass of the chassis, from the
start), pitch_rad (nose down), roll_rad (left side up) from the start, and the four tyre
forces fl, fr, rl, rr (N), one row per --out seconds.
"""
import argparse
import json
import math
import sys
import time
import xml.etree.ElementTree as ET

WB = "{https://wishbone.dev/urdf/1}"


def floats(s, n=3):
    v = [float(x) for x in (s or "").split()]
    return v if len(v) == n else [0.0] * n


def rpy_quat(r, p, y):
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def qrot(q, v):
    w, x, y, z = q
    return qmul(qmul(q, [0.0] + list(v)), [w, -x, -y, -z])[1:]


def origin(el):
    o = el.find("origin")
    if o is None:
        return [0.0] * 3, [1.0, 0.0, 0.0, 0.0]
    return floats(o.get("xyz")), rpy_quat(*floats(o.get("rpy")))


def design_tree(root):
    """The URDF's tree: each link's child joints, each link's parent joint, the root link, and
    every link frame's world pose (position, quaternion) at design."""
    links = [l.get("name") for l in root.findall("link")]
    children, parent_of = {}, {}
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
        parent_of[j.find("child").get("link")] = j
    base = next(n for n in links if n not in parent_of)
    pose = {base: ([0.0] * 3, [1.0, 0.0, 0.0, 0.0])}
    stack = [base]
    while stack:
        p = stack.pop()
        for j in children.get(p, []):
            ch = j.find("child").get("link")
            xyz, q = origin(j)
            pp, pq = pose[p]
            pose[ch] = ([a + b for a, b in zip(pp, qrot(pq, xyz))], qmul(pq, q))
            stack.append(ch)
    return children, parent_of, base, pose


def build(urdf, dt, gravity, integrator):
    """MJCF text, and what the loop needs: the tyres, bars and link world poses at design."""
    root = ET.parse(urdf).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    balls = {b.get("joint") for b in root.findall(WB + "ball")}
    children, parent_of, base, pose = design_tree(root)

    def local(link, x):
        lp, (w, a, b, c) = pose[link]
        return qrot([w, -a, -b, -c], [x[i] - lp[i] for i in range(3)])

    sites = {}

    def site(link, name, x):
        sites.setdefault(link, []).append(
            '<site name="%s" pos="%.15g %.15g %.15g"/>' % ((name,) + tuple(local(link, x))))

    tendons = []
    for s in root.findall(WB + "spring"):
        n = s.get("name")
        site(s.get("link1"), n + "_1", floats(s.get("xyz1")))
        site(s.get("link2"), n + "_2", floats(s.get("xyz2")))
        # MuJoCo's tendon spring: F = k (springlength − L), pushing the ends apart when shorter.
        tendons.append('<spatial name="%s" stiffness="%.15g" springlength="%.15g"><site site="%s_1"/><site site="%s_2"/></spatial>'
                       % (n, float(s.get("stiffness")), float(s.get("free_length")), n, n))
    for s in root.findall(WB + "damper"):
        n = s.get("name")
        site(s.get("link1"), n + "_1", floats(s.get("xyz1")))
        site(s.get("link2"), n + "_2", floats(s.get("xyz2")))
        tendons.append('<spatial name="%s" damping="%.15g"><site site="%s_1"/><site site="%s_2"/></spatial>'
                       % (n, float(s.get("damping")), n, n))
    for s in root.findall(WB + "stop"):
        sys.exit("bump stops are not modelled by this script")
    bars = []
    for b in root.findall(WB + "antirollbar"):
        ch = b.get("chassis")
        p1, p2 = floats(b.get("xyz1")), floats(b.get("xyz2"))
        rate = float(b.get("rate")) / float(b.get("lever")) ** 2
        bars.append(dict(chassis=ch, link1=b.get("link1"), link2=b.get("link2"),
                         p1=local(b.get("link1"), p1), p2=local(b.get("link2"), p2),
                         z1=local(ch, p1)[2], z2=local(ch, p2)[2], rate=rate))
    tires = []
    for t in root.findall(WB + "tire"):
        l = t.get("link")
        j = parent_of[l]
        ax = floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0")
        tires.append(dict(link=l, radius=float(t.get("radius")), k=float(t.get("stiffness")),
                          c=float(t.get("damping") or 0.0), axis=ax))
    eqs = []
    tc = max(4.0 * dt, 2e-4)
    for lp in root.findall(WB + "loop"):
        x = floats(lp.get("xyz"))
        eqs.append('<connect name="%s" body1="%s" body2="%s" anchor="%.15g %.15g %.15g" solref="%g 1" solimp="0.99 0.9999 0.001"/>'
                   % ((lp.get("name"), lp.get("link1"), lp.get("link2")) + tuple(local(lp.get("link1"), x)) + (tc,)))

    def body(name, j):
        out = []
        xyz, q = origin(j)
        out.append('<body name="%s" pos="%.15g %.15g %.15g" quat="%.15g %.15g %.15g %.15g">' % ((name,) + tuple(xyz) + tuple(q)))
        t = j.get("type")
        ax = floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0")
        if t == "floating" and j.get("name") in balls:
            out.append('<joint name="%s" type="ball"/>' % j.get("name"))
        elif t == "floating":
            out.append('<freejoint name="%s"/>' % j.get("name"))
        elif t in ("revolute", "continuous"):
            out.append('<joint name="%s" type="hinge" axis="%.15g %.15g %.15g"/>' % ((j.get("name"),) + tuple(ax)))
        elif t == "prismatic":
            out.append('<joint name="%s" type="slide" axis="%.15g %.15g %.15g"/>' % ((j.get("name"),) + tuple(ax)))
        elif t != "fixed":
            sys.exit("unsupported joint type %s" % t)
        ine = links[name].find("inertial")
        if ine is not None:
            ipos, iq = origin(ine)
            m = float(ine.find("mass").get("value"))
            I = ine.find("inertia")
            g = lambda k_: float(I.get(k_))
            t_ = [[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]]
            # The tensor is given in the inertial origin's frame (its rpy): R I Rᵀ in the link's.
            cols = [qrot(iq, e) for e in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
            r_ = [[cols[c][r] for c in range(3)] for r in range(3)]
            ri = [[sum(r_[i][k] * t_[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
            fi = [[sum(ri[i][k] * r_[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
            out.append('<inertial pos="%.15g %.15g %.15g" mass="%.15g" fullinertia="%.15g %.15g %.15g %.15g %.15g %.15g"/>'
                       % (tuple(ipos) + (m, fi[0][0], fi[1][1], fi[2][2], fi[0][1], fi[0][2], fi[1][2])))
        out.extend(sites.get(name, []))
        for cj in children.get(name, []):
            out.extend(body(cj.find("child").get("link"), cj))
        out.append("</body>")
        return out

    tree = []
    for cj in children.get(base, []):
        tree.extend(body(cj.find("child").get("link"), cj))
    xml = """<mujoco model="car">
  <compiler angle="radian"/>
  <option timestep="%g" gravity="0 0 %.15g" integrator="%s"/>
  <worldbody>
%s
  </worldbody>
  <equality>%s</equality>
  <tendon>%s</tendon>
</mujoco>""" % (dt, -gravity, integrator, "\n".join(tree), "".join(eqs), "".join(tendons))
    chassis = next(b["chassis"] for b in bars) if bars else children[base][0].find("child").get("link")
    return xml, tires, bars, chassis


class Car:
    def __init__(self, mujoco, np, urdf, dt, gravity, integrator):
        self.mj, self.np = mujoco, np
        xml, self.tires, self.bars, chassis = build(urdf, dt, gravity, integrator)
        self.m = mujoco.MjModel.from_xml_string(xml)
        self.d = mujoco.MjData(self.m)
        self.chassis = self.m.body(chassis).id
        for t in self.tires:
            t["id"] = self.m.body(t["link"]).id
        for b in self.bars:
            b["ch"] = self.m.body(b["chassis"]).id
            b["b1"] = self.m.body(b["link1"]).id
            b["b2"] = self.m.body(b["link2"]).id
        self.jacp = np.zeros((3, self.m.nv))
        self.post = [0.0] * len(self.tires)
        self.post_v = [0.0] * len(self.tires)
        self.force = [0.0] * len(self.tires)
        # The posts' heights and rates (m, m/s) at time t (s): level until a run sets it.
        self.road = lambda t: ([0.0] * len(self.tires), [0.0] * len(self.tires))

    def point(self, body, p):
        return self.d.xpos[body] + self.d.xmat[body].reshape(3, 3) @ p

    def geometry(self, t):
        """The wheel's centre, its centre's vertical speed and the rim's lowest point."""
        np, d = self.np, self.d
        c = d.xpos[t["id"]].copy()
        a = d.xmat[t["id"]].reshape(3, 3) @ np.array(t["axis"])
        down = np.array([0.0, 0.0, 1.0]) - a * a[2]
        cp = c - down / np.linalg.norm(down) * t["radius"]
        self.mj.mj_jac(self.m, d, self.jacp, None, c, t["id"])
        vz = float(self.jacp[2] @ d.qvel)
        return c, vz, cp

    def apply(self):
        """The bars' and tyres' forces at the current state into qfrc_applied."""
        np, d, mj, m = self.np, self.d, self.mj, self.m
        d.qfrc_applied[:] = 0.0
        self.post, self.post_v = self.road(d.time)
        zero = np.zeros(3)
        for b in self.bars:
            r = d.xmat[b["ch"]].reshape(3, 3)
            o = d.xpos[b["ch"]]
            pa, pb = self.point(b["b1"], b["p1"]), self.point(b["b2"], b["p2"])
            rise_a = (r.T @ (pa - o))[2] - b["z1"]
            rise_b = (r.T @ (pb - o))[2] - b["z2"]
            f = b["rate"] * (rise_a - rise_b)
            up = r[:, 2]
            mj.mj_applyFT(m, d, -up * f, zero, pa, b["b1"], d.qfrc_applied)
            mj.mj_applyFT(m, d, up * f, zero, pa, b["ch"], d.qfrc_applied)
            mj.mj_applyFT(m, d, up * f, zero, pb, b["b2"], d.qfrc_applied)
            mj.mj_applyFT(m, d, -up * f, zero, pb, b["ch"], d.qfrc_applied)
        for k, t in enumerate(self.tires):
            c, vz, cp = self.geometry(t)
            pen = self.post[k] - cp[2]
            f = 0.0
            if pen > 0.0:
                f = max(0.0, t["k"] * pen + t["c"] * (self.post_v[k] - vz))
            self.force[k] = f
            if f > 0.0:
                mj.mj_applyFT(m, d, np.array([0.0, 0.0, f]), zero, cp, t["id"], d.qfrc_applied)

    def control(self, m, d):
        """MuJoCo's control callback: called at every stage of an integrator's step, after
        the positions' and velocities' stages, before the accelerations'."""
        self.apply()

    def attitude(self):
        """Centre-of-mass height of the chassis (m), pitch (nose down) and roll (left up), rad."""
        r = self.d.xmat[self.chassis].reshape(3, 3)
        return (float(self.d.xipos[self.chassis][2]), math.asin(max(-1.0, min(1.0, -r[2, 0]))),
                math.atan2(r[2, 1], r[2, 2]))

    def loop_gap(self):
        gap = 0.0
        for i in range(self.m.neq):
            b1, b2 = self.m.eq_obj1id[i], self.m.eq_obj2id[i]
            a1 = self.m.eq_data[i][0:3]
            a2 = self.m.eq_data[i][3:6]
            gap = max(gap, float(self.np.linalg.norm(self.point(b1, a1) - self.point(b2, a2))))
        return gap


def bump(x, height, at, length):
    """The (1 − cos) bump's height (m) and slope at road coordinate x."""
    if x <= at or x >= at + length:
        return 0.0, 0.0
    p = 2.0 * math.pi * (x - at) / length
    return 0.5 * height * (1.0 - math.cos(p)), 0.5 * height * math.sin(p) * 2.0 * math.pi / length


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf")
    ap.add_argument("--height", type=float, default=0.04)
    ap.add_argument("--at", type=float, default=3.0)
    ap.add_argument("--length", type=float, default=0.6)
    ap.add_argument("--speed", type=float, default=10.0, help="m/s")
    ap.add_argument("--track", choices=["left", "right", "both"], default="left")
    ap.add_argument("--duration", type=float, default=1.5)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--integrator", choices=["RK4", "implicitfast", "Euler"], default="RK4")
    ap.add_argument("--out", type=float, default=1e-3, help="output sample interval, s")
    ap.add_argument("--gravity", type=float, default=9.81)
    ap.add_argument("--settle", type=float, default=8.0, help="s on level posts before the run")
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--trajectory")
    a = ap.parse_args()
    try:
        import mujoco
        import numpy as np
    except ImportError:
        print(json.dumps({"skipped": "MuJoCo is not installed (pip install mujoco)"}))
        return
    car = Car(mujoco, np, a.urdf, a.dt, a.gravity, a.integrator)
    mujoco.set_mjcb_control(car.control)
    every = max(1, round(a.out / a.dt))
    n = round(a.duration / a.dt)
    best, rows, gap, settled = math.inf, [], 0.0, 0.0
    for _ in range(a.reps):
        mujoco.mj_resetData(car.m, car.d)
        car.road = lambda t: ([0.0] * len(car.tires), [0.0] * len(car.tires))
        # Settle on level posts: coarse steps first (implicit, 1 ms), then 0.3 s at the
        # run's integrator and step, so the run starts from that integrator's rest.
        fine = (car.m.opt.integrator, car.m.opt.timestep)
        car.m.opt.integrator, car.m.opt.timestep = mujoco.mjtIntegrator.mjINT_IMPLICITFAST, 1e-3
        for _ in range(round(a.settle / 1e-3)):
            mujoco.mj_step(car.m, car.d)
        car.m.opt.integrator, car.m.opt.timestep = fine
        for _ in range(round(0.3 / a.dt)):
            mujoco.mj_step(car.m, car.d)
        settled = float(np.abs(car.d.qvel[:6]).max())
        car.d.time = 0.0
        mujoco.mj_forward(car.m, car.d)
        cps = [car.geometry(t)[2] for t in car.tires]
        front = sum(p[0] for p in cps[:2]) / 2.0
        offs = [p[0] - front for p in cps]
        on = [a.track == "both" or (a.track == "left") == (p[1] > 0.0) for p in cps]

        def road(t):
            hs = [bump(a.speed * t + x, a.height, a.at, a.length) if o else (0.0, 0.0)
                  for x, o in zip(offs, on)]
            return [h for h, _ in hs], [s_ * a.speed for _, s_ in hs]

        car.road = road
        car.apply()
        z0, p0, r0 = car.attitude()
        rows = [(0.0, 0.0, 0.0, 0.0) + tuple(car.force)]
        static = list(car.force)
        gap = 0.0
        t0 = time.perf_counter()
        for i in range(n):
            mujoco.mj_step(car.m, car.d)
            if (i + 1) % every == 0 and a.trajectory:
                # The state after the step: its kinematics and the tyres' forces at it.
                mujoco.mj_forward(car.m, car.d)
                z, p, r = car.attitude()
                rows.append((car.d.time, z - z0, p - p0, r - r0) + tuple(car.force))
                gap = max(gap, car.loop_gap())
        best = min(best, time.perf_counter() - t0)
        mujoco.mj_forward(car.m, car.d)
        gap = max(gap, car.loop_gap())
    mujoco.set_mjcb_control(None)
    if a.trajectory:
        with open(a.trajectory, "w") as f:
            f.write("time_s,heave_m,pitch_rad,roll_rad,fl_tire_force_n,fr_tire_force_n,rl_tire_force_n,rr_tire_force_n\n")
            for r in rows:
                f.write(",".join("%.12g" % x for x in r) + "\n")
    print(json.dumps({
        "steps_per_s": n / best,
        "dof": int(car.m.nv),
        "mujoco": mujoco.__version__,
        "integrator": a.integrator,
        "settled_chassis_speed": settled,
        "static_tire_loads_n": static,
        "max_loop_gap_m": gap,
    }))


if __name__ == "__main__":
    main()
