#!/usr/bin/python3
"""Draw the ensemble statistics of a fallens ensemble file (its /summary group).

    tools/plot_ensemble.py ENSEMBLE.h5 [-o OUTDIR]

Writes to OUTDIR (default: the directory of ENSEMBLE.h5), each only if the summary holds its
data:
  ensemble_cracks.png         height / h0 of the first crack of each run, of every stable crack
                              and of every lasting one (open >= 0.4 sqrt(d/g)), as densities,
                              one panel per point; h0/2 marked (paper III B)
  ensemble_psd.png            ensemble-mean Welch spectrum of the total wall pressure with its
                              standard-error band (none for a point with one spectrum, whose
                              error is NaN) and the fitted power law f^-alpha (log-log); the
                              legend gives alpha +- its jackknife error over runs, or the fit's
                              error, marked (fit), where there is none
  ensemble_gamma0_vs_S0.png   Gamma0 against the aspect ratio S0 per point, with the continuum
                              curve exp(-S0 K mu_w) of the aspect-ratio fit (paper Eq. 7);
                              points without a standard error (one run) drawn open
  ensemble_error_vs_cpu.png   standard error of Gamma against the CPU seconds spent, per point,
                              with a 1/sqrt(CPU) guide (log-log)
Prints the path of each figure written and why any was skipped.

Exit status: 0 done (also if figures were skipped), 2 unreadable file, not an ensemble file,
no /summary, unwritable OUTDIR, or bad usage. Needs h5py and matplotlib: run it with /usr/bin/python3 (Debian python3-h5py,
python3-matplotlib).
"""
import argparse
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")                      # files only, no display needed
    import matplotlib.pyplot as plt
    import numpy as np

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import fallens_h5
except ImportError as e:
    print(f"plot_ensemble.py: {e} (install python3-h5py and python3-matplotlib, or run it with "
          f"/usr/bin/python3)", file=sys.stderr)
    sys.exit(2)


def scalar(value):
    """An HDF5 attribute as a plain python value (str for either string flavour)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_summary(path):
    """(summary attributes, list of point dicts) of the file's /summary, points in id order."""
    with fallens_h5.open_file(path) as f:
        if fallens_h5.kind(f) == "run":
            raise fallens_h5.WrongFile(f"{path} is a run file (/run), not an ensemble file "
                                       f"(/runs): draw it with tools/plot_run.py")
        if fallens_h5.kind(f) != "ensemble":
            raise fallens_h5.WrongFile(f"{path} is not a fallens ensemble file: it has no /runs "
                                       f"group")
        if "summary" not in f:
            raise fallens_h5.WrongFile(f"{path} has no /summary group (has the ensemble "
                                       f"finished?)")
        s = f["summary"]
        top = {k: scalar(v) for k, v in s.attrs.items()}
        # The aspect-ratio fit per group of points that differ in S0 alone (0.5.3 and later),
        # with the ids of the group's points (0.5.4 and later).
        top["aspect_groups"] = []
        for name in sorted(s.get("aspect_groups", {})):
            g = s["aspect_groups"][name]
            a = {k: scalar(v) for k, v in g.attrs.items()}
            a["point_ids"] = [int(i) for i in g["point_ids"][()]] if "point_ids" in g else []
            top["aspect_groups"].append(a)
        points = []
        for name in s.get("points", {}):
            g = s["points"][name]
            p = {k: scalar(v) for k, v in g.attrs.items()}
            p.update({k: np.asarray(g[k][()]) for k in g})
            points.append(p)
    points.sort(key=lambda p: p["point"])
    return top, points


def name_of(p):
    return p.get("label") or f"point {p['point']}"


def finite(x):
    return x is not None and math.isfinite(x)


def grid(n):
    cols = min(n, 4)
    return (n + cols - 1) // cols, cols


def fig_cracks(points):
    rows, cols = grid(len(points))
    fig, axes = plt.subplots(rows, cols, squeeze=False, sharex=True,
                             figsize=(3.2 * cols, 2.6 * rows), layout="constrained")
    for ax in axes.flat[len(points):]:
        ax.set_visible(False)
    for ax, p in zip(axes.flat, points):
        edges = p["histogram_edges"]
        first, stable = p["first_crack_counts"], p["stable_crack_counts"]
        ax.stairs(p["first_crack_density"], edges, lw=1.4, label=f"first ({first.sum()})")
        ax.stairs(p["stable_crack_density"], edges, lw=1.4, ls="--",
                  label=f"stable ({stable.sum()})")
        lasting = p["lasting_crack_counts"]
        ax.stairs(p["lasting_crack_density"], edges, lw=1.4, ls="-.",
                  label=f"lasting ({lasting.sum()})")
        ax.axvline(0.5, color="0.5", lw=0.8, ls=":")
        frac = p["fraction_stable_below_half"]
        below = f", {frac:.0%} of stable below h0/2" if finite(frac) else ""
        ax.set_title(f"{name_of(p)}{below}", fontsize=8)
        ax.set_xlim(edges[0], edges[-1])
        ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("crack height / h0")
    for ax in axes[:, 0]:
        ax.set_ylabel("density")
    fig.suptitle("Crack positions")
    return fig


