#!/usr/bin/env python3
"""Why the robot falls: every fallen trial of the given studies, rerun with its 50 Hz history.

    scripts/falls.py [--teleassist BIN] [--out results/falls.md] STUDY/trials.csv ...

Each row of a `trials.csv` with `fell = yes` is rerun by `teleassist trial --from-study`
(the study's plan: the same trial, checked against its row) with `--history`, whose balance
columns say what the world did to the robot: the CoM, its capture point and the feet's centre
of pressure against the support polygon (signed margins, positive inside), and the wrench on
the robot besides its feet (the lever through the hand, any touch of the door), from the
centroidal momentum balance (src/runtime/balance.rs). For each fall the report gives:

- when the capture point left the support polygon for good (`t_capture`, from then on the
  robot cannot stop without a step) and when the CoM did;
- whether the gripper was closed then, and how long before the last release was;
- the largest horizontal force besides the feet in the 1.5 s before `t_capture`, its
  component along the CoM-to-palm direction (negative: pushing the robot away from its hand,
  as a door pushed on pushes back), its vertical component, the palm's distance from its
  commanded target at that moment (the controller pressing the hand on), and the force's
  impulse over the window;
- the CoM's margin at the force's peak, and the static tipping ratio there: the force's
  moment about the floor at the palm's height over the most the weight can restore with the
  CoM at that margin (`|F_h| z_palm / (m g · margin)`; above 1 the push alone tips a rigid
  robot standing so, whatever its ankles do; the weight from the feet in the first second);
- how much of the 3 s before `t_capture` the centre of pressure was pinned within 2 cm of
  the polygon's edge (the feet at their tipping limit, so nothing the ankles do can add a
  restoring moment);
- the mechanism, from those figures: `push-back` (a force besides the feet above 20 N in the
  window), `free` otherwise.

It writes the report and `falls.svg` beside it (the margins and the force of the first falls
over time). Nothing is fitted; the thresholds above only sort the falls for reading.
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile

WINDOW_FORCE_S = 1.5
WINDOW_COP_S = 3.0
PINNED_M = 0.02
PUSH_N = 20.0


def fallen_rows(path):
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#")]
    return [r for r in csv.DictReader(lines) if r["fell"] == "yes"]


def rerun(binary, study, row, history):
    cmd = [
        binary, "trial", "--from-study", study,
        "--population", row["population"], "--operator-index", row["operator"],
        "--start", row["start"], "--method", row["method"].lower(),
        "--history", history,
    ]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    same = "the same as the rerun" in out
    return same


def load(history):
    rows = list(csv.DictReader(open(history)))
    f = lambda r, k: float(r[k])
    return [
        {
            "t": f(r, "time_s"),
            "closed": r["gripper_closed"] == "true",
            "com": (f(r, "com_x"), f(r, "com_y")),
            "palm": (f(r, "palm_x"), f(r, "palm_y")),
            "palm_z": f(r, "palm_z"),
            "feet_fz": f(r, "feet_fz"),
            "palm_error": math.dist(
                [f(r, "palm_x"), f(r, "palm_y"), f(r, "palm_z")],
                [f(r, "target_x"), f(r, "target_y"), f(r, "target_z")],
            ),
            "com_margin": f(r, "com_margin"),
            "capture_margin": f(r, "capture_margin"),
            "cop_margin": f(r, "cop_margin"),
            "force": (f(r, "other_fx"), f(r, "other_fy"), f(r, "other_fz")),
        }
        for r in rows
    ]


def last_exit(samples, key):
    """The time after which `key` stays negative (None if it ends inside)."""
    t = None
    for s in samples:
        m = s[key]
        if math.isnan(m):
            continue
        if m < 0 and t is None:
            t = s["t"]
        elif m >= 0:
            t = None
    return t


def analyse(samples):
    t_capture = last_exit(samples, "capture_margin")
    t_com = last_exit(samples, "com_margin")
    if t_capture is None:
        return None
    at = min(samples, key=lambda s: abs(s["t"] - t_capture))
    releases = [
        b["t"] for a, b in zip(samples, samples[1:]) if a["closed"] and not b["closed"]
        and b["t"] <= t_capture
    ]
    window = [s for s in samples if t_capture - WINDOW_FORCE_S <= s["t"] <= t_capture]
    dt = samples[1]["t"] - samples[0]["t"]
    horizontal = lambda s: math.hypot(s["force"][0], s["force"][1])
    peak = max(window, key=horizontal)

    def toward_palm(s):
        d = (s["palm"][0] - s["com"][0], s["palm"][1] - s["com"][1])
        n = math.hypot(*d) or 1.0
        return (s["force"][0] * d[0] + s["force"][1] * d[1]) / n

    impulse = sum(horizontal(s) for s in window) * dt
    # The weight, from the feet while the robot stands untouched in its first second.
    standing = sorted(s["feet_fz"] for s in samples if 0.5 <= s["t"] <= 1.0)
    weight = standing[len(standing) // 2]
    # Statics: the push's moment about the ground at the palm's height against the most the
    # weight can restore with the CoM where it is (the CoP at the polygon's edge).
    tipping = horizontal(peak) * peak["palm_z"] / (weight * max(peak["com_margin"], 1e-3))
    cop = [s for s in samples if t_capture - WINDOW_COP_S <= s["t"] <= t_capture]
    pinned = sum(1 for s in cop if s["cop_margin"] < PINNED_M) / max(len(cop), 1)
    return {
        "t_capture": t_capture,
        "t_com": t_com,
        "closed": at["closed"],
        "since_release": t_capture - releases[-1] if releases else None,
        "peak_n": horizontal(peak),
        "peak_toward_palm_n": toward_palm(peak),
        "peak_vertical_n": peak["force"][2],
        "peak_palm_error_mm": 1e3 * peak["palm_error"],
        "peak_com_margin_mm": 1e3 * peak["com_margin"],
        "tipping": tipping,
        "impulse_ns": impulse,
        "pinned": pinned,
        "mechanism": "push-back" if horizontal(peak) > PUSH_N else "free",
    }


def svg(falls, path):
    """Margins (cm) and the horizontal force besides the feet (N) of up to four falls."""
    width, panel_h, left, pad = 900, 170, 60, 28
    shown = falls[:4]
    height = pad + len(shown) * (panel_h + pad)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           'font-family="sans-serif" font-size="11">',
           '<rect width="100%" height="100%" fill="white"/>']
    colours = {"com_margin": "#1f77b4", "capture_margin": "#d62728", "cop_margin": "#2ca02c",
               "force": "#7f7f7f"}
    for i, (label, samples, result) in enumerate(shown):
        top = pad + i * (panel_h + pad)
        t1 = result["t_capture"] + 1.0
        t0 = max(0.0, result["t_capture"] - 5.0)
        part = [s for s in samples if t0 <= s["t"] <= t1]
        x = lambda t: left + (t - t0) / (t1 - t0) * (width - left - 20)
        y_m = lambda m: top + panel_h / 2 - max(-0.15, min(0.15, m)) / 0.15 * (panel_h / 2)
        y_f = lambda f: top + panel_h - min(150.0, f) / 150.0 * panel_h
        out.append(f'<rect x="{left}" y="{top}" width="{width - left - 20}" height="{panel_h}" '
                   'fill="none" stroke="#ccc"/>')
        for s, u in zip(part, part[1:]):
            if s["closed"]:
                out.append(f'<rect x="{x(s["t"]):.1f}" y="{top}" width="{x(u["t"]) - x(s["t"]):.1f}" '
                           f'height="{panel_h}" fill="#f3e9c6"/>')
        out.append(f'<line x1="{left}" x2="{width - 20}" y1="{y_m(0):.1f}" y2="{y_m(0):.1f}" '
                   'stroke="#000" stroke-dasharray="3,3"/>')
        for key in ["com_margin", "capture_margin", "cop_margin"]:
            pts = " ".join(f'{x(s["t"]):.1f},{y_m(s[key]):.1f}' for s in part
                           if not math.isnan(s[key]))
            out.append(f'<polyline points="{pts}" fill="none" stroke="{colours[key]}" stroke-width="1.5"/>')
        pts = " ".join(f'{x(s["t"]):.1f},{y_f(math.hypot(s["force"][0], s["force"][1])):.1f}'
                       for s in part)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colours["force"]}" stroke-width="1"/>')
        out.append(f'<text x="{left}" y="{top - 6}">{label}: capture point out at '
                   f'{result["t_capture"]:.2f} s ({result["mechanism"]})</text>')
        out.append(f'<text x="4" y="{y_m(0.15) + 10:.1f}">+15 cm</text>'
                   f'<text x="4" y="{y_m(-0.15):.1f}">−15 cm</text>'
                   f'<text x="{x(t0) + 2:.1f}" y="{top + panel_h + 12}">{t0:.1f} s</text>'
                   f'<text x="{x(t1) - 30:.1f}" y="{top + panel_h + 12}">{t1:.1f} s</text>')
    legend = ("blue: CoM margin; red: capture-point margin; green: centre-of-pressure margin "
              "(±15 cm full scale, dashed: the polygon's edge); grey: horizontal force besides "
              "the feet (0–150 N); shaded: gripper closed")
    out.append(f'<text x="{left}" y="{height - 6}">{legend}</text></svg>')
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("studies", nargs="+")
    parser.add_argument("--teleassist", default="target/release/teleassist")
    parser.add_argument("--out", default="results/falls.md")
    args = parser.parse_args()
    falls, table = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for study in args.studies:
            for row in fallen_rows(study):
                label = f'{row["population"]} {row["operator"]} {row["start"]} {row["method"]}'
                history = os.path.join(tmp, "h.csv")
                same = rerun(args.teleassist, study, row, history)
                samples = load(history)
                result = analyse(samples)
                print(f"{study}: {label}: {result and result['mechanism']}", file=sys.stderr)
                table.append((study, label, row, same, result))
                if result:
                    falls.append((f"{os.path.dirname(study)}: {label}", samples, result))
    counts = {}
    for *_, r in table:
        key = r["mechanism"] if r else "capture point never out"
        counts[key] = counts.get(key, 0) + 1
    lines = [
        "# Why the robot falls",
        "",
        "Generated by `scripts/falls.py " + " ".join(args.studies) + "`: every fallen trial of "
        "those studies rerun by `teleassist trial --from-study` with its 50 Hz history "
        "(the script's documentation says what each column means). Margins are signed "
        "distances to the support polygon's edge, positive inside; the force is the horizontal "
        "external force on the robot besides its feet, from the centroidal momentum balance.",
        "",
        "Falls by mechanism: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ".",
        "",
    ]
    pushed = [r for *_, r in table if r and r["mechanism"] == "push-back"]
    if pushed:
        median = lambda xs: sorted(xs)[len(xs) // 2]
        released = [r for r in pushed if not r["closed"]]
        soon = [r for r in released if r["since_release"] is not None and r["since_release"] <= 2.0]
        away = [r for r in pushed if r["peak_toward_palm_n"] < 0]
        pinned = [r for r in pushed if r["pinned"] >= 0.5]
        tipped = [r for r in pushed if r["tipping"] > 1.0]
        lines += [
            f"Of the {len(pushed)} push-back falls: the gripper was open when the capture point "
            f"left the polygon in {len(released)} ({len(soon)} within 2 s of the release); the "
            f"force pushed the robot away from its hand in {len(away)}; its peak was "
            f"{min(r['peak_n'] for r in pushed):.0f}–{max(r['peak_n'] for r in pushed):.0f} N "
            f"(median {median([r['peak_n'] for r in pushed]):.0f} N) and its impulse over the "
            f"{WINDOW_FORCE_S} s window {median([r['impulse_ns'] for r in pushed]):.0f} N s at "
            f"the median; the centre of pressure was pinned within {100 * PINNED_M:.0f} cm of "
            f"the edge for at least half of the {WINDOW_COP_S} s before in {len(pinned)}; the "
            f"static tipping ratio at the peak exceeded 1 in {len(tipped)} (CoM margin then "
            f"{min(r['peak_com_margin_mm'] for r in pushed):.0f}–"
            f"{max(r['peak_com_margin_mm'] for r in pushed):.0f} mm, median "
            f"{median([r['peak_com_margin_mm'] for r in pushed]):.0f}).",
            "",
        ]
    lines += [
        "| study | trial | rerun = row | time on task s | capture point out s | CoM out s | gripper closed then | since last release s | peak force N (toward palm) | its vertical N | palm from target mm | CoM margin then mm | tipping ratio | impulse N s | CoP pinned | mechanism |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    fmt = lambda v, p=2: "—" if v is None else f"{v:.{p}f}"
    for study, label, row, same, r in table:
        if r is None:
            lines.append(f"| {os.path.dirname(study)} | {label} | {'yes' if same else 'no'} | "
                         f"{row['time_on_task_s']} | — | — | — | — | — | — | — | — | — | — | — | capture point never out |")
            continue
        lines.append(
            f"| {os.path.dirname(study)} | {label} | {'yes' if same else 'no'} | {row['time_on_task_s']} | "
            f"{fmt(r['t_capture'])} | {fmt(r['t_com'])} | {'yes' if r['closed'] else 'no'} | "
            f"{fmt(r['since_release'])} | {r['peak_n']:.0f} ({r['peak_toward_palm_n']:+.0f}) | "
            f"{r['peak_vertical_n']:+.0f} | {r['peak_palm_error_mm']:.0f} | "
            f"{r['peak_com_margin_mm']:.0f} | {r['tipping']:.1f} | "
            f"{r['impulse_ns']:.0f} | {100 * r['pinned']:.0f} % | {r['mechanism']} |")
    figure = os.path.splitext(args.out)[0] + ".svg"
    svg(falls, figure)
    lines += ["", f"![margins and force of the first falls]({os.path.basename(figure)})", ""]
    with open(args.out, "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
