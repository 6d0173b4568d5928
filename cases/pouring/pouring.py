"""Beads poured into the tank of cases/pouring (started by sphdem-coupler, never by hand).

A dynamic coupled set (bridge.run(dynamic=True), docs/writing-a-yade-script.md, "Dynamic bead
sets"): the set starts empty; a PyRunner appends a layer of 100 beads (10 x 10 on a 1.6 mm
pitch over the middle of the tank, each moved by up to 0.3 mm, seeded), released at 0.3 m/s downwards, every 0.01 s from
t = 0.01 s, 20 layers (2000 beads), at z = 35 mm (15 mm above the water). Each joins the coupling at the end
of the interval in which it was appended. The tank's walls are YADE walls (not coupled). Gravity
from the case file (SPHDEM_GRAVITY). $SPHDEM_POUR_LAYERS overrides the number of layers.
"""
import os
import random

import sphdem_bridge as bridge  # first: makes `from yade import ...` work in plain python3
from yade import O, utils
from yade.wrapper import (ViscElMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Wall_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                          Ip2_ViscElMat_ViscElMat_ViscElPhys, Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator,
                          PyRunner)

D, RHO_P = 0.6e-3, 2500.0      # bead diameter [m], density [kg/m^3]
L, Z_POUR = 0.02, 0.035        # tank side [m], height of the poured layers [m]
LAYERS = int(os.environ.get("SPHDEM_POUR_LAYERS", "20"))
PERIOD = 0.01                  # s between layers
V_POUR = 0.3                   # m/s downwards at release: the layer before is 3 mm lower by the next one
g = tuple(float(c) for c in os.environ.get("SPHDEM_GRAVITY", "0 0 -9.81").split())

# Visco-elastic contacts: restitution 0.3 (the beads come to rest on the bed; elastic ones kept
# bouncing out of the water), contact time 0.2 ms: YADE's step 1e-5 s (tc / 20), the overlap under
# five layers of beads about 3e-4 d.
TC = 2e-4
glass = O.materials.append(ViscElMat(en=0.3, et=1.0, tc=TC, density=RHO_P, frictionAngle=0.3))
for axis, pos in ((0, 0.0), (0, L), (1, 0.0), (1, L), (2, 0.0)):
    O.bodies.append(utils.wall(pos, axis=axis, material=glass))
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                             [Law2_ScGeom_ViscElPhys_Basic()]),
             NewtonIntegrator(damping=0.0, gravity=g),
             PyRunner(command="pour()", virtPeriod=PERIOD, initRun=False)]


def pour():
    # The layer from the scene's own state (its count of bodies), so a restart goes on as the
    # run that saved would have.
    layer = (len(O.bodies) - 5) // 100
    if layer >= LAYERS:
        return
    rnd = random.Random(layer)
    beads = []
    for i in range(10):
        for j in range(10):
            x = L / 2 + 1.6e-3 * (i - 4.5) + rnd.uniform(-3e-4, 3e-4)
            y = L / 2 + 1.6e-3 * (j - 4.5) + rnd.uniform(-3e-4, 3e-4)
            b = utils.sphere((x, y, Z_POUR), D / 2, material=glass)
            b.state.vel = (0.0, 0.0, -V_POUR)
            beads.append(b)
    O.bodies.append(beads)


# The scene holds no sphere yet: the step is set by the contact time (with coupling.dem_dt_safety 0.5: tc / 20).
bridge.run(bead_ids=[], dim=3, dt_crit=TC / 10, dynamic=True)
