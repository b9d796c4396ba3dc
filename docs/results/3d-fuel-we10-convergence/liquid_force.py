#!/usr/bin/env python3
"""The gas's force on a 3D quarter drop, term by term, from its VTU frames (issue 18, stop 39).

For each frame, the pair forces F_ij of every liquid particle i with every gas particle j in
its support (the gas and the liquid across the two symmetry planes included as images), as
physics/pressure.rs and physics/viscosity.rs write them for the defaults (split pressure,
`interface` viscosity mean), summed along the stream over the liquid:

  pressure, smooth part   -(V_i^2 + V_j^2) (rho_j P_i + rho_i P_j)/(rho_i + rho_j) F x_ij
  pressure, fluctuations  -(V_i^2 + V_j^2) ((p_i - P_i) + (p_j - P_j))/2 F x_ij
  viscosity, harmonic     V_i V_j mu_h F r^2/(r^2 + eta^2) v_ij
  viscosity, normal extra V_i V_j (mu_a - mu_h) F r^2/(r^2 + eta^2) (v_ij . n) n / |n|^2

(the run's case.toml gives the viscosities and the mean: with `harmonic` the last part is
absent, with `arithmetic` the whole mean is in the third), with P_i the Shepard mean of the pressure over i's own fluid in its support (pressure.rs
`own_pressure_pass`), F = W'(r)/r of Wendland C2 with h = 2 dx, eta^2 = 0.01 h^2,
V = m/rho, m = rho0 dx^3, n = n_i - n_j from the frames' unit normals. Liquid-liquid
pairs cancel and the CSF force's net is taken off by the balance (runs since stop 38), so
the sum is the drop's acceleration force M du_c/dt, printed next to it from history.csv
(a central difference over +-0.02 t*) as the closure check. Each part is split into the
liquid particles upstream (x < x_c, the front) and downstream of the centroid. Units: the
dynamic pressure times a quarter of the frontal area, 0.5 rho_g u0^2 pi d0^2 / 16 (an
instantaneous drag coefficient against u0).

Each frame's sums are instantaneous (the gas's acoustic noise moves them by about +-0.2);
the tables average every frame in windows of 0.1 t* after the load (frames written densely,
`--set case.frame_interval=1.7e-7`), next to M du_c/dt over the window from history.csv.
The second table splits the total by the polar angle of the liquid particle about the
drop's centroid, measured from the upstream axis (0-45 degrees: the front stagnation
region, 67.5-112.5: the rim).

Usage: liquid_force.py RUN PER_D0 [T0,T1,...]   (window edges in t*, default 0.1,0.2,...,0.5)
Needs numpy and scipy."""
import csv
import os
import re
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import mirrored, mirrored_vectors, read  # noqa: E402

D0, U0 = 57e-6, 22.5
RHO0 = [9.95, 825.0]
MU = [3.4e-5, 2.93e-3]
MEAN = "interface"
TS, TL = 2.3068e-5, 1.15e-5
if len(sys.argv) < 3 or sys.argv[1] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0 if len(sys.argv) > 1 else 2)
run, ppd = sys.argv[1], float(sys.argv[2])
edges = [float(a) for a in sys.argv[3].split(",")] if len(sys.argv) > 3 else [0.1, 0.2, 0.3, 0.4, 0.5]
dx = D0 / ppd
h = 2 * dx
sup = 2 * h
eta2 = 0.01 * h * h
alpha = 21.0 / (16 * np.pi * h**3)
try:  # the run's viscosities and mean (the defaults above otherwise)
    import tomllib

    cfg = tomllib.load(open(f"{run}/case.toml", "rb"))
    MU = [f["viscosity"] for f in cfg["fluid"]]
    MEAN = cfg.get("numerics", {}).get("viscosity_mean", MEAN)
    assert cfg.get("numerics", {}).get("pressure_form", "split") == "split", "the split pressure form only"
except FileNotFoundError:
    pass
mu_h = 4 * MU[0] * MU[1] / (MU[0] + MU[1])
mu_x = MU[0] + MU[1] - mu_h
if MEAN == "harmonic":
    mu_x = 0.0
elif MEAN == "arithmetic":
    mu_h, mu_x = MU[0] + MU[1], 0.0
unit = 0.5 * RHO0[0] * U0**2 * np.pi * D0**2 / 16


