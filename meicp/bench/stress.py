"""Numerical stress suite: named, seeded generators of hard but well-posed problems.

    python -m meicp.bench.stress [--methods spg enumerate ...] [--quick]

Each case is a function (level, seed) → MEiCP. Levels:
  contrast-stiffness   two-layer scene, k_A/k_B = 1, 1e2, 1e4, 1e6, 1e8 (elastic regime)
  contrast-viscosity   layer-in-matrix scene, μ_A/μ_B = 1 … 1e8 (viscous regime)
  coincident           a jittered lattice with one point doubled at distance 1e-3 … 1e-9
  units                stiffness in Pa against GPa: k scaled by 1e-6 … 1e9, masses 1e-12 … 1e12
  near-degenerate      random EiCP whose top eigenvalues are 1e-2 … 1e-10 apart
  ill-conditioned-B    random EiCP with cond(B) = 1e2 … 1e10
  long-thin            lattice nx × 3, nx = 50 … 800
The output is a table: per method and level, the share of valid results (residual <= tol) and the
median residual, all solved side by side in one run. A method either meets the tolerance or says
it did not: `success` is never claimed above tol (that is checked here as well).
"""
from __future__ import annotations

import numpy as np

from .. import scenes
from .._errors import InputError, MEiCPError
from .._parser import study_parser
from .._problem import MEiCP
from .._solve import solve
from .._text import table
from ..assembly import (
    Boundary,
    bonds,
    canonical_problem,
    dof,
    jittered_lattice,
    mass_matrix,
    stiffness_matrix,
)
from . import benchmarked_methods

LEVELS: dict[str, list[float]] = {
    "contrast-stiffness": [1.0, 1e2, 1e4, 1e6, 1e8],
    "contrast-viscosity": [1.0, 1e2, 1e4, 1e6, 1e8],
    "coincident": [1e-3, 1e-5, 1e-7, 1e-9],
    "units": [1e-6, 1e-3, 1.0, 1e3, 1e9],
    "near-degenerate": [1e-2, 1e-4, 1e-6, 1e-8, 1e-10],
    "ill-conditioned-B": [1e2, 1e4, 1e6, 1e8, 1e10],
    "long-thin": [50, 100, 200, 400, 800],
}


def contrast_stiffness(level, seed):
    return scenes.build("two-layer", nx=10, rows_a=2, rows_b=2, seed=seed,
                        stiffness=(level, 1.0), regime="elastic").problem()


def contrast_viscosity(level, seed):
    return scenes.build("layer-in-matrix", nx=12, rows_below=2, rows_layer=1, rows_above=2,
                        viscosity_contrast=level, jitter=0.1, seed=seed).problem()


def coincident(level, seed):
    """A jittered 6×4 lattice plus a copy of one interior point moved by `level` spacings."""
    pts = jittered_lattice(6, 4, 1.0, 0.1, seed=seed)
    rng = np.random.default_rng(seed)
    k = 6 + 2
    extra = pts[k] + level * rng.standard_normal(2) / np.sqrt(2)
    pts = np.vstack([pts, extra])
    b = bonds(pts, 1.5)
    K = stiffness_matrix(pts, b, 1.0)
    M = mass_matrix(np.ones(len(pts)))
    left = np.flatnonzero(pts[:, 0] < 0.5)
    base = np.setdiff1d(np.flatnonzero(pts[:, 1] < 0.5), left)
    bd = Boundary(len(pts), fixed=np.concatenate([dof(left, "x"), dof(left, "y")]),
                  contact=dof(base, "y"))
    return canonical_problem("elastic", bd, K, mass=M, name=f"coincident {level:g}")


def units(level, seed):
    """Stiffness scaled by `level` (GPa against Pa) and masses spread over 1e-12 … 1e12."""
    sc = scenes.build("lattice", nx=10, ny=5)
    rng = np.random.default_rng(seed)
    p = sc.problem()
    masses = 10.0 ** rng.uniform(-12, 12, p.n)
    import scipy.sparse as sp
    return MEiCP(level * p.A, sp.diags_array(masses, format="csr"), p.free, name=f"units {level:g}")


def _random_orthogonal(n, rng):
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    return q * np.sign(np.diag(r))


