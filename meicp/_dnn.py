"""The doubly nonnegative (DNN) relaxation as a source of proven bounds (formulations/largest.md
§3–§4): SCS solves the relaxation (through CVXPY), its multiplier N ≥ 0 is made complementary to
the best solution at hand, and meicp._bounds proves U·B_s − A_s − N ⪰ 0 despite rounding. SCS
only proposes; nothing of its output is trusted. A multiplier that does not prove the bound at
once is repaired (:func:`repaired`, alternating projections between the multipliers
complementary to the solution and the positive semidefinite matrices), first from N = 0 before
any SDP, then from each SCS iterate: when the relaxation is tight, a multiplier of modest
accuracy is repaired into one that proves λ itself.
"""
from __future__ import annotations

import math
import time
import warnings
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ._bounds import Pencil, proven_bound
from ._deadline import Deadline, OutOfTime, cholesky_seconds, dense_eigh_seconds, dnn_setup_seconds
from ._linalg import dense
from ._proofs import DENSE_MAX

#: the DNN relaxation (an n×n PSD cone) is solved to certify up to this size (TOLERANCES); up to
#: COARSE_MAX_N to a modest tolerance only (COARSE_TOLERANCES; SCS's eigendecomposition of X each
#: iteration is 0.05 s at n = 400, 1.5 s at 1,200), whose multiplier still proves a bound
#: between λ and the unconstrained one; with a solution at hand, the copositivity of the Schur
#: complement on C (a |C|×|C| cone) up to DNN_MAX_C
DNN_MAX_N = 200
COARSE_MAX_N = 1200
DNN_MAX_C = 200


def top_eigenvalue(A, B, N=None, C=None, deadline: Deadline | None = None) -> float:
    """λ_max(A + N on C×C, B), dense; with ``deadline`` started only when it fits (else
    OutOfTime)."""
    require(deadline, *dense_eigh_seconds(A.shape[0]), "DNN bound's eigensolve", A.shape[0])
    if N is not None:
        A = A.copy()
        A[np.ix_(C, C)] += N
    n = A.shape[0]
    return float(sla.eigh(A, B, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0])


def require(deadline: Deadline | None, seconds: float, what: str, stage: str, n: int) -> None:
    """OutOfTime unless a stage predicted to take ``seconds`` (at speed 1) fits ``deadline``."""
    if deadline is not None and deadline.limited:
        deadline.require_seconds(seconds * deadline.speed, stage, n, what)


