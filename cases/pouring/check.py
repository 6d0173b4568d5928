"""Checks a cases/pouring run folder: the bead count of the time series follows the pouring
(100 beads a layer, one layer every 0.01 s from t = 0.01 s, each in the set from the end of the
interval it was appended in: n_beads(t) = 100 * min(floor(t / 0.01 - eps), layers)), and the
momentum balance per interval is at round-off (every row's impulse_mismatch < 1e-12; measured
<= 6.3e-15 over the whole case). Exit 1 naming the first row that differs.
usage: /usr/bin/python3 cases/pouring/check.py RUN_FOLDER [LAYERS]"""
import math
import os
import sys

run = sys.argv[1]
layers = int(sys.argv[2]) if len(sys.argv) > 2 else 20
lines = [l for l in open(os.path.join(run, "timeseries.csv")) if not l.startswith("#")]
head = lines[0].strip().split(",")
rows = [dict(zip(head, map(float, l.split(",")))) for l in lines[1:]]
dt_couple = 0.0004  # the case's interval (coupler log: dt_couple = 0.0004 s)
bad = []
for r in rows:
    t = r["t_s"]
    # Layer k (1, 2, ...) is appended in the DEM step that passes t = 0.01 k; it joins at the end
    # of that interval: counted from the first row at or after 0.01 k + dt_couple.
    want = 100 * min(layers, max(0, math.floor((t - dt_couple * 0.999) / 0.01 + 1e-9)))
    if int(r["n_beads"]) != want:
        bad.append(f"t = {t} s: n_beads {int(r['n_beads'])}, expected {want}")
    if not r["impulse_mismatch"] < 1e-12:
        bad.append(f"t = {t} s: impulse mismatch {r['impulse_mismatch']} >= 1e-12")
if bad:
    sys.exit("pouring check: FAIL: " + "; ".join(bad[:3]))
print(f"pouring check: {len(rows)} rows to t = {rows[-1]['t_s']} s, bead count as poured "
      f"(final {int(rows[-1]['n_beads'])}), worst impulse mismatch {max(r['impulse_mismatch'] for r in rows):.3g}")
