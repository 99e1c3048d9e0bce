"""The NLP forms of method "ipopt" side by side on random small instances, against exact
enumeration: how often each finds a solution, how often the largest λ, and at what cost.

    python -m meicp.bench.nlp_forms --count 50

Each family draws ``count`` instances from one seed (n = 4…10 unknowns, |C| <= 10, so that
``meicp.spectrum`` enumerates every solution). Every run goes through ``meicp.solve`` (polish
included) from the method's default start. "valid" is residual <= 1e-10, "in spectrum" a valid λ
that enumeration also found, "largest" the largest enumerated λ (for lam_min = 0: the largest
λ >= 0). Times are medians per instance after one warm-up solve of the family (CasADi builds are
cached per sparsity pattern, and a family's dense instances of one size share one pattern).
This is the measurement behind formulations/nlp.md; the random families (meicp/instances.py)
are also the test data of tests/test_nlp.py.
"""
from __future__ import annotations

import numpy as np

from .._formulations.enumerate import spectrum
from .._parser import study_parser
from .._problem import QuadraticMEiCP
from .._solve import solve
from .._text import table
from ..instances import FAMILIES, draw
from . import timed


def exact_lams(problem, lam_min=None):
    linear = problem.linearized() if isinstance(problem, QuadraticMEiCP) else problem
    lams = [s.lam for s in spectrum(linear)]
    return [lam for lam in lams if lam_min is None or lam >= lam_min]


def _close(a, b):
    return abs(a - b) <= 1e-7 * max(1.0, abs(b))


def study(family: str, options: dict, count: int, seed: int = 0, tol: float = 1e-10):
    problems = draw(family, count, seed)
    lam_min = options.get("lam_min")
    solve(problems[0], method="ipopt", tol=tol, **options)       # warm-up (imports, first build)
    valid = in_spectrum = largest = solvable = 0
    times, iterations = [], []
    for p in problems:
        lams = exact_lams(p, lam_min)
        solvable += bool(lams)
        seconds, sol = timed(lambda: solve(p, method="ipopt", tol=tol, **options), 1, warmup=False)
        times.append(seconds)
        iterations.append(sol.nit)
        if sol.success:
            valid += 1
            in_spectrum += any(_close(sol.lam, lam) for lam in lams)
            largest += bool(lams) and _close(sol.lam, max(lams))
    return dict(family=family, options=", ".join(f"{k}={v}" for k, v in options.items()),
                instances=count, solvable=solvable, valid=valid, in_spectrum=in_spectrum,
                largest=largest, ms=1e3 * float(np.median(times)),
                iterations=float(np.median(iterations)))


VARIANTS: dict[str, list[dict[str, object]]] = {
    "symmetric, F = ∅": [dict(form="rayleigh"), dict(form="gap"), dict(form="fb")],
    "symmetric, mixed F": [dict(form="rayleigh"), dict(form="gap"), dict(form="fb")],
    "nonsymmetric A, B SPD": [dict(form="gap"), dict(form="gap", predictor=False),
                              dict(form="fb")],
    "friction-like A, B": [dict(form="gap"), dict(form="gap", predictor=False), dict(form="fb")],
    "B indefinite": [dict(form="gap"), dict(form="fb")],
    "quadratic": [dict(form="gap"), dict(form="fb"), dict(form="gap", lam_min=0.0)],
    "quadratic, −K SPD": [dict(form="gap"), dict(form="gap", predictor=False), dict(form="fb")],
}


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite nlp-forms [ARGS]``, or its
    alias ``python -m meicp.bench.nlp_forms [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    args = ap.parse_args(argv)
    rows = [study(f, opts, args.count, args.seed) for f in args.families for opts in VARIANTS[f]]
    print(table(rows, ["family", "options", "instances", "solvable", "valid", "in_spectrum",
                       "largest", "ms", "iterations"]))


if __name__ == "__main__":
    main(prog="python -m meicp.bench.nlp_forms")
