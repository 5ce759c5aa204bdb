#!/usr/bin/env bash
# Where a study submitted by scripts/slurm/submit.sh stands: the shards OUT holds and misses,
# the states of the last submission's jobs, the end of the log of every task that did not
# complete, whether the results are merged, and the command that resubmits what is missing.
# usage: scripts/slurm/status.sh OUT    (exit status 0 once the results are merged)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=scripts/slurm/lib.sh
source "$here/lib.sh"

[ $# -eq 1 ] || die "usage: scripts/slurm/status.sh OUT"
out=$(realpath -m -s -- "$1")
meta=$out/slurm
[ -f "$meta/submission" ] || die "$out: no study submitted there by scripts/slurm/submit.sh (no $meta/submission)"
shards="" results="" binary="" workdir=""
# shellcheck source=/dev/null # written by submit.sh with printf %q
source "$meta/submission"
cmd=()
while IFS= read -r -d '' a; do cmd+=("$a"); done < "$meta/study.args"

# The study's paths are relative to the directory it was submitted from.
plan=$(cd "$workdir" && "$binary" "${cmd[@]}" --plan-shards "$shards" --out "$out")
value() { sed -n "s/^$1=//p" <<< "$plan"; }
count() { tr ',' '\n' <<< "$1" | awk -F- 'NF { n += (NF == 2 ? $2 - $1 + 1 : 1) } END { print n + 0 }'; }
missing=$(value missing)
echo "shards: $(count "$(value present)") of $shards present in $out${missing:+; missing $missing}"

line=$(tail -n 1 "$meta/jobs" 2> /dev/null || true)
array=$(sed -n 's/.* array=\([0-9]*\).*/\1/p' <<< "$line")
merge=$(sed -n 's/.* merge=\([0-9]*\).*/\1/p' <<< "$line")
queued=no
declare -A state_of=()
if [ -n "$array" ]; then
  states=$(job_states "$array")
  while read -r k state; do [ -z "$k" ] || state_of[$k]=$state; done <<< "$states"
  if [ -n "$states" ]; then
    echo "array job $array: $(sort -n <<< "$states" | paste -sd, - | sed 's/,/, /g')"
  else
    echo "array job $array: no longer known to Slurm"
  fi
  jobs_in_queue "$array" && queued=yes
fi
# Every missing shard that is not waiting or running: its state and where its last log ends.
shown=0
for k in $(tr ',' '\n' <<< "$missing" | awk -F- 'NF == 2 { for (i = $1; i <= $2; i++) print i; next } NF { print }'); do
  state=${state_of[$k]:-}
  case $state in PENDING | RUNNING | CONFIGURING | COMPLETING) continue ;; esac
  shown=$((shown + 1))
  if [ "$shown" -gt 10 ]; then
    echo "  (and more: see $meta/logs)"
    break
  fi
  log=$meta/logs/shard-$k-of-$shards.$array.out
  echo "  shard $k/$shards ${state:-not run}; $log ends:"
  if [ -f "$log" ]; then tail -n 5 "$log" | sed 's/^/    /'; else echo "    (no log)"; fi
done
if [ -n "$merge" ]; then
  state=$(job_states "$merge" | awk '{ print $2 }')
  echo "merge job $merge: ${state:-no longer known to Slurm}"
  jobs_in_queue "$merge" && queued=yes
fi

shopt -s nullglob
stale=no
for f in "$out"/trials-shard-*-of-"$shards".csv; do
  [ "$results/trials.csv" -nt "$f" ] || stale=yes
done
if [ -z "$missing" ] && [ -f "$results/trials.csv" ] && [ "$stale" = no ]; then
  echo "merged: $results/{table.md, trials.csv, summary.json, feasibility.png, feasibility.svg}"
  exit 0
fi
if [ "$queued" = yes ]; then
  echo "not merged yet: jobs still in the queue"
else
  resubmit=()
  while IFS= read -r -d '' a; do resubmit+=("$a"); done < "$meta/submit.args"
  echo "not merged; to submit ${missing:+the missing shards ($missing) and }the merge again:"
  printf '  %q' "${resubmit[0]}"
  printf ' %q' "${resubmit[@]:1}"
  echo
fi
exit 1
