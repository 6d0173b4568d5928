#!/usr/bin/python3
"""Precision study: the Re = 100 cavity with the per-pair kernel gradients F stored in single
precision against double precision (two builds, -DSPHDEM_PAIR_PRECISION=single / double), side
by side in one run.

For each resolution N both programs run cases/cavity/cavity.toml to t = 10 s single-threaded,
interleaved, at several Verlet skins (sph.neighbour_skin 0.24, 0.25, 0.26 h by default). The skin
changes nothing but when lists are rebuilt and particles reordered, i.e. the order of round-off:
the spread of the error over the skins measures how sensitive the result is to round-off in each
storage. Reported: the RMS errors of the centreline profiles against the converged solution
(time average over t = 9-10 s, tools/cavity_profiles.py), their mean and spread per storage, and
the CPU seconds of the default-skin runs.

Usage: benchmarks/precision_study.py --single-sph BUILD_S/sph_engine/sph --double-sph BUILD_D/sph_engine/sph
       [--nx 25 50 100] [--skins 0.24 0.25 0.26] [--skin-nx-max 50] [--csv benchmarks/results/precision.csv]
(N above --skin-nx-max runs at the default skin only.) Configure the two builds with
  cmake -S . -B BUILD_X -DCMAKE_BUILD_TYPE=Release -DSPHDEM_PAIR_PRECISION=single|double
  cmake --build BUILD_X -j2 --target sph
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


def run(sph, n, skin, out):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    c0 = cpu_of_children()
    p = subprocess.run([sph, "run", os.path.join(ROOT, "cases/cavity/cavity.toml"), "--out", out, "--overwrite",
                        "--set", f"sph.spacing={0.01 / n!r}", "--set", f"sph.neighbour_skin={skin}"],
                       env=env, capture_output=True, text=True)
    cpu = cpu_of_children() - c0
    if p.returncode:
        sys.exit(f"{sph} failed (exit {p.returncode}): {p.stderr.strip()}")
    steps = int(re.search(r"done: (\d+) steps", p.stdout).group(1))
    r = cavity_profiles.analyse_window(out, 1.0)
    return dict(cpu_s=round(cpu, 3), steps=steps, rms_u=r["rms_u"], rms_v=r["rms_v"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--single-sph", required=True)
    ap.add_argument("--double-sph", required=True)
    ap.add_argument("--nx", type=int, nargs="+", default=[25, 50, 100])
    ap.add_argument("--skins", nargs="+", default=["0.24", "0.25", "0.26"])
    ap.add_argument("--skin-nx-max", type=int, default=50)
    ap.add_argument("--csv", default=os.path.join(ROOT, "benchmarks/results/precision.csv"))
    a = ap.parse_args()
    builds = (("single", a.single_sph), ("double", a.double_sph))
    for _, exe in builds:
        if not os.access(exe, os.X_OK):
            sys.exit(f"precision_study: no executable '{exe}'")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.nx:
            skins = a.skins if n <= a.skin_nx_max else ["0.25"]
            for skin in skins:
                for name, exe in builds:
                    r = run(exe, n, skin, os.path.join(tmp, f"{name}{n}_{skin}"))
                    r.update(nx=n, storage=name, skin=skin)
                    rows.append(r)
                    print(f"N = {n} F in {name}, skin {skin} h: CPU {r['cpu_s']:.2f} s, RMS u {r['rms_u']:.6f} "
                          f"v {r['rms_v']:.6f}", flush=True)
    os.makedirs(os.path.dirname(a.csv), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        f.write("# benchmarks/precision_study.py: cavity Re = 100 to t = 10 s, 1 thread; F stored in single vs "
                "double precision at several skins (round-off sensitivity)\n")
        w = csv.DictWriter(f, fieldnames=["nx", "storage", "skin", "cpu_s", "steps", "rms_u", "rms_v"])
        w.writeheader()
        w.writerows(rows)
    print(f"\n| N | F stored in | RMS u (mean, spread over skins) | RMS v (mean, spread) | CPU s (skin 0.25) |")
    print("|---|---|---|---|---|")
    for n in a.nx:
        for name, _ in builds:
            rs = [r for r in rows if r["nx"] == n and r["storage"] == name]
            us, vs = [r["rms_u"] for r in rs], [r["rms_v"] for r in rs]
            cpu = next(r["cpu_s"] for r in rs if r["skin"] == "0.25")
            print(f"| {n} | {name} | {sum(us) / len(us):.5f} ({max(us) - min(us):.1e}) | "
                  f"{sum(vs) / len(vs):.5f} ({max(vs) - min(vs):.1e}) | {cpu:.2f} |")
    print(f"wrote {a.csv}")


if __name__ == "__main__":
    main()
