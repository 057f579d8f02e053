# shellcheck shell=bash
# A throw-away single-node Slurm cluster (munged + slurmctld + slurmd) on this machine,
# for tests. Source this file, then:
#
#   slurm_cluster_start DIR     start the daemons; all state, logs and sockets in DIR (which
#                               must exist, be empty and not be group/world writable);
#                               exports SLURM_CONF so sbatch/squeue/... talk to this cluster
#   slurm_cluster_wait JOB...   poll squeue every 0.1 s until the jobs (arrays: all tasks) have
#                               left the queue (SLURM_CLUSTER_TIMEOUT s, default 300), print
#                               each job's state, return 0 only if all are COMPLETED 0:0
#   slurm_cluster_stop          cancel all jobs, wait for the queue to empty, stop the
#                               daemons by PID (call it from an EXIT trap)
#   slurm_cluster_logs [N]      tail the daemons' logs
#
# Needs root (slurmd starts the jobs) and the Debian packages slurmctld slurmd slurm-client
# munge. Nothing in /etc is used or changed; no cgroups (proctrack/linuxproc, task/none), no
# accounting. A random pair of ports and a random first job id let several clusters (or a
# system Slurm) coexist. Derived from /work/shared/notes/slurm-single-node.sh.
# The functions return non-zero on failure and never exit; shell options are left alone.

SLURM_CLUSTER_DIR=
SLURM_CLUSTER_PIDS=()     # munged slurmctld slurmd, in start order

_slurm_cluster_say() { echo "slurm_cluster: $*" >&2; }

# true if no one listens on TCP port $1 (if ss is missing, assume free). Output is captured, not
# piped into an early-exiting grep: under pipefail the writer's SIGPIPE would flip the answer.
_slurm_cluster_port_free() { [ -z "$(ss -Hltn "sport = :$1" 2>/dev/null || true)" ]; }

# wait up to $1 tenths of a second for command "${@:2}" to succeed while all daemons live
_slurm_cluster_until() {
  local n=$1 p; shift
  while [ "$n" -gt 0 ]; do
    "$@" && return 0
    for p in "${SLURM_CLUSTER_PIDS[@]}"; do
      kill -0 "$p" 2>/dev/null || { _slurm_cluster_say "daemon pid $p died"; return 1; }
    done
    sleep 0.1; n=$((n - 1))
  done
  return 1
}

_slurm_cluster_node_idle() { [ "$(sinfo -h -n "$1" -o %T 2>/dev/null)" = idle ]; }