def fig_psd(points):
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for p in points:
        f, mean, err = p["psd_frequency"][1:], p["psd_mean"][1:], p["psd_stderr"][1:]  # no f = 0
        runs = p["psd_runs"]
        label = f"{name_of(p)} ({runs} run{'s' if runs != 1 else ''})"
        # One run's spectrum has no standard error (psd_stderr is NaN): no band, and the legend
        # says so rather than leaving a missing band to read as a tiny error.
        band = np.isfinite(err).any()
        if not band:
            label += ", no error band"
        if p["psd_alpha_valid"]:
            # The jackknife error over runs (seed-to-seed scatter and correlated bins in); the
            # fit's own, which is low, only where there is none (one run, or an older file).
            jack = p.get("psd_alpha_jackknife_stderr", math.nan)
            if finite(jack):
                label += f", alpha = {p['psd_alpha']:.2f} +- {jack:.2f} (jackknife)"
            else:
                label += f", alpha = {p['psd_alpha']:.2f} +- {p['psd_alpha_stderr']:.2f} (fit)"
        line, = ax.loglog(f, mean, lw=1.2, label=label)
        if band:
            # The band's lower edge is clipped: a log axis cannot show mean - err <= 0.
            ax.fill_between(f, np.maximum(mean - err, mean * 1e-3), mean + err,
                            color=line.get_color(), alpha=0.25, lw=0)
        if p["psd_alpha_valid"]:
            alpha = p["psd_alpha"]
            band = (f >= p["psd_fit_f_min"]) & (f <= p["psd_fit_f_max"]) & (mean > 0)
            # The fit gives the slope only; the intercept is the least-squares one for that slope.
            c = np.mean(np.log(mean[band]) + alpha * np.log(f[band]))
            ax.loglog(f[band], np.exp(c) * f[band] ** -alpha, color=line.get_color(), lw=2.0,
                      ls="--", alpha=0.7)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of the total wall force (N^2/Hz)")
    ax.legend(fontsize=8, title="dashed: fitted f^-alpha", title_fontsize=7)
    ax.set_title("Wall-pressure spectrum, ensemble mean +- standard error")
    return fig


def fig_gamma0(points, top):
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    S0 = np.array([p["S0_mean"] for p in points])
    g = np.array([p["gamma_mean"] for p in points])
    err = np.array([p["gamma_stderr"] if finite(p["gamma_stderr"]) else math.nan for p in points])
    has_err = np.isfinite(err) & (err > 0)
    # With a fit per group, each group's points take its line's colour, by the point ids the
    # group lists (a 0.5.3 file lists none: its points stay C0, its lines are coloured).
    colour_of = {i: f"C{k + 1}" for k, a in enumerate(top.get("aspect_groups", []))
                 for i in a.get("point_ids", [])}
    colours = np.array([colour_of.get(p["point"], "C0") for p in points])
    for c in dict.fromkeys(colours):
        sel = has_err & (colours == c)
        if sel.any():
            ax.errorbar(S0[sel], g[sel], yerr=err[sel], fmt="s", ms=5, capsize=3, color=c,
                        label="simulations" if c == "C0" else None)
    # A point without a standard error (one run) is open: a weighted fit leaves it out.
    if not has_err.all():
        weighted = top.get("aspect_fit_valid") and top.get("aspect_fit_weighted")
        ax.scatter(S0[~has_err], g[~has_err], marker="s", s=25, facecolors="none",
                   edgecolors=list(colours[~has_err]),
                   label="no standard error" + (": left out of the fit" if weighted else ""))
    for s, gg, p in zip(S0, g, points):
        ax.annotate(name_of(p), (s, gg), textcoords="offset points", xytext=(5, 5), fontsize=7)
    s_axis = np.linspace(0.0, 1.1 * np.nanmax(S0), 200) if np.isfinite(S0).any() else None
    if top.get("aspect_fit_valid") and s_axis is not None:
        k, kerr = top["aspect_fit_K_mu_w"], top["aspect_fit_K_mu_w_stderr"]
        # Files written before aspect_fit_weighted existed do not say: nor does the legend.
        how = {1: ", weighted", 0: ", equal weights"}.get(top.get("aspect_fit_weighted"), "")
        ax.plot(s_axis, np.exp(-s_axis * k), "k-", lw=1.0,
                label=f"exp(-S0 K mu_w), K mu_w = {k:.4f} +- {kerr:.4f}{how}")
    for i, a in enumerate(top.get("aspect_groups", [])):
        if a.get("valid") and s_axis is not None:
            ax.plot(s_axis, np.exp(-s_axis * a["K_mu_w"]), "-", lw=1.0, color=f"C{i + 1}",
                    label=f"{a['group']}: K mu_w = {a['K_mu_w']:.4f} +- {a['K_mu_w_stderr']:.4f}")
    ax.set_xlim(left=0.0)
    ax.set_xlabel("aspect ratio S0 = h0 / L")
    ax.set_ylabel("Gamma0 = acceleration / g")
    ax.legend(fontsize=8)
    ax.set_title("Compact-pile acceleration against aspect ratio (Eq. 7)")
    return fig


