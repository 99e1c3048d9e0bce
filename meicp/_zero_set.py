"""Branching on the zero set: a bound for the largest λ where the DNN relaxation is not tight.

    U, info = zero_set_bound(problem, P, lam, x, target, U_root, ranking, deadline)

Where the DNN relaxation lies above the largest λ (RANDEICP_-10_10_200: λ + 0.045 at every SCS
accuracy, formulations/largest.md §4), its value on a face x_Z = 0 drops to λ once enough of the
indices Z outside the support of the best solution (λ, x) are zeroed. The cone is split along
the indices i₁, i₂, … of Z (formulations/largest.md §5b): every solution (μ, v) with μ > U either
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

from . import _copositive as copositive
from . import _dnn as dnn
from ._bounds import Pencil, face_pencil
from ._deadline import Deadline, OutOfTime
from ._linalg import dense
from ._problem import MEiCP
from ._proofs import UNDERFLOW, UNIT_ROUNDOFF

log = logging.getLogger("meicp")

#: the face is tried after this many indices zeroed, then after twice as many each time
FIRST = 8
#: cuts of its own a part may add (prove_copositive's depth, the zero-set cut included)
PART_DEPTH = 3
#: an entry of the solution counts as zero below this share of its largest
ZERO = 1e-12


def applies(problem: MEiCP) -> bool:
    """Whether the branching can run: a symmetric problem (w = λBx − Ax then has the symmetric
    parts' rows) with at least two cone dofs."""
    return bool(problem.is_symmetric and problem.comp_idx.size >= 2)


def branchable(P: Pencil, y: np.ndarray) -> np.ndarray:
    """The cone indices i with y_i = 0 (to ZERO) whose row of B is diagonal and whose row of A
    vanishes on the free dofs: there x_i > 0 implies the cut (U·B − A)_i·x < 0 on y_C alone."""
    A, B = dense(P.A), dense(P.B)
    C = P.comp_idx
    F = np.setdiff1d(np.arange(P.n), C)
    zero = C[y[C] <= ZERO * np.abs(y).max()]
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
        The bound (at most U_root) and what was done: ``zeroed``, ``parts_proven``, ``solves``,
        ``faces`` (indices zeroed, bound), ``seconds``, ``complete``.
    """
    t0 = time.perf_counter()
    A, B = dense(P.A), dense(P.B)
    y = P.to_pencil(x)
    U = lam + 0.5 * target
    candidates = branchable(P, y)
    info: dict = dict(zeroed=0, parts_proven=0, solves=0, faces=[], complete=False)
    if candidates.size == 0 or not np.isfinite(U_root):
        info["seconds"] = time.perf_counter() - t0
        return U_root, info
    if ranking is None:
        ranking = -(lam * (B @ y) - A @ y)
    order = list(candidates[np.argsort(-ranking[candidates], kind="stable")])
    zeroed: list[int] = []
    part_bounds: list[float] = []       # part j: on the face of zeroed[:j], the cut at zeroed[j]
    face_bounds = [U_root]              # face_bounds[k]: proven on the face of zeroed[:k]...
    face_sizes = [0]                    # ... for k in face_sizes

    def around(k: int) -> float:
        """The best bound proven on a face containing the face of zeroed[:k]."""
        return min(b for s, b in zip(face_sizes, face_bounds, strict=True) if s <= k)

    def bound() -> float:
        parts = [b if b <= U else around(j) for j, b in enumerate(part_bounds)]
        return max([around(len(zeroed)), *parts]) if zeroed else U_root

    size = min(FIRST, len(order))
    try:
        while not deadline.expired():
            # the parts of the indices newly zeroed, each on the face of those before it
            while len(zeroed) < size and not deadline.expired():
                i = int(order.pop(0))
                keep = np.setdiff1d(np.arange(P.n), zeroed)
                F = face_pencil(P, np.asarray(zeroed, dtype=np.int64))
                a = cut(A, B, U, i, keep)[F.comp_idx]
                result = copositive.prove_copositive(F, U, deadline=deadline,
                                                     max_depth=PART_DEPTH, cuts=a[:, None])
                info["solves"] += result.solves
                part_bounds.append(U if result.proven else math.inf)
                info["parts_proven"] += int(result.proven)
                zeroed.append(i)
                log.info("largest: zero-set part %d (index %d): %s", len(zeroed), i,
                         result.describe())
            info["zeroed"] = len(zeroed)
            if deadline.expired():
                break
            # the face of every index zeroed: its DNN bound, complementary to (λ, y)
            zero = np.asarray(zeroed, dtype=np.int64)
            F = face_pencil(P, zero)
            keep = np.setdiff1d(np.arange(P.n), zero)
            Uf, face = dnn.dnn_bound(F, lam, F.to_problem(y[keep]), target=target,
                                     deadline=deadline, give_up=True)
            face_bounds.append(Uf)
            face_sizes.append(len(zeroed))
            info["faces"].append((len(zeroed), Uf))
            log.info("largest: zero-set face of %d indices: DNN %.12g (%s)", len(zeroed), Uf,
                     face.get("dnn"))
            if bound() <= lam + target or not order:
                break
            weights = face.get("maximiser_diagonal")
            if weights is not None:         # re-ranked by the face's own relaxation
                full = np.full(P.n, -np.inf)
                full[keep] = weights
                order.sort(key=lambda j: -full[j])
            size = min(2 * size, len(zeroed) + len(order))
    except OutOfTime as exc:
        log.info("largest: zero-set branching stopped: %s", exc)
    U_out = min(bound(), U_root)
    info.update(complete=U_out <= lam + target, seconds=time.perf_counter() - t0)
    return U_out, info


def describe(U: float, info: dict) -> str:
    """The note largest() reports."""
    faces = ", ".join(f"{k} zeroed: {b:.12g}" for k, b in info["faces"]) or "none tried"
    return (f"zero-set branching {U:.12g} ({info['zeroed']} indices, {info['parts_proven']} "
            f"parts proven in {info['solves']} SDP solves, faces {faces}, "
            f"{info.get('seconds', 0.0):.1f} s)")
