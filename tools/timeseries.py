#!/usr/bin/python3
"""Time series of a run: kinetic energy, speeds and the momentum balance.

  timeseries.py RUN_DIR [--png FILE] [--reference-speed V [--reference-label TEXT]] [--mean-from T]

Coupled runs (RUN_DIR/timeseries.csv of sphdem-coupler, columns in docs/architecture.md, 2D
totals already multiplied by the slab thickness): four panels, (a) kinetic energy of fluid and
beads [J], (b) bead speed: |mean bead velocity| from timeseries.csv, mean and largest |v| of the
beads from the bead snapshots [mm/s], (c) momentum of fluid and beads per component [kg m/s],
(d) the relative fluid-vs-bead impulse mismatch of each coupling interval (the momentum check of
docs/architecture.md, step 9) against the abort tolerance 1e-9.
Single-phase runs (no timeseries.csv): the same quantities of the fluid computed from the
snapshots, (a) kinetic energy, (b) mean and largest fluid speed, (c) fluid momentum (2D: per metre
of depth).
--reference-speed draws a horizontal line in the speed panel (e.g. a terminal velocity);
--mean-from T prints and draws the mean of the plotted bead (or largest fluid) speed over t >= T.
Writes RUN_DIR/timeseries.png unless --png is given; prints the path.
"""
import argparse
import glob
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sphdem_io as io  # noqa: E402

TOLERANCE = 1e-9  # coupling.impulse_tolerance default (docs/architecture.md)


def speed_unit(vmax):
    if vmax >= 0.1:
        return 1.0, "m/s"
    if vmax >= 1e-4:
        return 1e3, "mm/s"
    return 1e6, "µm/s"


def bead_speeds(run_dir):
    """(t, mean |v|, max |v|) over the bead snapshots of a run folder (empty arrays if none)."""
    rows = []
    for f in glob.glob(os.path.join(run_dir, "beads_*.h5")):
        m = re.match(r"beads_(\d+)\.h5$", os.path.basename(f))
        if not m:
            continue
        b = io.load_beads(run_dir, int(m.group(1)))
        if b is not None and len(b["radius"]):
            s = np.linalg.norm(b["velocity"], axis=1)
            rows.append((b["time"], s.mean(), s.max()))
    rows.sort()
    a = np.array(rows) if rows else np.zeros((0, 3))
    return a[:, 0], a[:, 1], a[:, 2]


def fluid_series(run_dir):
    """Per snapshot: t, fluid KE, mean and max |v|, momentum (3 components); dimension."""
    rows, dim = [], 3
    for f in io.snapshots(run_dir):
        d = io.load(f)
        dim = d["dimension"]
        v, m = d["velocity"], d["mass"]
        s = np.linalg.norm(v, axis=1)
        p = (m[:, None] * v).sum(0)
        rows.append([d["time"], 0.5 * (m * s * s).sum(), s.mean(), s.max(), *p])
    return np.array(sorted(rows)), dim


