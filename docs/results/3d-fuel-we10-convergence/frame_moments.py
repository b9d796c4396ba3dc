#!/usr/bin/env python3
"""The moment diameters of a 3D quarter drop from its VTU frames (issue 20, stop 38).

For a run whose history.csv predates the moment columns (stop 36), e.g. cg16: for each
frame, the diameters of the uniform ellipsoid with the liquid's volume-weighted second
moments, D_k = 2 sqrt(5 (<(x_k - c_k)^2> + dx^2/12)), about the symmetry planes across
the stream (src/measure/droplet.rs; all liquid particles, volume m/rho with equal masses),
next to the history.csv moment columns of a second run at the nearest time.

Usage: frame_moments.py RUN PER_D0 [OTHER_RUN]
  RUN        a run folder with frames/ (frame_00000.vtu before the load gives the planes)
  PER_D0     its particles per d0
  OTHER_RUN  a run folder whose history.csv has the moment columns
Needs numpy."""
import csv, glob, sys
import numpy as np

import os
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import read

D0, TSTAR = 57e-6, 2.3068e-5
run, dx = sys.argv[1], D0 / float(sys.argv[2])
relax = float([l for l in open(f"{run}/case.toml") if l.startswith("relax_time")][0].split("=")[1])
a0 = read(f"{run}/frames/frame_00000.vtu")
g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
plane = a0["Points"][g0, 1:].min(0) - 0.5 * dx
other = list(csv.DictReader(open(f"{sys.argv[3]}/history.csv"))) if len(sys.argv) > 3 else []
tl = np.array([float(r["t"]) for r in other])
pvd = open(f"{run}/frames.pvd").read()
times = [float(t) for t in __import__("re").findall(r'timestep="([^"]+)"', pvd)]
print("t/t*   d_str   d_cross_y d_cross_z" + ("   | other: t/t*  d_str  d_cross_y  d_cross_z" if other else ""))
for k, f in enumerate(sorted(glob.glob(f"{run}/frames/frame_*.vtu"))):
    a = read(f)
    l = (a["fluid"] == 1) & (a["kind"] == 0)
    x, v = a["Points"][l], 1.0 / a["density"][l]
    V = v.sum()
    xc = (v * x[:, 0]).sum() / V
    dia = lambda q: 2 * np.sqrt(5 * ((v * q**2).sum() / V + dx * dx / 12)) / D0
    t = times[k]
    line = f"{(t - relax) / TSTAR:6.3f} {dia(x[:, 0] - xc):7.4f} {dia(x[:, 1] - plane[0]):7.4f} {dia(x[:, 2] - plane[1]):7.4f}"
    if other:
        r = other[int(np.argmin(abs(tl - t)))]
        line += f"   | {(float(r['t']) - relax) / TSTAR:6.3f} {float(r['d_str_moment_over_d0']):7.4f} {float(r['d_cross_y_moment_over_d0']):7.4f} {float(r['d_cross_z_moment_over_d0']):7.4f}"
    print(line)