def dnn_bound(P: Pencil, lam=None, x=None, multiplier=None, time_limit=None,
              target: float | None = None, deadline: Deadline | None = None,
              give_up: bool = False) -> tuple[float, dict]:
    """The DNN relaxation max ⟨A_s, X⟩ s.t. ⟨B_s, X⟩ = 1, X ⪰ 0, X_CC ≥ 0 (SCS, posed in X), its
    dual multiplier N ≥ 0 of X_CC ≥ 0 turned into a proven bound. With a solution (λ, x) at hand
    (x in the problem's coordinates), N is first made complementary to it (N_SS = 0 and
    N_ZS·x_S = w_Z on the support S and its complement Z in C): then (A_s + N)x = λB_s x exactly
    and, when the relaxation is tight, the proven bound is λ itself to round-off, whenever the
    rest of the spectrum of (A_s + N, B_s) lies below λ, which a multiplier of modest accuracy
    already gives. So SCS runs to the tolerances of TOLERANCES in turn (warm-started), and stops
    at the first whose bound is within ``target`` of λ (SCS: ``time_limit`` seconds in all).
    With ``deadline`` the set-up (meicp._deadline.dnn_setup_seconds), every dense eigensolve and
    every factorisation of a proof start only when they fit: OutOfTime when none has proven a
    bound yet, else the bound proven so far. With ``give_up`` it stops as soon as an SCS value
    lies more than NOT_TIGHT·eps·max(1, |value|) above λ (the relaxation is not tight there:
    no multiplier certifies λ, and the caller branches, meicp._zero_set); ``info`` then says so.
    ``info["maximiser_diagonal"]``: the diagonal of the relaxation's maximiser X (pencil
    coordinates), where it puts the mass the cone's faces do not."""
    n, C = P.n, P.comp_idx
    if n > COARSE_MAX_N or C.size < 2:
        return math.inf, dict(dnn="skipped")
    if deadline is not None and time_limit is None:
        time_limit = deadline.seconds_left()
    t = time.perf_counter()
    A, B = dense(P.A), dense(P.B)
    y = None if x is None else P.to_pencil(x)
    tolerances = TOLERANCES if n <= DNN_MAX_N else COARSE_TOLERANCES
    if multiplier is not None:      # the relaxation solved before: only a new (λ, x) to fit
        Nc = complementary(P, multiplier, lam, y)
        bound = proven_bound(P, max(top_eigenvalue(A, B, Nc, C, deadline), lam), Nc, kind="dnn",
                             deadline=deadline)
        return bound, dict(dnn="SCS", multiplier=multiplier)
    best = math.inf
    info: dict[str, Any] = dict(dnn="SCS")
    try:
        if lam is not None and y is not None and n <= REPAIR_MAX_N:
            # the complementary multiplier grown from N = 0, no SDP: NEP_rdb200 and tub100 are
            # proven here, where SCS took seconds (formulations/largest.md §4)
            best = repaired_bound(P, A, B, np.zeros((C.size, C.size)), lam, y, deadline)
            if target is not None and best <= lam + target:
                info.update(dnn="complementary multiplier from N = 0, no SDP",
                            dnn_seconds=time.perf_counter() - t)
                return best, info
        require(deadline, *dnn_setup_seconds(n, C.size), "DNN relaxation's set-up", n)
        for eps, X, N, value in _dnn_iterates(A, B, C, time_limit, t, tolerances):
            info.update(dnn_value=value, dnn_seconds=time.perf_counter() - t, dnn_tolerance=eps,
                        multiplier=N)
            if X is not None:       # X's top eigenvector: a start near the relaxation's maximiser
                info["maximiser_diagonal"] = np.diagonal(X).copy()
                require(deadline, *dense_eigh_seconds(n), "DNN maximiser's eigenvector", n)
                info["start"] = P.to_problem(sla.eigh(X, subset_by_index=[n - 1, n - 1])[1][:, 0])
            if lam is not None and y is not None:
                Nc = complementary(P, N, lam, y)
                best = min(best, proven_bound(P, max(top_eigenvalue(A, B, Nc, C, deadline), lam),
                                              Nc, kind="dnn", deadline=deadline))
                if (target is not None and best > lam + target and n <= REPAIR_MAX_N):
                    best = min(best, repaired_bound(P, A, B, N, lam, y, deadline))
                    if best <= lam + target:
                        info["dnn"] = f"SCS to {eps:g}, its multiplier repaired"
            if not best <= value:
                best = min(best, proven_bound(P, top_eigenvalue(A, B, N, C, deadline), N,
                                              kind="dnn", deadline=deadline))
            if lam is not None and target is not None and best <= lam + target:
                break
            if give_up and lam is not None and value - lam > NOT_TIGHT * eps * max(1.0,
                                                                                  abs(value)):
                info["dnn"] = f"SCS to {eps:g}: not tight, {value - lam:.3g} above λ"
                info["not_tight"] = True
                break
    except OutOfTime:
        if not np.isfinite(best):
            raise
        info["dnn"] = "SCS, stopped by the time limit"     # best is proven all the same
    info["dnn_seconds"] = time.perf_counter() - t
    if "multiplier" not in info:
        info["dnn"] = ("SCS: no multiplier" if not np.isfinite(best)
                       else "complementary multiplier from N = 0, SCS: no multiplier")
    return best, info


#: SCS tolerances of the full DNN relaxation, each solve warm-started from the last, the bound
#: tried after each: RANDEICP_-1_1_200 certifies at 1e-5 with its multiplier repaired
#: (without the repair it needed 1e-8: the complementary multiplier of 1e-7 still had a
#: spurious eigenvalue 0.03 above λ, its N_SS, zero at the optimum, 0.5); NEP_rdb200 and
#: RANDQEICP n = 100 need no SDP now (the repair from N = 0); a rough 1e-3 first is often
#: enough for the repair (RANDQEICP_0.10_50 certified in a sixth of its time at 1e-5;
#: docs/guide/largest.md)
TOLERANCES = (1e-3, 1e-5, 1e-7, 1e-8, 1e-9)
#: an SCS value this many times its tolerance (relative) above λ: the relaxation is not tight
#: (RANDEICP_-10_10_200: 2.4e-4 above λ at 1e-5, the same to 5e-7 at 1e-7 … 1e-9; a tight face
#: of it 2e-5 above at 1e-4, so a factor 10 keeps the two apart)
NOT_TIGHT = 10.0
COARSE_TOLERANCES = (1e-3, 1e-4)


