#!/bin/bash
# One task of a study's job array: shard $SLURM_ARRAY_TASK_ID of N, on the CPUs Slurm gave it.
# scripts/slurm/submit.sh submits it; sbatch copies this file, so everything it needs comes as
# arguments: OUT N BINARY SETUP COMMAND ARGS... (paths on the shared filesystem).
set -euo pipefail
out=$1 count=$2 binary=$3 setup=$4
shift 4
if [ -n "$setup" ]; then
  # Site set-up (module loads, environment); module scripts often read unset variables.
  set +u
  # shellcheck disable=SC1090 # the user's file
  source "$setup"
  set -u
fi
k=${SLURM_ARRAY_TASK_ID:?not a Slurm array task}
threads=${SLURM_CPUS_PER_TASK:-1}
echo "shard $k/$count of $out (job ${SLURM_JOB_ID:-?} on $(hostname -s), --threads $threads, $(date -u +%FT%TZ))"
exec "$binary" "$@" --shard "$k/$count" --threads "$threads" --out "$out"
