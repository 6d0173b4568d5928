#!/usr/bin/env pvpython
"""Opens a run's XDMF indexes with ParaView's own Python and its XDMF readers, as a user would,
and checks what ParaView reads against the HDF5 snapshots: the time values, and at every time
step (the pipeline is updated there) the point sets (fluid and wall, or beads), their number of
points, their coordinates, one vertex cell per point (XDMFReader; the Xdmf3 readers make no
cells from these files), and the point arrays (velocity, pressure, density for the fluid and
wall, velocity, fluid_force, radius, fluid_fraction for beads, plus every attribute the index
names), each equal to its HDF5 dataset. Exits 1 on any difference.

Usage (pvpython, or /usr/bin/python3 with Debian's python3-paraview):
    open_in_paraview.py RUN_FOLDER_OR_XDMF ...            # every .xdmf of a finished run
    open_in_paraview.py --run PROGRAM CASE_FILE            # a short run first (t = 0 .. 0.05 s)
    open_in_paraview.py --run-coupled COUPLER CASE SCRIPT  # a short coupled run, its bead index
    --reader XDMFReader (default) | Xdmf3ReaderS | Xdmf3ReaderT | a comma list | all
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import h5py
import numpy as np
from paraview import simple
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkDataObject

READERS = ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT")
REQUIRED = {"fluid": ("velocity", "pressure", "density"), "wall": ("velocity", "pressure", "density"),
            "beads": ("velocity", "fluid_force", "radius", "fluid_fraction")}


def open_reader(name, path):
    if name == "XDMFReader":  # ParaView's XDMF 2 reader (reads these XDMF 3 files too)
        return simple.XDMFReader(FileNames=[path])
    return getattr(simple, name)(FileName=[path])


def leaves(obj):
    """The point sets of a reader's output, in file order (composite data walked depth first)."""
    if obj is None:
        return []
    if not obj.IsA("vtkCompositeDataSet"):
        return [obj]
    out, it = [], obj.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        out.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    return out


def snapshots(xdmf):
    """(file name, time) of the index's HDF5 snapshots in the folder, by step."""
    folder, stem = os.path.dirname(xdmf), os.path.basename(xdmf)[: -len(".xdmf")]
    pattern = re.compile(re.escape(stem) + r"_\d{8}\.h5$")
    out = []
    for f in sorted(f for f in os.listdir(folder) if pattern.match(f)):
        with h5py.File(os.path.join(folder, f), "r") as h:
            out.append((f, float(h.attrs["time"])))
    return out


