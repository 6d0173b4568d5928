"""The bridge's fixed-set path before and after dynamic bead sets, side by side in one process.

Runs the real interval loop of sphdem_bridge (bridge._serve: the handshake, then per interval
setPermF for every bead, n_sub O.step(), the watch, read pos/vel/angVel, write the shared
segment, send STATE) of two versions of the bridge: A = the one of git revision REV (default
the commit before dynamic sets), B = this tree's, alternately A B A B ..., through an in-process
stand-in for the coupler's socket (WELCOME, then STEP messages, then BYE; no ZeroMQ), shared
memory in a temporary file. Same scene as benchmarks/bridge_watch_overhead.py: N free beads
(r = 1 mm, grid, no contacts) with collider and InteractionLoop, no damping; one YADE thread.
Per-interval figures are the per-thread CPU time of the whole _serve call divided by the
intervals, from runs of 5 and 105 intervals (their difference over 100: no handshake cost)
(time.thread_time: less disturbed by other processes than wall time), medians over the repeats; B/A is the median of the pair-by-pair ratios, the null test A against A.

usage: /usr/bin/python3 benchmarks/bridge_fixed_path_overhead.py [REPEATS] [N ...]
       (default 30; 100 1000 10000; SPHDEM_BENCH_REV=<git revision> for A)
"""
import os
os.environ.setdefault("OMP_NUM_THREADS", "1")
import gc
import importlib
import statistics
import subprocess
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.join(here, "..")
sys.path.insert(0, os.path.join(root, "dem_bridge"))
import sphdem_bridge  # noqa: E402,F401  (YADE on sys.path)
from sphdem_bridge import bridge as bridge_b  # noqa: E402
from yade import O, utils  # noqa: E402
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,  # noqa: E402
                          Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, FrictMat)

repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 30
sizes = [int(a) for a in sys.argv[2:]] or [100, 1000, 10000]
rev = os.environ.get("SPHDEM_BENCH_REV", "HEAD~1")
SHORT, LONG = 5, 105  # intervals per run: the per-interval time is (t_LONG - t_SHORT) / 100 (no handshake cost)
INTERVALS = SHORT

# Version A: the bridge package of `rev`, as package sphdem_bridge_a.
tmp = tempfile.mkdtemp(prefix="sphdem-bench-")
pkg = os.path.join(tmp, "sphdem_bridge_a")
os.makedirs(pkg)
for f in ("__init__.py", "_yade_path.py", "bridge.py", "protocol.py"):
    src = subprocess.run(["git", "-C", root, "show", f"{rev}:dem_bridge/sphdem_bridge/{f}"], capture_output=True,
                         text=True, check=True).stdout
    open(os.path.join(pkg, f), "w").write(src)
sys.path.insert(0, tmp)
bridge_a = importlib.import_module("sphdem_bridge_a.bridge")


class FakeLink:
    """What _serve uses of bridge._Link: WELCOME, INTERVALS STEPs (shm), BYE."""

    def __init__(self, P, n_sub, dt_sub, shm_path):
        self.P, self.mode, self.shm_path = P, "shm", shm_path
        self.coupler_version, self.idle_timeout_s = P.VERSION, 600.0
        self.error_sent, self.running, self.seq = False, True, 0
        dt = n_sub * dt_sub
        self.queue = [P.frame(P.WELCOME, 0, P.WELCOME_FIXED.pack(1, n_sub, dt, dt_sub, 0, 0))]
        self.n = None
        self.n_sub, self.dt_sub = n_sub, dt_sub
        self.sent = 0

    def send(self, msg_type, *parts):
        P = self.P
        if msg_type == P.HELLO:
            self.n = P.HELLO_FIXED.unpack_from(parts[0], 0)[2]
            dt = self.n_sub * self.dt_sub
            for k in range(INTERVALS):
                self.queue.append(P.frame(P.STEP, k + 1, P.STEP_FIXED.pack(k * dt, dt, self.dt_sub, self.n_sub, self.n,
                                                                           P.FLAG_SHM, 0)))
            self.queue.append(P.frame(P.BYE, 99, P.BYE_FIXED.pack(0, 0)))
        self.sent += 1

    def recv(self, timeout_s=None):
        return self.queue.pop(0)

    def send_error(self, text):
        raise RuntimeError(text)


def scene(n):
    O.reset()
    r = 1e-3
    O.materials.append(FrictMat(young=1e7, poisson=0.3, density=2500, frictionAngle=0.5))
    side = int(round(n ** (1.0 / 3))) + 1
    ids = [O.bodies.append(utils.sphere((4 * r * (k % side), 4 * r * ((k // side) % side), 4 * r * (k // side ** 2)), r))
           for k in range(n)]
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                                 [Law2_ScGeom_FrictPhys_CundallStrack()]),
                 NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
    O.dt = 1e-5
    for _ in range(2):
        O.step()  # the collider's first sort, outside the timing
    return ids


def one(mod, n, n_sub):
    global INTERVALS
    t = []
    for INTERVALS in (SHORT, LONG):
        t.append(run_once(mod, n, n_sub))
    return (t[1] * LONG - t[0] * SHORT) / (LONG - SHORT)


def run_once(mod, n, n_sub):
    ids = scene(n)
    shm = os.path.join(tmp, "beads.shm")
    link = FakeLink(mod.P, n_sub, 1e-5, shm)
    gc.collect()
    t = time.thread_time()
    mod._serve(link, ids, 3, 1.0)
    dt = (time.thread_time() - t) / INTERVALS
    gc.unfreeze()  # _serve froze the scene's objects; the next scene is a new one
    assert link.sent == INTERVALS + 1, link.sent
    return dt


print(f"# load average {os.getloadavg()[0]:.1f}; A = bridge of {rev}, B = this tree's; {repeats} interleaved repeats "
      f"of {LONG} - {SHORT} intervals; per-interval thread CPU time of bridge._serve, medians")
print("beads,n_sub,interval_A_ms,interval_B_ms,median_pair_B/A-1,null_test_A/A-1,B-A_us")
for n in sizes:
    for n_sub in (1, 10):
        a, b, a2 = [], [], []
        one(bridge_a, n, n_sub), one(bridge_b, n, n_sub)  # warm-up
        for k in range(repeats):
            order = (bridge_a, bridge_b, bridge_a) if k % 2 else (bridge_b, bridge_a, bridge_a)
            res = {}
            for j, m in enumerate(order):
                res.setdefault(m, []).append(one(m, n, n_sub))
            b.append(res[bridge_b][0])
            a.append(res[bridge_a][0])
            a2.append(res[bridge_a][1])
        ma, mb = statistics.median(a), statistics.median(b)
        ratio = statistics.median(y / x for x, y in zip(a, b))
        null = statistics.median(y / x for x, y in zip(a, a2))
        print(f"{n},{n_sub},{1e3 * ma:.3f},{1e3 * mb:.3f},{ratio - 1:+.2%},{null - 1:+.2%},{1e6 * (mb - ma):+.1f}",
              flush=True)
