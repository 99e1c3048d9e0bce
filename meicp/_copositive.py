"""No λ above U, proven by copositivity: U·B_s − A_s ⪰ 0 on the cone, cone part by cone part.

    result = prove_copositive(pencil, U, deadline=deadline)
    result.proven, result.leaves, result.point

Every solution's λ is a Rayleigh quotient of the symmetric parts on the cone K = {y_C ≥ 0}
(meicp._bounds), so U bounds every λ once H = U·B_s − A_s is copositive on K: yᵀHy ≥ 0 there.
The DNN certificate H − N ⪰ 0 with N ≥ 0 on C×C (meicp._dnn) proves it when the relaxation is
tight; near a stability threshold it is not (on ``layer-in-matrix`` its bound lies 4–8·10⁻⁴ above
the largest λ, so it proves nothing within 0.2 % of the critical shortening). Here the cone is
cut into polyhedral parts K ∩ {Lᵀy_C ≥ 0} (the columns of L are the cuts a part has inherited,
each a vector a or −a: every cut covers the whole cone, so the leaves do), and each part gets a
certificate of its own: H − G ⪰ 0 with

    G = N + W·Lᵀ + L·Wᵀ + L·D·Lᵀ,    N, W, D ≥ 0 entrywise,

whose quadratic form y_CᵀGy_C = y_CᵀNy_C + 2(Lᵀy_C)ᵀ(Wᵀy_C) + (Lᵀy_C)ᵀD(Lᵀy_C) is ≥ 0 on the
part (Bundfuss & Dür, SIAM J. Optim. 20, 2009, partition the simplex for the same reason; here
the parts are cut where the relaxation fails). SCS proposes N, W, D at modest accuracy on the
Schur complement S of H on C (the free dofs eliminated: H − G ⪰ 0 iff S − G ⪰ 0 when H_FF ≻ 0),
maximising t with S − G ⪰ tI: away from λ the certificate has room, so 1e-3 is enough where
1e-10 took minutes. A part whose best t is negative is cut by the second eigenvector of the
relaxation's maximiser X (its dual matrix): X is a mixture Σσ_k v_k v_kᵀ, and on each side of
that hyperplane the part asks X·(±v₂) ≥ 0, which the mixture violates. When X is nearly rank one
with a nonnegative vector y and yᵀSy < 0, y is a point of the cone above U: no certificate
exists there, and y is returned (a start for a solver).

The proof of each part is meicp._bounds.proves_psd of the whole U·B_s − A_s − G (the rounding of
forming G, |Ĝ − G| ≤ γ_{2d+6}·(N + |W||L|ᵀ + |L||W|ᵀ + |L|D|L|ᵀ), added to its shift), so
nothing SCS or the Schur step computes is trusted.

Over 400 lines: the partition search, the SDP of one part (posed for SCS in X and its dual read
back as a certificate), the rounding bound of that certificate and the mirror symmetries that
spare half the parts are one proof; apart, each would reach into the others' layouts.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ._bounds import Pencil, proves_psd
from ._deadline import Deadline, OutOfTime, cholesky_seconds, dense_eigh_seconds
from ._dnn import REPAIR_STALL, REPAIR_WINDOW
from ._linalg import dense
from ._proofs import DENSE_MAX, SUM_SLACK, gamma

log = logging.getLogger("meicp")

#: SCS tolerances tried on a part, the next only when the last left t within its error (about
#: tolerance × ‖S‖_F) below zero: a part cut at once costs two solves at the first tolerance
#: (measured on layer-in-matrix 0.02 % below its threshold: 400 iterations, 1 s, at 1e-4;
#: 1,500–3,500 iterations, 5–11 s, at 1e-6)
TOLERANCES = (3e-4, 1e-4, 3e-5, 1e-5, 1e-6)
#: at most this many cuts on one part, and parts in all
MAX_DEPTH = 8
MAX_PARTS = 400
#: the relaxation's maximiser counts as rank one (a point of the cone) above this share of its
#: trace in the top eigenvalue
RANK_ONE = 0.999


@dataclass
class Copositivity:
    """``proven``: U·B_s − A_s is proven copositive on the cone (no λ above U); ``parts``: the
    cone parts proven (1 without cuts), ``solves``: SCS solves; ``point``: a point of the cone
    (problem coordinates) where yᵀHy < 0 was found, or None; ``reason``: why not proven."""
    proven: bool
    U: float
    parts: int = 0
    solves: int = 0
    depth: int = 0
    seconds: float = 0.0
    point: np.ndarray | None = None
    reason: str = ""
    margins: list = field(default_factory=list)

    def describe(self) -> str:
        if self.proven:
            cut = "" if self.parts == 1 else f" on {self.parts} cone parts (depth {self.depth})"
            return f"copositive at U = {self.U:.6g}{cut}, {self.solves} SDP solves"
        return f"not proven at U = {self.U:.6g}: {self.reason}"


def schur_complement(A: np.ndarray, B: np.ndarray, C: np.ndarray, U: float):
    """(S, lift): the Schur complement on C of H = U·B − A (dense) and the map y_C ↦ y with
    y_F = −H_FF⁻¹H_FC y_C (the point of the cone above y_C that minimises yᵀHy); None when H_FF
    is not positive definite."""
    n = A.shape[0]
    F = np.setdiff1d(np.arange(n), C)
    H = U * B - A
    S = H[np.ix_(C, C)]
    solve_F = None
    if F.size:
        try:
            cf = sla.cho_factor(H[np.ix_(F, F)], check_finite=False)
        except (sla.LinAlgError, ValueError):
            return None
        HFC = H[np.ix_(F, C)]
        S = S - HFC.T @ sla.cho_solve(cf, HFC, check_finite=False)
        solve_F = (cf, HFC)
    S = (S + S.T) * 0.5
    if not np.all(np.isfinite(S)):
        return None

    def lift(yc):
        y = np.zeros(n)
        y[C] = yc
        if solve_F is not None:
            cf, HFC = solve_F
            y[F] = -sla.cho_solve(cf, HFC @ yc, check_finite=False)
        return y
    return S, lift


def prove_copositive(P: Pencil, U: float, *, deadline: Deadline | float | None = None,
                     max_depth: int = MAX_DEPTH, max_parts: int = MAX_PARTS,
                     cuts: np.ndarray | None = None, repair: bool = False) -> Copositivity:
    """Prove that no λ exceeds U (module docstring): U·B_s − A_s copositive on the cone of the
    pencil P, by DNN certificates on cone parts cut where the relaxation fails.

    Parameters
    ----------
    P : Pencil
        The problem's pencil (meicp._bounds.pencil), B_s proven positive definite.
    U : float
        The bound to prove, in the pencil's units (those of λ).
    deadline : Deadline or float, optional
        Seconds or a shared clock; SCS gets what is left, and no part starts after it.
    max_depth, max_parts : int
        At most this many cuts on one part, and parts visited in all.
    cuts : ndarray, optional
        (|C|, k): prove copositivity only on the part {y_C >= 0, cutsᵀy_C >= 0} of the cone (the
        cuts a caller has already made, meicp._zero_set); the columns are taken exactly as given.
    repair : bool
        A part whose SCS certificate falls short (t ≤ 0) has its N repaired first (W, D kept:
        :func:`repaired_nonnegative`) before it is cut.

    Returns
    -------
    Copositivity
        ``proven`` only when every part's certificate passed the rounding-safe Cholesky proof.
    """
    clock = Deadline.of(deadline)
    t0 = time.perf_counter()
    C = np.asarray(P.comp_idx)
    out = Copositivity(False, float(U))
    if C.size == 0 or P.n > DENSE_MAX or not np.isfinite(U):
        out.reason = "no cone dofs" if C.size == 0 else f"n = {P.n} > {DENSE_MAX} (dense proofs)"
        return out
    if clock.limited:        # the Schur complement's factorisation and the first eigensolve
        need = (cholesky_seconds(P.n - C.size, P.n - C.size, False)[0]
                + dense_eigh_seconds(C.size)[0]) * clock.speed
        if not clock.fits_seconds(need):
            out.reason = f"not started: needs about {need:.2g} s at n = {P.n} (the time limit)"
            return out
    A, B = dense(P.A), dense(P.B)
    found = schur_complement(A, B, C, U)
    if found is None:
        out.reason = "U·B − A is not positive definite on the free dofs (U below the held face)"
        return out
    S, lift = found
    scale = float(np.max(np.abs(np.diagonal(S)))) or 1.0
    search = _Search(P, U, S / scale, scale, lift, clock, max_depth, max_parts, out)
    search.repair = repair
    try:
        if cuts is None:
            leaves = search.part(np.zeros((C.size, 0)), _symmetries(search.S))
        else:       # the mirror symmetries would have to map the caller's cuts to themselves
            leaves = search.part(np.asarray(cuts, dtype=np.float64).reshape(C.size, -1), [])
    except OutOfTime as exc:       # a part's proof does not fit: nothing proven
        leaves, out.reason = None, str(exc)
    if leaves is not None:
        out.proven = True
        out.reason = ""
        out.parts = len(leaves)
        out.depth = max(L.shape[1] for L, *_ in leaves)
    out.seconds = time.perf_counter() - t0
    log.debug("copositivity: %s (%.2f s)", out.describe(), out.seconds)
    return out


class _Search:
    """The partition of the cone, depth first: :meth:`part` proves one part or cuts it in two."""

    def __init__(self, P, U, S, scale, lift, clock, max_depth, max_parts, out):
        self.P, self.U, self.S, self.scale, self.lift = P, U, S, scale, lift
        self.clock, self.max_depth, self.max_parts, self.out = clock, max_depth, max_parts, out
        self.repair = False

    def stop(self, reason: str) -> None:
        self.out.reason = self.out.reason or reason

    def part(self, L: np.ndarray, symmetries: list) -> list | None:
        """The proven leaves (L, N, W, D) covering the part {y_C >= 0, Lᵀy_C >= 0}, or None.
        ``symmetries``: the involutions p of S that map every cut of L to itself; a cut that
        one of them maps to its negative is proven on one side only, the other side's
        certificates are the mirror images (proven again, by Cholesky)."""
        out = self.out
        if self.clock.expired():
            self.stop("the time limit stopped it")
            return None
        if out.solves >= self.max_parts:
            self.stop(f"{self.max_parts} SDP solves")
            return None
        cert = _certificate(self.S, L, self.clock, out)
        if cert is None:
            self.stop("SCS returned no certificate")
            return None
        N, W, D, t, X = cert
        if t <= 0 and self.repair:
            found = repaired_nonnegative(self.S, N, W, D, L, self.clock)
            if found is not None:
                N, t = found
        leaf = (L, N * self.scale, W * self.scale, D * self.scale)
        if t > 0 and _proves(self.P, self.U, *leaf[1:], L, self.clock):
            out.margins.append(t)
            return [leaf]
        point = _point_above(self.S, L, X)
        if point is not None:
            out.point = self.P.to_problem(self.lift(point))
            self.stop("a point of the cone with yᵀ(U·B − A)y < 0: U is below the maximum")
            return None
        if L.shape[1] >= self.max_depth:
            self.stop(f"a cone part still not proven after {self.max_depth} cuts")
            return None
        a, anti, keep = _symmetric_cut(_cut(X), symmetries)
        plus = self.part(np.column_stack([L, a]), keep)
        if plus is None:
            return None
        for p in anti:        # the other side as the mirror image of this one
            mirrored = [(Lp[p], N_[np.ix_(p, p)], W_[p], D_) for Lp, N_, W_, D_ in plus]
            if all(_proves(self.P, self.U, N_, W_, D_, Lp, self.clock)
                   for Lp, N_, W_, D_ in mirrored):
                log.debug("copositivity: %d parts proven as mirror images", len(mirrored))
                return plus + mirrored
        minus = self.part(np.column_stack([L, -a]), keep)
        return None if minus is None else plus + minus


def _symmetries(S: np.ndarray, tol: float = 1e-10) -> list[np.ndarray]:
    """Involutive permutations p ≠ id with S[p][:, p] = S to ``tol``·max|S| (the mirror
    symmetries of a symmetric scene): found by matching each index to one with the same diagonal
    entry and row norm, consistently with the indices already matched."""
    m = S.shape[0]
    if m < 2:
        return []
    size = float(np.abs(S).max()) or 1.0
    eq = tol * size
    diag, norms = np.diagonal(S), np.linalg.norm(S, axis=1)
    same = (np.abs(diag[:, None] - diag[None, :]) <= eq) \
        & (np.abs(norms[:, None] - norms[None, :]) <= eq * m)
    order = np.argsort(-np.abs(diag - diag.mean()), kind="stable")
    first = order[0]
    found = []
    for j0 in np.flatnonzero(same[first]):
        if j0 == first:
            continue
        p = np.full(m, -1)
        p[first], p[j0] = j0, first
        done = [first, j0]
        ok = True
        for i in order[1:]:
            if p[i] >= 0:
                continue
            cands = np.flatnonzero(same[i] & (p < 0))
            fits = [j for j in cands
                    if np.all(np.abs(S[j, p[done]] - S[i, done]) <= eq)]
            if not fits:
                ok = False
                break
            j = fits[0]
            p[i], p[j] = j, i
            done += [i, j] if j != i else [i]
        if ok and np.all(p[p] == np.arange(m)) and np.abs(S[np.ix_(p, p)] - S).max() <= eq:
            found.append(p)
    return found


def _symmetric_cut(a: np.ndarray, symmetries: list, tol: float = 0.05):
    """(a, anti, keep): the cut made exactly antisymmetric under the involutions that nearly
    map it to −a (a ← (a − a[p])/2) and exactly symmetric under those that nearly keep it
    (a ← (a + a[p])/2), within ``tol`` of its norm; ``anti`` and ``keep`` the involutions for
    which that then holds exactly (a cut that no symmetry maps is returned as it is)."""
    anti, keep = [], []
    size = float(np.linalg.norm(a))
    for p in symmetries:
        if np.linalg.norm(a[p] + a) <= tol * size:
            a = (a - a[p]) * 0.5
            anti.append(p)
        elif np.linalg.norm(a[p] - a) <= tol * size:
            a = (a + a[p]) * 0.5
            keep.append(p)
    anti = [p for p in anti if np.array_equal(a[p], -a)]
    keep = [p for p in keep if np.array_equal(a[p], a)]
    return a, anti, keep


# -- one part: min ⟨S, X⟩ s.t. tr X = 1, X ⪰ 0, X ≥ 0, X·L ≥ 0, Lᵀ·X·L ≥ 0 --------------------
# SCS solves it in X (the relaxation's maximiser): 825 iterations to 1e-5 on a cut part of
# layer-in-matrix near its threshold, where the same SDP posed in (N, W, D, t) took 13,850.
# Its dual is the certificate: N, W, D the multipliers of the sign rows, t = −(that of tr X = 1).
def _svec_positions(m: int):
    """Row of entry (i, j) in SCS's svec of an m×m matrix (lower triangle by columns)."""
    def pos(i, j):
        i, j = np.maximum(i, j), np.minimum(i, j)
        return j * (2 * m - j + 1) // 2 + (i - j)
    return pos


