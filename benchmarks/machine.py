#!/usr/bin/python3
"""Machine roofline: runs bench_machine (benchmarks/bench_machine.cpp) with repetitions and writes
benchmarks/results/machine.csv: peak FMA throughput, core clock, copy/triad bandwidth of L2, L3
and memory, on 1 and 2 threads, and the derived flops per cycle and ridge points.

Every figure is the best (highest rate) of the repetitions, with their median beside it: on a
shared machine the best is the one least disturbed by other work.

    python3 benchmarks/machine.py [--bench build/benchmarks/bench_machine] [--repetitions 5]
"""
import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "benchmarks", "bench_machine"),
                    help="bench_machine program (default: build/benchmarks/bench_machine)")
    ap.add_argument("--repetitions", type=int, default=5, help="repetitions of every benchmark (default 5)")
    ap.add_argument("--min-time", type=float, default=0.3, help="seconds per repetition (default 0.3)")
    ap.add_argument("--out", default=os.path.join(ROOT, "benchmarks", "results", "machine.csv"),
                    help="CSV to write (default benchmarks/results/machine.csv)")
    args = ap.parse_args()
    if not os.access(args.bench, os.X_OK):
        sys.exit(f"machine.py: {args.bench}: no such program; build it with "
                 f"'cmake --build <build> --target bench_machine' or pass --bench PATH")
    if args.repetitions < 1:
        sys.exit("machine.py: --repetitions must be at least 1")

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        js = os.path.join(tmp, "machine.json")
        cmd = [args.bench, f"--benchmark_repetitions={args.repetitions}",
               f"--benchmark_min_time={args.min_time}", f"--benchmark_out={js}",
               "--benchmark_out_format=json"]
        t0 = time.time()
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL)
        if r.returncode != 0:
            sys.exit(f"machine.py: {shlex.join(cmd)} failed with exit code {r.returncode}")
        with open(js) as f:
            data = json.load(f)
        seconds = time.time() - t0
    load_after = os.getloadavg()

    # Rates of every repetition, by benchmark name (without the repetition suffix).
    runs = {}
    for b in data["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        runs.setdefault(b["run_name"], []).append(b)

    def rates(name, counter):
        return [b[counter] for b in runs.get(name, [])]

    rows = []

    def add(quantity, threads, values, unit, scale, note):
        if not values:
            return None
        best = max(values) * scale
        med = statistics.median(values) * scale
        rows.append((quantity, threads, best, med, unit, note))
        return best

    clock = add("clock", 1, rates("BM_ClockIntAddChain/0/real_time", "Hz"), "GHz", 1e-9,
                "dependent integer add chain (1 cycle per add)")
    vadd = rates("BM_VaddLatencyChain/1/real_time", "adds/s")
    if clock and vadd:
        # Latency = clock / rate; the best rate gives the lowest latency.
        rows.append(("vaddpd_latency", 1, clock * 1e9 / max(vadd), clock * 1e9 / statistics.median(vadd),
                     "cycles", "dependent vaddpd chain against the clock above (Zen 3: 3)"))
    peak = {}
    for bench, prec, lanes in (("BM_FmaPeak_f64x4", "double", 4), ("BM_FmaPeak_f32x8", "float", 8),
                               ("BM_FmaPeak_f64x8", "double", 8), ("BM_FmaPeak_f32x16", "float", 16)):
        for t in (1, 2):
            v = add(f"fma_peak_{prec}_x{lanes}", t, rates(f"{bench}/{t}/real_time", "FLOP/s"), "GFLOP/s", 1e-9,
                    f"12 independent FMA chains on {lanes}-lane vectors; FMA = 2 flops; {t} thread(s) in all")
            if v is None:
                continue
            peak[(prec, t)] = max(peak.get((prec, t), 0), v)
            if clock:
                vals = rates(f"{bench}/{t}/real_time", "FLOP/s")
                rows.append((f"fma_flops_per_cycle_{prec}_x{lanes}", t, v / (clock * t),
                             statistics.median(vals) * 1e-9 / (clock * t), "flop/cycle/core",
                             "FMA peak / (clock x threads); Zen 3 2 FMA pipes: 16 (double), 32 (float)"))
    levels = {65536: ("L2", "3 x 64 KiB"), 4194304: ("L3", "3 x 4 MiB"), 268435456: ("memory", "3 x 256 MiB")}
    bw = {}
    for kern, per in (("Copy", "16"), ("Triad", "24")):
        for size, (level, desc) in levels.items():
            for t in (1, 2):
                v = add(f"stream_{kern.lower()}_{level}", t,
                        rates(f"BM_Stream{kern}/{t}/{size}/real_time", "bytes/s"), "GB/s", 1e-9,
                        f"{desc} arrays; {per} B per element read+written, write-allocate not counted; "
                        f"{t} thread(s) in all")
                if v is not None:
                    bw[(kern, level, t)] = v
    for t in (1, 2):
        for level in ("L2", "memory"):
            b = bw.get(("Triad", level, t))
            p = peak.get(("double", t))
            if b and p:
                rows.append((f"ridge_point_double_{level}", t, p / b, None, "flop/byte",
                             f"double FMA peak / triad {level} bandwidth: kernels below this intensity are "
                             f"bound by {level} bandwidth"))

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    argv = " ".join(shlex.quote(a) for a in sys.argv[1:])
    with open(args.out, "w") as f:
        f.write(f"# command: python3 benchmarks/machine.py {argv}".rstrip() + "\n")
        f.write(f"# runs: {shlex.join([os.path.basename(cmd[0])] + cmd[1:3])}; best = highest rate of "
                f"{args.repetitions} repetitions, median beside it\n")
        f.write(f"# cpu: {cpu_model()}, {os.cpu_count()} logical CPUs; {time.strftime('%Y-%m-%d %H:%M %Z')}; "
                f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after ({seconds:.0f} s)\n")
        f.write("quantity,threads,best,median,unit,note\n")
        for q, t, best, med, unit, note in rows:
            m = "" if med is None else f"{med:.4g}"
            f.write(f"{q},{t},{best:.4g},{m},{unit},\"{note}\"\n")
    with open(args.out) as f:
        sys.stdout.write(f.read())
    print(f"machine.py: wrote {args.out}")


if __name__ == "__main__":
    main()
