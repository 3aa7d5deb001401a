"""Writes tests/reference/fixtures/foreign_corner.urdf: a double-wishbone corner unlike the
shipped ones, for the design tests. Different hardpoints (short arms, the tie rod ahead of the
axle on a rack, static camber), every link frame turned away from the world axes (so the URDF
writer's frame handling is exercised), other link names. Written from world-frame data with
numpy alone, apart from the crate's own URDF code.

    python3 tests/reference/foreign_corner.py
"""
import math
import pathlib

import numpy as np

HP = {
    "LCA_F": (0.25, 0.30, 0.12), "LCA_B": (-0.18, 0.33, 0.11), "LCA_U": (0.01, 0.70, 0.11),
    "UCA_F": (0.10, 0.42, 0.46), "UCA_B": (-0.14, 0.44, 0.47), "UCA_U": (-0.03, 0.66, 0.49),
    "TIEROD_C": (0.13, 0.36, 0.17), "TIEROD_U": (0.12, 0.69, 0.16),
    "SPRING_C": (0.0, 0.50, 0.58), "SPRING_A": (0.0, 0.58, 0.14),
    "SHOCK_C": (0.0, 0.50, 0.58), "SHOCK_A": (0.0, 0.58, 0.14),
    "SPINDLE": (0.0, 0.74, 0.29),
}
P = {k: np.array(v) for k, v in HP.items()}


def rot(r, p, y):
    cr, sr, cp, sp, cy, sy = map(lambda f: f, (math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rpy(m):
    return (math.atan2(m[2, 1], m[2, 2]), -math.asin(max(-1.0, min(1.0, m[2, 0]))), math.atan2(m[1, 0], m[0, 0]))


def f(v):
    return " ".join(repr(float(x)) for x in v)


# Links: name -> (world frame origin, world rotation, mass, com (world), inertia diag (world)).
rig = np.array([0.0, 0.3, 0.55])
camber = math.radians(-1.0)
spin = np.array([0.0, math.cos(camber), -math.sin(camber)])  # outboard, top leaning in
links = {
    "body": (rig, rot(0, 0, 0.2), 300.0, rig, (40, 45, 50)),
    "wishbone_low": (P["LCA_F"], rot(0.1, -0.05, 0.3), 3.5, (P["LCA_F"] + P["LCA_B"] + P["LCA_U"]) / 3, (0.04, 0.03, 0.06)),
    "wishbone_up": (P["UCA_F"], rot(0.0, 0.2, -0.1), 2.0, (P["UCA_F"] + P["UCA_B"] + P["UCA_U"]) / 3, (0.02, 0.01, 0.03)),
    "knuckle": (P["LCA_U"], rot(0.05, 0.1, 0.0), 7.0, (P["LCA_U"] + P["UCA_U"]) / 2, (0.10, 0.05, 0.08)),
    "hub": (P["SPINDLE"], rot(0.0, 0.0, 0.4), 18.0, P["SPINDLE"], (0.8, 1.4, 0.8)),
    "steering_rack": (P["TIEROD_C"], rot(0.0, 0.0, -0.2), 1.2, P["TIEROD_C"], (0.01, 0.0002, 0.01)),
    "track_rod": (P["TIEROD_C"], rot(0.2, 0.0, 0.1), 0.9, (P["TIEROD_C"] + P["TIEROD_U"]) / 2, (0.006, 0.0002, 0.006)),
}
# Joints: name, type, parent, child, world axis (or None).
lower_axis = (P["LCA_B"] - P["LCA_F"]) / np.linalg.norm(P["LCA_B"] - P["LCA_F"])
upper_axis = (P["UCA_B"] - P["UCA_F"]) / np.linalg.norm(P["UCA_B"] - P["UCA_F"])
joints = [
    ("rig", "prismatic", "world", "body", np.array([0.0, 0.0, 1.0]), (-0.5, 0.5)),
    ("low_pivot", "revolute", "body", "wishbone_low", lower_axis, (-0.7, 0.7)),
    ("up_pivot", "revolute", "body", "wishbone_up", upper_axis, (-0.7, 0.7)),
    ("low_ball", "floating", "wishbone_low", "knuckle", None, None),
    ("hub_bearing", "continuous", "knuckle", "hub", spin, None),
    ("rack_slide", "prismatic", "body", "steering_rack", np.array([0.0, 1.0, 0.0]), (-0.06, 0.06)),
    ("inner_tie", "floating", "steering_rack", "track_rod", None, None),
]
frames = {"world": (np.zeros(3), np.eye(3))}
frames.update({k: (v[0], v[1]) for k, v in links.items()})

out = ['<?xml version="1.0"?>',
       "<!-- Written by tests/reference/foreign_corner.py: a corner unlike the shipped ones, its",
       "     link frames turned away from the world axes. Do not edit by hand. -->",
       '<robot name="foreign_corner" xmlns:wb="https://wishbone.dev/urdf/1">',
       '  <link name="world"/>']
for name, (o, r, mass, com, diag) in links.items():
    lc = r.T @ (com - o)
    out += [f'  <link name="{name}">',
            "    <inertial>",
            f'      <origin xyz="{f(lc)}" rpy="{f(rpy(r.T))}"/>',
            f'      <mass value="{mass}"/>',
            f'      <inertia ixx="{diag[0]}" ixy="0" ixz="0" iyy="{diag[1]}" iyz="0" izz="{diag[2]}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{f(lc)}"/>',
            '      <geometry><box size="0.05 0.05 0.05"/></geometry>',
            "    </visual>",
            "  </link>"]
for name, kind, parent, child, axis, lim in joints:
    po, pr = frames[parent]
    co, cr = frames[child]
    out += [f'  <joint name="{name}" type="{kind}">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="{f(pr.T @ (co - po))}" rpy="{f(rpy(pr.T @ cr))}"/>']
    if axis is not None:
        out.append(f'    <axis xyz="{f(cr.T @ axis)}"/>')
    if lim is not None:
        out.append(f'    <limit lower="{lim[0]}" upper="{lim[1]}" effort="10000" velocity="50"/>')
    out.append("  </joint>")
out += ['  <wb:ball joint="low_ball"/>',
        '  <wb:ball joint="inner_tie"/>',
        '  <wb:rack joint="rack_slide"/>',
        f'  <wb:loop name="up_ball" link1="wishbone_up" link2="knuckle" xyz="{f(P["UCA_U"])}"/>',
        f'  <wb:loop name="outer_tie" link1="track_rod" link2="knuckle" xyz="{f(P["TIEROD_U"])}"/>',
        f'  <wb:coilover name="strut" link1="body" link2="wishbone_low" xyz1="{f(P["SPRING_C"])}" xyz2="{f(P["SPRING_A"])}" wheel_rate="24000" wheel_damping="1800"/>',
        '  <wb:tire link="hub" radius="0.29" stiffness="220000" damping="100"/>']
out += [f'  <wb:hardpoint name="{k}" xyz="{f(v)}"/>' for k, v in P.items()]
out.append("</robot>")
path = pathlib.Path(__file__).parent / "fixtures" / "foreign_corner.urdf"
path.write_text("\n".join(out) + "\n")
print(path)
