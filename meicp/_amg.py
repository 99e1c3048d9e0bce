"""The lowest eigenpair of a large stiffness-like pencil (K, M) by LOBPCG preconditioned with
algebraic multigrid (pyamg smoothed aggregation), and the rigid-body modes it is built on.

No factorisation: a multigrid hierarchy of K (its set-up is most of the cost at 10⁶ unknowns of the
`lattice` scene: docs/guide/scaling.md) and then per LOBPCG iteration one product with K and M and
one V-cycle. Smoothed aggregation needs K's near-null space, the vectors of low energy that the
coarse levels must represent: for a 2D point model the rigid-body modes (two translations, one
rotation) on the kept dofs. Measured at 10⁵ unknowns, tolerance 1e-9: 23 LOBPCG iterations with the
translations, 16 with the rotation added, 260 with plain constant vectors (what pyamg assumes when
told nothing), which is why the modes are passed in (``MEiCP.near_null_space``, set by
``Scene.problem()``) rather than guessed. The pair is not certified by inertia: a caller that needs
a proven extreme eigenvalue (the QP shift) uses shift-invert with a factorisation.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: LOBPCG iterations at most (it took 16–31 from a random start at 10⁵–10⁶ unknowns)
MAX_ITERATIONS = 200


def rigid_body_modes(points, kept, sign=None) -> np.ndarray:
    """The rigid-body modes of a 2D point model on its kept dofs, as columns: translation in x,
    translation in y and the rotation about the centroid. Dof d is component d % 2 (x, y) of
    point d // 2 (formulations/conventions.md §4); ``sign`` is the sign each kept dof was
    multiplied by (a lid's contact dofs read −u_y)."""
    points = np.asarray(points, dtype=np.float64)
    kept = np.asarray(kept, dtype=np.int64)
    node, comp = kept // 2, kept % 2
    xy = points[node] - points.mean(axis=0)
    modes = np.column_stack([comp == 0, comp == 1, np.where(comp == 0, -xy[:, 1], xy[:, 0])])
    modes = modes.astype(np.float64)
    if sign is not None:
        modes *= np.asarray(sign, dtype=np.float64)[:, None]
    return modes


@dataclass
class AMGInfo:
    iterations: int
    setup_seconds: float
    residual: float


def lowest_eigpair(K, M, near_null, *, rtol: float = 1e-10, x0=None, seed: int = 0):
    """(μ, x, AMGInfo) for the smallest eigenvalue μ of K x = μ M x, x of unit 2-norm, or None
    when LOBPCG does not reach ‖Kx − μMx‖∞ <= rtol·(‖K‖₁ + |μ|‖M‖₁)·‖x‖₂ (K not positive
    definite, say): the caller then factorises. K symmetric with a positive diagonal, M SPD."""
    import pyamg  # a core dependency; imported here because only large problems need it
    K, M = sp.csr_matrix(K), sp.csr_matrix(M)
    n = K.shape[0]
    if np.any(K.diagonal() <= 0):
        return None
    norm_K, norm_M = spla.norm(K, 1), spla.norm(M, 1)
    t = time.perf_counter()
    hierarchy = pyamg.smoothed_aggregation_solver(K, B=np.asarray(near_null, dtype=np.float64),
                                                  symmetry="hermitian", max_coarse=500)
    setup = time.perf_counter() - t
    if x0 is None:
        x = np.random.default_rng(seed).standard_normal(n)
    else:
        x = np.asarray(x0, dtype=np.float64)
    # LOBPCG stops on ‖Kx − μMx‖₂ with xᵀMx = 1 (then ‖x‖₂ >= 1/√max M_ii); the ∞-norm asked
    # for is up to √n times smaller: try √n/3 (asked 1e-10 at 10⁵ and 10⁶ unknowns of the lattice,
    # √n/10 gave 2e-11 and 4e-12), check, and go on from the result more tightly if it fell short
    relax = np.sqrt(n) / 3.0 / np.sqrt(max(float(np.abs(M.diagonal()).max()), 1e-300))
    iterations, res, mu = 0, np.inf, 0.0
    for attempt in range(3):
        tol = rtol * (norm_K + abs(mu) * norm_M) * relax / 30.0 ** attempt
        with warnings.catch_warnings():     # non-convergence is judged below, not warned about
            warnings.simplefilter("ignore", UserWarning)
            vals, vecs, history = spla.lobpcg(K, x.reshape(n, 1), B=M,
                                              M=hierarchy.aspreconditioner(),
                                              tol=tol, maxiter=MAX_ITERATIONS, largest=False,
                                              retResidualNormsHistory=True)
        iterations += len(history)
        mu, x = float(vals[0]), vecs[:, 0] / np.linalg.norm(vecs[:, 0])
        res = float(np.abs(K @ x - mu * (M @ x)).max() / (norm_K + abs(mu) * norm_M))
        if res <= rtol:
            return mu, x, AMGInfo(iterations, setup, res)
        if len(history) >= MAX_ITERATIONS:
            break
    return None
