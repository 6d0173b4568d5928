"""Hindered settling (cases/hindered_settling): N^3 glass beads in a fully periodic YADE cell
that matches the fluid box, contacts on (Cundall-Strack, frictionless), no damping. Started by
sphdem-coupler (never by hand); the sweep (run_sweep.py) sets the environment:

  SPHDEM_HS_PHI    solid fraction phi (default 0.2): lattice pitch (pi d^3 / (6 phi))^(1/3)
  SPHDEM_HS_N      beads per side of the starting lattice (default: the fluid box's length,
                   SPHDEM_DOMAIN_HI from the coupler, over the pitch; 11 for hindered_settling.toml)
  SPHDEM_HS_D      bead diameter [m] (default 0.5e-3)
  SPHDEM_HS_RHO    bead density [kg/m^3] (default 2500)
  SPHDEM_HS_YOUNG  contact modulus [Pa] (default 1e5; overlaps below 2 % of the radius here)
  SPHDEM_HS_SEED   seed of the lattice perturbation (default 1)

Start: a simple cubic lattice, each bead displaced at random by up to 0.45 of the gap
(pitch - d) along each axis, so that no two touch (random sequential addition cannot reach
phi = 0.4). The box is N pitches long, the fluid's (case file [domain], set by run_sweep.py);
the bridge checks that the cell and the box agree. Gravity on the beads is SPHDEM_GRAVITY (the
case's coupling.bead_gravity: the beads' weight less the buoyancy of the mixture's hydrostatic
pressure gradient, README)."""
import math
import os
import random

import sphdem_bridge as bridge  # first: makes `from yade import ...` work in plain python3
from yade import O, utils
from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                          Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator)

env = os.environ
PHI = float(env.get("SPHDEM_HS_PHI", 0.2))
D = float(env.get("SPHDEM_HS_D", 0.5e-3))
PITCH = (math.pi * D ** 3 / (6.0 * PHI)) ** (1.0 / 3.0)
if "SPHDEM_HS_N" in env:
    N = int(env["SPHDEM_HS_N"])
else:
    box = float(env.get("SPHDEM_DOMAIN_HI", "0 0 0").split()[0]) - float(env.get("SPHDEM_DOMAIN_LO", "0 0 0").split()[0])
    N = max(1, round(box / PITCH))
RHO = float(env.get("SPHDEM_HS_RHO", 2500.0))
YOUNG = float(env.get("SPHDEM_HS_YOUNG", 1e5))
rng = random.Random(int(env.get("SPHDEM_HS_SEED", 1)))
L = N * PITCH
amp = 0.45 * (PITCH - D)
g = tuple(float(c) for c in env.get("SPHDEM_GRAVITY", "0 0 -9.81").split())

O.periodic = True
O.cell.setBox(L, L, L)
mat = O.materials.append(FrictMat(young=YOUNG, poisson=0.25, density=RHO, frictionAngle=0.0))
ids = []
for k in range(N):
    for j in range(N):
        for i in range(N):
            c = [(q + 0.5) * PITCH + rng.uniform(-amp, amp) for q in (i, j, k)]
            ids.append(O.bodies.append(utils.sphere(tuple(c), D / 2, material=mat)))
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             NewtonIntegrator(damping=0.0, gravity=g)]
bridge.run(bead_ids=ids, dim=3, dt_crit=utils.PWaveTimeStep())