def _dnn_iterates(A, B, C, time_limit, t0, tolerances=TOLERANCES):
    """(eps, X, N, value) after each SCS solve of TOLERANCES: the relaxation posed in X (svec,
    lower triangle by columns) with rows ⟨B, X⟩ = 1, X_ij >= 0 on C×C (i > j), X ⪰ 0; its dual
    gives Z = y₀B − A − N ⪰ 0, N_ij = y_ij/√2."""
    import scs
    n = A.shape[0]
    root2 = math.sqrt(2.0)
    jj, ii = np.triu_indices(n)        # column-major lower triangle: (i, j), i >= j, by columns
    ii, jj = np.maximum(ii, jj), np.minimum(ii, jj)
    order = np.lexsort((ii, jj))
    ii, jj = ii[order], jj[order]
    nv = ii.size
    weight = np.where(ii == jj, 1.0, root2)
    Cmask = np.zeros(n, dtype=bool)
    Cmask[C] = True
    pairs = np.flatnonzero(Cmask[ii] & Cmask[jj] & (ii != jj))
    rows = [np.zeros(nv, dtype=np.int64), 1 + np.arange(pairs.size), 1 + pairs.size + np.arange(nv)]
    cols = [np.arange(nv), pairs, np.arange(nv)]
    vals = [B[ii, jj] * weight, -np.ones(pairs.size), -np.ones(nv)]
    Amat = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(1 + pairs.size + nv, nv))
    b = np.zeros(1 + pairs.size + nv)
    b[0] = 1.0
    c = -A[ii, jj] * weight
    solver = None
    for eps in tolerances:
        left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
        if left is not None and left <= 0.05:
            return
        limit = {} if left is None else dict(time_limit_secs=left)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if solver is None:
                    solver = scs.SCS(dict(A=Amat, b=b, c=c), dict(z=1, l=int(pairs.size), s=[n]),
                                     eps_abs=eps, eps_rel=eps, max_iters=100_000, verbose=False,
                                     **limit)
                else:
                    solver.update(eps_abs=eps, eps_rel=eps, **limit)
                sol = solver.solve(warm_start=True)
        except Exception:  # noqa: BLE001  (a solver failure only means no DNN bound)
            return
        x, yv = np.asarray(sol["x"]), np.asarray(sol["y"])
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(yv))):
            return
        N = np.zeros((n, n))
        N[ii[pairs], jj[pairs]] = np.maximum(yv[1:1 + pairs.size], 0.0) / root2
        N = (N + N.T)[np.ix_(C, C)]
        X = np.zeros((n, n))
        X[ii, jj] = x / weight
        X = X + X.T - np.diag(np.diagonal(X))
        yield eps, X, N, float(-sol["info"]["pobj"])


def schur_dnn_bound(P: Pencil, lam: float, x, target: float, time_limit=None,
                    deadline: Deadline | None = None) -> tuple[float, dict]:
    """The DNN bound at a fixed U for many free and few cone dofs (|C| ≤ DNN_MAX_C): with
    H = U·B_s − A_s, H_FF ≻ 0 (U above the face x_C = 0), H − N ⪰ 0 iff its Schur complement
    S = H_CC − H_CF H_FF⁻¹ H_FC satisfies S − N ⪰ 0. The small SDP max t s.t. S − N ⪰ tI, N ≥ 0
    (SCS to 1e-10: Clarabel stopped "inaccurate" at t ≈ −1e-7 on the lattice scene, where SCS
    reached t = +2e-8) is solved at U = λ + target/2 (target: the gap that certifies), where a
    tight relaxation leaves t > 0 for the rounding; the proof is then the usual Cholesky of the
    whole U·B_s − A_s − N, so nothing of the Schur step has to be trusted. Without a margin
    there, N is made complementary to (λ, x) at U = λ instead. ``deadline`` as in
    :func:`dnn_bound`."""
    n, C = P.n, P.comp_idx
    if C.size > DNN_MAX_C or C.size < 2 or n > DENSE_MAX:
        return math.inf, dict(dnn="skipped")
    if deadline is not None and time_limit is None:
        time_limit = deadline.seconds_left()
    t = time.perf_counter()
    A, B = dense(P.A), dense(P.B)
    best = math.inf
    limit = {} if time_limit is None else dict(time_limit_secs=max(time_limit / 2, 1e-2))
    try:
        for U in (lam + 0.5 * target, lam):     # two SCS solves at most: half the time limit each
            N = schur_multiplier(A, B, C, U, limit, deadline)
            if N is None:
                continue
            if U > lam:
                best = min(best, proven_bound(P, U, N, kind="dnn", deadline=deadline))
            else:
                Nc = complementary(P, N, lam, P.to_pencil(x))
                best = min(best, proven_bound(P, max(top_eigenvalue(A, B, Nc, C, deadline), lam),
                                              Nc, kind="dnn", deadline=deadline))
            if best <= lam + target:
                break
    except OutOfTime:
        if not np.isfinite(best):
            raise
    return best, dict(dnn="Schur, SCS", dnn_seconds=time.perf_counter() - t)


