#!/usr/bin/python3
"""Surge front of a dam-break run against Martin & Moyce (1952).

Usage: tools/dam_break.py RUN_DIR [--a 0.05715] [--g 9.81] [--png FILE]

The front is the largest x of the fluid particles plus half a spacing (the particle's extent),
Z = x_front / a, at T = t sqrt(2 g / a); interpolated in time between snapshots at the tabulated
T of ../shared/reference/dambreak_martin_moyce_table2_surge.csv (column T_ocellaris), and compared
with the tabulated Z. Prints the relative errors and writes a PNG.
"""
import argparse
import csv
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import sphdem_io as io  # noqa: E402

REF = os.environ.get("SPHDEM_REFERENCE", os.path.join(HERE, "..", "..", "shared", "reference"))


def reference():
    with open(os.path.join(REF, "dambreak_martin_moyce_table2_surge.csv")) as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    return np.array([float(r["T_ocellaris"]) for r in rows]), np.array([float(r["Z"]) for r in rows])


def front(run_dir, a, g):
    files = io.snapshots(run_dir)
    if not files:
        raise SystemExit(f"dam_break.py: error: no snapshots in '{run_dir}'")
    T, Z = [], []
    for f in files:
        s = io.load(f)
        x = s["position"][:, 0]
        dx = np.sqrt(np.median(s["mass"]) / 1000.0) if s["position"].shape[1] else 0.0
        T.append(s["time"] * np.sqrt(2 * g / a))
        Z.append((x.max() + 0.5 * dx) / a)
    return np.array(T), np.array(Z)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--a", type=float, default=0.05715, help="initial column width [m]")
    ap.add_argument("--g", type=float, default=9.81, help="gravity [m/s^2]")
    ap.add_argument("--png", default=None)
    a = ap.parse_args()
    if not os.path.isdir(a.run_dir):
        raise SystemExit(f"dam_break.py: error: run folder '{a.run_dir}' does not exist")
    T, Z = front(a.run_dir, a.a, a.g)
    Tr, Zr = reference()
    sel = Tr <= T.max() + 1e-9
    Zs = np.interp(Tr[sel], T, Z)
    err = Zs / Zr[sel] - 1
    print("T      Z(ref)  Z(sphdem)  error")
    for t, zr, z, e in zip(Tr[sel], Zr[sel], Zs, err):
        print(f"{t:5.2f}  {zr:5.2f}   {z:6.3f}   {100 * e:+5.1f} %")
    print(f"worst relative front error {100 * np.abs(err).max():.1f} % over {sel.sum()} tabulated times")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.6), dpi=110)
    ax.plot(Tr, Zr, "ko", label="Martin & Moyce (1952)")
    ax.plot(T, Z, "-", label="sphdem")
    ax.set_xlabel(r"$T = t\,\sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = z/a$ (surge front)")
    ax.legend()
    fig.tight_layout()
    png = a.png or os.path.join(a.run_dir, "dam_break.png")
    fig.savefig(png)
    print(f"figure: {png}")


if __name__ == "__main__":
    main()
