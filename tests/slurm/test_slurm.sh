#!/bin/bash
# End-to-end test of slurm/ on a real, private single-node Slurm started for the test.
#
#   bash tests/slurm/test_slurm.sh FALLENS_BINARY ENSEMBLE_YAML      (ctest -L slurm)
#
# 1. starts munged + slurmctld + slurmd (tests/slurm/slurm_cluster.sh), state in a temp dir;
# 2. submits slurm/fallens.sbatch with -n 2 and, via `slurm/submit --array 2`, a 2-task
#    array + its merge job; requires COMPLETED 0:0 for every job and task;
#    an array whose shards hold failed runs must complete, and its merge must exit 3;
# 3. resubmits the finished single job: with --resume it must succeed, say "already complete"
#    in its log and leave the file's sha256 unchanged;
# 4. runs `mpirun -n 2 fallens ENSEMBLE -o plain.h5` outside Slurm;
# 5. `h5dump -H` must read every file; tools/compare_runs.py must find the single-job file
#    and the merged array file equal to plain.h5, run by run (timing/ ignored), with every run
#    of the ensemble (`fallens plan`'s count) present.
# Needs root and the packages slurmctld slurmd slurm-client munge openmpi-bin hdf5-tools
# python3-h5py. Exit 0 only if every check passed; on failure the logs are printed and the
# temp dir is kept (KEEP=1 keeps it in any case).
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: $0 FALLENS_BINARY ENSEMBLE_YAML" >&2; exit 2
fi
[ -x "$1" ] || { echo "test_slurm: fallens binary $1 not found or not executable" >&2; exit 2; }
[ -r "$2" ] || { echo "test_slurm: ensemble $2 not readable" >&2; exit 2; }
fallens_bin=$(realpath -- "$1")
ensemble=$(realpath -- "$2")
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=tests/slurm/slurm_cluster.sh
source "$repo/tests/slurm/slurm_cluster.sh"

for b in mpirun h5dump realpath; do
  command -v "$b" >/dev/null || { echo "test_slurm: missing $b" >&2; exit 2; }
done
# a python3 with h5py: the one on PATH may be a pyenv/venv one without Debian's h5py
py=
for p in "${PYTHON:-}" python3 /usr/bin/python3; do
  if [ -n "$p" ] && "$p" -c 'import h5py' 2>/dev/null; then py=$p; break; fi
done
[ -n "$py" ] || { echo "test_slurm: no python3 with h5py (apt-get install python3-h5py)" >&2; exit 2; }

# a clean environment for the jobs: no outer Slurm job, none of the scripts' knobs
unset "${!SLURM_@}" ENSEMBLE OUTPUT OUTDIR SHARDS FALLENS MPIRUN MPI_ARGS MODULES

W=$(mktemp -d /tmp/fallens-slurm-test.XXXXXX)   # under /tmp: munged is picky about parents
chmod 755 "$W"
mkdir -p "$W"/{cluster,jobs,single,array,plain}
failed=0
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; failed=1; }

