#!/usr/bin/python3
"""Draw the paper's figures from one fallens run file.

    tools/plot_run.py RUN.h5 [-o OUTDIR]

RUN.h5 is a `fallens run` file (/run) or an ensemble's checkpoint of one run
(OUTPUT.h5.d/run-NNNNNN.h5: one group under /runs, no /summary), whose particle diameter,
gravity and box width are read from the run's scene.
Writes to OUTDIR (default: the directory of RUN.h5), each only if the run holds its data:
  fig3_snapshots.png  the pile at the snapshot times, one panel per time (paper Fig. 3)
  fig4_packing.png    packing fraction against height at the profile times (Fig. 4)
  fig5_pressure.png   wall pressure against height at the profile times, log scale (Fig. 5)
  fig6_top.png        top of the pile h_top(t) and the continuum curve
                      h_top(0) - Gamma g t^2 / 2 with the fitted Gamma (Fig. 6)
Prints the path of each figure written and why any was skipped.

Exit status: 0 done (also if figures were skipped), 2 unreadable file, not a run file nor a
checkpoint, unwritable OUTDIR or bad usage.
Needs h5py and matplotlib: run it with /usr/bin/python3 (Debian python3-h5py,
python3-matplotlib). Importable: the fig_* functions take the dicts of fallens_h5.read_run, so
an ensemble plotter can draw one run of /runs/NNNNNN with them.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

try:
    import matplotlib
    matplotlib.use("Agg")                      # files only, no display needed
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection
    import numpy as np
    import fallens_h5
except ImportError as e:
    print(f"plot_run.py: {e} (install python3-h5py and python3-matplotlib, or run it with "
          f"/usr/bin/python3)", file=sys.stderr)
    sys.exit(2)

MM = 1e3                                       # figures show lengths in mm
MARKERS = ("D", "+", "s", "x", "o", "^", "v")  # the paper's Fig. 5 symbols first


def fig_snapshots(snapshots, diameter, width):
    """Fig. 3: particle disks at each snapshot time, one panel per time, common height axis."""
    times, pos = snapshots["time"], snapshots["position"]      # [S], [S][N][2]
    a = 0.5 * diameter
    y_lo, y_hi = (pos[..., 1].min() - a) * MM, (pos[..., 1].max() + a) * MM
    # Panels to the pile's proportions (equal aspect), so the figure has no empty band.
    panel_w = 1.4
    panel_h = min(max(panel_w * (y_hi - y_lo) / (1.1 * width * MM), 2.0), 9.0)
    fig, axes = plt.subplots(1, len(times), sharey=True, squeeze=False,
                             figsize=(max(panel_w * len(times), 3.0), panel_h + 0.8),
                             layout="constrained")
    for ax, t, xy in zip(axes[0], times, pos):
        # Disk sizes in data units, so they are true to scale whatever the figure size.
        ax.add_collection(EllipseCollection(
            diameter * MM, diameter * MM, 0.0, units="xy", offsets=xy * MM,
            offset_transform=ax.transData, facecolors="0.55", edgecolors="0.2",
            linewidths=0.2))
        ax.axvline(0.0, color="k", lw=1.0)
        ax.axvline(width * MM, color="k", lw=1.0)
        ax.set_xlim(-0.05 * width * MM, 1.05 * width * MM)
        ax.set_ylim(y_lo, y_hi)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.3g} s", fontsize=9)
        ax.set_xticks([])
    axes[0][0].set_ylabel("height (mm)")
    fig.suptitle("Snapshots (Fig. 3)")
    return fig


def fig_packing(packing):
    """Fig. 4: packing fraction (relative to close packing) against height, one curve per time."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for t, row in zip(packing["times"], packing["fraction"]):
        ax.plot(packing["heights"] * MM, row, lw=1.2, label=f"t = {t:.3g} s")
    ax.set_xlabel("height (mm)")
    ax.set_ylabel("packing fraction / close packing")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8)
    ax.set_title("Packing fraction (Fig. 4)")
    return fig


