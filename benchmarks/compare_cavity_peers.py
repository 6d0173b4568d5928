#!/usr/bin/python3
"""Side-by-side benchmark: sphdem against PySPH on the Re = 100 lid-driven cavity, in one run.

For each resolution N (default 25 and 50) both codes run single-threaded to t = 10 s, one job
at a time: sphdem's `sph` (cases/cavity/cavity.toml) and PySPH's own cavity example
(benchmarks/peers/pysph_cavity.py); sphdem runs before and after PySPH and is charged the mean.
Reported: CPU seconds, particle-steps per CPU second (all
particles and fluid only), RMS centreline errors against the converged solution, and the
ratios. sphdem's errors are the time average over t = 9-10 s (docs/physics.md); PySPH's are
its own post-processing (average of its last 5 outputs, fluid and walls), the figures its
authors publish.

At equal accuracy: sphdem also runs at the coarser --equal-nx resolutions, and its CPU time at
each PySPH error (e = sqrt((rms_u^2 + rms_v^2) / 2)) is interpolated log-log between the two
sphdem runs that bracket it; reported is PySPH's CPU time over that (the throughput ratio at
equal accuracy: simulated seconds per CPU second for the same error).

Usage: benchmarks/compare_cavity_peers.py [--nx 25 50] [--equal-nx 12 16 20] [--csv FILE]
"""
import math
import argparse
import csv
import os
import re
import resource
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
import cavity_profiles  # noqa: E402


def cpu_of_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_sphdem(sph, n, out):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    c0 = cpu_of_children()
    p = subprocess.run([sph, "run", os.path.join(ROOT, "cases/cavity/cavity.toml"), "--out", out,
                        "--set", f"sph.spacing={0.01 / n!r}"], env=env, capture_output=True, text=True)
    cpu = cpu_of_children() - c0
    if p.returncode:
        raise SystemExit(f"sph failed: {p.stderr}")
    m = re.search(r"done: (\d+) steps", p.stdout)
    parts = re.search(r"(\d+) fluid \+ (\d+) wall particles", p.stdout)
    steps, nf, nw = int(m.group(1)), int(parts.group(1)), int(parts.group(2))
    r = cavity_profiles.analyse_window(out, 1.0)
    return dict(code="sphdem", nx=n, cpu_s=cpu, steps=steps, n_total=nf + nw, n_fluid=nf,
                rms_u=r["rms_u"], rms_v=r["rms_v"])


