#!/usr/bin/env python3
"""Generate robots/nadia/nadia.urdf, a Nadia-class humanoid, from public anthropometric facts.

Every number below is either an anthropometric fraction (Winter, "Biomechanics and Motor
Control of Human Movement", 4th ed., 2009, Table 4.1 and Fig. 4.1: segment lengths as
fractions of body height H, segment masses as fractions of body mass), a design choice stated
beside it, or derived: every inertia tensor is computed here from the link's primitive shape
(box, cylinder, sphere; uniform density) and its mass, and the same primitive is the link's
collision and visual shape. The robot stands upright with straight legs and flat soles at the
zero configuration; with the pelvis at NOMINAL_PELVIS_HEIGHT the soles are at z = 0.

Frames: pelvis frame X forward, Y left, Z up. Every joint frame is parallel to the pelvis frame
at the zero configuration, so a joint's axis is named by its suffix (Z yaw, X roll, Y pitch).

Usage: python3 scripts/gen_nadia_urdf.py [--out robots/nadia/nadia.urdf] [--check]
  --check  exit 1 if the file on disk differs from what would be generated.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile

# --- body size ------------------------------------------------------------------------------

H = 1.70  # standing height, m (Nadia is publicly described as a human-sized humanoid, ~1.7 m)
M_BODY = 85.0  # mass of the anthropometric segments, kg; the actuator links add ACTUATOR_MASS

# Winter Table 4.1 segment mass fractions (of total body mass).
WINTER_MASS = {
    "hand": 0.006,
    "forearm": 0.016,
    "upper_arm": 0.028,
    "foot": 0.0145,
    "shank": 0.0465,
    "thigh": 0.100,
    "pelvis": 0.142,
    "thorax_abdomen": 0.216 + 0.139,  # thorax + abdomen: both move with the torso above the spine
    "head_neck": 0.081,
}


def mm(x: float) -> float:
    """Round a length to whole millimetres so the URDF numbers are readable and sums exact."""
    return round(x * 1000.0) / 1000.0


# Winter Fig. 4.1 segment lengths as fractions of H, rounded to mm.
ANKLE_HEIGHT = mm(0.039 * H)  # sole to ankle axis
SHANK = mm((0.285 - 0.039) * H)  # ankle to knee
THIGH = mm((0.530 - 0.285) * H)  # knee to hip
UPPER_ARM = mm(0.186 * H)  # shoulder to elbow
FOREARM = mm(0.146 * H)  # elbow to wrist
HAND = mm(0.108 * H)  # wrist to finger tip
FOOT_LENGTH = mm(0.152 * H)
SHOULDER_HALF_WIDTH = mm(0.259 * H / 2.0)  # shoulder joint centre, lateral
SHOULDER_HEIGHT = mm(0.818 * H)
EYE_HEIGHT = mm(0.936 * H)

# Design choices (stated in robots/nadia/README.md).
FOOT_WIDTH = 0.13  # wider than Winter's 0.055 H so the support polygon keeps a 5 cm CoM margin
HEEL_BEHIND_ANKLE = mm(0.25 * FOOT_LENGTH)  # ankle over the rear quarter of the foot
HIP_HALF_WIDTH = 0.09  # hip joint centres 0.18 m apart (human hip-joint-centre spacing)
PELVIS_WIDTH = mm(0.191 * H)  # Winter hip width, for the pelvis box
HIP_Z_TO_HIP_X = 0.06  # hip yaw actuator sits above the roll/pitch cross
PELVIS_TO_HIP_Z = 0.04  # pelvis frame origin above the hip yaw axis
PELVIS_TO_SPINE_Z = 0.05
SPINE_Z_TO_SPINE_X = 0.04
SPINE_X_TO_NECK_Z = 0.35
NECK_Z_TO_NECK_Y = 0.06
SHOULDER_Y_TO_SHOULDER_X = 0.02  # lateral
WRIST_Z_TO_WRIST_X = 0.04  # forearm-roll actuator just above the wrist cross
HEAD_RADIUS = 0.10

# Nominal pelvis height: soles at z = 0 with straight legs.
NOMINAL_PELVIS_HEIGHT = round(
    ANKLE_HEIGHT + SHANK + THIGH + HIP_Z_TO_HIP_X + PELVIS_TO_HIP_Z, 9
)
SPINE_X_HEIGHT = NOMINAL_PELVIS_HEIGHT + PELVIS_TO_SPINE_Z + SPINE_Z_TO_SPINE_X
SHOULDER_ABOVE_SPINE = round(SHOULDER_HEIGHT - SPINE_X_HEIGHT, 9)
NECK_Y_HEIGHT = SPINE_X_HEIGHT + SPINE_X_TO_NECK_Z + NECK_Z_TO_NECK_Y
HEAD_CENTRE_ABOVE_NECK_Y = round(H - HEAD_RADIUS - NECK_Y_HEIGHT, 9)  # head top at H
EYE_ABOVE_NECK_Y = round(EYE_HEIGHT - NECK_Y_HEIGHT, 9)

# Actuator links between the axes of multi-axis joints: small, physical masses (kg).
ACTUATOR_MASS = {
    "HIP_Z_LINK": 1.0,
    "HIP_X_LINK": 1.0,
    "ANKLE_Y_LINK": 0.5,
    "SPINE_Z_LINK": 1.0,
    "SPINE_X_LINK": 1.0,
    "SHOULDER_Y_LINK": 1.0,
    "SHOULDER_X_LINK": 1.0,
    "WRIST_Z_LINK": 0.5,
    "WRIST_X_LINK": 0.5,
    "NECK_Z_LINK": 1.0,
}


def seg_mass(name: str) -> float:
    return round(WINTER_MASS[name] * M_BODY, 4)


# --- joint limits ---------------------------------------------------------------------------
# (lower, upper) rad, velocity rad/s, effort N m. Left side; the right side mirrors X and Z.
# Positive Y rotation swings a hanging limb backward, positive X swings it to +Y (left).
LEG_LIMITS = {
    "HIP_Z": ((-0.8, 1.2), 10.0, 150.0),
    "HIP_X": ((-0.5, 1.0), 10.0, 250.0),
    "HIP_Y": ((-2.5, 1.0), 12.0, 300.0),
    "KNEE_Y": ((-0.05, 2.7), 12.0, 300.0),
    "ANKLE_Y": ((-1.0, 0.8), 12.0, 250.0),
    "ANKLE_X": ((-0.5, 0.5), 12.0, 120.0),
}
SPINE_LIMITS = {
    "SPINE_Z": ((-1.0, 1.0), 6.0, 200.0),
    "SPINE_X": ((-0.5, 0.5), 6.0, 250.0),
    "SPINE_Y": ((-0.4, 1.1), 6.0, 300.0),
}
ARM_LIMITS = {
    "SHOULDER_Y": ((-3.0, 1.0), 8.0, 120.0),
    "SHOULDER_X": ((-0.3, 2.8), 8.0, 120.0),
    "SHOULDER_Z": ((-1.5, 1.5), 8.0, 80.0),
    "ELBOW_Y": ((-2.6, 0.1), 8.0, 80.0),
    "WRIST_Z": ((-2.0, 2.0), 6.0, 30.0),
    "WRIST_X": ((-0.8, 0.8), 6.0, 30.0),
    "WRIST_Y": ((-1.0, 1.0), 6.0, 30.0),
}
NECK_LIMITS = {
    "NECK_Z": ((-1.2, 1.2), 5.0, 20.0),
    "NECK_Y": ((-0.6, 0.9), 5.0, 20.0),
}

AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
# rpy that turns a URDF cylinder (along local z) onto each axis
CYL_RPY = {"X": (0.0, math.pi / 2.0, 0.0), "Y": (math.pi / 2.0, 0.0, 0.0), "Z": (0.0, 0.0, 0.0)}


# --- primitive inertias (uniform density, about the centroid, in the shape frame) ----------


def box_inertia(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (
        m * (sy * sy + sz * sz) / 12.0,
        m * (sx * sx + sz * sz) / 12.0,
        m * (sx * sx + sy * sy) / 12.0,
    )


def cylinder_inertia(m: float, r: float, length: float) -> tuple[float, float, float]:
    """Cylinder along its local z axis."""
    ixx = m * (3.0 * r * r + length * length) / 12.0
    return (ixx, ixx, m * r * r / 2.0)


def sphere_inertia(m: float, r: float) -> tuple[float, float, float]:
    i = 2.0 * m * r * r / 5.0
    return (i, i, i)


class Shape:
    """A primitive placed in a link frame: geometry, origin, and the inertia it implies."""

    def __init__(self, kind: str, dims: tuple[float, ...], xyz, rpy=(0.0, 0.0, 0.0)):
        self.kind = kind
        self.dims = dims
        self.xyz = tuple(float(v) for v in xyz)
        self.rpy = tuple(float(v) for v in rpy)

    def principal_inertia(self, m: float) -> tuple[float, float, float]:
        if self.kind == "box":
            return box_inertia(m, *self.dims)
        if self.kind == "cylinder":
            return cylinder_inertia(m, *self.dims)
        if self.kind == "sphere":
            return sphere_inertia(m, *self.dims)
        raise ValueError(self.kind)

    def geometry_xml(self) -> str:
        if self.kind == "box":
            return '<box size="%s %s %s"/>' % tuple(num(v) for v in self.dims)
        if self.kind == "cylinder":
            return '<cylinder radius="%s" length="%s"/>' % (num(self.dims[0]), num(self.dims[1]))
        return '<sphere radius="%s"/>' % num(self.dims[0])


def box(sx, sy, sz, xyz):
    return Shape("box", (sx, sy, sz), xyz)


def cyl(axis: str, r: float, length: float, xyz):
    return Shape("cylinder", (r, length), xyz, CYL_RPY[axis])


def sphere(r, xyz):
    return Shape("sphere", (r,), xyz)


def num(v: float) -> str:
    """Shortest text that round-trips the double exactly."""
    if v == 0.0:
        return "0"
    return repr(float(v))


def vec(v) -> str:
    return " ".join(num(x) for x in v)


# --- model ----------------------------------------------------------------------------------


class Model:
    def __init__(self):
        self.links: list[str] = []
        self.joints: list[str] = []
        self.total_mass = 0.0
        self.masses: list[tuple[str, float]] = []
        self.joint_table: list[tuple] = []

    def link(self, name: str, mass: float | None = None, shape: Shape | None = None):
        out = ['  <link name="%s">' % name]
        if mass is not None:
            assert shape is not None
            ixx, iyy, izz = shape.principal_inertia(mass)
            out += [
                "    <inertial>",
                '      <origin xyz="%s" rpy="%s"/>' % (vec(shape.xyz), vec(shape.rpy)),
                '      <mass value="%s"/>' % num(mass),
                '      <inertia ixx="%s" ixy="0" ixz="0" iyy="%s" iyz="0" izz="%s"/>'
                % (num(ixx), num(iyy), num(izz)),
                "    </inertial>",
            ]
            self.total_mass += mass
            self.masses.append((name, mass))
        if shape is not None:
            for tag in ("visual", "collision"):
                out += [
                    "    <%s>" % tag,
                    '      <origin xyz="%s" rpy="%s"/>' % (vec(shape.xyz), vec(shape.rpy)),
                    "      <geometry>%s</geometry>" % shape.geometry_xml(),
                    "    </%s>" % tag,
                ]
        out.append("  </link>")
        self.links.append("\n".join(out))

    def revolute(self, name, parent, child, xyz, axis: str, limits, sign=1.0):
        (lo, hi), vel, eff = limits
        if sign < 0:  # mirror a left-side range onto the right side
            lo, hi = -hi, -lo
        self.joints.append(
            "\n".join(
                [
                    '  <joint name="%s" type="revolute">' % name,
                    '    <parent link="%s"/>' % parent,
                    '    <child link="%s"/>' % child,
                    '    <origin xyz="%s" rpy="0 0 0"/>' % vec(xyz),
                    '    <axis xyz="%s"/>' % vec(AXES[axis]),
                    '    <limit lower="%s" upper="%s" velocity="%s" effort="%s"/>'
                    % (num(lo), num(hi), num(vel), num(eff)),
                    "  </joint>",
                ]
            )
        )
        self.joint_table.append((name, parent, child, axis, lo, hi, vel, eff))

    def fixed(self, name, parent, child, xyz, rpy=(0.0, 0.0, 0.0)):
        self.joints.append(
            "\n".join(
                [
                    '  <joint name="%s_JOINT" type="fixed">' % name,
                    '    <parent link="%s"/>' % parent,
                    '    <child link="%s"/>' % child,
                    '    <origin xyz="%s" rpy="%s"/>' % (vec(xyz), vec(rpy)),
                    "  </joint>",
                ]
            )
        )
        self.link(child)  # a massless frame, merged into its parent body

    def xml(self) -> str:
        head = [
            '<?xml version="1.0"?>',
            "<!-- Generated by scripts/gen_nadia_urdf.py; do not edit by hand. -->",
            "<!-- Nadia-class humanoid: %.2f m, %.3f kg, pelvis at %.3f m when standing. -->"
            % (H, self.total_mass, NOMINAL_PELVIS_HEIGHT),
            '<robot name="nadia">',
        ]
        return "\n".join(head + self.links + self.joints + ["</robot>", ""])


def build() -> Model:
    m = Model()
    m.link(
        "PELVIS",
        seg_mass("pelvis"),
        box(0.20, PELVIS_WIDTH, 0.16, (0.0, 0.0, -0.02)),
    )

    for side, s in (("LEFT", 1.0), ("RIGHT", -1.0)):
        p = side + "_"
        lim = LEG_LIMITS
        m.link(p + "HIP_Z_LINK", ACTUATOR_MASS["HIP_Z_LINK"],
               cyl("Z", 0.05, 0.08, (0.0, 0.0, -HIP_Z_TO_HIP_X / 2.0)))
        m.link(p + "HIP_X_LINK", ACTUATOR_MASS["HIP_X_LINK"], cyl("X", 0.05, 0.10, (0, 0, 0)))
        m.link(p + "THIGH", seg_mass("thigh"), cyl("Z", 0.07, THIGH, (0.0, 0.0, -THIGH / 2.0)))
        m.link(p + "SHIN", seg_mass("shank"), cyl("Z", 0.05, SHANK, (0.0, 0.0, -SHANK / 2.0)))
        m.link(p + "ANKLE_Y_LINK", ACTUATOR_MASS["ANKLE_Y_LINK"], cyl("Y", 0.03, 0.06, (0, 0, 0)))
        foot_x = FOOT_LENGTH / 2.0 - HEEL_BEHIND_ANKLE
        m.link(
            p + "FOOT",
            seg_mass("foot"),
            box(FOOT_LENGTH, FOOT_WIDTH, ANKLE_HEIGHT, (foot_x, 0.0, -ANKLE_HEIGHT / 2.0)),
        )
        hip_sign = s  # X and Z ranges mirror on the right
        m.revolute(p + "HIP_Z", "PELVIS", p + "HIP_Z_LINK",
                   (0.0, s * HIP_HALF_WIDTH, -PELVIS_TO_HIP_Z), "Z", lim["HIP_Z"], hip_sign)
        m.revolute(p + "HIP_X", p + "HIP_Z_LINK", p + "HIP_X_LINK",
                   (0.0, 0.0, -HIP_Z_TO_HIP_X), "X", lim["HIP_X"], hip_sign)
        m.revolute(p + "HIP_Y", p + "HIP_X_LINK", p + "THIGH", (0, 0, 0), "Y", lim["HIP_Y"])
        m.revolute(p + "KNEE_Y", p + "THIGH", p + "SHIN", (0.0, 0.0, -THIGH), "Y", lim["KNEE_Y"])
        m.revolute(p + "ANKLE_Y", p + "SHIN", p + "ANKLE_Y_LINK",
                   (0.0, 0.0, -SHANK), "Y", lim["ANKLE_Y"])
        m.revolute(p + "ANKLE_X", p + "ANKLE_Y_LINK", p + "FOOT",
                   (0, 0, 0), "X", lim["ANKLE_X"], hip_sign)
        m.fixed(p + "SOLE", p + "FOOT", p + "SOLE", (0.0, 0.0, -ANKLE_HEIGHT))
        front = FOOT_LENGTH - HEEL_BEHIND_ANKLE
        for fb, x in (("FRONT", front), ("BACK", -HEEL_BEHIND_ANKLE)):
            for lr, y in (("LEFT", FOOT_WIDTH / 2.0), ("RIGHT", -FOOT_WIDTH / 2.0)):
                name = "%sSOLE_%s_%s" % (p, fb, lr)
                m.fixed(name, p + "SOLE", name, (x, y, 0.0))

    # spine and torso
    m.link("SPINE_Z_LINK", ACTUATOR_MASS["SPINE_Z_LINK"],
           cyl("Z", 0.06, 0.04, (0.0, 0.0, SPINE_Z_TO_SPINE_X / 2.0)))
    m.link("SPINE_X_LINK", ACTUATOR_MASS["SPINE_X_LINK"], cyl("X", 0.05, 0.10, (0, 0, 0)))
    torso_h = 0.38
    m.link("TORSO", seg_mass("thorax_abdomen"), box(0.22, 0.36, torso_h, (0.0, 0.0, torso_h / 2)))
    m.revolute("SPINE_Z", "PELVIS", "SPINE_Z_LINK", (0.0, 0.0, PELVIS_TO_SPINE_Z), "Z",
               SPINE_LIMITS["SPINE_Z"])
    m.revolute("SPINE_X", "SPINE_Z_LINK", "SPINE_X_LINK", (0.0, 0.0, SPINE_Z_TO_SPINE_X), "X",
               SPINE_LIMITS["SPINE_X"])
    m.revolute("SPINE_Y", "SPINE_X_LINK", "TORSO", (0, 0, 0), "Y", SPINE_LIMITS["SPINE_Y"])
    m.fixed("CHEST", "TORSO", "CHEST", (0.11, 0.0, 0.25))

    # neck and head
    m.link("NECK_Z_LINK", ACTUATOR_MASS["NECK_Z_LINK"],
           cyl("Z", 0.04, NECK_Z_TO_NECK_Y, (0.0, 0.0, NECK_Z_TO_NECK_Y / 2.0)))
    m.link("HEAD", seg_mass("head_neck"), sphere(HEAD_RADIUS, (0.02, 0.0, HEAD_CENTRE_ABOVE_NECK_Y)))
    m.revolute("NECK_Z", "TORSO", "NECK_Z_LINK", (0.0, 0.0, SPINE_X_TO_NECK_Z), "Z",
               NECK_LIMITS["NECK_Z"])
    m.revolute("NECK_Y", "NECK_Z_LINK", "HEAD", (0.0, 0.0, NECK_Z_TO_NECK_Y), "Y",
               NECK_LIMITS["NECK_Y"])
    # camera looks forward, pitched 0.3 rad down (a positive Y rotation tips X down)
    m.fixed("HEAD_CAMERA", "HEAD", "HEAD_CAMERA", (0.11, 0.0, EYE_ABOVE_NECK_Y), (0.0, 0.3, 0.0))

    # arms
    for side, s in (("LEFT", 1.0), ("RIGHT", -1.0)):
        p = side + "_"
        lim = ARM_LIMITS
        m.link(p + "SHOULDER_Y_LINK", ACTUATOR_MASS["SHOULDER_Y_LINK"],
               cyl("Y", 0.05, 0.08, (0.0, s * SHOULDER_Y_TO_SHOULDER_X / 2.0, 0.0)))
        m.link(p + "SHOULDER_X_LINK", ACTUATOR_MASS["SHOULDER_X_LINK"],
               cyl("X", 0.045, 0.09, (0, 0, 0)))
        m.link(p + "UPPER_ARM", seg_mass("upper_arm"),
               cyl("Z", 0.05, UPPER_ARM, (0.0, 0.0, -UPPER_ARM / 2.0)))
        fore = FOREARM - WRIST_Z_TO_WRIST_X
        m.link(p + "FOREARM_LINK", seg_mass("forearm"), cyl("Z", 0.04, fore, (0.0, 0.0, -fore / 2)))
        m.link(p + "WRIST_Z_LINK", ACTUATOR_MASS["WRIST_Z_LINK"],
               cyl("Z", 0.035, WRIST_Z_TO_WRIST_X, (0.0, 0.0, -WRIST_Z_TO_WRIST_X / 2.0)))
        m.link(p + "WRIST_X_LINK", ACTUATOR_MASS["WRIST_X_LINK"], cyl("X", 0.03, 0.06, (0, 0, 0)))
        m.link(p + "HAND", seg_mass("hand"), box(0.09, 0.04, HAND, (0.0, 0.0, -HAND / 2.0)))
        m.revolute(p + "SHOULDER_Y", "TORSO", p + "SHOULDER_Y_LINK",
                   (0.0, s * (SHOULDER_HALF_WIDTH - SHOULDER_Y_TO_SHOULDER_X),
                    SHOULDER_ABOVE_SPINE), "Y", lim["SHOULDER_Y"])
        m.revolute(p + "SHOULDER_X", p + "SHOULDER_Y_LINK", p + "SHOULDER_X_LINK",
                   (0.0, s * SHOULDER_Y_TO_SHOULDER_X, 0.0), "X", lim["SHOULDER_X"], s)
        m.revolute(p + "SHOULDER_Z", p + "SHOULDER_X_LINK", p + "UPPER_ARM", (0, 0, 0), "Z",
                   lim["SHOULDER_Z"], s)
        m.revolute(p + "ELBOW_Y", p + "UPPER_ARM", p + "FOREARM_LINK", (0.0, 0.0, -UPPER_ARM),
                   "Y", lim["ELBOW_Y"])
        m.revolute(p + "WRIST_Z", p + "FOREARM_LINK", p + "WRIST_Z_LINK", (0.0, 0.0, -fore), "Z",
                   lim["WRIST_Z"], s)
        m.revolute(p + "WRIST_X", p + "WRIST_Z_LINK", p + "WRIST_X_LINK",
                   (0.0, 0.0, -WRIST_Z_TO_WRIST_X), "X", lim["WRIST_X"], s)
        m.revolute(p + "WRIST_Y", p + "WRIST_X_LINK", p + "HAND", (0, 0, 0), "Y", lim["WRIST_Y"])
        m.fixed(p + "FOREARM", p + "FOREARM_LINK", p + "FOREARM", (0.0, 0.0, -fore / 2.0))
        # grasp point in the middle of the palm; its z axis points out of the palm (medially)
        m.fixed(p + "PALM", p + "HAND", p + "PALM", (0.0, 0.0, -0.09), (s * math.pi / 2, 0.0, 0.0))
    return m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join("robots", "nadia", "nadia.urdf"))
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--summary", action="store_true", help="print masses, joints, heights")
    args = ap.parse_args()
    model = build()
    text = model.xml()
    if args.summary:
        print("height %.3f m, total mass %.4f kg, nominal pelvis height %.3f m"
              % (H, model.total_mass, NOMINAL_PELVIS_HEIGHT))
        for name, mass in model.masses:
            print("  %-22s %8.4f kg" % (name, mass))
        for row in model.joint_table:
            print("  %-18s %-18s %-18s %s [%6.2f, %6.2f] %5.1f rad/s %6.1f N m" % row)
    if args.check:
        with open(args.out, encoding="utf-8") as f:
            if f.read() != text:
                print("%s is out of date; run scripts/gen_nadia_urdf.py" % args.out, file=sys.stderr)
                return 1
        return 0
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".nadia-", suffix=".urdf")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
    os.chmod(tmp, 0o644)  # mkstemp creates 0600
    os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
