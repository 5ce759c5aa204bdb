#!/usr/bin/env python3
"""Write the `## ProMP` section of results/bench.md from criterion's and mp_bench.py's output.

Called by scripts/bench_promp.sh. Reads criterion's `<dir>/<bench>/new/estimates.json` (median
point estimate, ns) and mp_bench.py's JSON (median seconds); replaces only the `## ProMP`
section of the output file (up to the next `## ` heading), keeping everything else; writes a
temporary file and renames it.
"""

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_section import replace_section  # noqa: E402

OPS = [
    # (criterion id, mp_bench key, what)
    ("learn", "learn", "learn: 20 demos, 7-column pose layout, 20 basis functions, 200 samples each"),
    ("condition", "condition", "condition: 10 via-points + goal (posterior μ̂ and Σ̂)"),
    ("condition_dense", "condition",
     "condition: same, dense Σ_w (no factor; models from many demonstrations)"),
    ("condition_mean_only", "condition",
     "condition: 10 via-points + goal, posterior mean μ̂ only"),
    ("recognize", "recognize", "recognize: K = 5 ProMPs, n_obs = 20"),
    ("mean_trajectory", "mean_trajectory",
     "mean trajectory: 200 samples, pose layout (incl. exp map to quaternions)"),
    ("mean_trajectory_learned", "mean_trajectory",
     "mean trajectory: 200 samples, 6-D learned space"),
]
CONDITION_TARGET_US = 20.0
CONDITION_TARGET_RATIO = 50.0


def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, check=True, capture_output=True,
                              text=True).stdout.strip()
    except subprocess.CalledProcessError:
        return "unknown"


def fmt_time(seconds):
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3f} ms"
    return f"{seconds:.3f} s"


def fmt_ratio(ratio):
    return f"{ratio:.1f}×" if ratio < 10 else f"{ratio:,.0f}×"


def criterion_median(directory, name):
    path = os.path.join(directory, name, "new", "estimates.json")
    with open(path) as f:
        est = json.load(f)
    m = est["median"]
    return (m["point_estimate"] * 1e-9, m["confidence_interval"]["lower_bound"] * 1e-9,
            m["confidence_interval"]["upper_bound"] * 1e-9)


def section(args):
    with open(args.mp) as f:
        mp = json.load(f)
    cpu = sh("lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1")
    cores = sh("nproc")
    rustc = sh("rustc --version")
    commit = sh("git rev-parse --short HEAD")
    dirty = sh("git status --porcelain --untracked-files=no -- src benches Cargo.toml Cargo.lock")
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    rows = []
    cond = None
    for cid, key, what in OPS:
        med, lo, hi = criterion_median(args.criterion, cid)
        base = mp["results"][key]["median_s"]
        ratio = base / med
        rows.append(f"| {what} | {fmt_time(med)} [{fmt_time(lo)}, {fmt_time(hi)}] "
                    f"| {fmt_time(base)} | {fmt_ratio(ratio)} |")
        if cid == "condition":
            cond = (med, ratio)

    lines = [
        "## ProMP",
        "",
        f"Measured {now} by `bash scripts/bench_promp.sh` (criterion `benches/promp.rs` and "
        "`scripts/mp_bench.py` in the same run). Regenerate with the same command after "
        "`pip install -r scripts/requirements-mp.txt`.",
        "",
        f"- Code: commit {commit}"
        + (" with uncommitted changes to src/, benches/ or Cargo files" if dirty else ""),
        f"- Machine: {cpu}, {cores} cores",
        f"- Rust: {rustc}, `cargo bench` (release profile), single thread",
        f"- Load average (1 min) before / after the run: {args.load_before} / "
        f"{args.load_after} — anything above ~0.5 means other processes shared the 2 cores "
        "and the figures are pessimistic for both sides",
        f"- Baseline: movement_primitives {mp['movement_primitives']}, Python {mp['python']}, "
        f"numpy {mp['numpy']}, BLAS: {'; '.join(mp['blas'])}",
        "",
        "| operation | teleassist median [95 % CI] | movement_primitives median | speed-up |",
        "| --- | --- | --- | --- |",
        *rows,
        "",
    ]
    med, ratio = cond
    ok_abs = med * 1e6 <= CONDITION_TARGET_US
    ok_ratio = ratio >= CONDITION_TARGET_RATIO
    lines += [
        f"Target: conditioning ≤ {CONDITION_TARGET_US:.0f} µs and ≥ "
        f"{CONDITION_TARGET_RATIO:.0f}× faster than movement_primitives. Reached: "
        f"{med * 1e6:.2f} µs ({'met' if ok_abs else 'NOT met'}), {fmt_ratio(ratio)} "
        f"({'met' if ok_ratio else 'NOT met'}).",
        "",
        "How the baseline is timed (see `scripts/mp_bench.py`): median of "
        f"{mp['results']['condition']['repeats']} `timeit` repeats of ≥ 0.2 s each, per call. "
        "The Python figures include the interpreter and numpy per-call overhead (a few µs per "
        "call): a large share of the small operations (mean trajectory, each of the 11 "
        "conditioning steps), negligible for learn, where movement_primitives' dense "
        "block-diagonal algebra (a 1200 × 120 Φ per demonstration and its `pinv`) dominates. "
        "That overhead is what a movement_primitives user pays, but it means the ratios compare "
        "implementations, not only algorithms. Differences in the work done:",
        "",
        "- learn: movement_primitives has no orientation support, so it learns the 6-D learned "
        "space directly (positions + rotation vectors given); teleassist's time also includes "
        "the quaternion log map, resampling and input checks. Baseline path: `ProMP.weights()` "
        "per demonstration + numpy mean and 1/D covariance (MP's `imitate()` is an EM "
        "algorithm, a different and much slower estimator).",
        "- condition: movement_primitives conditions one via-point at a time "
        "(`condition_position`, explicit `inv`), always updating the covariance (each step "
        "needs it); teleassist does one batch update. The benchmark's model (20 "
        "demonstrations, 120 weights) keeps the factor `Σ_w = U Uᵀ` of rank ≤ 19, so the first "
        "row is the engine's factored update (a QR in the 20 latent coordinates); the second "
        "row is the dense update (Cholesky of the 66 × 66 innovation covariance) on the same "
        "prior, which models learned from more than n·m/2 demonstrations take. All condition "
        "rows are compared with the same full movement_primitives conditioning; the mean-only "
        "row does less work than the baseline and is labelled so. The target above is judged "
        "on the full posterior of the first row.",
        "- recognize: movement_primitives has no recognition; the baseline is the equivalent "
        "numpy work (per ProMP: mean and covariance at the 20 observation phases, eq. 4 "
        "distance, Gaussian log-likelihood by Cholesky, softmax posterior).",
        "- mean trajectory: `ProMP.mean_trajectory` on 200 phases (6 dimensions, no exp map) "
        "is the baseline of both rows; teleassist's first row also maps the orientations back "
        "to quaternions through the exp map.",
        "",
    ]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--criterion", required=True)
    ap.add_argument("--mp", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--load-before", default="unknown",
                    help="1-minute load average before the run")
    ap.add_argument("--load-after", default="unknown",
                    help="1-minute load average after the run")
    args = ap.parse_args()

    replace_section(args.out, section(args))


if __name__ == "__main__":
    sys.exit(main())
