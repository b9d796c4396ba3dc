#!/usr/bin/env python3
"""What drives the 3D quarter drop's flattening: its mode-2 force, term by term (issue 18, stop 42).

The flattening mode of a liquid sphere is the divergence-free field psi = grad(x^2 - (y^2+z^2)/2)
= (2x, -y, -z) about the drop's centre (x along the stream). For the liquid's particles

  I = sum m (x^2 - (y^2+z^2)/2),  dI/dt = sum m v.psi (+ the shifting's moves),
  d/dt (sum m v.psi) = Q + K,  Q = sum F_i.psi_i,  K = sum m (2 vx^2 - vy^2 - vz^2)

(positions and velocities relative to the centroid). Q is the generalised force of the mode:
for a surface pressure p = q c2 P2(cos theta) on a sphere of radius R, Q = -(8 pi/5) R^3 q c2,
so each term is printed as c2 = -5 Q / (8 pi R^3 q) with q = rho_g u0^2 / 2 (x 4 for the
quarter): a positive c2 flattens the drop. Linear inviscid theory (Lamb) with the potential
flow's surface pressure, Cp = 1 - (9/4) sin^2 theta, has c2 = 3/2 and gives
d_cross = 1 + (3/(omega t*)^2)(1 - cos omega t), omega t* = 8/sqrt(We): 1.33 at 0.5 t*,
We 10.25.

Terms, as liquid_force.py writes them (split pressure, `interface` mean), on the liquid:
gas pairs (pressure smooth / fluctuation parts, harmonic viscosity, the normal excess),
liquid pairs (pressure, viscosity: they cancel in the drop's momentum but not in Q), and the
CSF force -sigma kappa n_i V_i (n_i from (9), the frames' curvature). Their sum is checked
against the frames' kinematics d(sum m v.psi)/dt - K (a central difference over frames).

The last two columns compare the mode's rate of change by the positions, dI/dt (central
difference over frames), with the part the velocities carry, sum m v.psi: the rest is the
particles' moves that are not their velocity, i.e. the particle shifting (physics/shifting.rs).

Usage: mode2.py RUN PER_D0 [T0,T1,...]   (window edges in t*, default 0.1,0.2,...,0.6)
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
TS, TL = 2.3068e-5, 1.15e-5
if len(sys.argv) < 3 or sys.argv[1] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0 if len(sys.argv) > 1 else 2)
run, ppd = sys.argv[1], float(sys.argv[2])
edges = [float(a) for a in sys.argv[3].split(",")] if len(sys.argv) > 3 else [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
import tomllib  # noqa: E402

cfg = tomllib.load(open(f"{run}/case.toml", "rb"))
RHO0 = [f["density"] for f in cfg["fluid"]]
MU = [f["viscosity"] for f in cfg["fluid"]]
SIGMA = list(cfg["surface_tension"].values())[0]
MEAN = cfg.get("numerics", {}).get("viscosity_mean", "interface")
assert cfg.get("numerics", {}).get("pressure_form", "split") == "split", "the split pressure form only"
dx = cfg["resolution"]["dx"]
h = cfg["numerics"]["h_over_dx"] * dx
sup = 2 * h
eta2 = 0.01 * h * h
alpha = 21.0 / (16 * np.pi * h**3)
mu_h = 4 * MU[0] * MU[1] / (MU[0] + MU[1])
mu_x = MU[0] + MU[1] - mu_h
if MEAN == "harmonic":
    mu_x = 0.0
elif MEAN == "arithmetic":
    mu_h, mu_x = MU[0] + MU[1], 0.0
R0 = D0 / 2
qdyn = 0.5 * RHO0[0] * U0**2
unit = -(8 * np.pi / 5) * R0**3 * qdyn / 4  # Q of c2 = 1 on the quarter
NAMES = ["gas p smooth", "gas p fluct", "gas visc harm", "gas visc normal", "liq p", "liq visc", "CSF"]


def W(r):
    q = r / h
    return np.where(q < 2, alpha * (1 - q / 2) ** 4 * (2 * q + 1), 0.0)


def Fk(r):  # W'(r)/r
    q = r / h
    return np.where(q < 2, alpha * (-5.0 * q) * (1 - q / 2) ** 3 / h / np.maximum(r, 1e-300), 0.0)


a0 = read(f"{run}/frames/frame_00000.vtu")
g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
plane = a0["Points"][g0, 1:].min(0) - 0.5 * dx


def frame(k):
    """The seven terms' Q (in c2 units), sum m v.psi, K and I of frame k."""
    a = read(f"{run}/frames/frame_{k:05d}.vtu")
    x, v, rho, p = a["Points"], a["velocity"], a["density"], a["pressure"]
    ph, kind, nrm, kap = a["fluid"], a["kind"], a["normal"], a["curvature"]
    fluid = (kind == 0) & (ph >= 0)
    liq = fluid & (ph == 1)
    lo, hi = x[liq].min(0) - 3 * sup, x[liq].max(0) + 3 * sup
    sel = np.where(np.all((x > lo) & (x < hi), axis=1) & fluid)[0]
    X, Vv, R, P, PH, N, KAP = x[sel], v[sel], rho[sel], p[sel], ph[sel], nrm[sel], kap[sel]
    XA, VA, NA = mirrored(X, plane), mirrored_vectors(Vv), mirrored_vectors(N)
    RA, PA, PHA = np.tile(R, 4), np.tile(P, 4), np.tile(PH, 4)
    VolA = np.array(RHO0)[PHA] * dx**3 / RA
    tree = cKDTree(XA)
    nq = len(sel)
    li = np.where(PH == 1)[0]
    pairs = tree.query_ball_point(X[li], sup)
    # own-fluid Shepard pressure of every real particle within a support of the liquid
    near = np.unique(np.concatenate([np.array(pj) for pj in pairs]) % nq)
    own = P.copy()
    npairs = tree.query_ball_point(X[near], sup)
    for i, js in zip(near, npairs):
        js = np.array(js)
        same = PHA[js] == PH[i]
        if np.all(same):
            continue
        js = js[same]
        w = VolA[js] * W(np.linalg.norm(XA[js] - X[i], axis=1))
        own[i] = (w * PA[js]).sum() / w.sum()
    OwnA = np.tile(own, 4)
    m = RHO0[1] * dx**3
    xc = np.array([X[li, 0].mean(), plane[0], plane[1]])
    vc = np.array([Vv[li, 0].mean(), 0.0, 0.0])  # the axis does not move
    rel, vrel = X[li] - xc, Vv[li] - vc
    psi = rel * np.array([2.0, -1.0, -1.0])
    Q = np.zeros(len(NAMES))
    for n_, i in enumerate(li):
        js = np.array(pairs[n_])
        js = js[js != i]
        d = X[i] - XA[js]
        r = np.linalg.norm(d, axis=1)
        f = Fk(r)
        vi, vj = VolA[i], VolA[js]
        ri, rj = R[i], RA[js]
        dv = Vv[i] - VA[js]
        cv = vi * vj * f * r * r / (r * r + eta2)
        gas = PHA[js] == 0
        wsum = (vi * vi + vj * vj) * f
        # gas pairs
        g = gas
        sm = (rj[g] * own[i] + ri * OwnA[js][g]) / (ri + rj[g])
        fl = ((P[i] - own[i]) + (PA[js][g] - OwnA[js][g])) / 2
        nv = N[i] - NA[js][g]
        nn = (nv * nv).sum(1)
        ok = nn > 0
        ex = np.zeros(g.sum())
        ex[ok] = (cv[g] * mu_x)[ok] * (dv[g][ok] * nv[ok]).sum(1) / nn[ok]
        F = [
            -((wsum[g] * sm)[:, None] * d[g]).sum(0),
            -((wsum[g] * fl)[:, None] * d[g]).sum(0),
            ((cv[g] * mu_h)[:, None] * dv[g]).sum(0),
            (ex[:, None] * nv).sum(0),
        ]
        # liquid pairs
        lq = ~gas
        pt = (rj[lq] * P[i] + ri * PA[js][lq]) / (ri + rj[lq])
        F.append(-((wsum[lq] * pt)[:, None] * d[lq]).sum(0))
        F.append(((cv[lq] * 2 * MU[1])[:, None] * dv[lq]).sum(0))
        # CSF on i: n_i from (9) over the gas neighbours, force -sigma kappa n_i V_i
        ni = ((vi * vi + vj[g] * vj[g]) * ri / (ri + rj[g]) * f[g])[:, None] * d[g]
        ni = ni.sum(0) / vi
        F.append(-SIGMA * KAP[i] * ni * vi)
        Q += np.array([np.dot(Fi, psi[n_]) for Fi in F])
    Pm = m * (vrel * psi).sum()
    K = m * (vrel * vrel * np.array([2.0, -1.0, -1.0])).sum()
    I = m * (rel * rel * np.array([1.0, -0.5, -0.5])).sum()
    return Q / unit, Pm, K / unit, I


