#!/usr/bin/env bash
# Before/after of one lever on real study trials: two `teleassist` binaries (A the change, B
# the baseline) run the same trials alternately, A B A B …, one process at a time, and the
# medians of their `--profile` figures are printed side by side with the ratio A/B. Alternating
# keeps the ratio meaningful when the machine's speed drifts. The simulated outputs must be the
# same for an exact lever: the script says whether the trials' result lines differ.
#
# Usage: bash scripts/bench_ab.sh BIN_A BIN_B [RUNS]   (RUNS per binary and trial, default 5;
#        run on an idle machine; add trials with TRIALS="plant:profile:method …")
set -euo pipefail
a="$1"; b="$2"; runs="${3:-5}"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
trials="${TRIALS:-rapier:expert:dc rapier:expert:dc-aa mujoco:novice:dc mujoco:novice:dc-aa}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Median of the numbers on standard input.
median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
# The figure of a profile log: total ms per simulated s, WBC tick mean / p50 / p99 µs.
figure() {
  case "$2" in
    total) grep '^| \*\*total' "$1" | cut -d'|' -f5 ;;
    mean) grep '^WBC tick (mean)' "$1" | awk '{print $4}' ;;
    p50) grep '^WBC tick over' "$1" | sed 's/.*p50 \([0-9.]*\).*/\1/' ;;
    p99) grep '^WBC tick over' "$1" | sed 's/.*p99 \([0-9.]*\).*/\1/' ;;
  esac
}

echo "| trial | figure | A median | B median | A/B |"
echo "| --- | --- | --- | --- | --- |"
for trial in $trials; do
  IFS=: read -r plant profile method <<< "$trial"
  args=(trial --scenario scenarios/door-feasibility.toml --start right
        --operator "operators/$profile.toml" --method "$method" --plant "$plant" --profile)
  for run in $(seq "$runs"); do
    for side in a b; do
      bin="$a"; [ "$side" = b ] && bin="$b"
      "$bin" "${args[@]}" > "$work/$trial-$side-$run.log"
    done
  done
  same="same"
  for run in $(seq "$runs"); do
    for side in a b; do
      grep -vE 'wall|µs|real-time|^\|' "$work/$trial-$side-$run.log" > "$work/result-$side" || true
    done
    cmp -s "$work/result-a" "$work/result-b" || same="DIFFERENT"
  done
  for what in total mean p50 p99; do
    ma="$(for r in $(seq "$runs"); do figure "$work/$trial-a-$r.log" "$what"; done | median)"
    mb="$(for r in $(seq "$runs"); do figure "$work/$trial-b-$r.log" "$what"; done | median)"
    unit="µs"; [ "$what" = total ] && unit="ms per simulated s"
    label="WBC tick $what [$unit]"; [ "$what" = total ] && label="whole trial [$unit]"
    echo "| $plant $profile $method (results $same) | $label | $ma | $mb | $(awk -v x="$ma" -v y="$mb" 'BEGIN {printf "%.2f", x / y}') |"
  done
done
