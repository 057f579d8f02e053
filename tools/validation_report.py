#!/usr/bin/python3
"""Numbers for docs/validation.md from the shipped ensembles (paper claims, side by side).

    /usr/bin/python3 tools/validation_report.py DIR [--json OUT.json]

DIR holds duran1996-aspect-ratio.h5, engraved-strip.h5 and wall-roughness.h5 (as written by
`mpirun -n 2 fallens ensembles/NAME.yaml -o DIR/NAME.h5`). Prints one block per claim with the
measured figures; --json also writes them for tests and the docs.
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np


def s(v):
    return v.decode() if isinstance(v, bytes) else v


def runs(f):
    for name in sorted(f["runs"]):
        g = f["runs"][name]
        if s(g.attrs["status"]) == "ok":
            yield g


def points(f):
    out = {}
    for g in runs(f):
        out.setdefault(int(g.attrs["point"]), []).append(g)
    return out


def labels(f):
    return [line for line in s(f["ensemble/point_labels"][()]).split("\n") if line != ""]


def mean_se(v):
    v = np.asarray([x for x in v if np.isfinite(x)], float)
    if len(v) == 0:
        return math.nan, math.nan, 0
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan, len(v)


def cracks(g):
    if "cracks" not in g:
        return []
    c = g["cracks"]
    return [dict(t_open=float(t), h=float(h), stable=bool(st), t_close=float(tc))
            for t, h, st, tc in zip(c["t_open"][()], c["relative_height"][()], c["stable"][()], c["t_close"][()])]


def first_crack(g):
    cs = cracks(g)
    return min(cs, key=lambda c: c["t_open"]) if cs else None


def lower_pressure_ratio(g, t_hi=0.04, t_lo=0.02):
    """Mean pressure of both walls over the segments in the lower third of the initial pile, at
    the window ending t_hi over the one ending t_lo (the paper's Fig. 5: about 10x)."""
    p = g["pressure"]
    times = p["profile_times"][()]
    bottoms = p["segment_bottoms"][()]
    h0 = float(g.attrs["fall_h0"])
    lower = (bottoms >= 0) & (bottoms < h0 / 3)
    prof = 0.5 * (p["left_profile"][()] + p["right_profile"][()])
    i_hi, i_lo = int(np.argmin(abs(times - t_hi))), int(np.argmin(abs(times - t_lo)))
    lo = prof[i_lo, lower].mean()
    return float(prof[i_hi, lower].mean() / lo) if lo > 0 else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--json")
    a = ap.parse_args()
    missing = [n for n in ("duran1996-aspect-ratio.h5", "engraved-strip.h5", "wall-roughness.h5")
               if not os.path.isfile(os.path.join(a.dir, n))]
    if missing:
        sys.exit("validation_report.py: %s lacks %s (run the recipe in docs/validation.md first)"
                 % (a.dir, ", ".join(missing)))
    R = {}
    # 1. Gamma0 against S0 and K mu_w.
    with h5py.File(os.path.join(a.dir, "duran1996-aspect-ratio.h5"), "r") as f:
        rows = []
        for p, gs in sorted(points(f).items()):
            S0 = mean_se([g.attrs["fall_S0"] for g in gs])[0]
            gm, gse, n = mean_se([g.attrs["fall_gamma"] for g in gs])
            rows.append(dict(label=labels(f)[p], S0=S0, gamma=gm, gamma_se=gse, runs=n))
        summ = f["summary"].attrs
        R["aspect"] = dict(points=rows, K_mu_w=float(summ["aspect_fit_K_mu_w"]),
                           K_mu_w_se=float(summ["aspect_fit_K_mu_w_stderr"]), valid=int(summ["aspect_fit_valid"]))
        # 2. cracks: where the first one opens, whether they rise, stable ones below h0/2.
        all_c = [c for g in runs(f) for c in cracks(g)]
        firsts = [first_crack(g) for g in runs(f)]
        firsts = [c for c in firsts if c]
        stable = [c for c in all_c if c["stable"]]
        order = [(c["t_open"], c["h"]) for c in all_c]
        rise = float(np.corrcoef(np.array(order).T)[0, 1]) if len(order) > 2 else math.nan
        R["cracks"] = dict(runs=sum(1 for _ in runs(f)), cracks=len(all_c),
                           runs_with_crack=len(firsts),
                           first_below_half=(sum(c["h"] < 0.5 for c in firsts) / len(firsts)) if firsts else math.nan,
                           first_height_mean=mean_se([c["h"] for c in firsts]),
                           stable=len(stable),
                           stable_below_half=(sum(c["h"] < 0.5 for c in stable) / len(stable)) if stable else math.nan,
                           corr_t_open_height=rise)
        # 6. wall pressure in the lower part (Fig. 5), at the paper's S0 = 3.5 point.
        pts = points(f)
        p35 = min(pts, key=lambda p: abs(mean_se([g.attrs["fall_S0"] for g in pts[p]])[0] - 3.5))
        ratios = [lower_pressure_ratio(g) for g in pts[p35]]
        later = [lower_pressure_ratio(g, 0.08, 0.04) for g in pts[p35]]
        sp = f["summary/points/%04d" % p35].attrs
        R["pressure"] = dict(point=labels(f)[p35], ratio_04_02=mean_se(ratios), ratio_08_04=mean_se(later),
                             psd_alpha=float(sp["psd_alpha"]), psd_alpha_se=float(sp["psd_alpha_stderr"]),
                             psd_alpha_valid=int(sp["psd_alpha_valid"]))
        # 7. product law on measured blocks: prod Gamma_i over Gamma_0 of the same run.
        prod = []
        for g in runs(f):
            if "blocks" not in g:
                continue
            gam = g["blocks/gamma"][()]
            nblocks = np.sum(np.isfinite(gam), axis=1)
            sel = nblocks >= 2
            if sel.any():
                prod.extend(list(g["blocks/product"][()][sel] / float(g.attrs["fall_gamma"])))
        R["product_law"] = dict(samples=len(prod), ratio=mean_se(prod))
    # 3 & 5. mu_w sweep and random heterogeneity: crack counts per run.
    with h5py.File(os.path.join(a.dir, "wall-roughness.h5"), "r") as f:
        rows = []
        for p, gs in sorted(points(f).items()):
            n = [len(cracks(g)) for g in gs]
            rows.append(dict(label=labels(f)[p], runs=len(gs), cracks_per_run=mean_se(n),
                             gamma=mean_se([g.attrs["fall_gamma"] for g in gs])))
        R["roughness"] = rows
    # 4. engraved strip: first-crack height against the strip.
    with h5py.File(os.path.join(a.dir, "engraved-strip.h5"), "r") as f:
        rows = []
        for p, gs in sorted(points(f).items()):
            fc = [first_crack(g) for g in gs]
            fc = [c for c in fc if c]
            rows.append(dict(label=labels(f)[p], runs=len(gs), runs_with_crack=len(fc),
                             first_height=mean_se([c["h"] for c in fc]),
                             cracks_per_run=mean_se([len(cracks(g)) for g in gs])))
        R["strip"] = rows
    print(json.dumps(R, indent=1, default=float))
    if a.json:
        with open(a.json, "w") as out:
            json.dump(R, out, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
