"""The physics figures of the report: critical shortening, Euler refinement, Biot's curve maxima
and how reliably the solver finds the largest λ on "layer-in-matrix".

    python -m meicp.bench.physics critical     # critical shortening: bisection and buckling EiCP
    python -m meicp.bench.physics euler        # lattice column against Euler, refined
    python -m meicp.bench.physics biot         # fold growth-rate maxima against Biot's theory
    python -m meicp.bench.physics starts       # default start vs held-contact vs 20 random starts
    python -m meicp.bench.physics exact        # default start vs exhaustive faces, small copies
    python -m meicp.bench.physics verdicts     # Scene.stability on the seed scenes and a few states
    python -m meicp.bench.physics theory --out DIR   # folding and necking against the theory
    python -m meicp.bench.physics shear --out DIR    # a layer under simple shear: (θ, n), γ

Each prints a Markdown table. Times are wall seconds on whatever machine runs them (results
depend on the BLAS thread count through round-off where the solver has several local maxima;
the report's figures were taken with OPENBLAS_NUM_THREADS=1).
"""
from __future__ import annotations

import numpy as np

from .. import physics
from .._formulations.enumerate import all_solutions
from .._parser import study_parser
from .._solve import solve
from .._text import header, row
from ..scenes import build
from . import timed


def _print_table(columns, rows):
    print(header(columns))
    for r in rows:
        print(row(r), flush=True)


def critical(cases=({}, {"stiffness_contrast": 30}, {"stiffness_contrast": 300},
                    {"stiffness_contrast": 1000}, {"rows_layer": 3}, {"nx": 96}, {"lid": False})):
    """The bisection on the verdict (physics.critical_shortening, 30 s a step) per parameter row:
    its bracket, whether both ends are proven, the steps within 1 % of the threshold and how
    many of them were decided, the slowest step; beside it the buckling EiCP's 1/θ."""
    columns = ["layer-in-matrix parameters", "bisection s_cr", "bracket", "proven", "evaluations",
               "within 1 %: decided", "slowest step s", "s", "buckling EiCP 1/θ", "s",
               "fastest mode just past it"]
    print(header(columns))
    for kw in cases:
        tb, res = timed(lambda: physics.critical_shortening("layer-in-matrix", rtol=1e-3, **kw), 1,
                        warmup=False)
        td, direct = timed(lambda: physics.critical_shortening_eicp("layer-in-matrix", **kw), 1,
                           warmup=False)
        sc = build("layer-in-matrix", shortening=1.05 * res.unstable, **kw)
        shape = physics.classify_mode(sc, physics.largest_growth(sc).x)
        label = ", ".join(f"{k}={v}" for k, v in kw.items()) or "defaults"
        proven = "both ends" if res.bracketed else f"stable up to {res.proven_stable:.5f}"
        near = [v for s, v, _, _ in res.verdicts if abs(s - res.value) <= 0.01 * res.value]
        decided = sum(v != "undecided" for v in near)
        print(f"| {label} | {res.value:.5f} | [{res.stable:.5f}, {res.unstable:.5f}] | {proven} | "
              f"{len(res.evaluations)} | {decided}/{len(near)} | {max(res.seconds):.1f} | "
              f"{tb:.1f} | {direct:.5f} | {td:.1f} | "
              f"{shape.kind}, wavelength {shape.wavelength:.3g} |", flush=True)


def euler(slenderness=20.0, rows=(3, 5, 9, 17, 33)):
    s_e = np.pi ** 2 / (12 * slenderness ** 2)
    print(f"pinned–pinned column, slenderness {slenderness:g}: Euler s_E = "
          f"π²/(12·{slenderness:g}²) "
          f"= {s_e:.6g}\n")
    out, values = [], []
    for ny in rows:
        seconds, (s, npts) = timed(lambda: (
            physics.critical_shortening_eicp("column", ny=ny, slenderness=slenderness),
            build("column", ny=ny, slenderness=slenderness).n_points), 1, warmup=False)
        values.append(s)
        out.append([str(ny), str(npts), f"{s:.6g}", f"{s / s_e - 1:+.2%}",
                    "" if len(values) < 2 else f"{(values[-2] - s_e) / (s - s_e):.2f}",
                    f"{seconds:.1f}"])
    _print_table(["rows ny", "points", "s_cr (lattice)", "error vs Euler",
                  "error ratio to previous", "s"], out)
    if len(values) >= 2:
        rich = 2 * values[-1] - values[-2]        # first-order Richardson extrapolation
        # Timoshenko: P = P_E / (1 + P_E/(κGA)); this lattice has E = 1.5k (no lateral stress),
        # G = k (the diagonals), so P_E/(κGA) = π²·1.5/(12·κ·slenderness²), κ = 5/6
        shear = np.pi ** 2 * 1.5 / (12 * (5 / 6) * slenderness ** 2)
        print(f"\nRichardson (first order) from the two finest: {rich:.6g} ({rich / s_e - 1:+.2%} "
              f"vs Euler); Timoshenko's shear correction at this slenderness: "
              f"{1 / (1 + shear) - 1:+.2%}")