def _sdp_data(S: np.ndarray, L: np.ndarray):
    m, d = S.shape[0], L.shape[1]
    pos = _svec_positions(m)
    nv = m * (m + 1) // 2
    root2 = math.sqrt(2.0)
    il, jl = np.tril_indices(m, -1)
    # the trace row (zero cone), X_ij >= 0 (i > j), (X·L)_ir >= 0, (LᵀXL)_rs >= 0, X ⪰ 0
    rows = [np.zeros(m, dtype=np.int64), 1 + np.arange(il.size)]
    cols = [pos(np.arange(m), np.arange(m)), pos(il, jl)]
    vals = [np.ones(m), -np.ones(il.size)]
    row = 1 + il.size
    I, J = np.repeat(np.arange(m), m), np.tile(np.arange(m), m)
    weight = np.where(I == J, 1.0, 1.0 / root2)          # X_IJ = weight · svec entry
    for r in range(d):
        rows.append(row + I)
        cols.append(pos(I, J))
        vals.append(-L[J, r] * weight)
        row += m
    for r in range(d):
        for s in range(r, d):
            rows.append(np.full(m * m, row))
            cols.append(pos(I, J))
            vals.append(-L[I, r] * L[J, s] * weight)
            row += 1
    signs = row - 1
    rows.append(row + np.arange(nv))
    cols.append(np.arange(nv))
    vals.append(-np.ones(nv))
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(row + nv, nv))
    A.sum_duplicates()
    b = np.zeros(row + nv)
    b[0] = 1.0
    ii, jj = np.tril_indices(m)
    c = np.zeros(nv)
    c[pos(ii, jj)] = S[ii, jj] * np.where(ii == jj, 1.0, root2)
    return dict(A=A, b=b, c=c), dict(z=1, l=signs, s=[m]), il.size


