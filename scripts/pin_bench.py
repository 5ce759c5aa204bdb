#!/usr/bin/env python3
"""Time in Pinocchio the calls of /work/notes/robot-bench-contract.md (benches/dynamics.rs).

Ids and calls (same semantics as the Rust benchmark):
  fk               framesForwardKinematics(model, data, q)
  frame_jacobians  computeJointJacobians(model, data, q), then getFrameJacobian(...,
                   LOCAL_WORLD_ALIGNED) for LEFT_PALM, RIGHT_PALM, LEFT_SOLE, RIGHT_SOLE, CHEST,
                   HEAD_CAMERA
  crba             crba(model, data, q)  (upper triangle only, as Pinocchio does)
  rnea             rnea(model, data, q, v, a)
  centroidal       dccrba(model, data, q, v)  (A_G and dA_G; the product dA_G v is not included)

Timing is from Python through the bindings: timeit with `--number` calls per sample and
`--repeat` samples; per-call median and minimum over the samples. Each binding call also pays
the Python→C++ dispatch and argument conversion; `call_overhead` times a trivial binding
(isNormalized: a quaternion norm) with the same (model, q) arguments to show its size.
getFrameJacobian also allocates a new 6×nv NumPy array per call.

Usage: python3 scripts/pin_bench.py [--urdf robots/nadia/nadia.urdf] [--out JSON]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import timeit

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pin_fixture import sample_state  # noqa: E402  (same state distribution as the fixture)

JACOBIAN_FRAMES = ["LEFT_PALM", "RIGHT_PALM", "LEFT_SOLE", "RIGHT_SOLE", "CHEST", "HEAD_CAMERA"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", default=os.path.join("robots", "nadia", "nadia.urdf"))
    ap.add_argument("--out", default="-", help="JSON output path, - for stdout")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--number", type=int, default=2000, help="calls per sample")
    ap.add_argument("--repeat", type=int, default=30, help="samples")
    ap.add_argument("--state-out", help="also write the benchmarked q, v, a (one line each)")
    args = ap.parse_args()

    model = pin.buildModelFromUrdf(args.urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    q, v, a = sample_state(model, np.random.default_rng(args.seed))
    if args.state_out:
        with open(args.state_out, "w", encoding="utf-8") as f:
            for x in (q, v, a):
                f.write(" ".join(repr(float(e)) for e in x) + "\n")
    fids = [model.getFrameId(f, pin.FrameType.BODY) for f in JACOBIAN_FRAMES]
    lwa = pin.LOCAL_WORLD_ALIGNED

    def frame_jacobians():
        pin.computeJointJacobians(model, data, q)
        for fid in fids:
            pin.getFrameJacobian(model, data, fid, lwa)

    ops = {
        "call_overhead": lambda: pin.isNormalized(model, q),
        "fk": lambda: pin.framesForwardKinematics(model, data, q),
        "frame_jacobians": frame_jacobians,
        "crba": lambda: pin.crba(model, data, q),
        "rnea": lambda: pin.rnea(model, data, q, v, a),
        "centroidal": lambda: pin.dccrba(model, data, q, v),
    }
    results = {}
    for name, fn in ops.items():
        fn()  # warm up
        samples = timeit.repeat(fn, number=args.number, repeat=args.repeat)
        per_call = [s / args.number * 1e9 for s in samples]
        results[name] = {
            "median_ns": statistics.median(per_call),
            "min_ns": min(per_call),
            "number": args.number,
            "repeat": args.repeat,
        }
        print("%-16s median %9.1f ns  min %9.1f ns" % (name, results[name]["median_ns"],
              results[name]["min_ns"]), file=sys.stderr)
    report = {
        "generator": "scripts/pin_bench.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "urdf": args.urdf,
        "nq": int(model.nq),
        "nv": int(model.nv),
        "timing": "Python timeit through the bindings; per-call median/min over samples",
        "ops": results,
    }
    text = json.dumps(report, indent=1) + "\n"
    if args.out == "-":
        sys.stdout.write(text)
    else:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
