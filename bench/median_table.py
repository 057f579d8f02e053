#!/usr/bin/env python3
"""The medians and ranges of a bench/measure_rounds.sh log.

usage: python3 bench/median_table.py LOG

For each binary of the log (baseline, this) and each figure its `name value unit` lines give,
one line: the median over the rounds, the range, and every round's value. The paired line of
bench/paired_ab.sh is printed as it is. Exit 2 if LOG cannot be read or holds no round.
"""
import re
import statistics
import sys

# The figures of issue 2's closing notes, in this order; others follow as they come.
FIRST = [
    "machine.core_ghz", "machine.core_ghz_end", "machine.dependent_miss_ns", "machine.independent_miss_ns",
    "paper.events_per_s", "paper.cycles_per_event", "paper.wall_s", "paper.events",
    "size.1000.events_per_s", "size.10000.events_per_s", "size.100000.events_per_s", "size.1000000.events_per_s",
    "size.ratio_1000000_to_1000", "size.1000000.extra_ns_per_event",
    "paper.bytes_per_particle", "size.1000.bytes_per_particle", "size.10000.bytes_per_particle",
    "size.100000.bytes_per_particle", "size.1000000.bytes_per_particle",
]


def parse(lines):
    rounds, paired, current = {}, [], None
    for line in lines:
        m = re.match(r"== round (\d+): (\S+)", line)
        if m:
            current = m.group(2)
            rounds.setdefault(current, []).append({})
            continue
        if line.startswith("=="):
            current = None
            continue
        if line.startswith("median A"):
            paired.append(line.rstrip("\n"))
            continue
        fields = line.split()
        if current is None or len(fields) < 2 or line.startswith("#"):
            continue
        try:
            rounds[current][-1][fields[0]] = float(fields[1])
        except ValueError:
            pass
    return rounds, paired


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    try:
        with open(argv[1], encoding="utf-8") as f:
            rounds, paired = parse(f)
    except OSError as e:
        print(f"median_table.py: cannot read '{argv[1]}': {e.strerror}", file=sys.stderr)
        return 2
    if not rounds:
        print(f"median_table.py: '{argv[1]}' holds no '== round' of bench/measure_rounds.sh", file=sys.stderr)
        return 2
    for binary, runs in rounds.items():
        print(f"## {binary}: {len(runs)} rounds")
        names = FIRST + sorted({k for r in runs for k in r} - set(FIRST))
        for name in names:
            values = [r[name] for r in runs if name in r]
            if values:
                shown = " ".join(f"{v:.4g}" for v in values)
                print(f"{name:36s} median {statistics.median(values):.4g}  range {min(values):.4g}-{max(values):.4g}  all {shown}")
    for line in paired:
        print("## paired:", line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