def log_if_wide(ax, *series):
    vals = np.concatenate([np.asarray(s)[np.asarray(s) > 0] for s in series])
    if len(vals) and vals.max() > 100 * vals.min():
        ax.set_yscale("log")
        # Start-up values (KE from rest) would squeeze the rest: show at most 6 decades.
        ax.set_ylim(max(vals.min(), 1e-6 * vals.max()) / 2, 2 * vals.max())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="example: tools/timeseries.py out/settling_sphere "
                                        "--reference-speed 8.05676e-3 --mean-from 0.05")
    ap.add_argument("run_dir", help="run folder (--out of sphdem-coupler or sph)")
    ap.add_argument("--png", default=None, help="output figure (default RUN_DIR/timeseries.png)")
    ap.add_argument("--reference-speed", type=float, default=None, metavar="V",
                    help="reference speed [m/s] drawn in the speed panel")
    ap.add_argument("--reference-label", default="reference", help="legend text of --reference-speed")
    ap.add_argument("--mean-from", type=float, default=None, metavar="T",
                    help="print and draw the mean speed over t >= T [s]")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    ap.add_argument("--title", default=None, help="figure title (default: run folder name)")
    a = ap.parse_args(argv)

    run = io.run_folder(a.run_dir)
    name = os.path.basename(os.path.normpath(run))
    csv = os.path.join(run, "timeseries.csv")
    coupled = os.path.exists(csv)
    if not coupled:
        io.snapshots(run)  # exits with a message naming the folder when it holds none
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    lines = []
    if coupled:
        ts = io.read_timeseries(csv)
        t = ts["t_s"]
        tb, smean, smax = bead_speeds(run)
        has_beads = len(tb) > 0 or np.any(ts["bead_ke_J"] > 0)
        vmean = np.linalg.norm(np.column_stack([ts["bead_vx_mean"], ts["bead_vy_mean"], ts["bead_vz_mean"]]), axis=1)
        fig, ax = plt.subplots(2, 2, figsize=(10, 6.6), layout="constrained")
        ax = ax.ravel()
        ax[0].plot(t, ts["fluid_ke_J"], label="fluid")
        if has_beads:
            ax[0].plot(t, ts["bead_ke_J"], label="beads")
        log_if_wide(ax[0], ts["fluid_ke_J"], ts["bead_ke_J"])
        ax[0].set_ylabel("kinetic energy [J]")
        ax[0].set_title("(a) kinetic energy", fontsize=10)
        ax[0].legend(fontsize=8)
        top = max([vmean.max(), smax.max() if len(smax) else 0.0, a.reference_speed or 0.0])
        vs, vu = speed_unit(top)
        ax[1].plot(t, vmean * vs, label="|mean bead velocity| (timeseries.csv)")
        if len(tb):
            ax[1].plot(tb, smean * vs, "o", ms=3, mfc="none", label="mean bead speed (snapshots)")
            ax[1].plot(tb, smax * vs, "^", ms=3, mfc="none", label="largest bead speed (snapshots)")
        speed_t, speed_y = t, vmean
        ax[1].set_ylabel(f"bead speed [{vu}]")
        ax[1].set_title("(b) bead speed", fontsize=10)
        for k, (c, lab) in enumerate([("x", "x"), ("y", "y"), ("z", "z")]):
            f, b = ts[f"fluid_p{c}"], ts[f"bead_p{c}"]
            if np.any(f != 0) or np.any(b != 0):
                ax[2].plot(t, f, color=f"C{k}", label=f"fluid $p_{lab}$")
                if has_beads:
                    ax[2].plot(t, b, "--", color=f"C{k}", label=f"beads $p_{lab}$")
        ax[2].axhline(0, color="0.7", lw=0.5)
        ax[2].set_ylabel("momentum [kg m/s]")
        ax[2].set_title("(c) momentum of fluid (solid) and beads (dashed)", fontsize=10)
        ax[2].legend(fontsize=8, ncol=2)
        mm = ts["impulse_mismatch"]
        ok = mm > 0
        if np.any(ok):
            ax[3].semilogy(t[ok], mm[ok], ".", ms=2, label="|I_fluid + Σ I_bead| / Σ |I_bead|")
        ax[3].axhline(TOLERANCE, color="r", ls="--", lw=1, label=f"abort tolerance {TOLERANCE:g}")
        ax[3].set_ylim(1e-18, 1e-7)
        ax[3].set_ylabel("relative impulse mismatch [-]")
        ax[3].set_title("(d) momentum check per coupling interval", fontsize=10)
        ax[3].legend(fontsize=8, loc="upper right")
        lines.append(f"{len(t)} rows to t = {t[-1]:.4g} s; final KE fluid {ts['fluid_ke_J'][-1]:.4g} J, "
                     f"beads {ts['bead_ke_J'][-1]:.4g} J; worst impulse mismatch {mm.max():.3g}")
        if not has_beads:
            ax[1].text(0.5, 0.5, "no beads", transform=ax[1].transAxes, ha="center")
    else:
        ser, dim = fluid_series(run)
        t = ser[:, 0]
        per = " per m of depth" if dim == 2 else ""
        fig, ax = plt.subplots(1, 3, figsize=(12, 3.8), layout="constrained")
        ax[0].plot(t, ser[:, 1], ".-")
        log_if_wide(ax[0], ser[:, 1])
        ax[0].set_ylabel("fluid kinetic energy [J/m]" if dim == 2 else "fluid kinetic energy [J]")
        ax[0].set_title("(a) kinetic energy" + per, fontsize=10)
        top = max(ser[:, 3].max(), a.reference_speed or 0.0)
        vs, vu = speed_unit(top)
        ax[1].plot(t, ser[:, 3] * vs, ".-", label="largest fluid speed")
        ax[1].plot(t, ser[:, 2] * vs, ".-", label="mean fluid speed")
        log_if_wide(ax[1], ser[:, 2] * vs, ser[:, 3] * vs)
        speed_t, speed_y = t, ser[:, 3]
        ax[1].set_ylabel(f"fluid speed [{vu}]")
        ax[1].set_title("(b) fluid speed", fontsize=10)
        for k, c in enumerate("xyz"[:dim]):
            ax[2].plot(t, ser[:, 4 + k], ".-", color=f"C{k}", label=f"$p_{c}$")
        ax[2].axhline(0, color="0.7", lw=0.5)
        ax[2].set_ylabel("fluid momentum [kg/s]" if dim == 2 else "fluid momentum [kg m/s]")
        ax[2].set_title("(c) fluid momentum" + per, fontsize=10)
        ax[2].legend(fontsize=8)
        lines.append(f"{len(t)} snapshots to t = {t[-1]:.4g} s; final fluid KE {ser[-1, 1]:.4g} "
                     f"{'J/m' if dim == 2 else 'J'}, largest speed {ser[-1, 3]:.4g} m/s")
    if a.reference_speed is not None:
        ax[1].axhline(a.reference_speed * vs, color="k", ls="--", lw=1,
                      label=f"{a.reference_label}: {a.reference_speed * vs:.4g} {vu}")
    if a.mean_from is not None:
        sel = speed_t >= a.mean_from - 1e-12
        if not np.any(sel):
            raise SystemExit(f"error: --mean-from {a.mean_from:g} s: no data at or after that time "
                             f"(run ends at t = {speed_t[-1]:g} s)")
        mean = float(speed_y[sel].mean())
        ax[1].plot(speed_t[sel], np.full(sel.sum(), mean * vs), "r-", lw=1.5,
                   label=f"mean over t ≥ {a.mean_from:g} s: {mean * vs:.4g} {vu}")
        msg = f"mean speed over t >= {a.mean_from:g} s: {mean:.6g} m/s"
        if a.reference_speed:
            msg += f" ({100 * (mean / a.reference_speed - 1):+.2f} % against {a.reference_speed:.6g} m/s)"
        lines.append(msg)
    ax[1].legend(fontsize=8)
    for x in ax:
        x.set_xlabel("t [s]")
        x.grid(alpha=0.3)
    fig.suptitle(a.title if a.title is not None else
                 f"{name}: {'coupled run (timeseries.csv)' if coupled else 'fluid, from the snapshots'}", fontsize=11)
    png = a.png or os.path.join(run, "timeseries.png")
    io.save_png(fig, png, a.dpi)
    for l in lines:
        print(l)
    print(png)


if __name__ == "__main__":
    main()
