#!/usr/bin/env python3
"""Figure of the hindered-settling sweep (README): left, the settling velocity relative to the
zero-volume-flux frame against time for each phi, over the closure's prediction; right, the
measured mean against phi with the closure (at eps = 1 - phi and at the fluid fraction the
coupler reports at the beads) and Richardson-Zaki with the Garside-Al-Dibouni exponent.

  plot.py SWEEP_OUT SWEEP_CSV FIGURE.png      (SWEEP_OUT: the --out folder of sweep.py)
"""
import csv
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sweep  # noqa: E402


def main(out, table, png):
    rows = list(csv.DictReader(open(table)))
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for r in rows:
        phi = float(r["phi"])
        d = os.path.join(out, f"phi{phi:g}")
        ts = list(csv.DictReader(l for l in open(os.path.join(d, "timeseries.csv")) if not l.startswith("#")))
        t = np.array([float(x["t_s"]) for x in ts])
        vb = np.array([float(x["bead_vz_mean"]) for x in ts])
        pf = np.array([float(x["fluid_pz"]) for x in ts])
        eps = float(r["eps"])
        mf = float(r["fluid_mass_over_rho_eps_v"]) * sweep.RHO_F * eps * (float(r["box_over_d"]) * sweep.D) ** 3
        vs = eps * (pf / mf - vb)
        a.plot(t, vs / float(r["closure"]), label=f"φ = {phi:g}")
    a.axhline(1.0, color="k", lw=0.5)
    a.set_xlabel("t [s]")
    a.set_ylabel("v_s / closure (ε = 1 − φ)")
    a.set_ylim(0, 1.1)
    a.legend(fontsize=8)
    phis = np.linspace(0.0, 0.45, 91)
    law = rows[0].get("law", "dalla_valle_di_felice_1994") if rows else "dalla_valle_di_felice_1994"
    b.plot(phis, [sweep.closure_velocity(law, 1 - p) * 1e3 for p in phis], "k-", label="closure, ε = 1 − φ")
    b.plot(phis, [sweep.richardson_zaki(law, 1 - p)[0] * 1e3 for p in phis], "k--",
           label="Richardson–Zaki, Garside–Al-Dibouni n")
    b.plot([float(r["phi"]) for r in rows], [float(r["closure_at_eps_b"]) * 1e3 for r in rows], "s", mfc="none",
           color="C1", label="closure at the beads' ε_b")
    b.plot([float(r["phi"]) for r in rows], [float(r["v_s"]) * 1e3 for r in rows], "o", color="C0",
           label="measured (YADE, ≥ 1000 beads)")
    b.set_xlabel("φ")
    b.set_ylabel("v_s [mm/s]")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main(*sys.argv[1:4])
