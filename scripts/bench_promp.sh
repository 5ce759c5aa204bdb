#!/usr/bin/env bash
# Run the ProMP benchmarks (criterion, benches/promp.rs) and the movement_primitives baseline
# (scripts/mp_bench.py) in the same session, then rewrite the `## ProMP` section of
# results/bench.md with the machine, the medians and the ratios. Other sections are kept.
#
#   pip install -r scripts/requirements-mp.txt
#   bash scripts/bench_promp.sh            # a few minutes on 2 cores
set -euo pipefail

cd "$(dirname "$0")/.."
out_json="target/bench-promp"
mkdir -p "$out_json"

python3 -c "import movement_primitives, numpy" 2>/dev/null || {
    echo "bench_promp: movement_primitives/numpy missing; run: pip install -r scripts/requirements-mp.txt" >&2
    exit 1
}

load() { cut -d' ' -f1 /proc/loadavg; }

echo "== building the benchmark" >&2
cargo bench --bench promp --no-run >&2
load_before=$(load)

echo "== criterion: cargo bench --bench promp" >&2
rm -rf target/criterion/promp
cargo bench --bench promp 2>&1 | tee "$out_json/criterion.log" >&2

echo "== movement_primitives: python3 scripts/mp_bench.py" >&2
python3 scripts/mp_bench.py --json "$out_json/mp.json"

python3 scripts/bench_promp_report.py \
    --criterion target/criterion/promp \
    --mp "$out_json/mp.json" \
    --out results/bench.md \
    --load-before "$load_before" --load-after "$(load)"
echo "wrote results/bench.md (## ProMP)" >&2
