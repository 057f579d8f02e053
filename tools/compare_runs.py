#!/usr/bin/env python3
"""Compare the per-run data of two fallens HDF5 files.

    tools/compare_runs.py A.h5 B.h5

Compares every group, dataset and attribute under /runs/* of two ensemble files (both must
hold the same set of run groups), or under /run of two `fallens run` files, skipping anything
inside a subgroup named `timing` (wall_seconds, cpu_seconds: they differ from run to run).
/summary, /h5md and root attributes are not per-run data and are not compared (a run file's
/particles and /observables are links to its /run). Numbers and strings must be exactly equal; NaN equals
NaN. Each difference is printed as `RUN  OBJECT  REASON`.

Exit status: 0 identical (prints `identical: K runs`), 1 differences, 2 unreadable file, not
a fallens file, a run file against an ensemble file, or bad usage. Needs h5py (Debian: python3-h5py, which belongs to /usr/bin/python3).
"""
import argparse
import signal
import sys

import os

try:
    import h5py
    import numpy as np

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import fallens_h5
except ImportError as e:
    print(f"compare_runs.py: {e} (install python3-h5py, or run it with /usr/bin/python3)",
          file=sys.stderr)
    sys.exit(2)

SKIP = "timing"


def as_str(v):
    return v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)


def first_diff(a, b):
    """Reason why two values (datasets' contents or attributes) differ, or None."""
    if isinstance(a, h5py.Empty) or isinstance(b, h5py.Empty):
        return None if (isinstance(a, h5py.Empty) and isinstance(b, h5py.Empty)
                        and a.dtype == b.dtype) else "empty vs non-empty"
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return f"shape {a.shape} != {b.shape}"
    ka, kb = a.dtype.kind, b.dtype.kind
    text = set("SUO")
    if ka in text or kb in text:                 # strings (fixed or variable length), vlen data
        if not (ka in text and kb in text):
            return f"dtype {a.dtype} != {b.dtype}"
        return first_diff_elements(a, b, values_equal)
    if a.dtype.names or b.dtype.names:           # compound: field by field
        if a.dtype.names != b.dtype.names:
            return f"fields {a.dtype.names} != {b.dtype.names}"
        for name in a.dtype.names:
            r = first_diff(a[name], b[name])
            if r:
                return f"field {name}: {r}"
        return None
    if a.dtype.newbyteorder("=") != b.dtype.newbyteorder("="):
        return f"dtype {a.dtype} != {b.dtype}"
    equal = a == b
    if ka in "fc":
        equal |= np.isnan(a) & np.isnan(b)
    equal = np.asarray(equal)
    if equal.all():
        return None
    if not equal.ndim:
        return f"{a[()]!r} != {b[()]!r}"
    bad = np.argwhere(~equal)
    where = tuple(int(i) for i in bad[0])
    return (f"{len(bad)} of {a.size} values differ, first at {list(where)}: "
            f"{a[where]!r} != {b[where]!r}")


def values_equal(x, y):
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):   # vlen sequences
        return first_diff(x, y) is None
    if isinstance(x, (bytes, str)) or isinstance(y, (bytes, str)):
        return as_str(x) == as_str(y)
    return x == y or (x != x and y != y)


def first_diff_elements(a, b, eq):
    fa, fb = a.reshape(-1), b.reshape(-1)
    bad = [i for i in range(fa.size) if not eq(fa[i], fb[i])]
    if not bad:
        return None
    i = bad[0]
    if not a.ndim:
        return f"{as_str(fa[i])!r} != {as_str(fb[i])!r}"
    where = [int(j) for j in np.unravel_index(i, a.shape)]
    return (f"{len(bad)} of {a.size} values differ, first at {where}: "
            f"{as_str(fa[i])!r} != {as_str(fb[i])!r}")


def objects(group):
    """{relative path: h5py object or link} for everything below group, minus timing/."""
    found = {}

    def walk(g, prefix):
        for name in g:
            link = g.get(name, getlink=True)
            path = prefix + name
            if name == SKIP and g.get(name, getclass=True) is h5py.Group:
                continue                                  # timing/ and all below it
            if isinstance(link, (h5py.SoftLink, h5py.ExternalLink)):
                found[path] = link
                continue
            obj = g[name]
            found[path] = obj
            if isinstance(obj, h5py.Group):
                walk(obj, path + "/")

    walk(group, "")
    return found


