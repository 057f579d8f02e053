#!/usr/bin/python3
"""Numbers for docs/validation.md from the shipped ensembles (paper claims, side by side).

    /usr/bin/python3 tools/validation_report.py DIR [--json OUT.json]

DIR holds duran1996-aspect-ratio.h5, engraved-strip.h5 and wall-roughness.h5 (as written by
`mpirun -n 2 fallens ensembles/NAME.yaml -o DIR/NAME.h5`), and, if the rest of the recipe in
docs/validation.md was run, paper.h5 (the paper scene, seed 1), seed1.h5 ... seed16.h5 (its
seeds 1-16) and norescale.h5 (seed 1 without the rescale at t = 0); blocks for files that are
absent are left out. Prints the measured figures as one JSON document, an entry per claim;
--json also writes it to a file, for tests and the docs. A figure of no data (a median of no
cracks, when no run had one) is NaN. Exit status: 0 done, 2 a missing, unreadable or failed
ensemble file, a paper, seed or norescale file that is not a run file or whose run did not end
ok, an unwritable --json, or bad usage.
"""
import argparse
import glob
import json
import math
import os
import re
import signal
import sys

try:
    import numpy as np

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import fallens_h5
except ImportError as e:
    print(f"validation_report.py: {e} (install python3-h5py, or run it with /usr/bin/python3)",
          file=sys.stderr)
    sys.exit(2)

ENSEMBLES = ("duran1996-aspect-ratio.h5", "engraved-strip.h5", "wall-roughness.h5")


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


def median(v):
    """The median of v; NaN (and no numpy warning) if v is empty."""
    return float(np.median(v)) if len(v) else math.nan


def percentiles(v, q):
    """np.percentile of v at each of q; NaNs if v is empty."""
    return [float(x) for x in np.percentile(v, q)] if len(v) else [math.nan] * len(q)


def fraction(mask):
    """The share of True in mask; NaN if it is empty."""
    return float(np.mean(mask)) if len(mask) else math.nan


def scene_value(g, key):
    """A top-level number of the run's canonical scene (diameter, gravity)."""
    m = re.search(r"^\s*%s:\s*([-+0-9.eE]+)" % key, s(g["scene"][()]), re.M)
    if m is None:
        raise KeyError("%s: its scene has no %s" % (g.name, key))
    return float(m.group(1))


def cracks(g):
    if "cracks" not in g:
        return []
    c = g["cracks"]
    return [dict(t_open=float(t), h=float(h), mass=float(m), stable=bool(st), t_close=float(tc),
                 predicted=bool(pr), lasting=bool(la))
            for t, h, m, st, tc, pr, la in zip(c["t_open"][()], c["relative_height"][()], c["mass_below"][()],
                                               c["stable"][()], c["t_close"][()], c["predicted_stable"][()],
                                               c["lasting"][()])]


def placed(cs):
    """The cracks with a relative height. One without (NaN: a file that does not hold it) is
    neither below nor above h0/2, so it is left out of every fraction and median rather than
    counted in a denominator it can never be in the numerator of."""
    return [c for c in cs if math.isfinite(c["h"])]


def crack_widths(g):
    """Width series of each crack, in d, sampled at every crack analysis (1 ms)."""
    if "cracks" not in g:
        return []
    c = g["cracks"]
    start, w = c["series_start"][()], c["series_width"][()] / scene_value(g, "diameter")
    return [w[start[i]:start[i + 1]] for i in range(len(start) - 1)]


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


def binomial_z(k, n):
    """Standard errors of k successes out of n above an even split."""
    return (k - 0.5 * n) / math.sqrt(0.25 * n) if n else math.nan


def z_diff(a, b):
    """(mean, se, n) a over b in combined standard errors."""
    se = math.hypot(a[1], b[1])
    return (a[0] - b[0]) / se if se > 0 else math.nan


