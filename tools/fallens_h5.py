"""Readers for fallens HDF5 files (layout: README.md, "HDF5 layout"), shared by the python tools.

    import fallens_h5
    run, params = fallens_h5.read_run_file("run.h5")     # a single-run file, or a checkpoint
    run = fallens_h5.read_run(h5file["runs/000003"])     # one run of an ensemble file

A run is a dict: "attrs" (status, counters, fall_* fit values), "scene" (YAML text), "timing",
and one entry per measurement (packing, pressure, top, blocks, energy: dicts of numpy arrays and
scalars; cracks: a list of dicts, [] if the crack analysis ran, as its blocks/ says, and found
none; snapshots: a dict), None where the scene did not ask for it or the run stopped before it
was measured.

Needs h5py and numpy (Debian: python3-h5py, which belongs to /usr/bin/python3).
"""
import os
import re
import zlib

import h5py
import numpy as np

# The measurements stored field by field: datasets become arrays, attributes scalars.
PLAIN_PARTS = ("packing", "pressure", "top", "blocks", "energy")


class WrongFile(Exception):
    """A readable HDF5 file that is not the kind of fallens file a tool reads; str() is the whole
    one-line message, naming the file."""


def error_text(e):
    """The reason of an exception as one line: h5py's KeyErrors without their quotes, the first
    line only of HDF5's multi-line reasons."""
    reason = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
    return str(reason).splitlines()[0] if str(reason) else type(e).__name__


def open_file(path):
    """h5py.File(path, "r"), or OSError with a one-line reason: the OS's (No such file or
    directory, Is a directory, Permission denied), "not an HDF5 file", or HDF5's first line."""
    try:
        with open(path, "rb"):
            pass
    except OSError as e:
        raise OSError(e.strerror or str(e)) from None
    # The seal first: a damaged file may no longer look like HDF5 at all.
    if not seal_is_intact(path):
        raise OSError("damaged: its bytes no longer match the CRC-32 seal fallens wrote at its end")
    if not h5py.is_hdf5(path):
        raise OSError("not an HDF5 file")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise OSError(error_text(e)) from None


# The seal fallens appends to the files it writes (include/fallens/file_seal.hpp): a line with
# the CRC-32 of all the bytes before it, which HDF5 ignores. As in fallens, the tag and the
# newline make a seal, whose 8 characters must then be the CRC in lower-case hex.
SEAL = re.compile(rb"\nfallens-seal crc32 (.{8})\n", re.DOTALL)
SEAL_SIZE = 29


def seal_is_intact(path):
    """False if the file ends with a seal that its bytes no longer match (damaged since fallens
    wrote it); True if the seal matches or there is none (another writer, or an edit through
    HDF5, which cuts it off)."""
    with open(path, "rb") as f:
        size = f.seek(0, os.SEEK_END)
        if size < SEAL_SIZE:
            return True
        f.seek(size - SEAL_SIZE)
        seal = SEAL.fullmatch(f.read(SEAL_SIZE))
        if seal is None:
            return True
        f.seek(0)
        crc, left = 0, size - SEAL_SIZE
        while left > 0:
            block = f.read(min(left, 1 << 20))
            if not block:          # shorter than it was a moment ago
                return False
            crc, left = zlib.crc32(block, crc), left - len(block)
        return seal.group(1) == b"%08x" % crc


def kind(f):
    """"run" for a `fallens run` file (/run), "ensemble" for an ensemble file (/runs), else None."""
    if isinstance(f.get("run"), h5py.Group):
        return "run"
    if isinstance(f.get("runs"), h5py.Group):
        return "ensemble"
    return None


def text(value):
    """A string attribute or dataset as str, whether HDF5 stored it fixed or variable length."""
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def attrs(obj):
    """The attributes of an h5py object as plain python values."""
    out = {}
    for name, value in obj.attrs.items():
        if isinstance(value, (bytes, str)):
            out[name] = text(value)
        elif isinstance(value, np.generic):
            out[name] = value.item()
        else:
            out[name] = value
    return out


def read_group(group):
    """Datasets of a group (arrays) and its attributes (scalars) in one dict."""
    part = attrs(group)
    for name, obj in group.items():
        if isinstance(obj, h5py.Dataset):
            part[name] = obj[()]
    return part


def read_cracks(group):
    """The per-crack columns and ragged width series as one dict per crack."""
    start = group["series_start"][()]
    t, width = group["series_t"][()], group["series_width"][()]
    cracks = []
    for i in range(len(group["t_open"])):
        lo, hi = start[i], start[i + 1]
        cracks.append({
            "t_open": float(group["t_open"][i]),
            "height": float(group["height"][i]),
            "relative_height": float(group["relative_height"][i]),
            # h_d / h0 of the compact pile; absent (NaN) in files of fallens 0.2
            "mass_below": float(group["mass_below"][i]) if "mass_below" in group else float("nan"),
            "t_close": float(group["t_close"][i]),   # < 0: still open at the end
            "stable": bool(group["stable"][i]),
            "predicted_stable": bool(group["predicted_stable"][i]),   # mass_below < 1/2
            "lasting": bool(group["lasting"][i]),   # open >= 0.4 sqrt(d/g)
            "t": t[lo:hi],
            "width": width[lo:hi],
        })
    return cracks