def kind(obj):
    if isinstance(obj, h5py.Group):
        return "group"
    if isinstance(obj, h5py.Dataset):
        return "dataset"
    if isinstance(obj, h5py.SoftLink):
        return f"soft link -> {obj.path}"
    if isinstance(obj, h5py.ExternalLink):
        return f"external link -> {obj.filename}:{obj.path}"
    return type(obj).__name__


def compare_attrs(a, b, report):
    for name in sorted(set(a.attrs) | set(b.attrs)):
        if name not in b.attrs or name not in a.attrs:
            report(f"@{name}", "attribute only in " + ("A" if name in a.attrs else "B"))
            continue
        r = first_diff(a.attrs[name], b.attrs[name])
        if r:
            report(f"@{name}", f"attribute {r}")


def compare_run(ra, rb, report):
    compare_attrs(ra, rb, lambda obj, why: report("", obj, why))
    oa, ob = objects(ra), objects(rb)
    for path in sorted(set(oa) | set(ob)):
        if path not in ob or path not in oa:
            report(path, "", f"{kind(oa[path] if path in oa else ob[path])} only in "
                   + ("A" if path in oa else "B"))
            continue
        a, b = oa[path], ob[path]
        if kind(a) != kind(b):
            report(path, "", f"{kind(a)} != {kind(b)}")
            continue
        if isinstance(a, h5py.Dataset):
            r = first_diff(a[()], b[()])
            if r:
                report(path, "", r)
        if isinstance(a, (h5py.Group, h5py.Dataset)):
            compare_attrs(a, b, lambda obj, why, p=path: report(p, obj, why))


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", metavar="A.h5")
    p.add_argument("b", metavar="B.h5")
    args = p.parse_args()
    # `| head` ends it quietly, as any Unix tool, instead of a BrokenPipeError blamed on A and B.
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)

    files = []
    for path in (args.a, args.b):
        try:
            files.append(fallens_h5.open_file(path))
        except OSError as e:
            print(f"compare_runs.py: cannot read {path}: {e}", file=sys.stderr)
            return 2
        if fallens_h5.kind(files[-1]) is None:
            print(f"compare_runs.py: {path} is not a fallens file: it has neither /runs (an "
                  f"ensemble file) nor /run (a run file)", file=sys.stderr)
            return 2
    kinds = [fallens_h5.kind(f) for f in files]
    if kinds[0] != kinds[1]:
        print(f"compare_runs.py: {args.a} is {KIND_NAMES[kinds[0]]} and {args.b} "
              f"{KIND_NAMES[kinds[1]]}: compare two files of one kind", file=sys.stderr)
        return 2
    try:
        return compare(*files)
    except (OSError, RuntimeError, KeyError) as e:        # damaged objects inside a file
        print(f"compare_runs.py: cannot read {args.a} / {args.b}: {e}", file=sys.stderr)
        return 2


RUN_FILE = "run"   # the one run of a `fallens run` file, at /run
KIND_NAMES = {"run": "a run file (/run)", "ensemble": "an ensemble file (/runs)"}


def run_groups(f):
    """{name: object} of the runs in a file: /runs/* of an ensemble file, /run of a run file."""
    g = f.get("runs")
    if isinstance(g, h5py.Group):
        return {name: g[name] for name in g}
    if "run" in f:
        return {RUN_FILE: f["run"]}
    return None


def compare(fa, fb):
    ndiff = 0

    def report(run, path, obj, why):
        nonlocal ndiff
        ndiff += 1
        where = (("/run" if run == RUN_FILE else "/runs/" + run) + ("/" + path if path else "")
                 + (obj if obj else ""))
        print(f"{run or '-'}  {where}  {why}")

    runs = []
    for f, name in ((fa, "A"), (fb, "B")):
        runs.append(run_groups(f))
        if runs[-1] is None:
            report("", "", "", f"{name} ({f.filename}) has neither a /runs nor a /run group")
            runs[-1] = {}
    for run in sorted(set(runs[0]) | set(runs[1])):
        if run not in runs[0] or run not in runs[1]:
            report(run, "", "", "run only in " + ("A" if run in runs[0] else "B"))
            continue
        ra, rb = runs[0][run], runs[1][run]
        if not (isinstance(ra, h5py.Group) and isinstance(rb, h5py.Group)):
            report(run, "", "", f"{kind(ra)} != {kind(rb)}" if kind(ra) != kind(rb)
                   else "not a group")
            continue
        compare_run(ra, rb, lambda path, obj, why, r=run: report(r, path, obj, why))

    if ndiff:
        print(f"different: {ndiff} difference(s) (A = {fa.filename}, B = {fb.filename})")
        return 1
    print(f"identical: {len(runs[0])} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
