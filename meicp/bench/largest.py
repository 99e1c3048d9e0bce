"""How often a method finds the largest λ (the most unstable mode) on random small instances.

    python -m meicp.bench.largest [--methods spg] [--starts 1 5 20] [--count 200]

Instances: n uniform in 3…8, A = (R + Rᵀ)/2 with R Gaussian, B = SSᵀ/n + I (odd seeds) or a
random positive diagonal (even seeds), free sets of 0 % and 30 % of the unknowns; the exact largest
λ comes from enumeration. Reports, per method, free fraction and number of starts, the share of
valid results, of λ in the exact spectrum, and of λ equal to the largest.
"""
from __future__ import annotations

import argparse

import numpy as np

from .._formulations.enumerate import spectrum
from .._problem import MEiCP
from .._solve import solve
from .._text import table
from ..instances import random_symmetric


def random_instance(seed: int, free_fraction: float) -> MEiCP:
    rng = np.random.default_rng(seed)
    return random_symmetric(int(rng.integers(3, 9)), rng, free_fraction,
                            "spd" if seed % 2 else "diag")


def run(methods=("spg",), starts=(1, 5, 20), count=200, free_fractions=(0.0, 0.3)):
    rows = []
    cases = {(s, f): random_instance(s, f) for f in free_fractions for s in range(count)}
    exact = {k: spectrum(p) for k, p in cases.items()}
    for m in methods:
        for f in free_fractions:
            for k in starts:
                valid = inspec = top = 0
                for s in range(count):
                    p, spec = cases[(s, f)], exact[(s, f)]
                    sol = solve(p, method=m, starts=k, seed=s)
                    close = [abs(sol.lam - e.lam) <= 1e-8 * (1 + abs(e.lam)) for e in spec]
                    valid += sol.success
                    inspec += sol.success and any(close)
                    top += sol.success and close[-1]
                rows.append(dict(method=m, free=f"{f:.0%}", starts=k, valid=f"{valid / count:.1%}",
                                 in_spectrum=f"{inspec / count:.1%}", largest=f"{top / count:.1%}"))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", nargs="+", default=["spg"])
    ap.add_argument("--starts", type=int, nargs="+", default=[1, 5, 20])
    ap.add_argument("--count", type=int, default=200)
    args = ap.parse_args(argv)
    rows = run(args.methods, args.starts, args.count)
    print(table(rows, ["method", "free", "starts", "valid", "in_spectrum", "largest"]))


if __name__ == "__main__":
    main()
