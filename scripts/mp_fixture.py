#!/usr/bin/env python3
"""Generate the movement_primitives cross-check fixture for teleassist's ProMP engine.

Regenerate (from the repository root):

    pip install -r scripts/requirements-mp.txt
    python3 scripts/mp_fixture.py            # writes fixtures/promp_mp_fixture.json

The output is deterministic for a given seed and package versions. `tests/models/promp_crosscheck.rs`
reads only the JSON; no Python runs at test time.

What is computed with movement_primitives (DFKI, `movement_primitives.promp.ProMP`):

* per-demonstration weights: `ProMP.weights(T, Y, lmbda=1e-12)`, each demonstration at its own
  times (MP normalises them to phase T / max(T); we pass T = linspace(0, duration, n), so the
  phase of sample k is k / (n - 1)). No resampling: MP has none.
* mu_w, Sigma_w: MP's `imitate()` is an EM algorithm with an auto-regressive noise model
  (Lazaric & Ghavamzadeh 2010), a different estimator from ridge + maximum likelihood (paper
  eqs. 2-3), so it is not used. MP's own M-step (`ProMP._maximization`) with point estimates
  (zero per-demo posterior covariances) *is* the maximum-likelihood estimate with the 1/D factor:
  mean of the weights and (W - mu)^T (W - mu) / D. The script computes that with MP's M-step and
  checks it against the explicit numpy formula.
* conditioning: `ProMP.condition_position(y, y_cov, t)` applied once per via-point in order
  (sequential Bayes updates, paper eqs. 5-8 / MP's eqs. (5)-(6)), then the goal at phase 1.
  `y_cov` is the full n_dims x n_dims observation covariance of that via-point. MP's module-level
  `via_points()` helper is not used: in 0.9.1 it fails for n_dims > 1 with covariance matrices
  (it indexes the covariance array as `y_conditional_cov[[idx]]`, which adds an axis).
* the normalised 1-D basis on that grid: `ProMP._rbfs_1d_sequence(grid)` (m x n_grid).
* mean trajectories on a phase grid: `ProMP.mean_trajectory(grid)` with grid = linspace(0, 1, n).
  Note: MP divides its time argument by max(T) *in place*, so copies are passed.

Weight layout: MP's block-diagonal basis (`_nd_block_diagonal`) and `Y.T.ravel()` make the weight
vector dimension-major, w[d * m + i] (dimension d, basis function i) — the same as teleassist's.
"""

import argparse
import json
import os
import platform
import sys
import tempfile

import numpy as np
import movement_primitives
from movement_primitives.promp import ProMP

SEED = 20261213
LAMBDA = 1e-12  # paper eq. 2; MP's default
OVERLAP = 0.7  # MP's basis-width parameter: h = -1 / (8 m^2 ln 0.7)


def smooth_demo(rng, n_dims, n_steps, base):
    """A smooth random trajectory: a shared shape `base` plus a per-demo variation."""
    z = np.linspace(0.0, 1.0, n_steps)
    y = np.empty((n_steps, n_dims))
    for d in range(n_dims):
        amp, freq, phase, offset, slope = base[d]
        # each demonstration perturbs the shared shape by a few percent
        a = amp * (1.0 + 0.15 * rng.standard_normal())
        f = freq * (1.0 + 0.05 * rng.standard_normal())
        p = phase + 0.2 * rng.standard_normal()
        o = offset + 0.1 * rng.standard_normal()
        s = slope * (1.0 + 0.2 * rng.standard_normal())
        y[:, d] = a * np.sin(2.0 * np.pi * f * z + p) + o + s * z
        y[:, d] += 0.005 * rng.standard_normal(n_steps)  # sensor noise
    return y


def random_spd(rng, n, scale):
    a = rng.standard_normal((n, n))
    return scale * (a @ a.T / n + 0.5 * np.eye(n))