def crack_shape(groups):
    """What a crack is: mean width per crack (median, 10-90 %) and lifetimes of the closed ones."""
    mean_w, largest, life, still_open = [], [], [], 0
    for g in groups:
        for c, w in zip(cracks(g), crack_widths(g)):
            mean_w.append(float(w.mean()))
            largest.append(float(w.max()))
            if c["t_close"] < 0:
                still_open += 1
            else:
                life.append((c["t_close"] - c["t_open"]) * 1e3)
    life, eps = np.array(life), 1e-9
    return dict(cracks=len(mean_w), open_at_end=still_open, closed=len(life),
                width_median_d=median(mean_w),
                width_10_90_d=percentiles(mean_w, [10, 90]),
                largest_sample_d=max(largest, default=math.nan),
                cracks_with_sample_over_1d=sum(x > 1 for x in largest),
                lifetime_median_ms=median(life),
                lifetime_quartiles_ms=percentiles(life, [25, 75]),
                close_within_3ms=fraction(life <= 3 + eps),
                last_5ms_or_more=fraction(life >= 5 - eps))


def wide_cracks(groups, width_d=1.0, analyses=2):
    """Cracks wider than width_d at `analyses` consecutive analyses: how many, in how many runs,
    and the earliest opening time."""
    found = []
    for k, g in enumerate(groups):
        for c, w in zip(cracks(g), crack_widths(g)):
            wide = np.convolve(w > width_d, np.ones(analyses, int), "valid")
            if len(wide) and wide.max() >= analyses:
                found.append((k, c["t_open"]))
    return dict(cracks=len(found), runs=len({k for k, _ in found}),
                earliest_t_open=min((t for _, t in found), default=math.nan))


def gamma_cm(g, t, dt=1e-3):
    """The whole pile's Gamma over [t - dt, t], from the centre-of-mass velocity top/v_cm."""
    tt, v = g["top/t"][()], g["top/v_cm"][()]
    return -(np.interp(t, tt, v) - np.interp(t - dt, tt, v)) / (dt * scene_value(g, "gravity"))


def product_law(groups):
    """Eq. 9 at each analysis time with >= 2 blocks: prod Gamma_i over the run's fitted Gamma0,
    and over the whole pile's own Gamma on the same 1 ms interval."""
    times, to_fit, cm_to_fit, to_cm, fit_ends = [], [], [], [], []
    for g in groups:
        if "blocks" not in g:
            continue
        sel = np.sum(np.isfinite(g["blocks/gamma"][()]), axis=1) >= 2
        if not sel.any():
            continue
        g0 = float(g.attrs["fall_gamma"])
        fit_ends.append(float(g.attrs["fall_t_fit_end"]))
        for t, p in zip(g["blocks/t"][()][sel], g["blocks/product"][()][sel]):
            gc = gamma_cm(g, t)
            times.append(t)
            to_fit.append(p / g0)
            cm_to_fit.append(gc / g0)
            to_cm.append(p / gc)
    if not times:
        return dict(samples=0)
    return dict(samples=len(times), t_median=float(np.median(times)), t_range=[min(times), max(times)],
                t_10_90=[float(x) for x in np.percentile(times, [10, 90])],
                fit_end_median=float(np.median(fit_ends)), ratio=mean_se(to_fit),
                gamma_cm_over_gamma0=mean_se(cm_to_fit), ratio_to_gamma_cm=mean_se(to_cm))


def claim_aspect(f):
    """1. Gamma0 against S0 and K mu_w, per point and from the ensemble's fit."""
    rows = []
    for p, gs in sorted(points(f).items()):
        S0 = mean_se([g.attrs["fall_S0"] for g in gs])[0]
        gm, gse, n = mean_se([g.attrs["fall_gamma"] for g in gs])
        rows.append(dict(label=labels(f)[p], S0=S0, gamma=gm, gamma_se=gse, runs=n,
                         K_mu_w=mean_se([g.attrs["fall_K_mu_w"] for g in gs])))
    summ = f["summary"].attrs
    k_lo, k_hi = rows[0]["K_mu_w"], rows[-1]["K_mu_w"]
    return dict(points=rows, K_mu_w=float(summ["aspect_fit_K_mu_w"]),
                K_mu_w_se=float(summ["aspect_fit_K_mu_w_stderr"]), valid=int(summ["aspect_fit_valid"]),
                K_rise_first_to_last=k_hi[0] / k_lo[0] - 1, K_rise_se=z_diff(k_hi, k_lo))


