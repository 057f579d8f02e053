#!/bin/bash
# One shard of a fallens ensemble per Slurm array task; slurm/fallens-merge.sbatch joins them.
#
#   sbatch --array=0-$((N-1)) [sbatch options] slurm/fallens-array.sbatch ENSEMBLE.yaml OUTDIR [N]
#   (slurm/submit --array N ENSEMBLE.yaml OUTPUT.h5 does this and submits the merge job)
#
# Task I of N runs `fallens ENSEMBLE --shard I/N -o OUTDIR/shard-I.h5 --resume`: the I-th
# of N stable slices of the run indices. The task ids must be 0..N-1. N is the third
# argument, else SHARDS, else the array's task count; give it when resubmitting only some
# tasks (e.g. `sbatch --array=3 slurm/fallens-array.sbatch ens.yaml out.shards 8`).
#
# Expects, as slurm/fallens.sbatch: `fallens` on PATH or FALLENS=; MPIRUN (default
# `mpirun`, ranks from the task's allocation) and MPI_ARGS; MODULES to `module load`;
# ENSEMBLE and OUTDIR on a file system the compute nodes share.
# Output: OUTDIR/shard-I.h5 (checkpoints in OUTDIR/shard-I.h5.d/ while it runs), the log
# in fallens-shard-ARRAYJOBID_I.out in the submit directory.
# Requeue-friendly like fallens.sbatch: --resume, SIGTERM passed on 60 s before the time
# limit; resubmit the array (or the tasks that timed out) to continue.
#SBATCH --job-name=fallens-shard
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=fallens-shard-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:TERM@60
set -euo pipefail

ENSEMBLE=${1:-${ENSEMBLE:-}}
OUTDIR=${2:-${OUTDIR:-}}
SHARDS=${3:-${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}}
FALLENS=${FALLENS:-fallens}
MPIRUN=${MPIRUN:-mpirun}
MPI_ARGS=${MPI_ARGS:-}
MODULES=${MODULES:-}

die() { echo "fallens-array.sbatch: $*" >&2; exit 2; }
if [ -z "$ENSEMBLE" ] || [ -z "$OUTDIR" ]; then
  die "usage: sbatch --array=0-(N-1) fallens-array.sbatch ENSEMBLE.yaml OUTDIR [N]"
fi
ID=${SLURM_ARRAY_TASK_ID:-}
[ -n "$ID" ] || die "not an array task (submit with --array=0-(N-1))"
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || die "bad shard count '$SHARDS'"
[ "$ID" -lt "$SHARDS" ] || die "task id $ID out of range for $SHARDS shards (ids are 0..N-1)"
[ -r "$ENSEMBLE" ] || die "cannot read ensemble $ENSEMBLE"

if [ -n "$MODULES" ]; then
  if command -v module >/dev/null; then
    read -ra mods <<<"$MODULES"
    set +u; module load "${mods[@]}"; set -u   # module scripts often trip over set -u
  else
    echo "fallens-array.sbatch: no 'module' command; not loading: $MODULES" >&2
  fi
fi
command -v "$FALLENS" >/dev/null || die "fallens binary '$FALLENS' not found (PATH or FALLENS=)"
command -v "${MPIRUN%% *}" >/dev/null || die "MPI launcher '${MPIRUN%% *}' not found (MPIRUN=)"
mkdir -p "$OUTDIR"

read -ra launcher <<<"$MPIRUN $MPI_ARGS"
cmd=("${launcher[@]}" "$(command -v "$FALLENS")" "$ENSEMBLE" --shard "$ID/$SHARDS"
     -o "$OUTDIR/shard-$ID.h5" --resume)
echo "array job ${SLURM_ARRAY_JOB_ID:-?} task $ID of $SHARDS (job ${SLURM_JOB_ID:-?}," \
  "restart ${SLURM_RESTART_COUNT:-0}) on ${SLURM_JOB_NODELIST:-?}, ${SLURM_NTASKS:-?} tasks, $(date -Is)"
echo "+ ${cmd[*]}"

# Run in the background so that the TERM trap fires at once, and pass the signal on to
# the fallens processes mpirun started here (rank 0 writes the file). Not via mpirun: Open
# MPI's mpirun would send SIGCONT, wait odls_base_sigkill_timeout, then SIGTERM. With no
# such child (e.g. MPIRUN=srun, which forwards signals itself) the launcher gets it.
"${cmd[@]}" &
pid=$!
signalled=0
# shellcheck disable=SC2317  # called from the traps
forward() {
  signalled=1
  echo "SIG$1 at $(date -Is): passing it to fallens"
  pkill "-$1" -P "$pid" 2>/dev/null || kill "-$1" "$pid" 2>/dev/null || true
}
trap 'forward TERM' TERM
trap 'forward INT' INT
rc=0; wait "$pid" || rc=$?
while [ "$signalled" = 1 ]; do   # a trap cut wait short: wait for fallens' own exit status
  signalled=0; rc=0; wait "$pid" || rc=$?
done
echo "fallens exited with $rc at $(date -Is)"
# 3: the shard is complete and holds its failed runs, which would fail again if resubmitted (a
# run depends on its scene and seed alone). The task succeeds, so that the merge job, which
# waits for every task to succeed (afterok), starts; the merge itself exits 3 and counts them.
if [ "$rc" = 3 ]; then
  echo "the shard is complete with failed runs (see /runs/*/status): exit 0, so that the merge starts"
  rc=0
fi
exit "$rc"
