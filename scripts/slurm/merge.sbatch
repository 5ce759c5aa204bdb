#!/bin/bash
# The merge job after a study's array (--dependency=afterok): the shard files in OUT into the
# results in RESULTS, checked to be one plan's 1/N … N/N. scripts/slurm/submit.sh submits it
# with OUT N BINARY SETUP RESULTS (paths on the shared filesystem).
set -euo pipefail
out=$1 count=$2 binary=$3 setup=$4 results=$5
if [ -n "$setup" ]; then
  set +u
  # shellcheck disable=SC1090 # the user's file
  source "$setup"
  set -u
fi
shopt -s nullglob
shards=("$out"/trials-shard-*-of-"$count".csv)
if [ "${#shards[@]}" -eq 0 ]; then
  echo "error: $out holds no trials-shard-*-of-$count.csv" >&2
  exit 1
fi
echo "merging ${#shards[@]} shards of $out into $results (job ${SLURM_JOB_ID:-?} on $(hostname -s), $(date -u +%FT%TZ))"
exec "$binary" merge "${shards[@]}" --out "$results"
