#!/usr/bin/python3
"""Writes fr3_allegro.urdf and allegro_right.urdf from the public numbers in shared/design/robot.md.

Glue only: the URDFs are the tracked artefacts; rerun this after editing a number here
(`/usr/bin/python3 datasets/robots/generate_urdf.py`) so both files stay consistent.
Geometry is primitive (boxes, spheres, cylinders); inertias are those of solid boxes about the COM.
"""
import math
import os

PI = math.pi
HERE = os.path.dirname(os.path.abspath(__file__))


def f(x):
    return repr(float(x)) if x != int(x) else str(int(x))


def vec(v):
    return " ".join(f(x) for x in v)


def box_inertia(m, size):
    x, y, z = size
    return (m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0)


def inertial(mass, com, size):
    ixx, iyy, izz = box_inertia(mass, size)
    return (f'    <inertial>\n      <origin xyz="{vec(com)}" rpy="0 0 0"/>\n      <mass value="{f(mass)}"/>\n'
            f'      <inertia ixx="{f(ixx)}" ixy="0" ixz="0" iyy="{f(iyy)}" iyz="0" izz="{f(izz)}"/>\n'
            f'    </inertial>\n')


def geom(kind, dims):
    if kind == "box":
        return f'<box size="{vec(dims)}"/>'
    if kind == "sphere":
        return f'<sphere radius="{f(dims[0])}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{f(dims[0])}" length="{f(dims[1])}"/>'
    raise ValueError(kind)


def collision(kind, dims, xyz=(0, 0, 0), rpy=(0, 0, 0), visual=True):
    out = ""
    for tag in (["visual"] if visual else []) + ["collision"]:
        out += (f'    <{tag}>\n      <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>\n'
                f'      <geometry>{geom(kind, dims)}</geometry>\n    </{tag}>\n')
    return out


def link(name, body=""):
    return f'  <link name="{name}">\n{body}  </link>\n'


def joint(name, kind, parent, child, xyz, rpy, axis=None, limits=None, damping=None):
    s = f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{vec(axis)}"/>\n'
    if limits is not None:
        lo, hi, vel, eff = limits
        s += f'    <limit lower="{f(lo)}" upper="{f(hi)}" velocity="{f(vel)}" effort="{f(eff)}"/>\n'
    if damping is not None:
        s += f'    <dynamics damping="{f(damping)}" friction="0"/>\n'
    return s + "  </joint>\n"


# ---------------------------------------------------------------- Allegro right hand v4
FINGER_W = (0.0196, 0.0275)  # collision cross-section x (flexion direction) by y
TIP_RADIUS = 0.012
HAND_VEL, HAND_EFFORT, HAND_DAMPING = 7.0, 0.7, 0.015
FINGER_LIMITS = [(-0.47, 0.47), (-0.196, 1.61), (-0.174, 1.709), (-0.227, 1.618)]
THUMB_LIMITS = [(0.263, 1.396), (-0.105, 1.163), (-0.189, 1.644), (-0.162, 1.719)]
FINGER_LENGTHS = [0.0164, 0.054, 0.0384, 0.0267]  # link_0 .. link_3 (link_3 ends at the tip frame)
THUMB_LENGTHS = [None, 0.0177, 0.0514, 0.0423]    # link_12 is a box of its own
FINGER_MASSES = [0.0119, 0.065, 0.0355, 0.0264]
THUMB_MASSES = [0.0176, 0.0119, 0.038, 0.0556]
FINGER_BASES = [  # (first joint index, origin xyz, origin rpy) in palm_link
    (0, (0, 0.0435, -0.001542), (-0.0872665, 0, 0)),
    (4, (0, 0, 0.0007), (0, 0, 0)),
    (8, (0, -0.0435, -0.001542), (0.0872665, 0, 0)),
]
PALM_BOX = ((0.0408, 0.113, 0.095), (-0.0093, 0, -0.0475))
PALM_MASS = 0.4154


def z_box_link(name, length, mass):
    size = (FINGER_W[0], FINGER_W[1], length)
    com = (0, 0, length / 2)
    return link(name, inertial(mass, com, size) + collision("box", size, com))


def tip_link(name):
    # Massless frame at the fingertip-sphere centre; the sphere is its collision body.
    return link(name, collision("sphere", (TIP_RADIUS,)))


