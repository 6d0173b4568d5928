#!/usr/bin/python3
"""Run time against error: resolution and scheme sweeps of the cavity (Re = 100) and the
Taylor-Green vortex (Re = 100), with PySPH's cavity in the same run.

Each run is single-threaded; its CPU time is the child's user + system time. Cavity errors are the
RMS of u and v against the `*_fd_richardson` columns (the last second averaged,
tools/cavity_profiles.py); Taylor-Green errors are the worst relative kinetic-energy error over
the snapshots (tools/taylor_green.py). A run that blows up is kept as a row with its message.
Writes a CSV and a PNG (error against CPU time, log-log) and prints the observed order of
convergence of each series (least-squares slope of log error against log N).

The coupled settling sphere (one d = 100 um glass bead in water, cases/settling_sphere, YADE on
the DEM side) is swept over the SPH spacing; its error is the relative terminal-velocity error
against Schiller-Naumann (8.05676 mm/s), and its CPU time includes the YADE process.
Every row also has the wall time.

The single-bead settling sweep of issue 17 (benchmarks/settling_sweep.py: one d = 0.5 mm bead,
YADE, drag dalla_valle_di_felice_1994, fluid without gravity) is run over dx/d at the given
Re_p, in 2D (slab d) and 3D, with coupling.undisturbed_velocity = none and filtered_oseen_modes;
its error is the relative terminal-velocity error against the force balance of the same law, its
CPU time the coupler's and YADE's (one SPH thread). Second figure (--bead-png): error against
dx/d and against CPU time. --only bead_sweep runs this part alone.

Usage: benchmarks/sweep_accuracy.py [--nx 20 30 40 50 70 100] [--schemes tvf_edac tvf_eos]
                                    [--pysph-nx 25 50 100] [--tg-nx 25 50 100] [--end 10]
                                    [--settle-dx 2e-3 1e-3 5e-4 2.5e-4] [--csv FILE] [--png FILE]
                                    [--bead-ratios 1.5 2 3 4 6 10] [--bead-re 10] [--bead-dims 2 3]
                                    [--bead-csv FILE] [--bead-png FILE]
                                    [--only cavity pysph taylor_green settling_sphere bead_sweep]
"""
import argparse
import csv
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, HERE)
import cavity_profiles  # noqa: E402
import settling_sweep  # noqa: E402
import taylor_green  # noqa: E402
from compare_cavity_peers import run_pysph  # noqa: E402

SCHEMES = {  # name -> case overrides (cases/cavity/cavity.toml is TVF + EDAC)
    "tvf_edac": [],
    "tvf_eos": ["sph.pressure=\"eos\""],
    "tvf_edac_h1": ["sph.h_over_dx=1.0"],
}


def cpu_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_sph(sph, case, sets, out, end):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    args = [sph, "run", case, "--out", out, "--end", str(end), "-q"]
    for s in sets:
        args += ["--set", s]
    c0, w0 = cpu_children(), time.perf_counter()
    p = subprocess.run(args, env=env, capture_output=True, text=True)
    return cpu_children() - c0, time.perf_counter() - w0, p.returncode, p.stderr.strip()


V_SETTLE = 8.05676e-3  # m/s, Schiller-Naumann, water row of sedimentation_terminal_velocity.csv


