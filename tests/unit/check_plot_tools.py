#!/usr/bin/python3
"""The plotting tools on a tiny run: tools/snapshot.py and tools/timeseries.py write a PNG from a
short Poiseuille run (0.01 s, 3 snapshots), tools/channel_profiles.py too; every tool exits
non-zero and names the folder when the run folder is missing or holds no snapshots.

Usage: check_plot_tools.py SPH_PROGRAM SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

PY = sys.executable
TOOLS = ("snapshot.py", "timeseries.py", "cavity_profiles.py", "channel_profiles.py", "hydrostatic.py",
         "coupled_figures.py")


def run(args):
    return subprocess.run(args, capture_output=True, text=True)


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n"


def main():
    sph, src = sys.argv[1], sys.argv[2]
    tools = os.path.join(src, "tools")
    case = os.path.join(src, "cases", "poiseuille", "poiseuille.toml")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        subprocess.run([sph, "run", case, "--out", out, "--end", "0.01", "--set", "output.interval=0.005", "-q"],
                       check=True)
        for tool, extra in (("snapshot.py", ["--times", "0", "0.01", "--arrows"]), ("timeseries.py", []),
                            ("channel_profiles.py", ["--times", "0.005", "0.01"])):
            png = os.path.join(tmp, tool.replace(".py", ".png"))
            r = run([PY, os.path.join(tools, tool), out, "--png", png] + extra)
            assert r.returncode == 0, f"{tool} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
            assert os.path.exists(png) and os.path.getsize(png) > 1000 and is_png(png), f"{tool}: no PNG at {png}"
            assert png in r.stdout, f"{tool} does not print the figure path:\n{r.stdout}"
        empty = os.path.join(tmp, "empty_run")
        os.mkdir(empty)
        missing = os.path.join(tmp, "no_such_run")
        for tool in TOOLS:
            for folder in (missing, empty):
                r = run([PY, os.path.join(tools, tool), folder])
                assert r.returncode != 0, f"{tool} {folder}: exit code 0"
                assert folder in r.stderr, f"{tool} {folder}: message does not name the folder:\n{r.stderr}"
                assert "Traceback" not in r.stderr, f"{tool} {folder}: traceback instead of a message:\n{r.stderr}"
            r = run([PY, os.path.join(tools, tool), "--help"])
            assert r.returncode == 0 and "usage" in r.stdout, f"{tool} --help failed"
        print(f"3 figures written; {len(TOOLS)} tools reject a missing and an empty run folder")


if __name__ == "__main__":
    main()
