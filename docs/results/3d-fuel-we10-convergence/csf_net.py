#!/usr/bin/env python3
"""The net CSF force on a 3D quarter drop, from its VTU frames (issue 18, stop 38).

For each frame: F_i = -sigma kappa_i |n_i| n_hat_i V_i (eq. 10 as physics::surface applies
it; the frames hold the unit normal n_hat and the curvature kappa, |n_i| of the colour
gradient (9) is recomputed here over the particles and their images across the two
symmetry planes, Wendland C2, h = 2 dx), summed along the stream over the liquid and over
the gas, next to the drop's acceleration force M du_c/dt from history.csv (a central
difference over +-0.02 t*); both in units of the dynamic pressure times a quarter of the
frontal area, 0.5 rho_g u0^2 pi d0^2 / 16 (so M du_c/dt is the instantaneous drag
coefficient against u0). Fuel in air at u0 = 22.5 m/s, sigma = 0.028, equal-mass lattice
particles (V = dx^3 rho0 / rho).

Usage: csf_net.py RUN PER_D0 FRAMES     e.g. csf_net.py cg16 16 5,6,7,8
Needs numpy and scipy."""
import sys, csv
import numpy as np
from scipy.spatial import cKDTree
import os
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import read
D0 = 57e-6; U0 = 22.5; SIG = 0.028; RHO = [9.95, 825.0]; TS = 2.3068e-5; TL = 1.15e-5
run, ppd = sys.argv[1], float(sys.argv[2])
frames = [int(a) for a in sys.argv[3].split(",")]
dx = D0 / ppd; h = 2 * dx; sup = 2 * h
alpha = 21.0 / (16 * np.pi * h**3)
def dW(r):  # dW/dr, Wendland C2 3D
    q = r / h
    return np.where(q < 2, alpha * (-5.0 * q) * (1 - q / 2) ** 3 / h, 0.0)
a0 = read(f"{run}/frames/frame_00000.vtu")
g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
plane = a0["Points"][g0, 1:].min(0) - 0.5 * dx
hist = list(csv.DictReader(open(f"{run}/history.csv")))
th = np.array([float(r["t"]) for r in hist]); uc = np.array([float(r["u_c_over_u0"]) for r in hist]) * U0
Mq = RHO[1] * np.pi / 6 * D0**3 / 4
pvd = open(f"{run}/frames.pvd").read()
import re
times = [float(t) for t in re.findall(r'timestep="([^"]+)"', pvd)]
for k in frames:
    a = read(f"{run}/frames/frame_{k:05d}.vtu")
    t = times[k]
    fl = (a["kind"] == 0)
    X = a["Points"][fl]; ph = a["fluid"][fl]; rho = a["density"][fl]; nh = a["normal"][fl]; kap = a["curvature"][fl]
    V = dx**3 * np.array(RHO)[ph] / rho
    # mirrored copies
    def mir(P, sy, sz):
        Q = P.copy()
        if sy: Q[:, 1] = 2 * plane[0] - Q[:, 1]
        if sz: Q[:, 2] = 2 * plane[1] - Q[:, 2]
        return Q
    XA = np.vstack([mir(X, sy, sz) for sy in (0, 1) for sz in (0, 1)])
    phA = np.tile(ph, 4); VA = np.tile(V, 4); rhoA = np.tile(rho, 4)
    tree = cKDTree(XA)
    band = np.where(np.linalg.norm(nh, axis=1) > 0)[0]
    nmag = np.zeros(len(band)); cosang = np.zeros(len(band))
    lists = tree.query_ball_point(X[band], sup)
    for b, (i, js) in enumerate(zip(band, lists)):
        js = np.array(js); js = js[phA[js] != ph[i]]
        if len(js) == 0: continue
        d = X[i] - XA[js]; r = np.linalg.norm(d, axis=1)
        gw = (dW(r) / np.maximum(r, 1e-30))[:, None] * d
        w = (V[i]**2 + VA[js]**2) * rho[i] / (rho[i] + rhoA[js]) / V[i]
        n = (w[:, None] * gw).sum(0)
        nmag[b] = np.linalg.norm(n); cosang[b] = abs(n @ nh[i]) / max(nmag[b], 1e-30)
    F = -SIG * (kap[band] * nmag * V[band])[:, None] * nh[band]
    liq = ph[band] == 1
    Fl = F[liq].sum(0); Fg = F[~liq].sum(0)
    # the drop's acceleration force at t from the history (central difference over +-0.02 t*)
    i0, i1 = np.argmin(abs(th - (t - 0.02 * TS))), np.argmin(abs(th - (t + 0.02 * TS)))
    Fd = Mq * (uc[i1] - uc[i0]) / (th[i1] - th[i0])
    # drag scale: 0.5 rho_g u0^2 pi d0^2/4 / 4 (quarter)
    Fs = 0.5 * RHO[0] * U0**2 * np.pi * D0**2 / 16
    print(f"t*={(t-TL)/TS:6.3f} band {len(band)} cos {np.median(cosang):.4f}  CSF_x on liquid {Fl[0]/Fs:+.4f}  on gas {Fg[0]/Fs:+.4f}  (units of q A/4);  M du/dt {Fd/Fs:+.4f}  |CSF| liquid total {np.abs(F[liq][:,0]).sum()/Fs:.3f}")