slurm_cluster_start() {
  local dir=$1 b p host hw port key
  for b in munged mungekey munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
    command -v "$b" >/dev/null || {
      _slurm_cluster_say "missing $b (apt-get install slurmctld slurmd slurm-client munge)"
      return 2; }
  done
  [ "$(id -u)" = 0 ] || { _slurm_cluster_say "needs root: slurmd launches the jobs"; return 2; }
  [ -d "$dir" ] || { _slurm_cluster_say "no directory $dir"; return 2; }
  dir=$(cd "$dir" && pwd)
  SLURM_CLUSTER_DIR=$dir
  # munged wants every directory above its socket searchable by all (and not writable by
  # others unless sticky, as /tmp): DIR is made 755, its parents are only checked
  chmod 755 "$dir"
  p=$(dirname "$dir")
  while [ "$p" != / ]; do
    [ "$(( 8#$(stat -c %a "$p") & 1 ))" = 1 ] || {
      _slurm_cluster_say "munged needs $p to be world-searchable (chmod o+x)"; return 2; }
    p=$(dirname "$p")
  done
  mkdir -p "$dir"/{munge,state,spool,log,tmp}
  chmod 755 "$dir/munge"
  host=$(hostname -s)

  key=$dir/munge/munge.key
  mungekey -c -k "$key" || return 1
  munged -F --key-file="$key" --socket="$dir/munge/munge.sock" \
    --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
    --log-file="$dir/munge/munged.log" >"$dir/log/munged.out" 2>&1 &
  SLURM_CLUSTER_PIDS+=($!)
  _slurm_cluster_until 100 test -S "$dir/munge/munge.sock" \
    || { _slurm_cluster_say "munged did not start"; return 1; }
  munge -S "$dir/munge/munge.sock" -n | unmunge -S "$dir/munge/munge.sock" >/dev/null \
    || { _slurm_cluster_say "munge round trip failed"; return 1; }

  # CPU layout as slurmd sees it, without RealMemory (so jobs are not limited by memory)
  hw=$(slurmd -C)
  hw=$(sed -e '1!d' -e 's/^NodeName=[^ ]* //' -e 's/ RealMemory=[0-9]*//' <<<"$hw")
  while :; do
    port=$((20000 + RANDOM % 30000))
    _slurm_cluster_port_free "$port" && _slurm_cluster_port_free $((port + 1)) && break
  done
  export SLURM_CONF=$dir/slurm.conf
  # MinJobAge keeps finished jobs visible to scontrol (there is no accounting database);
  # KillWait=5 makes scancel at the end quick; the scheduler parameters remove the
  # pauses between scheduling passes (array tasks, dependent jobs).
  cat >"$SLURM_CONF" <<EOF
ClusterName=test
FirstJobId=$((RANDOM * 1000 + RANDOM % 1000 + 1))
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
TmpFS=$dir/tmp
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MailProg=/bin/true
MinJobAge=3600
KillWait=5
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
NodeName=$host NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  slurmctld -D -f "$SLURM_CONF" >"$dir/log/slurmctld.out" 2>&1 &
  SLURM_CLUSTER_PIDS+=($!)
  slurmd -D -N "$host" -f "$SLURM_CONF" >"$dir/log/slurmd.out" 2>&1 &
  SLURM_CLUSTER_PIDS+=($!)
  _slurm_cluster_until 300 _slurm_cluster_node_idle "$host" || {
    _slurm_cluster_say "node $host did not become idle"; slurm_cluster_logs 20; return 1; }
  _slurm_cluster_say "up: munged=${SLURM_CLUSTER_PIDS[0]} slurmctld=${SLURM_CLUSTER_PIDS[1]}" \
    "slurmd=${SLURM_CLUSTER_PIDS[2]} ports=$port,$((port + 1)) dir=$dir"
}

# true when none of the given jobs is still in the queue
_slurm_cluster_gone() {
  local out
  out=$(squeue -h -o %i -j "$(IFS=,; echo "$*")" 2>/dev/null) || return 1
  [ -z "$out" ]
}

slurm_cluster_wait() {
  local timeout=${SLURM_CLUSTER_TIMEOUT:-300} j info ok=0
  _slurm_cluster_until $((timeout * 10)) _slurm_cluster_gone "$@" || {
    _slurm_cluster_say "jobs $* still queued after ${timeout}s:"; squeue >&2; return 1; }
  for j in "$@"; do
    info=$(scontrol -o show job "$j") || { ok=1; continue; }
    # one line per job or array task: JobId, ArrayTaskId, JobName, JobState, ExitCode
    echo "$info" | awk '{ s = ""; for (i = 1; i <= NF; i++)
      if ($i ~ /^(JobId|ArrayTaskId|JobName|JobState|ExitCode)=/) s = s " " $i; print " " s }'
    if [ -n "$(grep -v 'JobState=COMPLETED .*ExitCode=0:0' <<<"$info" || true)" ]; then ok=1; fi
  done
  return "$ok"
}

slurm_cluster_stop() {
  local i p
  [ "${#SLURM_CLUSTER_PIDS[@]}" -gt 0 ] || return 0
  # cancel jobs while slurmctld and slurmd still run, or job processes are left behind
  if [ "${#SLURM_CLUSTER_PIDS[@]}" -ge 3 ] && kill -0 "${SLURM_CLUSTER_PIDS[1]}" 2>/dev/null; then
    scancel --quiet --user="$(id -un)" 2>/dev/null || true
    for _ in $(seq 150); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.1
    done
  fi
  for ((i = ${#SLURM_CLUSTER_PIDS[@]} - 1; i >= 0; i--)); do
    kill "${SLURM_CLUSTER_PIDS[i]}" 2>/dev/null || true
  done
  for p in "${SLURM_CLUSTER_PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
  SLURM_CLUSTER_PIDS=()
}

slurm_cluster_logs() {
  local n=${1:-30}
  [ -n "$SLURM_CLUSTER_DIR" ] || return 0
  tail -n "$n" "$SLURM_CLUSTER_DIR"/log/* "$SLURM_CLUSTER_DIR"/munge/munged.log 2>/dev/null || true
}
