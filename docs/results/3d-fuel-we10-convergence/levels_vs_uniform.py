#!/usr/bin/env python3
"""Issue 20 acceptance 5: a run with levels (B) against the uniform run (A):
RMS of the relative difference of d_cross and d_str over 0..tmax t* after the
load (B's rows, A interpolated), early drag over 0.1-0.5 t* (the 3D formula of
early_drag.py; in 2D the ratio is the same) and the ratio of fluid particles.
Usage: levels_vs_uniform.py A_DIR B_DIR [tmax]"""
import sys, json, math
import os
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
from early_drag import rows, cd

if len(sys.argv) < 3 or sys.argv[1] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0 if len(sys.argv) > 1 else 2)

a, b = rows(sys.argv[1] + "/history.csv"), rows(sys.argv[2] + "/history.csv")
tmax = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0

def interp(r, t, key):
    for x0, x1 in zip(r, r[1:]):
        if x0["t_over_tstar"] <= t <= x1["t_over_tstar"]:
            w = (t - x0["t_over_tstar"]) / (x1["t_over_tstar"] - x0["t_over_tstar"])
            return x0[key] + w * (x1[key] - x0[key])
    return float("nan")

last = max(x["t_over_tstar"] for x in b)
for key in ["d_cross_y_over_d0", "d_str_over_d0", "u_c_over_u0"]:
    d = [(x[key] - interp(a, x["t_over_tstar"], key)) / interp(a, x["t_over_tstar"], key)
         for x in b if 0 <= x["t_over_tstar"] <= tmax and key in x]
    d = [v for v in d if not math.isnan(v)]
    rms = math.sqrt(sum(v * v for v in d) / max(len(d), 1))
    print(f"{key}: rms rel. diff {100*rms:.2f} % over 0..{min(tmax, last):.2f} t* ({len(d)} rows), max {100*max(map(abs, d)):.2f} %")
for lo, hi in [(0.1, 0.5), (0.1, 0.3), (0.3, 0.5)]:
    ca, cb = cd(a, lo, hi), cd(b, lo, hi)
    print(f"early Cd {lo}-{hi} t*: uniform {ca:.3f}, levels {cb:.3f} ({100*(cb/ca-1):+.1f} %)")
fa, fb = a[0]["fluid_particles"], b[0]["fluid_particles"]
print(f"fluid particles at the start: {fa:.0f} / {fb:.0f} = {fa/fb:.2f}x fewer")
