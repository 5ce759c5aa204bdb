#!/usr/bin/env python3
"""Write a Pinocchio reference fixture (JSON) for a URDF with a free-flyer root.

The fixture holds seeded random states (q, v, a) and what Pinocchio computes for them:
mass matrix M (crba, both triangles), non-linear effects h = nle(q, v), inverse dynamics
tau = rnea(q, v, a), generalized gravity g(q), placements of the chosen frames with their
Jacobians in the LOCAL, WORLD and LOCAL_WORLD_ALIGNED senses, centre of mass c, its velocity,
its Jacobian, the centroidal momentum matrix A_G (ccrba), the centroidal momentum h_G = A_G v
and the drift dA_G v (dccrba times v; checked against computeCentroidalMomentumTimeVariation
with a = 0). tests/models/robot_pinocchio.rs reads it; no Python runs at test time.

Conventions are Pinocchio's: q = [x, y, z, qx, qy, qz, qw, joints], v = [base linear velocity
in the base frame, base angular velocity in the base frame, joint rates]; spatial vectors are
[linear; angular]; gravity (0, 0, -9.81). Matrices are lists of rows.

Usage:
  python3 scripts/pin_fixture.py --urdf robots/nadia/nadia.urdf \
      --out fixtures/pinocchio_nadia.json --configs 20 --seed 7 \
      [--frames LEFT_PALM,RIGHT_PALM,...]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import sys
import tempfile

import numpy as np
import pinocchio as pin

NADIA_FRAMES = [
    "LEFT_PALM",
    "RIGHT_PALM",
    "LEFT_SOLE",
    "RIGHT_SOLE",
    "CHEST",
    "HEAD_CAMERA",
    "LEFT_FOREARM",
    "RIGHT_FOREARM",
]

# Sampling ranges (recorded in the fixture).
BASE_POSITION_LOW = [-1.0, -1.0, 0.5]
BASE_POSITION_HIGH = [1.0, 1.0, 1.5]
BASE_LINEAR_VELOCITY = 1.0  # m/s, each component in [-x, x]
BASE_ANGULAR_VELOCITY = 1.0  # rad/s
BASE_LINEAR_ACCELERATION = 5.0  # m/s^2
BASE_ANGULAR_ACCELERATION = 5.0  # rad/s^2
JOINT_ACCELERATION = 20.0  # rad/s^2
DEFAULT_JOINT_VELOCITY = 2.0  # rad/s where the URDF gives no usable velocity limit (<= 0)
SELF_CHECK_TOL = 1e-9


def rows(mat: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in row] for row in np.asarray(mat)]


def flat(vec: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(vec).reshape(-1)]


def joint_table(model: pin.Model) -> list[dict]:
    """Actuated joints in Pinocchio's order (universe and the free flyer excluded)."""
    table = []
    for jid in range(2, model.njoints):
        j = model.joints[jid]
        table.append(
            {
                "name": model.names[jid],
                "type": j.shortname(),
                "idx_q": int(j.idx_q),
                "idx_v": int(j.idx_v),
                "nq": int(j.nq),
                "nv": int(j.nv),
            }
        )
    return table


def sample_state(model: pin.Model, rng: np.random.Generator):
    q = np.zeros(model.nq)
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    q[0:3] = rng.uniform(BASE_POSITION_LOW, BASE_POSITION_HIGH)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    v[0:3] = rng.uniform(-BASE_LINEAR_VELOCITY, BASE_LINEAR_VELOCITY, 3)
    v[3:6] = rng.uniform(-BASE_ANGULAR_VELOCITY, BASE_ANGULAR_VELOCITY, 3)
    a[0:3] = rng.uniform(-BASE_LINEAR_ACCELERATION, BASE_LINEAR_ACCELERATION, 3)
    a[3:6] = rng.uniform(-BASE_ANGULAR_ACCELERATION, BASE_ANGULAR_ACCELERATION, 3)
    for jid in range(2, model.njoints):
        j = model.joints[jid]
        if j.nq == 1 and j.nv == 1:
            lo = model.lowerPositionLimit[j.idx_q]
            hi = model.upperPositionLimit[j.idx_q]
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                lo, hi = -math.pi, math.pi
            q[j.idx_q] = rng.uniform(lo, hi)
        elif j.nq == 2 and j.nv == 1:  # continuous joint: (cos, sin)
            theta = rng.uniform(-math.pi, math.pi)
            q[j.idx_q] = math.cos(theta)
            q[j.idx_q + 1] = math.sin(theta)
        else:
            raise SystemExit("unsupported joint %s (%s)" % (model.names[jid], j.shortname()))
        vmax = model.velocityLimit[j.idx_v]
        if not (math.isfinite(vmax) and vmax > 0.0):
            vmax = DEFAULT_JOINT_VELOCITY
        v[j.idx_v] = rng.uniform(-vmax, vmax)
        a[j.idx_v] = rng.uniform(-JOINT_ACCELERATION, JOINT_ACCELERATION)
    return q, v, a


