#!/bin/bash
# The recipe behind the closing notes' engine figures: ROUNDS rounds, each running a baseline
# fallens-bench and then this build's, one after the other on one core (`--repeat 3`), then
# PAIRED paired rounds of the paper scene (bench/paired_ab.sh). On this shared machine a single
# run varies by up to 25 %, so the figures are medians over the rounds, against a baseline
# measured in the same minutes; bench/median_table.py turns the log into that table.
#
# usage: bash bench/measure_rounds.sh BASELINE THIS [rounds] [paired] > LOG
#   BASELINE, THIS  fallens-bench executables (the session-8 engine: docs/performance.md)
#   rounds          rounds of the whole bench (default 6); paired: paper-scene pairs (default 100)
# then: python3 bench/median_table.py LOG
set -euo pipefail
base=${1:?usage: measure_rounds.sh BASELINE THIS [rounds] [paired]}
this=${2:?usage: measure_rounds.sh BASELINE THIS [rounds] [paired]}
rounds=${3:-6}
paired=${4:-100}
for exe in "$base" "$this"; do
  [[ -x "$exe" ]] || { echo "measure_rounds.sh: $exe is not an executable" >&2; exit 2; }
done
pin=(); command -v taskset >/dev/null && pin=(taskset -c 0)
for r in $(seq "$rounds"); do
  echo "== round $r: baseline $(date +%T)"; "${pin[@]}" "$base" --repeat 3
  echo "== round $r: this $(date +%T)"; "${pin[@]}" "$this" --repeat 3
done
echo "== paired paper $(date +%T)"
bash "$(dirname "$0")/paired_ab.sh" "$base" "$this" paper "$paired" | tail -n 1
echo "== done $(date +%T)"
