#!/usr/bin/env python3
"""Where the CSF force (10) of a relaxed 3D drop sits (issue 18, stop 36;
docs/verification.md, "Where the CSF force sits").

For every particle within one support of the other fluid: the colour
gradient (9), n_i = (1/V_i) sum_j (V_i^2 + V_j^2) rho_i/(rho_i + rho_j)
grad W_ij over the other fluid's particles (mirrored across the two symmetry
planes; Wendland C2, h = 2 dx; V = m/rho from the frame's density, m from
the reference density and dx^3). The force of a sphere is sigma kappa |n_i| V_i
with one kappa, so |n_i| V_i is its weight, and |n_i| V_i / r_i^2 its weight
per radial line (whose sum across the interface is the Laplace jump). Printed:
the share of the force on the liquid, the force-weighted mean radius <r>/R,
and per radial line <(r/R)^k>, k = 1..4, R from the liquid's volume. A smeared
CSF force at radius r with the interface's curvature would do the work
(r/R)^3 of the sharp interface's on the mode-2 flow (r^2 the area of its
level surface, r/R the linear flow inside). With the defaults the per-line
<(r/R)^2> equals the 3D drop's measured mode-2 stiffness at 12 and 16 per d,
but a narrower force band does not stiffen the drop as it predicts: see
docs/verification.md, "Where the CSF force sits".

Usage: csf_placement.py DX FRAME0 FRAME [FRAME ...]   (as interface_band.py)
  CSF_HS=f  the colour gradient's magnitude from a kernel of f h (the
            normal's direction does not enter the weights)
  CSF_VOLW=1  the volume weight 1/2 in place of rho_i/(rho_i + rho_j)
Needs numpy and scipy."""
import os, sys
import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import arguments, mirrored, read  # noqa: E402

RHO0 = {0: 9.95, 1: 825.0}


def main():
    dx, plane, frames = arguments(__doc__)
    h = 2 * dx * float(os.environ.get("CSF_HS", "1"))
    alpha = 21 / (16 * np.pi * h**3)

    def dW(r):
        q = r / h
        return np.where(q < 2, -alpha * 5 * q * (1 - q / 2) ** 3 / h, 0.0)

    for f in frames:
        a = read(f)
        x, fl, kind, rho = a["Points"], a["fluid"], a["kind"], a["density"]
        fluid = kind == 0
        liq = np.where(fluid & (fl == 1))[0]
        gas = np.where(fluid & (fl == 0))[0]
        m = np.array([RHO0.get(int(k), 1.0) for k in fl]) * dx**3
        vol = m / rho
        c = x[liq].mean(0)
        c[1:] = plane
        R = (3 * 4 * vol[liq].sum() / (4 * np.pi)) ** (1 / 3)
        # only particles near the drop
        near = np.where(fluid & (np.linalg.norm(x - c, axis=1) < R + 3 * h))[0]
        xs = mirrored(x[near], plane)
        idx = np.tile(near, 4)
        tree = cKDTree(xs)
        weight, radius, on_liquid = [], [], []
        for i in near:
            if x[i, 1] < plane[0] or x[i, 2] < plane[1]:
                continue
            js = np.array(tree.query_ball_point(x[i], 2 * h), dtype=int)
            other = js[fl[idx[js]] != fl[i]]
            if len(other) == 0:
                continue
            j = idx[other]
            rij = x[i] - xs[other]
            d = np.linalg.norm(rij, axis=1)
            g = (dW(d) / d)[:, None] * rij
            share = 0.5 if os.environ.get("CSF_VOLW") else rho[i] / (rho[i] + rho[j])
            w = (vol[i] ** 2 + vol[j] ** 2) * share
            n = (w[:, None] * g).sum(0) / vol[i]
            weight.append(np.linalg.norm(n) * vol[i])
            radius.append(np.linalg.norm(x[i] - c))
            on_liquid.append(fl[i] == 1)
        w, r, lq = np.array(weight), np.array(radius) / R, np.array(on_liquid)
        # per radial line (the static jump's weight): w / r^2
        wl = w / r**2
        print(
            f"{f}: R = {R / dx:.2f} dx, force on the liquid {w[lq].sum() / w.sum():.4f}, "
            f"force-weighted <r>/R {np.sum(w * r) / w.sum():.4f}; per radial line "
            + ", ".join(f"<(r/R)^{k}> {np.sum(wl * r**k) / wl.sum():.4f}" for k in (1, 2, 3, 4))
        )


if __name__ == "__main__":
    main()
