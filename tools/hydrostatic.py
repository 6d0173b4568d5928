#!/usr/bin/python3
"""Water at rest in a tank (cases/hydrostatic_2d, cases/hydrostatic_3d): pressure against
ρ g depth, and the spurious speeds over time.

  hydrostatic.py RUN_DIR [--time T] [--png FILE] [--rho 1000] [--g 9.81] [--h-over-dx 1.0]

The vertical axis is the last one (y in 2D, z in 3D); the still-water depth H is the top of the
fluid at t = 0 (highest particle + dx/2). Three panels: (a) the pressure of every fluid particle
at time T (default: the last snapshot) against ρ g (H − z); (b) its relative deviation in %
for particles deeper than 3 h (the cases' acceptance: within 2 %); (c) the largest fluid speed
over time in units of √(gH) (acceptance: below 1e-3 after settling). Prints the same numbers;
writes RUN_DIR/hydrostatic.png unless --png is given.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sphdem_io as io  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="example: tools/hydrostatic.py out/tank2d")
    ap.add_argument("run_dir", help="run folder (--out of sph run)")
    ap.add_argument("--time", type=float, default=None, help="time [s] of panels (a), (b) (default: last snapshot)")
    ap.add_argument("--png", default=None, help="output figure (default RUN_DIR/hydrostatic.png)")
    ap.add_argument("--rho", type=float, default=1000.0, help="reference density [kg/m^3] (default 1000)")
    ap.add_argument("--g", type=float, default=9.81, help="gravity [m/s^2] (default 9.81)")
    ap.add_argument("--h-over-dx", type=float, default=1.0, help="h / dx of the run, for the 3 h surface band (default 1.0)")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    a = ap.parse_args(argv)

    files = io.snapshots(a.run_dir)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    d0 = io.load(files[0])
    dim = d0["dimension"]
    zc = dim - 1
    dx = float(np.median(d0["mass"] / d0["density"]) ** (1.0 / dim))
    H = float(d0["position"][:, zc].max() + 0.5 * dx)
    h = a.h_over_dx * dx
    f, tf = io.nearest_snapshots(files, [a.time])[0] if a.time is not None else (files[-1], io.snapshot_time(files[-1]))
    d = io.load(f)
    z, p = d["position"][:, zc], d["pressure"]
    depth = H - z
    exact = a.rho * a.g * depth
    deep = depth > 3 * h
    rel = (p[deep] - exact[deep]) / exact[deep]
    t_all, vmax = [], []
    for g in files:
        s = io.load(g)
        t_all.append(s["time"])
        vmax.append(np.linalg.norm(s["velocity"], axis=1).max())
    vref = np.sqrt(a.g * H)
    vmax = np.array(vmax) / vref

    fig, ax = plt.subplots(1, 3, figsize=(12, 3.9), layout="constrained")
    zn = "yz"[dim - 2]
    ax[0].plot(p / 1e3, z, ".", ms=2, alpha=0.5, label=f"SPH particles, t = {tf:.3g} s")
    zz = np.linspace(0, H, 50)
    ax[0].plot(a.rho * a.g * (H - zz) / 1e3, zz, "k-", lw=1, label="ρ g (H − %s)" % zn)
    ax[0].axhline(H - 3 * h, color="0.6", ls=":", lw=1, label="3 h below the surface")
    ax[0].set_xlabel("p [kPa]")
    ax[0].set_ylabel(f"{zn} [m]")
    ax[0].set_title(f"(a) pressure, H = {H:.3g} m, dx = {dx:.3g} m", fontsize=10)
    ax[0].legend(fontsize=8)
    ax[1].plot(100 * rel, depth[deep], ".", ms=2, alpha=0.5)
    ax[1].axvspan(-2, 2, color="g", alpha=0.08, label="±2 %")
    ax[1].axvline(0, color="k", lw=0.5)
    ax[1].invert_yaxis()
    ax[1].set_xlabel("(p − ρ g depth) / (ρ g depth) [%]")
    ax[1].set_ylabel("depth [m]")
    ax[1].set_title(f"(b) deviation deeper than 3 h: worst {100 * np.abs(rel).max():.2f} %", fontsize=10)
    ax[1].legend(fontsize=8)
    moving = vmax > 0  # the start from rest is not drawn on the log axis
    ax[2].semilogy(np.array(t_all)[moving], vmax[moving], ".-", label="largest fluid speed")
    ax[2].axhline(1e-3, color="r", ls="--", lw=1, label="1e-3 √(gH)")
    ax[2].set_ylim(max(vmax[moving].min() / 2 if np.any(moving) else 1e-6, 1e-7), 2 * max(vmax.max(), 1e-3))
    ax[2].set_xlim(0, max(t_all) * 1.02 if max(t_all) > 0 else 1)
    lo, hi = ax[2].get_ylim()
    ticks = [m * 10.0 ** e for e in range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1)
             for m in (1, 2, 5) if lo <= m * 10.0 ** e <= hi]
    ax[2].set_yticks(ticks, [f"{v:g}" for v in ticks])
    ax[2].minorticks_off()
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("|v|max / √(gH) [-]")
    ax[2].set_title(f"(c) spurious speed, √(gH) = {vref:.3g} m/s", fontsize=10)
    ax[2].legend(fontsize=8)
    for x in ax:
        x.grid(alpha=0.3)
    fig.suptitle(f"{os.path.basename(os.path.normpath(a.run_dir))}: {dim}D tank at rest, "
                 f"{len(d['position'])} fluid particles", fontsize=11)
    png = a.png or os.path.join(a.run_dir, "hydrostatic.png")
    io.save_png(fig, png, a.dpi)
    print(f"t = {tf:.4g} s, H = {H:.4g} m, dx = {dx:.4g} m: worst pressure deviation deeper than 3 h "
          f"{100 * np.abs(rel).max():.3f} % of ρ g depth ({deep.sum()} particles); largest speed "
          f"{vmax[-1]:.3g} √(gH) at t = {t_all[-1]:.4g} s (peak after t = 0: {vmax[1:].max() if len(vmax) > 1 else vmax[0]:.3g})")
    print(png)


if __name__ == "__main__":
    main()