def schur_multiplier(A, B, C, U, limit=None, deadline: Deadline | None = None):
    """N ≥ 0 maximising λ_min(S − N), S the Schur complement of U·B − A on C (None if H_FF is
    not positive definite or SCS fails); with ``deadline`` the factorisation of H_FF and the
    SDP's set-up start only when they fit (else OutOfTime)."""
    import cvxpy as cp
    n = A.shape[0]
    F = np.setdiff1d(np.arange(n), C)
    H = U * B - A
    S = H[np.ix_(C, C)]
    require(deadline, *cholesky_seconds(F.size, F.size, False), "Schur complement", F.size)
    require(deadline, *dnn_setup_seconds(C.size, C.size), "DNN on the Schur complement",
            C.size)
    if F.size:
        try:
            cf = sla.cho_factor(H[np.ix_(F, F)])
        except sla.LinAlgError:
            return None
        S = S - H[np.ix_(C, F)] @ sla.cho_solve(cf, H[np.ix_(F, C)])
    S = (S + S.T) * 0.5
    m = C.size
    N = cp.Variable((m, m), symmetric=True)
    tt = cp.Variable()
    prob = cp.Problem(cp.Maximize(tt), [S - N - tt * np.eye(m) >> 0, N >= 0])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver="SCS", eps_abs=1e-10, eps_rel=1e-10, max_iters=100_000,
                       **(limit or {}))
    except Exception:  # noqa: BLE001  (a solver failure only means no bound)
        return None
    if N.value is None:
        return None
    Nv = np.maximum((N.value + N.value.T) * 0.5, 0.0)
    np.fill_diagonal(Nv, 0.0)
    return Nv


def complementary(P: Pencil, N, lam: float, y) -> np.ndarray:
    """N (on C×C) adjusted to the solution (λ, y) (pencil coordinates): zero on S×S, rows Z×S
    rescaled (kept ≥ 0) so that N_ZS·y_S = w_Z = (λB_s y − A_s y)_Z ≥ 0, Z×Z kept;
    S = {i ∈ C : y_i > 0}. Only a candidate: the bound it gives is proven afterwards."""
    C = P.comp_idx
    y = np.asarray(y, dtype=np.float64)
    w = lam * (P.B @ y) - P.A @ y
    yc, wc = y[C], np.maximum(w[C], 0.0)
    S = yc > 1e-12 * np.abs(y).max()
    Z = ~S
    N = N.copy()
    N[np.ix_(S, S)] = 0.0
    R = N[np.ix_(Z, S)]
    rows = R @ yc[S]
    ok = rows > 0
    R[ok] *= (wc[Z][ok] / rows[ok])[:, None]
    R[~ok] = np.outer(wc[Z][~ok], yc[S]) / max(float(yc[S] @ yc[S]), 1e-300)
    N[np.ix_(Z, S)] = R
    N[np.ix_(S, Z)] = R.T
    return N


#: the repair (:func:`repaired`) runs up to this order (one dense eigendecomposition per step,
#: each predicted against the deadline; at n ≤ 600 it certified NEP_mhd416a and ck400 and four
#: RANDQEICP_*_200 with no SDP or after the coarse one: docs/guide/largest.md), for at most
#: REPAIR_STEPS steps; it stops when the negative part of
#: the spectrum has not fallen below REPAIR_STALL of itself in REPAIR_WINDOW steps (measured:
#: halved every ~25 steps where it succeeds, RANDEICP_-1_1_200; 0.85–0.99 per 25 steps where the
#: relaxation is not tight, RANDEICP_-10_10_200, or the multiplier not unique, NEP_olm100)
REPAIR_MAX_N = 600
REPAIR_STEPS = 600
REPAIR_WINDOW = 25
REPAIR_STALL = 0.7
#: the margin asked of the repaired matrix on the complement of the solution, relative to
#: max|λB_s − A_s|: far above the rounding a proof needs (~n·u), far below what SCS resolves
REPAIR_MARGIN = 1e-6


