#!/usr/bin/env bash
# Submits a study to Slurm: a job array with one task a shard (`teleassist study … --shard k/N`
# on the task's CPUs) and a merge job that runs once every task has succeeded
# (--dependency=afterok). Run the same command again after a failure: it submits only the shards
# OUT does not hold yet. teleassist is built once, here, and copied into OUT, so that every task
# and every resubmission runs the same build. Run it from the directory the study's paths are
# relative to (the repository's root, on the shared filesystem): every job starts there.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
# shellcheck source=scripts/slurm/lib.sh
source "$here/lib.sh"

usage() {
  cat <<'USAGE'
usage: scripts/slurm/submit.sh --shards N --out DIR [options] -- study SCENARIO [study options]

  --shards N        split the study N ways: one array task a shard (at most Slurm's MaxArraySize)
  --out DIR         shards, logs, the build and the merged results, on the shared filesystem
  --cpus C          CPUs a task, and the study's --threads (default 1)
  --time MIN        time limit a task, minutes (default: from the plan, every trial running to
                    its limit at 2 wall seconds a simulated second on one CPU, plus 2 minutes)
  --max-running M   at most M tasks at once (--array=…%M)
  --results DIR     where the merge job writes (default: OUT)
  --setup FILE      sourced by every job before it starts (module loads, environment)
  --sbatch ARG      passed to every sbatch, e.g. --sbatch=--partition=cpu (repeatable);
                    sbatch also reads SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_QOS
  --binary FILE     run this teleassist instead of building one with cargo
  --features F      cargo features of the build (e.g. mujoco, for --plant mujoco)
  --wait            wait for the jobs, print scripts/slurm/status.sh's report, and exit 0
                    only when the merge job completed
  --dry-run         print the sbatch commands instead of submitting them

The study's own options go after `--`, except --shard, --threads, --out and --plan-shards, which
this script sets.
USAGE
}

submitted_as=("$0" "$@")
shards="" out="" cpus=1 time_min="" max_running="" results="" setup="" binary="" features=""
wait=no dry_run=no
sbatch_args=()
while [ $# -gt 0 ]; do
  case $1 in
    --) shift; break ;;
    --wait | --dry-run | -h | --help) ;;
    --*=*) set -- "${1%%=*}" "${1#*=}" "${@:2}" ;;
    --*) [ $# -ge 2 ] || die "$1: expected a value (see --help)" ;;
  esac
  case $1 in
    --shards) shards=$2 ;;
    --out) out=$2 ;;
    --cpus) cpus=$2 ;;
    --time) time_min=$2 ;;
    --max-running) max_running=$2 ;;
    --results) results=$2 ;;
    --setup) setup=$2 ;;
    --sbatch) sbatch_args+=("$2") ;;
    --binary) binary=$2 ;;
    --features) features=$2 ;;
    --wait) wait=yes; shift; continue ;;
    --dry-run) dry_run=yes; shift; continue ;;
    -h | --help) usage; exit 0 ;;
    *) die "$1: unknown option (see --help; the study's options go after --)" ;;
  esac
  shift 2
done
cmd=("$@")

positive() { [[ $2 =~ ^[1-9][0-9]*$ ]] || die "$1 \"$2\": expected a positive whole number"; }
[ -n "$shards" ] || die "--shards N is required (see --help)"
[ -n "$out" ] || die "--out DIR is required (see --help)"
positive --shards "$shards"
positive --cpus "$cpus"
[ -z "$time_min" ] || positive --time "$time_min"
[ -z "$max_running" ] || positive --max-running "$max_running"
[ ${#cmd[@]} -gt 0 ] || die "no command after --: expected \`-- study SCENARIO [options]\`"
# The commands that run in shards and merge with `teleassist merge`.
case ${cmd[0]} in
  study) ;;
  *) die "${cmd[0]}: expected study (the command that runs in shards)" ;;
esac
for a in "${cmd[@]:1}"; do
  case $a in
    --shard | --shard=* | --threads | --threads=* | --out | --out=* | --plan-shards | --plan-shards=*)
      die "${a%%=*} after --: this script sets it (--out and --cpus are its own options)" ;;
  esac
done
if [ -n "$setup" ]; then
  if [ ! -f "$setup" ] || [ ! -r "$setup" ]; then die "--setup \"$setup\": not a readable file"; fi
  setup=$(realpath -s -- "$setup")
fi
[ -z "$binary" ] || [ -x "$binary" ] || die "--binary \"$binary\": not an executable file"
command -v sbatch > /dev/null || [ "$dry_run" = yes ] || die "sbatch not found: run this on a Slurm submission host"

# Absolute paths: the jobs may start on other nodes, in the directory given by --chdir.
out=$(realpath -m -s -- "$out")
results=$(realpath -m -s -- "${results:-$out}")
meta=$out/slurm
frozen=$meta/bin/teleassist

if [ -f "$meta/jobs" ] && command -v squeue > /dev/null; then
  ids=$(sed -n 's/.* array=\([0-9]*\).* merge=\([0-9]*\).*/\1,\2/p' "$meta/jobs" | paste -sd, | sed 's/,,*/,/g; s/^,//; s/,$//')
  if [ -n "$ids" ] && jobs_in_queue "$ids"; then
    die "$out: this study's jobs are still in the queue (squeue -j $ids): wait for them, or scancel them, before submitting again"
  fi
