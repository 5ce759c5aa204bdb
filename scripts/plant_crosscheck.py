#!/usr/bin/env python3
"""Tables of results/plant-crosscheck.md from two feasibility-study runs (one per plant).

    python3 scripts/plant_crosscheck.py results/crosscheck/rapier results/crosscheck/mujoco
    python3 scripts/plant_crosscheck.py --before OLD NEW [OLD NEW ...]

Each directory is the output of `teleassist study ... --plant NAME` (its summary.json and
trials.csv). Prints markdown: the two plants' Table II side by side with the 95 % bootstrap
intervals the study computed, and the trial-by-trial comparison. A trial's seed does not depend
on the plant, so the same operator, start, method and perception noise ran on both plants:
pairing them isolates the physics. With `--before`, each OLD NEW pair is one plant's run before
and after a change of the code, and the table says how far each cell moved and how many trials
ended the same way (the same completion and number of attempts). Standard library only.
"""

import csv
import json
import math
import pathlib
import sys


def load(directory):
    d = pathlib.Path(directory)
    summary = json.loads((d / "summary.json").read_text())
    with open(d / "trials.csv", newline="") as f:
        rows = [line for line in f if not line.startswith("#")]
    trials = list(csv.DictReader(rows))
    return summary, trials


def measure(m, digits):
    if m["mean"] is None:
        return "–"
    lo, hi = m["ci95"]
    return f"{m['mean']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def key(t):
    return (t["population"], t["operator"], t["start"], t["method"])


