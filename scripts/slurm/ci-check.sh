#!/usr/bin/env bash
# A real single-node Slurm on this machine, as CI runs it (`.ci/run` calls this script): installs
# Debian's slurmctld, slurmd, slurm-client and munge when missing, starts munged, slurmctld and
# slurmd with a configuration of its own (in $TMPDIR, on ports 6917-6918, so an installed Slurm
# is left alone), and through scripts/slurm/submit.sh
#   1. runs a small study as a 4-task array and its dependent merge, whose results must equal a
#      one-process run byte for byte;
#   2. refuses to resubmit into that output directory with another seed, before submitting;
#   3. runs the same study beside 1 with shard 3 made to fail (by the --setup file every job
#      sources): the merge job is cancelled, the other shards are kept, and resubmitting runs
#      shard 3 alone, after which the merge runs and its results equal the one-process run's.
# It stops the daemons it started, by their PIDs, however it ends. Needs root (or sudo).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
# shellcheck source=scripts/slurm/lib.sh
source scripts/slurm/lib.sh
started=$SECONDS
SUDO=""
[ "$(id -u)" = 0 ] || SUDO=sudo
work=${TMPDIR:-/tmp}/teleassist-slurm-ci
rm -rf "$work"
mkdir -p "$work/etc" "$work/state" "$work/spool"
took() { echo "--- $* ($((SECONDS - started)) s)"; }

need=()
for p in slurmctld slurmd slurm-client munge; do
  dpkg -s "$p" > /dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" > "$work/apt.log" 2>&1 ||
    { cat "$work/apt.log"; die "apt-get install ${need[*]} failed"; }
  # The packages' own service start is refused in a container; the daemons start below.
fi
took "packages: $(dpkg-query -W -f '${Package} ${Version}\n' slurmctld munge | paste -sd, - | sed 's/,/, /g')"

pids=() one=""
stop() {
  local p i
  [ -z "$one" ] || kill "$one" 2> /dev/null || true
  # Reverse order: slurmd, slurmctld, then munged.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    p=${pids[i]}
    $SUDO kill "$p" 2> /dev/null || continue
    for _ in $(seq 50); do kill -0 "$p" 2> /dev/null || break; sleep 0.1; done
    $SUDO kill -9 "$p" 2> /dev/null || true
  done
}
trap stop EXIT

# munged refuses to run as root; its socket directory is not there on a fresh machine.
$SUDO install -d -o munge -g munge -m 0755 /run/munge
if munge -n 2> /dev/null | unmunge > /dev/null 2>&1; then
  echo "munged already runs: using it"
else
  [ -f /etc/munge/munge.key ] || $SUDO setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/mungekey --create
  $SUDO setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground > "$work/munged.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 100); do munge -n 2> /dev/null | unmunge > /dev/null 2>&1 && break; sleep 0.1; done
  munge -n | unmunge > /dev/null || { cat "$work/munged.log"; die "munged did not start"; }
fi

# One node, this machine: its short hostname, its CPU topology as slurmd sees it, and less memory
# than slurmd detects (a node that reports less than its configuration is drained).
host=$(hostname -s)
topology=$(slurmd -C | sed -n '1s/^NodeName=[^ ]* //; 1s/ RealMemory=.*//p')
memory=$(slurmd -C | sed -n '1s/.*RealMemory=\([0-9]*\).*/\1/p')
cat > "$work/etc/slurm.conf" << EOF
ClusterName=teleassist-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=6917
SlurmdPort=6918
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
# No cgroups and no accounting in a container.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# The default batch_sched_delay holds every batch job 3 s.
SchedulerParameters=batch_sched_delay=0
# Finished jobs stay visible to squeue -t all for the checks below.
MinJobAge=3600
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 $topology RealMemory=$((memory / 2)) State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/etc/slurm.conf
$SUDO slurmctld -D -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 &
pids+=($!)
$SUDO slurmd -D -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 &
pids+=($!)
logs() { tail -n 20 "$work"/slurmctld.log "$work"/slurmd.log "$work"/*.out 2> /dev/null || true; }
for _ in $(seq 300); do
  [ "$(sinfo -h -n "$host" -o %t 2> /dev/null)" = idle ] && break
  sleep 0.1
done
[ "$(sinfo -h -n "$host" -o %t)" = idle ] || { logs; die "the node $host is not idle: $(sinfo -h -N -o '%N %t %E')"; }
took "Slurm up: node $host ($topology), partition ci"

cargo build --release --quiet
bin=${CARGO_TARGET_DIR:-target}/release/teleassist
study=(study scenarios/door-feasibility.toml --operators 1 --time-limit 4)
# The one-process run, beside the cluster's (the CPUs are shared either way).
"$bin" "${study[@]}" --out "$work/one" > "$work/one.log" 2>&1 &
one=$!

same_as_one_run() { # DIR
  if [ -n "$one" ]; then
    wait "$one" || { cat "$work/one.log"; die "the one-process run failed"; }
    one=""
  fi
  for f in table.md trials.csv summary.json feasibility.png feasibility.svg; do
    cmp "$work/one/$f" "$1/$f" || die "$1/$f differs from the one-process run's"
  done
  echo "$1: the same bytes as the one-process run (table.md, trials.csv, summary.json, figure)"
}
expect_in() { # FILE TEXT
  grep -qF -- "$2" "$1" || die "expected \"$2\" in $1, which holds: $(cat "$1")"
  echo "as expected: $(grep -F -- "$2" "$1" | head -n 1)"
}
last_jobs() { # OUT: the array and merge job ids of its last submission
  tail -n 1 "$1/slurm/jobs" | sed 's/.* array=\([0-9]*\).* merge=\([0-9]*\).*/\1 \2/'
}
expect_states() { # JOB "STATES" (e.g. "1 COMPLETED,2 COMPLETED")
  local got
  got=$(job_states "$1" | sort -n | paste -sd, -)
  [ "$got" = "$2" ] || { logs; die "job $1: expected states $2, found ${got:-none}"; }
}

