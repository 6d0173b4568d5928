"""Test scene: a dynamic coupled set (bridge.run(dynamic=True)) that gains and loses beads.

No gravity, no contacts (beads far apart), so each bead's momentum changes only by the fluid force
the coupler sends. A PyRunner placed after NewtonIntegrator acts at these DEM iterations (the
step that starts at O.iter = it; with 3 sub-steps per interval that is interval it // 3,
sub-step it % 3 + 1):
  it 4   erase sphere 1; append sphere 3
  it 9   append a two-sphere clump (members 4, 5, clump 6), a dynamic Box 7 (not coupled: noted)
         and a non-dynamic sphere 8 (not coupled)
  it 11  erase sphere 0
  it 14  append sphere 9 and erase it in the same step (never coupled)
  it 18  erase clump 6 with its members
  it 21  erase spheres 2 and 3 (the set is empty)
  it 27  append sphere 10
$SPHDEM_DYNAMIC_FAULT picks a failure instead:
  box_chosen   dynamic=<function> choosing every appended body: the Box 7 cannot join (error)
  many         at it 4, append $SPHDEM_MANY (default 100000) spheres in one interval
  erase_early  erase sphere 1 from a thread after the HELLO, before the first STEP
  radius_early change sphere 1's radius from a thread after the HELLO (refused)
$SPHDEM_MAX_BEADS sets bridge.run's max_beads.
"""
import os
import threading
import time

import sphdem_bridge as bridge
from yade import O, utils
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Box_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, PyRunner)

fault = os.environ.get("SPHDEM_DYNAMIC_FAULT", "")
R, RHO = 1e-3, 2500.0
mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, density=RHO, frictionAngle=0.5))


def sphere(k, dynamic=True):
    b = utils.sphere((0.01 * k, 0.02, 0.03), R, material=mat)
    b.dynamic = dynamic
    return O.bodies.append(b)


ids = [sphere(k) for k in range(3)]
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
             PyRunner(command="act()", iterPeriod=1)]


def act():
    it = O.iter
    if fault == "many" and it == 4:
        n = int(os.environ.get("SPHDEM_MANY", "100000"))
        side = int(n ** 0.5) + 1
        O.bodies.append([utils.sphere((1 + 3e-4 * (k % side), 1 + 3e-4 * (k // side), 0.5), 1e-4, material=mat)
                         for k in range(n)])
        print(f"dynamic_beads: {n} spheres appended at O.iter {it}", flush=True)
        return
    if fault:
        return
    if it == 4:
        O.bodies.erase(1)
        sphere(3)
    elif it == 9:
        O.bodies.appendClumped([utils.sphere((0.04, 0.05, 0.03), R, material=mat),
                                utils.sphere((0.04 + 1.5 * R, 0.05, 0.03), R, material=mat)])
        O.bodies.append(utils.box((0.08, 0.02, 0.03), (R, R, R), material=mat))
        sphere(6, dynamic=False)
    elif it == 11:
        O.bodies.erase(0)
    elif it == 14:
        O.bodies.erase(sphere(7))
    elif it == 18:
        O.bodies.erase(6, True)
    elif it == 21:
        O.bodies.erase(2)
        O.bodies.erase(3)
    elif it == 27:
        sphere(8)
    else:
        return
    print(f"dynamic_beads: acted at O.iter {it}; {len(O.bodies)} body slots", flush=True)


if fault in ("erase_early", "radius_early"):
    def after_hello():
        while bridge.bridge._link.seq < 1:  # HELLO is the bridge's first message
            time.sleep(0.001)
        if fault == "erase_early":
            O.bodies.erase(1)
        else:
            O.bodies[1].shape.radius *= 1.5
        print(f"dynamic_beads: {fault} after the HELLO", flush=True)
    threading.Thread(target=after_hello, daemon=True).start()

if fault == "box_chosen":
    # Not the default rule: every appended body joins, a Box too.
    O.engines = O.engines[:-1] + [PyRunner(command="O.bodies.append(utils.box((0.08, 0.02, 0.03), (R, R, R), "
                                                   "material=mat))", iterPeriod=1, firstIterRun=4, nDo=1)]
    dyn = lambda b: True  # noqa: E731
else:
    dyn = True
mb = os.environ.get("SPHDEM_MAX_BEADS")
bridge.run(bead_ids=ids, dim=3, dt_crit=1.0, dynamic=dyn, max_beads=int(mb) if mb else None)
