#!/usr/bin/python3
"""Scaling of the SPH engine with the particle count: time per particle-step and peak memory
from about 1e3 to 1e6 particles, for the 2D lid-driven cavity (cases/cavity/cavity.toml) and a 3D
periodic box (benchmarks/stress/scaling_box3d.toml), on 1 and 2 OpenMP threads.

Every run is `sph run CASE --set sph.spacing=... --set time.dt_max=... --set time.end=...` with
a fixed number of steps (dt_max below the stability limits, so that every step is dt_max) and no
snapshots but the initial and the end one. Per run it records
- the step time: the sum of the phases of the program's "sph: done:" line (time inside the
  steps; the phase names are not assumed, so new phases are counted too), per particle-step;
- the program's own wall time and rate (these include the two snapshot writes);
- the child's CPU time and wall time as seen from here (include start-up and set-up);
- the child's peak resident set size (ru_maxrss of that child, from os.wait4), per particle:
  this includes the program's fixed overhead (binary, libraries, OpenMP and HDF5 buffers), so
  a fit RSS = a + b N over the sizes of a case is also given; b is the memory per particle.

The machine may be shared: the CPU time of all other work during a run (/proc/stat minus the
child's) is recorded, a run during which it took cores this run needed is flagged "disturbed"
and made again (--retries); --wait-idle waits for free cores before each run.

Writes benchmarks/results/scaling.csv and scaling.png (--quick: scaling_quick.*).

--memory-run: only a 3D periodic box of 126^3 = 2.0 M particles for a few steps; prints its peak
RSS and whether it fits in 4 GiB (exit 0 either way). It first predicts the need from a 40^3 run
and does not start when the machine has not that much memory free.

    /usr/bin/python3 benchmarks/scaling.py [--quick] [--sph build/sph_engine/sph] [--max-particles N]
    /usr/bin/python3 benchmarks/scaling.py --memory-run [--memory-both] [--set 'sph.pair_gradients="recomputed"']
"""
import argparse
import math
import os
import re
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = {
    # name: (case file, dimension, h / dx, largest flow speed [m/s], sound speed [m/s], viscosity [m^2/s])
    "cavity2d": ("cases/cavity/cavity.toml", 2, 1.2, 0.01, 0.1, 1e-6),
    "box3d": ("benchmarks/stress/scaling_box3d.toml", 3, 1.0, 0.001, 0.1, 1e-6),
}
LENGTH = 0.01  # m, the side of both domains
FOUR_GIB = 4294967296


def die(msg):
    sys.exit(f"scaling.py: {msg}")


def dt_for(case, spacing):
    """Half the smallest of the program's CFL and viscous limits (docs/case-file.md, [time]), so
    that every step is dt_max and the step count is fixed."""
    _, _, hdx, umax, c0, nu = CASES[case]
    h = hdx * spacing
    cfl = 0.25 * h / (c0 + 2 * umax)
    visc = 0.125 * h * h / nu
    return 0.5 * min(cfl, visc)


def lattice_n(case, particles):
    """Particles per side of the fluid lattice for about `particles` fluid particles."""
    dim = CASES[case][1]
    return max(4, round(particles ** (1.0 / dim)))


def steps_for(particles, quick):
    """Steps per run: about 1e7 particle-steps (2e6 in --quick), between 20 and 2000 steps, so
    that small runs last long enough to time and big ones stay short."""
    target = 2e6 if quick else 1e7
    return int(min(2000, max(20, round(target / particles))))


DONE_RE = re.compile(r"^sph: done: (\d+) steps.*? in ([0-9.eE+-]+) s wall \(([0-9.eE+-]+) M particle-steps/s; (.*?)\)",
                     re.M)
PHASE_RE = re.compile(r"([A-Za-z][A-Za-z +/_-]*?) ([0-9.eE+-]+) s(?:,|$)")
COUNT_RE = re.compile(r"(\d+) fluid(?: \+ (\d+) wall)? particles")


