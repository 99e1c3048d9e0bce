"""Branching on the zero set: a bound for the largest λ where the DNN relaxation is not tight.

    U, info = zero_set_bound(problem, P, lam, x, target, U_root, ranking, deadline)

Where the DNN relaxation lies above the largest λ (RANDEICP_-10_10_200: λ + 0.045 at every SCS
accuracy, formulations/largest.md §4), its value on a face x_Z = 0 drops to λ once enough of the
indices Z outside the support of the best solution (λ, x) are zeroed. The cone is split along
the indices i₁, i₂, … of Z (formulations/largest.md §4b): every solution (μ, v) with μ > U either
has v_{i₁} = … = v_{i_k} = 0, and lies on the face, or a first j with v_{i_j} > 0. Then w_{i_j} = 0
and, B's row i_j being diagonal and positive, (H·v)_{i_j} = (U − μ)·B_{i_j i_j}·v_{i_j} < 0 with
H = U·B − A, while vᵀHv = (U − μ)·vᵀBv < 0. So no solution above U starts there once H is proven
copositive on the part {y on the face of i₁ … i_{j−1}: y ≥ 0, −(H·y)_{i_j} ≥ 0}:
meicp._copositive.prove_copositive with that one cut (and more of its own when it needs them). The
face gets the DNN bound (meicp._dnn.dnn_bound, its multiplier made complementary to the solution:
tight there, it proves λ). The bound is the largest over the parts and the face, a part or face
not proven keeping the bound of the smallest face around it that is; every bound goes through
the rounding-safe proofs of meicp._bounds, nothing SCS computes is trusted.

The indices are zeroed in the order of the DNN maximiser's diagonal (its mass off the support),
re-ranked from each face's relaxation; the face is tried after FIRST, then twice as many indices.
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np
import scipy.sparse as sp

from . import _copositive as copositive
from . import _dnn as dnn
from ._bounds import Pencil, face_pencil
from ._deadline import Deadline, OutOfTime
from ._linalg import dense
from ._problem import MEiCP
from ._proofs import UNDERFLOW, UNIT_ROUNDOFF

log = logging.getLogger("meicp")

#: the face is tried after this many indices zeroed, then after twice as many each time
#: (RANDEICP_-10_10_200: the face of its first 2 is tight, certified by SCS to 1e-7 and the
#: repair; that of the first 1 lies 0.0046 above λ)
FIRST = 2
#: a part's proof (prove_copositive) may add this many cuts of its own and make this many SDP
#: solves; when it fails the part is split on a further index, at most MAX_SPLITS times over
#: (RANDEICP_-10_10_200: one part of eight took 14 solves, 190 s, and still failed at depth 3)
PART_CUTS = 1
PART_SOLVES = 6
MAX_SPLITS = 3
#: an entry of the solution counts as zero below this share of its largest
ZERO = 1e-12


def applies(problem: MEiCP) -> bool:
    """Whether the branching can run: A and B exactly symmetric (w = λBx − Ax then has the
    symmetric parts' rows, which the cut is made of) and at least two cone dofs."""
    def exact(M) -> bool:
        return bool((M != M.T).nnz == 0) if sp.issparse(M) else bool(np.array_equal(M, M.T))
    return bool(problem.comp_idx.size >= 2 and problem.is_symmetric and exact(problem.A)
                and exact(problem.B))


def can_branch(P: Pencil, x: np.ndarray) -> bool:
    """Whether some index of the solution's zero set can be branched on (:func:`branchable`)."""
    y = P.to_pencil(x)
    usable = branchable(P)
    return bool(np.any(y[usable] <= ZERO * np.abs(y).max()))


def branchable(P: Pencil) -> np.ndarray:
    """The cone indices i whose row of B is diagonal and whose row of A vanishes on the free
    dofs: there x_i > 0 implies the cut (U·B − A)_i·x < 0 on x_C alone."""
    A, B = dense(P.A), dense(P.B)
    C = P.comp_idx
    F = np.setdiff1d(np.arange(P.n), C)
    zero = C
    off = B[zero].copy()
    off[np.arange(zero.size), zero] = 0.0
    ok = ~np.any(off != 0, axis=1)
    if F.size:
        ok &= ~np.any(A[np.ix_(zero, F)] != 0, axis=1)
    return zero[ok]


def cut(A: np.ndarray, B: np.ndarray, U: float, i: int, keep: np.ndarray) -> np.ndarray:
    """a on the face ``keep`` with aᵀy ≥ −(U·B − A)_i·y exactly for every y ≥ 0 of the face
    (B's row i diagonal): −(U·B − A)_i is exact off the diagonal (−B_ij·U = 0), its diagonal
    entry is rounded, so that entry is raised by a bound on its rounding (y_i ≥ 0); scaled by a
    power of two (exact) to unit size for SCS."""
    a = A[i, keep].astype(np.float64)
    at = int(np.searchsorted(keep, i))
    a[at] = (A[i, i] - U * B[i, i]) + 4 * UNIT_ROUNDOFF * (abs(A[i, i]) + abs(U * B[i, i])) \
        + UNDERFLOW
    size = float(np.abs(a).max())
    return np.ldexp(a, -math.frexp(size)[1]) if size > 0 else a


def zero_set_bound(problem: MEiCP, P: Pencil, lam: float, x: np.ndarray, target: float,
                   U_root: float, ranking: np.ndarray | None,
                   deadline: Deadline) -> tuple[float, dict]:
    """A proven bound on every λ by branching on the zero set of the solution (λ, x).

    Parameters
    ----------
    problem : MEiCP
        Symmetric (:func:`applies`).
    P : Pencil
        Its pencil (meicp._bounds.pencil).
    lam, x : float, ndarray
        The best solution (problem coordinates).
    target : float
        The gap that certifies λ (meicp._bounds.certify_gap); the parts are proven at
        U = λ + target/2.
    U_root : float
        The bound proven on the whole cone so far (what a part not proven keeps).
    ranking : ndarray or None
        Weights in pencil coordinates (the DNN maximiser's diagonal): the heaviest zero
        indices are branched on first; None: the smallest w_i first.
    deadline : Deadline
        No part or face starts after it; the bound is then the one proven so far.

    Returns
    -------
    (float, dict)
        The bound (at most U_root) and what was done: ``zeroed``, ``parts``, ``parts_proven``,
        ``solves``, ``faces`` (indices zeroed, bound), ``seconds``, ``complete``.
    """
    t0 = time.perf_counter()
    search = _Branching(P, lam, x, target, U_root, ranking, deadline)
    try:
        search.run()
    except OutOfTime as exc:
        log.info("largest: zero-set branching stopped: %s", exc)
    U_out = min(search.bound(), U_root)
    info = dict(zeroed=len(search.zeroed), parts=len(search.parts),
                parts_proven=sum(part.proven for part in search.parts), solves=search.solves,
                faces=search.faces[1:], complete=U_out <= lam + target,
                seconds=time.perf_counter() - t0)
    return U_out, info


class _Part:
    """The solutions above U with y_Z = 0 and y_k > 0 for k in K (meicp._zero_set's parts):
    ``proven`` once H = U·B − A is proven copositive on that face and its cuts; ``base``: the
    face of zeroed[:base] contains it (its bound stands when the part is not proven)."""

    def __init__(self, Z: list[int], K: list[int], base: int, splits: int = 0):
        self.Z, self.K, self.base, self.splits = Z, K, base, splits
        self.proven = False


class _Branching:
    """The faces of the indices zeroed in turn, their parts, and the parts split again when
    their own proof fails (on a further index j: y_j = 0, or y_j > 0 with its cut)."""

    def __init__(self, P: Pencil, lam: float, x: np.ndarray, target: float, U_root: float,
                 ranking: np.ndarray | None, deadline: Deadline) -> None:
        self.P, self.lam, self.target, self.deadline = P, lam, target, deadline
        self.A, self.B = dense(P.A), dense(P.B)
        self.y = P.to_pencil(x)
        self.U = lam + 0.5 * target
        if ranking is None:
            ranking = -(lam * (self.B @ self.y) - self.A @ self.y)
        usable = branchable(P)
        usable = usable[np.argsort(-ranking[usable], kind="stable")]
        zero = self.y[usable] <= ZERO * np.abs(self.y).max()
        self.order = [int(i) for i in usable[zero]]     # the zero set of the solution
        self.support = [int(i) for i in usable[~zero]]  # parts are split on these too
        self.zeroed: list[int] = []
        self.parts: list[_Part] = []
        self.faces: list[tuple[int, float]] = [(0, U_root)]    # (indices zeroed, proven bound)
        self.solves = 0

    def around(self, k: int) -> float:
        """The best bound proven on a face containing the face of zeroed[:k]."""
        return min(b for size, b in self.faces if size <= k)

    def bound(self) -> float:
        leaves = [self.around(len(self.zeroed))]
        leaves += [self.U if part.proven else self.around(part.base) for part in self.parts]
        return max(leaves)

    def run(self) -> None:
        if not self.order or not np.isfinite(self.faces[0][1]):
            return
        size = min(FIRST, len(self.order))
        while not self.deadline.expired():
            # the parts, each index zeroed on the face of those before it, exist (not proven)
            # from the moment the index is zeroed: a face's bound alone covers only the face
            self.zeroed, rest = self.order[:size], self.order[size:]
            self.parts = [_Part(self.zeroed[:j], [i], j) for j, i in enumerate(self.zeroed)]
            if self.face() <= self.lam + self.target or not rest:
                break
            size = min(2 * size, len(self.order))
        queue = list(self.parts)
        while queue and not self.deadline.expired():
            part = queue.pop(0)
            if self.prove(part) or part.splits >= MAX_SPLITS or self.deadline.expired():
                continue
            further = self.zeroed[part.base + 1:] + self.order[len(self.zeroed):] + self.support
            j = next((i for i in further if i not in part.Z and i not in part.K), None)
            if j is None:
                continue
            children = [_Part(part.Z + [j], part.K, part.base, part.splits + 1),
                        _Part(part.Z, part.K + [j], part.base, part.splits + 1)]
            self.parts.remove(part)
            self.parts += children
            queue = children + queue
            log.info("largest: zero-set part split on index %d", j)

    def face(self) -> float:
        """The DNN bound of the face of every index zeroed (complementary to the solution);
        re-ranks the indices not zeroed by the face relaxation's maximiser."""
        zero = np.asarray(self.zeroed, dtype=np.int64)
        F = face_pencil(self.P, zero)
        keep = np.setdiff1d(np.arange(self.P.n), zero)
        Uf, info = dnn.dnn_bound(F, self.lam, F.to_problem(self.y[keep]), target=self.target,
                                 deadline=self.deadline, give_up=True)
        self.faces.append((len(self.zeroed), Uf))
        log.info("largest: zero-set face of %d indices: DNN %.12g (%s)", len(self.zeroed), Uf,
                 info.get("dnn"))
        weights = info.get("maximiser_diagonal")
        if weights is not None:
            full = np.full(self.P.n, -np.inf)
            full[keep] = weights
            head, tail = self.order[:len(self.zeroed)], self.order[len(self.zeroed):]
            self.order = head + sorted(tail, key=lambda j: -full[j])
        return Uf

    def prove(self, part: _Part) -> bool:
        """H copositive on the part (prove_copositive with its cuts, a few of its own)."""
        n, C = self.P.n, self.P.comp_idx
        Z = list(part.Z)
        while True:
            keep = np.setdiff1d(np.arange(n), Z)
            cuts = [cut(self.A, self.B, self.U, k, keep) for k in part.K]
            # a cut with no positive entry: y ≥ 0 and aᵀy ≥ 0 force y_j = 0 where a_j < 0
            local_C = np.searchsorted(keep, np.setdiff1d(C, Z))
            forced = {int(keep[j]) for a in cuts if np.all(a[local_C] <= 0)
                      for j in local_C[a[local_C] < 0]}
            if not forced:
                break
            if forced & set(part.K) or C.size == n and set(C) <= set(Z) | forced:
                part.proven = True          # no solution there: y_k > 0 is required, or y = 0
                log.info("largest: zero-set part (%d zeroed, cut at %s): empty", len(part.Z),
                         part.K)
                return True
            Z += sorted(forced)
        F = face_pencil(self.P, np.asarray(Z, dtype=np.int64))
        L = np.column_stack([a[F.comp_idx] for a in cuts])
        result = copositive.prove_copositive(F, self.U, deadline=self.deadline,
                                             max_depth=L.shape[1] + PART_CUTS,
                                             max_parts=PART_SOLVES, cuts=L, repair=True)
        self.solves += result.solves
        part.proven = result.proven
        log.info("largest: zero-set part (%d zeroed, cut at %s): %s", len(part.Z), part.K,
                 result.describe())
        return result.proven


def describe(U: float, info: dict) -> str:
    """The note largest() reports."""
    faces = ", ".join(f"{k} zeroed: {b:.12g}" for k, b in info["faces"]) or "none tried"
    return (f"zero-set branching {U:.12g} ({info['zeroed']} indices zeroed, face DNN {faces}; "
            f"{info['parts_proven']} of {info['parts']} parts proven in {info['solves']} SDP "
            f"solves, {info.get('seconds', 0.0):.1f} s)")
