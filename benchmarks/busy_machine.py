#!/usr/bin/python3
"""Thread counts on a busy machine (issue 18): wall times side by side, as a Markdown table.

Runs the two commands of issue 18 on 1 thread, 2 threads and the default (no --threads), each
on an idle machine and with one competing single-threaded busy process (`python3 -c 'while 1:
pass'`), and prints one table; then the 2-thread speed-up at 1e5 particles (the 2D cavity
316 x 316, `bench_sph`, with the spin count the programs set, and `sph run` default against one
thread). Run it on an otherwise quiet machine (it prints the load average before and after):

    /usr/bin/python3 benchmarks/busy_machine.py                      # this build (build/)
    /usr/bin/python3 benchmarks/busy_machine.py --build OTHER_BUILD  # e.g. a build of an older commit

Options: --repeat N (median of N runs, default 1), --timeout S (a run killed after S seconds is
shown as "> S s", default 400), --no-coupled, --no-speedup, --csv FILE (raw rows).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


class Busy:
    """One competing single-threaded busy process for the duration of a `with` block."""

    def __init__(self, on):
        self.on = on
        self.p = None

    def __enter__(self):
        if self.on:
            self.p = subprocess.Popen([sys.executable, "-c", "while 1: pass"])
            time.sleep(0.3)
        return self

    def __exit__(self, *a):
        if self.p:
            self.p.kill()
            self.p.wait()


def timed(cmd, timeout, env=None):
    """Wall seconds of cmd (None when killed by the timeout) and its output."""
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return None, ""
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"busy_machine.py: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return dt, r.stdout + r.stderr


def fmt(t, timeout):
    return f"> {timeout:.0f} s" if t is None else f"{t:.2f} s"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="CMake build folder (default build/)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=400.0)
    ap.add_argument("--end", default="2", help="time.end of both runs (issue 18: 2)")
    ap.add_argument("--no-coupled", action="store_true")
    ap.add_argument("--no-speedup", action="store_true")
    ap.add_argument("--csv", default="")
    a = ap.parse_args()

    sph = os.path.join(a.build, "sph_engine", "sph")
    coupler = os.path.join(a.build, "coupler", "app", "sphdem-coupler")
    bench = os.path.join(a.build, "benchmarks", "bench_sph")
    out = tempfile.mkdtemp(prefix="busy_machine_")
    runs = [("`sph run cases/cavity/cavity.toml --set time.end=" + a.end + "`",
             [sph, "run", "cases/cavity/cavity.toml", "--set", "time.end=" + a.end, "--quiet", "--overwrite",
              "--out", os.path.join(out, "sph")])]
    if not a.no_coupled:
        runs.append(("`sphdem-coupler run cases/cavity_beads/cavity_beads.toml --set time.end=" + a.end + "`",
                     [coupler, "run", "cases/cavity_beads/cavity_beads.toml", "--set", "time.end=" + a.end,
                      "--quiet", "--overwrite", "--out", os.path.join(out, "coupled")]))
    # The user's environment as a new user has it: no thread or wait-policy variables.
    env = {k: v for k, v in os.environ.items()
           if k not in ("OMP_NUM_THREADS", "OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    print(f"load average before: {load()}", file=sys.stderr)
    rows, raw = [], []
    for label, cmd in runs:
        for busy in (False, True):
            t = {}
            for name, extra in (("1", ["--threads", "1"]), ("2", ["--threads", "2"]), ("default", [])):
                ts = []
                for _ in range(a.repeat):
                    with Busy(busy):
                        dt, _ = timed(cmd + extra, a.timeout, env)
                    ts.append(dt)
                    raw.append((label, busy, name, dt))
                    print(f"  {label} {'busy' if busy else 'idle'} {name}: {fmt(dt, a.timeout)}", file=sys.stderr)
                    if dt is None:
                        break
                t[name] = None if None in ts else statistics.median(ts)
            known = [x for x in (t["1"], t["2"]) if x is not None]
            ratio = (f"{t['default'] / min(known):.2f}" if t["default"] is not None and known else "-")
            rows.append((label, "1 busy process" if busy else "idle", fmt(t["1"], a.timeout), fmt(t["2"], a.timeout),
                         fmt(t["default"], a.timeout), ratio))
    print(f"load average after the runs: {load()}; {os.cpu_count()} cores; build {os.path.relpath(a.build, ROOT)}\n")
    print("| run | machine | 1 thread | 2 threads | default | default / faster of 1 and 2 |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")

    if not a.no_speedup:
        print()
        print("| 2D cavity 316 x 316 (105k particles), idle | 1 thread | 2 threads | speed-up |")
        print("|---|---|---|---|")
        if os.path.exists(bench):
            benv = dict(env, GOMP_SPINCOUNT=spin_count())
            r = subprocess.run([bench, "--benchmark_filter=BM_Cavity2D/./316/", "--benchmark_min_time=2"],
                               capture_output=True, text=True, env=benv, cwd=ROOT)
            ms = {m.group(1): float(m.group(2)) for m in
                  re.finditer(r"BM_Cavity2D/(\d)/316/real_time\s+([\d.]+) ms", r.stdout)}
            if "1" in ms and "2" in ms:
                print(f"| `bench_sph BM_Cavity2D/N/316` (GOMP_SPINCOUNT={spin_count()}), ms/step "
                      f"| {ms['1']:.1f} | {ms['2']:.1f} | {ms['1'] / ms['2']:.2f}x |")
        # `sph run` itself, the program's own step time (the solver's phases, set-up and output left out).
        steps = {}
        for name, extra in (("1", ["--threads", "1"]), ("default", [])):
            cmd = [sph, "run", "cases/cavity/cavity.toml", "--set", "sph.spacing=3.1645569620253164e-05",
                   "--set", "time.end=0.02", "--set", "output.interval=1", "--overwrite", "--out",
                   os.path.join(out, "big")] + extra
            dt, text = timed(cmd, a.timeout, env)
            m = re.search(r"done: (\d+) steps.*?integrate ([\d.e+-]+) s, neighbour lists ([\d.e+-]+) s, pair kernels "
                          r"([\d.e+-]+) s, density\+walls ([\d.e+-]+) s, forces ([\d.e+-]+) s", text)
            if m:
                steps[name] = sum(float(m.group(k)) for k in range(2, 7)) / int(m.group(1)) * 1e3
            th = re.search(r"threads: (.*)", text)
            if th and name == "default":
                print(f"\n(default run: {th.group(1)})\n", file=sys.stderr)
        if "1" in steps and "default" in steps:
            print(f"| `sph run` 1 thread against the default, ms/step (solver phases) | {steps['1']:.1f} "
                  f"| {steps['default']:.1f} (default) | {steps['1'] / steps['default']:.2f}x |")
        print(f"\nload average at the end: {load()}")
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("run,busy,threads,wall_s\n")
            for label, busy, name, dt in raw:
                f.write(f"\"{label}\",{int(busy)},{name},{'' if dt is None else f'{dt:.3f}'}\n")


def spin_count():
    with open(os.path.join(ROOT, "sph_engine", "include", "sphdem", "sph", "threads.hpp")) as f:
        m = re.search(r'kSpinCount = "(\d+)"', f.read())
    return m.group(1) if m else "300000"


if __name__ == "__main__":
    main()
