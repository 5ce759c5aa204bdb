#!/usr/bin/env bash
# Times the feasibility study (`teleassist study`, the main job) for N = 1, 4 (the paper's
# protocol), 10 and 100 operators per population and writes the `## Feasibility study` section
# of results/bench.md: wall time, CPU time, simulated seconds, where the trial time goes (plant,
# control, assistance, operator: the study's own split of each trial's loop), machine and load.
# N = 100 (1200 trials, about an hour on 2 cores) runs one shard of 1/SHARDS_100 and projects
# the whole from it; BENCH_FULL=1 runs it whole.
#
# Usage: bash scripts/bench_study.sh   (run on an idle machine; about 25 minutes on 2 cores)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
shards_100="${SHARDS_100:-50}"
[ "${BENCH_FULL:-0}" = 1 ] && shards_100=1

cargo build --release --quiet
bin=target/release/teleassist
load_before="$(cut -d" " -f1-3 /proc/loadavg)"
run() { # name operators shard-args...
  local name="$1" n="$2"; shift 2
  local start end
  start=$(date +%s.%N)
  /usr/bin/env time -f "%U %S" -o "$work/$name.cpu" \
    "$bin" study scenarios/door-feasibility.toml --operators "$n" --out "$work/$name" "$@" \
    > "$work/$name.log"
  end=$(date +%s.%N)
  echo "$name $n $(echo "$end - $start" | bc) $(cat "$work/$name.cpu") $(grep '^wrote' "$work/$name.log")" >> "$work/rows"
  echo "== $name: $(tail -1 "$work/$name.log")" >&2
}
run n1 1
run n4 4
run n10 10
if [ "$shards_100" = 1 ]; then run n100 100; else run n100 100 --shard "1/$shards_100"; fi
load_after="$(cut -d" " -f1-3 /proc/loadavg)"

python3 - "$work/rows" "$shards_100" "$load_before" "$load_after" "$(git rev-parse --short HEAD)" > "$work/section.md" <<'EOF'
import re, subprocess, sys, datetime, os
rows_path, shards, load_before, load_after, commit = sys.argv[1:6]
shards = int(shards)
cpu = [l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")]
now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
print("## Feasibility study (`teleassist study`)\n")
print(f"Measured {now} by `bash scripts/bench_study.sh` (release build, all cores).\n")
print(f"- Code: commit {commit}")
print(f"- Machine: {cpu[0] if cpu else '?'}, {os.cpu_count()} cores")
print(f"- Rust: {rustc}")
print(f"- Load average (1, 5, 15 min) before / after: {load_before} / {load_after} — above ~0.5 before means other processes shared the cores")
print("- Baseline: the simulated time itself (how many simulated seconds one wall second buys); the paper's people needed about 48 × 60 s of robot time for the same protocol\n")
print("| operators per population | trials | wall s | CPU s (user + sys) | simulated s | simulated s per wall s | plant | control (IK + WBC) | assistance | operator | other |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for line in open(rows_path):
    parts = line.split()
    name, n, wall, user, sys_ = parts[0], int(parts[1]), float(parts[2]), float(parts[3]), float(parts[4])
    text = " ".join(parts[5:])
    trials = int(re.search(r": (\d+) trials", text).group(1))
    sim = float(re.search(r"trials, (\d+) simulated s", text).group(1))
    split = dict(re.findall(r"(plant|control|assistance|operator|other) ([\d.]+) %", text))
    scale = shards if n == 100 and shards > 1 else 1
    label = f"{n}" + (f" (shard 1/{shards}, × {shards} projected)" if scale > 1 else "")
    fmt = lambda x: f"{x:.0f}" if scale == 1 else f"{x:.0f} → {x * scale:.0f}"
    print(f"| {label} | {fmt(trials)} | {fmt(wall)} | {fmt(user + sys_)} | {fmt(sim)} | {sim / wall:.2f} | {split.get('plant', '?')} % | {split.get('control', '?')} % | {split.get('assistance', '?')} % | {split.get('operator', '?')} % | {split.get('other', '?')} % |")
EOF
python3 scripts/bench_section.py --section "$work/section.md" --out results/bench.md
cat "$work/section.md"
