#!/usr/bin/python3
"""Error against run time for the TC model: draws the CSV of `fallens-tc-study --csv FILE`.

    /usr/bin/python3 tools/plot_tc_study.py tc_study.csv [-o tc_study.png]

Writes the figure next to the CSV, with its name and .png (tc_study.csv -> tc_study.png), or to
-o, and prints the path it wrote.

For each t_c: the mean wall time per run (x) against the deviation of the mean Gamma_0 from the
smallest t_c whose runs all completed (y), with the standard error over seeds as error bars.

Exit status: 0 written, 1 no t_c completed all its runs, 2 unreadable or malformed CSV,
unwritable output, or bad usage. Needs matplotlib (Debian python3-matplotlib).
"""
import argparse
import csv
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    print(f"plot_tc_study.py: {e} (install python3-matplotlib, or run it with /usr/bin/python3)",
          file=sys.stderr)
    sys.exit(2)

COLUMNS = ("t_c", "status", "gamma", "wall_s")


def read_rows(path):
    """{t_c: [row, ...]} of the CSV, or ValueError/OSError with a one-line reason."""
    rows = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"not a tc-study CSV (fallens-tc-study --csv): it lacks the "
                             f"column(s) {', '.join(missing)}")
        for r in reader:
            try:
                tc, _, _ = float(r["t_c"]), float(r["gamma"]), float(r["wall_s"])
            except (TypeError, ValueError):
                raise ValueError(f"line {reader.line_num}: t_c, gamma and wall_s must be "
                                 f"numbers") from None
            rows.setdefault(tc, []).append(r)
    if not rows:
        raise ValueError("no runs in it")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", metavar="PNG",
                    help="the figure (default: the CSV's name with .png, next to it)")
    a = ap.parse_args()
    if a.output is None:
        a.output = os.path.splitext(a.csv)[0] + ".png"
    try:
        rows = read_rows(a.csv)
    except OSError as e:
        print(f"plot_tc_study.py: cannot read {a.csv}: {e.strerror or e}", file=sys.stderr)
        return 2
    except (ValueError, UnicodeDecodeError, csv.Error) as e:
        reason = "not a text file" if isinstance(e, UnicodeDecodeError) else e
        print(f"plot_tc_study.py: cannot read {a.csv}: {reason}", file=sys.stderr)
        return 2
    stats = []
    for tc in sorted(rows):
        rs = rows[tc]
        ok = all(r["status"] == "ok" for r in rs)
        g = [float(r["gamma"]) for r in rs if math.isfinite(float(r["gamma"]))]
        w = [float(r["wall_s"]) for r in rs]
        mean = sum(g) / len(g) if g else math.nan
        se = (math.sqrt(sum((x - mean) ** 2 for x in g) / (len(g) - 1) / len(g)) if len(g) > 1 else math.nan)
        stats.append((tc, ok, sum(w) / len(w), mean, se))
    ref = next((s for s in stats if s[1]), None)
    if ref is None:
        print("plot_tc_study.py: no t_c completed all its runs", file=sys.stderr)
        return 1
    fig, ax = plt.subplots(figsize=(6, 4))
    for tc, ok, wall, mean, se in stats:
        dev = abs(mean - ref[3])
        ax.errorbar(wall, dev if tc != ref[0] else se, yerr=se, fmt="o" if ok else "x", capsize=3)
        ax.annotate("t_c = 0" if tc == 0 else f"t_c = {tc:g} s", (wall, dev if tc != ref[0] else se),
                    textcoords="offset points", xytext=(5, 4), fontsize=8)
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run (s)")
    ax.set_ylabel(f"|Gamma_0 - Gamma_0(t_c = {ref[0]:g})|  (reference: its stderr)")
    ax.set_title("TC model: error against run time (paper's scene)")
    fig.tight_layout()
    # Via a temporary name, so a failed write (full disk, unknown format) leaves no file.
    tmp = f"{a.output}.partial-{os.getpid()}"
    try:
        fig.savefig(tmp, dpi=120, format=os.path.splitext(a.output)[1][1:].lower() or None)
        os.replace(tmp, a.output)
    except (OSError, ValueError) as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        reason = e.strerror if isinstance(e, OSError) and e.strerror else e
        print(f"plot_tc_study.py: cannot write {a.output}: {reason}", file=sys.stderr)
        return 2
    print(a.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