def scene_number(scene, key):
    """The number of the first `key: NUMBER` of a scene's YAML text (diameter, gravity, width),
    in block or flow form, or None."""
    m = re.search(r"(?:^|[\s{,])%s\s*:\s*([-+0-9.eE]+)\s*(?:[,}#]|$)" % re.escape(key), scene, re.M)
    try:
        return float(m.group(1)) if m else None
    except ValueError:
        return None


def read_run(group):
    """One run group (/run of a run file, /runs/NNNNNN of an ensemble file) as a dict."""
    run = {"attrs": attrs(group), "scene": text(group["scene"][()]),
           "timing": attrs(group["timing"])}
    for name in PLAIN_PARTS:
        run[name] = read_group(group[name]) if name in group else None
    # fallens writes no cracks/ for a run that found none; blocks/, which the crack analysis
    # writes at every step from t = 0, tells a run that looked from one that did not.
    run["cracks"] = (read_cracks(group["cracks"]) if "cracks" in group
                     else [] if run["blocks"] is not None else None)
    run["snapshots"] = read_group(group["snapshots"]) if "snapshots" in group else None
    return run


def read_run_file(path):
    """(run, parameters) of a single-run file: parameters holds diameter and gravity, and the box
    edges as width and height. An ensemble's checkpoint (OUTPUT.h5.d/run-NNNNNN.h5: one run
    under /runs, no /summary) reads as its run; it has no /parameters nor box, so diameter,
    gravity and width come from the run's scene."""
    with open_file(path) as f:
        if kind(f) == "ensemble":
            runs = [g for g in f["runs"].values() if isinstance(g, h5py.Group)]
            if "summary" in f or len(runs) != 1:
                if "summary" not in f and runs:
                    raise WrongFile(f"{path} is an ensemble file (/runs) of {len(runs)} runs "
                                    f"without a /summary: tools/plot_run.py draws a run file or "
                                    f"a checkpoint (one run under /runs), tools/plot_ensemble.py "
                                    f"an ensemble file's /summary")
                raise WrongFile(f"{path} is an ensemble file (/runs), not a run file (/run): "
                                f"draw it with tools/plot_ensemble.py")
            run = read_run(runs[0])
            params = {}
            for key in ("diameter", "gravity", "width"):
                value = scene_number(run["scene"], key)
                if value is not None:
                    params[key] = value
            return run, params
        if kind(f) != "run":
            raise WrongFile(f"{path} is not a fallens run file: it has no /run group")
        run = read_run(f["run"])
        params = attrs(f["parameters"]) if "parameters" in f else {}
        box = f.get("particles/pile/box")
        if box is not None and "edges" in box:
            params["width"], params["height"] = (float(x) for x in box["edges"][()])
    return run, params


def save_figure(fig, path, **savefig_args):
    """fig.savefig to path via a temporary name (PATH.partial-<pid>), renamed when whole, so a
    failed write (full disk, bad format) leaves no file; OSError("cannot write PATH: REASON")."""
    tmp = f"{path}.partial-{os.getpid()}"
    fmt = os.path.splitext(path)[1][1:].lower() or None
    try:
        fig.savefig(tmp, format=fmt, **savefig_args)
        os.replace(tmp, path)
    except (OSError, ValueError) as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        reason = e.strerror if isinstance(e, OSError) and e.strerror else error_text(e)
        raise OSError(f"cannot write {path}: {reason}") from None


def save_figures(figures, outdir):
    """Writes each (name, skipped, make) of a plotter's figure list as a PNG in outdir: `make()`
    returns a matplotlib figure; a figure with a `skipped` reason is named and left out. Raises
    OSError("cannot ... PATH: REASON") if outdir or a figure cannot be written; the figures
    written before stay (each is whole)."""
    import matplotlib.pyplot as plt

    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise OSError(f"cannot write to {outdir}: it exists and is not a directory")
    try:
        os.makedirs(outdir, exist_ok=True)
    except OSError as e:
        raise OSError(f"cannot create the output directory {outdir}: {e.strerror or e}") from None
    for name, skipped, make in figures:
        path = os.path.join(outdir, name)
        if skipped:
            print(f"skipped {name}: {skipped}")
            continue
        fig = make()
        try:
            save_figure(fig, path, dpi=150, bbox_inches="tight")
        finally:
            plt.close(fig)
        print(path)