def hand(parent_prefix=""):
    s = link("palm_link", inertial(PALM_MASS, PALM_BOX[1], PALM_BOX[0]) +
             collision("box", PALM_BOX[0], PALM_BOX[1]))
    for first, xyz, rpy in FINGER_BASES:
        parent = "palm_link"
        origins = [(xyz, rpy), ((0, 0, 0.0164), (0, 0, 0)), ((0, 0, 0.054), (0, 0, 0)),
                   ((0, 0, 0.0384), (0, 0, 0))]
        axes = [(0, 0, 1), (0, 1, 0), (0, 1, 0), (0, 1, 0)]
        for k in range(4):
            i = first + k
            child = f"link_{i}.0"
            s += z_box_link(child, FINGER_LENGTHS[k], FINGER_MASSES[k])
            lo, hi = FINGER_LIMITS[k]
            s += joint(f"joint_{i}.0", "revolute", parent, child, origins[k][0], origins[k][1], axes[k],
                       (lo, hi, HAND_VEL, HAND_EFFORT), HAND_DAMPING)
            parent = child
        tip = f"link_{first + 3}.0_tip"
        s += tip_link(tip)
        s += joint(f"joint_{first + 3}.0_tip", "fixed", parent, tip, (0, 0, 0.0267), (0, 0, 0))
    # Thumb.
    t12 = ((0.0358, 0.034, 0.0455), (-0.0179, 0.009, 0.0145))
    s += link("link_12.0", inertial(THUMB_MASSES[0], t12[1], t12[0]) + collision("box", t12[0], t12[1]))
    s += joint("joint_12.0", "revolute", "palm_link", "link_12.0", (-0.0182, 0.019333, -0.045987),
               (0, -1.65806279, -1.57079633), (-1, 0, 0), (*THUMB_LIMITS[0], HAND_VEL, HAND_EFFORT),
               HAND_DAMPING)
    origins = [None, (-0.027, 0.005, 0.0399), (0, 0, 0.0177), (0, 0, 0.0514)]
    axes = [None, (0, 0, 1), (0, 1, 0), (0, 1, 0)]
    parent = "link_12.0"
    for k in range(1, 4):
        i = 12 + k
        child = f"link_{i}.0"
        s += z_box_link(child, THUMB_LENGTHS[k], THUMB_MASSES[k])
        s += joint(f"joint_{i}.0", "revolute", parent, child, origins[k], (0, 0, 0), axes[k],
                   (*THUMB_LIMITS[k], HAND_VEL, HAND_EFFORT), HAND_DAMPING)
        parent = child
    s += tip_link("link_15.0_tip")
    s += joint("joint_15.0_tip", "fixed", "link_15.0", "link_15.0_tip", (0, 0, 0.0423), (0, 0, 0))
    return s


# ---------------------------------------------------------------- Franka Research 3
# (name, xyz, rpy, lower, upper, velocity, effort) from robot.md (franka_description fr3).
FR3_JOINTS = [
    ("fr3_joint1", (0, 0, 0.333), (0, 0, 0), -2.3093, 2.3093, 2.0, 87),
    ("fr3_joint2", (0, 0, 0), (-PI / 2, 0, 0), -1.5133, 1.5133, 1.0, 87),
    ("fr3_joint3", (0, -0.316, 0), (PI / 2, 0, 0), -2.4937, 2.4937, 1.5, 87),
    ("fr3_joint4", (0.0825, 0, 0), (PI / 2, 0, 0), -2.7478, -0.4461, 1.25, 87),
    ("fr3_joint5", (-0.0825, 0.384, 0), (-PI / 2, 0, 0), -2.48, 2.48, 3.0, 12),
    ("fr3_joint6", (0, 0, 0), (PI / 2, 0, 0), 0.8521, 4.2094, 1.5, 12),
    ("fr3_joint7", (0.088, 0, 0), (PI / 2, 0, 0), -2.6895, 2.6895, 3.0, 12),
]
# Collision bodies per arm link in the link frame: capsules written as a cylinder (axis z of the
# given rpy) plus two end spheres of the same radius. Approximate envelopes of the link housings
# (after franka_description's self-collision capsules); masses are approximate FR3 values.
# (link, mass, [(radius, length, xyz of the cylinder centre, rpy)])
FR3_LINKS = [
    ("fr3_link0", 2.40, [(0.08, 0.10, (-0.04, 0, 0.08), (0, PI / 2, 0))]),
    ("fr3_link1", 2.93, [(0.06, 0.2832, (0, 0, -0.1915), (0, 0, 0))]),
    ("fr3_link2", 2.94, [(0.06, 0.12, (0, 0, 0), (0, 0, 0))]),
    ("fr3_link3", 2.24, [(0.06, 0.15, (0, 0, -0.145), (0, 0, 0))]),
    ("fr3_link4", 2.62, [(0.06, 0.12, (0, 0, 0), (0, 0, 0))]),
    ("fr3_link5", 2.33, [(0.06, 0.10, (0, 0, -0.26), (0, 0, 0)),
                         (0.025, 0.14, (0, 0.08, -0.13), (0, 0, 0))]),
    ("fr3_link6", 1.82, [(0.05, 0.08, (0, 0, -0.03), (0, 0, 0))]),
    ("fr3_link7", 0.63, [(0.04, 0.14, (0, 0, 0.01), (0, 0, 0))]),
]