def parse_output(text, where):
    m = COUNT_RE.search(text)
    if not m:
        raise RuntimeError(f"{where}: no 'N fluid (+ M wall) particles' in the program's output")
    fluid = int(m.group(1))
    wall = int(m.group(2) or 0)
    d = DONE_RE.search(text)
    if not d:
        raise RuntimeError(f"{where}: no 'sph: done: ... (X M particle-steps/s; phase T s, ...)' line in the "
                           f"program's output")
    phases = {}
    for name, secs in PHASE_RE.findall(d.group(4).strip()):
        phases[name.strip().replace(" ", "_").replace("+", "_")] = float(secs)
    if not phases:
        raise RuntimeError(f"{where}: no phase times in the done line: {d.group(0)}")
    # Newer engines print their own memory account: "sph: memory: X B per particle (...); ...
    # peak resident Y MiB". Optional.
    mem = re.search(r"^sph: memory: ([0-9.eE+]+) B per particle", text, re.M)
    lists = re.search(r"([0-9.eE+]+) list entries per step", text)
    builds = re.search(r"(\d+) neighbour-list builds", text)
    return {
        "fluid": fluid, "wall": wall, "steps": int(d.group(1)), "prog_wall_s": float(d.group(2)),
        "prog_mps": float(d.group(3)), "phases": phases,
        "pairs_per_step": float(lists.group(1)) if lists else float("nan"),
        "list_builds": int(builds.group(1)) if builds else -1,
        "prog_bytes_per_particle": float(mem.group(1)) if mem else float("nan"),
    }


