#!/usr/bin/env python3
"""An independent engine on the same corner, for `wishbone bench`'s ratio: MuJoCo (PyPI
`mujoco`) steps the URDF's tree as nested MJCF bodies (prismatic → slide, revolute and
continuous → hinge, a floating joint marked <wb:ball> → ball), its <wb:loop> closures as
`connect` equalities, the coilover as a spatial tendon spring-damper between its two points,
and the tyre as a vertical tendon spring-damper to a post (a mocap body) that steps 20 mm at
t = 1 s (the damper's impulse of the jump applied to the wheel).
Spring rate, preload, damping and the tyre's static load come from wishbone (the arguments),
so both engines step the same mechanism. Written from the URDF and MuJoCo's documentation,
not from wishbone's code.

    python3 tests/reference/mujoco_corner.py URDF --spring-rate K --preload F --damping C \
        --tire-load L [--steps N] [--reps R] [--dt S --integrator RK4] [--trajectory CSV]

Prints one JSON object: steps_per_s (1 ms of simulated time per wall second, best of the
repetitions, stepping only: MuJoCo's own loop, mj_step with nstep, not a Python loop), dof, and
the body height at the end (m, from the design position) as a sanity check.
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
    p = qmul(qmul(q, [0.0] + list(v)), [w, -x, -y, -z])
    return p[1:]


def build(urdf, k, preload, c, tire_load, dt=0.001, integrator="Euler"):
    root = ET.parse(urdf).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = root.findall("joint")
    balls = {b.get("joint") for b in root.findall(WB + "ball")}
    children = {}
    parent_of = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
        parent_of[j.find("child").get("link")] = j
    base = next(n for n in links if n not in parent_of)
    # World pose of every link frame (for the world-frame points of the extension).
    pose = {base: ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])}
    order = [base]
    while len(order) < len(links):
        for j in joints:
            p, ch = j.find("parent").get("link"), j.find("child").get("link")
            if p in pose and ch not in pose:
                o = j.find("origin")
                xyz = floats(o.get("xyz") if o is not None else None)
                rpy = floats(o.get("rpy") if o is not None else None)
                pp, pq = pose[p]
                pose[ch] = ([a + b for a, b in zip(pp, qrot(pq, xyz))], qmul(pq, rpy_quat(*rpy)))
                order.append(ch)

    def local(link, x):
        lp, lq = pose[link]
        w, a, b, cz = lq
        return qrot([w, -a, -b, -cz], [x[i] - lp[i] for i in range(3)])

    def body(name, j):
        l = links[name]
        out = []
        o = j.find("origin")
        xyz = floats(o.get("xyz") if o is not None else None)
        q = rpy_quat(*floats(o.get("rpy") if o is not None else None))
        out.append('<body name="%s" pos="%g %g %g" quat="%g %g %g %g">' % ((name,) + tuple(xyz) + tuple(q)))
        t = j.get("type")
        ax = floats(j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0")
        if t == "prismatic":
            out.append('<joint name="%s" type="slide" axis="%g %g %g"/>' % ((j.get("name"),) + tuple(ax)))
        elif t in ("revolute", "continuous"):
            out.append('<joint name="%s" type="hinge" axis="%g %g %g"/>' % ((j.get("name"),) + tuple(ax)))
        elif t == "floating" and j.get("name") in balls:
            out.append('<joint name="%s" type="ball"/>' % j.get("name"))
        elif t != "fixed":
            sys.exit("unsupported joint %s" % t)
        ine = l.find("inertial")
        if ine is not None:
            io = ine.find("origin")
            ipos = floats(io.get("xyz") if io is not None else None)
            m = float(ine.find("mass").get("value"))
            I = ine.find("inertia")
            fi = [float(I.get(k_)) for k_ in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
            out.append('<inertial pos="%g %g %g" mass="%g" fullinertia="%g %g %g %g %g %g"/>' % (tuple(ipos) + (m,) + tuple(fi)))
        for s in sites.get(name, []):
            out.append(s)
        for cj in children.get(name, []):
            out.extend(body(cj.find("child").get("link"), cj))
        out.append("</body>")
        return out

    sites = {}
    co = root.find(WB + "coilover")
    p1, p2 = floats(co.get("xyz1")), floats(co.get("xyz2"))
    sites.setdefault(co.get("link1"), []).append('<site name="s1" pos="%g %g %g"/>' % tuple(local(co.get("link1"), p1)))
    sites.setdefault(co.get("link2"), []).append('<site name="s2" pos="%g %g %g"/>' % tuple(local(co.get("link2"), p2)))
    tire = root.find(WB + "tire")
    wl = tire.get("link")
    kt = float(tire.get("stiffness"))
    wc = pose[wl][0]
    sites.setdefault(wl, []).append('<site name="hub" pos="0 0 0"/>')
    l0 = math.dist(p1, p2)
    # MuJoCo's tendon spring pulls toward springlength: F = k (springlength − L) pushes the
    # ends apart, which is the compression force preload + k (l0 − L).
    spring_len = l0 + preload / k
    drop = 1.0
    eqs = []
    for lp in root.findall(WB + "loop"):
        x = floats(lp.get("xyz"))
        # Stiff equalities (MuJoCo's are soft by default: a 20 ms time constant sags the corner):
        # 2 ms at a 1 ms step, 0.2 ms at 0.1 ms (MuJoCo needs at least two steps).
        eqs.append('<connect body1="%s" body2="%s" anchor="%g %g %g" solref="%g 1" solimp="0.99 0.999 0.001"/>' % ((lp.get("link1"), lp.get("link2")) + tuple(local(lp.get("link1"), x)) + (max(2e-4, 2 * dt),)))
    tree = []
    if links[base].find("inertial") is not None:
        # A corner written from its chassis (the root has a mass): its rig, a vertical slide
        # from the world at the root's frame, is the reader's to add.
        rig = ET.fromstring('<joint name="rig" type="prismatic"><axis xyz="0 0 1"/></joint>')
        tree.extend(body(base, rig))
    else:
        for cj in children.get(base, []):
            tree.extend(body(cj.find("child").get("link"), cj))
    # The tyre pushes the wheel up: a post below it, joined by a tendon whose rest length is
    # longer than the gap, compressed by the static load (a two-sided spring; no lift-off).
    tire_rest = drop + tire_load / kt
    xml = """<mujoco model="corner">
  <option timestep="%g" gravity="0 0 -9.81" integrator="%s"/>
  <worldbody>
    %s
    <body name="post" mocap="true" pos="%g %g %g"><site name="road" pos="0 0 0"/></body>
  </worldbody>
  <equality>%s</equality>
  <tendon>
    <spatial name="coilover" stiffness="%g" springlength="%g" damping="%g"><site site="s1"/><site site="s2"/></spatial>
    <spatial name="tyre" stiffness="%g" springlength="%g" damping="%g"><site site="hub"/><site site="road"/></spatial>
  </tendon>