def biot(cases=((10, range(6, 40, 2), 12), (30, range(8, 50, 2), 14), (100, range(10, 60, 2), 16),
                (300, range(16, 80, 2), 20), (1000, range(24, 110, 4), 24))):
    out, prev = [], None
    for c, wl, rows in cases:
        seconds, curve = timed(lambda: physics.fold_growth_curve(wl, viscosity_contrast=c,
                                                                 rows_matrix=rows), 1, warmup=False)
        L, q = curve.dominant_wavelength, curve.largest_rate
        sl = "" if prev is None else f"{np.log(L / prev[1]) / np.log(c / prev[0]):.3f}"
        sq = "" if prev is None else f"{np.log(q / prev[2]) / np.log(c / prev[0]):.3f}"
        out.append([str(c), f"{wl.start}–{wl.stop - wl.step} step {wl.step} ({rows})",
                    "yes" if curve.has_interior_maximum else "NO", f"{L:.1f}", sl, f"{q:.2f}", sq,
                    f"{L / physics.biot_dominant_wavelength(1.0, c):.2f}", f"{seconds:.1f}"])
        prev = (c, L, q)
    _print_table(["viscosity contrast c", "wavelengths (matrix rows per side)", "interior maximum",
                  "lattice L_d", "d ln L_d / d ln c (Biot 1/3)", "q_max / ε̇",
                  "d ln q_max / d ln c (Biot 2/3)", "h fitting Biot's L_d", "s"], out)


def starts(shortenings=(0.0, 0.03, 0.045, 0.0475, 0.05, 0.06, 0.08, 0.1, 0.15, 0.2), random=20):
    out = []
    for s in shortenings:
        sc = build("layer-in-matrix", shortening=s)
        p = sc.problem()
        d = solve(p)
        h = solve(p, x0=physics.held_contact_start(p))
        b = physics.largest_growth(sc)
        m = solve(p, starts=random, seed=0)
        best = max(x.lam for x in (d, h, b, m) if x.success)

        def ok(lam):
            return "yes" if lam >= best - 1e-9 * max(1.0, abs(best)) else "no"
        out.append([f"{s:.4f}", f"{d.lam:.6g}", ok(d.lam), f"{h.lam:.6g}", f"{b.lam:.6g}",
                    ok(b.lam),
                    f"{best:.6g}"])
    _print_table(["shortening", "default start", "is best", "held-contact start",
                  "largest_growth (both)", "is best", f"best of all and {random} random starts"],
                 out)


def exact(copies=(dict(nx=6, rows_below=3, rows_above=3), dict(nx=8, rows_below=3, rows_above=3)),
          shortenings=(0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4)):
    out = []
    for kw in copies:
        for s in shortenings:
            p = build("layer-in-matrix", shortening=s, **kw).problem()
            # every face: over solve()'s budget
            te, sols = timed(lambda: all_solutions(p, max_flops=np.inf), 1, warmup=False)
            ex = sols[-1][0] if sols else -np.inf
            d = solve(p)
            same = d.lam >= ex - 1e-9 * max(1.0, abs(ex))
            out.append([f"nx={kw['nx']}, {kw['rows_below']}+2+{kw['rows_above']} rows", f"{s:.2f}",
                        str(p.n), str(p.comp_idx.size), f"{ex:.6g}", f"{d.lam:.6g}",
                        "yes" if same else "MISSED", f"{te:.0f}"])
    _print_table(["copy", "shortening", "n", "|C|", "largest λ, all faces", "solve() default",
                  "found it", "s (faces)"], out)


def verdicts(states=(("seed-quad4", {}), ("seed-16", {}), ("two-layer", {}), ("fold-cell", {}),
                     ("column", {}), ("lattice", {}), ("layer-in-matrix", {}),
                     ("layer-in-matrix", {"shortening": 0.045}),
                     ("layer-in-matrix", {"shortening": 0.045}, None),
                     ("layer-in-matrix", {"shortening": 0.04899}),
                     ("layer-in-matrix", {"shortening": 0.06}),
                     ("layer-in-matrix", {"regime": "visco-elastic"})), time_limit=60.0):
    """Scene.stability (meicp._verdict) per state, at most ``time_limit`` seconds each (or the
    state's own third entry; None: no limit)."""
    out = []
    for name, kw, *limit in states:
        sc = build(name, **kw)
        p = sc.problem()
        seconds = limit[0] if limit else time_limit
        t, v = timed(lambda: sc.stability(time_limit=seconds), 1, warmup=False)
        label = name + "".join(f", {k}={val}" for k, val in kw.items() if k != "regime")
        out.append([label, sc.regime, str(p.n), str(p.comp_idx.size), f"{seconds}", v.verdict,
                    f"{v.lam:.6g}", f"{v.upper_bound:.6g}", v.by or "-", f"{t:.2f}"])
    _print_table(["scene", "regime", "n", "cone dofs", "time_limit", "verdict", "λ found",
                  "proven bound", "proof", "s"], out)


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite physics [ARGS]``, or its
    alias ``python -m meicp.bench.physics [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("figure", choices=["critical", "euler", "biot", "starts", "exact", "verdicts",
                                       "theory", "shear"])
    ap.add_argument("--out", help="theory, shear: the folder for their tables and figures")
    ap.add_argument("--rows", type=int, default=None,
                    help="theory: lattice spacings across the layer (default 16)")
    ap.add_argument("--quick", action="store_true",
                    help="theory, shear: a few cases, for a look (not the tables)")
    ap.add_argument("--overwrite", action="store_true",
                    help="theory, shear: replace the results already in --out")
    args = ap.parse_args(argv)
    if args.figure == "shear":
        if not args.out:
            ap.error("shear needs --out DIR")
        from . import shear
        shear.main(args.out, quick=args.quick, overwrite=args.overwrite)
        return
    if args.figure == "theory":
        if not args.out:
            ap.error("theory needs --out DIR")
        from . import theory
        theory.main(args.out, rows=args.rows or physics.ROWS_ACROSS_LAYER, quick=args.quick,
                    overwrite=args.overwrite)
        return
    {"critical": critical, "euler": euler, "biot": biot, "starts": starts, "exact": exact,
     "verdicts": verdicts}[args.figure]()


if __name__ == "__main__":
    main(prog="python -m meicp.bench.physics")