def run_settling(coupler, dx, out):
    """Coupled settling sphere at SPH spacing dx: (cpu, wall, relative error, note)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    args = [coupler, "run", os.path.join(ROOT, "cases/settling_sphere/settling_sphere.toml"), "--out", out,
            "-q", "--set", f"sph.spacing={dx!r}"]
    c0, w0 = cpu_children(), time.perf_counter()
    p = subprocess.run(args, env=env, capture_output=True, text=True)
    cpu, wall = cpu_children() - c0, time.perf_counter() - w0
    if p.returncode != 0:
        return cpu, wall, float("nan"), (p.stderr.strip().splitlines() or [f"exit {p.returncode}"])[-1]
    with open(os.path.join(out, "timeseries.csv")) as f:
        next(f)  # comment line
        rows = [r for r in csv.DictReader(f) if float(r["t_s"]) >= 0.05]
    v = sum(abs(float(r["bead_vy_mean"])) for r in rows) / len(rows)
    return cpu, wall, abs(v / V_SETTLE - 1.0), ""


def run_bead_sweep(a, tmp):
    """Single-bead settling over dx/d, correction off and on: rows with CPU time and error."""
    rows = []
    for dim in a.bead_dims:
        for re in a.bead_re:
            for method in ("none", "filtered_oseen_modes"):
                for r in a.bead_ratios:
                    c0, w0 = cpu_children(), time.perf_counter()
                    row = settling_sweep.run_cell(a.coupler, os.path.join(tmp, f"bead_{method}"), dim, r, re,
                                                  [f'coupling.undisturbed_velocity="{method}"',
                                                   "coupling.dem_start_timeout=600"])  # YADE import on a loaded machine
                    cpu, wall = cpu_children() - c0, time.perf_counter() - w0
                    out = dict(dim=dim, re_target=re, ratio=r, method=method, cpu_s=cpu, wall_s=wall,
                               err_pct=row.get("err_pct", float("nan")), approach_pct=row.get("approach_pct", float("nan")),
                               n_fluid=row["n_w"] ** (dim - 1) * row["n_h"], note=row.get("error", "")[-200:])
                    rows.append(out)
                    print(f"bead sweep {dim}D Re_p ~ {re:g} dx/d = {r:g} {method}: {cpu:.1f} s CPU, {wall:.1f} s wall, "
                          f"error {out['err_pct']:+.2f} % (approach {out['approach_pct']:.2f} %) {out['note']}", flush=True)
    return rows


def plot_bead_sweep(rows, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(12, 4.8), dpi=100)
    keys = sorted({(r["dim"], r["re_target"], r["method"]) for r in rows})
    for dim, re, method in keys:
        rs = [r for r in rows if (r["dim"], r["re_target"], r["method"]) == (dim, re, method) and math.isfinite(r["err_pct"])]
        style = ("-" if method != "none" else "--") + ("o" if dim == 2 else "s")
        lab = f"{dim}D Re_p {re:g}, {'corrected' if method != 'none' else 'uncorrected'}"
        axs[0].loglog([r["ratio"] for r in rs], [max(abs(r["err_pct"]), 1e-3) for r in rs], style, label=lab)
        axs[1].loglog([r["cpu_s"] for r in rs], [max(abs(r["err_pct"]), 1e-3) for r in rs], style, label=lab)
        for r in rs:
            axs[1].annotate(f"{r['ratio']:g}", (r["cpu_s"], max(abs(r["err_pct"]), 1e-3)), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
    for ax in axs:
        ax.axhline(2.0, color="k", lw=0.8, ls=":")
        ax.set_ylabel("|terminal-velocity error| [%] (force balance of the same law)")
        ax.grid(True, which="both", alpha=0.3)
    axs[0].set_xlabel("SPH spacing dx / bead diameter d")
    axs[1].set_xlabel("CPU time of the run (coupler + YADE, one SPH thread) [s]; labels: dx/d")
    axs[0].legend(fontsize=7)
    axs[0].set_title("single bead settling: error against resolution")
    axs[1].set_title("error against CPU time (dotted: the issue's 2 %)")
    fig.tight_layout()
    fig.savefig(png)


def slope(ns, errs):
    pts = [(math.log(n), math.log(e)) for n, e in zip(ns, errs) if e and e > 0 and math.isfinite(e)]
    if len(pts) < 2:
        return float("nan")
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    return -sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, nargs="+", default=[20, 30, 40, 50, 70, 100])
    ap.add_argument("--schemes", nargs="+", default=list(SCHEMES), choices=list(SCHEMES))
    ap.add_argument("--pysph-nx", type=int, nargs="*", default=[25, 50, 100])
    ap.add_argument("--tg-nx", type=int, nargs="*", default=[25, 50, 100])
    ap.add_argument("--settle-dx", type=float, nargs="*", default=[2e-3, 1e-3, 5e-4, 2.5e-4],
                    help="SPH spacings of the coupled settling sphere [m]")
    ap.add_argument("--end", type=float, default=10.0, help="cavity end time [s]")
    ap.add_argument("--bead-ratios", type=float, nargs="*", default=[1.5, 2, 3, 4, 6, 10],
                    help="dx/d of the single-bead settling sweep")
    ap.add_argument("--bead-re", type=float, nargs="+", default=[10.0], help="Re_p of the single-bead sweep")
    ap.add_argument("--bead-dims", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--bead-csv", default=os.path.join(HERE, "results", "sweep_accuracy_settling.csv"))
    ap.add_argument("--bead-png", default=os.path.join(HERE, "results", "sweep_accuracy_settling.png"))
    parts = ["cavity", "pysph", "taylor_green", "settling_sphere", "bead_sweep"]
    ap.add_argument("--only", nargs="+", choices=parts, default=parts, help="run only these parts")
    ap.add_argument("--sph", default=os.path.join(ROOT, "build", "sph_engine", "sph"))
    ap.add_argument("--coupler", default=os.path.join(ROOT, "build", "coupler", "app", "sphdem-coupler"))
    ap.add_argument("--csv", default=os.path.join(HERE, "results", "sweep_accuracy.csv"))
    ap.add_argument("--png", default=os.path.join(HERE, "results", "sweep_accuracy.png"))
    a = ap.parse_args()
    if "cavity" not in a.only:
        a.schemes = []
    if "pysph" not in a.only:
        a.pysph_nx = []
    if "taylor_green" not in a.only:
        a.tg_nx = []
    if "settling_sphere" not in a.only:
        a.settle_dx = []
    if "bead_sweep" not in a.only:
        a.bead_ratios = []
    if (a.schemes or a.tg_nx) and not os.access(a.sph, os.X_OK):
        raise SystemExit(f"sweep_accuracy.py: error: no sph program at '{a.sph}' (build first or pass --sph)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scheme in a.schemes:
            for n in a.nx:
                out = os.path.join(tmp, f"cav_{scheme}_{n}")
                sets = [f"sph.spacing={0.01 / n!r}", f"output.start={max(a.end - 1.0, 0.0)!r}"] + SCHEMES[scheme]
                cpu, wall, rc, err = run_sph(a.sph, os.path.join(ROOT, "cases/cavity/cavity.toml"), sets, out, a.end)
                row = dict(case="cavity", code="sphdem", scheme=scheme, nx=n, cpu_s=cpu, wall_s=wall, error=float("nan"),
                           error_u=float("nan"), error_v=float("nan"), note="")
                if rc == 0:
                    r = cavity_profiles.analyse_window(out, 1.0)
                    row.update(error_u=r["rms_u"], error_v=r["rms_v"], error=math.hypot(r["rms_u"], r["rms_v"]) / math.sqrt(2))
                else:
                    row["note"] = err.splitlines()[-1] if err else f"exit {rc}"
                rows.append(row)
                print(f"cavity {scheme} N = {n}: {cpu:.1f} s CPU, {wall:.1f} s wall, RMS {row['error_u']:.4f} / {row['error_v']:.4f} {row['note']}", flush=True)
        for n in a.pysph_nx:
            w0 = time.perf_counter()
            p = run_pysph(n, tmp)
            wall = time.perf_counter() - w0
            rows.append(dict(case="cavity", code="pysph", scheme="pysph_tvf", nx=n, cpu_s=p["cpu_s"], wall_s=wall,
                             error_u=p["rms_u"], error_v=p["rms_v"], error=math.hypot(p["rms_u"], p["rms_v"]) / math.sqrt(2), note=""))
            print(f"cavity PySPH N = {n}: {p['cpu_s']:.1f} s CPU, RMS {p['rms_u']:.4f} / {p['rms_v']:.4f}", flush=True)
        for n in a.tg_nx:
            out = os.path.join(tmp, f"tg_{n}")
            cpu, wall, rc, err = run_sph(a.sph, os.path.join(ROOT, "cases/taylor_green/taylor_green.toml"),
                                         [f"sph.spacing={1.0 / n!r}"], out, 2.0)
            row = dict(case="taylor_green", code="sphdem", scheme="tvf_edac", nx=n, cpu_s=cpu, wall_s=wall, error=float("nan"),
                       error_u=float("nan"), error_v=float("nan"), note="")
            if rc == 0:
                r = taylor_green.analyse(out)
                row["error"] = float(max(abs(r["ke"] / r["ke_exact"] - 1)))
            else:
                row["note"] = err.splitlines()[-1] if err else f"exit {rc}"
            rows.append(row)
            print(f"taylor_green N = {n}: {cpu:.1f} s CPU, {wall:.1f} s wall, worst KE error {row['error']:.4f} {row['note']}", flush=True)
        for dx in a.settle_dx:
            n = round(0.02 / dx)
            cpu, wall, err, note = run_settling(a.coupler, dx, os.path.join(tmp, f"settle_{n}"))
            rows.append(dict(case="settling_sphere", code="sphdem", scheme="stress_morris+yade", nx=n, cpu_s=cpu,
                             wall_s=wall, error=err, error_u=float("nan"), error_v=float("nan"), note=note))
            print(f"settling_sphere N = {n} (dx = {dx:g} m): {cpu:.1f} s CPU, {wall:.1f} s wall, "
                  f"terminal-velocity error {err:.4f} {note}", flush=True)
        bead_rows = run_bead_sweep(a, tmp) if a.bead_ratios else []
    if bead_rows:
        os.makedirs(os.path.dirname(a.bead_csv), exist_ok=True)
        with open(a.bead_csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(bead_rows[0].keys()))
            w.writeheader()
            w.writerows(bead_rows)
        plot_bead_sweep(bead_rows, a.bead_png)
        print(f"bead sweep table: {a.bead_csv}\nbead sweep figure: {a.bead_png}")
    if not rows:
        return
    os.makedirs(os.path.dirname(a.csv), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    series = {}
    for r in rows:
        series.setdefault((r["case"], r["scheme"]), []).append(r)
    print("observed order of convergence (error ~ N^-p):")
    for (c, s), rs in series.items():
        print(f"  {c} {s}: p = {slope([r['nx'] for r in rs], [r['error'] for r in rs]):.2f} over N = {[r['nx'] for r in rs]}")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = {"cavity": 0, "taylor_green": 1, "settling_sphere": 2}
    fig, axs = plt.subplots(2, 3, figsize=(15, 8), dpi=100)
    for (c, s), rs in series.items():
        ok = [r for r in rs if math.isfinite(r["error"])]
        ax = axs[1][panels[c]]
        ax.loglog([r["wall_s"] for r in ok], [r["error"] for r in ok], "s--" if s.startswith("pysph") else "o-", label=s)
        ax = axs[0][panels[c]]
        ax.loglog([r["cpu_s"] for r in ok], [r["error"] for r in ok], "s--" if s.startswith("pysph") else "o-", label=s)
        for r in ok:
            ax.annotate(str(r["nx"]), (r["cpu_s"], r["error"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    axs[0][0].set_title("lid-driven cavity, Re = 100, t = %g s" % a.end)
    axs[0][0].set_ylabel("RMS centreline error / U (u and v combined)")
    axs[0][1].set_title("Taylor-Green vortex, Re = 100, t = 2 s")
    axs[0][1].set_ylabel("worst relative kinetic-energy error")
    axs[0][2].set_title("coupled settling sphere (YADE), t = 0.1 s")
    axs[0][2].set_ylabel("relative terminal-velocity error")
    for i, ax in enumerate(axs[0]):
        axs[1][i].set_ylabel(ax.get_ylabel())
    for row, label in ((axs[0], "CPU time, one thread [s]"), (axs[1], "wall time, one thread [s]")):
        for ax in row:
            ax.set_xlabel(label)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
            ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.png)
    print(f"table: {a.csv}\nfigure: {a.png}")


if __name__ == "__main__":
    main()
