#!/usr/bin/env python3
"""Figure of the minimum-fluidisation sweep (README): superficial velocity against the imposed
pressure gradient over the bed's buoyant weight, measured (filled: bed on the floor, open: bed
lifted), Ergun (1952) at the bed's eps, and the held-bed model of the coupler's drag update before its a_o
had the contact acceleration (coupling.drag_other_acceleration = false).

  plot.py SWEEP_CSV FIGURE.png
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

rows = list(csv.DictReader(open(sys.argv[1])))
gw = (1 - sweep.EPS) * (sweep.RHO_P - sweep.RHO_F) * sweep.G
dt = float(rows[0]["dt_couple"])
r = np.linspace(0.3, 1.15, 100)
fig, ax = plt.subplots(figsize=(6, 4.2))
ax.plot(r, [sweep.ergun_u(x * gw) * 1e3 for x in r], "k-", label="Ergun (1952), ε = 1 − π/6")
rh = r[r <= 1.0]
ax.plot(rh, [sweep.held_bed_u(x * gw, dt) * 1e3 for x in rh], "C1--",
        label=f"before the fix: a_o without contacts (held-bed model, Δt = {dt * 1e3:.2f} ms)")
ax.axvline(1.0, color="0.5", lw=0.7)
ax.axhline(sweep.ergun_u(gw) * 1e3, color="0.5", lw=0.7, ls=":")
for q in rows:
    lifted = q["lifted"] == "True"
    ax.plot(float(q["ratio"]), float(q["U"]) * 1e3, "o", color="C0", mfc="none" if lifted else "C0")
ax.plot([], [], "o", color="C0", label="measured, bed on the floor")
ax.plot([], [], "o", color="C0", mfc="none", label="measured, bed lifted (accelerating)")
ax.set_xlabel("imposed pressure gradient G / bed buoyant weight G_w")
ax.set_ylabel("superficial velocity U [mm/s]")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
print(f"wrote {sys.argv[2]}")
