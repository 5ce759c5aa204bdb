#!/usr/bin/env python3
"""Time the ProMP operations of benches/promp.rs in movement_primitives (the baseline).

    pip install -r scripts/requirements-mp.txt
    python3 scripts/mp_bench.py [--json OUT.json] [--repeat 15]

Normally run by scripts/bench_promp.sh, which runs the criterion benchmark in the same session
and writes results/bench.md. Each figure is the median over `--repeat` timeit repeats of the
per-call time (each repeat runs the operation enough times to last >= 0.2 s).

The workloads mirror benches/promp.rs:

* learn: 20 demonstrations, 200 samples each, 20 basis functions, 6 learned dimensions (a pose's
  position + rotation vector; MP has no orientation support, so the log map that teleassist does
  is *not* part of MP's time). MP path: `ProMP.weights()` per demonstration (ridge, lambda=1e-12)
  then the maximum-likelihood mean and 1/D covariance with numpy. MP's own `imitate()` is an EM
  algorithm (a different estimator, ~0.2 s per iteration here, up to 1000 iterations), so it is
  not the baseline.
* condition: 10 via-points + the goal, each with a 6x6 observation covariance, by sequential
  `ProMP.condition_position` calls (MP has no batch update; `via_points()` fails for n_dims > 1).
* recognize: MP has no task recognition. The equivalent work is timed: for each of K = 5 ProMPs,
  the mean (`mean_trajectory`) and covariance (`cov_trajectory`) at n_obs = 20 observation phases
  (each ProMP timed to its own mean duration), the paper's eq. 4 distance and the Gaussian
  log-likelihood of the observations (numpy Cholesky), then a softmax posterior.
* mean trajectory: `ProMP.mean_trajectory` on 200 phases.

numpy's BLAS is limited to one thread by default (`--blas-threads`), like the single-threaded
Rust side. On this 2-core machine, with other processes running, numpy's default two threads
made movement_primitives several times slower (learn 600 ms vs 88 ms with one thread), so one
thread is the fairer baseline; `--blas-threads 0` measures numpy's default.

Everything here is Python calling numpy; for small matrices the interpreter and numpy call
overhead (microseconds per call) dominates, which is part of what a user of MP pays.
"""

import argparse
import json
import platform
import statistics
import sys
import timeit

import numpy as np
import movement_primitives
from movement_primitives.promp import ProMP

N_DEMOS = 20
N_SAMPLES = 200
N_BASIS = 20
N_DIMS = 6  # learned space of a 7-column pose (x, y, z, rotation vector)
N_VIA = 10
K_TASKS = 5
N_OBS = 20
N_TRAJ = 200
LAMBDA = 1e-12
VIA_NOISE = 1e-5  # IHMC's default via-point variance per coordinate (teleassist's default)
RECOGNITION_NOISE = 1e-4  # teleassist's default observation variance in the likelihood


def demos(rng, n_demos, scale=1.0):
    z = np.linspace(0.0, 1.0, N_SAMPLES)
    out = []
    for _ in range(n_demos):
        y = np.column_stack([
            scale * (0.3 + 0.1 * d) * np.sin(2 * np.pi * (0.5 + 0.05 * rng.standard_normal()) * z + d)
            + 0.02 * rng.standard_normal()
            for d in range(N_DIMS)
        ])
        out.append((np.linspace(0.0, 2.0, N_SAMPLES), y))
    return out


def learn(ds):
    promp = ProMP(n_dims=N_DIMS, n_weights_per_dim=N_BASIS)
    # MP's weights() normalises its time argument in place, hence the copies
    w = np.array([promp.weights(t.copy(), y, lmbda=LAMBDA) for t, y in ds])
    mu = w.mean(axis=0)
    c = w - mu
    return promp.from_weight_distribution(mu, c.T @ c / len(ds))


