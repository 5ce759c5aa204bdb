# shellcheck shell=bash
# Shared by submit.sh, status.sh and ci-check.sh (sourced, not run): messages and job states.
# Job states come from squeue while Slurm remembers the job (MinJobAge after it ends), then from
# sacct where accounting exists: the exit code of `sbatch --wait` is not trusted (it has been 0
# for a dependent job Slurm cancelled).

die() { echo "error: $*" >&2; exit 1; }

# The states of a job's tasks, one a line ("3 FAILED": array index, or "-" for a plain job, and
# state), while squeue or sacct knows them; nothing when neither does.
job_states() {
  local id=$1 out
  out=$(squeue -h -r -t all -j "$id" -o '%K %T' 2>/dev/null || true)
  if [ -z "$out" ]; then
    # sacct prints "CANCELLED by 0"; keep the first word.
    out=$(sacct -n -X -P -j "$id" -o JobID,State 2>/dev/null |
      awk -F'|' '{ n = split($1, a, "_"); split($2, s, " "); print (n > 1 ? a[2] : "-"), s[1] }' || true)
  fi
  printf '%s\n' "$out" | sed '/^$/d' | sed 's/^N\/A /- /'
}

# Whether any of the jobs (comma-separated ids) is still pending or running.
jobs_in_queue() {
  [ -n "$(squeue -h -r -j "$1" -o %i 2>/dev/null || true)" ]
}

# Waits until none of the jobs (comma-separated ids) is pending or running, polling less often
# as time goes on (1 s at first, at most every 30 s); with a second argument, for at most that
# many seconds (status 1 when they are still queued). A job held by a dependency that can never
# be satisfied is cancelled rather than waited for.
wait_for_jobs() {
  local ids=$1 limit=${2:-} start=$SECONDS pause never
  while jobs_in_queue "$ids"; do
    if [ -n "$limit" ] && [ $((SECONDS - start)) -ge "$limit" ]; then return 1; fi
    never=$(squeue -h -r -j "$ids" -t PENDING -o '%i %r' 2>/dev/null | awk '$2 == "DependencyNeverSatisfied" { print $1 }' || true)
    if [ -n "$never" ]; then
      echo "cancelling $never: its dependency can no longer be satisfied"
      # shellcheck disable=SC2086 # one id a word
      scancel $never
    fi
    pause=$(( 1 + (SECONDS - start) / 20 ))
    [ "$pause" -le 30 ] || pause=30
    sleep "$pause"
  done
}
