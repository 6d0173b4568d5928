#!/usr/bin/python3
"""Particle snapshots of a run: fluid particles coloured by speed (or another field), beads as
circles of their true radius, walls in grey.

  snapshot.py RUN_DIR [--times T ...] [--png FILE] [--field speed] [--arrows] [--slice y=0.06]

RUN_DIR is the --out folder of `sph run` or `sphdem-coupler run`. One panel per requested time
(the nearest snapshot is used; default: the last one), equal aspect, lengths in mm (or m for
domains larger than 0.1 m), one shared colour scale with a colourbar in physical units. Beads come
from beads_<step>.h5 of the same step; when a snapshot has none (a coupled run's t = 0: the DEM
side reports bead states after the first interval) the nearest bead snapshot is drawn and its
time is given in the panel title. 3D runs are drawn as a slice one particle layer thick
(default: the middle of the y range; beads cut by the plane at their cut radius).
Writes RUN_DIR/snapshot.png unless --png is given; prints the path.
"""
import argparse
import glob
import os
import re
import sys
import textwrap

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sphdem_io as io  # noqa: E402

AXES = "xyz"
FIELDS = {  # name: (label, dataset, component or None for a norm/scalar)
    "speed": ("|v|", "velocity", None),
    "vx": ("$v_x$", "velocity", 0),
    "vy": ("$v_y$", "velocity", 1),
    "vz": ("$v_z$", "velocity", 2),
    "pressure": ("p", "pressure", None),
    "density": ("ρ", "density", None),
    "fluid_fraction": ("ε", "fluid_fraction", None),
}


def length_unit(extent, choice="auto"):
    """(scale, name) for lengths: m for domains over 0.1 m, mm below, µm below 1 mm."""
    if choice == "auto":
        choice = "m" if extent > 0.1 else ("mm" if extent > 1e-3 else "um")
    return {"m": (1.0, "m"), "mm": (1e3, "mm"), "um": (1e6, "µm")}[choice]


def value_unit(field, vmax, unit):
    """(scale, unit label) for the colour values: velocities in m/s, mm/s or µm/s."""
    if field in ("speed", "vx", "vy", "vz"):
        if vmax >= 0.1:
            return 1.0, "m/s"
        if vmax >= 1e-4:
            return 1e3, "mm/s"
        return 1e6, "µm/s"
    if field == "pressure" and vmax >= 1e4:
        return 1e-3, "kPa"
    return 1.0, unit


def field_values(d, field):
    label, name, comp = FIELDS[field]
    if name not in d:
        raise SystemExit(f"error: snapshot has no '{name}' field (has: {', '.join(sorted(d))})")
    a = d[name]
    if a.ndim == 2:
        a = np.linalg.norm(a, axis=1) if comp is None else a[:, comp]
    return a


def spacing(d):
    """Particle spacing estimated from the particle volumes (2D masses are per metre of depth)."""
    vol = np.median(d["mass"] / d["density"])
    return float(vol ** (1.0 / d["dimension"]))


def plane(dim, slice_spec, fluid):
    """Plotted axes (i, j), the normal axis k (3D) and the slice coordinate."""
    if dim == 2:
        return 0, 1, None, None
    ax, _, val = (slice_spec or "y=").partition("=")
    if ax not in AXES:
        raise SystemExit(f"error: --slice '{slice_spec}': expected AXIS=VALUE with AXIS one of x, y, z")
    k = AXES.index(ax)
    c = fluid["position"][:, k]
    s = float(val) if val else 0.5 * (c.min() + c.max())
    # Snap to the nearest particle layer so that a plane between two layers shows one of them.
    s = float(c[np.argmin(np.abs(c - s))])
    i, j = [a for a in range(3) if a != k]
    return i, j, k, s


def select(pos, k, s, dx):
    return np.ones(len(pos), bool) if k is None else np.abs(pos[:, k] - s) < 0.5 * dx


def panel_data(run_dir, path, field, slice_spec):
    d = io.load(path)
    w = io.load(path, "wall")
    dx = spacing(d)
    i, j, k, s = plane(d["dimension"], slice_spec, d)
    mf = select(d["position"], k, s, dx)
    mw = select(w["position"], k, s, dx) if len(w["position"]) else np.zeros(0, bool)
    beads = io.load_beads(run_dir, d["step"])
    bead_time = d["time"]
    if beads is None:
        near = nearest_bead_file(run_dir, d["time"])
        if near is not None:
            beads = io.load_beads(run_dir, near)
            bead_time = beads["time"]
    circles = []
    if beads is not None and len(beads["radius"]):
        for p, r in zip(beads["position"], beads["radius"]):
            rc = r if k is None else np.sqrt(max(r * r - (p[k] - s) ** 2, 0.0))
            if rc > 0:
                circles.append((p[i], p[j], rc))
    return dict(time=d["time"], dim=d["dimension"], dx=dx, axes=(i, j, k), slice=s,
                xf=d["position"][mf][:, [i, j]], vf=d["velocity"][mf][:, [i, j]],
                cf=field_values(d, field)[mf], xw=w["position"][mw][:, [i, j]] if len(mw) else np.zeros((0, 2)),
                circles=circles, n_beads=0 if beads is None else len(beads["radius"]),
                bead_time=bead_time, unit=unit_of(path, FIELDS[field][1]))


