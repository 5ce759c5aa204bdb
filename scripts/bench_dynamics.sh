#!/usr/bin/env bash
# Runs the dynamics benchmarks (criterion, benches/dynamics.rs) and the same calls in Pinocchio
# in one session, and writes the `## Robot dynamics` section of results/bench.md (the
# benchmark report): machine, versions, medians, ratios Rust / Pinocchio.
#
# Pinocchio is timed twice: from Python (scripts/pin_bench.py, includes the binding overhead)
# and, when g++ and Eigen headers (Debian libeigen3-dev) are present, from C++
# (scripts/pin_bench_cpp.cpp compiled against the `pin` wheel's headers and libraries), which
# is the fair baseline. The operation list is /work/notes/robot-bench-contract.md.
#
# Usage: bash scripts/bench_dynamics.sh   (takes a few minutes; run on an idle machine)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
# shellcheck source=scripts/pin_venv.sh
source scripts/pin_venv.sh
pin_venv_setup

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
touch "$work/start"
load_before="$(cut -d" " -f1-3 /proc/loadavg)"

echo "== cargo bench --bench dynamics" >&2
cargo bench --bench dynamics 2>&1 | tee "$work/cargo-bench.log" >&2

echo "== Pinocchio from Python" >&2
"$PIN_PY" scripts/pin_bench.py --out "$work/pin-python.json" --state-out "$work/state.txt"

cpp_json=""
prefix="$("$PIN_PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix"
if command -v g++ >/dev/null && [ -d /usr/include/eigen3 ]; then
  echo "== Pinocchio from C++" >&2
  bin="$repo/target/pin-bench-cpp/pin_bench_cpp-$(sha256sum scripts/pin_bench_cpp.cpp | cut -c1-12)"
  if [ ! -x "$bin" ]; then
    mkdir -p "$(dirname "$bin")"
    g++ -O3 -DNDEBUG -std=c++17 -I/usr/include/eigen3 -I"$prefix/include" \
      -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
      scripts/pin_bench_cpp.cpp -o "$bin.tmp" \
      -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lpinocchio_parsers \
      -lboost_filesystem
    mv "$bin.tmp" "$bin"
  fi
  "$bin" robots/nadia/nadia.urdf "$work/state.txt" > "$work/pin-cpp.json"
  cpp_json="$work/pin-cpp.json"
else
  echo "== Pinocchio from C++ skipped (needs g++ and libeigen3-dev)" >&2
fi

cpu="$(lscpu | sed -n 's/^Model name: *//p' | head -1)"
cores="$(nproc)"
rustc_version="$(rustc -V)"
load_after="$(cut -d" " -f1-3 /proc/loadavg)"
mkdir -p results
"$PIN_PY" - "$work" "$cpp_json" "$cpu" "$cores" "$rustc_version" "$load_before" "$load_after" <<'PY'
import glob, json, os, sys, tempfile, time

work, cpp_json, cpu, cores, rustc, load_before, load_after = sys.argv[1:8]
start = os.path.getmtime(os.path.join(work, "start"))
ids = ["fk", "frame_jacobians", "crba", "rnea", "centroidal"]
what = {
    "fk": "forward kinematics + all frame placements",
    "frame_jacobians": "joint Jacobians + 6 frame Jacobians (LOCAL_WORLD_ALIGNED)",
    "crba": "mass matrix (CRBA)",
    "rnea": "inverse dynamics (RNEA)",
    "centroidal": "A_G with drift (Rust: A_G, h_G, dA_G v; Pinocchio: dccrba)",
}
rust = {}
for est in glob.glob("target/criterion/**/new/estimates.json", recursive=True):
    if os.path.getmtime(est) < start:
        continue  # a result from an earlier run
    with open(os.path.join(os.path.dirname(est), "benchmark.json")) as f:
        full_id = json.load(f)["full_id"]
    with open(est) as f:
        median = json.load(f)["median"]["point_estimate"]
    key = full_id.split("/")[-1]
    if key in ids:
        rust[key] = (median, full_id)
with open(os.path.join(work, "pin-python.json")) as f:
    py = json.load(f)
cpp = None
if cpp_json:
    with open(cpp_json) as f:
        cpp = json.load(f)["ops"]

def us(ns):
    return "%.2f" % (ns / 1000.0)

lines = [
    "## Robot dynamics",
    "",
    "Written by `scripts/bench_dynamics.sh` on %s UTC (one session: `cargo bench --bench dynamics`,"
    % time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
    "then `scripts/pin_bench.py` and `scripts/pin_bench_cpp.cpp`). Robot: `robots/nadia/nadia.urdf`",
    "(nq %d, nv %d), one fixed random state; operations from the bench contract." % (py["nq"], py["nv"]),
    "",
    "- Machine: %s, %s cores (`nproc`); load average (1, 5, 15 min) %s before, %s after"
    % (cpu, cores, load_before, load_after),
    "- Rust: %s; criterion median" % rustc,
    "- Pinocchio %s (PyPI `pin`), Python %s, NumPy %s"
    % (py["pinocchio_version"], py["python_version"], py["numpy_version"]),
    "- Pinocchio (C++): the wheel's libraries called from `scripts/pin_bench_cpp.cpp`"
    " (g++ -O3), median of 30 samples" if cpp else "- Pinocchio (C++): not run (needs g++ and libeigen3-dev)",
    "- Pinocchio (Python): timeit through the bindings, median of %d samples of %d calls;"
    % (py["ops"]["fk"]["repeat"], py["ops"]["fk"]["number"]),
    "  a trivial binding call with the same arguments costs %s µs, included in every Python number"
    % us(py["ops"]["call_overhead"]["median_ns"]),
    "",
    "| operation | Rust (µs) | Pinocchio C++ (µs) | Rust / C++ | Pinocchio Python (µs) | Rust / Python | within 1.5× of C++ |",
    "| --- | --- | --- | --- | --- | --- | --- |",
]
summary = {}
for k in ids:
    r = rust.get(k)
    p = py["ops"][k]["median_ns"]
    c = cpp[k]["median_ns"] if cpp else None
    rs = us(r[0]) if r else "missing"
    ratio_c = "%.2f" % (r[0] / c) if (r and c) else "–"
    ratio_p = "%.2f" % (r[0] / p) if r else "–"
    ok = ("yes" if r[0] / c <= 1.5 else "no") if (r and c) else "–"
    summary[k] = {"rust_ns": r[0] if r else None, "pin_cpp_ns": c, "pin_python_ns": p}
    lines.append("| %s: %s | %s | %s | %s | %s | %s | %s |"
                 % (k, what[k], rs, us(c) if c else "–", ratio_c, us(p), ratio_p, ok))
lines += [
    "",
    "Ratios are Rust median / Pinocchio median (below 1: Rust faster). The target is each",
    "within 1.5× of Pinocchio; the C++ column is the fair comparison, the Python column",
    "includes the binding overhead and a NumPy allocation per returned matrix.",
    "",
    "```json",
    json.dumps(summary, indent=1),
    "```",
    "",
]
sys.path.insert(0, "scripts")
from bench_section import replace_section  # noqa: E402
replace_section("results/bench.md", "\n".join(lines))
print("\n".join(lines))
missing = [k for k in ids if k not in rust]
if missing:
    sys.exit("no criterion result for %s (bench ids must end in these names)" % ", ".join(missing))
PY
