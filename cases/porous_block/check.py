#!/usr/bin/python3
"""Flow through the porous block (porous_block_flow.toml) against the drag law's prediction.

Steady one-dimensional flow through a layer of fixed beads (N beads of diameter d, layer b = NY
pitches thick, fluid fraction eps_n = 1 - N V / (slab b L_x) in the layer) in a box periodic
along x and y, the fluid driven by a body force g along -y (none on the beads):
  * the free fluid does not accelerate, so its pressure is hydrostatic, dp/dy = rho g_y; over
    one period the pressure must come back, so across the layer it rises by rho |g| (L_y - b);
  * the fluid in the layer (the two-fluid balance the coupler implements: the fluid feels -grad p,
    the beads -V grad p and the fluid their reaction, so the fluid's net share is -eps grad p)
    carries eps_n rho |g| (L_y - b) / b + eps_n rho |g| per unit volume, which the drag takes:
    F_d = eps_n rho |g| L_y L_x slab / N per bead (the rest of the fluid's weight, (1 - eps_n)
    rho |g| (L_y - b) L_x slab, reaches the beads as buoyancy);
  * the interstitial velocity in the layer is u = U / eps_n (U: the flow rate per unit width,
    the velocity of the free fluid), and the drag law gives gamma(eps, u) u = F_d.
Prediction U_law: gamma evaluated at eps_n. The coupler evaluates the law at the fluid fraction it
computes at the beads (eps_b, the kernel sum) and the fluid velocity it samples there (u_b); both
are printed with the measured U: the mean v_y of the fluid particles with eps > 0.999, averaged
over the snapshots of the last --passages lattice passages, t_end - n dx/U ... t_end (the fluid lattice slides
through the fixed band; with h = dx the kernel sums at the beads depend on the lattice's offset
from them, and U varies with period dx/U by a few per cent), which must start after --from.

Usage: cases/porous_block/check.py OUT [--case porous_block_flow.toml] [--from 0.6]
                                   [--expect-within PCT]
"""
import argparse
import glob
import math
import os
import sys
import tomllib

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "cavity_beads"))
import beads_common as scene  # noqa: E402


def gamma_di_felice(d, rho, mu, eps, slip):
    """di_felice_1994 per-bead coefficient [kg/s] (coupler/scheme/include/sphdem/coupling/drag_laws.hpp)."""
    re = eps * rho * d * slip / mu
    beta = 3.7 if re <= 0 else 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re)) ** 2)
    return 3 * math.pi * mu * d * (1 + 0.15 * re ** 0.687) * eps ** (1 - beta)


def solve_u(F, d, rho, mu, eps):
    """Slip u with gamma(eps, u) u = F (bisection in log u)."""
    lo, hi = 1e-12, 10.0
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if gamma_di_felice(d, rho, mu, eps, mid) * mid > F:
            hi = mid
        else:
            lo = mid
    return math.sqrt(lo * hi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--case", default=os.path.join(HERE, "porous_block_flow.toml"))
    ap.add_argument("--from", dest="t0", type=float, default=0.1,
                    help="end of the start-up [s]: the averaging window must start after it")
    ap.add_argument("--passages", type=int, default=2, help="lattice passages dx/U to average over (default 2)")
    ap.add_argument("--expect-within", type=float, default=None, metavar="PCT",
                    help="exit 1 unless |U / U_law - 1| <= PCT %% (tests)")
    a = ap.parse_args()
    with open(a.case, "rb") as f:
        c = tomllib.load(f)
    if c["coupling"]["drag_law"] != "di_felice_1994":
        raise SystemExit(f"check.py: {a.case}: coupling.drag_law must be di_felice_1994 (the one written here)")
    rho, nu = c["fluid"]["density"], c["fluid"]["viscosity"]
    mu = rho * nu
    lo, hi = c["domain"]["lo"], c["domain"]["hi"]
    Lx, Ly = hi[0] - lo[0], hi[1] - lo[1]
    g = abs(c["body_force"]["gravity"][1])
    d, N, b = scene.D, scene.NX * scene.NY, scene.NY * scene.PITCH
    slab = c["coupling"].get("slab_thickness", d)
    V2 = math.pi * d ** 3 / 6 / slab
    eps_n = 1 - N * V2 / (b * Lx)
    F = eps_n * rho * g * Ly * Lx * slab / N
    u_law = solve_u(F, d, rho, mu, eps_n)
    U_law = eps_n * u_law
    dx = c["sph"]["spacing"]
    snaps = []
    for fn in sorted(glob.glob(os.path.join(a.out, c["case"]["name"] + "_*.h5"))):
        with h5py.File(fn, "r") as h:
            fl = h["fluid"]
            e = fl["fluid_fraction"][:]
            snaps.append((float(h.attrs["time"]), -float(fl["velocity"][:, 1][e > 0.999].mean())))
    if len(snaps) < 2:
        raise SystemExit(f"check.py: fewer than two fluid snapshots in {a.out}")
    t_end, U_end = snaps[-1]
    t_win = t_end - a.passages * dx / max(U_end, 1e-300)
    if t_win < a.t0:
        raise SystemExit(f"check.py: {a.passages} lattice passage(s) dx/U = {dx / U_end:.3g} s before t = {t_end:.3g} s start at "
                         f"{t_win:.3g} s, inside the start-up (--from {a.t0} s): run longer")
    win = [(t, u) for t, u in snaps if t >= t_win]
    Us, ts = [u for _, u in win], [t for t, _ in win]
    beads = sorted(glob.glob(os.path.join(a.out, "beads_*.h5")))
    with h5py.File(beads[-1], "r") as h:
        eps_b = float(h["beads/fluid_fraction"][:].mean())
        u_b = -float(h["beads/fluid_velocity"][:, 1].mean())
        v_b = float(np.abs(h["beads/velocity"][:, 1]).max())
    U = float(np.mean(Us))
    err = 100 * (U / U_law - 1)
    print(f"layer: N = {N} beads, d = {d:g} m, b = {b:g} m, eps_n = {eps_n:.4f}; body force {g:g} m/s^2")
    print(f"drag per bead F_d = {F:.4e} N; law at eps_n: interstitial u = {u_law:.4e} m/s, U_law = {U_law:.4e} m/s"
          f" (Re_p {eps_n * rho * d * u_law / mu:.3f})")
    print(f"measured over {len(Us)} snapshots t = {min(ts):.3g}..{max(ts):.3g} s: U = {U:.4e} m/s "
          f"(min {min(Us):.4e}, max {max(Us):.4e}); U / U_law - 1 = {err:+.2f} %")
    print(f"coupler at the beads (last snapshot): eps_b = {eps_b:.4f}, sampled u_b = {u_b:.4e} m/s "
          f"(U / eps_n = {U / eps_n:.4e}), fastest bead {v_b:.2e} m/s")
    # What the law gives with the coupler's own eps_b and u_b = U (no interstitial speed-up).
    U_b = solve_u(F, d, rho, mu, eps_b)
    print(f"law at eps_b with u = U: U = {U_b:.4e} m/s ({100 * (U / U_b - 1):+.2f} %)")
    if a.expect_within is not None and not abs(err) <= a.expect_within:
        print(f"FAILED: |U / U_law - 1| = {abs(err):.2f} % > {a.expect_within} %", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
