#!/bin/bash
# Compares two fallens-bench builds in paired, interleaved rounds on one core: on this shared
# machine single runs of one binary vary by up to 25 %, so each round runs A then B back to back
# and the figure is the median of the per-round ratios B/A.
#
# usage: bash bench/paired_ab.sh A B [point] [rounds] [repeat]
#   A, B    two fallens-bench executables (e.g. a worktree's build and build/fallens-bench)
#   point   a size-series N (1000 ... 1000000) or "paper" (default 1000000)
#   rounds  paired rounds (default 8); repeat: --repeat per run (default 1)
# Prints each round, then the medians of A, of B and of the paired ratio, with its quartiles.
set -euo pipefail
a=${1:?usage: paired_ab.sh A B [point] [rounds] [repeat]}
b=${2:?usage: paired_ab.sh A B [point] [rounds] [repeat]}
point=${3:-1000000}
rounds=${4:-8}
repeat=${5:-1}
for exe in "$a" "$b"; do
  [[ -x "$exe" ]] || { echo "paired_ab.sh: $exe is not an executable" >&2; exit 2; }
done
if [[ "$point" == paper ]]; then
  args=(--paper-only --repeat "$repeat"); key=paper.events_per_s
else
  args=(--size "$point" --repeat "$repeat"); key=size.$point.events_per_s
fi
pin=(); command -v taskset >/dev/null && pin=(taskset -c 0)
rate() { "${pin[@]}" "$1" "${args[@]}" | awk -v k="$key" '$1 == k {print $2}'; }
ra=(); rb=()
for r in $(seq "$rounds"); do
  x=$(rate "$a"); y=$(rate "$b")
  [[ -n "$x" && -n "$y" ]] || { echo "paired_ab.sh: no $key line from a run" >&2; exit 1; }
  ra+=("$x"); rb+=("$y")
  awk -v r="$r" -v x="$x" -v y="$y" 'BEGIN {printf "round %d: A %.4g B %.4g ratio %.3f\n", r, x, y, y / x}'
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
ratios=(); for i in "${!ra[@]}"; do ratios+=("$(awk -v x="${ra[$i]}" -v y="${rb[$i]}" 'BEGIN {print y / x}')"); done
# The ratios' quartiles: the spread of one round, so a median outside it is more than noise. A
# change of a few per cent needs many rounds here: with --repeat 1, 100 rounds of the paper
# scene (about 90 s) put the median within about 1 %.
quartile() { local q=$1; shift; printf '%s\n' "$@" | sort -g | awk -v q="$q" '{v[NR] = $1} END {i = int(q * (NR - 1)) + 1; print v[i]}'; }
printf 'median A %.4g events/s, B %.4g events/s, paired ratio B/A %.3f (quartiles %.3f-%.3f; %s, %d rounds)\n' \
  "$(median "${ra[@]}")" "$(median "${rb[@]}")" "$(median "${ratios[@]}")" \
  "$(quartile 0.25 "${ratios[@]}")" "$(quartile 0.75 "${ratios[@]}")" "$point" "$rounds"
