"""Answers that survive diagonal scaling: solve and largest on the congruences D·A·D, D·B·D.

    python -m meicp.bench.congruence [--count 200] [--seed 0] [--functions solve largest]

Each instance is a random problem of ``meicp.instances`` (symmetric A with B SPD, or
nonsymmetric A with B SPD; n = 3…12, with no free index or with two) and a diagonal D with
entries 10^u, u uniform in [−4, 4]. The congruence has the same solutions λ (x ↦ D⁻¹x), so the
exact λ of the unscaled problem (``meicp.spectrum``, exhaustive) are the oracle. A returned λ is
"right" when it lies within 1e-6·|λ*| of an exact λ*; "flagged" when the result says it cannot be
trusted (``Stats.lam_trusted`` False, "not trusted" in its message). The promise: no success
that is wrong and not flagged.
"""
from __future__ import annotations

import argparse

import numpy as np

from .._formulations.enumerate import spectrum
from .._largest import largest
from .._problem import MEiCP
from .._solve import solve
from .._text import table
from ..instances import nonsymmetric, symmetric

FAMILIES = {"symmetric, F = ∅": (symmetric, 0), "symmetric, |F| = 2": (symmetric, 2),
            "nonsymmetric, F = ∅": (nonsymmetric, 0), "nonsymmetric, |F| = 2": (nonsymmetric, 2)}
#: the relative distance to an exact λ within which a λ is right
RIGHT = 1e-6


def instances(family: str, count: int, seed: int = 0):
    """(scaled problem, exact λ of the unscaled one) pairs of ``family``, reproducibly."""
    make, n_free = FAMILIES[family]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(3, 13))
        p = make(rng, n, min(n_free, n - 1))
        exact = np.array([s.lam for s in spectrum(p)])
        d = 10.0 ** rng.uniform(-4.0, 4.0, n)
        scaled = MEiCP(d[:, None] * p.A * d[None, :], d[:, None] * p.B * d[None, :], p.free,
                       name=f"D·A·D of {p.name}")
        out.append((scaled, exact))
    return out


def right(lam: float, exact: np.ndarray) -> bool:
    """λ within RIGHT·|λ*| of an exact λ*."""
    return bool(exact.size and np.any(np.abs(lam - exact) <= RIGHT * np.abs(exact)))


def flagged(sol) -> bool:
    return sol.stats.lam_trusted is False


def run(count: int = 200, seed: int = 0, functions=("solve", "largest")):
    rows = []
    for family in FAMILIES:
        cases = instances(family, count, seed)
        for function in functions:
            call = solve if function == "solve" else largest
            n_ok = n_right = n_flag = n_wrong = 0
            for p, exact in cases:
                sol = call(p)
                if not sol.success:
                    continue
                n_ok += 1
                good, flag = right(sol.lam, exact), flagged(sol)
                n_right += good
                n_flag += flag
                n_wrong += (not good) and (not flag)
            rows.append(dict(family=family, function=function, problems=len(cases),
                             success=n_ok, right=n_right, flagged=n_flag,
                             wrong_unflagged=n_wrong))
            print(rows[-1], flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--functions", nargs="+", default=["solve", "largest"],
                    choices=["solve", "largest"])
    args = ap.parse_args(argv)
    rows = run(args.count, args.seed, args.functions)
    print(table(rows, ["family", "function", "problems", "success", "right", "flagged",
                       "wrong_unflagged"]))


if __name__ == "__main__":
    main()