def repaired_bound(P: Pencil, A, B, N0, lam: float, y, deadline: Deadline | None = None) -> float:
    """The bound proven with :func:`repaired` from N0 (dense A, B of P; y the solution in pencil
    coordinates): inf when the repair does not reach its margin."""
    N = repaired(A, B, P.comp_idx, N0, lam, y, deadline)
    if N is None:
        return math.inf
    return proven_bound(P, max(top_eigenvalue(A, B, N, P.comp_idx, deadline), lam), N,
                        kind="dnn", deadline=deadline)


def repaired(A, B, C, N0, lam: float, y, deadline: Deadline | None = None):
    """A multiplier N ≥ 0 on C×C complementary to the solution (λ, y) (zero on S×S and
    N_ZS·y_S = w_Z, as in :func:`complementary`) with H − N ⪰ margin on the complement of y,
    H = λB − A, found from N0 by alternating projections: the eigenvalues of H − N clipped (all
    but y's, which is zero) to at least the margin, then N projected back on the complementary
    multipliers (entries ≥ 0, each row of N_ZS on {n ≥ 0, n·y_S = w_r}). When the relaxation is
    tight such an N exists and the spectrum of (A + N, B) other than λ lies below it: the proof
    (meicp._bounds.proven_bound at λ) then follows. None when the negative part stalls, the steps
    run out, or a step does not fit ``deadline``. Only a candidate: nothing here is trusted."""
    n = A.shape[0]
    y = np.asarray(y, dtype=np.float64)
    w = lam * (B @ y) - A @ y
    yc = y[C]
    S = yc > 1e-12 * np.abs(y).max()
    Z = ~S
    ys, wz = yc[S], np.maximum(w[C][Z], 0.0)
    H = lam * B - A
    H = (H + H.T) * 0.5
    margin = REPAIR_MARGIN * float(np.abs(H).max())
    unit = y / np.linalg.norm(y)
    step_seconds = 2.0 * dense_eigh_seconds(n)[0]       # a full eigendecomposition, vectors too

    def onto_complementary(N):
        N = np.maximum((N + N.T) * 0.5, 0.0)
        np.fill_diagonal(N, 0.0)
        N[np.ix_(S, S)] = 0.0
        R = _onto_rows(N[np.ix_(Z, S)], ys, wz)
        N[np.ix_(Z, S)] = R
        N[np.ix_(S, Z)] = R.T
        return N

    N = onto_complementary(np.array(N0, dtype=np.float64))
    negative = []
    for step in range(REPAIR_STEPS):
        if deadline is not None and deadline.limited:
            if not deadline.fits_seconds(step_seconds * deadline.speed):
                return None
        M = H.copy()
        M[np.ix_(C, C)] -= N
        values, vectors = np.linalg.eigh(M)
        own = int(np.argmax(np.abs(vectors.T @ unit)))        # y's eigenvalue, about zero
        rest = np.delete(values, own)
        if rest.min() >= 0.5 * margin:
            return N
        negative.append(max(-float(rest.min()), 0.0))
        if step >= REPAIR_WINDOW and negative[-1] > REPAIR_STALL * negative[-1 - REPAIR_WINDOW]:
            return None
        clipped = np.maximum(values, margin)
        clipped[own] = max(values[own], 0.0)
        N = onto_complementary((H - (vectors * clipped) @ vectors.T)[np.ix_(C, C)])
    return None


def _onto_rows(V, a, b, steps: int = 60):
    """Each row v of V projected (Euclidean) on {x ≥ 0, x·a = b_r}, a > 0, b ≥ 0: x = max(v − τa,
    0) with τ found by bisection (x·a falls with τ)."""
    if V.size == 0:
        return V
    ratio = V / a
    lo = ratio.min(axis=1) - (b / float(a @ a)) - 1.0      # x = v − τa ≥ 0, x·a > b
    hi = np.maximum(ratio.max(axis=1), lo)                  # x = 0, x·a = 0 ≤ b
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        above = np.maximum(V - mid[:, None] * a, 0.0) @ a > b
        lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
    return np.maximum(V - (0.5 * (lo + hi))[:, None] * a, 0.0)