fi

if [ -x "$frozen" ]; then
  if [ -n "$binary" ] && ! cmp -s "$binary" "$frozen"; then
    die "--binary \"$binary\" differs from $frozen, which ran this study's shards so far: shards of two builds may not merge into one run's bytes; use another --out"
  fi
  bin=$frozen
  echo "teleassist: $frozen (the build the study's first submission copied)"
else
  if [ -z "$binary" ]; then
    echo "building teleassist once for every task: cargo build --release${features:+ --features $features} (in $repo)"
    (cd "$repo" && cargo build --release --quiet ${features:+--features "$features"})
    binary=${CARGO_TARGET_DIR:-$repo/target}/release/teleassist
  fi
  bin=$binary
  if [ "$dry_run" = no ]; then
    mkdir -p "$meta/bin"
    cp "$binary" "$frozen.tmp$$"
    mv "$frozen.tmp$$" "$frozen"
    bin=$frozen
  fi
fi

# The plan split N ways and what OUT holds of it; refuses an OUT that holds another study's files.
plan=$("$bin" "${cmd[@]}" --plan-shards "$shards" --out "$out")
value() { sed -n "s/^$1=//p" <<< "$plan"; }
missing=$(value missing)
present=$(value present)
if [ -z "$time_min" ]; then
  # The worst case: every trial of the largest shard runs to its time limit; a task killed at
  # its limit loses its whole shard, so the estimate errs long.
  time_min=$(awk -v n="$(value shard_trials)" -v c="$cpus" -v t="$(value time_limit_s)" \
    'BEGIN { waves = int((n + c - 1) / c); s = 120 + waves * t * 2; m = int((s + 59) / 60); print (m < 2 ? 2 : m) }')
fi
name=teleassist-$(basename "$out")
logs=$meta/logs
extra=(${sbatch_args[@]+"${sbatch_args[@]}"})

array_cmd=(sbatch --parsable --job-name="$name" --array="$missing${max_running:+%$max_running}"
  --cpus-per-task="$cpus" --time="$time_min" --chdir="$PWD"
  --output="$logs/shard-%a-of-$shards.%A.out" ${extra[@]+"${extra[@]}"}
  "$here/shard.sbatch" "$out" "$shards" "$bin" "$setup" "${cmd[@]}")
merge_cmd=(sbatch --parsable --job-name="$name-merge" --cpus-per-task=1 --time=30 --chdir="$PWD"
  --output="$logs/merge.%j.out" ${extra[@]+"${extra[@]}"}
  "$here/merge.sbatch" "$out" "$shards" "$bin" "$setup" "$results")

echo "study: $(value trials) trials in $shards shards of at most $(value shard_trials); present: ${present:-none}; to run: ${missing:-none}"
if [ "$dry_run" = yes ]; then
  [ -z "$missing" ] || { printf '%q ' "${array_cmd[@]}"; echo; }
  printf '%q ' "${merge_cmd[@]:0:2}" ${missing:+--dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes} "${merge_cmd[@]:2}"
  echo
  exit 0
fi

mkdir -p "$logs"
printf '%s\0' "${cmd[@]}" > "$meta/study.args"
printf 'shards=%q\nresults=%q\nbinary=%q\nworkdir=%q\n' "$shards" "$results" "$bin" "$PWD" > "$meta/submission"
printf '%s\0' "${submitted_as[@]}" > "$meta/submit.args"
touch "$meta/submitted"
array=""
if [ -n "$missing" ]; then
  array=$("${array_cmd[@]}")
  array=${array%%;*}
  echo "array job $array: shard(s) $missing of $shards, $cpus CPU(s) and $time_min min a task; logs $logs/shard-K-of-$shards.$array.out"
  merge_cmd=("${merge_cmd[@]:0:2}" --dependency="afterok:$array" --kill-on-invalid-dep=yes "${merge_cmd[@]:2}")
fi
if ! merge=$("${merge_cmd[@]}"); then
  die "the merge job was not submitted${array:+ (array job $array was)}; after the array, run: scripts/slurm/submit.sh with the same arguments"
fi
merge=${merge%%;*}
echo "merge job $merge${array:+, after every task of $array}: results in $results; log $logs/merge.$merge.out"
echo "$(date -u +%FT%TZ) array=$array shards=$missing merge=$merge" >> "$meta/jobs"
echo "watch: scripts/slurm/status.sh $out"

if [ "$wait" = yes ]; then
  wait_for_jobs "${array:+$array,}$merge"
  "$here/status.sh" "$out" || true
  state=$(job_states "$merge" | awk '{ print $2 }')
  case $state in
    COMPLETED) exit 0 ;;
    "") [ "$results/trials.csv" -nt "$meta/submitted" ] && exit 0 ;;
  esac
  echo "error: merge job $merge ended ${state:-in a state Slurm no longer reports} without merging" >&2
  exit 1
fi