def claim_cracks(f):
    """2. Where the first crack opens, whether cracks rise, the h_d < h0/2 criterion, and what a
    crack is (widths, lifetimes, wide ones)."""
    gs = list(runs(f))
    all_c = [c for g in gs for c in cracks(g)]
    firsts = [c for c in (first_crack(g) for g in gs) if c]
    stable = [c for c in all_c if c["stable"]]
    # Fractions and medians over the cracks with a height (placed) only; without_height says
    # how many were left out (0 in files fallens 0.2 and later write).
    with_h, firsts_h, stable_h = placed(all_c), placed(firsts), placed(stable)
    masses = [c["mass"] for c in all_c if math.isfinite(c["mass"])]   # NaN in fallens 0.2 files
    order = [(c["t_open"], c["h"]) for c in with_h]
    below = sum(c["h"] < 0.5 for c in firsts_h)
    return dict(runs=len(gs), cracks=len(all_c), without_height=len(all_c) - len(with_h),
                runs_with_crack=len(firsts),
                first_below_half=(below / len(firsts_h)) if firsts_h else math.nan,
                first_below_half_count=below, first_below_half_z=binomial_z(below, len(firsts_h)),
                first_height_mean=mean_se([c["h"] for c in firsts]),
                stable=len(stable),
                stable_below_half=(sum(c["h"] < 0.5 for c in stable_h) / len(stable_h)) if stable_h else math.nan,
                predicted_stable=sum(c["predicted"] for c in all_c),
                below_half=sum(c["h"] < 0.5 for c in with_h),
                median_height=float(np.median([c["h"] for c in with_h])) if with_h else math.nan,
                median_mass_below=float(np.median(masses)) if masses else math.nan,
                corr_t_open_height=float(np.corrcoef(np.array(order).T)[0, 1]) if len(order) > 2 else math.nan,
                shape=crack_shape(gs), wide=wide_cracks(gs))


def point_near_S0(f, S0=3.5):
    pts = points(f)
    return min(pts, key=lambda p: abs(mean_se([g.attrs["fall_S0"] for g in pts[p]])[0] - S0))


def claim_pressure(f):
    """6. Wall pressure in the lower part (Fig. 5) and its spectrum, at the paper's S0 = 3.5."""
    p35 = point_near_S0(f)
    gs = points(f)[p35]
    sp = f["summary/points/%04d" % p35].attrs
    return dict(point=labels(f)[p35], ratio_04_02=mean_se([lower_pressure_ratio(g) for g in gs]),
                ratio_08_04=mean_se([lower_pressure_ratio(g, 0.08, 0.04) for g in gs]),
                psd_alpha=float(sp["psd_alpha"]), psd_alpha_se=float(sp["psd_alpha_stderr"]),
                # the jackknife over runs; absent (NaN) in files written before it was added
                psd_alpha_jackknife_se=float(sp.get("psd_alpha_jackknife_stderr", math.nan)),
                psd_alpha_valid=int(sp["psd_alpha_valid"]))


