#!/usr/bin/env python3
"""The liquid's axial thickness by rings of radius, from VTU frames (issue 18, stop 41).

For each frame: the radius r99.5 (99.5th percentile of the liquid's distance from the
axis), and, in rings r/r99.5 of 0.9-1, 0.8-0.9, 0.7-0.8, 0.5-0.7 and 0-0.3, the axial
extent of the liquid (2nd to 98th percentile of x, plus dx), in dx and in d0.

Usage: rim.py DX FRAME0 FRAME [FRAME ...]   (FRAME0 before the load gives the symmetry
planes, as for ../3d-fuel-we10-ablation/lee_side.py). Needs numpy and scipy."""
import os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from lee_side import read  # noqa: E402
D0=57e-6
if len(sys.argv) < 4:
    sys.exit(__doc__)
dx=float(sys.argv[1]); f0=sys.argv[2]
a0=read(f0); g0=(a0["fluid"]==0)&(a0["kind"]==0); plane=a0["Points"][g0,1:].min(0)-0.5*dx
for f in sys.argv[3:]:
    a=read(f); x=a["Points"]; liq=(a["fluid"]==1)&(a["kind"]==0)
    X=x[liq]; r=np.hypot(X[:,1]-plane[0],X[:,2]-plane[1])
    rmax=np.percentile(r,99.5)
    row=[]
    for k,(lo,hi) in enumerate([(0.9,1.0),(0.8,0.9),(0.7,0.8),(0.5,0.7),(0.0,0.3)]):
        m=(r>=lo*rmax)&(r<hi*rmax)
        xs=X[m,0]
        # axial thickness: 2*sqrt(3)*std (a uniform slab) + nothing
        th=(np.percentile(xs,98)-np.percentile(xs,2))+dx if m.sum()>3 else float('nan')
        row.append(f"{th/dx:4.1f}dx={th/D0:.3f}")
    print(f.split('/')[-1], f"r99.5 {2*rmax/D0:.3f} d0;", "axial thickness at r/r99.5 0.9-1, 0.8-0.9, 0.7-0.8, 0.5-0.7, 0-0.3:", " ".join(row))