def near_degenerate(level, seed):
    """EiCP with the 3 top eigenvalues `level` apart, in a random basis."""
    rng = np.random.default_rng(seed)
    n = 12
    vals = np.concatenate([rng.uniform(-1, 0.5, n - 3), 1.0 + level * np.arange(3)])
    Q = _random_orthogonal(n, rng)
    A = (Q * vals) @ Q.T
    return MEiCP((A + A.T) / 2, np.eye(n), rng.random(n) < 0.25, name=f"near-degenerate {level:g}")


def ill_conditioned_B(level, seed):
    rng = np.random.default_rng(seed)
    n = 12
    R = rng.standard_normal((n, n))
    Q = _random_orthogonal(n, rng)
    B = (Q * np.logspace(0, np.log10(level), n)) @ Q.T
    return MEiCP((R + R.T) / 2, (B + B.T) / 2, rng.random(n) < 0.25, name=f"cond(B) {level:g}")


def long_thin(level, seed):
    return scenes.build("lattice", nx=int(level), ny=3).problem()


CASES = {
    "contrast-stiffness": contrast_stiffness,
    "contrast-viscosity": contrast_viscosity,
    "coincident": coincident,
    "units": units,
    "near-degenerate": near_degenerate,
    "ill-conditioned-B": ill_conditioned_B,
    "long-thin": long_thin,
}


def case(name: str, level, seed: int = 0) -> MEiCP:
    if name not in CASES:
        raise InputError(f"unknown stress case {name!r}: choose one of {', '.join(CASES)}.")
    return CASES[name](level, seed)


def run(methods, cases=None, seeds=(0, 1, 2), tol=1e-10, quick=False):
    rows = []
    for name in cases or CASES:
        levels = LEVELS[name][::2] if quick else LEVELS[name]
        for level in levels:
            problems = [case(name, level, s) for s in seeds]
            for m in methods:
                results = []
                for p in problems:
                    try:
                        sol = solve(p, method=m, tol=tol, seed=0)
                    except MEiCPError as exc:
                        results = str(exc)
                        break
                    if sol.success and not sol.residual <= tol:  # would be a wrong success
                        raise AssertionError(f"{m} claimed success at residual {sol.residual:g}")
                    results.append(sol)
                if isinstance(results, str):
                    rows.append(dict(case=name, level=level, method=m,
                                     message=f"refused: {results}"))
                    continue
                rows.append(dict(case=name, level=level, method=m, n=problems[0].n,
                                 valid=f"{np.mean([s.success for s in results]):.0%}",
                                 median_residual=float(np.median([s.residual for s in results]))))
    return rows


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite stress-levels [ARGS]``, or its
    alias ``python -m meicp.bench.stress [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--methods", nargs="+", default=None, help="default: every registered method")
    ap.add_argument("--cases", nargs="+", default=None, choices=list(CASES))
    ap.add_argument("--quick", action="store_true", help="every other level, one seed")
    ap.add_argument("--long", action="store_true",
                    help="one row per case, level and method, with messages")
    args = ap.parse_args(argv)
    ms = args.methods or benchmarked_methods()
    rows = run(ms, args.cases, seeds=(0,) if args.quick else (0, 1, 2), quick=args.quick)
    if args.long:
        print(table(rows, ["case", "level", "n", "method", "valid", "median_residual", "message"]))
    else:
        print(wide_table(rows, ms))


def wide_table(rows, methods) -> str:
    """One row per case and level, one column per method: 'valid share · median residual'; the
    refusals' messages follow the table."""
    cells: dict[tuple[str, float], dict[str, str]] = {}
    notes: dict[tuple[str, str], list[str]] = {}
    for r in rows:
        key = (r["case"], r["level"])
        cells.setdefault(key, {"case": r["case"], "level": f"{r['level']:g}"})
        if "valid" in r:
            cells[key]["n"] = r["n"]
            cells[key][r["method"]] = f"{r['valid']} · {r['median_residual']:.1e}"
        else:
            cells[key][r["method"]] = "refused"
            notes.setdefault((r["method"], r["message"]), []).append(f"{r['case']}={r['level']:g}")
    text = table(list(cells.values()), ["case", "level", "n", *methods])
    legend = ("\n\nEach cell: share of the seeded instances solved to tol 1e-10 (success is the "
              "residual), and the median residual.")
    lines = [f"- {m} at {', '.join(where)}: {msg}" for (m, msg), where in notes.items()]
    return text + legend + ("\n\n" + "\n".join(lines) if lines else "")


if __name__ == "__main__":
    main(prog="python -m meicp.bench.stress")