def W(r):
    q = r / h
    return np.where(q < 2, alpha * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


def Fk(r):  # W'(r)/r
    q = r / h
    return np.where(q < 2, alpha * (-5.0 * q) * (1 - q / 2) ** 3 / h / np.maximum(r, 1e-300), 0.0)


a0 = read(f"{run}/frames/frame_00000.vtu")
g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
plane = a0["Points"][g0, 1:].min(0) - 0.5 * dx
hist = list(csv.DictReader(open(f"{run}/history.csv")))
th = np.array([float(r["t"]) for r in hist])
uc = np.array([float(r["u_c_over_u0"]) for r in hist]) * U0
times = [float(t) for t in re.findall(r'timestep="([^"]+)"', open(f"{run}/frames.pvd").read())]


ANG = [0, 45, 67.5, 112.5, 135, 180.001]


def frame_parts(k):
    """Per liquid particle of frame k: the four parts' x-force and its polar angle; M."""
    a = read(f"{run}/frames/frame_{k:05d}.vtu")
    x, v, rho, p = a["Points"], a["velocity"], a["density"], a["pressure"]
    ph, kind, nrm = a["fluid"], a["kind"], a["normal"]
    fluid = (kind == 0) & (ph >= 0)
    liq = fluid & (ph == 1)
    lo, hi = x[liq].min(0) - 3 * sup, x[liq].max(0) + 3 * sup
    sel = np.where(np.all((x > lo) & (x < hi), axis=1) & fluid)[0]
    if "level" in a:  # the drop's neighbourhood lies in the finest level
        assert np.all(a["level"][sel] == 0), "a coarser level near the drop"
    X, Vv, R, P, PH, N = x[sel], v[sel], rho[sel], p[sel], ph[sel], nrm[sel]
    # the images across y = plane[0] and z = plane[1]
    XA, VA, NA = mirrored(X, plane), mirrored_vectors(Vv), mirrored_vectors(N)
    RA, PA, PHA = np.tile(R, 4), np.tile(P, 4), np.tile(PH, 4)
    VolA = np.array(RHO0)[PHA] * dx**3 / RA
    tree = cKDTree(XA)
    nq = len(sel)  # the real particles are the first nq
    pairs = tree.query_ball_point(XA[:nq], sup)
    # own-fluid Shepard pressure of the real particles next to the other fluid
    own = P.copy()
    for i in range(nq):
        js = np.array(pairs[i])
        same = PHA[js] == PH[i]
        if np.all(same):
            continue
        js = js[same]
        w = VolA[js] * W(np.linalg.norm(XA[js] - X[i], axis=1))
        own[i] = (w * PA[js]).sum() / w.sum()
    OwnA = np.tile(own, 4)  # the images' are the real ones'
    li = np.where(PH == 1)[0]
    M = (RHO0[1] * dx**3) * len(li)
    xc = X[li].mean(0)
    out = np.zeros((len(li), 4))
    for n_, i in enumerate(li):
        js = np.array(pairs[i])
        js = js[PHA[js] == 0]
        if len(js) == 0:
            continue
        d = X[i] - XA[js]
        r = np.linalg.norm(d, axis=1)
        f = Fk(r)
        vi, vj = VolA[i], VolA[js]
        ri, rj = R[i], RA[js]
        wsum = (vi * vi + vj * vj) * f
        sm = (rj * own[i] + ri * OwnA[js]) / (ri + rj)
        fl = ((P[i] - own[i]) + (PA[js] - OwnA[js])) / 2
        dv = Vv[i] - VA[js]
        cv = vi * vj * f * r * r / (r * r + eta2)
        nv = N[i] - NA[js]
        nn = (nv * nv).sum(1)
        ok = nn > 0
        ex = np.zeros(len(js))
        ex[ok] = (cv * mu_x)[ok] * (dv[ok] * nv[ok]).sum(1) / nn[ok]
        out[n_] = [
            -(wsum * sm * d[:, 0]).sum(),
            -(wsum * fl * d[:, 0]).sum(),
            (cv * mu_h * dv[:, 0]).sum(),
            (ex * nv[:, 0]).sum(),
        ]
    rel = X[li] - xc
    # the centroid of the real quarter lies off the axis: measure the angle about the axis
    rad = np.hypot(X[li, 1] - plane[0], X[li, 2] - plane[1])
    ang = np.degrees(np.arctan2(rad, -rel[:, 0]))
    return out / unit, ang, M



def main():
    times = np.array([float(t) for t in re.findall(r'timestep="([^"]+)"', open(f"{run}/frames.pvd").read())])
    ts = (times - TL) / TS
    names = ["p smooth", "p fluct", "visc harm", "visc normal"]
    print(f"# {run}, {ppd:g} per d0; x-forces in units of q A/4 = {unit:.4e} N, window means over the frames")
    print("| t* window | frames | M du_c/dt (history) | sum | " + " | ".join(names) + " |")
    print("|---|---|---|---|" + "---|" * len(names))
    rows = []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        ks = np.where((ts >= t0) & (ts < t1))[0]
        if len(ks) == 0:
            continue
        parts, bins, counts = [], [], []
        for k in ks:
            out, ang, M = frame_parts(k)
            parts.append(out.sum(0))
            band = [(ang >= a0) & (ang < a1) for a0, a1 in zip(ANG[:-1], ANG[1:])]
            bins.append([out[b].sum(0) for b in band])
            counts.append([b.sum() for b in band])
        parts, bins, counts = np.mean(parts, 0), np.mean(bins, 0), np.mean(counts, 0)
        i0, i1 = np.abs(th - (TL + t0 * TS)).argmin(), np.abs(th - (TL + t1 * TS)).argmin()
        acc = M * (uc[i1] - uc[i0]) / (th[i1] - th[i0]) / unit
        cells = " | ".join(f"{q:+.3f}" for q in parts)
        print(f"| {t0:.2f}-{t1:.2f} | {len(ks)} | {acc:.3f} | {parts.sum():.3f} | {cells} |", flush=True)
        rows.append((t0, t1, bins, counts))
    print()
    print("By polar angle: the sum, then its four parts in the order above; (liquid particles)")
    print()
    print("| t* window | " + " | ".join(f"{a0:g}-{a1:.0f} deg" for a0, a1 in zip(ANG[:-1], ANG[1:])) + " |")
    print("|---|" + "---|" * (len(ANG) - 1))
    for t0, t1, b, c in rows:
        cells = [f"{q.sum():+.3f} = " + " ".join(f"{v:+.2f}" for v in q) + f" ({n:.0f})" for q, n in zip(b, c)]
        print(f"| {t0:.2f}-{t1:.2f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