def condition(promp, phases, values, noise):
    for z, y in zip(phases, values):
        promp = promp.condition_position(y, y_cov=noise, t=z, t_max=1.0)
    return promp


def recognize(promps, durations, obs_times, obs, obs_noise):
    dist = np.empty(len(promps))
    loglik = np.empty(len(promps))
    for k, (p, dur) in enumerate(zip(promps, durations)):
        # each ProMP timed to its own mean duration; MP normalises by max(T), so append phase 1
        phases = np.append(np.minimum(obs_times / dur, 1.0), 1.0)
        mean = p.mean_trajectory(phases.copy())[:-1]
        cov = p.cov_trajectory(phases.copy())
        keep = np.array([d * len(phases) + i for d in range(N_DIMS) for i in range(N_OBS)])
        cov = cov[np.ix_(keep, keep)] + obs_noise * np.eye(len(keep))
        r = (obs - mean).T.ravel()  # dimension-major, like the covariance
        dist[k] = np.linalg.norm(obs - mean, axis=1).sum()  # paper eq. 4
        chol = np.linalg.cholesky(cov)
        a = np.linalg.solve(chol, r)
        loglik[k] = -0.5 * (a @ a) - np.log(np.diag(chol)).sum() - 0.5 * len(r) * np.log(2 * np.pi)
    post = np.exp(loglik - loglik.max())
    return int(np.argmin(dist)), post / post.sum()


def median_seconds(fn, repeat):
    timer = timeit.Timer(fn)
    number, _ = timer.autorange()  # loops so that one repeat lasts >= 0.2 s
    times = [timer.timeit(number) / number for _ in range(repeat)]
    return statistics.median(times), number


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", help="write the medians (seconds) to this file")
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--blas-threads", type=int, default=1,
                    help="BLAS threads for numpy (default 1, like the single-threaded Rust side; "
                         "0 = numpy's default)")
    args = ap.parse_args()
    if args.blas_threads > 0:
        from threadpoolctl import threadpool_limits
        threadpool_limits(limits=args.blas_threads)

    rng = np.random.default_rng(7)
    ds = demos(rng, N_DEMOS)
    model = learn(ds)
    phases = np.append(np.sort(rng.uniform(0.05, 0.95, N_VIA)), 1.0)
    values = model.mean_trajectory(np.append(phases, 1.0))[:-1] + 0.01 * rng.standard_normal(
        (N_VIA + 1, N_DIMS))
    noise = VIA_NOISE * np.eye(N_DIMS)
    grid = np.linspace(0.0, 1.0, N_TRAJ)

    promps = [learn(demos(rng, N_DEMOS, scale=1.0 + 0.3 * k)) for k in range(K_TASKS)]
    durations = [2.0 + 0.1 * k for k in range(K_TASKS)]
    obs_times = np.linspace(0.0, durations[0] / 3.0, N_OBS)
    obs = promps[0].mean_trajectory(np.append(obs_times / durations[0], 1.0))[:-1]

    ops = {
        "learn": lambda: learn(ds),
        "condition": lambda: condition(model, phases, values, noise),
        "recognize": lambda: recognize(promps, durations, obs_times, obs, RECOGNITION_NOISE),
        "mean_trajectory": lambda: model.mean_trajectory(grid.copy()),
    }
    results = {}
    for name, fn in ops.items():
        med, number = median_seconds(fn, args.repeat)
        results[name] = {"median_s": med, "loops_per_repeat": number, "repeats": args.repeat}
        print(f"{name:16s} {med * 1e6:12.1f} us  ({args.repeat} x {number} loops)", file=sys.stderr)

    from threadpoolctl import threadpool_info
    blas = [
        f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')}, "
        f"{i.get('num_threads')} thread{'s' if i.get('num_threads') != 1 else ''})"
        for i in threadpool_info()
    ]
    out = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "movement_primitives": movement_primitives.__version__,
        "blas": blas,
        "results": results,
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    else:
        print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