def claim_roughness(f):
    """3 & 5. mu_w sweep and random heterogeneity: crack counts per run, random points pooled."""
    rows, pooled, uniform = [], [], None
    for p, gs in sorted(points(f).items()):
        n = [len(cracks(g)) for g in gs]
        rows.append(dict(label=labels(f)[p], runs=len(gs), cracks_per_run=mean_se(n),
                         gamma=mean_se([g.attrs["fall_gamma"] for g in gs]),
                         stable=sum(c["stable"] for g in gs for c in cracks(g))))
        if "random" in labels(f)[p]:
            pooled += n
        elif labels(f)[p].startswith("contacts.mu_w=1.0"):
            uniform = rows[-1]["cracks_per_run"]
    if uniform is None:  # the shipped ensemble has a uniform mu_w = 1.0 point; another may not
        uniform = (math.nan, math.nan, 0)
    for r in rows:
        if "random" in r["label"]:
            r["rise_se"] = z_diff(r["cracks_per_run"], uniform)
    both = mean_se(pooled)
    return dict(points=rows, random_pooled=both, random_pooled_rise_se=z_diff(both, uniform))


def fall_at_first_crack(gs):
    """How far the centre of mass and the pile's bottom have fallen (in h0) when the first crack
    opens: a strip fixed on the wall meets a different part of the pile over time."""
    t1, cm, bottom = [], [], []
    for g in gs:
        c = first_crack(g)
        if not c:
            continue
        tt, h0 = g["top/t"][()], float(g.attrs["fall_h0"])
        hc, hb = g["top/h_cm"][()], g["top/h_bottom"][()]
        t1.append(c["t_open"])
        cm.append((hc[0] - np.interp(c["t_open"], tt, hc)) / h0)
        bottom.append((hb[0] - np.interp(c["t_open"], tt, hb)) / h0)
    return dict(t_first_median=median(t1), cm_fall_h0=mean_se(cm), bottom_fall_h0=mean_se(bottom))


def claim_strip(f):
    """4. Engraved strip: first-crack height against the strip, and its shift from the first
    point (uniform walls) in combined standard errors."""
    rows = []
    for p, gs in sorted(points(f).items()):
        fc = [c for c in (first_crack(g) for g in gs) if c]
        rows.append(dict(label=labels(f)[p], runs=len(gs), runs_with_crack=len(fc),
                         first_height=mean_se([c["h"] for c in fc]),
                         cracks_per_run=mean_se([len(cracks(g)) for g in gs]), lasting=lasting_cracks(gs),
                         stable=sum(c["stable"] for g in gs for c in cracks(g))))
    for r in rows[1:]:
        r["shift_from_first_point"] = r["first_height"][0] - rows[0]["first_height"][0]
        r["shift_se"] = z_diff(r["first_height"], rows[0]["first_height"])
    return dict(points=rows, fall=fall_at_first_crack(list(runs(f))))


def lasting_cracks(groups):
    """2. Cracks open 0.4 sqrt(d/g) or more (cracks/lasting): how many, and how many below h0/2."""
    all_c = [c for g in groups for c in cracks(g)]
    lasting = [c for c in all_c if c["lasting"]]
    lasting_h = placed(lasting)   # below_half is out of these; without_height the rest
    below = sum(c["h"] < 0.5 for c in lasting_h)
    return dict(cracks=len(all_c), lasting=len(lasting), without_height=len(lasting) - len(lasting_h),
                below_half=below, below_half_z=binomial_z(below, len(lasting_h)) if lasting_h else math.nan,
                heights=sorted(round(c["h"], 3) for c in lasting_h))


def grown_cracks(files):
    """5. Cracks that grow (stable), over all ensembles: where and at which point."""
    total, grown = 0, []
    for name, f in files.items():
        lab = labels(f)
        for g in runs(f):
            for c in cracks(g):
                total += 1
                if c["stable"]:
                    grown.append(dict(ensemble=name, point=lab[int(g.attrs["point"])], h=c["h"]))
    return dict(cracks=total, grown=grown)