def unit_of(path, name):
    import h5py
    with h5py.File(path, "r") as f:
        u = f["fluid"][name].attrs.get("unit", b"")
    return u.decode() if isinstance(u, bytes) else str(u)


def nearest_bead_file(run_dir, t):
    """Step of the bead snapshot nearest in time to t, or None."""
    best = None
    for f in glob.glob(os.path.join(run_dir, "beads_*.h5")):
        m = re.match(r"beads_(\d+)\.h5$", os.path.basename(f))
        if m:
            tb = io.snapshot_time(f)
            if best is None or abs(tb - t) < best[0]:
                best = (abs(tb - t), int(m.group(1)))
    return None if best is None else best[1]


def draw_panel(ax, p, norm, cmap, lscale, lunit, arrows=False, vscale=None, dot=0.7,
               bead_colour="tab:red", walls=True):
    """One snapshot panel on `ax`; returns the fluid collection (for a colourbar)."""
    from matplotlib.collections import EllipseCollection, PatchCollection
    from matplotlib.patches import Circle
    dx = p["dx"] * lscale
    if walls and len(p["xw"]):
        ax.add_collection(EllipseCollection(np.full(len(p["xw"]), dot * dx), np.full(len(p["xw"]), dot * dx),
                                            np.zeros(len(p["xw"])), units="xy", offsets=p["xw"] * lscale,
                                            offset_transform=ax.transData, facecolors="0.6",
                                            edgecolors="none", antialiased=False, zorder=1))
    xf = p["xf"] * lscale
    fl = EllipseCollection(np.full(len(xf), dot * dx), np.full(len(xf), dot * dx), np.zeros(len(xf)),
                           units="xy", offsets=xf, offset_transform=ax.transData, cmap=cmap, norm=norm,
                           edgecolors="none", antialiased=False, zorder=2)
    fl.set_array(p["cf"])
    ax.add_collection(fl)
    if arrows and len(xf):
        ax.quiver(xf[:, 0], xf[:, 1], p["vf"][:, 0], p["vf"][:, 1], angles="xy", scale_units="xy",
                  scale=vscale / (1.2 * dx), width=0.0025, color="0.15", zorder=3)
    if p["circles"]:
        ax.add_collection(PatchCollection([Circle((x * lscale, y * lscale), r * lscale) for x, y, r in p["circles"]],
                                          facecolor=bead_colour, edgecolor="k", lw=0.4, alpha=0.9, zorder=4))
    allx = np.vstack([xf, p["xw"] * lscale]) if len(p["xw"]) else xf
    lo, hi = allx.min(0) - 0.5 * dx, allx.max(0) + 0.5 * dx
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    i, j, _ = p["axes"]
    ax.set_xlabel(f"{AXES[i]} [{lunit}]")
    ax.set_ylabel(f"{AXES[j]} [{lunit}]")
    title = f"t = {p['time']:.4g} s"
    if p["circles"] and abs(p["bead_time"] - p["time"]) > 1e-12:
        title += f" (beads: t = {p['bead_time']:.3g} s)"
    ax.set_title(title, fontsize=10)
    return fl


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="example: tools/snapshot.py out/cavity_beads --times 0 0.5 5 10 --arrows")
    ap.add_argument("run_dir", help="run folder (--out of sph or sphdem-coupler)")
    ap.add_argument("--times", type=float, nargs="+", default=None,
                    help="times [s] to draw (nearest snapshot each; default: the last snapshot)")
    ap.add_argument("--png", default=None, help="output figure (default RUN_DIR/snapshot.png)")
    ap.add_argument("--field", choices=sorted(FIELDS), default="speed", help="colour (default: speed |v|)")
    ap.add_argument("--vmin", type=float, default=None, help="colour scale minimum, SI units (default: 0 for speed, else data min)")
    ap.add_argument("--vmax", type=float, default=None, help="colour scale maximum, SI units (default: data max)")
    ap.add_argument("--log", action="store_true",
                    help="logarithmic colour scale (speed: from vmax/1000 unless --vmin; shows weak eddies)")
    ap.add_argument("--arrows", action="store_true", help="velocity arrows on the fluid particles")
    ap.add_argument("--slice", default=None, metavar="AXIS=VALUE",
                    help="3D: plane of the slice, e.g. y=0.06 [m] (default: middle of the y range)")
    ap.add_argument("--cols", type=int, default=3, help="panels per row (default 3)")
    ap.add_argument("--length-unit", choices=["auto", "m", "mm", "um"], default="auto",
                    help="unit of the axes (default: mm, or m for domains over 0.1 m)")
    ap.add_argument("--dot", type=float, default=0.7, help="particle dot diameter in particle spacings (default 0.7)")
    ap.add_argument("--panel-size", type=float, default=3.2, help="panel height [in] (default 3.2)")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the PNG (default 110)")
    ap.add_argument("--title", default=None, help="figure title (default: run folder name and legend)")
    a = ap.parse_args(argv)
    if a.cols < 1:
        ap.error("--cols must be at least 1")

    files = io.snapshots(a.run_dir)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize
    picks = io.nearest_snapshots(files, a.times) if a.times else [(files[-1], io.snapshot_time(files[-1]))]
    if a.times:
        all_t = sorted({io.snapshot_time(f) for f in files})
        gap = np.median(np.diff(all_t)) if len(all_t) > 1 else 0.0
        for t, (_, tf) in zip(a.times, picks):
            if abs(tf - t) > 0.5 * gap + 1e-9:
                print(f"warning: no snapshot near t = {t:g} s; drawing t = {tf:g} s "
                      f"(snapshots span {all_t[0]:g}-{all_t[-1]:g} s)", file=sys.stderr)
    panels = [panel_data(a.run_dir, f, a.field, a.slice) for f, _ in picks]

    vals = np.concatenate([p["cf"] for p in panels])
    vmin = a.vmin if a.vmin is not None else (0.0 if a.field == "speed" else float(vals.min()))
    vmax = a.vmax if a.vmax is not None else float(vals.max())
    if vmax <= vmin:  # e.g. everything at rest at t = 0
        vmax = vmin + (abs(vmin) * 1e-3 or (0.01 if a.field in ("speed", "vx", "vy", "vz") else 1.0))
    vs, vunit = value_unit(a.field, max(abs(vmin), abs(vmax)), panels[0]["unit"])
    for p in panels:
        p["cf"] = p["cf"] * vs
    if a.log:
        if a.vmin is None:
            vmin = 1e-3 * vmax
        if vmin <= 0:
            raise SystemExit("error: --log needs a positive colour range (give --vmin > 0)")
        norm = LogNorm(vmin * vs, vmax * vs, clip=True)
    else:
        norm = Normalize(vmin * vs, vmax * vs)
    # Arrows: the 90th percentile of the drawn speeds spans 1.2 particle spacings.
    speeds = np.concatenate([np.linalg.norm(p["vf"], axis=1) for p in panels])
    vscale = float(np.percentile(speeds, 90)) if len(speeds) else 0.0
    vscale = vscale or float(speeds.max() if len(speeds) else 0.0) or 1.0

    first = panels[0]
    ext = np.ptp(np.vstack([first["xf"], first["xw"]]) if len(first["xw"]) else first["xf"], axis=0)
    lscale, lunit = length_unit(float(ext.max()), a.length_unit)
    n = len(panels)
    cols = min(a.cols, n)
    rows = (n + cols - 1) // cols
    aspect = float(np.clip((ext[0] + first["dx"]) / (ext[1] + first["dx"]), 0.25, 3.0))
    h = a.panel_size
    fig, axes = plt.subplots(rows, cols, figsize=(cols * (h * aspect + 0.7) + 1.0, rows * (h + 0.55) + 0.5),
                             squeeze=False, layout="constrained")
    cmap = "viridis"
    fl = None
    for k, p in enumerate(panels):
        fl = draw_panel(axes[k // cols][k % cols], p, norm, cmap, lscale, lunit, a.arrows, vscale, a.dot)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    label = FIELDS[a.field][0]
    fig.colorbar(fl, ax=axes.ravel().tolist(), shrink=0.85 if rows > 1 else 0.95,
                 label=f"{label} [{vunit}]" if vunit not in ("", "-") else label)
    name = os.path.basename(os.path.normpath(a.run_dir))
    what = {"speed": "speed"}.get(a.field, a.field.replace("_", " "))
    legend = f"fluid coloured by {what}{' (log scale)' if a.log else ''}, walls grey" + (", beads red (to scale)" if first["n_beads"] else "")
    if first["dim"] == 3:
        i, j, k = first["axes"]
        legend += f"; slice {AXES[k]} = {first['slice'] * lscale:.3g} {lunit}"
    title = a.title if a.title is not None else f"{name}: {legend}"
    fig.suptitle(textwrap.fill(title, max(30, int(fig.get_figwidth() * 11))), fontsize=10)
    png = a.png or os.path.join(a.run_dir, "snapshot.png")
    io.save_png(fig, png, a.dpi)
    print(png)


if __name__ == "__main__":
    main()
