#!/usr/bin/env bash
# Profiles real study trials (`teleassist trial --operator P --profile`): operator 1 of the
# expert and the novice population, by DC and DC-AA, from the right start of the feasibility
# scenario, on the rapier plant and (when MuJoCo is fetched: scripts/fetch-mujoco.sh) on
# MuJoCo, one process at a time (a trial is single-threaded). Writes the `## Where a trial's
# time goes` section of results/bench.md: for each trial the wall ms per simulated s of every
# part of the loop, hand free and holding the handle, and the WBC tick's percentiles.
#
# Usage: bash scripts/bench_profile.sh   (run on an idle machine; about 3 minutes on 2 cores)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

plants=(rapier)
if [ -d third_party/mujoco-3.17.0/lib ]; then
  plants+=(mujoco)
  cargo build --release --quiet
else
  cargo build --release --quiet --no-default-features
fi
bin=target/release/teleassist
load_before="$(cut -d" " -f1-3 /proc/loadavg)"
for plant in "${plants[@]}"; do
  for profile in expert novice; do
    for method in dc dc-aa; do
      name="$plant-$profile-$method"
      "$bin" trial --scenario scenarios/door-feasibility.toml --start right \
        --operator "operators/$profile.toml" --method "$method" --plant "$plant" --profile \
        > "$work/$name.log"
      echo "== $name: $(grep '^wall time' "$work/$name.log")" >&2
    done
  done
done
load_after="$(cut -d" " -f1-3 /proc/loadavg)"

{
  echo "## Where a trial's time goes (\`scripts/bench_profile.sh\`)"
  echo
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') by \`bash scripts/bench_profile.sh\` (release build, one trial at a time)."
  echo
  echo "- Code: commit $(git rev-parse --short HEAD)"
  echo "- Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
  echo "- Rust: $(rustc --version)"
  echo "- Load average (1, 5, 15 min) before / after: $load_before / $load_after — above ~0.5 before means other processes shared the cores"
  echo "- Trials: operator 1 of \`operators/{expert,novice}.toml\` (\`teleassist trial --operator P --operator-index 1\`), right start of \`scenarios/door-feasibility.toml\`, its 120 s limit"
  echo "- Baseline: the simulated time itself (the real-time factor is simulated s per wall s)"
  for plant in "${plants[@]}"; do
    for profile in expert novice; do
      for method in dc dc-aa; do
        log="$work/$plant-$profile-$method.log"
        echo
        echo "### $plant plant, $profile, $method: $(grep '^completed' "$log" | sed 's/^completed *//')"
        echo
        sed -n '/^| part |/,$p' "$log"
      done
    done
  done
} > "$work/section.md"
python3 scripts/bench_section.py --section "$work/section.md" --out results/bench.md
cat "$work/section.md"
