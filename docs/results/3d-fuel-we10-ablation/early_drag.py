#!/usr/bin/env python3
"""The table's numbers from a 3D fuel-drop history.csv (issue 18):
early Cd = (4/3) sqrt(rho_l/rho_g) * slope / (1 - mean u_c/u0)^2, the slope of a
straight-line fit of u_c/u0 against t/t* (0 at the load) over each window;
d_cross and d_str at the rows nearest 0.3 and 0.5 t*; the first t/t* after the
load with a detached liquid particle.  Usage: early_drag.py FOLDER/history.csv ..."""
import csv, math, sys

RHO_L, RHO_G = 825.0, 9.95  # Table 1's fuel, air


def rows(path):
    out = []
    for r in csv.DictReader(open(path)):
        out.append({k: float(v) for k, v in r.items() if v != ""})
    return [r for r in out if "u_c_over_u0" in r]


def cd(r, a, b, rho_l=RHO_L):
    pts = [(x["t_over_tstar"], x["u_c_over_u0"]) for x in r if a <= x["t_over_tstar"] <= b]
    if len(pts) < 3:
        return float("nan")
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    slope = sum((p[0] - mx) * (p[1] - my) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    return 4 / 3 * math.sqrt(rho_l / RHO_G) * slope / (1 - my) ** 2


def at(r, t, key):
    return min(r, key=lambda x: abs(x["t_over_tstar"] - t))[key]


if __name__ == "__main__" and (len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help")):
    print(__doc__)
    sys.exit(0 if len(sys.argv) > 1 else 2)
for path in sys.argv[1:] if __name__ == "__main__" else []:
    r = rows(path)
    det = [x["t_over_tstar"] for x in r if x.get("detached_liquid_particles", 0) > 0 and x["t_over_tstar"] > 0]
    print(
        f"{path}: Cd 0.1-0.5 {cd(r, .1, .5):.2f}, 0.1-0.3 {cd(r, .1, .3):.2f}, 0.3-0.5 {cd(r, .3, .5):.2f}; "
        f"d_cross 0.3 / 0.5 {at(r, .3, 'd_cross_y_over_d0'):.3f} / {at(r, .5, 'd_cross_y_over_d0'):.3f}; "
        f"d_str 0.5 {at(r, .5, 'd_str_over_d0'):.3f}; first detached {det[0] if det else None}"
    )
