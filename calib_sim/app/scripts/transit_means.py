#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-window means (default 1 transit) of Ta (both views), eps (both views) and U_cell from a run's
timeseries.h5, and the change of each mean from the previous window: how a slow relaxation
looks once the sample-to-sample jitter is averaged out. Needs h5dump (hdf5-tools).
Usage: transit_means.py CASE_DIR/timeseries.h5 [WINDOW_TRANSITS]"""
import subprocess, sys, re
def read(f, name):
    txt = subprocess.run(["h5dump", "-m", "%.17g", "-d", name, "-y", "-w", "0", f], capture_output=True, text=True).stdout
    i0 = txt.index("DATA {") + 6; body = txt[i0: txt.index("}", i0)]
    return [float(x) for x in re.findall(r"[-+0-9.eEnaNinf]+", body) if re.match(r"^[-+]?[0-9.]", x)]
f = sys.argv[1]
t = read(f, "/time"); L = read(f, "/length"); vel = read(f, "/velocity")[0::3]
ta = read(f, "/taylor_deformation"); taz = read(f, "/taylor_deformation_xz")
ep = read(f, "/confinement"); epz = read(f, "/confinement_xz")
# transit index of each sample: integrate dt * u / L
tr = [0.0]
for i in range(1, len(t)):
    tr.append(tr[-1] + (t[i] - t[i-1]) * vel[i] * 1e6 / L[i])
W = float(sys.argv[2]) if len(sys.argv) > 2 else 1.0
k = 0; prev = None
print("transits   Ta_xy   Ta_xz   eps_xy  eps_xz  U_m/s    |dTa|max  |deps|/eps max  |dU|/U")
while True:
    lo, hi = k * W, (k + 1) * W
    idx = [i for i in range(len(t)) if lo <= tr[i] < hi]
    if not idx: break
    m = [sum(s[i] for i in idx) / len(idx) for s in (ta, taz, ep, epz, vel)]
    if prev:
        d = (max(abs(m[0]-prev[0]), abs(m[1]-prev[1])), max(abs(m[2]/prev[2]-1), abs(m[3]/prev[3]-1)), abs(m[4]/prev[4]-1))
        print("%6.1f  %.4f  %.4f  %.4f  %.4f  %.5f  %.1e  %.1e  %.1e" % (hi, *m, *d))
    prev = m; k += 1