def make_problem(rng, index, n_dims, n_basis=None, n_demos=None):
    """One random problem; `n_basis`/`n_demos` fix those instead of drawing them."""
    drawn_basis = int(rng.integers(5, 21))
    drawn_demos = int(rng.integers(3, 13))
    n_basis = drawn_basis if n_basis is None else n_basis
    n_demos = drawn_demos if n_demos is None else n_demos
    base = [
        (
            rng.uniform(0.2, 1.5),  # amplitude
            rng.uniform(0.3, 1.2),  # frequency (cycles over the movement)
            rng.uniform(-np.pi, np.pi),  # phase
            rng.uniform(-1.0, 1.0),  # offset
            rng.uniform(-1.0, 1.0),  # slope
        )
        for _ in range(n_dims)
    ]
    demos = []
    for _ in range(n_demos):
        # at least 3 samples per basis function keeps Phi^T Phi well conditioned
        n_steps = int(rng.integers(3 * n_basis, 3 * n_basis + 120))
        duration = float(rng.uniform(0.5, 4.0))
        times = np.linspace(0.0, duration, n_steps)
        demos.append((times, smooth_demo(rng, n_dims, n_steps, base)))

    promp = ProMP(n_dims=n_dims, n_weights_per_dim=n_basis)

    # --- per-demonstration ridge weights (MP's ProMP.weights) ---
    weights = np.array([promp.weights(t.copy(), y, lmbda=LAMBDA) for t, y in demos])
    # condition number of each demo's 1-D Gram matrix Phi Phi^T, for the record
    gram_cond = []
    for t, _ in demos:
        phi = promp._rbfs_1d_sequence(t.copy(), OVERLAP)
        gram_cond.append(float(np.linalg.cond(phi @ phi.T)))

    # --- maximum-likelihood mean and covariance (1/D), via MP's own M-step ---
    n_w = n_dims * n_basis
    zero_covs = np.zeros((n_demos, n_w, n_w))
    dummy = [0.0] * n_demos
    promp._maximization(weights, zero_covs, dummy, np.zeros((n_demos, n_w)),
                        np.zeros((n_demos, n_w, n_w)), 1)
    mu_w = promp.weight_mean.copy()
    sigma_w = promp.weight_cov.copy()
    centred = weights - weights.mean(axis=0)
    assert np.allclose(mu_w, weights.mean(axis=0), rtol=0, atol=1e-14 * np.abs(mu_w).max())
    assert np.allclose(sigma_w, centred.T @ centred / n_demos, rtol=0,
                       atol=1e-14 * np.abs(sigma_w).max())
    promp = ProMP(n_dims=n_dims, n_weights_per_dim=n_basis).from_weight_distribution(mu_w, sigma_w)

    grid = np.linspace(0.0, 1.0, int(rng.integers(30, 120)))
    prior_mean = promp.mean_trajectory(grid.copy())

    # --- via-points: a few interior phases (sometimes phase 0) plus the goal at phase 1 ---
    n_via = int(rng.integers(1, 5))
    phases = np.sort(rng.uniform(0.05, 0.95, n_via))
    if index % 2 == 0:
        phases[0] = 0.0
    phases = np.append(phases, 1.0)  # the goal
    prior_std = np.sqrt(np.maximum(promp.var_trajectory(grid.copy()).max(axis=0), 1e-12))
    noise_kind = ["scalar", "full"][index % 2]
    via = []
    for z in phases:
        # value: the prior mean there, moved by up to ~2 prior standard deviations
        # MP normalises a time vector by its maximum, so query [z, 1] to get phase z
        mean_at = promp.mean_trajectory(np.array([z, 1.0]))[0]
        value = mean_at + 2.0 * prior_std * rng.uniform(-1.0, 1.0, n_dims)
        if noise_kind == "scalar":
            s = float(10.0 ** rng.uniform(-6, -3))
            cov = s * np.eye(n_dims)
        else:
            s = None
            cov = random_spd(rng, n_dims, float(10.0 ** rng.uniform(-6, -3)))
        via.append({"phase": float(z), "value": value, "noise_scalar": s, "noise_cov": cov,
                    "is_goal": bool(z == 1.0)})

    conditioned = promp
    for v in via:
        conditioned = conditioned.condition_position(
            v["value"].copy(), y_cov=v["noise_cov"].copy(), t=v["phase"], t_max=1.0)
    cond_mean = conditioned.mean_trajectory(grid.copy())
    cond_var = conditioned.var_trajectory(grid.copy())

    return {
        "name": f"problem{index}",
        "n_dims": n_dims,
        "n_basis": n_basis,
        "lambda": LAMBDA,
        "basis": {
            "preset": "dfki",
            "centres": "linspace(0, 1, m)",
            "width_h": float(-1.0 / (8.0 * n_basis**2 * np.log(OVERLAP))),
        },
        "demos": [
            {"times": t.tolist(), "values": y.tolist()} for t, y in demos
        ],
        "gram_condition_numbers": gram_cond,
        "per_demo_weights": weights.tolist(),
        "weight_mean": mu_w.tolist(),
        "weight_cov": sigma_w.tolist(),
        "noise_kind": noise_kind,
        "via_points": [
            {
                "phase": v["phase"],
                "value": v["value"].tolist(),
                "noise_scalar": v["noise_scalar"],
                "noise_cov": v["noise_cov"].tolist(),
                "is_goal": v["is_goal"],
            }
            for v in via
        ],
        "phase_grid": grid.tolist(),
        # MP's normalised 1-D basis on the grid, rows = basis functions, columns = phases
        "basis_on_grid": promp._rbfs_1d_sequence(grid.copy(), OVERLAP).tolist(),
        "prior_mean_trajectory": prior_mean.tolist(),
        "conditioned_weight_mean": conditioned.weight_mean.tolist(),
        "conditioned_weight_cov": conditioned.weight_cov.tolist(),
        "conditioned_mean_trajectory": cond_mean.tolist(),
        "conditioned_var_trajectory": cond_var.tolist(),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join("fixtures", "promp_mp_fixture.json"))
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    dims = rng.permutation([1, 2, 3, 4])  # every dimension count 1-4 appears once
    problems = [make_problem(rng, i, int(d)) for i, d in enumerate(dims)]
    # an edge case: the largest basis tested (30) and the fewest demonstrations (2, so Sigma_w
    # has rank 1 and conditioning leans entirely on the via-point noise)
    problems.append(make_problem(rng, len(problems), int(rng.integers(1, 5)), n_basis=30,
                                 n_demos=2))

    fixture = {
        "description": "ProMP cross-check fixture computed with movement_primitives "
                       "(see scripts/mp_fixture.py for what each field is).",
        "generator": {
            "command": "python3 scripts/mp_fixture.py" + (
                "" if args.seed == SEED else f" --seed {args.seed}"),
            "seed": args.seed,
            "movement_primitives": movement_primitives.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "conventions": {
            "weight_layout": "dimension-major: w[d * n_basis + i]",
            "trajectory_layout": "rows = phase samples, columns = dimensions",
            "phase": "each demo's times divided by their maximum (times start at 0), "
                     "so sample k of n has phase k / (n - 1)",
            "basis": "normalised Gaussian RBFs exp(-(z - c_i)^2 / (2 h)) / sum_j, "
                     "c = linspace(0, 1, m), h = -1 / (8 m^2 ln 0.7)",
            "weights": "ridge: pinv(Phi^T Phi + lambda I) Phi^T y per demonstration, no resampling",
            "covariance": "maximum likelihood, 1/D (MP's M-step with zero per-demo covariances)",
            "conditioning": "sequential condition_position per via-point in listed order, "
                            "goal last; noise_cov is the full observation covariance",
        },
        "problems": problems,
    }

    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    # write to a temporary file and rename, so a failed run never leaves half a fixture
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".promp_mp_fixture.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(fixture, f, indent=1)  # json writes floats with repr: full precision
        f.write("\n")
    os.chmod(tmp, 0o644)
    os.replace(tmp, args.out)
    print(f"wrote {args.out}: {len(problems)} problems "
          f"(dims {[p['n_dims'] for p in problems]}, basis {[p['n_basis'] for p in problems]}, "
          f"demos {[len(p['demos']) for p in problems]})", file=sys.stderr)


if __name__ == "__main__":
    main()