def fig6(g):
    """Fig. 6: the centre of mass against its fit, and the top against h_top(0) - Gamma g t^2/2."""
    t, ht, hc, v = (g["top/" + k][()] for k in ("t", "h_top", "h_cm", "v_cm"))
    G, grav, t_fit = float(g.attrs["fall_gamma"]), scene_value(g, "gravity"), float(g.attrs["fall_t_fit_end"])
    fit = hc[0] + v[0] * t - 0.5 * G * grav * t ** 2
    above = ht - (ht[0] - 0.5 * G * grav * t ** 2)
    below = np.nonzero(above <= 0)[0]
    mm = 1e3
    return dict(cm_off_fit_max_mm=float(np.max(abs(hc - fit)) * mm),
                top_above_curve_at_fit_end_mm=float(np.interp(t_fit, t, above) * mm),
                top_above_curve_from=float(t[below[-1] + 1]) if len(below) and below[-1] + 1 < len(t) else math.nan,
                top_minus_cm_mm={"%.3f" % x: float(np.interp(x, t, ht - hc) * mm) for x in (0.04, t_fit)})


def paper_run(path):
    """The paper's scene, seed 1: counters, the fit, its cracks, Fig. 5 and 6 numbers, Eq. 9."""
    with fallens_h5.open_file(path) as f:
        g = f["run"]
        a = g.attrs
        cs = cracks(g)
        ending = [c for c in cs if abs(c["t_open"] - a["fall_t_fit_end"]) < 1e-9 and c["t_close"] >= 0]
        res = g["blocks/product_residual"][()]
        res = res[np.sum(np.isfinite(g["blocks/gamma"][()]), axis=1) >= 2]
        return dict(status=s(a["status"]),
                    collisions=int(a["pair_collisions"] + a["wall_collisions"] + a["piston_collisions"]),
                    wall_seconds=float(g["timing"].attrs["wall_seconds"]),
                    energy_residual=float(a["energy_residual"]), max_overlap_d=float(a["max_overlap"]),
                    tc_fraction=float(a["tc_fraction"]), v_rms_t0=float(a["v_rms_t0"]), S0=float(a["fall_S0"]),
                    gamma=float(a["fall_gamma"]), gamma_se=float(a["fall_gamma_stderr"]),
                    t_fit_end=float(a["fall_t_fit_end"]),
                    fit_ending_crack_ms=[(c["t_close"] - c["t_open"]) * 1e3 for c in ending],
                    K_mu_w=float(a["fall_K_mu_w"]), K_mu_w_se=float(a["fall_K_mu_w_stderr"]),
                    cracks=[[c["t_open"], c["h"], c["t_close"]] for c in cs],
                    criterion_agrees=sum(c["predicted"] == c["stable"] for c in cs),
                    pressure_04_02=lower_pressure_ratio(g), pressure_08_04=lower_pressure_ratio(g, 0.08, 0.04),
                    product_residual=[float(np.nanmean(res)) if len(res) else math.nan, len(res)],
                    fig6=fig6(g))


def seed_runs(paths):
    """The paper scene over seeds 1-16: Gamma, crack counts, what a crack is, Eq. 9."""
    files = [fallens_h5.open_file(p) for p in paths]
    try:
        gs = [f["run"] for f in files]
        gam = [float(g.attrs["fall_gamma"]) for g in gs]
        t_end = [float(g.attrs["end_time"]) for g in gs]
        return dict(runs=len(gs), gamma=mean_se(gam), gamma_range=[min(gam), max(gam)],
                    cracks_per_run=mean_se([len(cracks(g)) for g in gs]), lasting=lasting_cracks(gs),
                    whole_fall_fits=sum(float(g.attrs["fall_t_fit_end"]) >= te - 1e-9 for g, te in zip(gs, t_end)),
                    shape=crack_shape(gs), wide=wide_cracks(gs), product_law=product_law(gs))
    finally:
        for f in files:
            f.close()


def refuse_run_file(path):
    """Why the single-run file path (paper, seed, norescale) cannot be read, or None."""
    try:
        with fallens_h5.open_file(path) as f:
            if fallens_h5.kind(f) != "run":
                return "%s is not a fallens run file (/run)" % path
            a = f["run"].attrs
            status = s(a.get("status", "no status"))
            if status != "ok":
                message = s(a.get("message", "")).strip()
                why = status + (": " + message if message else "")
                return "%s: the run did not end ok: %s" % (path, why.splitlines()[0])
    except OSError as e:
        return "cannot read %s: %s" % (path, e)
    return None