def compute_case(model: pin.Model, data: pin.Data, frame_ids, q, v, a) -> dict:
    nv = model.nv
    mass = pin.crba(model, data, q).copy()
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills only the upper triangle
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    tau = pin.rnea(model, data, q, v, a).copy()
    gravity = pin.computeGeneralizedGravity(model, data, q).copy()

    # self-consistency of the reference
    err = np.max(np.abs(mass @ a + nle - tau))
    assert err < SELF_CHECK_TOL, "rnea != M a + h (%g)" % err

    pin.centerOfMass(model, data, q, v)  # fills data.com[0] and data.vcom[0]
    com = np.array(data.com[0]).copy()
    vcom = np.array(data.vcom[0]).copy()
    jcom = pin.jacobianCenterOfMass(model, data, q).copy()

    ag = pin.ccrba(model, data, q, v).copy()
    hg = np.array(data.hg.vector).copy()
    dag = pin.dccrba(model, data, q, v).copy()
    dag_v = dag @ v
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(nv))
    dhg = np.array(data.dhg.vector).copy()
    err = np.max(np.abs(dhg - dag_v))
    assert err < SELF_CHECK_TOL, "dccrba v != dhg(a=0) (%g)" % err
    err = np.max(np.abs(ag @ v - hg))
    assert err < SELF_CHECK_TOL, "A_G v != h_G (%g)" % err

    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    frames = {}
    for name, fid in frame_ids:
        placement = data.oMf[fid]
        frames[name] = {
            "translation": flat(placement.translation),
            "rotation": rows(placement.rotation),
            "jacobian_local": rows(pin.getFrameJacobian(model, data, fid, pin.LOCAL)),
            "jacobian_world": rows(pin.getFrameJacobian(model, data, fid, pin.WORLD)),
            "jacobian_local_world_aligned": rows(
                pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            ),
        }
    return {
        "q": flat(q),
        "v": flat(v),
        "a": flat(a),
        "mass_matrix": rows(mass),
        "nle": flat(nle),
        "tau": flat(tau),
        "gravity_torque": flat(gravity),
        "com": flat(com),
        "vcom": flat(vcom),
        "com_jacobian": rows(jcom),
        "centroidal_matrix": rows(ag),
        "centroidal_momentum": flat(hg),
        "centroidal_drift": flat(dag_v),
        "frames": frames,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--configs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument(
        "--frames",
        default=",".join(NADIA_FRAMES),
        help="comma-separated frame (link) names to record placements and Jacobians for",
    )
    args = ap.parse_args()

    model = pin.buildModelFromUrdf(args.urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    frame_ids = []
    for name in [f for f in args.frames.split(",") if f]:
        # a link's frame (a link on a fixed joint is a BODY frame too)
        if not model.existFrame(name, pin.FrameType.BODY):
            print("link frame %r not in %s" % (name, args.urdf), file=sys.stderr)
            return 2
        frame_ids.append((name, model.getFrameId(name, pin.FrameType.BODY)))

    rng = np.random.default_rng(args.seed)
    cases = []
    for _ in range(args.configs):
        q, v, a = sample_state(model, rng)
        cases.append(compute_case(model, data, frame_ids, q, v, a))

    with open(args.urdf, "rb") as f:
        urdf_sha256 = hashlib.sha256(f.read()).hexdigest()
    fixture = {
        "generator": "scripts/pin_fixture.py",
        "command": " ".join(
            [
                "scripts/pin_fixture.py",
                "--urdf", args.urdf,
                "--out", args.out,
                "--configs", str(args.configs),
                "--seed", str(args.seed),
                "--frames", args.frames,
            ]
        ),
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "urdf": os.path.basename(args.urdf),
        "urdf_sha256": urdf_sha256,
        "seed": args.seed,
        "conventions": (
            "q = [x, y, z, qx, qy, qz, qw, joints]; v = [base linear (base frame), base angular "
            "(base frame), joint rates]; spatial vectors [linear; angular]; matrices as rows; "
            "centroidal quantities about the CoM with world-aligned axes"
        ),
        "sampling": {
            "base_position_low": BASE_POSITION_LOW,
            "base_position_high": BASE_POSITION_HIGH,
            "base_orientation": "uniform on the unit quaternions",
            "base_linear_velocity": BASE_LINEAR_VELOCITY,
            "base_angular_velocity": BASE_ANGULAR_VELOCITY,
            "base_linear_acceleration": BASE_LINEAR_ACCELERATION,
            "base_angular_acceleration": BASE_ANGULAR_ACCELERATION,
            "joint_position": "uniform within the URDF limits",
            "joint_velocity": "uniform within +-URDF velocity limit (%g rad/s if none)"
            % DEFAULT_JOINT_VELOCITY,
            "joint_acceleration": JOINT_ACCELERATION,
        },
        "gravity": flat(model.gravity.linear),
        "total_mass": float(pin.computeTotalMass(model)),
        "nq": int(model.nq),
        "nv": int(model.nv),
        "joint_names": [model.names[j] for j in range(2, model.njoints)],
        "joints": joint_table(model),
        "frame_names": [name for name, _ in frame_ids],
        "cases": cases,
    }
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".fixture-", suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(fixture, f, separators=(",", ":"))
        f.write("\n")
    os.chmod(tmp, 0o644)  # mkstemp creates 0600
    os.replace(tmp, args.out)
    print("wrote %s: %d cases, nq %d, nv %d, %d frames"
          % (args.out, len(cases), model.nq, model.nv, len(frame_ids)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
