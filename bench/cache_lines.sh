#!/bin/bash
# Cache lines each collision brings from memory at one point of the size series, counted by
# cachegrind (this VM exposes no hardware counters to perf). Two runs differ only in how many
# collisions are timed (1 and 3 per particle), so set-up, warm-up and the memory probe cancel
# in the difference of their last-level misses. Cachegrind does not model prefetches: the
# figure is how many distinct lines the engine needs, not how many it waits for. Write misses
# are lines a store had to fetch first (write-allocate), not write-backs.
#
# usage: bash bench/cache_lines.sh [N] [build-dir]
#   N          size-series point (default 1000000)
#   build-dir  where to build a portable (AVX2, not -march=native) fallens-bench, since
#              valgrind 3.19 does not run AVX-512 code (default build-cachegrind)
# needs: valgrind (apt-get install -y valgrind); takes about 4 minutes at N = 10^6.
# The modelled caches: L1d 48 KiB 12-way, last level 32 MiB 16-way, 64-byte lines (an EPYC
# core's L1d and one L3 slice); change them with D1= and LL= in the environment.
set -euo pipefail
n=${1:-1000000}
build=${2:-build-cachegrind}
d1=${D1:-49152,12,64}
ll=${LL:-33554432,16,64}
src=$(cd "$(dirname "$0")/.." && pwd)
command -v valgrind >/dev/null || { echo "cache_lines.sh: valgrind not found (apt-get install -y valgrind)" >&2; exit 1; }
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DFALLENS_NATIVE=OFF \
  -DCMAKE_CXX_FLAGS="-mavx2 -mfma" >/dev/null
cmake --build "$build" --target fallens-bench -j 2 >/dev/null
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for e in 1 3; do
  valgrind --tool=cachegrind --cache-sim=yes --D1="$d1" --LL="$ll" \
    --cachegrind-out-file="$out/cg.$e" "$build/fallens-bench" --size "$n" --repeat 1 \
    --events-per-particle "$e" >"$out/bench.$e" 2>"$out/valgrind.$e"
done
misses() {  # last-level read and write misses: the fields of the "LL misses:" summary line
  sed -n 's/.*LL misses: *\([0-9,]*\) *( *\([0-9,]*\) rd *+ *\([0-9,]*\) wr).*/\2 \3/p' "$out/valgrind.$1" | tr -d ,
}
events() { awk -v k="size.$n.events_timed" '$1 == k {print $2}' "$out/bench.$1"; }
read -r rd1 wr1 <<<"$(misses 1)"
read -r rd3 wr3 <<<"$(misses 3)"
e1=$(events 1)
e3=$(events 3)
awk -v n="$n" -v rd1="$rd1" -v wr1="$wr1" -v rd3="$rd3" -v wr3="$wr3" -v e1="$e1" -v e3="$e3" 'BEGIN {
  de = e3 - e1
  printf "size.%d.events_differenced %d events\n", n, de
  printf "size.%d.ll_read_misses_per_event %.3g lines\n", n, (rd3 - rd1) / de
  printf "size.%d.ll_write_misses_per_event %.3g lines\n", n, (wr3 - wr1) / de
}'