def seed_files(d):
    """seed1.h5, seed2.h5 ... of d, in seed order."""
    return sorted(glob.glob(os.path.join(d, "seed[0-9]*.h5")),
                  key=lambda p: int(re.sub(r"\D", "", os.path.basename(p))))


def run_files(d):
    """The single-run files of d that are there: paper.h5, the seeds, norescale.h5."""
    return [p for p in [os.path.join(d, "paper.h5"), *seed_files(d), os.path.join(d, "norescale.h5")]
            if os.path.isfile(p)]


def report(d):
    R = {}
    files = {n[:-3]: fallens_h5.open_file(os.path.join(d, n)) for n in ENSEMBLES}
    try:
        f = files["duran1996-aspect-ratio"]
        R["aspect"] = claim_aspect(f)
        R["cracks"] = claim_cracks(f)
        R["pressure"] = claim_pressure(f)
        R["product_law"] = product_law(list(runs(f)))
        R["roughness"] = claim_roughness(files["wall-roughness"])
        R["strip"] = claim_strip(files["engraved-strip"])
        R["grown"] = grown_cracks(files)
        R["lasting"] = {name: lasting_cracks(list(runs(f))) for name, f in files.items()}
    finally:
        for f in files.values():
            f.close()
    if os.path.isfile(os.path.join(d, "paper.h5")):
        R["paper"] = paper_run(os.path.join(d, "paper.h5"))
    seeds = seed_files(d)
    if seeds:
        R["seeds"] = seed_runs(seeds)
    if os.path.isfile(os.path.join(d, "norescale.h5")):
        with fallens_h5.open_file(os.path.join(d, "norescale.h5")) as f:
            R["norescale"] = dict(v_rms_t0=float(f["run"].attrs["v_rms_t0"]))
    return R


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--json")
    a = ap.parse_args()
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)   # `| head` ends it quietly, as any Unix tool
    if not os.path.isdir(a.dir):
        return fail("%s is not a directory" % a.dir if os.path.exists(a.dir)
                    else "%s: no such directory" % a.dir)
    missing = [n for n in ENSEMBLES if not os.path.isfile(os.path.join(a.dir, n))]
    if missing:
        return fail("%s lacks %s (run the recipe in docs/validation.md first)"
                    % (a.dir, ", ".join(missing)))
    for n in ENSEMBLES:
        path = os.path.join(a.dir, n)
        try:
            with fallens_h5.open_file(path) as f:
                if fallens_h5.kind(f) != "ensemble" or "summary" not in f:
                    return fail("%s is not a fallens ensemble file with a /summary" % path)
                if not any(True for _ in runs(f)):
                    return fail("%s has no run that ended ok" % path)
        except OSError as e:
            return fail("cannot read %s: %s" % (path, e))
    for path in run_files(a.dir):
        why = refuse_run_file(path)
        if why:
            return fail(why)
    try:
        R = report(a.dir)
    except (OSError, KeyError) as e:   # a file of another ensemble, without the measurements
        return fail("cannot read the files in %s: %s" % (a.dir, fallens_h5.error_text(e)))
    text = json.dumps(R, indent=1, default=float)
    if a.json:                         # via a temporary name: no half-written file
        tmp = "%s.partial-%d" % (a.json, os.getpid())
        try:
            with open(tmp, "w") as out:
                out.write(text)
            os.replace(tmp, a.json)
        except OSError as e:
            if os.path.exists(tmp):
                os.remove(tmp)
            return fail("cannot write %s: %s" % (a.json, e.strerror or e))
    print(text)
    return 0


def fail(message):
    print("validation_report.py: " + message, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
