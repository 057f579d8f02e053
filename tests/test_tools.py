"""The python tools (tools/*.py) given what a hostile user gives them.

    /usr/bin/python3 tests/test_tools.py MAKE_SAMPLE_RUN_FILE TOOLS_DIR

Each user error (a missing file, a directory, a file that is not HDF5, a fallens file of the
other kind, a plain HDF5 file, an unwritable output, a missing python module) must give exit
status 2, exactly one line on stderr naming the file and the reason, no traceback, and leave no
output file behind; a failed run, an empty ensemble and an ensemble whose runs all failed must
say so when the figures are skipped; a point with a single run (NaN standard errors) is drawn. MAKE_SAMPLE_RUN_FILE (tests/make_sample_run_file.cpp)
writes the run files; the ensemble files are small synthetic ones with the groups the tools look
at. Exit status 77 (ctest: skipped) if h5py, numpy or matplotlib is missing.
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

try:
    import h5py
    import matplotlib  # noqa: F401  (the plotters need it)
    import numpy as np
except ImportError as e:
    print(f"test_tools.py: {e}: skipped (use /usr/bin/python3)", file=sys.stderr)
    sys.exit(77)

from h5_copy import copy_group  # noqa: E402  (after h5py is known to be there)

MAKER = TOOLS = None  # set from the command line
FIGURES = ("ensemble_cracks.png", "ensemble_psd.png", "ensemble_gamma0_vs_S0.png",
           "ensemble_error_vs_cpu.png")


def tool(name, *args, pythonpath=None):
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    return subprocess.run([sys.executable, os.path.join(TOOLS, name), *args],
                          capture_output=True, text=True, timeout=120, env=env)


def write_ensemble(path, runs, failed):
    """An ensemble file as the tools see it: /runs with `runs` groups (the first `failed` of
    them failed, with no measurements), /summary with its counts and no points."""
    with h5py.File(path, "w") as f:
        f.attrs["creator"] = "fallens"
        g = f.create_group("runs")
        for i in range(runs):
            r = g.create_group(f"{i:06d}")
            r.attrs["status"] = "event_limit" if i < failed else "ok"
            r.attrs["point"] = 0
        s = f.create_group("summary")
        s.attrs["runs"], s.attrs["failed_runs"], s.attrs["point_count"] = runs, failed, 0


def write_summary_points(path):
    """An ensemble file whose /summary has three points as fallens writes them: point 0 with
    three runs, point 1 with two (its error history has one entry, after the second run), point 2
    with a single run, whose standard errors (gamma_stderr, psd_stderr) are NaN, whose error
    history is empty and which the weighted aspect-ratio fit leaves out."""
    nan = float("nan")
    f_axis = np.arange(9) * 10.0
    with h5py.File(path, "w") as f:
        f.attrs["creator"] = "fallens"
        g = f.create_group("runs")
        for i, point in enumerate((0, 0, 0, 1, 1, 2)):
            r = g.create_group(f"{i:06d}")
            r.attrs["status"], r.attrs["point"] = "ok", point
        s = f.create_group("summary")
        s.attrs["runs"], s.attrs["failed_runs"], s.attrs["point_count"] = 6, 0, 3
        s.attrs["aspect_fit_valid"], s.attrs["aspect_fit_weighted"] = 1, 1
        s.attrs["aspect_fit_points"], s.attrs["aspect_fit_points_without_error"] = 2, 1
        s.attrs["aspect_fit_K_mu_w"], s.attrs["aspect_fit_K_mu_w_stderr"] = 0.12, 0.01
        for point, runs, se, history in ((0, 3, 0.002, [0.003, 0.002]),
                                         (1, 2, 0.003, [0.003]), (2, 1, nan, [])):
            p = s.create_group(f"points/{point:04d}")
            p.attrs.update(point=point, label=f"S0={1 + point}", runs=runs, ok_runs=runs,
                           psd_runs=runs, psd_alpha_valid=0, gamma_mean=0.9 - 0.1 * point,
                           gamma_stderr=se, S0_mean=1.0 + point,
                           fraction_stable_below_half=1.0)
            p["histogram_edges"] = np.linspace(0.0, 1.0, 3)
            for kind in ("first", "stable", "lasting"):
                p[f"{kind}_crack_counts"] = np.array([1, 0], np.int64)
                p[f"{kind}_crack_density"] = np.array([2.0, 0.0])
            p["psd_frequency"], p["psd_mean"] = f_axis, 1.0 / (1.0 + f_axis)
            p["psd_stderr"] = 0.1 / (1.0 + f_axis) if runs > 1 else np.full(9, nan)
            p["gamma_stderr_history"] = np.array(history, float)
            p["cumulative_cpu_seconds"] = np.array([2.0, 3.0][:len(history)])


def write_cracks(path, runs):
    """An ensemble file whose ok runs hold the given cracks, each a tuple (t_open,
    relative_height, mass_below, stable, t_close, lasting), with a two-sample width series."""
    with h5py.File(path, "w") as f:
        for i, cs in enumerate(runs):
            r = f.create_group(f"runs/{i:06d}")
            r.attrs["status"], r.attrs["point"] = "ok", 0
            r["scene"] = "diameter: 1.5e-3\n"
            g = r.create_group("cracks")
            for k, name in enumerate(("t_open", "relative_height", "mass_below")):
                g[name] = np.array([c[k] for c in cs], float)
            g["t_close"] = np.array([c[4] for c in cs], float)
            for k, name in ((3, "stable"), (5, "lasting")):
                g[name] = np.array([c[k] for c in cs], np.int64)
            g["predicted_stable"] = np.array([c[2] < 0.5 for c in cs], np.int64)
            g["series_start"] = np.arange(0, 2 * len(cs) + 1, 2, dtype=np.int64)
            g["series_width"] = np.full(2 * len(cs), 1e-4)


# A run's scene as fallens stores it (scene_to_yaml's canonical form), asking for cracks.
CANONICAL_SCENE = ("name: \"sample\"\nparticles:\n  diameter: 0.0015\n  density: 2700\n"
                   "  layers: 20\nwidth: 0.0303\ngravity: 9.81\nmeasure:\n  top: {dt: 5.0e-04}\n"
                   "  cracks: {dt: 0.001, bin_height_d: 1, bond_gap_d: 0.2, min_gap_d: 1}\n")


def without_cracks(run):
    """A run group as fallens writes a run whose scene asked for cracks and which found none: no
    cracks/ group (the writer leaves it out), the canonical scene, and a top/v_cm as long as
    top/t (the sample's is empty)."""
    del run["cracks"]
    del run["scene"]
    run["scene"] = CANONICAL_SCENE
    del run["top/v_cm"]
    run["top/v_cm"] = -9.81 * run["top/t"][()]


def write_crackless_ensemble(path, run_file, runs=2):
    """An ensemble file as validation_report.py reads it: `runs` ok runs at one point, each the
    sample run of run_file without cracks, and the /ensemble and /summary entries it reads."""
    with h5py.File(run_file, "r") as src, h5py.File(path, "w") as f:
        f.attrs["creator"] = "fallens"
        g = f.create_group("runs")
        for i in range(runs):
            copy_group(src["run"], g.create_group(f"{i:06d}"))
            g[f"{i:06d}"].attrs.update(point=0, seed=i + 1)
            without_cracks(g[f"{i:06d}"])
        f["ensemble/point_labels"] = "base\n"
        s = f.create_group("summary")
        s.attrs.update(runs=runs, failed_runs=0, point_count=1, aspect_fit_valid=0,
                       aspect_fit_K_mu_w=float("nan"), aspect_fit_K_mu_w_stderr=float("nan"))
        s.create_group("points/0000").attrs.update(psd_alpha=1.5, psd_alpha_stderr=0.1,
                                                   psd_alpha_valid=1)


class Tools(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="fallens-tools-")
        d = cls.d = cls.tmp.name
        cls.run_file = os.path.join(d, "run.h5")
        cls.failed_run = os.path.join(d, "failed.h5")
        subprocess.run([MAKER, cls.run_file], check=True)
        subprocess.run([MAKER, cls.failed_run, "--minimal"], check=True)
        with h5py.File(cls.failed_run, "a") as f:     # as `fallens run` stores a failed run
            f["run"].attrs["status"] = "event_limit"
            f["run"].attrs["message"] = "reached max_events = 50"
        cls.empty = os.path.join(d, "empty.h5")
        write_ensemble(cls.empty, 0, 0)
        cls.all_failed = os.path.join(d, "all-failed.h5")
        write_ensemble(cls.all_failed, 2, 2)
        cls.single_run_point = os.path.join(d, "single-run-point.h5")
        write_summary_points(cls.single_run_point)
        cls.text = os.path.join(d, "text.h5")
        with open(cls.text, "w") as f:
            f.write("hello\n")
        cls.plain = os.path.join(d, "plain.h5")
        with h5py.File(cls.plain, "w") as f:
            f["x"] = np.arange(3)
        cls.missing = os.path.join(d, "no-such-file.h5")
        # A byte changed since fallens sealed the file: in its data, and in its HDF5 signature.
        cls.damaged, cls.damaged_signature = (os.path.join(d, n) for n in ("damaged.h5", "sig.h5"))
        for path, at in ((cls.damaged, None), (cls.damaged_signature, 2)):
            data = bytearray(open(cls.run_file, "rb").read())
            data[len(data) // 2 if at is None else at] ^= 0x10
            open(path, "wb").write(data)
        # A python on which `import matplotlib` / `import h5py` fails.
        for module in ("matplotlib", "h5py"):
            os.makedirs(os.path.join(d, "no-" + module, module))
            with open(os.path.join(d, "no-" + module, module, "__init__.py"), "w") as f:
                f.write(f"raise ImportError(\"No module named '{module}'\")\n")
        cls.csv = os.path.join(d, "tc.csv")
        with open(cls.csv, "w") as f:
            f.write("t_c,seed,status,wall_s,gamma\n0,1,ok,0.25,0.80\n0,2,ok,0.24,0.82\n"
                    "1e-5,1,ok,0.2,0.81\n1e-5,2,ok,0.2,0.79\n")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    DAMAGED = "damaged: its bytes no longer match the CRC-32 seal fallens wrote at its end"

    def assertError(self, r, line, stdout=""):
        """Exit 2, exactly `line` on stderr (no traceback), `stdout` on stdout."""
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertEqual(r.stderr.splitlines(), [line], r.stderr)
        self.assertEqual(r.stdout, stdout)

    def assertNoPartial(self, directory):
        left = [n for n in os.listdir(directory) if ".partial" in n]
        self.assertEqual(left, [], directory)

    # plot_run.py
    def test_plot_run_unreadable(self):
        for path, why in ((self.missing, "No such file or directory"),
                          (self.text, "not an HDF5 file"), (self.d, "Is a directory"),
                          (self.damaged, self.DAMAGED), (self.damaged_signature, self.DAMAGED)):
            self.assertError(tool("plot_run.py", path),
                             f"plot_run.py: cannot read {path}: {why}")

    def test_plot_run_other_kind(self):
        self.assertError(tool("plot_run.py", self.empty),
                         f"plot_run.py: {self.empty} is an ensemble file (/runs), not a run file "
                         f"(/run): draw it with tools/plot_ensemble.py")
        self.assertError(tool("plot_run.py", self.plain),
                         f"plot_run.py: {self.plain} is not a fallens run file: it has no /run "
                         f"group")

    def test_plot_run_failed_run(self):
        out = os.path.join(self.d, "failed-figures")
        r = tool("plot_run.py", self.failed_run, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("skipped fig6_top.png: the run has no top data (the run failed: "
                      "event_limit: reached max_events = 50)\n", r.stdout)

    def test_plot_run_unwritable_outdir(self):
        r = tool("plot_run.py", self.run_file, "-o", self.text)
        self.assertError(r, f"plot_run.py: cannot write to {self.text}: it exists and is not a "
                         f"directory")
        sub = os.path.join(self.text, "sub")
        self.assertError(tool("plot_run.py", self.run_file, "-o", sub),
                         f"plot_run.py: cannot create the output directory {sub}: Not a "
                         f"directory")
        # A figure's name taken by a directory: named, and no temporary left beside it.
        clash = os.path.join(self.d, "clash")
        os.makedirs(os.path.join(clash, "fig3_snapshots.png"))
        self.assertError(tool("plot_run.py", self.run_file, "-o", clash),
                         f"plot_run.py: cannot write {clash}/fig3_snapshots.png: Is a directory")
        self.assertNoPartial(clash)

    def test_plot_run_full_disk_leaves_no_file(self):
        tiny = os.path.join(self.d, "tiny")
        os.makedirs(tiny)
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", tiny],
                          capture_output=True).returncode != 0:
            self.skipTest("cannot mount a tmpfs here (needs root)")
        try:
            r = tool("plot_run.py", self.run_file, "-o", tiny)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertRegex(r.stderr, rf"^plot_run.py: cannot write {tiny}/fig[3-6]_[a-z]+\.png: "
                             rf"No space left on device\n$")
            # What is left is whole: the figures it printed as written, nothing half-written.
            written = sorted(os.path.join(tiny, n) for n in os.listdir(tiny))
            self.assertEqual(written, sorted(r.stdout.split()))
        finally:
            subprocess.run(["umount", tiny], check=True)

    def test_plot_run_without_matplotlib(self):
        r = tool("plot_run.py", self.run_file, pythonpath=os.path.join(self.d, "no-matplotlib"))
        self.assertError(r, "plot_run.py: No module named 'matplotlib' (install python3-h5py and "
                         "python3-matplotlib, or run it with /usr/bin/python3)")

    def test_plot_run_help_tells_the_exit_status(self):
        r = tool("plot_run.py", "--help")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("Exit status: 0 done", r.stdout)

    # plot_ensemble.py
    def test_plot_ensemble_unreadable_and_other_kind(self):
        self.assertError(tool("plot_ensemble.py", self.text),
                         f"plot_ensemble.py: cannot read {self.text}: not an HDF5 file")
        self.assertError(tool("plot_ensemble.py", self.missing),
                         f"plot_ensemble.py: cannot read {self.missing}: No such file or "
                         f"directory")
        self.assertError(tool("plot_ensemble.py", self.run_file),
                         f"plot_ensemble.py: {self.run_file} is a run file (/run), not an "
                         f"ensemble file (/runs): draw it with tools/plot_run.py")
        self.assertError(tool("plot_ensemble.py", self.plain),
                         f"plot_ensemble.py: {self.plain} is not a fallens ensemble file: it has "
                         f"no /runs group")

    def test_plot_ensemble_empty_and_all_failed(self):
        for path, why in ((self.empty, "the ensemble holds no runs"),
                          (self.all_failed, "all 2 runs of the ensemble failed")):
            r = tool("plot_ensemble.py", path, "-o", os.path.join(self.d, "ens-figures"))
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(r.stdout, "".join(f"skipped {n}: {why}\n" for n in FIGURES))

    def test_plot_ensemble_single_run_point(self):
        # A point with one run has NaN standard errors and no error history: every figure is
        # drawn, without a warning, and the spectrum of that point has no error band.
        out = os.path.join(self.d, "single-run-figures")
        r = tool("plot_ensemble.py", self.single_run_point, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr, "")
        self.assertEqual(r.stdout, "".join(os.path.join(out, n) + "\n" for n in FIGURES))
        sys.path.insert(0, TOOLS)
        try:
            import plot_ensemble
        finally:
            sys.path.remove(TOOLS)
        _, points = plot_ensemble.read_summary(self.single_run_point)
        fig = plot_ensemble.fig_psd(points)
        ax = fig.axes[0]
        self.assertEqual([t.get_text() for t in ax.get_legend().get_texts()],
                         ["S0=1 (3 runs)", "S0=2 (2 runs)", "S0=3 (1 run), no error band"])
        self.assertEqual(len(ax.collections), 2)    # the bands of the points with 2 runs or more
        top, _ = plot_ensemble.read_summary(self.single_run_point)
        ax = plot_ensemble.fig_gamma0(points, top).axes[0]
        self.assertEqual(sorted(t.get_text() for t in ax.get_legend().get_texts()),
                         ["exp(-S0 K mu_w), K mu_w = 0.1200 +- 0.0100, weighted",
                          "no standard error: left out of the fit", "simulations"])
        # The error history starts at the second run: one point for point 1, none for point 2.
        histories = [p for p in points if plot_ensemble.has_history(p)]
        self.assertEqual([p["point"] for p in histories], [0, 1])
        ax = plot_ensemble.fig_error_vs_cpu(histories).axes[0]
        self.assertEqual([len(line.get_xdata()) for line in ax.get_lines()[::2]], [2, 1])

    def test_plot_ensemble_colours_each_group_by_its_point_ids(self):
        # /summary/aspect_groups/GGGG/point_ids says which points a group's line belongs to; the
        # plot takes it from there, not from the labels. A 0.5.3 group has no point_ids.
        sys.path.insert(0, TOOLS)
        try:
            import plot_ensemble
        finally:
            sys.path.remove(TOOLS)
        path = os.path.join(self.d, "groups.h5")
        with h5py.File(path, "w") as f:
            f.attrs["creator"] = "fallens"
            f.create_group("runs")
            s = f.create_group("summary")
            s.attrs.update(runs=8, failed_runs=0, point_count=4, aspect_fit_valid=0)
            for point in range(4):
                s.create_group(f"points/{point:04d}").attrs.update(
                    point=point, label=f"p{point}", gamma_mean=0.9 - 0.1 * point,
                    gamma_stderr=0.01, S0_mean=1.0 + point)
            for k, (group, ids) in enumerate((("mu_w=1", [3, 0]), ("mu_w=0.5", [1]))):
                a = s.create_group(f"aspect_groups/{k:04d}")
                a.attrs.update(group=group, valid=0, K_mu_w=float("nan"),
                               K_mu_w_stderr=float("nan"))
                a["point_ids"] = np.array(ids, np.int64)
            s.create_group("aspect_groups/0002").attrs.update(group="old", valid=0)
        top, points = plot_ensemble.read_summary(path)
        self.assertEqual([a["point_ids"] for a in top["aspect_groups"]], [[3, 0], [1], []])
        ax = plot_ensemble.fig_gamma0(points, top).axes[0]
        drawn = {c.lines[0].get_color(): sorted(c.lines[0].get_xdata()) for c in ax.containers}
        self.assertEqual(drawn, {"C1": [1.0, 4.0], "C2": [2.0], "C0": [3.0]})

    def test_plot_ensemble_psd_legend_gives_the_jackknife_error(self):
        # alpha +- the jackknife error over runs where the summary has one; else the fit's,
        # marked: a single run (NaN) and a file written before the attribute existed (absent).
        sys.path.insert(0, TOOLS)
        try:
            import plot_ensemble
        finally:
            sys.path.remove(TOOLS)
        f = np.arange(9) * 10.0
        def point(n, label, runs, **jack):
            return dict(point=n, label=label, psd_runs=runs, psd_frequency=f,
                        psd_mean=(1.0 + f) ** -1.5, psd_stderr=np.full(9, 0.01),
                        psd_alpha_valid=1, psd_alpha=1.5, psd_alpha_stderr=0.04,
                        psd_fit_f_min=20.0, psd_fit_f_max=80.0, **jack)
        points = [point(0, "new", 8, psd_alpha_jackknife_stderr=0.0912),
                  point(1, "one run", 1, psd_alpha_jackknife_stderr=float("nan")),
                  point(2, "old file", 8)]
        ax = plot_ensemble.fig_psd(points).axes[0]
        self.assertEqual([t.get_text() for t in ax.get_legend().get_texts()],
                         ["new (8 runs), alpha = 1.50 +- 0.09 (jackknife)",
                          "one run (1 run), alpha = 1.50 +- 0.04 (fit)",
                          "old file (8 runs), alpha = 1.50 +- 0.04 (fit)"])

    def test_plot_ensemble_unwritable_outdir(self):
        self.assertError(tool("plot_ensemble.py", self.empty, "-o", self.text),
                         f"plot_ensemble.py: cannot write to {self.text}: it exists and is not "
                         f"a directory")

    def test_plot_ensemble_without_h5py(self):
        r = tool("plot_ensemble.py", self.empty, pythonpath=os.path.join(self.d, "no-h5py"))
        self.assertError(r, "plot_ensemble.py: No module named 'h5py' (install python3-h5py and "
                         "python3-matplotlib, or run it with /usr/bin/python3)")

    # compare_runs.py
    def test_compare_runs_other_kinds(self):
        self.assertError(tool("compare_runs.py", self.run_file, self.empty),
                         f"compare_runs.py: {self.run_file} is a run file (/run) and {self.empty} "
                         f"an ensemble file (/runs): compare two files of one kind")
        self.assertError(tool("compare_runs.py", self.plain, self.plain),
                         f"compare_runs.py: {self.plain} is not a fallens file: it has neither "
                         f"/runs (an ensemble file) nor /run (a run file)")
        self.assertError(tool("compare_runs.py", self.run_file, self.d),
                         f"compare_runs.py: cannot read {self.d}: Is a directory")
        self.assertError(tool("compare_runs.py", self.missing, self.run_file),
                         f"compare_runs.py: cannot read {self.missing}: No such file or "
                         f"directory")

    def test_compare_runs_help_says_what_it_does(self):
        r = tool("compare_runs.py", "--help")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("Compare the per-run data of two fallens HDF5 files.", r.stdout)
        self.assertIn("Exit status: 0 identical", r.stdout)


    def test_compare_runs_help_names_what_timing_holds(self):
        # The help names the timing/ attributes fallens writes, and only those.
        r = tool("compare_runs.py", "--help")
        self.assertEqual(r.returncode, 0, r.stderr)
        help_text = " ".join(r.stdout.split())
        self.assertIn("inside a subgroup named `timing` (wall_seconds, cpu_seconds:", help_text)
        self.assertNotIn("host", help_text)
        with h5py.File(self.run_file, "r") as f:
            self.assertEqual(set(f["run/timing"].attrs), {"wall_seconds", "cpu_seconds"})

    # plot_tc_study.py
    def test_plot_tc_study_bad_input(self):
        header_only = os.path.join(self.d, "header.csv")
        with open(header_only, "w") as f:
            f.write("t_c,seed,status,wall_s,gamma\n")
        out = os.path.join(self.d, "tc.png")
        for path, why in (
                (self.missing, "No such file or directory"), (self.d, "Is a directory"),
                (self.run_file, "not a text file"),
                (self.text, "not a tc-study CSV (fallens-tc-study --csv): it lacks the column(s) "
                            "t_c, status, gamma, wall_s"),
                (header_only, "no runs in it")):
            self.assertError(tool("plot_tc_study.py", path, "-o", out),
                             f"plot_tc_study.py: cannot read {path}: {why}")
        self.assertFalse(os.path.exists(out))

    def test_plot_tc_study_unwritable_output(self):
        bad = os.path.join(self.text, "tc.png")
        self.assertError(tool("plot_tc_study.py", self.csv, "-o", bad),
                         f"plot_tc_study.py: cannot write {bad}: Not a directory")
        odd = os.path.join(self.d, "tc.pngx")
        r = tool("plot_tc_study.py", self.csv, "-o", odd)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertEqual(len(r.stderr.splitlines()), 1, r.stderr)
        self.assertTrue(r.stderr.startswith(f"plot_tc_study.py: cannot write {odd}: Format "
                                            f"'pngx' is not supported"), r.stderr)
        self.assertNoPartial(self.d)
        self.assertFalse(os.path.exists(odd))
        good = os.path.join(self.d, "tc.png")
        r = tool("plot_tc_study.py", self.csv, "-o", good)
        self.assertEqual((r.returncode, r.stdout), (0, good + "\n"), r.stderr)
        # Without -o, next to the CSV, as the other plotters write next to their input.
        beside = os.path.splitext(self.csv)[0] + ".png"
        r = tool("plot_tc_study.py", self.csv)
        self.assertEqual((r.returncode, r.stdout), (0, beside + "\n"), r.stderr)

    def test_plot_tc_study_without_matplotlib(self):
        r = tool("plot_tc_study.py", self.csv, pythonpath=os.path.join(self.d, "no-matplotlib"))
        self.assertError(r, "plot_tc_study.py: No module named 'matplotlib' (install "
                         "python3-matplotlib, or run it with /usr/bin/python3)")

    # validation_report.py
    def test_validation_report_bad_directories(self):
        names = ("duran1996-aspect-ratio.h5", "engraved-strip.h5", "wall-roughness.h5")
        nodir = os.path.join(self.d, "no-such-dir")
        self.assertError(tool("validation_report.py", nodir),
                         f"validation_report.py: {nodir}: no such directory")
        self.assertError(tool("validation_report.py", self.text),
                         f"validation_report.py: {self.text} is not a directory")
        for kind, source, why in (("text", self.text, "cannot read {}: not an HDF5 file"),
                                  ("run", self.run_file,
                                   "{} is not a fallens ensemble file with a /summary"),
                                  ("empty", self.empty, "{} has no run that ended ok")):
            d = os.path.join(self.d, "report-" + kind)
            os.makedirs(d)
            for n in names:
                with open(source, "rb") as src, open(os.path.join(d, n), "wb") as dst:
                    dst.write(src.read())
            self.assertError(tool("validation_report.py", d),
                             "validation_report.py: " + why.format(os.path.join(d, names[0])))

    def test_validation_report_fractions_leave_out_cracks_without_a_height(self):
        # A crack with a NaN relative height is neither below nor above h0/2: it is counted as
        # without_height and sits in no denominator. Run 0's first crack is such a one.
        nan = float("nan")
        path = os.path.join(self.d, "nan-heights.h5")
        write_cracks(path, [[(0.01, nan, nan, 1, -1.0, 1), (0.02, 0.3, 0.25, 1, 0.03, 1),
                             (0.03, 0.7, 0.7, 0, 0.035, 0)],
                            [(0.01, 0.2, 0.2, 1, 0.02, 1), (0.02, 0.8, 0.8, 1, -1.0, 1)]])
        sys.path.insert(0, TOOLS)
        try:
            import validation_report as vr
        finally:
            sys.path.remove(TOOLS)
        with h5py.File(path, "r") as f:
            c = vr.claim_cracks(f)
            lasting = vr.lasting_cracks(list(vr.runs(f)))
        self.assertEqual((c["cracks"], c["without_height"], c["runs_with_crack"]), (5, 1, 2))
        self.assertEqual((c["first_below_half"], c["first_below_half_count"]), (1.0, 1))  # 1 of 1
        self.assertEqual(c["first_below_half_z"], 1.0)          # (1 - 1/2) / sqrt(1/4)
        self.assertEqual(c["stable"], 4)
        self.assertEqual(c["stable_below_half"], 2 / 3)         # 0.3, 0.2 of 0.3, 0.2, 0.8
        self.assertEqual(c["below_half"], 2)
        self.assertAlmostEqual(c["median_height"], 0.5, places=15)       # of 0.2, 0.3, 0.7, 0.8
        self.assertAlmostEqual(c["median_mass_below"], 0.475, places=15)  # of 0.2, 0.25, 0.7, 0.8
        self.assertEqual((lasting["lasting"], lasting["without_height"], lasting["below_half"]),
                         (4, 1, 2))
        self.assertAlmostEqual(lasting["below_half_z"], 0.5 / 0.75 ** 0.5, places=15)
        self.assertEqual(lasting["heights"], [0.2, 0.3, 0.8])

    def test_validation_report_without_cracks(self):
        # Ensembles and seed runs with no crack at all: the figures of cracks are NaN, not a
        # traceback (np.percentile of nothing), and numpy warns of no empty mean.
        names = ("duran1996-aspect-ratio.h5", "engraved-strip.h5", "wall-roughness.h5")
        d = os.path.join(self.d, "report-no-cracks")
        os.makedirs(d)
        for n in names:
            write_crackless_ensemble(os.path.join(d, n), self.run_file)
        out = os.path.join(self.d, "report-no-cracks.json")
        r = tool("validation_report.py", d, "--json", out)
        self.assertEqual((r.returncode, r.stderr), (0, ""))
        with open(out) as f:
            R = json.load(f)
        self.assertEqual((R["cracks"]["cracks"], R["cracks"]["runs_with_crack"]), (0, 0))
        shape = R["cracks"]["shape"]
        self.assertEqual((shape["cracks"], shape["closed"]), (0, 0))
        for v in (shape["width_median_d"], *shape["width_10_90_d"], shape["lifetime_median_ms"],
                  *shape["lifetime_quartiles_ms"], shape["close_within_3ms"],
                  shape["last_5ms_or_more"], R["strip"]["fall"]["t_first_median"]):
            self.assertTrue(np.isnan(v), shape)
        # A seed run without cracks as well.
        seed1 = os.path.join(d, "seed1.h5")
        with h5py.File(self.run_file, "r") as src, h5py.File(seed1, "w") as f:
            copy_group(src["run"], f.create_group("run"))
            without_cracks(f["run"])
        r = tool("validation_report.py", d, "--json", out)
        self.assertEqual((r.returncode, r.stderr), (0, ""))
        with open(out) as f:
            seeds = json.load(f)["seeds"]
        self.assertEqual((seeds["runs"], seeds["shape"]["cracks"]), (1, 0))
        self.assertTrue(np.isnan(seeds["shape"]["width_median_d"]))
        # A single run that did not end ok (interrupted, failed) is refused, naming the file and
        # its status, as a failed ensemble file is; --json is not written.
        os.remove(out)
        for name in ("seed2.h5", "paper.h5", "norescale.h5"):
            bad = os.path.join(d, name)
            with open(self.failed_run, "rb") as src, open(bad, "wb") as dst:
                dst.write(src.read())
            self.assertError(tool("validation_report.py", d, "--json", out),
                             f"validation_report.py: {bad}: the run did not end ok: "
                             f"event_limit: reached max_events = 50")
            self.assertFalse(os.path.exists(out))
            os.remove(bad)
        # ... and so is a seed file that is not a run file.
        bad = os.path.join(d, "seed3.h5")
        write_ensemble(bad, 1, 0)
        self.assertError(tool("validation_report.py", d),
                         f"validation_report.py: {bad} is not a fallens run file (/run)")
        os.remove(bad)

    def test_validation_report_without_h5py(self):
        r = tool("validation_report.py", self.d, pythonpath=os.path.join(self.d, "no-h5py"))
        self.assertError(r, "validation_report.py: No module named 'h5py' (install python3-h5py, "
                         "or run it with /usr/bin/python3)")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    MAKER, TOOLS = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1], verbosity=2)
