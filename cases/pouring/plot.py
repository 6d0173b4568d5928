"""Figure and numbers of cases/pouring from a finished run folder: bead count over time and the
momentum balance per interval (timeseries.csv), the beads' height distribution in three bead
snapshots, and a side view of the last one.
usage: /usr/bin/python3 cases/pouring/plot.py RUN_FOLDER PNG"""
import glob
import os
import sys

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

run, png = sys.argv[1], sys.argv[2]
lines = [l for l in open(os.path.join(run, "timeseries.csv")) if not l.startswith("#")]
ts = np.genfromtxt(lines, delimiter=",", names=True)
snaps = sorted(glob.glob(os.path.join(run, "beads_*.h5")))
fig, (a, b, c) = plt.subplots(1, 3, figsize=(14, 4.2))
a.plot(ts["t_s"], ts["n_beads"], "-", color="C0")
a.set_xlabel("t [s]")
a.set_ylabel("coupled beads", color="C0")
a2 = a.twinx()
a2.semilogy(ts["t_s"], np.maximum(ts["impulse_mismatch"], 1e-18), ".", ms=2, color="C3")
a2.set_ylabel("|I_fluid + I_beads| / sum |I_bead| per interval", color="C3")
a.set_title("bead count and momentum balance")
picks = [snaps[len(snaps) // 4], snaps[len(snaps) // 2], snaps[-1]] if len(snaps) >= 3 else snaps
for f in picks:
    with h5py.File(f, "r") as h:
        z = h["beads/position"][:, 2] if h["beads/position"].shape[0] else np.zeros(0)
        t = h.attrs["time"]
    b.hist(1e3 * z, bins=np.linspace(0, 40, 81), histtype="step", label=f"t = {t:.2f} s ({len(z)} beads)")
b.axvline(20, color="0.5", lw=0.8, ls="--")
b.text(20.5, b.get_ylim()[1] * 0.9, "water surface", fontsize=8, color="0.4")
b.set_xlabel("bead height z [mm]")
b.set_ylabel("beads per 0.5 mm")
b.legend(fontsize=8)
b.set_title("height distribution")
with h5py.File(snaps[-1], "r") as h:
    x = h["beads/position"][()]
    t = h.attrs["time"]
c.scatter(1e3 * x[:, 0], 1e3 * x[:, 2], s=2, c=1e3 * x[:, 1], cmap="viridis")
c.axhline(20, color="0.5", lw=0.8, ls="--")
c.set_xlim(0, 20)
c.set_ylim(0, 40)
c.set_aspect("equal")
c.set_xlabel("x [mm]")
c.set_ylabel("z [mm]")
c.set_title(f"side view at t = {t:.2f} s (colour: y)")
fig.tight_layout()
fig.savefig(png, dpi=100)
print(f"{len(ts)} rows, final n_beads {int(ts['n_beads'][-1])}, worst mismatch {np.max(ts['impulse_mismatch']):.3g}; "
      f"{png}")
