"""Flow through the porous block (cases/porous_block/porous_block_flow.toml): the Fig. 4 band of
20 x 4 beads (cases/cavity_beads/beads_common.py) with rho_p = 1e12 kg/m^3 (paper: 1e8) in a
periodic box, no gravity on the beads (the body force drives the fluid only), no contacts (the
beads stay put). Started by sphdem-coupler (never by hand)."""
import os
import sys

os.environ.setdefault("SPHDEM_BEADS_RHO", "1e12")  # not 1e8: under the drag of the through-flow a 1e8 bead
# would reach 0.3 % of the fluid speed in 0.4 s; at 1e12 3e-7 %
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cavity_beads"))
import sphdem_bridge as bridge  # noqa: E402
from yade import O, utils  # noqa: E402
from yade.wrapper import FrictMat, ForceResetter, NewtonIntegrator  # noqa: E402
import beads_common as scene  # noqa: E402

mat = O.materials.append(FrictMat(young=1e6, poisson=0.25, density=scene.RHO, frictionAngle=0.0))
ids = [O.bodies.append(utils.sphere(c, scene.D / 2, material=mat)) for c in scene.centres()]
O.engines = [ForceResetter(), NewtonIntegrator(damping=0.0, gravity=(0.0, 0.0, 0.0))]
bridge.run(bead_ids=ids, dim=2, dt_crit=utils.PWaveTimeStep())
