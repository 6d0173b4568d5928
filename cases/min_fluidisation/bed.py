"""Free bed on a floor (cases/min_fluidisation): N^3 glass beads stacked on a simple cubic
lattice of pitch d (touching, solid fraction pi/6, eps = 0.4764), resting on a YADE floor at
z = 0 and held laterally by YADE side walls at x, y = 0 and L; contacts on (Cundall-Strack,
frictionless), no damping, the beads free (dynamic, not blocked). The walls and the floor are
the DEM side's only: the fluid is periodic along all three axes and passes through them (the
floor is the distributor), and the bed fills the box height, so the fluid fraction is uniform
across the periodic faces. Started by sphdem-coupler (never by hand); the sweep (sweep.py) sets

  SPHDEM_MF_N      beads per side (default 14)
  SPHDEM_MF_D      bead diameter [m] (default 0.5e-3)
  SPHDEM_MF_RHO    bead density [kg/m^3] (default 2500)
  SPHDEM_MF_YOUNG  contact modulus [Pa] (default 1e5)

Gravity on the beads is SPHDEM_GRAVITY (the case's coupling.bead_gravity: weight less the
hydrostatic buoyancy, plus the share V G of the imposed pressure gradient, README)."""
import os

import sphdem_bridge as bridge  # first: makes `from yade import ...` work in plain python3
from yade import O, utils
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, Bo1_Wall_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                          NewtonIntegrator)

env = os.environ
N = int(env.get("SPHDEM_MF_N", 14))
D = float(env.get("SPHDEM_MF_D", 0.5e-3))
RHO = float(env.get("SPHDEM_MF_RHO", 2500.0))
YOUNG = float(env.get("SPHDEM_MF_YOUNG", 1e5))
L = N * D
g = tuple(float(c) for c in env.get("SPHDEM_GRAVITY", "0 0 -9.81").split())

mat = O.materials.append(FrictMat(young=YOUNG, poisson=0.25, density=RHO, frictionAngle=0.0))
ids = [O.bodies.append(utils.sphere(((i + 0.5) * D, (j + 0.5) * D, (k + 0.5) * D), D / 2, material=mat))
       for k in range(N) for j in range(N) for i in range(N)]
for axis, pos in ((2, 0.0), (0, 0.0), (0, L), (1, 0.0), (1, L)):
    O.bodies.append(utils.wall(pos, axis=axis, material=mat))
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                             [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             NewtonIntegrator(damping=0.0, gravity=g)]
bridge.run(bead_ids=ids, dim=3, dt_crit=utils.PWaveTimeStep())
