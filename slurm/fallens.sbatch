#!/bin/bash
# Run one fallens ensemble in one Slurm allocation.
#
#   sbatch [sbatch options] slurm/fallens.sbatch ENSEMBLE.yaml OUTPUT.h5
#   ENSEMBLE=... OUTPUT=... sbatch slurm/fallens.sbatch      (same, from the environment)
#
# Expects:
#   - `fallens` on PATH in the job (sbatch passes the submitting shell's environment), or
#     FALLENS=/path/to/fallens;
#   - an MPI launcher: MPIRUN (default `mpirun`, which takes its rank count from the
#     allocation, so there is no -n here; `MPIRUN="srun --mpi=pmix"` also works);
#     MPI_ARGS: extra launcher arguments, split on spaces;
#   - MODULES: modules to `module load` first, if the `module` command exists;
#   - ENSEMBLE readable and OUTPUT's directory writable from the compute node (a shared
#     file system; relative paths are taken from the submit directory).
# Output: OUTPUT (written by fallens' rank 0), per-run checkpoints in OUTPUT.d/ while it
# runs, this script's log in fallens-JOBID.out in the submit directory.
#
# Requeue-friendly: fallens runs with --resume, so a resubmitted or requeued job skips the
# runs already checkpointed, and returns at once if OUTPUT is already complete (0, or 3 if
# some of its runs failed). Slurm sends SIGTERM to this script 60 s before the time limit
# (--signal=B:TERM@60); it is passed on to fallens, which writes what it has and exits 143. Submit the same command
# again to continue. Exit status: fallens' (0 ok, 3 some runs failed, 2 bad input,
# 130/143 interrupted).
#SBATCH --job-name=fallens
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=fallens-%j.out
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:TERM@60
set -euo pipefail

ENSEMBLE=${1:-${ENSEMBLE:-}}
OUTPUT=${2:-${OUTPUT:-}}
FALLENS=${FALLENS:-fallens}
MPIRUN=${MPIRUN:-mpirun}
MPI_ARGS=${MPI_ARGS:-}
MODULES=${MODULES:-}

die() { echo "fallens.sbatch: $*" >&2; exit 2; }
if [ -z "$ENSEMBLE" ] || [ -z "$OUTPUT" ]; then
  die "usage: sbatch fallens.sbatch ENSEMBLE.yaml OUTPUT.h5"
fi
[ -r "$ENSEMBLE" ] || die "cannot read ensemble $ENSEMBLE"

if [ -n "$MODULES" ]; then
  if command -v module >/dev/null; then
    read -ra mods <<<"$MODULES"
    set +u; module load "${mods[@]}"; set -u   # module scripts often trip over set -u
  else
    echo "fallens.sbatch: no 'module' command; not loading: $MODULES" >&2
  fi
fi
command -v "$FALLENS" >/dev/null || die "fallens binary '$FALLENS' not found (PATH or FALLENS=)"
command -v "${MPIRUN%% *}" >/dev/null || die "MPI launcher '${MPIRUN%% *}' not found (MPIRUN=)"
mkdir -p "$(dirname "$OUTPUT")"

read -ra launcher <<<"$MPIRUN $MPI_ARGS"
cmd=("${launcher[@]}" "$(command -v "$FALLENS")" "$ENSEMBLE" -o "$OUTPUT" --resume)
echo "job ${SLURM_JOB_ID:-?} (restart ${SLURM_RESTART_COUNT:-0}) on ${SLURM_JOB_NODELIST:-?}," \
  "${SLURM_NTASKS:-?} tasks, $(date -Is)"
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
exit "$rc"