def main():
    times = np.array([float(t) for t in re.findall(r'timestep="([^"]+)"', open(f"{run}/frames.pvd").read())])
    ts = (times - TL) / TS
    print(f"# {run}, {ppd:g} per d0: mode-2 forcing c2 (potential flow, linear: 1.5; positive flattens)")
    print("| t* window | frames | kinematics dP/dt - K | sum | " + " | ".join(NAMES) + " | dI/dt / sum m v.psi | shifting's share of dI/dt |")
    print("|---|---|---|---|" + "---|" * (len(NAMES) + 2))
    cache = {}

    def get(k):
        if k not in cache:
            cache[k] = frame(k)
        return cache[k]

    for t0, t1 in zip(edges[:-1], edges[1:]):
        ks = np.where((ts >= t0) & (ts < t1))[0]
        ks = ks[(ks > 0) & (ks < len(ts) - 1)]
        if len(ks) < 1:
            continue
        qs, kin, di, pv = [], [], [], []
        for k in ks:
            Qk, Pk, Kk, _ = get(k)
            dt = times[k + 1] - times[k - 1]
            dP = (get(k + 1)[1] - get(k - 1)[1]) / dt
            di.append((get(k + 1)[3] - get(k - 1)[3]) / dt)
            pv.append(Pk)
            qs.append(Qk)
            kin.append(dP / unit - Kk)
        qs = np.mean(qs, 0)
        ratio = np.mean(di) / np.mean(pv)
        cells = " | ".join(f"{q:+.3f}" for q in qs)
        print(
            f"| {t0:.2f}-{t1:.2f} | {len(ks)} | {np.mean(kin):+.3f} | {qs.sum():+.3f} | {cells} | {ratio:.2f} | {1 - 1 / ratio:.2f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
