#!/usr/bin/env bash
# Ensemble benchmark (not a test): prints `name value unit` lines.
#   ensemble.n1.runs_per_s / ensemble.n2.runs_per_s / ensemble.speedup_n2_over_n1
#     the same 16-run ensemble of the paper's pile with -n 1 and -n 2, medians of R repeats
#     taken alternately so both see the same machine load;
#   tiny.runs_per_s / tiny.rank0_busy_fraction / tiny.checkpoint_writer_busy_fraction
#     2000 tiny runs with -n 8 --oversubscribe: runs gathered per second, the fraction of the
#     time rank 0's MPI loop is busy (receiving, bookkeeping) and that of its checkpoint writer
#     thread (a build before the writer thread checkpoints in the loop and prints no writer);
#   fs.create_us_before / fs.create_us_after
#     what creating an empty file costs in the bench's directory, before and after the tiny
#     runs: rank 0 creates one checkpoint file a run, and on this project's VM a creation has
#     taken from about 10 us to 700 us of kernel time, rising after many files were made and
#     removed, which sets the writer's share and, past about 1000 runs/s, the rate
#     (docs/performance.md, session 16).
# Usage: bench/bench_ensemble.sh [FALLENS] [REPEATS]; it works in a new directory under
# ${TMPDIR:-/tmp}, so TMPDIR=/dev/shm shows the figures without the disk.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FALLENS=$(readlink -f "${1:-$ROOT/build/fallens}")
R=${2:-3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
W=$(mktemp -d "${TMPDIR:-/tmp}/fallens-bench-ensemble.XXXXXX")
trap 'rm -rf "$W"' EXIT
cd "$W"
# runs/s as fallens reports it: "[fallens] N runs in T s (X runs/s); rank 0 master busy P% of
# the time, its checkpoint writer W%"
run() {  # ranks ensemble extra-args... -> "runs_per_s busy_percent [writer_percent]"
  local n=$1 ens=$2; shift 2
  rm -rf out.h5 out.h5.d
  mpirun -n "$n" "$@" "$FALLENS" "$ens" -o out.h5 >/dev/null 2>log.txt
  sed -n 's/.*runs in [0-9.e+-]* s (\([0-9.e+-]*\) runs\/s); rank 0 master busy \([0-9.]*\)%[^,]*\(, its checkpoint writer \([0-9.]*\)%\)\{0,1\}.*/\1 \2 \4/p' log.txt
}
create_us() {  # 2000 empty files by the shell's own redirection (no process a file)
  mkdir probe
  local start end
  start=$(date +%s%N)
  for i in $(seq 2000); do : >"probe/$i"; done
  end=$(date +%s%N)
  rm -rf probe
  awk -v ns="$((end - start))" 'BEGIN {printf "%.0f", ns / 2000 / 1000}'
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
n1=() n2=()
for _ in $(seq "$R"); do
  n1+=("$(run 1 "$ROOT/bench/ensemble-throughput.yaml" | cut -d' ' -f1)")
  n2+=("$(run 2 "$ROOT/bench/ensemble-throughput.yaml" | cut -d' ' -f1)")
done
m1=$(printf '%s\n' "${n1[@]}" | median)
m2=$(printf '%s\n' "${n2[@]}" | median)
echo "ensemble.n1.runs_per_s $m1 runs/s"
echo "ensemble.n2.runs_per_s $m2 runs/s"
echo "ensemble.speedup_n2_over_n1 $(awk -v a="$m2" -v b="$m1" 'BEGIN {printf "%.3f", a / b}') x"
before=$(create_us)
read -r rate busy writer < <(run 8 "$ROOT/bench/ensemble-tiny-2000.yaml" --oversubscribe)
after=$(create_us)
echo "tiny.runs_per_s $rate runs/s"
echo "tiny.rank0_busy_fraction $(awk -v p="$busy" 'BEGIN {printf "%.3f", p / 100}') fraction"
[[ -z "${writer:-}" ]] ||
  echo "tiny.checkpoint_writer_busy_fraction $(awk -v p="$writer" 'BEGIN {printf "%.3f", p / 100}') fraction"
echo "fs.create_us_before $before us"
echo "fs.create_us_after $after us"
