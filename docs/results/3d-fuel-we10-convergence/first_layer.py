#!/usr/bin/env python3
"""The gas next to a 3D quarter drop, layer by layer, from its VTU frames (issue 18, stop 39).

For the frames in a window of t* after the load, by 30-degree bins of the polar angle about
the drop's centroid (from the upstream axis), for the gas particles 0-1.5 dx and 1.5-3 dx
from the nearest liquid particle:
  rho/rho0   the run's gas density (the continuity equation by default), which sets its
             pressure: (rho/rho0 - 1) rho0 c^2 / q is its Cp up to the far field's offset;
  n          the kernel number density of all particles around it (the particles and their
             images across the two symmetry planes, Wendland C2, h = 2 dx) over the
             lattice's: how closely the particles are packed;
  du_n/dn, div_t   the first layer's velocity gradient G (the renormalised SPH gradient of
             physics/density.rs over all fluid neighbours and their images) split into
             its normal strain n.G.n along the frame's interface normal n and the rest
             of its trace (the tangential stretching), in units of u0/d0: in an
             incompressible flow they cancel;
and, for the liquid particles of the surface, the mean distance to the nearest gas particle
of the five closest in each bin (in dx; 1 on the initial lattice): a gap between the
fluids shows as a value well above 1.

Usage: first_layer.py RUN PER_D0 T0 T1     e.g. first_layer.py b16 16 0.1 0.2
Needs numpy and scipy."""
import os
import re
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import mirrored, read  # noqa: E402

if len(sys.argv) != 5 or sys.argv[1] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0 if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help") else 2)
run, ppd, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
D0, RHOG = 57e-6, 9.95
TS, TL = 2.3068e-5, 1.15e-5
dx = D0 / ppd
h = 2 * dx
alpha = 21 / (16 * np.pi * h**3)


def W(r):
    return np.where(r < 2 * h, alpha * (1 - r / (2 * h)) ** 4 * (2 * r / h + 1), 0.0)


g = np.arange(-5, 6) * dx
s0 = W(np.linalg.norm(np.stack(np.meshgrid(g, g, g), -1).reshape(-1, 3), axis=1)).sum()
a0 = read(f"{run}/frames/frame_00000.vtu")
g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
plane = a0["Points"][g0, 1:].min(0) - 0.5 * dx
times = np.array([float(t) for t in re.findall(r'timestep="([^"]+)"', open(f"{run}/frames.pvd").read())])
ts = (times - TL) / TS
ks = np.where((ts >= t0) & (ts < t1))[0]
edges = np.arange(0, 181, 30)
layers = [(0.0, 1.5), (1.5, 3.0)]
acc, gap, strain = {}, {}, {}
U0 = 22.5


def F(r):  # W'(r)/r
    q = r / h
    return np.where(q < 2, alpha * (-5.0 * q) * (1 - q / 2) ** 3 / h / np.maximum(r, 1e-300), 0.0)

for k in ks:
    a = read(f"{run}/frames/frame_{k:05d}.vtu")
    x, fl, kind, rho = a["Points"], a["fluid"], a["kind"], a["density"]
    liq, gas = (fl == 1) & (kind == 0), (fl == 0) & (kind == 0)
    c = x[liq].mean(0)
    c[1:] = plane
    d = x - c
    r = np.linalg.norm(d, axis=1)
    th = np.degrees(np.arccos(np.clip(-d[:, 0] / np.maximum(r, 1e-30), -1, 1)))
    near = np.where(gas & (r < 1.5 * D0))[0]
    dl, _ = cKDTree(x[liq]).query(x[near])
    box = np.where((r < 1.5 * D0 + 3 * h) & (kind == 0))[0]
    P = mirrored(x[box], plane)
    VB = np.vstack([a["velocity"][box] * s for s in ([1, 1, 1], [1, -1, 1], [1, 1, -1], [1, -1, -1])])
    MB = np.tile(np.where(fl[box] == 1, 825.0, RHOG) * dx**3 / rho[box], 4)
    tree = cKDTree(P)
    for L, (lo, hi) in enumerate(layers):
        gi = near[(dl >= lo * dx) & (dl < hi * dx)]
        nb = tree.query_ball_point(x[gi], 2 * h)
        nd = np.array([W(np.linalg.norm(P[n] - x[i], axis=1)).sum() for i, n in zip(gi, nb)]) / s0
        sn, st = [], []
        for i, n in zip(gi, nb):
            n = np.array(n)
            d = x[i] - P[n]
            f = MB[n] * F(np.linalg.norm(d, axis=1))
            A = -(d * f[:, None]).T @ d  # sum V (x_j - x_i) (x) grad W
            G = (VB[n] - a["velocity"][i]).T @ (d * f[:, None])  # sum V (v_j - v_i) (x) grad W
            G = G @ np.linalg.inv(A)
            nv = a["normal"][i]
            nn = np.linalg.norm(nv)
            gn = nv @ G @ nv / nn**2 if nn > 0 else np.nan
            sn.append(gn)
            st.append(np.trace(G) - gn)
        sn, st = np.array(sn) * D0 / U0, np.array(st) * D0 / U0
        for b in range(len(edges) - 1):
            mb = (th[gi] >= edges[b]) & (th[gi] < edges[b + 1])
            if mb.any():
                acc.setdefault((L, b), []).append((rho[gi[mb]].mean() / RHOG, nd[mb].mean(), mb.sum()))
                if L == 0:
                    strain.setdefault(b, []).append((np.nanmean(sn[mb]), np.nanmean(st[mb])))
    li = np.where(liq)[0]
    dg, _ = cKDTree(x[gas]).query(x[li])
    for b in range(len(edges) - 1):
        m = (th[li] >= edges[b]) & (th[li] < edges[b + 1]) & (dg < 2.5 * dx)
        if m.any():
            gap.setdefault(b, []).append(np.sort(dg[m])[:5].mean() / dx)
print(f"# {run}, {ppd:g} per d0, {t0}-{t1} t* after the load, {len(ks)} frames")
print()
print("| gas layer | " + " | ".join(f"{edges[b]}-{edges[b + 1]} deg" for b in range(len(edges) - 1)) + " |")
print("|---|" + "---|" * (len(edges) - 1))
for L, (lo, hi) in enumerate(layers):
    row = []
    for b in range(len(edges) - 1):
        v = np.array(acc.get((L, b), [(np.nan, np.nan, 0)]))
        row.append(f"{v[:, 0].mean():.4f} / {v[:, 1].mean():.3f} ({v[:, 2].mean():.0f})")
    print(f"| {lo}-{hi} dx: rho/rho0 / n (particles) | " + " | ".join(row) + " |")
row = [" / ".join(f"{v:+.2f}" for v in np.mean(strain[b], 0)) if b in strain else "-" for b in range(len(edges) - 1)]
print("| 1st layer: du_n/dn / div_t [u0/d0] | " + " | ".join(row) + " |")
row = [f"{np.mean(gap[b]):.2f}" if b in gap else "-" for b in range(len(edges) - 1)]
print("| nearest gas to the liquid surface [dx] | " + " | ".join(row) + " |")