def fig_error_vs_cpu(points):
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for p in points:
        cpu, err = p["cumulative_cpu_seconds"], p["gamma_stderr_history"]
        ok = (cpu > 0) & (err > 0) & np.isfinite(err)
        line, = ax.loglog(cpu[ok], err[ok], "o-", ms=3, lw=1.0, label=name_of(p))
        # Independent runs of equal cost: the error falls as 1/sqrt(CPU); anchored at the end.
        c = cpu[ok][-1]
        guide = np.array([cpu[ok][0], c])
        ax.loglog(guide, err[ok][-1] * np.sqrt(c / guide), ":", color=line.get_color(), lw=0.8)
    ax.set_xlabel("CPU seconds spent")
    ax.set_ylabel("standard error of Gamma")
    ax.legend(fontsize=8, title="dotted: 1/sqrt(CPU)", title_fontsize=7)
    ax.set_title("Error of Gamma against cost")
    return fig


def has_history(p):
    h = p["gamma_stderr_history"]
    return len(h) > 0 and np.any((p["cumulative_cpu_seconds"] > 0) & (h > 0) & np.isfinite(h))


FIGURES = ("ensemble_cracks.png", "ensemble_psd.png", "ensemble_gamma0_vs_S0.png",
           "ensemble_error_vs_cpu.png")


def figures(top, points):
    """(file name, reason it is skipped or None, function drawing it) for each figure."""
    cracked = [p for p in points
               if p["first_crack_counts"].sum() + p["stable_crack_counts"].sum() > 0]
    spectra = [p for p in points if p["psd_runs"] > 0 and len(p["psd_frequency"]) > 1]
    fitted = [p for p in points if finite(p["gamma_mean"]) and finite(p["S0_mean"])]
    histories = [p for p in points if has_history(p)]
    if not top.get("runs") or top.get("failed_runs") == top.get("runs"):
        empty = ("the ensemble holds no runs" if not top.get("runs")
                 else f"all {top['runs']} runs of the ensemble failed")
        return [(name, empty, None) for name in FIGURES]
    return [
        ("ensemble_cracks.png", None if cracked else "no point has a crack",
         lambda: fig_cracks(cracked)),
        ("ensemble_psd.png", None if spectra else "no run has a pressure series as long as a "
         "Welch segment", lambda: fig_psd(spectra)),
        ("ensemble_gamma0_vs_S0.png", None if fitted else "no point has a fall fit",
         lambda: fig_gamma0(fitted, top)),
        ("ensemble_error_vs_cpu.png", None if histories else "no point has 2 runs with a "
         "fall fit", lambda: fig_error_vs_cpu(histories)),
    ]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("ensemble", metavar="ENSEMBLE.h5")
    p.add_argument("-o", "--outdir", help="directory for the figures (default: next to "
                   "ENSEMBLE.h5)")
    args = p.parse_args(argv)
    try:
        top, points = read_summary(args.ensemble)
    except fallens_h5.WrongFile as e:
        print(f"plot_ensemble.py: {e}", file=sys.stderr)
        return 2
    except (OSError, KeyError) as e:
        print(f"plot_ensemble.py: cannot read {args.ensemble}: {fallens_h5.error_text(e)}",
              file=sys.stderr)
        return 2
    outdir = args.outdir or os.path.dirname(os.path.abspath(args.ensemble))
    try:
        fallens_h5.save_figures(figures(top, points), outdir)
    except OSError as e:
        print(f"plot_ensemble.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
