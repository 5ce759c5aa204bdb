#!/usr/bin/env python3
"""Rewrites the table of results/fuzz.md (between its `<!-- table -->` markers) from the rows of
results/fuzz-runs.csv: per target, the long runs, their total time and runs, and the coverage,
corpus size and crashes of the latest. scripts/fuzz_long.sh calls it after each run."""
import csv
import pathlib

TARGETS = ["urdf", "demo_csv", "model_json", "ihmc_json", "scenario", "affordance",
           "operator_profile", "study_trials", "study_journal", "mcap_reader"]
root = pathlib.Path(__file__).resolve().parent.parent
rows = list(csv.DictReader(open(root / "results/fuzz-runs.csv", newline="")))
lines = ["| target | long runs | time [s] | runs | coverage (edges / features), latest run "
         "| corpus files | open crashes |", "|---|---|---|---|---|---|---|"]
for target in TARGETS:
    mine = [r for r in rows if r["target"] == target]
    if not mine:
        lines.append(f"| {target} | 0 | 0 | | | | 0 |")
        continue
    last = mine[-1]
    seconds = sum(int(r["seconds"]) for r in mine)
    runs = sum(int(r["runs"]) for r in mine)
    lines.append(f"| {target} | {len(mine)} | {seconds} | {runs:,} | {last['coverage_edges']} / "
                 f"{last['features']} | {last['corpus_files']} | {last['crashes']} |"
                 .replace(",", " "))
path = root / "results/fuzz.md"
text = path.read_text()
start, end = text.index("<!-- table -->\n"), text.index("<!-- /table -->")
path.write_text(text[:start] + "<!-- table -->\n" + "\n".join(lines) + "\n" + text[end:])
