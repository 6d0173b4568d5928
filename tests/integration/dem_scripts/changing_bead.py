"""Test scene: the one bead of cases/settling_sphere, changed by the script during the run.

The bridge must refuse every change to a coupled bead after the handshake (exit 3 of the
coupler, a message naming the bead). $SPHDEM_CHANGE picks the change, $SPHDEM_CHANGE_ITER
(default 50) the DEM iteration at which a PyRunner makes it:
  none        no change (the control)
  erase       O.bodies.erase(id)
  radius      shape.radius x 1.5 (mass kept)
  mass        state.mass x 2
  nondynamic  dynamic = False
  blocked     state.blockedDOFs = 'xyzXYZ'
  release     the bead is a member of a two-sphere clump (its partner not coupled), released
  handshake   radius x 1.5 from a thread, after the HELLO and before the first STEP
  other       erases a sphere that is not coupled (allowed: the run goes on)
$SPHDEM_DYNAMIC=1 runs the same with bridge.run(dynamic=True): an erased bead leaves the set and
the run goes on; the other changes are still refused.
"""
import os
import threading
import time

import sphdem_bridge as bridge
from yade import O, utils
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, PyRunner)

change = os.environ.get("SPHDEM_CHANGE", "none")
at = int(os.environ.get("SPHDEM_CHANGE_ITER", "50"))
D, RHO_P, X0 = 100e-6, 2500.0, (0.01, 0.012, 0.0)  # as cases/settling_sphere/settling_sphere.py

g = tuple(float(c) for c in os.environ.get("SPHDEM_GRAVITY", "0 -9.81 0").split())
glass = O.materials.append(FrictMat(young=1e7, poisson=0.25, density=RHO_P, frictionAngle=0.0))
if change == "release":
    # Three members: releasing one leaves a valid two-member clump (YADE keeps at least two).
    clump, members = O.bodies.appendClumped([utils.sphere((X0[0] + k * D, X0[1], 0.0), D / 2, material=glass)
                                             for k in range(3)])
    bead = members[0]
else:
    bead = O.bodies.append(utils.sphere(X0, D / 2, material=glass))
spare = O.bodies.append(utils.sphere((0.005, 0.005, 0.0), D / 2, material=glass))  # not coupled
O.bodies[spare].dynamic = False
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             NewtonIntegrator(damping=0.0, gravity=g)]


def act():
    b = O.bodies[bead]
    if change == "erase":
        O.bodies.erase(bead)
    elif change == "radius":
        b.shape.radius *= 1.5
    elif change == "mass":
        b.state.mass *= 2
    elif change == "nondynamic":
        b.dynamic = False
    elif change == "blocked":
        b.state.blockedDOFs = "xyzXYZ"
    elif change == "release":
        O.bodies.releaseFromClump(bead, clump)
    elif change == "other":
        O.bodies.erase(spare)
    print(f"changing_bead: {change} at O.iter {O.iter}, O.time {O.time!r}", flush=True)


if change in ("erase", "radius", "mass", "nondynamic", "blocked", "release", "other"):
    O.engines = O.engines + [PyRunner(command="act()", iterPeriod=1, firstIterRun=at, nDo=1)]
if change == "handshake":
    def after_hello():
        while bridge.bridge._link.seq < 1:  # HELLO is the bridge's first message
            time.sleep(0.001)
        O.bodies[bead].shape.radius *= 1.5
        print("changing_bead: radius changed after the HELLO", flush=True)
    threading.Thread(target=after_hello, daemon=True).start()

bridge.run(bead_ids=[bead], dim=2, dt_crit=1.0, dynamic=os.environ.get("SPHDEM_DYNAMIC", "0") == "1")