def mean_ci(values):
    """Mean and a normal-approximation 95 % interval (n ≥ 30 here)."""
    n = len(values)
    if n == 0:
        return None
    mean = sum(values) / n
    if n < 2:
        return mean, mean, mean
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    half = 1.96 * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def main(a_dir, b_dir):
    (sa, ta), (sb, tb) = load(a_dir), load(b_dir)
    na, nb = sa["plan"]["plant"], sb["plan"]["plant"]
    for field in ("scenario", "profiles", "operators", "seed", "starts", "time_limit_s"):
        if sa["plan"][field] != sb["plan"][field]:
            sys.exit(f"the runs differ in `{field}`: {sa['plan'][field]} vs {sb['plan'][field]}")
    plan = sa["plan"]
    print(
        f"Both runs: `{plan['scenario']}`, {plan['operators']} operators per population, seed "
        f"{plan['seed']}, starts {', '.join(plan['starts'])}, {plan['time_limit_s']:g} s limit; "
        f"{len(ta)} trials per plant.\n"
    )
    print("### Table II on both plants (mean over operators [95 % bootstrap interval])\n")
    print(
        f"| population | method | completion % {na} | completion % {nb} | time on task s {na} "
        f"| time on task s {nb} | failed attempts {na} | failed attempts {nb} |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for ca, cb in zip(sa["cells"], sb["cells"]):
        assert (ca["population"], ca["method"]) == (cb["population"], cb["method"])
        print(
            f"| {ca['population']} | {ca['method']} "
            f"| {measure(ca['completion_percent'], 1)} | {measure(cb['completion_percent'], 1)} "
            f"| {measure(ca['time_on_task_s'], 1)} | {measure(cb['time_on_task_s'], 1)} "
            f"| {measure(ca['failed_attempts'], 2)} | {measure(cb['failed_attempts'], 2)} |"
        )
    print()
    print("Failures by kind (missed grasp, turned but latched, both, not pushed open), "
          "fallbacks to DC and falls, summed over trials:\n")
    print(f"| population | method | failures {na} | failures {nb} | fell back {na} | fell back {nb} "
          f"| fell {na} | fell {nb} |")
    print("|---|---|---|---|---|---|---|---|")
    for ca, cb in zip(sa["cells"], sb["cells"]):
        print(
            f"| {ca['population']} | {ca['method']} | {ca['failures_by_kind']} "
            f"| {cb['failures_by_kind']} | {ca['fell_back_to_dc']} | {cb['fell_back_to_dc']} "
            f"| {ca['fell']} | {cb['fell']} |"
        )
    print()
    print(f"### DC-AA against DC on each plant (paired over operators)\n")
    print(f"| population | measure | DC-AA − DC {na} (p) | DC-AA − DC {nb} (p) |")
    print("|---|---|---|---|")
    for xa, xb in zip(sa["comparisons"], sb["comparisons"]):
        assert (xa["population"], xa["measure"]) == (xb["population"], xb["measure"])
        fmt = lambda x: (
            "–" if x["mean_difference"] is None
            else f"{x['mean_difference']:+.2f} ({x['p_value']:.3g})"
        )
        print(f"| {xa['population']} | {xa['measure']} | {fmt(xa)} | {fmt(xb)} |")
    print()

    index_b = {key(t): t for t in tb}
    pairs = [(t, index_b[key(t)]) for t in ta if key(t) in index_b]
    if len(pairs) != len(ta) or len(ta) != len(tb):
        sys.exit("the two runs do not hold the same trials")
    print(f"### Trial by trial ({nb} − {na}, same seeds)\n")
    print(
        "| population | method | start | both completed | only one completed | "
        f"time on task difference s, mean [95 % CI] | failed attempts difference, mean [95 % CI] |"
    )
    print("|---|---|---|---|---|---|---|")
    groups = {}
    for a, b in pairs:
        groups.setdefault((a["population"], a["method"], a["start"]), []).append((a, b))
    for (population, method, start), group in groups.items():
        both = [(a, b) for a, b in group if a["completed"] == "yes" and b["completed"] == "yes"]
        one = sum(1 for a, b in group if (a["completed"] == "yes") != (b["completed"] == "yes"))
        dt = mean_ci([float(b["time_on_task_s"]) - float(a["time_on_task_s"]) for a, b in both])
        df = mean_ci([int(b["failed_attempts"]) - int(a["failed_attempts"]) for a, b in group])
        show = lambda m, d: "–" if m is None else f"{m[0]:+.{d}f} [{m[1]:+.{d}f}, {m[2]:+.{d}f}]"
        print(
            f"| {population} | {method} | {start} | {len(both)} of {len(group)} | {one} "
            f"| {show(dt, 2)} | {show(df, 2)} |"
        )
    print()


def before_after(pairs):
    print(
        "| plant | population | method | completion % before → after | time on task s "
        "| failed attempts | falls | trials ending the same way |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for old_dir, new_dir in pairs:
        (so, to), (sn, tn) = load(old_dir), load(new_dir)
        if so["plan"] != sn["plan"]:
            sys.exit(f"{old_dir} and {new_dir} are runs of different plans")
        plant = sn["plan"]["plant"]
        new_by_key = {key(t): t for t in tn}
        if len(to) != len(tn) or any(key(t) not in new_by_key for t in to):
            sys.exit(f"{old_dir} and {new_dir} do not hold the same trials")
        for co, cn in zip(so["cells"], sn["cells"]):
            cell = (co["population"], co["method"])
            mean = lambda c, m, d: "–" if c[m]["mean"] is None else f"{c[m]['mean']:.{d}f}"
            moved = lambda m, d: f"{mean(co, m, d)} → {mean(cn, m, d)}"
            trials = [t for t in to if (t["population"], t["method"]) == cell]
            same = sum(
                1
                for t in trials
                if (t["completed"], t["attempts"])
                == (new_by_key[key(t)]["completed"], new_by_key[key(t)]["attempts"])
            )
            print(
                f"| {plant} | {cell[0]} | {cell[1]} | {moved('completion_percent', 1)} "
                f"| {moved('time_on_task_s', 1)} | {moved('failed_attempts', 2)} "
                f"| {co['fell']} → {cn['fell']} | {same} of {len(trials)} |"
            )
    print()


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "--before" and len(sys.argv) % 2 == 0:
        before_after(list(zip(sys.argv[2::2], sys.argv[3::2])))
    elif len(sys.argv) == 3:
        main(sys.argv[1], sys.argv[2])
    else:
        sys.exit(__doc__)