def check(xdmf, reader_name, errors):
    def fail(msg):
        errors.append(f"{os.path.basename(xdmf)} ({reader_name}): {msg}")

    folder = os.path.dirname(xdmf)
    snaps = snapshots(xdmf)
    if not snaps:
        return fail("no HDF5 snapshots beside it")
    # Point set names per time step, in the index's order (the reader keeps it).
    grid_names = []
    for g in ET.parse(xdmf).getroot().find("Domain/Grid").findall("Grid"):
        grids = [g] if g.get("GridType") == "Uniform" else g.findall("Grid")
        grid_names.append([(x.get("Name"), [a.get("Name") for a in x.findall("Attribute")]) for x in grids])
    reader = open_reader(reader_name, xdmf)
    reader.UpdatePipelineInformation()
    times = reader.TimestepValues
    times = list(times) if hasattr(times, "__len__") else [times]
    want = [t for _, t in snaps]
    if len(times) != len(want) or any(abs(a - b) > 1e-12 * max(1.0, b) for a, b in zip(times, want)):
        fail(f"time values {times}, HDF5 snapshots {want}")
        simple.Delete(reader)
        return
    points, cell_less = 0, set()
    for (fname, t), names in zip(snaps, grid_names):
        reader.UpdatePipeline(t)
        out = reader.GetClientSideObject().GetOutputDataObject(0)
        if not names:
            # An empty collection: a snapshot without beads (a dynamic bead set). Zero points; the
            # readers give empty data no time of its own (it keeps the previous step's).
            with h5py.File(os.path.join(folder, fname), "r") as h:
                n = sum(h[k]["position"].shape[0] for k in h if "position" in h[k])
            got = sum(ds.GetNumberOfPoints() for ds in leaves(out))
            if n != 0 or got != 0:
                fail(f"t = {t}: the index has no point set, HDF5 has {n} points, ParaView {got}")
            continue
        got_t = out.GetInformation().Get(vtkDataObject.DATA_TIME_STEP())
        if got_t is None or abs(got_t - t) > 1e-12 * max(1.0, t):
            fail(f"asked for t = {t}, the pipeline returned t = {got_t}")
        sets = leaves(out)
        if len(sets) != len(names):
            fail(f"t = {t}: {len(sets)} point sets, the index has {[n for n, _ in names]}")
            continue
        with h5py.File(os.path.join(folder, fname), "r") as h:
            for ds, (group, attrs) in zip(sets, names):
                g = h[group]
                n = g["position"].shape[0]
                if ds.GetNumberOfPoints() != n:
                    fail(f"t = {t}, {group}: {ds.GetNumberOfPoints()} points, HDF5 has {n}")
                    continue
                points += n
                cells = ds.GetNumberOfCells()
                if cells == 0:
                    cell_less.add(group)
                elif cells != n or any(ds.GetCell(c).GetNumberOfPoints() != 1 for c in (0, cells - 1)):
                    fail(f"t = {t}, {group}: {cells} cells for {n} points (one vertex per point expected)")
                if not np.array_equal(vtk_to_numpy(ds.GetPoints().GetData()), g["position"][()]):
                    fail(f"t = {t}, {group}: point coordinates differ from {fname}:/{group}/position")
                pd = ds.GetPointData()
                for a in sorted(set(REQUIRED.get(group, ())) | set(attrs)):
                    arr = pd.GetArray(a)
                    if arr is None:
                        fail(f"t = {t}, {group}: no point array '{a}'")
                    elif a not in g:
                        fail(f"t = {t}, {group}: point array '{a}' has no dataset {fname}:/{group}/{a}")
                    elif not np.array_equal(vtk_to_numpy(arr), g[a][()]):
                        fail(f"t = {t}, {group}: array '{a}' differs from {fname}:/{group}/{a}")
    simple.Delete(reader)
    # ParaView 5.11's Xdmf3 readers make no cells from a Polyvertex topology without a
    # connectivity item: the data are there, but only the Point Gaussian representation draws them.
    if cell_less and reader_name == "XDMFReader":
        fail(f"no vertex cells in {sorted(cell_less)}: the default representation would draw nothing")
    note = f" (no cells in {', '.join(sorted(cell_less))}: draw with Point Gaussian)" if cell_less else ""
    print(f"{os.path.basename(xdmf)} ({reader_name}): {len(times)} time steps "
          f"{times[0]:g} .. {times[-1]:g} s, {points} points checked{note}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="*", help="run folders or .xdmf files")
    ap.add_argument("--run", nargs=2, metavar=("PROGRAM", "CASE"), help="run CASE to t = 0.05 s first")
    ap.add_argument("--run-coupled", nargs=3, metavar=("COUPLER", "CASE", "DEM_SCRIPT"),
                    help="run a coupled CASE with DEM_SCRIPT to t = 0.009 s first (its environment as given)")
    ap.add_argument("--reader", default="XDMFReader", help="one of " + ", ".join(READERS) + ", a comma list, or all")
    args = ap.parse_args()
    readers = READERS if args.reader == "all" else tuple(args.reader.split(","))
    if any(r not in READERS for r in readers):
        ap.error(f"--reader {args.reader}: choose from {', '.join(READERS)} or all")
    with tempfile.TemporaryDirectory() as tmp:
        paths = list(args.paths)
        if args.run:
            subprocess.run([args.run[0], "run", args.run[1], "--out", tmp, "--end", "0.05", "--set",
                            "output.interval=0.01", "--set", "output.start=0", "-q"], check=True)
            paths.append(tmp)
        if args.run_coupled:
            out = os.path.join(tmp, "coupled")
            subprocess.run([args.run_coupled[0], "run", args.run_coupled[1], "--dem", args.run_coupled[2], "--out", out,
                            "--end", "0.009", "--set", "output.interval=0.002", "--threads", "1", "--quiet"], check=True)
            paths.append(os.path.join(out, "beads.xdmf"))
        files = []
        for p in paths:
            files += sorted(os.path.join(p, f) for f in os.listdir(p) if f.endswith(".xdmf")) \
                if os.path.isdir(p) else [p]
        if not files:
            sys.exit("open_in_paraview: no .xdmf file given or found")
        errors = []
        for f in files:
            for r in readers:
                check(os.path.abspath(f), r, errors)
    for e in errors:
        print("FAIL", e, file=sys.stderr)
    sys.exit(1 if errors else 0)


if __name__ == "__main__":
    main()
