#!/usr/bin/env python3
"""Issue 18 item 4 from droplet histories: for each run the early drag (as
../3d-fuel-we10-ablation/early_drag.py), d_cross and d_str every 0.1 t* after
the load, the first maximum of d_cross (above 1.02) and the first minimum of
d_str (below 0.98): the running extreme, taken once the curve has turned back
by more than 0.02 d0 (smaller wiggles are the capillary oscillation),
the first detached liquid particle; then, for successive runs, the change of
d_cross at every 0.1 t* (item 4: the changes should shrink with resolution);
then the same for the diameters by the liquid's second moments (the
ellipsoid of the same inertia, `d_*_moment_over_d0`), which single particles
at the rim do not move.

Usage: convergence.py [--rho-l 825] LABEL=FOLDER/history.csv ...
(runs in order of resolution; --rho-l 1000 for the water drop)."""
import math, os, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "3d-fuel-we10-ablation"))
import early_drag  # noqa: E402  (rows and the drag fit)
from early_drag import rows  # noqa: E402

args = sys.argv[1:]
if not args or args[0] in ("-h", "--help"):
    print(__doc__)
    sys.exit(0 if args else 2)
rho_l = 825.0
if args[:1] == ["--rho-l"]:
    rho_l, args = float(args[1]), args[2:]
for a in args:
    if "=" not in a or not os.path.isfile(a.split("=", 1)[1]):
        sys.exit(f"convergence.py: {a!r} is not LABEL=FOLDER/history.csv (an existing file); --help for the usage")


def cd(r, a, b):
    return early_drag.cd(r, a, b, rho_l)


def at(r, t, key):
    x = min(r, key=lambda x: abs(x["t_over_tstar"] - t))
    # a column a run's history lacks (older runs have no moment columns) reads as nan
    return x.get(key, float("nan")) if abs(x["t_over_tstar"] - t) < 0.02 else float("nan")


def first_extreme(r, key, sign):
    """First maximum (sign 1) above 1.02 or minimum (sign -1) below 0.98 after
    the load: the running extreme once the value has turned back by 0.02."""
    best, tb = None, None
    for x in r:
        if x["t_over_tstar"] <= 0 or sign * (x[key] - 1) < 0.02:
            continue
        v = sign * x[key]
        if best is None or v > best:
            best, tb = v, x["t_over_tstar"]
        elif v < best - 0.02:
            return sign * best, tb
    return None, None


times = [round(0.1 * k, 1) for k in range(1, 17)]
runs = []
for a in args:
    label, path = a.split("=", 1)
    r = rows(path)
    runs.append((label, r))
    det = [x["t_over_tstar"] for x in r if x.get("detached_liquid_particles", 0) > 0 and x["t_over_tstar"] > 0]
    cmax, tcmax = first_extreme(r, "d_cross_y_over_d0", 1)
    smin, tsmin = first_extreme(r, "d_str_over_d0", -1)
    end = r[-1]["t_over_tstar"]
    print(f"{label}: to {end:.2f} t*; Cd 0.1-0.5 {cd(r, .1, .5):.2f}, 0.1-0.3 {cd(r, .1, .3):.2f}, "
          f"0.3-0.5 {cd(r, .3, .5):.2f}; first detached {f'{det[0]:.3f} t*' if det else 'none'}; "
          + (f"first d_cross max {cmax:.3f} at {tcmax:.2f} t*" if cmax else "d_cross still rising")
          + "; " + (f"first d_str min {smin:.3f} at {tsmin:.2f} t*" if smin else "d_str still falling"))


def table(cross, stream, title, changes):
    """d_cross / d_str of every run every 0.1 t*, then the changes between successive runs."""
    print("t/t*   " + "  ".join(f"{l:>14}" for l, _ in runs) + "   " + title)
    for t in times:
        v = [at(r, t, cross) for _, r in runs]
        s = [at(r, t, stream) for _, r in runs]
        if all(math.isnan(x) for x in v):
            continue
        ch = [changes(v[k + 1] - v[k], s[k + 1] - s[k]) for k in range(len(v) - 1)]
        print(f"{t:4.1f}   " + "  ".join(f"{a:6.3f} / {b:5.3f}" for a, b in zip(v, s)) + "   " + "  ".join(ch))


table("d_cross_y_over_d0", "d_str_over_d0", "changes of d_cross", lambda c, _: f"{c:+.3f}")
table("d_cross_y_moment_over_d0", "d_str_moment_over_d0",
      "changes of d_cross by moments / of d_str by moments", lambda c, d: f"{c:+.3f} / {d:+.3f}")