def _unpack(x, y, S: np.ndarray, L: np.ndarray, pairs: int):
    """(N, W, D, X) from SCS's primal x (X) and dual y (the multipliers): S − G + y₀·I = Z ⪰ 0
    for G = N + W·Lᵀ + L·Wᵀ + L·D·Lᵀ with N_ij = y_ij/√2, W = y_W/2, D_rr = y_rr, D_rs = y_rs/2."""
    m, d = S.shape[0], L.shape[1]
    il, jl = np.tril_indices(m, -1)
    N = np.zeros((m, m))
    N[il, jl] = np.maximum(y[1:1 + pairs], 0.0) / math.sqrt(2.0)
    N = N + N.T
    k = 1 + pairs
    W = np.maximum(y[k:k + m * d], 0.0).reshape(d, m).T * 0.5
    k += m * d
    D = np.zeros((d, d))
    for r in range(d):
        for s in range(r, d):
            D[r, s] = D[s, r] = max(float(y[k]), 0.0) * (1.0 if r == s else 0.5)
            k += 1
    pos = _svec_positions(m)
    ii, jj = np.tril_indices(m)
    X = np.zeros((m, m))
    X[ii, jj] = x[pos(ii, jj)] * np.where(ii == jj, 1.0, 1.0 / math.sqrt(2.0))
    X = X + X.T - np.diag(np.diagonal(X))
    return N, W, D, X


