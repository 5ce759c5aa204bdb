#!/usr/bin/env bash
# Long fuzzing runs, recorded: for each TARGET, runs `cargo fuzz` for SECONDS on the committed
# corpus (fuzz/corpus/TARGET) and seeds, minimizes the corpus (`cargo fuzz cmin`), and appends
# one row to results/fuzz-runs.csv; scripts/fuzz_table.py then rewrites results/fuzz.md's table. A crash stops the script with
# libFuzzer's artifact named; fix it, add the input as a regression test, and run again.
#
#   scripts/fuzz_long.sh SECONDS TARGET [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=$1
shift
csv=results/fuzz-runs.csv
[ -f "$csv" ] || echo "target,finished_utc,seconds,runs,execs_per_s,coverage_edges,features,corpus_files,crashes" > "$csv"
for target in "$@"; do
  log=$(mktemp)
  mkdir -p "fuzz/corpus/$target"
  (cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run -s none "$target" "corpus/$target" "seeds/$target" \
    -- -max_total_time="$seconds" -print_final_stats=1) > "$log" 2>&1 || {
    echo "$target: libFuzzer stopped with a finding; see $log and fuzz/artifacts/$target/" >&2
    exit 1
  }
  (cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz cmin -s none "$target" "corpus/$target") > /dev/null 2>&1
  python3 - "$log" "$target" "$seconds" >> "$csv" <<'PY'
import re, sys, datetime, os
log, target, seconds = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(log, errors="replace").read()
runs = re.search(r"stat::number_of_executed_units: (\d+)", text).group(1)
rate = re.search(r"stat::average_exec_per_sec:\s+(\d+)", text).group(1)
status = re.findall(r"cov: (\d+) ft: (\d+)", text)
cov, ft = status[-1] if status else ("", "")
files = len(os.listdir(f"fuzz/corpus/{target}"))
when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%MZ")
print(f"{target},{when},{seconds},{runs},{rate},{cov},{ft},{files},0")
PY
  rm -f "$log"
  python3 scripts/fuzz_table.py
done
