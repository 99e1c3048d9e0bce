"""SCIP on the MEiCP as a user would write it for a global solver (the comparison of
``python -m meicp.bench.certify --public --scip``; formulations/largest.md §6 says which
formulation and why).

    max λ  s.t.  w = B·y − A·x,  y_j = λ·x_j (every j),  x_C >= 0,  w_C >= 0,  w_F = 0,
                 x_i·w_i = 0 for i in C (complementarity, bilinear),
                 Σ_C x = 1 when every dof is a cone dof, else xᵀx = 1 (x_F in [−1, 1]),
                 λ within the Rayleigh bounds [λ_min, λ_max] of the symmetric parts (B_s ≻ 0).

A quadratic problem (λ²M + λC + K)v = w in the same way with u = λ·v and z = λ·u:
w = M·z + C·u + K·v, λ within Cauchy's bound 1 + max(‖C‖, ‖K‖)/λ_min(M_s). SCIP (spatial branch
and bound on the bilinear terms) reports its best λ and its dual
bound; its proof holds within its own tolerances (feasibility 1e-6), not against rounding.
Complementarity as SOS1 pairs instead (SCIP branches on them) proved a 10-unknown random
problem in 1.1 s against 1.8 s, but found no solution at all on a 20-unknown one in 30 s, where
the bilinear form found the largest λ: bilinear kept.
SCIP is the `pyscipopt` wheel (Apache-2.0), the extra `meicp[global]`.
"""
from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg as sla

from .._linalg import dense
from .._problem import QuadraticMEiCP
from ..registry import installed, require

#: SCIP's own settings for the comparison: no output, gaps as meicp's certificate
SETTINGS = {"display/verblevel": 0, "limits/gap": 0.0}


def available() -> bool:
    return installed("pyscipopt")


def scip_largest(problem, time_limit: float, gap: float) -> dict:
    """SCIP's best λ, its dual (upper) bound, status and seconds on ``problem`` (an MEiCP or a
    QuadraticMEiCP), stopped at ``time_limit`` seconds or when its bound is within ``gap`` (in
    λ units, meicp's δ) of its λ."""
    require("pyscipopt", "the SCIP comparison (meicp.bench.certify --scip)")
    from pyscipopt import Model
    t0 = time.perf_counter()
    model = Model()
    for key, value in SETTINGS.items():
        model.setParam(key, value)
    model.setParam("limits/time", float(time_limit))
    model.setParam("limits/absgap", float(gap))
    lam = _formulation(model, problem)
    model.setObjective(lam, "maximize")
    model.optimize()
    status = model.getStatus()
    best = model.getPrimalbound() if model.getNSols() else -math.inf
    bound = model.getDualbound()
    return dict(lam=float(best), bound=float(bound), status=status,
                seconds=time.perf_counter() - t0)


def _formulation(model, problem):
    if isinstance(problem, QuadraticMEiCP):
        return _quadratic(model, problem)
    A, B = dense(problem.A), dense(problem.B)
    n = problem.n
    C, F = problem.comp_idx, problem.free_idx
    lo, hi = _rayleigh_range(A, B)
    lam = model.addVar("lam", lb=lo, ub=hi)
    x = [model.addVar(f"x{j}", lb=0.0 if j in set(C) else -1.0, ub=1.0) for j in range(n)]
    y = [model.addVar(f"y{j}", lb=-max(abs(lo), abs(hi)), ub=max(abs(lo), abs(hi)))
         for j in range(n)]
    for j in range(n):
        model.addCons(y[j] == lam * x[j])
    _complementarity(model, [_row(B, i, y) - _row(A, i, x) for i in range(n)], x, C, F)
    _normalisation(model, x, C, F)
    return lam


def _quadratic(model, q: QuadraticMEiCP):
    M, Cm, K = (dense(X) for X in (q.M, q.C, q.K))
    n = q.n
    C, F = q.comp_idx, q.free_idx
    mu = float(sla.eigvalsh((M + M.T) / 2, subset_by_index=[0, 0])[0])
    bound = 1.0 + max(np.abs(Cm).sum(axis=1).max(), np.abs(K).sum(axis=1).max()) / max(mu, 1e-300)
    lam = model.addVar("lam", lb=-bound, ub=bound)
    v = [model.addVar(f"v{j}", lb=0.0 if j in set(C) else -1.0, ub=1.0) for j in range(n)]
    u = [model.addVar(f"u{j}", lb=-bound, ub=bound) for j in range(n)]
    z = [model.addVar(f"z{j}", lb=-bound ** 2, ub=bound ** 2) for j in range(n)]
    for j in range(n):
        model.addCons(u[j] == lam * v[j])
        model.addCons(z[j] == lam * u[j])
    rows = [_row(M, i, z) + _row(Cm, i, u) + _row(K, i, v) for i in range(n)]
    _complementarity(model, rows, v, C, F)
    _normalisation(model, v, C, F)
    return lam


def _row(M: np.ndarray, i: int, xs):
    nz = np.flatnonzero(M[i])
    return sum(float(M[i, j]) * xs[j] for j in nz) if nz.size else 0.0


def _complementarity(model, rows, x, C, F) -> None:
    for i in F:
        model.addCons(rows[i] == 0)
    for i in C:
        w = model.addVar(f"w{i}", lb=0.0)
        model.addCons(w == rows[i])
        model.addCons(x[i] * w == 0)


def _normalisation(model, x, C, F) -> None:
    if F.size == 0:
        model.addCons(sum(x[i] for i in C) == 1)
    else:
        model.addCons(sum(xi * xi for xi in x) == 1)


def _rayleigh_range(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """[λ_min, λ_max] of the symmetric parts: every λ of the MEiCP lies in it (B_s ≻ 0)."""
    vals = sla.eigvalsh((A + A.T) / 2, (B + B.T) / 2)
    pad = 1e-8 * (float(np.abs(vals).max()) + 1.0)      # the eigensolve's own rounding
    return float(vals[0]) - pad, float(vals[-1]) + pad
