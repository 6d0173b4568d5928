#!/usr/bin/python3
"""Machine roofline: runs bench_machine (benchmarks/bench_machine.cpp) with repetitions and writes
benchmarks/results/machine.csv: peak FMA throughput, core clock, copy/triad bandwidth of L2, L3
and memory, on 1 and 2 threads, and the derived flops per cycle and ridge points.

Every figure is the best (highest rate) of the repetitions, with their median beside it: on a
shared machine the best is the one least disturbed by other work.

    python3 benchmarks/machine.py [--bench build/benchmarks/bench_machine] [--repetitions 10]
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
    ap.add_argument("--repetitions", type=int, default=10, help="repetitions of every benchmark (default 10)")
    ap.add_argument("--min-time", type=float, default=0.2, help="seconds per repetition (default 0.2)")
    ap.add_argument("--busy", type=float, default=0.95,
                    help="drop repetitions in which a thread had its core for less than this share of the "
                         "wall time (default 0.95)")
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
               f"--benchmark_min_time={args.min_time}",
               # Repetitions of all benchmarks interleaved at random: a burst of other work on
               # the machine then spoils a few repetitions of many benchmarks, not all of one.
               "--benchmark_enable_random_interleaving=true", f"--benchmark_out={js}",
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

    kept = {}

    def rates(name, counter):
        """Rates of the undisturbed repetitions: every thread had its core for at least
        --busy of the wall time (bench_machine's "busy" counter). All of them if none was."""
        reps = runs.get(name, [])
        good = [b for b in reps if b.get("busy", 1.0) >= args.busy]
        kept[name] = (len(good), len(reps))
        return [b[counter] for b in (good or reps)]

    rows = []

    def add(quantity, threads, values, unit, scale, note, name=None):
        if not values:
            return None
        best = max(values) * scale
        med = statistics.median(values) * scale
        g, n = kept.get(name, (len(values), len(values)))
        rows.append((quantity, threads, best, med, unit, note, f"{g}/{n}" if g else f"0/{n} (all disturbed)"))
        return best

    clock = add("clock", 1, rates("BM_ClockIntAddChain/0/real_time", "Hz"), "GHz", 1e-9,
                "dependent integer add chain (1 cycle per add)", "BM_ClockIntAddChain/0/real_time")
    vadd = rates("BM_VaddLatencyChain/1/real_time", "adds/s")
    if clock and vadd:
        # Latency = clock / rate; the best rate gives the lowest latency.
        g, n = kept["BM_VaddLatencyChain/1/real_time"]
        rows.append(("vaddpd_latency", 1, clock * 1e9 / max(vadd), clock * 1e9 / statistics.median(vadd),
                     "cycles", "dependent vaddpd chain against the clock above (Zen 3: 3)", f"{g}/{n}"))
    peak = {}
    for bench, prec, lanes in (("BM_FmaPeak_f64x4", "double", 4), ("BM_FmaPeak_f32x8", "float", 8),
                               ("BM_FmaPeak_f64x8", "double", 8), ("BM_FmaPeak_f32x16", "float", 16)):
        for t in (1, 2):
            name = f"{bench}/{t}/real_time"
            v = add(f"fma_peak_{prec}_x{lanes}", t, rates(name, "FLOP/s"), "GFLOP/s", 1e-9,
                    f"12 independent FMA chains on {lanes}-lane vectors; FMA = 2 flops; {t} thread(s) in all", name)
            if v is None:
                continue
            peak[(prec, t)] = max(peak.get((prec, t), 0), v)
            if clock:
                vals = rates(name, "FLOP/s")
                g, n = kept[name]
                rows.append((f"fma_flops_per_cycle_{prec}_x{lanes}", t, v / (clock * t),
                             statistics.median(vals) * 1e-9 / (clock * t), "flop/cycle/core",
                             "FMA peak / (clock x threads); Zen 3 2 FMA pipes: 16 (double), 32 (float)", f"{g}/{n}"))
    levels = {65536: ("L2", "3 x 64 KiB"), 4194304: ("L3", "3 x 4 MiB"), 268435456: ("memory", "3 x 256 MiB")}
    bw = {}
    for kern, per in (("Copy", "16"), ("Triad", "24")):
        for size, (level, desc) in levels.items():
            for t in (1, 2):
                name = f"BM_Stream{kern}/{t}/{size}/real_time"
                v = add(f"stream_{kern.lower()}_{level}", t, rates(name, "bytes/s"), "GB/s", 1e-9,
                        f"{desc} arrays; {per} B per element read+written, write-allocate not counted; "
                        f"{t} thread(s) in all", name)
                if v is not None:
                    bw[(kern, level, t)] = v
    for t in (1, 2):
        for level in ("L2", "memory"):
            b = bw.get(("Triad", level, t))
            p = peak.get(("double", t))
            sizes = {"L2": 65536, "memory": 268435456}
            undisturbed = kept.get(f"BM_StreamTriad/{t}/{sizes[level]}/real_time", (0, 0))[0] > 0 and \
                kept.get(f"BM_FmaPeak_f64x4/{t}/real_time", (0, 0))[0] > 0
            if b and p and undisturbed:
                rows.append((f"ridge_point_double_{level}", t, p / b, None, "flop/byte",
                             f"double FMA peak / triad {level} bandwidth: kernels below this intensity are "
                             f"bound by {level} bandwidth", ""))

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    argv = " ".join(shlex.quote(a) for a in sys.argv[1:])
    with open(args.out, "w") as f:
        f.write(f"# command: /usr/bin/python3 benchmarks/machine.py {argv}".rstrip() + "\n")
        f.write(f"# runs: {shlex.join([os.path.basename(cmd[0])] + cmd[1:4])}; best = highest rate of "
                f"{args.repetitions} repetitions, median beside it\n")
        f.write(f"# cpu: {cpu_model()}, {os.cpu_count()} logical CPUs; {time.strftime('%Y-%m-%d %H:%M %Z')}; "
                f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after ({seconds:.0f} s)\n")
        f.write(f"# reps_used: repetitions in which every thread had its core for at least {args.busy:g} of "
                f"the wall time (the others were disturbed by other work on the machine and are dropped)\n")
        f.write("quantity,threads,best,median,unit,reps_used,note\n")
        for q, t, best, med, unit, note, used in rows:
            m = "" if med is None else f"{med:.4g}"
            f.write(f"{q},{t},{best:.4g},{m},{unit},{used},\"{note}\"\n")
    with open(args.out) as f:
        sys.stdout.write(f.read())
    print(f"machine.py: wrote {args.out}")


if __name__ == "__main__":
    main()
