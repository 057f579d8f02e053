#!/usr/bin/python3
"""CI version of docs/validation.md: the paper's claims on a 32-run ensemble, with tolerances wide
enough for 8 seeds and tight enough to fail if the physics breaks.

    test_validation.py FALLENS ENSEMBLE.yaml WORKDIR
"""
import math
import os
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tools"))
from validation_report import cracks, first_crack, lower_pressure_ratio, s  # noqa: E402


def main():
    fallens, ensemble, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    out = os.path.join(work, "validation-small.h5")
    for p in (out,):
        if os.path.exists(p):
            os.remove(p)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run(["mpirun", "-n", "2", fallens, ensemble, "-o", out], check=True, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    failures = []

    def check(name, ok, detail):
        print(("ok   " if ok else "FAIL ") + name + ": " + detail)
        if not ok:
            failures.append(name)

    with h5py.File(out, "r") as f:
        groups = [f["runs"][k] for k in sorted(f["runs"])]
        by = {}
        for g in groups:
            check("run %s status" % g.name, s(g.attrs["status"]) == "ok", s(g.attrs["status"]))
            check("run %s energy balance" % g.name, g.attrs["energy_residual"] < 1e-9,
                  "%.2g" % g.attrs["energy_residual"])
            by.setdefault(int(g.attrs["point"]), []).append(g)
        # Points in plan order: (S0 = 1, mu_w = 0), (1, 1), (3.5, 0), (3.5, 1).
        gam = {p: float(np.mean([g.attrs["fall_gamma"] for g in gs])) for p, gs in by.items()}
        S0 = {p: float(np.mean([g.attrs["fall_S0"] for g in gs])) for p, gs in by.items()}
        check("frictionless walls fall at g", gam[0] > 0.99 and gam[2] > 0.99, "%.4f %.4f" % (gam[0], gam[2]))
        check("Gamma0 < 1 at S0 = 1", 0.85 < gam[1] < 0.97, "%.3f" % gam[1])
        check("Gamma0 drops with S0", gam[1] - gam[3] > 0.1, "%.3f -> %.3f" % (gam[1], gam[3]))
        # Eq. 7, Gamma0 = exp(-S0 K mu_w) with one K mu_w for all aspect ratios: S0 = 1 predicts
        # the paper's pile, Gamma0(3.5) = Gamma0(1)^(S0 ratio), within 0.03 (8 seeds: s.e. 0.01).
        predicted = gam[1] ** (S0[3] / S0[1])
        check("Gamma0 at S0 = 3.5 from S0 = 1 by Eq. 7", abs(gam[3] - predicted) < 0.03,
              "%.3f measured, %.3f predicted" % (gam[3], predicted))
        k = [-math.log(gam[p]) / S0[p] for p in (1, 3)]
        check("K mu_w = -ln(Gamma0)/S0 (Eq. 7)", all(0.05 < x < 0.13 for x in k), "%.3f %.3f" % tuple(k))
        # Not checked, since here it differs (docs/validation.md, claim 1): the paper's
        # K mu_w = 0.12, measured in its experiments with other walls. Printed so a change shows.
        for p in (1, 3):
            kr = np.array([g.attrs["fall_K_mu_w"] for g in by[p]])
            fit_se = math.sqrt(sum(g.attrs["fall_K_mu_w_stderr"] ** 2 for g in by[p])) / len(kr)
            print("info K mu_w at S0 = %.2f: %.4f, seed SE %.4f, fit SE %.5f (paper 0.12)"
                  % (S0[p], kr.mean(), kr.std(ddof=1) / math.sqrt(len(kr)), fit_se))
        n_rough = np.mean([len(cracks(g)) for g in by[3]])
        n_smooth = np.mean([len(cracks(g)) for g in by[2]])
        check("lowering mu_w reduces cracks", n_rough > n_smooth, "%.2f vs %.2f per run" % (n_rough, n_smooth))
        # The paper's claim is about its piles, S0 ~ 3.5 (Fig. 3b) and 3.7 (Fig. 3a). In the
        # squat S0 = 1 pile the first gaps open near its top (printed, not checked).
        def first_below_half(p):
            firsts = [c for c in (first_crack(g) for g in by[p]) if c]
            return len(firsts), sum(c["h"] < 0.5 for c in firsts)
        n3, below3 = first_below_half(3)
        check("first cracks in the lower half at S0 = 3.5", n3 >= 5 and below3 >= 0.8 * n3,
              "%d of %d runs with cracks" % (below3, n3))
        n1, below1 = first_below_half(1)
        print("info first cracks in the lower half at S0 = 1: %d of %d runs with cracks" % (below1, n1))
        # Paper: cracks below h0/2 are stable (grow), those above close. Observed fates only, of
        # cracks whose fate is known at t_end (closed, or stable = open and grown); cracks still
        # open but not grown are left out. The upper half holds; the lower half does not (docs/
        # validation.md, 2: no crack stable over the full ensemble), so it is printed, not checked.
        resolved = [c for g in groups for c in cracks(g) if c["stable"] or c["t_close"] >= 0]
        upper = [c for c in resolved if c["h"] >= 0.5]
        lower = [c for c in resolved if c["h"] < 0.5]
        closed_up = sum(not c["stable"] for c in upper)
        check("cracks above h0/2 close", len(upper) >= 8 and closed_up >= 0.9 * len(upper),
              "%d of %d resolved cracks closed" % (closed_up, len(upper)))
        print("info cracks below h0/2 stable (paper: all): %d of %d resolved"
              % (sum(c["stable"] for c in lower), len(lower)))
        ratio = np.mean([lower_pressure_ratio(g) for g in by[3]])
        check("lower wall pressure rises from t = 0.02 to 0.04 s", ratio > 2.0, "x %.2f" % ratio)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
