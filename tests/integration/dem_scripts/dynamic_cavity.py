"""Coupler integration scene: a dynamic coupled set in cases/cavity_beads (2D, no gravity).

Starts with 4 beads (r = 0.1 mm, rho 2500) on a row at y = 5 mm; a PyRunner after NewtonIntegrator
(every 1000 DEM iterations) appends one bead every 3000 iterations (64 slots, 0.5 mm apart on 4
rows, the slot by the iteration) and erases the oldest coupled bead still there every 5000
iterations (the coarse cavity runs 2000 sub-steps per interval), from the scene's state only
(O.iter and the bodies), so that a restart from a checkpoint (O.load) continues the same changes.
Contacts frictionless, the interaction loop sorted (restarts bit for bit). Used by
tests/integration/coupled_restart_test.py (mode dynamic).
"""
import sphdem_bridge as bridge
from yade import O, utils
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, PyRunner)

R = 1e-4
mat = O.materials.append(FrictMat(young=1e6, poisson=0.25, density=2500, frictionAngle=0.0))
ids = [O.bodies.append(utils.sphere((0.002 + 0.002 * i, 0.005, 0), R, material=mat)) for i in range(4)]
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()], loopOnSortedInteractions=True),
             NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
             PyRunner(command="change()", iterPeriod=1000)]


def change():
    it = O.iter
    if it > 0 and it % 3000 == 0:
        k = (it // 3000) % 64
        O.bodies.append(utils.sphere((0.0015 + 0.0005 * (k % 16), 0.002 + 0.0015 * (k // 16), 0), R, material=mat))
    if it > 0 and it % 5000 == 0:
        for b in O.bodies:
            if b is not None and b.dynamic:
                O.bodies.erase(b.id)
                break


bridge.run(bead_ids=ids, dim=2, dt_crit=utils.PWaveTimeStep(), dynamic=True)
