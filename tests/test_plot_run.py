"""Run files as python sees them, and tools/plot_run.py drawn from them.

    /usr/bin/python3 tests/test_plot_run.py MAKE_SAMPLE_RUN_FILE tools/plot_run.py

MAKE_SAMPLE_RUN_FILE (tests/make_sample_run_file.cpp) writes a synthetic run file with every
measurement, or with --minimal none. Checks that h5py reads what the C++ side wrote under /run,
/h5md, /particles and /observables, that plot_run.py writes its four figures from the full file,
and that it skips all four, saying why, for the minimal one. Exit status 77 (ctest: skipped) if
h5py, numpy or matplotlib is missing.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import zlib

try:
    import h5py
    import matplotlib  # noqa: F401  (plot_run.py needs it; the test must not pass without it)
    import numpy as np
except ImportError as e:
    print(f"test_plot_run.py: {e}: skipped (use /usr/bin/python3)", file=sys.stderr)
    sys.exit(77)

from h5_copy import copy_group  # noqa: E402  (after h5py is known to be there)

FIGURES = ("fig3_snapshots.png", "fig4_packing.png", "fig5_pressure.png", "fig6_top.png")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MAKER = PLOTTER = None  # set from the command line

RUN_ATTRS = {
    "status", "message", "end_time", "pair_collisions", "wall_collisions", "piston_collisions",
    "shell_crossings", "stale_events", "tc_collisions", "tc_fraction", "max_overlap",
    "energy_residual", "v_rms_t0", "v_rms_relaxed", "particles", "fall_gamma", "fall_gamma_stderr", "fall_K_mu_w",
    "fall_K_mu_w_stderr", "fall_S0", "fall_h0", "fall_t_fit_end", "fall_points", "fall_gamma_half",
    "fall_rms_residual",
}


def plot(*args):
    return subprocess.run([sys.executable, PLOTTER, *args], capture_output=True, text=True,
                          timeout=120)


class RunFiles(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="fallens-plot-run-")
        cls.full = os.path.join(cls.tmp.name, "full.h5")
        cls.minimal = os.path.join(cls.tmp.name, "minimal.h5")
        subprocess.run([MAKER, cls.full], check=True)
        subprocess.run([MAKER, cls.minimal, "--minimal"], check=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_h5py_reads_the_run_group(self):
        with h5py.File(self.full, "r") as f:
            run = f["run"]
            self.assertEqual(set(run.attrs), RUN_ATTRS)
            self.assertEqual(run.attrs["status"], "ok")
            self.assertIn("name: sample", run["scene"][()].decode())
            self.assertEqual(set(run["timing"].attrs), {"wall_seconds", "cpu_seconds"})
            self.assertEqual(set(run), {"scene", "timing", "packing", "pressure", "top", "cracks",
                                        "blocks", "energy", "snapshots"})
            self.assertEqual(set(run["top"]), {"t", "h_top", "h_bottom", "h_cm", "v_cm"})
            self.assertEqual(run["packing/fraction"].shape,
                             (len(run["packing/times"]), len(run["packing/heights"])))
            self.assertEqual(run["pressure/left_profile"].shape,
                             (len(run["pressure/profile_times"]),
                              len(run["pressure/segment_bottoms"])))
            self.assertIn("series_dt", run["pressure"].attrs)
            self.assertTrue(np.isnan(run["blocks/gamma"][0, 1]))
            n = run.attrs["particles"]
            self.assertEqual(run["snapshots/position"].shape, (5, n, 2))
            self.assertEqual(run["snapshots/spin"].shape, (5, n))
            self.assertEqual(list(run["cracks/stable"][()]), [1, 0, 0])
            self.assertEqual(run["cracks/series_start"][-1], len(run["cracks/series_width"]))

    def test_the_file_is_sealed_and_an_edit_unseals_it(self):
        # The seal (include/fallens/file_seal.hpp): the CRC-32 of every byte before it, which
        # python's zlib computes too.
        data = open(self.full, "rb").read()
        seal = re.fullmatch(rb"\nfallens-seal crc32 ([0-9a-f]{8})\n", data[-29:])
        self.assertIsNotNone(seal, data[-29:])
        self.assertEqual(int(seal.group(1), 16), zlib.crc32(data[:-29]))
        # An edit through HDF5 cuts the seal off (HDF5 truncates the file to its data when it
        # closes it), so fallens reads the edited file unchecked instead of calling it damaged.
        edited = os.path.join(self.tmp.name, "edited.h5")
        shutil.copy(self.full, edited)
        with h5py.File(edited, "r+") as f:
            f["run"].attrs["note"] = "checked by hand"
        data = open(edited, "rb").read()
        self.assertNotIn(b"fallens-seal", data[-200:])
        with h5py.File(edited, "r") as f:
            self.assertEqual(f["run"].attrs["note"], "checked by hand")
            self.assertEqual(f["run"].attrs["status"], "ok")

    def test_fallens_h5_reads_a_run(self):
        sys.path.insert(0, os.path.dirname(os.path.abspath(PLOTTER)))
        import fallens_h5
        run, params = fallens_h5.read_run_file(self.full)
        self.assertEqual([c["stable"] for c in run["cracks"]], [True, False, False])
        self.assertEqual([c["lasting"] for c in run["cracks"]], [True, False, False])
        self.assertEqual([c["mass_below"] for c in run["cracks"]], [0.3, 0.75, 0.55])
        self.assertEqual(len(run["cracks"][0]["t"]), len(run["cracks"][0]["width"]))
        self.assertEqual(len(run["cracks"][2]["t"]), 0)
        self.assertEqual(run["pressure"]["window"], 0.01)
        self.assertEqual(set(params), {"diameter", "gravity", "width", "height"})
        minimal, _ = fallens_h5.read_run_file(self.minimal)
        self.assertTrue(all(minimal[p] is None for p in
                            ("packing", "pressure", "top", "cracks", "blocks", "energy",
                             "snapshots")))
        self.assertTrue(np.isnan(minimal["attrs"]["energy_residual"]))
        # A file of fallens 0.2 has no cracks/mass_below: it reads, with NaN there.
        old = os.path.join(self.tmp.name, "old.h5")
        shutil.copy(self.full, old)
        with h5py.File(old, "r+") as f:
            del f["run/cracks/mass_below"]
        run_old, _ = fallens_h5.read_run_file(old)
        self.assertTrue(all(np.isnan(c["mass_below"]) for c in run_old["cracks"]))


    def test_fallens_h5_tells_no_cracks_from_not_measured(self):
        # The writer leaves cracks/ out when a run found none: [] if the crack analysis ran (its
        # blocks/ is there), None if it did not (not asked for, or stopped before t = 0).
        sys.path.insert(0, os.path.dirname(os.path.abspath(PLOTTER)))
        import fallens_h5
        path = os.path.join(self.tmp.name, "no-cracks.h5")
        for removed, expected in ((["cracks"], []), (["cracks", "blocks"], None)):
            shutil.copy(self.full, path)
            with h5py.File(path, "r+") as f:
                for name in removed:
                    del f["run/" + name]
            run, _ = fallens_h5.read_run_file(path)
            self.assertEqual(run["cracks"], expected, removed)

    def test_draws_the_run_of_a_checkpoint(self):
        # An ensemble's checkpoint (OUTPUT.h5.d/run-NNNNNN.h5): one run under /runs, no /summary
        # and no /parameters. plot_run.py draws it, the diameter, gravity and box width taken
        # from the run's scene.
        sys.path.insert(0, os.path.dirname(os.path.abspath(PLOTTER)))
        import fallens_h5
        checkpoint = os.path.join(self.tmp.name, "run-000003.h5")
        with h5py.File(self.full, "r") as src, h5py.File(checkpoint, "w") as f:
            copy_group(src["run"], f.create_group("runs").create_group("000003"))
            run = f["runs/000003"]
            run.attrs.update(index=3, point=0, seed=14, label="seed=14")
            del run["scene"]
            run["scene"] = ("name: \"sample\"\nparticles:\n  diameter: 0.0015\n  density: 2700\n"
                            "width: 0.0303\ngravity: 9.81\nmeasure:\n  top: {dt: 5.0e-04}\n")
        run, params = fallens_h5.read_run_file(checkpoint)
        self.assertEqual(params, {"diameter": 0.0015, "gravity": 9.81, "width": 0.0303})
        self.assertEqual(run["attrs"]["seed"], 14)
        out = os.path.join(self.tmp.name, "checkpoint-figures")
        r = plot(checkpoint, "-o", out)
        self.assertEqual((r.returncode, r.stderr), (0, ""))
        self.assertEqual(r.stdout.split(), [os.path.join(out, n) for n in FIGURES])
        # Two runs and no /summary is not a checkpoint: the message says what the file is.
        two = os.path.join(self.tmp.name, "two-runs.h5")
        with h5py.File(checkpoint, "r") as src, h5py.File(two, "w") as f:
            copy_group(src["runs"], f.create_group("runs"))
            copy_group(src["runs/000003"], f["runs"].create_group("000004"))
        r = plot(two)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(r.stderr.splitlines(),
                         [f"plot_run.py: {two} is an ensemble file (/runs) of 2 runs without a "
                          f"/summary: tools/plot_run.py draws a run file or a checkpoint (one run "
                          f"under /runs), tools/plot_ensemble.py an ensemble file's /summary"])

    def test_h5md_structure(self):
        with h5py.File(self.full, "r") as f:
            self.assertEqual(list(f["h5md"].attrs["version"]), [1, 1])
            self.assertEqual(f["h5md/creator"].attrs["name"], b"fallens")
            self.assertEqual(f["h5md/author"].attrs["name"], b"fallens test suite")
            box = f["particles/pile/box"]
            self.assertEqual(box.attrs["dimension"], 2)
            self.assertEqual(list(box.attrs["boundary"]), [b"none", b"none"])
            self.assertEqual(box["edges"].shape, (2,))
            for name in ("position", "velocity", "spin"):
                element = f["particles/pile"][name]
                self.assertEqual(set(element), {"step", "time", "value"})
                self.assertEqual(len(element["step"]), element["value"].shape[0])
            # The H5MD view shares the run group's datasets (hard links), it does not copy them.
            self.assertEqual(f["particles/pile/position/value"], f["run/snapshots/position"])
            self.assertEqual(f["observables/h_top/value"], f["run/top/h_top"])
            self.assertEqual(f["parameters/scene"], f["run/scene"])
            self.assertEqual(set(f["observables"]),
                             {"h_top", "h_bottom", "pressure_total", "kinetic_energy",
                              "rotational_energy", "potential_energy", "dissipated_energy"})

    def test_plots_all_four_figures(self):
        out = os.path.join(self.tmp.name, "figures")
        r = plot(self.full, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        written = r.stdout.split()
        for name in FIGURES:
            path = os.path.join(out, name)
            self.assertIn(path, written)
            with open(path, "rb") as png:
                self.assertEqual(png.read(8), PNG_SIGNATURE, path)
            self.assertGreater(os.path.getsize(path), 10000, path)

    def test_default_outdir_is_next_to_the_file(self):
        r = plot(self.full)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.isfile(os.path.join(self.tmp.name, "fig6_top.png")))

    def test_skips_absent_data_and_says_so(self):
        out = os.path.join(self.tmp.name, "minimal-figures")
        r = plot(self.minimal, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in FIGURES:
            self.assertIn(f"skipped {name}: ", r.stdout)
            self.assertFalse(os.path.exists(os.path.join(out, name)))

    def test_unreadable_file_is_an_error(self):
        path = os.path.join(self.tmp.name, "no-such-file.h5")
        r = plot(path)
        self.assertEqual(r.returncode, 2)
        # One line: "plot_run.py: cannot read PATH: REASON", REASON being h5py's (the errno text).
        lines = r.stderr.splitlines()
        self.assertEqual(len(lines), 1, r.stderr)
        self.assertTrue(lines[0].startswith(f"plot_run.py: cannot read {path}: "), r.stderr)
        self.assertIn("No such file or directory", lines[0])
        self.assertEqual(r.stdout, "")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    MAKER, PLOTTER = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1], verbosity=2)
