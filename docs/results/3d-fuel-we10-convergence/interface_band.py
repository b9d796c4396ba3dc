#!/usr/bin/env python3
"""The gas next to a 3D quarter-domain drop, from VTU frames (issue 18, stop 35).

For each frame:
- the drop's moment diameters: those of the ellipsoid with the liquid's
  second moments, d_cross = 2 sqrt(5 <y^2 + z^2> / 2) about the symmetry
  line and d_str = 2 sqrt(5 <(x - x_c)^2>) (1 for a sphere; unlike the
  extents of history.csv, a particle at the rim moves them by its share of
  the mass only);
- the rim: the outermost liquid radius from the symmetry line in 10-degree
  bins of the azimuth phi = atan2(z, y) (0 and 90: the symmetry planes,
  45: the lattice's face diagonal);
- the liquid's density (summed, (4)) against its reference: mean, 99th
  percentile, maximum, and the count above 1.02 rho_l;
- the gas in the interface band (within 2 dx of a liquid particle, within
  1.5 d0 of the drop's centroid): its number density V0 * sum_j W_ij over
  every particle (mirrored across the two symmetry planes; Wendland C2,
  h = 2 dx), relative to the gas 1.2-1.5 d0 from the centroid, minus its
  own density rho/rho0 (zero for a summed gas; with a continuity density
  it is how far the arrangement has drifted from the density), as mean,
  standard deviation and 1st/99th percentiles;
- the distance from each liquid particle to its closest gas particle, in
  dx: 1st and 10th percentile and the median over the surface particles
  (those within 1.5 dx of the gas).

Usage: interface_band.py DX FRAME0 FRAME [FRAME ...]
  DX      the particle spacing in m (12 per d0: 4.75e-6, 16 per d0: 3.5625e-6)
  FRAME0  a frame before the load (frame_00000.vtu): its lowest gas particle,
          half a spacing above them, gives the symmetry planes y and z
Needs numpy and scipy."""
import os, sys
import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import arguments, mirrored, read  # noqa: E402

D0, RHO_G, RHO_L = 57e-6, 9.95, 825.0


def main():
    dx, plane, frames = arguments(__doc__)
    h = 2 * dx
    alpha = 21 / (16 * np.pi * h**3)

    def W(r):
        return np.where(r < 2 * h, alpha * (1 - r / (2 * h)) ** 4 * (2 * r / h + 1), 0.0)

    for f in frames:
        a = read(f)
        x, fl, kind, rho = a["Points"], a["fluid"], a["kind"], a["density"]
        liq = np.where((fl == 1) & (kind == 0))[0]
        gas = np.where((fl == 0) & (kind == 0))[0]
        print(f"{f}:")
        xl = x[liq]
        yy, zz = xl[:, 1] - plane[0], xl[:, 2] - plane[1]
        dc = 2 * np.sqrt(2.5 * np.mean(yy**2 + zz**2)) / D0
        ds = 2 * np.sqrt(5 * np.mean((xl[:, 0] - xl[:, 0].mean()) ** 2)) / D0
        print(f"  moment diameters / d0: d_cross {dc:.3f}, d_str {ds:.3f}")
        # the rim by azimuth
        y, z = x[liq, 1] - plane[0], x[liq, 2] - plane[1]
        r, phi = np.hypot(y, z) / D0, np.degrees(np.arctan2(z, y))
        rim = [r[(phi >= lo) & (phi < lo + 10)].max(initial=0.0) for lo in range(0, 90, 10)]
        print("  rim radius / d0 by 10 degrees of phi:", " ".join(f"{v:.3f}" for v in rim))
        # the liquid's density
        rl = rho[liq] / RHO_L
        print(f"  liquid rho/rho_l: mean {rl.mean():.4f}, p99 {np.percentile(rl, 99):.4f}, "
              f"max {rl.max():.4f}, {(rl > 1.02).sum()} of {len(rl)} above 1.02")
        # the gas band
        c = x[liq].mean(0)
        near = gas[np.linalg.norm(x[gas] - c, axis=1) < 1.5 * D0]
        P = mirrored(x, plane)
        t = cKDTree(P)

        def nd(ix):
            return np.array([W(np.linalg.norm(P[t.query_ball_point(x[k], 2 * h)] - x[k], axis=1)).sum() for k in ix])

        far = near[np.linalg.norm(x[near] - c, axis=1) > 1.2 * D0][:400]
        ref = (nd(far) / (rho[far] / RHO_G)).mean()
        dl, _ = cKDTree(x[liq]).query(x[near])
        band = near[dl < 2 * dx]
        mis = nd(band) / ref - rho[band] / RHO_G
        print(f"  band gas ({len(band)}): number density - rho/rho0 mean {mis.mean():+.4f}, sd {mis.std():.4f}, "
              f"p1 {np.percentile(mis, 1):+.4f}, p99 {np.percentile(mis, 99):+.4f}")
        dg, _ = cKDTree(x[gas]).query(x[liq])
        s = dg[dg < 1.5 * dx]
        print(f"  liquid to closest gas / dx: p1 {np.percentile(dg, 1) / dx:.2f}, p10 {np.percentile(dg, 10) / dx:.2f}, "
              f"surface median {np.median(s) / dx:.2f}")


if __name__ == "__main__":
    main()