def run_pysph(n, tmp):
    csv_path = os.path.join(tmp, f"pysph_{n}.csv")
    subprocess.run(["/usr/bin/python3", os.path.join(HERE, "peers", "pysph_cavity.py"), "--nx", str(n),
                    "--csv", csv_path], check=True, capture_output=True, text=True)
    with open(csv_path) as f:
        row = next(csv.DictReader(f))
    # Prefer the example's own (published) post-processing errors when present.
    def pick(*keys):
        for k in keys:
            v = row.get(k)
            if v and v != "nan":
                return float(v)
        return float("nan")
    ru = pick("rms_u_example", "rms_u_mean", "rms_u")
    rv = pick("rms_v_example", "rms_v_mean", "rms_v")
    return dict(code="pysph", nx=n, cpu_s=float(row["cpu_s"]), steps=int(row["steps"]),
                n_total=int(row["n_particles_total"]), n_fluid=int(row["n_fluid"]), rms_u=ru, rms_v=rv)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, nargs="+", default=[25, 50])
    ap.add_argument("--sph", default=os.path.join(ROOT, "build", "sph_engine", "sph"))
    ap.add_argument("--equal-nx", type=int, nargs="*", default=[12, 16, 20],
                    help="extra sphdem resolutions for the comparison at equal accuracy")
    ap.add_argument("--csv", default=os.path.join(HERE, "results", "cavity_vs_pysph.csv"))
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.nx:
            # sphdem runs before and after PySPH and is charged the mean of the two CPU times:
            # the shared machine's speed drifts over a PySPH run of minutes.
            before = run_sphdem(a.sph, n, os.path.join(tmp, f"sphdem_{n}_a"))
            peer = run_pysph(n, tmp)
            after = run_sphdem(a.sph, n, os.path.join(tmp, f"sphdem_{n}_b"))
            print(f"N = {n}: sphdem CPU {before['cpu_s']:.2f} s before and {after['cpu_s']:.2f} s after "
                  f"PySPH's {peer['cpu_s']:.1f} s", flush=True)
            before["cpu_s"] = 0.5 * (before["cpu_s"] + after["cpu_s"])
            rows += [before, peer]
        for n in a.equal_nx:
            if n not in a.nx:
                rows.append(run_sphdem(a.sph, n, os.path.join(tmp, f"sphdem_{n}_eq")))
    for r in rows:
        r["psteps_per_cpu_s"] = r["n_total"] * r["steps"] / r["cpu_s"]
        r["fluid_psteps_per_cpu_s"] = r["n_fluid"] * r["steps"] / r["cpu_s"]
    os.makedirs(os.path.dirname(a.csv), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print("| code | N | particles (fluid) | steps | CPU s | particle-steps/CPU s | fluid p-steps/CPU s | RMS u | RMS v |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['code']} | {r['nx']} | {r['n_total']} ({r['n_fluid']}) | {r['steps']} | {r['cpu_s']:.1f} | "
              f"{r['psteps_per_cpu_s']:.3g} | {r['fluid_psteps_per_cpu_s']:.3g} | {r['rms_u']:.4f} | {r['rms_v']:.4f} |")
    for n in a.nx:
        s = next(r for r in rows if r["code"] == "sphdem" and r["nx"] == n)
        p = next(r for r in rows if r["code"] == "pysph" and r["nx"] == n)
        print(f"N = {n}: sphdem/PySPH fluid particle-steps per CPU second = "
              f"{s['fluid_psteps_per_cpu_s'] / p['fluid_psteps_per_cpu_s']:.1f}x "
              f"(all particles {s['psteps_per_cpu_s'] / p['psteps_per_cpu_s']:.1f}x); "
              f"CPU time to t = 10 s {p['cpu_s'] / s['cpu_s']:.1f}x less")
    # Equal accuracy: sphdem's CPU time at PySPH's error, log-log between bracketing runs.
    err = lambda r: math.sqrt(0.5 * (r["rms_u"] ** 2 + r["rms_v"] ** 2))
    ours = sorted((r for r in rows if r["code"] == "sphdem"), key=err)
    for p in (r for r in rows if r["code"] == "pysph"):
        e = err(p)
        lo = [r for r in ours if err(r) <= e]
        hi = [r for r in ours if err(r) > e]
        if lo and not hi:
            # Every sphdem run is more accurate: the cheapest of them bounds the CPU time needed.
            c = min(lo, key=lambda r: r["cpu_s"])
            print(f"At PySPH N = {p['nx']}'s error {e:.4f} U: every sphdem run is more accurate; the cheapest, "
                  f"N = {c['nx']} ({err(c):.4f} U), takes {c['cpu_s']:.2f} CPU s, PySPH {p['cpu_s']:.1f} s: "
                  f"at least {p['cpu_s'] / c['cpu_s']:.1f}x the throughput")
            continue
        if not lo or not hi:
            print(f"PySPH N = {p['nx']} (error {e:.4f} U): no sphdem runs bracket it (sphdem errors "
                  f"{', '.join(f'{err(r):.4f}' for r in ours)}); add resolutions with --equal-nx")
            continue
        a_, b_ = lo[-1], hi[0]  # error just below and just above PySPH's
        t = (math.log(e) - math.log(err(a_))) / (math.log(err(b_)) - math.log(err(a_)))
        cpu = math.exp(math.log(a_["cpu_s"]) + t * (math.log(b_["cpu_s"]) - math.log(a_["cpu_s"])))
        print(f"At PySPH N = {p['nx']}'s error {e:.4f} U: sphdem needs {cpu:.2f} CPU s (between its N = "
              f"{a_['nx']} and {b_['nx']}), PySPH {p['cpu_s']:.1f} s: {p['cpu_s'] / cpu:.1f}x the throughput")
    print(f"table: {a.csv}")


if __name__ == "__main__":
    main()
