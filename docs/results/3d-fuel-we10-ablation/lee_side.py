#!/usr/bin/env python3
"""The gas around a 3D quarter-domain fuel drop, from VTU frames (issue 18, stop 29).

For each frame: the gas pressure coefficient Cp = (p - p_far) / (0.5 rho_g (u0 - u_c)^2)
on the shell 0.5-0.7 d0 from the drop's centre, in 30-degree bins of the polar angle
from the front stagnation point (p_far: the gas 2.5-3.5 d0 upstream); and, for the gas
within 3 dx of the liquid, rho/rho0 (the run's density) next to its number density
m * sum_j W_ij over every particle (mirrored across the two symmetry planes; Wendland C2,
h = 2 dx), relative to the lattice's.

Usage: lee_side.py DX FRAME0 FRAME [FRAME ...]
  DX      the particle spacing in m (8 per d0: 7.125e-6)
  FRAME0  a frame before the load (frame_00000.vtu): its lowest gas particle, half a
          spacing above them, gives the symmetry planes y and z
Needs numpy and scipy."""
import re, sys
import numpy as np
from scipy.spatial import cKDTree

U0, RHOG, D0 = 22.5, 9.95, 57e-6


def read(path):
    b = open(path, "rb").read()
    head = b[: b.index(b"<AppendedData")].decode()
    start = b.index(b"_", b.index(b"<AppendedData")) + 1
    out = {}
    pat = r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? format="appended" offset="(\d+)"'
    for m in re.finditer(pat, head):
        t, name, nc, off = m.group(1), m.group(2), int(m.group(3) or 1), int(m.group(4))
        o = start + off
        n = int(np.frombuffer(b[o : o + 8], dtype="<u8")[0])
        dt = {"Float64": "<f8", "Int32": "<i4", "Int64": "<i8", "UInt8": "u1"}[t]
        a = np.frombuffer(b[o + 8 : o + 8 + n], dtype=dt)
        out[name] = a.reshape(-1, nc) if nc > 1 else a
    return out


def mirrored(x, plane):
    """The points x with their images across the planes y = plane[0] and z = plane[1] (4 copies)."""
    P = [x]
    for my, mz in [(1, 0), (0, 1), (1, 1)]:
        y = x.copy()
        if my:
            y[:, 1] = 2 * plane[0] - y[:, 1]
        if mz:
            y[:, 2] = 2 * plane[1] - y[:, 2]
        P.append(y)
    return np.vstack(P)


def mirrored_vectors(v):
    """Vectors v seen in the images of `mirrored` (their y, z components flipped by the mirrors)."""
    V = [v]
    for my, mz in [(1, 0), (0, 1), (1, 1)]:
        w = v.copy()
        if my:
            w[:, 1] = -w[:, 1]
        if mz:
            w[:, 2] = -w[:, 2]
        V.append(w)
    return np.vstack(V)


def arguments(doc):
    """DX FRAME0 FRAME ... from the command line (else the usage `doc`): the spacing, the
    symmetry planes (y, z) half a spacing below FRAME0's lowest gas particle, and the frames."""
    if len(sys.argv) < 4 or sys.argv[1] in ("-h", "--help"):
        print(doc)
        sys.exit(0 if len(sys.argv) > 1 and sys.argv[1] in ("-h", "--help") else 2)
    dx = float(sys.argv[1])
    a0 = read(sys.argv[2])
    g0 = (a0["fluid"] == 0) & (a0["kind"] == 0)
    return dx, a0["Points"][g0, 1:].min(0) - 0.5 * dx, sys.argv[3:]


def main():
    dx, plane, frames = arguments(__doc__)
    h = 2 * dx
    alpha = 21 / (16 * np.pi * h**3)
    W = lambda r: np.where(r < 2 * h, alpha * (1 - r / (2 * h)) ** 4 * (2 * r / h + 1), 0.0)
    g = np.arange(-5, 6) * dx
    s0 = W(np.linalg.norm(np.stack(np.meshgrid(g, g, g), -1).reshape(-1, 3), axis=1)).sum()
    for f in frames:
        a = read(f)
        x, p, v, fl, kind, rho = a["Points"], a["pressure"], a["velocity"], a["fluid"], a["kind"], a["density"]
        liq, gas = (fl == 1) & (kind == 0), (fl == 0) & (kind == 0)
        c = x[liq].mean(0)
        c[1:] = plane
        uc = v[liq, 0].mean()
        q = 0.5 * RHOG * (U0 - uc) ** 2
        d = x - c
        r = np.linalg.norm(d, axis=1) / D0
        th = np.degrees(np.arccos(np.clip(-d[:, 0] / np.maximum(r * D0, 1e-30), -1, 1)))
        pf = p[gas & (r > 2.5) & (r < 3.5) & (d[:, 0] < 0)].mean()
        cp = []
        for lo in range(0, 180, 30):
            m = gas & (r >= 0.5) & (r < 0.7) & (th >= lo) & (th < lo + 30)
            cp.append(f"{(p[m].mean() - pf) / q:+.2f}" if m.any() else "  -  ")
        print(f"{f}: u_c/u0 {uc / U0:.4f}")
        print("  Cp, gas 0.5-0.7 d0 from the centre, by 30 degrees from the front:", " ".join(cp))
        P = mirrored(x, plane)
        dl, _ = cKDTree(x[liq]).query(x[gas])
        gi = np.where(gas)[0][dl < 3 * dx]
        nb = cKDTree(P).query_ball_point(x[gi], 2 * h)
        nd = np.array([W(np.linalg.norm(P[n] - x[i], axis=1)).sum() for i, n in zip(gi, nb)]) / s0
        row = []
        for lo in range(0, 180, 30):
            m = (th[gi] >= lo) & (th[gi] < lo + 30)
            row.append(f"{rho[gi][m].mean() / RHOG:.4f}/{nd[m].mean():.4f}" if m.any() else "-")
        print("  gas within 3 dx of the liquid, rho/rho0 / number density, by 30 degrees:", " ".join(row))


if __name__ == "__main__":
    main()