def fig_pressure(pressure):
    """Fig. 5: pressure on the side walls (mean of left and right) against the height of each
    segment's centre, for each window ending at a profile time. Zero pressures (the pile has
    left the wall) have no place on a log scale and are not drawn."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    centres = (pressure["segment_bottoms"] + 0.5 * pressure["segment_height"]) * MM
    profiles = 0.5 * (pressure["left_profile"] + pressure["right_profile"])
    for k, (t, p) in enumerate(zip(pressure["profile_times"], profiles)):
        shown = p > 0
        ax.plot(centres[shown], p[shown], MARKERS[k % len(MARKERS)], ls="none", mfc="none",
                label=f"t = {t:.3g} s")
    if (profiles > 0).any():
        ax.set_yscale("log")
    ax.set_xlabel("height (mm)")
    ax.set_ylabel("wall pressure (N/m)")
    ax.legend(fontsize=8)
    ax.set_title(f"Wall pressure, window {pressure['window']:.3g} s (Fig. 5)")
    return fig


def fig_top(top, attrs, gravity, cracks=None):
    """Fig. 6: h_top(t), the continuum curve h_top(0) - Gamma g t^2 / 2 with the fitted Gamma
    (solid over the fitted interval, dashed beyond) if the run has a fit and gravity is known,
    and arrows where cracks opened."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    t, h = top["t"], top["h_top"]
    ax.plot(t, h * MM, "s", ms=3, mfc="none", label="simulation")
    gamma, t_fit = attrs.get("fall_gamma", 0.0), attrs.get("fall_t_fit_end", 0.0)
    if attrs.get("fall_points", 0) > 0 and gravity > 0 and len(t):
        model = (h[0] - 0.5 * gamma * gravity * t ** 2) * MM
        fitted = t <= t_fit
        ax.plot(t[fitted], model[fitted], "k-", label=f"continuum, $\\Gamma$ = {gamma:.3g}")
        ax.plot(t[~fitted], model[~fitted], "k--", lw=0.8)
    for c in cracks or []:
        h_open = np.interp(c["t_open"], t, h) * MM
        ax.annotate("", xy=(c["t_open"], h_open), xytext=(c["t_open"], h_open + 0.08 *
                    (h.max() - h.min() + 1e-12) * MM), arrowprops={"arrowstyle": "->"})
    ax.set_xlabel("t (s)")
    ax.set_ylabel("top of the pile (mm)")
    ax.legend(fontsize=8)
    ax.set_title("Top of the pile (Fig. 6)" + ("; arrows: cracks open" if cracks else ""))
    return fig


def figures(run, params):
    """(file name, why it is skipped or None, figure maker) for each figure of one run."""
    attrs = run["attrs"]
    failed = attrs.get("status", "ok") != "ok"

    def need(part, what):
        if run[part] is not None:
            return None
        if failed:      # a run that failed may lack measurements its scene asked for
            what = f"the run failed: {attrs['status']}: {attrs.get('message', '')}"
        return f"the run has no {part} data ({what})"

    snap = need("snapshots", "the scene did not ask for snapshots")
    if snap is None and run["snapshots"]["position"].size == 0:
        snap = "the snapshots hold no particles"
    if snap is None and not (params.get("diameter", 0) > 0 and params.get("width", 0) > 0):
        snap = "the file has no particle diameter or box width"
    pressure = need("pressure", "the scene did not ask for pressure")
    if pressure is None and run["pressure"]["profile_times"].size == 0:
        pressure = "no pressure window ended before the run did"
    return [
        ("fig3_snapshots.png", snap,
         lambda: fig_snapshots(run["snapshots"], params["diameter"], params["width"])),
        ("fig4_packing.png", need("packing", "the scene did not ask for packing"),
         lambda: fig_packing(run["packing"])),
        ("fig5_pressure.png", pressure,
         lambda: fig_pressure(run["pressure"])),
        ("fig6_top.png", need("top", "the scene did not ask for the top of the pile"),
         lambda: fig_top(run["top"], run["attrs"], params.get("gravity", 0.0), run["cracks"])),
    ]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", metavar="RUN.h5")
    p.add_argument("-o", "--outdir", help="directory for the figures (default: next to RUN.h5)")
    args = p.parse_args(argv)
    try:
        run, params = fallens_h5.read_run_file(args.run)
    except fallens_h5.WrongFile as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        return 2
    except (OSError, KeyError) as e:
        print(f"plot_run.py: cannot read {args.run}: {fallens_h5.error_text(e)}", file=sys.stderr)
        return 2
    outdir = args.outdir or os.path.dirname(os.path.abspath(args.run))
    try:
        fallens_h5.save_figures(figures(run, params), outdir)
    except OSError as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
