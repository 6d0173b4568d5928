#!/usr/bin/python3
"""Figures of a coupled run (sphdem-coupler output): particle/bead snapshots and centreline profiles.

  coupled_figures.py RUN_DIR [--times 0.05 0.25 0.5 1 5 10] [--single-phase CAVITY_RUN_DIR]
                     [--prefix fig] [--lid 0.01] [--length 0.01]
                     [--png-snapshots FILE] [--png-centreline FILE]

Writes RUN_DIR/<prefix>_snapshots.png (paper Fig. 2: fluid particles coloured by |v|/U with
velocity arrows, beads drawn to scale, walls grey; drawn with tools/snapshot.py's panels) and,
for a cavity, RUN_DIR/<prefix>_centreline.png (paper Fig. 3: u/U along x = L/2 at the chosen
times against the single-phase steady profile). Prints the paths.
For other times, fields or a single panel use tools/snapshot.py; for the centreline errors
against Ghia et al. tools/cavity_profiles.py; for energies and momenta tools/timeseries.py.
"""
import argparse
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import snapshot  # noqa: E402
import sphdem_io as io  # noqa: E402


def centreline(path, length, lid, n=41):
    """u / U along x = L/2 (Shepard kernel average over fluid and wall particles, the walls with
    their no-slip mirror velocity as in cavity_profiles.py)."""
    d, w = io.load(path), io.load(path, "wall")
    pos = np.vstack([d["position"][:, :2], w["position"][:, :2]])
    vel = np.vstack([d["velocity"][:, :2], w["velocity"][:, :2]])
    vol = np.concatenate([d["mass"] / d["density"], w["mass"] / w["density"]])
    h = float(np.sqrt(np.median(d["mass"] / d["density"])))  # one particle spacing
    y = np.linspace(0.5 * h, length - 0.5 * h, n)
    pts = np.c_[np.full(n, 0.5 * length), y]
    u = io.interpolate(pts, pos, vol, vel[:, 0], h)
    return y / length, u / lid


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="run folder of sphdem-coupler")
    ap.add_argument("--times", type=float, nargs="+", default=[0.05, 0.25, 0.5, 1.0, 5.0, 10.0],
                    help="snapshot times [s] (nearest snapshot each; default the paper's Fig. 2 times)")
    ap.add_argument("--single-phase", default=None, help="run folder of cases/cavity (steady profile)")
    ap.add_argument("--prefix", default="fig", help="file name prefix (default fig)")
    ap.add_argument("--lid", type=float, default=0.01, help="lid speed U [m/s] (colour scale and v_x / U)")
    ap.add_argument("--length", type=float, default=0.01, help="cavity side L [m]")
    ap.add_argument("--no-centreline", action="store_true", help="only the snapshot figure")
    ap.add_argument("--png-snapshots", default=None, help="snapshot figure (default RUN_DIR/<prefix>_snapshots.png)")
    ap.add_argument("--png-centreline", default=None, help="centreline figure (default RUN_DIR/<prefix>_centreline.png)")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNGs (default 110)")
    a = ap.parse_args()
    files = io.snapshots(a.run_dir)
    L = a.length
    picks = io.nearest_snapshots(files, a.times)
    panels = [snapshot.panel_data(a.run_dir, f, "speed", None) for f, _ in picks]
    nt = len(panels)
    cols = min(3, nt)
    rows = (nt + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols + 1.0, 3.5 * rows + 0.4), squeeze=False,
                             layout="constrained")
    for p in panels:
        p["cf"] = p["cf"] / a.lid
    norm = Normalize(0.0, 1.0)
    fl = None
    for k, p in enumerate(panels):
        # Arrows: a speed of 0.25 U spans 1.2 particle spacings in every panel.
        fl = snapshot.draw_panel(axes[k // cols][k % cols], p, norm, "viridis", 1e3, "mm", arrows=True,
                                 vscale=0.25 * a.lid)
    for k in range(nt, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.colorbar(fl, ax=axes.ravel().tolist(), shrink=0.8, label="|v| / U")
    fig.suptitle(f"{os.path.basename(os.path.normpath(a.run_dir))}: fluid particles (colour |v|/U, "
                 "arrows velocity), beads to scale (red), walls grey", fontsize=10)
    out1 = a.png_snapshots or os.path.join(a.run_dir, f"{a.prefix}_snapshots.png")
    io.save_png(fig, out1, a.dpi)
    print(out1)
    if a.no_centreline:
        return
    fig, ax = plt.subplots(figsize=(5.5, 5), layout="constrained")
    if a.single_phase:
        f = io.snapshots(a.single_phase)[-1]
        ys, us = centreline(f, L, a.lid)
        ax.plot(us, ys, "k-", lw=2, label=f"single phase, t = {io.snapshot_time(f):.3g} s (steady)")
    marks = "os^vD<>p"
    for k, (f, tf) in enumerate(picks):
        ys, us = centreline(f, L, a.lid)
        ax.plot(us, ys, marks[k % len(marks)], ms=4, mfc="none", label=f"with beads, t = {tf:.3g} s")
    ax.axvline(0, color="0.7", lw=0.5)
    ax.set_xlabel("$v_x^* = v_x / v_t$")
    ax.set_ylabel("$y^* = y / L$")
    ax.set_title("Centreline x = L/2 (paper Fig. 3)")
    ax.legend(fontsize=7)
    out2 = a.png_centreline or os.path.join(a.run_dir, f"{a.prefix}_centreline.png")
    io.save_png(fig, out2, a.dpi)
    print(out2)


if __name__ == "__main__":
    main()