</mujoco>""" % (dt, integrator, "\n".join(tree), wc[0], wc[1], wc[2] - drop, "".join(eqs), k, spring_len, c,
                kt, tire_rest, float(tire.get("damping") or 0))
    return xml, wc


def root_wheel(urdf):
    """The tyre's link name (the body whose height is the wheel's)."""
    return ET.parse(urdf).getroot().find(WB + "tire").get("link")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("urdf")
    ap.add_argument("--spring-rate", type=float, required=True)
    ap.add_argument("--preload", type=float, required=True)
    ap.add_argument("--damping", type=float, required=True)
    ap.add_argument("--tire-load", type=float, required=True)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--dt", type=float, default=0.001, help="MuJoCo's step, s (--steps counts 1 ms of simulated time)")
    ap.add_argument("--integrator", choices=["Euler", "implicitfast", "RK4"], default="Euler")
    ap.add_argument("--trajectory", help="write time_s, body_z_m, wheel_z_m (from the start) and tire_force_n (the tyre tendon's compression force) on the 1 ms grid as CSV here")
    a = ap.parse_args()
    try:
        import mujoco
    except ImportError:
        print(json.dumps({"skipped": "MuJoCo is not installed (pip install mujoco)"}))
        return
    xml, wc = build(a.urdf, a.spring_rate, a.preload, a.damping, a.tire_load, a.dt, a.integrator)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    best = math.inf
    chassis = m.body(1)
    wheel = m.body(root_wheel(a.urdf))
    tyre = m.tendon("tyre")
    kt, ct = float(m.tendon_stiffness[tyre.id]), float(m.tendon_damping[tyre.id])
    tire_rest = float(m.tendon_lengthspring[tyre.id][0])
    # --steps counts 1 ms of simulated time: n of MuJoCo's steps of --dt (finer or coarser
    # than 1 ms); the post steps 20 mm at t = 1 s (a whole number of steps at the usual dt's);
    # the trajectory keeps the states on the 1 ms grid (every step when dt >= 1 ms).
    n = max(1, round(a.steps * 0.001 / a.dt))
    jump = min(n, round(1.0 / a.dt))
    every = max(1, round(0.001 / a.dt))

    def state():
        mujoco.mj_forward(m, d)
        ln, lv = float(d.ten_length[tyre.id]), float(d.ten_velocity[tyre.id])
        return (float(d.xpos[chassis.id][2]), float(d.xpos[wheel.id][2]),
                kt * (tire_rest - ln) - ct * lv)

    def jump_post():
        # The post steps 20 mm, and the tyre damper's impulse c_t * 0.02 m of the jump (a
        # teleported mocap post has no velocity, so MuJoCo's damper would not see it) goes to
        # the wheel as a force over the next step.
        d.mocap_pos[0][2] += 0.02
        d.xfrc_applied[wheel.id][2] = ct * 0.02 / a.dt

    def start():
        mujoco.mj_resetData(m, d)
        d.mocap_pos[0] = [wc[0], wc[1], wc[2] - 1.0]
        mujoco.mj_forward(m, d)

    rows = []
    if a.trajectory is not None:
        # Recorded once, apart from the timed repetitions.
        start()
        s0 = state()
        rows = [(0.0, 0.0, 0.0, s0[2])]
        for j in range(n):
            mujoco.mj_step(m, d)
            d.xfrc_applied[wheel.id][2] = 0.0
            if j + 1 == jump:
                # The post steps at the end of the step that reaches 1 s (so that the row at
                # 1 s has the stepped post, as the road's jumps are applied at their instant).
                jump_post()
            if (j + 1) % every == 0:
                s = state()
                rows.append(((j + 1) * a.dt, s[0] - s0[0], s[1] - s0[1], s[2]))
    for _ in range(a.reps):
        start()
        # Stepping only, in MuJoCo's own loop (mj_step's nstep), the post moved between.
        t0 = time.perf_counter()
        if jump > 0:
            mujoco.mj_step(m, d, jump)
        jump_post()
        if n > jump:
            mujoco.mj_step(m, d)
            d.xfrc_applied[wheel.id][2] = 0.0
        if n > jump + 1:
            mujoco.mj_step(m, d, n - jump - 1)
        best = min(best, time.perf_counter() - t0)
    if a.trajectory:
        with open(a.trajectory, "w") as f:
            f.write("time_s,body_z_m,wheel_z_m,tire_force_n\n")
            for r in rows:
                f.write("%.12g,%.12g,%.12g,%.12g\n" % r)
    print(json.dumps({
        "steps_per_s": a.steps / best,
        "dof": int(m.nv),
        "mujoco": mujoco.__version__,
        "body_z_end_m": float(d.xpos[chassis.id][2] - m.body_pos[chassis.id][2]),
    }))


if __name__ == "__main__":
    main()