def multiplier(N: np.ndarray, W: np.ndarray, D: np.ndarray, L: np.ndarray):
    """(G, bound): G = N + W·Lᵀ + L·Wᵀ + L·D·Lᵀ computed symmetric in floating point, and an
    entrywise bound on |G − G_exact| (G_exact the same expression in exact arithmetic on the
    given N, W, D, L): γ_{2d+6}·(N + |W||L|ᵀ + |L||W|ᵀ + |L|D|L|ᵀ), d the number of cuts."""
    d = L.shape[1]
    if d == 0:
        return N, np.zeros_like(N)
    WL = W @ L.T
    LDL = L @ (D @ L.T)
    G = N + (WL + WL.T) + (LDL + LDL.T) * 0.5
    absL = np.abs(L)
    WLa = W @ absL.T
    T = N + WLa + WLa.T + absL @ (D @ absL.T)
    return G, gamma(2 * d + 6) * T * SUM_SLACK


def _certificate(S: np.ndarray, L: np.ndarray, clock: Deadline, out: Copositivity):
    """(N, W, D, t, X) for one part: SCS at the tolerances of TOLERANCES (t = λ_min(S − G),
    measured), or None when SCS fails."""
    import scs
    data, cone, pairs = _sdp_data(S, L)
    solver = None
    best = None
    for eps in TOLERANCES:
        left = clock.seconds_left()
        limit = {} if left is None else dict(time_limit_secs=max(left, 1e-2))
        try:
            if solver is None:
                solver = scs.SCS(data, cone, eps_abs=eps, eps_rel=eps, max_iters=100_000,
                                 verbose=False, **limit)
            else:
                solver.update(eps_abs=eps, eps_rel=eps, **limit)
            sol = solver.solve(warm_start=True)
        except Exception as exc:  # noqa: BLE001  (a solver failure only means no certificate)
            log.debug("copositivity: SCS failed (%s)", exc)
            return best
        out.solves += 1
        log.debug("copositivity: part with %d cuts, SCS to %g: %s, %d iterations, %.2f s",
                  L.shape[1], eps, sol["info"]["status"], sol["info"]["iter"],
                  sol["info"]["solve_time"] / 1e3)
        x, y = np.asarray(sol["x"]), np.asarray(sol["y"])
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            return best
        N, W, D, X = _unpack(x, y, S, L, pairs)
        G, _ = multiplier(N, W, D, L)
        t = float(sla.eigvalsh(S - G, subset_by_index=[0, 0], check_finite=False)[0])
        best = (N, W, D, t, X)
        log.debug("copositivity: t = %.3g, pobj %.3g dobj %.3g", t, sol["info"]["pobj"],
                  sol["info"]["dobj"])
        # SCS's t is off by about eps·‖S‖_F (its dual residual): a part further below zero is
        # cut rather than solved more accurately
        if t > 0 or t < -eps * np.linalg.norm(S) or clock.expired():
            break
    return best