# shellcheck disable=SC2317  # called from the EXIT trap
cleanup() {
  local rc=$?
  set +e
  slurm_cluster_stop
  if [ "$rc" -ne 0 ] || [ "$failed" -ne 0 ]; then
    echo "---- job logs"; tail -n 30 "$W"/jobs/*.out "$W"/plain/*.log 2>/dev/null
    echo "---- daemon logs"; slurm_cluster_logs 20
    echo "kept $W"
  elif [ "${KEEP:-0}" = 1 ]; then
    echo "kept $W"
  else
    rm -rf "$W"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

start=$SECONDS
slurm_cluster_start "$W/cluster"
echo "cluster up after $((SECONDS - start)) s"

# the jobs inherit this environment (sbatch --export=ALL)
PATH=$(dirname "$fallens_bin"):$PATH
[ "$(basename "$fallens_bin")" = fallens ] || export FALLENS=$fallens_bin
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1      # we are root
export TMPDIR=$W/cluster/tmp                                          # private MPI session dirs
export OMPI_MCA_btl_vader_backing_directory=$W/cluster/tmp            # shm off /dev/shm

# job id from slurm/submit's output line "KIND JOBID ..."; fails (the caller exits) if none
job_id() {
  local id
  id=$(awk -v k="$1" '$1 == k { print $2 }')
  [[ "$id" =~ ^[0-9]+$ ]] || { echo "FAIL: no $1 job id in slurm/submit's output" >&2; return 1; }
  echo "$id"
}
# runs in the ensemble, from `fallens plan` ("total: N runs")
nruns=$("$fallens_bin" plan "$ensemble" | tail -n 1 | sed -n 's/^total: \([0-9]\+\) runs$/\1/p')
[[ "$nruns" =~ ^[1-9][0-9]*$ ]] || { echo "test_slurm: no run count from fallens plan $ensemble" >&2; exit 2; }

cd "$W/jobs"   # job logs land here
out=$("$repo/slurm/submit" "$ensemble" "$W/single/out.h5" -n 2); echo "$out"
single=$(job_id single <<<"$out") || exit 1
out=$("$repo/slurm/submit" --array 2 "$ensemble" "$W/array/out.h5" -n 2); echo "$out"
array=$(job_id array <<<"$out") || exit 1
merge=$(job_id merge <<<"$out") || exit 1
if slurm_cluster_wait "$single" "$array" "$merge"; then
  pass "single job $single, array $array (2 tasks), merge $merge: COMPLETED 0:0"
else
  fail "not every job COMPLETED 0:0"
fi
echo "jobs done after $((SECONDS - start)) s"

# An array whose shards hold failed runs: the tasks succeed, so the merge starts, and the merge
# exits 3 with every run in its file (a task's exit 3 once left the merge waiting for ever).
sed -n '/^scene/,/^seeds/p' "$ensemble" | sed '/^seeds/d' > "$W/failing.yaml"
printf 'seeds: [1, 2]\nsweep:\n  - key: stability.max_events\n    values: [0, 50]\n' >> "$W/failing.yaml"
out=$("$repo/slurm/submit" --array 2 "$W/failing.yaml" "$W/array/failing.h5" -n 2); echo "$out"
farray=$(job_id array <<<"$out") || exit 1
fmerge=$(job_id merge <<<"$out") || exit 1
if slurm_cluster_wait "$farray"; then
  pass "array $farray with failed runs: every task COMPLETED 0:0"
else
  fail "array $farray with failed runs: not every task COMPLETED 0:0"
fi
slurm_cluster_wait "$fmerge" >/dev/null || true
merge_state=$(scontrol -o show job "$fmerge" | grep -o 'JobState=[A-Z]* .*ExitCode=[0-9:]*' | sed 's/JobState=\([A-Z]*\) .*ExitCode=/\1 /')
if [ "$merge_state" = "FAILED 3:0" ] && "$py" -c "import h5py,sys; f=h5py.File(sys.argv[1],'r'); sys.exit(0 if (len(f['runs']), f.attrs['failed_runs']) == (4, 2) else 1)" "$W/array/failing.h5"; then
  pass "merge $fmerge of the shards with failed runs: exit 3, 4 runs of which 2 failed"
else
  fail "merge $fmerge of the shards with failed runs: '$merge_state', expected 'FAILED 3:0' and 4 runs, 2 failed"
fi

sum_before=$(sha256sum <"$W/single/out.h5")
out=$("$repo/slurm/submit" "$ensemble" "$W/single/out.h5" -n 2); echo "$out"
again=$(job_id single <<<"$out") || exit 1
if slurm_cluster_wait "$again"; then
  pass "resubmitted finished job $again (--resume): COMPLETED 0:0"
else
  fail "resubmitted finished job $again did not complete"
fi
# it must have recognised the file as complete (src/ensemble_runner.cpp) and left it untouched
complete_msg="fallens: $W/single/out.h5 is already complete ($nruns of $nruns planned runs)"
if grep -qxF "$complete_msg" "$W/jobs/fallens-$again.out"; then
  pass "job $again: '$complete_msg'"
else
  fail "job $again's log lacks '$complete_msg'"
fi
if [ "$(sha256sum <"$W/single/out.h5")" = "$sum_before" ]; then
  pass "resubmitted job left single/out.h5 unchanged (sha256 ${sum_before%% *})"
else
  fail "resubmitted job changed single/out.h5"
fi

if (cd "$W/plain" && mpirun -n 2 fallens "$ensemble" -o "$W/plain/plain.h5") \
     >"$W/plain/plain.log" 2>&1; then
  pass "plain mpirun -n 2 fallens outside Slurm: exit 0"
else
  fail "plain mpirun -n 2 fallens outside Slurm failed (rc $?)"
fi

for f in "$W/plain/plain.h5" "$W/single/out.h5" "$W/array/out.h5" "$W"/array/out.shards/shard-*.h5; do
  if h5dump -H "$f" >/dev/null 2>"$W/plain/h5dump.log"; then
    pass "h5dump -H ${f#"$W"/}"
  else
    fail "h5dump -H ${f#"$W"/}: $(head -n 3 "$W/plain/h5dump.log")"
  fi
done

for f in single/out.h5 array/out.h5; do
  # "identical: 0 runs" would also exit 0: require every run of the ensemble
  if res=$("$py" "$repo/tools/compare_runs.py" "$W/plain/plain.h5" "$W/$f" 2>&1) \
       && [ "$res" = "identical: $nruns runs" ]; then
    pass "compare_runs plain.h5 $f: $res"
  elif [ -n "$res" ] && [[ "$res" == identical:* ]]; then
    fail "compare_runs plain.h5 $f: '$res', expected 'identical: $nruns runs'"
  else
    fail "compare_runs plain.h5 $f:"; head -n 40 <<<"$res"
  fi
done

echo "test_slurm: $([ "$failed" = 0 ] && echo 'all checks passed' || echo FAILED)" \
  "in $((SECONDS - start)) s"
exit "$failed"