# 3, first half, submitted first so that its tasks share the node with those of 1: the same
# study with shard 3 made to fail by the --setup file every job sources.
# shellcheck disable=SC2016 # expanded in the job
echo 'if [ "${SLURM_ARRAY_TASK_ID:-}" = 3 ]; then echo "shard 3 made to fail" >&2; exit 1; fi' > "$work/fail-shard-3.sh"
scripts/slurm/submit.sh --shards 4 --out "$work/b" --setup "$work/fail-shard-3.sh" -- "${study[@]}" > "$work/b1.log"

# 1. Four shards and the dependent merge.
timeout 300 scripts/slurm/submit.sh --shards 4 --out "$work/a" --wait -- "${study[@]}" | tee "$work/a.log"
read -r array merge < <(last_jobs "$work/a")
expect_states "$array" "1 COMPLETED,2 COMPLETED,3 COMPLETED,4 COMPLETED"
expect_states "$merge" "- COMPLETED"
for k in 1 2 3 4; do
  expect_in "$work/a/slurm/logs/shard-$k-of-4.$array.out" "shard $k/4 of $work/a (job "
  grep -qF -- ", --threads 1, " "$work/a/slurm/logs/shard-$k-of-4.$array.out" || die "shard $k: not one thread"
done
same_as_one_run "$work/a"
took "4-task array $array and merge $merge"

# 2. The output directory of another study.
if scripts/slurm/submit.sh --shards 4 --out "$work/a" -- "${study[@]}" --seed 2 2> "$work/other.err"; then
  die "a study with another seed was submitted into $work/a"
fi
expect_in "$work/other.err" "trials-shard-1-of-4.csv: a shard of another study: seed 1 where this study has 2"
[ "$(wc -l < "$work/a/slurm/jobs")" -eq 1 ] || die "a job was submitted for another study"

# 3. Shard 3 failed: the merge job is cancelled, the other shards are kept, and only shard 3 is
# resubmitted.
read -r array merge < <(last_jobs "$work/b")
wait_for_jobs "$array,$merge" 300 || { logs; die "jobs $array and $merge still queued after 300 s"; }
if scripts/slurm/status.sh "$work/b" > "$work/b1-status.log"; then
  cat "$work/b1-status.log"; die "a study with a failed shard reported as merged"
fi
cat "$work/b1-status.log"
expect_states "$array" "1 COMPLETED,2 COMPLETED,3 FAILED,4 COMPLETED"
expect_states "$merge" "- CANCELLED"
expect_in "$work/b1-status.log" "shard 3/4 FAILED"
for f in trials-shard-3-of-4.csv trials.csv; do
  [ ! -e "$work/b/$f" ] || die "$work/b/$f: written by the failed run"
done
if "$bin" merge "$work/b"/trials-shard-*-of-4.csv --out "$work/b-merged" 2> "$work/b-merge.err"; then
  die "three shards of four merged"
fi
expect_in "$work/b-merge.err" "expected shards 1/4 … 4/4 once each: missing 3/4"
[ ! -e "$work/b-merged" ] || die "a failed merge wrote $work/b-merged"
timeout 300 scripts/slurm/submit.sh --shards 4 --out "$work/b" --wait -- "${study[@]}" | tee "$work/b2.log"
expect_in "$work/b2.log" "present: 1-2,4; to run: 3"
read -r array merge < <(last_jobs "$work/b")
expect_states "$array" "3 COMPLETED"
expect_states "$merge" "- COMPLETED"
same_as_one_run "$work/b"
took "failed shard 3 resubmitted alone as $array, merge $merge"