def machine_cpu_seconds():
    """CPU seconds used on the whole machine so far (all CPUs, /proc/stat), counting the time the
    hypervisor stole from this guest as used: both take cores from the benchmark."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal
    return (v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)) / os.sysconf("SC_CLK_TCK")


def wait_idle(seconds, threads):
    """Waits up to `seconds` until other work leaves `threads` cores free (sampled over 2 s)."""
    spare = (os.cpu_count() or 1) - threads
    t_end = time.time() + seconds
    while True:
        m0 = machine_cpu_seconds()
        time.sleep(2.0)
        m1 = machine_cpu_seconds()
        if m0 is None or m1 is None or (m1 - m0) / 2.0 <= spare + 0.1 or time.time() > t_end:
            return


def run_child(cmd, env, log_path):
    """Runs cmd, output to log_path; returns (exit code, wall s, user+sys CPU s, peak RSS bytes,
    cores used by other work meanwhile). os.wait4 gives this child's own rusage
    (RUSAGE_CHILDREN's ru_maxrss is a maximum over all children so far, not a per-run figure)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    m0 = machine_cpu_seconds()
    with open(log_path, "w") as log:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
    m1 = machine_cpu_seconds()
    p.returncode = os.waitstatus_to_exitcode(status)  # so that Popen does not wait again
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = ru.ru_utime + ru.ru_stime
    # Cross-check of the two ways of reading the CPU time (they agree unless another child ran).
    cpu_delta = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if abs(cpu_delta - cpu) > 0.05 * max(cpu, 0.1):
        print(f"scaling.py: note: CPU time of wait4 ({cpu:.3f} s) and RUSAGE_CHILDREN delta ({cpu_delta:.3f} s) "
              f"differ", file=sys.stderr)
    # Other processes' CPU time over the run, in cores (this script's own is negligible: it waits).
    others = max(0.0, (m1 - m0 - cpu) / wall) if m0 is not None and m1 is not None and wall > 0 else float("nan")
    return p.returncode, wall, cpu, ru.ru_maxrss * 1024, others  # ru_maxrss is in KiB on Linux


EXTRA_SETS = []  # --set KEY=VALUE of the command line, for every run


def one_run(sph, case, n_side, threads, steps, tmp, extra=()):
    spacing = LENGTH / n_side
    dt = dt_for(case, spacing)
    end = steps * dt
    out = os.path.join(tmp, f"{case}_{n_side}_{threads}")
    cmd = [sph, "run", os.path.join(ROOT, CASES[case][0]), "--out", out, "--overwrite",
           "--set", f"sph.spacing={spacing!r}", "--set", f"time.dt_max={dt!r}", "--set", f"time.end={end!r}",
           # Only the initial snapshot (always written) and the end one.
           "--set", f"output.interval={end!r}", "--set", f"output.start={end!r}",
           "--set", "output.log_interval=0", *[a for kv in EXTRA_SETS for a in ("--set", kv)], *extra]
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    log_path = out + ".log"
    for attempt in range(3):
        rc, wall, cpu, rss, others = run_child(cmd, env, log_path)
        with open(log_path) as f:
            text = f.read()
        # Exit code 5 or a signal: stopped from outside (SIGTERM/SIGINT by someone else on a shared
        # machine), not a failure of the run: start it again.
        if rc == 5 or rc < 0:
            print(f"scaling.py: note: {case} N={n_side} threads={threads} was stopped from outside "
                  f"(exit {rc}); running it again", file=sys.stderr, flush=True)
            continue
        break
    shutil.rmtree(out, ignore_errors=True)
    if rc != 0:
        tail = "\n".join(text.strip().splitlines()[-5:])
        raise RuntimeError(f"{shlex.join(cmd)} (OMP_NUM_THREADS={threads}) exited with {rc}:\n{tail}")
    r = parse_output(text, f"{case} N={n_side} threads={threads}")
    r.update(case=case, dim=CASES[case][1], n_side=n_side, threads=threads, spacing=spacing, dt=dt,
             child_wall_s=wall, child_cpu_s=cpu, peak_rss=rss, others_cores=others, cmd=cmd)
    n = r["fluid"] + r["wall"]
    r["particles"] = n
    ps = n * r["steps"]
    r["step_s"] = sum(r["phases"].values())
    r["ns_per_pstep"] = r["step_s"] / ps * 1e9
    r["prog_ns_per_pstep"] = r["prog_wall_s"] / ps * 1e9
    r["cpu_ns_per_pstep"] = cpu / ps * 1e9
    r["bytes_per_particle"] = rss / n
    return r


def fit_linear(xs, ys):
    """Least squares y = a + b x."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if n < 2 or sxx == 0:
        return float("nan"), float("nan")
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return my - b * mx, b


def git_head():
    try:
        r = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        return r.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def memory_run(args):
    try:
        return memory_run_checked(args)
    except RuntimeError as e:
        die(str(e))


def memory_run_checked(args):
    """2 M particles (126^3) in the 3D box, a few steps; peak RSS against 4 GiB."""
    n_side = 126
    n = n_side ** 3
    # Not prlimit --as: an address-space limit also counts reserved, untouched memory, and the
    # program's failure under it is not clean (std::bad_alloc reported as a case-file error, or
    # an abort when it is thrown inside an OpenMP region). Instead the peak RSS is predicted from
    # a 40^3 run and the big run only starts when the machine has that much memory free.
    with tempfile.TemporaryDirectory(prefix="sphdem_scaling_") as tmp:
        small = one_run(args.sph, "box3d", 40, args.threads_memory, 3, tmp)
    need = 1.25 * small["bytes_per_particle"] * n
    avail = limit = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            v = f.read().strip()
        if v != "max":
            with open("/sys/fs/cgroup/memory.current") as f:
                limit = int(v) - int(f.read().strip())
    except (OSError, ValueError):
        pass
    free = [x for x in (avail, limit) if x is not None]
    print(f"scaling.py: memory run: 40^3 box: {small['bytes_per_particle']:.0f} B/particle; {n} particles "
          f"predicted to need about {need / 2**30:.1f} GiB (with 25 % margin); "
          + (f"{min(free) / 2**30:.1f} GiB available (MemAvailable, cgroup memory.max)" if free
             else "available memory unknown"), flush=True)
    if free and min(free) < need:
        print(f"scaling.py: memory run: NOT RUN (not enough free memory here); the prediction "
              f"{small['bytes_per_particle'] * n / 2**30:.1f} GiB {'exceeds' if small['bytes_per_particle'] * n > FOUR_GIB else 'is within'} "
              f"4 GiB, but that is not a measurement of the 2 M run")
        return 0
    print(f"scaling.py: memory run: 3D periodic box, {n_side}^3 = {n} particles, {args.memory_steps} steps, "
          f"{args.threads_memory} thread(s), {args.sph}"
          + (f", --set {' '.join(EXTRA_SETS)}" if EXTRA_SETS else ""), flush=True)
    results = []
    with tempfile.TemporaryDirectory(prefix="sphdem_scaling_") as tmp:
        for label, ex in (("last-good copy on, the default", ()), ("output.save_last_good_state=false",
                                             ("--set", "output.save_last_good_state=false"))):
            r = one_run(args.sph, "box3d", n_side, args.threads_memory, args.memory_steps, tmp, ex)
            results.append((label, r))
            if not args.memory_both:
                break
    for label, r in results:
        fits = r["peak_rss"] <= FOUR_GIB
        print(f"scaling.py: memory run ({label}): {r['particles']} particles, peak RSS {r['peak_rss']} B "
              f"= {r['peak_rss'] / 2**30:.3f} GiB = {r['bytes_per_particle']:.0f} B/particle (with the fixed "
              f"overhead); {r['steps']} steps at {r['ns_per_pstep']:.0f} ns/particle-step"
              + ("" if math.isnan(r["prog_bytes_per_particle"]) else
                 f"; the program's own account of its arrays: {r['prog_bytes_per_particle']:.0f} B/particle"))
        print(f"scaling.py: memory run ({label}): {'FITS' if fits else 'DOES NOT FIT'} in 4 GiB "
              f"(4294967296 B): peak RSS is {r['peak_rss'] / FOUR_GIB * 100:.1f} % of it"
              + ("" if fits else f"; {FOUR_GIB / r['particles']:.0f} B/particle would be needed"))
    return 0


def plot(rows, png, title):
    """Log-log step time per particle-step and peak RSS per particle against particles."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    styles = {("cavity2d", 1): ("C0", "o", "-"), ("cavity2d", 2): ("C0", "s", "--"),
              ("box3d", 1): ("C3", "o", "-"), ("box3d", 2): ("C3", "s", "--")}
    allv = []
    any_disturbed = False
    for (case, threads), (col, mk, ls) in styles.items():
        sel = sorted((r for r in rows if r["case"] == case and r["threads"] == threads), key=lambda r: r["particles"])
        if not sel:
            continue
        x = [r["particles"] for r in sel]
        y = [r["ns_per_pstep"] for r in sel]
        allv += y
        name = "2D cavity" if case == "cavity2d" else "3D periodic box"
        ax.plot(x, y, color=col, marker=mk, ls=ls, label=f"{name}, {threads} thread{'s' if threads > 1 else ''}")
        # Runs disturbed by other work on the machine: open markers.
        dx = [r["particles"] for r in sel if r["disturbed"]]
        dy = [r["ns_per_pstep"] for r in sel if r["disturbed"]]
        if dx:
            ax.plot(dx, dy, ls="none", marker=mk, ms=9, mfc="white", mec=col)
            any_disturbed = True
        if threads == 1:
            ax2.plot(x, [r["bytes_per_particle"] for r in sel], color=col, marker=mk, ls=ls, label=name)
            _, b = fit_linear(x, [r["peak_rss"] for r in sel])
            if b > 0:
                ax2.plot([min(x), max(x)], [b, b], color=col, ls=":", label=f"{name}: fit slope b = {b:.0f} B")
    xs = [r["particles"] for r in rows]
    if allv:
        ref = math.exp(sum(math.log(v) for v in allv) / len(allv))
        ax.plot([min(xs), max(xs)], [ref, ref], color="0.5", ls=":", label="slope 0 (time linear in N)")
    for a in (ax, ax2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("particles (fluid + wall)")
        a.grid(True, which="both", alpha=0.3)
    ax.set_ylabel("step time per particle-step [ns]")
    if any_disturbed:
        ax.plot([], [], ls="none", marker="o", mfc="white", mec="0.3", label="disturbed by other work")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax2.set_ylabel("peak RSS / particles [B] (incl. fixed overhead)")
    ax2.set_title("memory (1 thread)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=120)


def write_csv(args, stem, rows, cases, threads, load0, t_start, final):
    """Writes <stem>.csv; called after every row as well (final=False), so that a run stopped
    from outside leaves what it measured."""
    load1 = os.getloadavg()
    elapsed = time.time() - t_start
    fits = []
    for case in cases:
        for t in threads:
            sel = [r for r in rows if r["case"] == case and r["threads"] == t]
            if not sel:
                continue
            a, b = fit_linear([r["particles"] for r in sel], [r["peak_rss"] for r in sel])
            fits.append((case, t, a, b))
            if final:
                print(f"fit {case} threads={t}: peak RSS = {a / 2**20:.1f} MiB + {b:.0f} B x particles")
    phase_names = []
    for r in rows:
        for k in r["phases"]:
            if k not in phase_names:
                phase_names.append(k)
    cols = ["case", "dim", "threads", "n_side", "fluid", "wall", "particles", "steps", "dt_s", "step_s",
            "ns_per_pstep", "prog_wall_s", "prog_ns_per_pstep", "child_wall_s", "child_cpu_s", "cpu_ns_per_pstep",
            "peak_rss_bytes", "bytes_per_particle", "prog_bytes_per_particle", "pairs_per_particle", "list_builds", "load_avg_1min", "others_cores", "disturbed", "runs"] + \
           [f"{k}_s" for k in phase_names]
    argv = " ".join(shlex.quote(a) for a in sys.argv[1:])
    csv = stem + ".csv"
    with open(csv, "w") as f:
        f.write(f"# command: /usr/bin/python3 benchmarks/scaling.py {argv}".rstrip() + "\n")
        f.write(f"# sph: {args.sph}; repository HEAD {git_head()}"
                + (f"; {args.note}" if args.note else "") + "\n")
        f.write(f"# {time.strftime('%Y-%m-%d %H:%M %Z')}, {os.cpu_count()} CPUs, load average {load0[0]:.2f} "
                f"before, {load1[0]:.2f} after, {elapsed:.0f} s in all"
                + ("" if final else f"; INCOMPLETE: {len(rows)} rows so far") + "\n")
        f.write("# ns_per_pstep: sum of the phase times of the 'sph: done:' line / (particles x steps), "
                "particles = fluid + wall; prog_*: the program's wall time, which includes the initial and "
                "the end snapshot; child_*: as seen from the script, with start-up and set-up; load_avg_1min: "
                f"of the machine at the start of the run; others_cores: CPU time of all other work on the machine "
                f"during the run (/proc/stat, with steal) / wall time; disturbed = 1 when that exceeded the cores "
                f"the run left free by more than 0.1; best of {args.repeat} run(s) per row (+ up to "
                f"{args.retries} more while disturbed), undisturbed first; runs: how many were made\n")
        f.write("# peak_rss_bytes: ru_maxrss of the child (os.wait4); bytes_per_particle = peak RSS / particles, "
                "including the program's fixed overhead; prog_bytes_per_particle: the program's own account of its "
                "arrays ('sph: memory:' line, newer engines only). Fits peak RSS = a + b particles (least squares over "
                "the sizes):\n")
        for case, t, a, b in fits:
            f.write(f"#   {case} threads={t}: a = {a:.4g} B, b = {b:.4g} B/particle\n")
        f.write(",".join(cols) + "\n")
        for r in rows:
            vals = [r["case"], r["dim"], r["threads"], r["n_side"], r["fluid"], r["wall"], r["particles"],
                    r["steps"], f"{r['dt']:.4g}", f"{r['step_s']:.4g}", f"{r['ns_per_pstep']:.4g}",
                    f"{r['prog_wall_s']:.4g}", f"{r['prog_ns_per_pstep']:.4g}", f"{r['child_wall_s']:.4g}",
                    f"{r['child_cpu_s']:.4g}", f"{r['cpu_ns_per_pstep']:.4g}", r["peak_rss"],
                    f"{r['bytes_per_particle']:.1f}", f"{r['prog_bytes_per_particle']:.1f}",
                    f"{r['pairs_per_step'] / r['particles']:.2f}",
                    r["list_builds"], f"{r['load']:.2f}", f"{r['others_cores']:.2f}", int(r["disturbed"]),
                    r["runs"]] + [f"{r['phases'].get(k, float('nan')):.4g}" for k in phase_names]
            f.write(",".join(str(v) for v in vals) + "\n")
    return csv, elapsed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sph", default=os.path.join(ROOT, "build", "sph_engine", "sph"),
                    help="the sph program (default build/sph_engine/sph)")
    ap.add_argument("--quick", action="store_true", help="3 sizes, fewer steps: a smoke run")
    ap.add_argument("--max-particles", type=float, default=1e6, help="largest size (default 1e6)")
    ap.add_argument("--min-particles", type=float, default=1e3, help="smallest size (default 1e3)")
    ap.add_argument("--sizes", type=int, default=7, help="sizes, log-spaced (default 7; --quick: 3)")
    ap.add_argument("--threads", default="1,2", help="thread counts (default 1,2)")
    ap.add_argument("--cases", default="cavity2d,box3d", help="cases (default cavity2d,box3d)")
    ap.add_argument("--out", default=None,
                    help="output stem (default benchmarks/results/scaling, --quick: .../scaling_quick)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of every size, the fastest kept (default 1)")
    ap.add_argument("--retries", type=int, default=2,
                    help="extra runs of a size while its runs are disturbed by other work (default 2)")
    ap.add_argument("--wait-idle", type=float, default=0, metavar="S",
                    help="before every run wait up to S seconds for the other work to leave it its cores "
                         "(default 0: do not wait)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="extra case key for every run (repeatable), as for sph run (TOML values: strings quoted), "
                         "e.g. --set 'sph.pair_gradients=\"recomputed\"'")
    ap.add_argument("--note", default="", help="text for the CSV header, e.g. which engine was built")
    ap.add_argument("--memory-run", action="store_true",
                    help="only the 2 M particle 3D box: peak RSS against 4 GiB")
    ap.add_argument("--memory-steps", type=int, default=5, help="steps of the memory run (default 5)")
    ap.add_argument("--threads-memory", type=int, default=2, help="threads of the memory run (default 2)")
    ap.add_argument("--memory-both", action="store_true",
                    help="memory run also with output.save_last_good_state=false (the copy of the particles)")
    args = ap.parse_args()

    for kv in args.set:
        if "=" not in kv:
            die(f"--set {kv!r}: expected KEY=VALUE, e.g. 'sph.pair_gradients=\"recomputed\"'")
    EXTRA_SETS.extend(args.set)
    args.sph = os.path.abspath(args.sph)
    if not os.access(args.sph, os.X_OK):
        die(f"--sph {args.sph}: no such program (build it: cmake --build <build> --target sph)")
    if args.memory_run:
        return memory_run(args)

    try:
        threads = [int(t) for t in args.threads.split(",")]
    except ValueError:
        die(f"--threads {args.threads!r}: expected comma-separated integers, e.g. 1,2")
    if args.repeat < 1:
        die(f"--repeat {args.repeat}: expected at least 1")
    if args.retries < 0:
        die(f"--retries {args.retries}: expected 0 or more")
    if any(t < 1 for t in threads):
        die(f"--threads {args.threads!r}: thread counts must be at least 1")
    cases = args.cases.split(",")
    for c in cases:
        if c not in CASES:
            die(f"--cases: unknown case {c!r} (known: {', '.join(CASES)})")
    nsizes = 3 if args.quick else args.sizes
    if nsizes < 1:
        die("--sizes must be at least 1")
    lo, hi = args.min_particles, args.max_particles
    if not (0 < lo <= hi):
        die(f"--min-particles {lo:g} / --max-particles {hi:g}: expected 0 < min <= max")
    if args.quick:
        hi = min(hi, 1e5)
    targets = [lo * (hi / lo) ** (k / max(nsizes - 1, 1)) for k in range(nsizes)] if nsizes > 1 else [hi]
    stem = args.out or os.path.join(ROOT, "benchmarks", "results", "scaling_quick" if args.quick else "scaling")
    os.makedirs(os.path.dirname(os.path.abspath(stem)), exist_ok=True)

    load0 = os.getloadavg()
    t_start = time.time()
    rows = []
    with tempfile.TemporaryDirectory(prefix="sphdem_scaling_") as tmp:
        for case in cases:
            for target in targets:
                n_side = lattice_n(case, target)
                steps = steps_for(n_side ** CASES[case][1], args.quick)
                for t in threads:
                    # Best of --repeat runs; a run during which other work took more than a tenth
                    # of the cores this one did not use is disturbed and is run again, up to
                    # --retries times (an undisturbed run beats any disturbed one).
                    best = None
                    runs = 0
                    while runs < args.repeat or (best["disturbed"] and runs < args.repeat + args.retries):
                        if args.wait_idle > 0:
                            wait_idle(args.wait_idle, t)
                        load = os.getloadavg()[0]
                        try:
                            r = one_run(args.sph, case, n_side, t, steps, tmp)
                        except RuntimeError as e:
                            die(str(e))
                        runs += 1
                        r["load"] = load
                        spare = max(0, (os.cpu_count() or 1) - t)
                        r["disturbed"] = not (r["others_cores"] <= spare + 0.1)
                        if best is None or (r["disturbed"], r["ns_per_pstep"]) < (best["disturbed"], best["ns_per_pstep"]):
                            best = r
                    best["runs"] = runs
                    r = best
                    rows.append(r)
                    write_csv(args, stem, rows, cases, threads, load0, t_start, final=False)
                    ph = ", ".join(f"{k} {v:.3g}" for k, v in r["phases"].items())
                    print(f"{case:8s} N={r['particles']:8d} threads={t} steps={r['steps']:4d}: "
                          f"{r['ns_per_pstep']:7.1f} ns/particle-step in the steps "
                          f"({r['prog_ns_per_pstep']:.1f} with snapshots, {r['cpu_ns_per_pstep']:.1f} CPU), "
                          f"peak RSS {r['peak_rss'] / 2**20:.1f} MiB = {r['bytes_per_particle']:.0f} B/particle "
                          f"[{ph} s]; other work {r['others_cores']:.2f} cores"
                          + (" DISTURBED" if r["disturbed"] else "") + f" ({r['runs']} run(s))", flush=True)
    csv, elapsed = write_csv(args, stem, rows, cases, threads, load0, t_start, final=True)
    png = stem + ".png"
    plot(rows, png, "SPH step time per particle-step" + (" (quick)" if args.quick else ""))
    print(f"scaling.py: wrote {csv} and {png} ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
