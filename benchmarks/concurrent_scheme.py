#!/usr/bin/python3
"""The paper's coupled cavity (cases/cavity_beads) in both coupling schemes (issue 18).

One command, one markdown table: wall time of `sphdem-coupler run` for coupling.scheme =
sequential and concurrent on 1 and 2 SPH threads, the concurrent speed-up against sequential on
the same threads, and the accuracy cost of the concurrent scheme against the sequential run of
the same threads and coupling interval: the largest |u - u_seq| / U along the vertical
centreline x = L/2 at the end time (41 points, tools/coupled_figures.centreline) and the largest
bead displacement from the sequential bead path at the end time, in bead diameters.

Usage:
  benchmarks/concurrent_scheme.py [--exe build/coupler/app/sphdem-coupler] [--end 10]
      [--threads 1 2] [--substeps 5] [--fraction lagged] [--out DIR] [--jobs 1]
Runs are one after the other (--jobs 1, the default) so that they do not compete for the cores;
time them on an otherwise idle machine. --substeps N sets coupling.sph_substeps (the coupling
interval is N SPH steps); several values give the accuracy cost over a range of intervals.
"""
import argparse
import concurrent.futures as cf
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
import coupled_figures  # noqa: E402
import sphdem_io as io  # noqa: E402

CASE = os.path.join(ROOT, "cases", "cavity_beads", "cavity_beads.toml")
L, U = 0.01, 0.01


def run(exe, out, scheme, threads, substeps, end, fraction):
    cmd = [exe, "run", CASE, "--out", out, "--end", repr(end), "--threads", str(threads), "--overwrite",
           "--set", f'coupling.scheme="{scheme}"', "--set", f"coupling.sph_substeps={substeps}",
           "--set", f'coupling.concurrent_fraction="{fraction}"', "--set", f"output.interval={end}"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-3000:]}")
    m = re.search(r"worst relative impulse mismatch fluid vs beads per interval: (\S+);", p.stdout)
    c = re.search(r"concurrent scheme: (\d+) interval\(s\) concurrent, (\d+) sequential", p.stdout)
    return {"wall": wall, "mismatch": float(m.group(1)) if m else float("nan"),
            "concurrent": f"{c.group(1)}/{int(c.group(1)) + int(c.group(2))}" if c else "-", "out": out}


def end_state(out):
    files = io.snapshots(out)
    _, u = coupled_figures.centreline(files[-1], L, U)
    steps = sorted(int(f[6:14]) for f in os.listdir(out) if f.startswith("beads_") and f.endswith(".h5"))
    b = io.load_beads(out, steps[-1])
    return u, b["position"], 2 * b["radius"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default=os.path.join(ROOT, "build", "coupler", "app", "sphdem-coupler"))
    ap.add_argument("--end", type=float, default=10.0, help="simulated time [s] (default 10, the paper's)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="SPH threads (default 1 2)")
    ap.add_argument("--substeps", type=int, nargs="+", default=[5], help="coupling.sph_substeps (default 5)")
    ap.add_argument("--fraction", default="lagged", choices=["lagged", "predicted"],
                    help="coupling.concurrent_fraction of the concurrent runs")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "concurrent_scheme"))
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (1 for timings)")
    a = ap.parse_args()
    jobs = [(sc, th, ss) for ss in a.substeps for th in a.threads for sc in ("sequential", "concurrent")]
    res = {}
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        fut = {ex.submit(run, a.exe, os.path.join(a.out, f"{sc}_t{th}_s{ss}"), sc, th, ss, a.end, a.fraction): (sc, th, ss)
               for sc, th, ss in jobs}
        for f in cf.as_completed(fut):
            res[fut[f]] = f.result()
    print(f"cases/cavity_beads to t = {a.end:g} s ({os.cpu_count()} cores; concurrent fluid fraction {a.fraction})\n")
    print("| sph_substeps | SPH threads | scheme | wall [s] | speed-up | concurrent intervals | centreline max abs(du)/U | bead max abs(dx)/d | worst impulse mismatch |")
    print("|---|---|---|---|---|---|---|---|---|")
    for ss in a.substeps:
        for th in a.threads:
            s, c = res[("sequential", th, ss)], res[("concurrent", th, ss)]
            us, xs, d = end_state(s["out"])
            uc, xc, _ = end_state(c["out"])
            du = np.max(np.abs(uc - us))
            dx = np.max(np.linalg.norm(xc - xs, axis=1) / d)
            print(f"| {ss} | {th} | sequential | {s['wall']:.2f} | 1 | - | - | - | {s['mismatch']:.2e} |")
            print(f"| {ss} | {th} | concurrent | {c['wall']:.2f} | {s['wall'] / c['wall']:.3f} | {c['concurrent']} | "
                  f"{du:.2e} | {dx:.2e} | {c['mismatch']:.2e} |")


if __name__ == "__main__":
    main()
