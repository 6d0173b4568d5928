#!/usr/bin/python3
"""Precision study: the Re = 100 cavity with the per-pair kernel gradients stored in single
precision (the default build) against double precision (a build configured with
-DSPHDEM_PAIR_PRECISION=double), side by side in one run.

For each resolution N the two programs run cases/cavity/cavity.toml to t = 10 s single-threaded,
interleaved (single, double, single, double for the CPU time: the minimum of the two runs of each
is kept). Reported: the RMS errors of the centreline profiles against the converged solution
(time average over t = 9-10 s, tools/cavity_profiles.py), their change, and CPU seconds.

Usage: benchmarks/precision_study.py --double-sph /tmp/bD/sph_engine/sph [--nx 25 50 100]
       [--sph build/sph_engine/sph] [--csv benchmarks/results/precision.csv] [--runs 2]
Configure the second build with
  cmake -S . -B /tmp/bD -DCMAKE_BUILD_TYPE=Release -DSPHDEM_PAIR_PRECISION=double
  cmake --build /tmp/bD -j2 --target sph
"""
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


def run(sph, n, out, extra=()):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    c0 = cpu_of_children()
    p = subprocess.run([sph, "run", os.path.join(ROOT, "cases/cavity/cavity.toml"), "--out", out, "--overwrite",
                        "--set", f"sph.spacing={0.01 / n!r}", *extra], env=env, capture_output=True, text=True)
    cpu = cpu_of_children() - c0
    if p.returncode:
        sys.exit(f"{sph} failed (exit {p.returncode}): {p.stderr.strip()}")
    steps = int(re.search(r"done: (\d+) steps", p.stdout).group(1))
    r = cavity_profiles.analyse_window(out, 1.0)
    return cpu, steps, r["rms_u"], r["rms_v"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sph", default=os.path.join(ROOT, "build/sph_engine/sph"))
    ap.add_argument("--double-sph", required=True, help="sph built with -DSPHDEM_PAIR_PRECISION=double")
    ap.add_argument("--nx", type=int, nargs="+", default=[25, 50, 100])
    ap.add_argument("--runs", type=int, default=2, help="interleaved runs of each build (min CPU kept)")
    ap.add_argument("--csv", default=os.path.join(ROOT, "benchmarks/results/precision.csv"))
    a = ap.parse_args()
    for exe in (a.sph, a.double_sph):
        if not os.access(exe, os.X_OK):
            sys.exit(f"precision_study: no executable '{exe}'")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.nx:
            res = {"single": [], "double": []}
            for k in range(a.runs):
                for name, exe in (("single", a.sph), ("double", a.double_sph)):
                    res[name].append(run(exe, n, os.path.join(tmp, f"{name}{n}_{k}")))
                    print(f"N = {n} {name} run {k + 1}: CPU {res[name][-1][0]:.2f} s, "
                          f"RMS u {res[name][-1][2]:.6f} v {res[name][-1][3]:.6f}", flush=True)
            # Control: how much the time-averaged error moves under a perturbation of round-off
            # size (double storage, lattice displaced by 1e-12 dx): the floor below which a
            # change of the error is not a change of accuracy.
            res["double_perturbed"] = [run(a.double_sph, n, os.path.join(tmp, f"ctl{n}"),
                                           ("--set", "initial.perturbation=1e-12"))]
            print(f"N = {n} double, lattice perturbed by 1e-12 dx: RMS u {res['double_perturbed'][0][2]:.6f} "
                  f"v {res['double_perturbed'][0][3]:.6f}", flush=True)
            for name in ("single", "double", "double_perturbed"):
                cpu = min(r[0] for r in res[name])
                _, steps, eu, ev = res[name][-1]
                rows.append(dict(nx=n, storage=name, cpu_s=round(cpu, 3), steps=steps, rms_u=eu, rms_v=ev))
    os.makedirs(os.path.dirname(a.csv), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        f.write("# benchmarks/precision_study.py: cavity Re = 100 to t = 10 s, 1 thread, F stored in single vs double\n")
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\n{'N':>4} {'storage':>16} {'CPU s':>8} {'RMS u':>10} {'RMS v':>10}")
    for r in rows:
        print(f"{r['nx']:>4} {r['storage']:>16} {r['cpu_s']:>8.2f} {r['rms_u']:>10.6f} {r['rms_v']:>10.6f}")
    for n in a.nx:
        s = next(r for r in rows if r["nx"] == n and r["storage"] == "single")
        d = next(r for r in rows if r["nx"] == n and r["storage"] == "double")
        c = next(r for r in rows if r["nx"] == n and r["storage"] == "double_perturbed")
        print(f"N = {n}: error change single - double: u {s['rms_u'] - d['rms_u']:+.2e}, v {s['rms_v'] - d['rms_v']:+.2e} U; "
              f"round-off control (perturbed - double): u {c['rms_u'] - d['rms_u']:+.2e}, v {c['rms_v'] - d['rms_v']:+.2e} U; "
              f"CPU double/single {d['cpu_s'] / s['cpu_s']:.3f}")
    print(f"wrote {a.csv}")


if __name__ == "__main__":
    main()
