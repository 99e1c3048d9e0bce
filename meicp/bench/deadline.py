"""time_limit as a promise: the wall time of solve(time_limit=T) against max(1.5·T, T + 1 s).

    nice -n 10 python -m meicp.bench.deadline [--nx 250 --ny 200] [--limits 1 5] [--repeats 3]

The lattice scene at nx × ny (250 × 200: 99,200 unknowns, issue 13's case), each method at each
time limit, one at a time: the wall time from the call to solve() until it returns (median and
largest of ``repeats`` runs after a warm-up, BLAS on one thread, solve's default), the promise,
the status and residual of the last run, and what stopped it (its message, shortened).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from .. import scenes
from .._deadline import promise
from .._solve import solve
from .._text import table


def run(nx: int = 250, ny: int = 200, limits=(1.0, 5.0), methods=("spg", "clarabel", "ipopt"),
        repeats: int = 3):
    problem = scenes.build("lattice", nx=nx, ny=ny).problem()
    rows = []
    for method in methods:
        for T in limits:
            times, sol = [], None
            for k in range(repeats + 1):            # k = 0: the warm-up (CasADi build, caches)
                t = time.perf_counter()
                sol = solve(problem, method=method, time_limit=T)
                if k:
                    times.append(time.perf_counter() - t)
            worst = max(times)
            rows.append(dict(method=method, n=problem.n, time_limit=T, promise=promise(T),
                             median_s=float(np.median(times)), max_s=worst,
                             kept="yes" if worst <= promise(T) else "NO", status=sol.status,
                             residual=f"{sol.residual:.1e}", how=_how(sol.message)))
            print(rows[-1], flush=True)
    return rows


def _how(message: str) -> str:
    """The part of the message that says how the run ended."""
    for key in ("needs about", "time limit", "converged", "Solve_Succeeded"):
        i = message.find(key)
        if i >= 0:
            return message[max(i - 20, 0):i + 70].replace("|", "/")
    return message[:90].replace("|", "/")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=250)
    ap.add_argument("--ny", type=int, default=200)
    ap.add_argument("--limits", type=float, nargs="+", default=[1.0, 5.0])
    ap.add_argument("--methods", nargs="+", default=["spg", "clarabel", "ipopt"])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    rows = run(args.nx, args.ny, args.limits, args.methods, args.repeats)
    print(table(rows, ["method", "n", "time_limit", "promise", "median_s", "max_s", "kept",
                       "status",
                       "residual", "how"]))


if __name__ == "__main__":
    main()