#: the repair of a part's N (:func:`repaired_nonnegative`): at most REPAIR_STEPS eigensolves, the
#: margin asked relative to max|S|, and the stall rule of meicp._dnn.repaired (REPAIR_WINDOW,
#: REPAIR_STALL, imported from there)
REPAIR_STEPS = 150
REPAIR_MARGIN = 1e-7


def repaired_nonnegative(S: np.ndarray, N: np.ndarray, W, D, L: np.ndarray,
                         clock: Deadline | None = None):
    """(N', t) with N' ≥ 0 and t = λ_min(S − G') > 0 for G' = N' + W·Lᵀ + L·Wᵀ + L·D·Lᵀ (W, D
    kept from SCS), found from N by alternating projections between {N ≥ 0} and {N : S − G ⪰
    margin} (one eigendecomposition a step); None when the negative part stalls, the steps run
    out or a step does not fit ``clock``. Only a candidate: the proof follows (:func:`_proves`)."""
    G0, _ = multiplier(np.zeros_like(N), W, D, L)
    M = S - G0
    M = (M + M.T) * 0.5
    margin = REPAIR_MARGIN * float(np.abs(S).max())
    step_seconds = 2.0 * dense_eigh_seconds(S.shape[0])[0]
    negative: list[float] = []
    for step in range(REPAIR_STEPS):
        if clock is not None and clock.limited and not clock.fits_seconds(
                step_seconds * clock.speed):
            return None
        values, vectors = np.linalg.eigh(M - N)
        if values[0] >= 0.5 * margin:
            return N, float(values[0])
        negative.append(-float(values[0]))
        if step >= REPAIR_WINDOW and negative[-1] > REPAIR_STALL * negative[-1 - REPAIR_WINDOW]:
            return None
        N = np.maximum(M - (vectors * np.maximum(values, margin)) @ vectors.T, 0.0)
        N = (N + N.T) * 0.5
    return None