def rot_z_axis(rpy):
    """Direction of the local z axis after rpy (URDF fixed-axis XYZ: R = Rz(y) Ry(p) Rx(r))."""
    r, p, y = rpy
    # R * (0,0,1) = third column of Rz(y) Ry(p) Rx(r)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)


def capsule(radius, length, xyz, rpy):
    a = rot_z_axis(rpy)
    s = collision("cylinder", (radius, length), xyz, rpy)
    for sign in (-1, 1):
        c = tuple(xyz[i] + sign * 0.5 * length * a[i] for i in range(3))
        s += collision("sphere", (radius,), c)
    return s


def arm():
    s = ""
    for name, mass, caps in FR3_LINKS:
        body = ""
        r, length, xyz, rpy = caps[0]
        a = rot_z_axis(rpy)
        size = tuple(2 * r + length * abs(a[i]) for i in range(3))
        body += inertial(mass, xyz, size)
        for c in caps:
            body += capsule(*c)
        s += link(name, body)
    parent = "fr3_link0"
    for k, (name, xyz, rpy, lo, hi, vel, eff) in enumerate(FR3_JOINTS):
        child = f"fr3_link{k + 1}"
        s += joint(name, "revolute", parent, child, xyz, rpy, (0, 0, 1), (lo, hi, vel, eff))
        parent = child
    s += link("fr3_link8")
    s += joint("fr3_joint8", "fixed", "fr3_link7", "fr3_link8", (0, 0, 0.107), (0, 0, 0))
    s += link("fr3_flange")
    s += joint("fr3_flange_joint", "fixed", "fr3_link8", "fr3_flange", (0, 0, 0), (0, 0, -PI / 4))
    # PONG side mount: a printed connector carrying the hand on its side and the ZED 2i camera.
    # The connector body is an assumed 9 x 6 x 4 cm block (its envelope only; 0.2 kg assumed).
    conn = ((0.09, 0.06, 0.04), (0.045, 0, 0.02))
    s += link("connector", inertial(0.2, conn[1], conn[0]) + collision("box", conn[0], conn[1]))
    s += joint("connector_joint", "fixed", "fr3_flange", "connector", (0, 0, 0), (0, 0, 0))
    cam = ((0.03, 0.175, 0.03), (0, 0, 0))  # ZED 2i envelope 175 x 30 x 33 mm, 0.166 kg
    s += link("camera_link", inertial(0.166, cam[1], cam[0]) + collision("box", cam[0], cam[1]))
    s += joint("camera_joint", "fixed", "connector", "camera_link", (-0.05568, 0, 0.021804), (0, -PI / 2, 0))
    s += joint("palm_joint", "fixed", "connector", "palm_link", (0.13398, 0, 0.0265), (PI, -PI / 2, 0))
    return s


HEADER = """<?xml version="1.0"?>
<!-- {what}
     Written by the pong project from public kinematic numbers (shared/design/robot.md: Allegro v4
     ROS description, MuJoCo Menagerie wonik_allegro, franka_description fr3); generated by
     datasets/robots/generate_urdf.py. No meshes: primitive collision geometry only, inertias of
     solid boxes about the COM. SI units (m, rad, kg). -->
<robot name="{name}">
"""


def main():
    with open(os.path.join(HERE, "fr3_allegro.urdf"), "w") as out:
        out.write(HEADER.format(what="Franka Research 3 + Allegro right hand v4 on the PONG side mount, ZED 2i wrist camera.",
                                name="fr3_allegro"))
        out.write(arm())
        out.write(hand())
        out.write("</robot>\n")
    with open(os.path.join(HERE, "allegro_right.urdf"), "w") as out:
        out.write(HEADER.format(what="Allegro right hand v4 alone (root palm_link) for free-floating synthesis.",
                                name="allegro_right"))
        out.write(hand())
        out.write("</robot>\n")


if __name__ == "__main__":
    main()