def _proves(P: Pencil, U: float, N, W, D, L: np.ndarray, clock: Deadline | None = None) -> bool:
    """The rounding-safe proof of U·B_s − A_s − G ⪰ 0 on the whole space, G = N + W·Lᵀ + L·Wᵀ +
    L·D·Lᵀ on C×C: the computed G with the bound on its rounding added to the shift."""
    G, error = multiplier(N, W, D, L)
    return proves_psd(P, U, G, kind="copositive", N_error=error.sum(axis=1) * SUM_SLACK,
                      deadline=clock)


def _point_above(S: np.ndarray, L: np.ndarray, X: np.ndarray):
    """A point y_C >= 0 of the part with y_CᵀSy_C < 0, read off a nearly rank-one maximiser X."""
    w, V = np.linalg.eigh((X + X.T) * 0.5)
    if not (w[-1] > 0 and w[-1] >= RANK_ONE * max(float(w.sum()), 1e-300)):
        return None
    v = V[:, -1] * (1.0 if V[:, -1].sum() >= 0 else -1.0)
    y = np.maximum(v, 0.0)
    if not np.any(y) or np.any(L.T @ y < 0):
        return None
    return y if float(y @ S @ y) < 0 else None


def _cut(X: np.ndarray) -> np.ndarray:
    """The cut of a part whose relaxation failed: the second eigenvector of its maximiser X."""
    _, V = np.linalg.eigh((X + X.T) * 0.5)
    a = V[:, -2] if V.shape[1] > 1 else V[:, -1]
    return a / np.linalg.norm(a)
