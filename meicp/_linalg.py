"""Eigen-tools shared by the solvers: definiteness, inertia, extreme and nearest eigenpairs.

Every factorisation goes through meicp.factorize (MKL PARDISO when installed and the problem is
large enough, SciPy's SuperLU otherwise), whose symmetric LDLᵀ gives the inertia of A − σB
(Sylvester): how many eigenvalues of the pencil lie above σ. That count is what lets the fast
path place σ just above the largest eigenvalue, where shift-invert converges in a few steps.
Large stiffness-like pencils whose near-null space is known take AMG-preconditioned LOBPCG for
the largest pair instead (meicp._amg: no factorisation at all), where the caller accepts a pair
not certified by inertia. Faces of very large pencils are solved by :class:`FaceEigensolver`:
one factorisation pattern for every face (dofs outside the face are pinned, not removed), so
that PARDISO's analysis is done once, and Rayleigh–Ritz on the shift-invert Krylov space of the
iterate, which picks the eigenpair the iterate approximates (meicp._face_eigensolver, imported
here). Every function that factorises takes a ``deadline`` (meicp._operators says how).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._amg import lowest_eigpair
from ._deadline import Deadline, OutOfTime, dense_eigh_seconds
from ._errors import SolverError
from ._face_eigensolver import FACE_KRYLOV_MIN, FaceEigensolver  # noqa: F401 (used via _linalg)
from ._inputs import matrix_norm1
from ._operators import general_inverse, guarded, spd_inverse, stoppable
from .factorize import SingularMatrix, factorize

#: Pencils up to this size are solved densely (LAPACK); larger sparse ones by shift-invert.
DENSE_MAX = 800
#: when a shift-invert face pair's relative residual is above this, from a factorisation with
#: perturbed pivots, is computed again with smaller perturbations (PARDISO's 1e-8 left face
#: pairs at 5e-12 where SuperLU's reach 1e-15: formulations/conventions.md, PARDISO)
PAIR_TOL = 1e-13
#: At most this many eigenvalues above a shift are computed to pick the largest.
MAX_ABOVE = 24
#: Sparse pencils above SPARSE_MIN go to shift-invert when this sparse (density nnz/n²). At
#: n = 163–200 dense LAPACK was 1.3–5.6× faster per solve (NEP_lop163, NEP_rdb200, the five
#: RANDQEICP_*_100: their start eigensolve 3.6 ms against 8.8 ms by shift-invert); at n = 400 it
#: was 0.45–2.2× (RANDQEICP_*_200 slower), hence the step at 250 (docs/benchmarks/small.md)
SPARSE_MIN, SPARSE_DENSITY = 250, 0.05


def sparse_path(A, B) -> bool:
    """Shift-invert (sparse LU) rather than dense LAPACK: large sparse pencils, and small ones that
    are very sparse (a factorisation of a 1 %-dense 800×800 matrix is ~10× cheaper than eigh)."""
    if not (sp.issparse(A) and sp.issparse(B)):
        return False
    n = A.shape[0]
    return n > DENSE_MAX or (n > SPARSE_MIN and max(A.nnz, B.nnz) < SPARSE_DENSITY * n * n)


def pair_residuals(A, B, vals, vecs) -> np.ndarray:
    """‖A v − λ B v‖₁ / ((‖A‖₁ + |λ|‖B‖₁)·‖v‖₁) of each eigenpair (λ, v) (columns of vecs)."""
    norm_A, norm_B = matrix_norm1(A), matrix_norm1(B)
    R = A @ vecs - (B @ vecs) * vals
    scale = (norm_A + np.abs(vals) * norm_B) * np.abs(vecs).sum(axis=0)
    return np.abs(R).sum(axis=0) / np.maximum(scale, np.finfo(float).tiny)


def _may_refactor(factor, deadline: Deadline | None) -> bool:
    """Whether a second factorisation like ``factor`` fits in the slack of the promise (the same
    matrix costs what its first prediction said)."""
    seconds = factor.prediction.seconds if factor.prediction is not None else 0.0
    return deadline is None or deadline.fits_seconds(seconds, grace=True)


def real_eigenvalues(vals, radius=None) -> np.ndarray:
    """Mask of the eigenvalues to take as real: finite, with |Im λ| <= 1e-9·max(1, |λ|) or,
    given ``radius`` (each eigenvalue's own error bound, e.g. meicp._enclosure's disc radius),
    |Im λ| <= that bound: a defective or nearly multiple real eigenvalue comes out of LAPACK as a
    pair λ ± iε with ε up to about √u·‖A‖ (3 ± 5e-8i for a 3×3 Jordan block)."""
    vals = np.asarray(vals)
    bound = 1e-9 * np.maximum(1.0, np.abs(vals))
    if radius is not None:
        bound = np.maximum(bound, np.nan_to_num(np.asarray(radius, dtype=np.float64),
                                                nan=0.0, posinf=0.0))
    return np.isfinite(vals) & (np.abs(vals.imag) <= bound)


def dense(M) -> np.ndarray:
    return M.toarray() if sp.issparse(M) else np.asarray(M, dtype=np.float64)


def is_spd(M) -> bool:
    """Symmetric positive definite to working precision (cheap for diagonal matrices)."""
    n = M.shape[0]
    scale = float(abs(M).max()) if sp.issparse(M) else float(np.abs(M).max())
    if scale == 0.0:
        return False
    tiny = n * np.finfo(float).eps * scale
    # a diagonal entry ≤ 0 is eᵢᵀMeᵢ ≤ 0: not positive definite, exactly, and in O(n) (the 2n
    # linearization of a visco-elastic scene has a zero block: ARPACK took 9 s to say so)
    if np.any(M.diagonal() <= 0):
        return False
    if sp.issparse(M):
        M = sp.csr_matrix(M)
        coo = M.tocoo()
        if np.all((coo.row == coo.col) | (coo.data == 0)):  # diagonal: exact, at any spread
            return bool(np.all(M.diagonal() > 0))
        if n > DENSE_MAX:
            try:
                factor = factorize(M, "symmetric")
            except SingularMatrix:  # exactly singular
                return False
            if factor.inertia is not None:
                pos, neg, _ = factor.inertia
                return neg == 0 and pos == n
            lo = spla.eigsh(M, k=1, which="SA", v0=arpack_start(n), return_eigenvectors=False)[0]
            return bool(lo > tiny)
        M = M.toarray()
    try:
        sla.cholesky(M, lower=True)
    except sla.LinAlgError:
        return False
    return bool(sla.eigvalsh(M, subset_by_index=[0, 0])[0] > tiny)


def _shifted_factor(A, B, sigma: float, scale: float, deadline: Deadline | None = None,
                    label: str = "start eigensolve", grace: bool = False):
    """Factor A − σB (symmetric LDLᵀ with its inertia), nudging σ off an exact eigenvalue."""
    for attempt in range(4):
        try:
            return sigma, factorize((A - sigma * B).tocsr(), "symmetric", deadline=deadline,
                                    label=f"{label}: factorisation of A − σB", grace=grace)
        except SingularMatrix:  # exactly singular: σ is an eigenvalue
            sigma += (1e-10 * 10 ** attempt) * max(abs(sigma), scale)
    raise SolverError(f"A − σB stayed singular near σ = {sigma:g}")


@dataclass
class EigInfo:
    how: str
    sigma: float | None = None
    factorizations: int = 0
    backend: str | None = None     # the factorisation's (meicp.factorize), or the AMG's


def arpack_start(n: int) -> np.ndarray:
    """ARPACK's start vector, fixed: its own is random, and on a pencil whose top eigenvalue is
    (nearly) repeated, as on symmetric lattices, the eigenvector returned, and every local
    solution reached from it, changed from run to run."""
    return np.random.default_rng(0).uniform(-1.0, 1.0, n)


def unit(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64).ravel()
    return x / np.linalg.norm(x)


#: Pencils this large with a known near-null space take AMG + LOBPCG for their largest pair when
#: the caller accepts an uncertified one. The `lattice` scene, one extreme eigensolve to residual
#: 1e-10 (meicp bench --suite scaling and repeats of its floors), AMG / PARDISO shift-invert:
#: n = 4,830: 0.27 / 0.030 s; 9,800: 0.064 / 0.061 s; 24,648: 0.15 / 0.25 s; 99,224: 0.96 / 2.5 s.
AMG_MIN = 20_000


def largest_eigpair(A, B, *, sigma_hint: float | None = None, sparse: bool | None = None,
                    near_null=None, rtol: float = 1e-10, deadline: Deadline | None = None,
                    label: str = "start eigensolve"):
    """Largest eigenvalue λ and unit eigenvector of the symmetric pencil (A, B), B SPD: see
    :func:`_largest_eigpair`. Under a time limit a large sparse one runs in a forked worker
    killed at the limit (meicp._operators.stoppable)."""
    kw = dict(sigma_hint=sigma_hint, sparse=sparse, near_null=near_null, rtol=rtol,
              deadline=deadline, label=label)
    n = A.shape[0] if (sparse is not False and sparse_path(A, B)) else 0   # dense: no worker
    return stoppable(lambda: _largest_eigpair(A, B, **kw), deadline, label, n)


def _largest_eigpair(A, B, *, sigma_hint: float | None = None, sparse: bool | None = None,
                     near_null=None, rtol: float = 1e-10, deadline: Deadline | None = None,
                     label: str = "start eigensolve"):
    """Largest eigenvalue λ and unit eigenvector of the symmetric pencil (A, B), B SPD.

    Dense LAPACK below DENSE_MAX; above, shift-invert at a σ shown (by inertia) to lie above
    all but a few eigenvalues. With ``near_null`` (the low-energy vectors of −A, e.g. a point
    model's rigid-body modes) and at least AMG_MIN unknowns, AMG-preconditioned LOBPCG on
    (−A, B) to the relative residual ``rtol`` instead, falling back to shift-invert when it does
    not converge: its λ is not certified to be the largest, so callers that need a proof (the QP
    shift) pass no ``near_null``. ``sparse`` forces one path (None: by size). With ``deadline``
    each factorisation starts only when its predicted cost fits and the iterations stop at the
    time limit (OutOfTime, with ``label`` naming the stage). Returns (λ, x, EigInfo).
    """
    n = A.shape[0]
    if sparse is None:
        sparse = sparse_path(A, B)
    if not sparse or n < 4:
        if deadline is not None and deadline.limited:
            seconds, what = dense_eigh_seconds(n)
            deadline.require_seconds(seconds * deadline.speed, label, n, what)
        lam, vec = sla.eigh(dense(A), dense(B), subset_by_index=[n - 1, n - 1])
        return float(lam[0]), unit(vec[:, 0]), EigInfo("dense eigh")
    A = sp.csr_matrix(A)
    B = sp.csr_matrix(B)
    if near_null is not None and n >= AMG_MIN:
        if deadline is not None and deadline.expired():
            raise OutOfTime(label, 0.0, n, deadline, "the time limit has passed")
        found = lowest_eigpair(-A, B, near_null, rtol=rtol)
        if found is not None:
            mu, x, info = found
            return -mu, x, EigInfo("AMG-preconditioned LOBPCG",
                                   backend=f"pyamg, {info.iterations} iterations")
    scale = float(abs(A).sum(axis=0).max() / max(abs(B).sum(axis=0).max(), 1e-300))
    sigma = 0.0 if sigma_hint is None else float(sigma_hint)
    factorizations = 0
    theta: float | None = None
    delta = 0.0
    for _ in range(12):
        sigma, factor = _shifted_factor(A, B, sigma, scale, deadline, label)
        factorizations += 1
        above = None if factor.inertia is None else factor.inertia[0]
        how = "shift-invert eigsh"
        inverse = guarded(factor.operator(), deadline, label)
        if above == 0:
            vals, vecs = spla.eigsh(A, k=1, M=B, sigma=sigma, which="LM", OPinv=inverse,
                                       v0=arpack_start(n))
            info = EigInfo(how, sigma, factorizations, factor.backend)
            return float(vals[0]), unit(vecs[:, 0]), info
        if above is not None and above <= MAX_ABOVE and above < n - 1:
            # in shift-invert mode `which` refers to ν = 1/(λ − σ): 'LA' gives the λ above σ
            vals, vecs = spla.eigsh(A, k=above, M=B, sigma=sigma, which="LA", OPinv=inverse,
                                    v0=arpack_start(n))
            i = int(np.argmax(vals))
            info = EigInfo(how, sigma, factorizations, factor.backend)
            return float(vals[i]), unit(vecs[:, i]), info
        del factor, inverse   # release it (gigabytes at 10⁶ unknowns) before the next one
        if theta is None:  # a lower bound on λ_max from plain Lanczos, then step above it
            theta = float(spla.eigsh(A, k=1, M=B, Minv=spd_inverse(B, deadline, label),
                                     which="LA", tol=1e-6, v0=arpack_start(n),
                                     return_eigenvectors=False)[0])
            # just above θ: shift-invert converges at (λ₁ − σ)/(λ₂ − σ), and NEP_bfw782b's top
            # eigenvalues agree to 1e-8 (a shift 1e-4 above them took several times the
            # iterations of one 2e-6 above); a σ below λ₁ leaves a few eigenvalues above it,
            # which the branch above takes
            delta = 1e-6 * (scale + abs(theta))
        else:
            delta *= 10.0
        sigma = theta + delta
    raise SolverError("could not place a shift above the largest eigenvalue")


def eigpairs_near(A, B, sigma: float, *, symmetric: bool = True, k: int = 3,
                  deadline: Deadline | None = None):
    """The (up to) k eigenpairs of (A, B) nearest σ, nearest first, as [(λ, unit x), ...].

    Dense LAPACK for small pencils, shift-invert at σ (eigsh, or eigs when nonsymmetric) for large
    sparse ones (very large faces: FaceEigensolver). Real eigenpairs only for nonsymmetric
    pencils. With ``deadline`` a sparse face is factorised only when its prediction fits in the
    promise's slack, and its iterations stop at the promise (OutOfTime: a polish stage)."""
    n = A.shape[0]
    if not sparse_path(A, B) or n <= k + 2:
        Ad, Bd = dense(A), dense(B)
        if symmetric:  # all eigenvalues, then eigenvectors only for the k nearest σ
            allvals = sla.eigvalsh(Ad, Bd)
            near = np.sort(np.argsort(np.abs(allvals - sigma))[:k])
            vals, vecs = sla.eigh(Ad, Bd, subset_by_index=[int(near[0]), int(near[-1])])
        else:
            vals, vecs = sla.eig(Ad, Bd)
            real = real_eigenvalues(vals)
            vals, vecs = vals[real].real, vecs[:, real].real
    else:
        A, B = sp.csc_matrix(A), sp.csc_matrix(B)
        kk = min(k, n - 2)
        scale = float(abs(A).max() / max(abs(B).max(), 1e-300))
        shift = sigma
        for attempt in range(4):
            try:
                label = "polish face: factorisation of A − σB"
                if symmetric:  # symmetric LDLᵀ: less fill than eigsh's own (COLAMD) LU
                    factor = factorize((A - shift * B).tocsr(), "symmetric", deadline=deadline,
                                       label=label, grace=True)
                    inv = guarded(factor.operator(), deadline, label, grace=True)
                    vals, vecs = spla.eigsh(A, k=kk, M=B, sigma=shift, which="LM", OPinv=inv,
                                            v0=arpack_start(n))
                    worst = float(pair_residuals(A, B, vals, vecs).max())
                    if (worst > PAIR_TOL and _may_refactor(factor, deadline)
                            and factor.refactor_less_perturbed()):
                        # less perturbation is not always better: keep the better pairs
                        again = spla.eigsh(A, k=kk, M=B, sigma=shift, which="LM", OPinv=inv,
                                           v0=arpack_start(n))
                        if float(pair_residuals(A, B, *again).max()) < worst:
                            vals, vecs = again
                else:
                    inv = general_inverse((A - shift * B).tocsc(), deadline, label)
                    vals, vecs = spla.eigs(A, k=kk, M=B, sigma=shift, which="LM", OPinv=inv,
                                           v0=arpack_start(n))
                    real = real_eigenvalues(vals)
                    vals, vecs = vals[real].real, vecs[:, real].real
                break
            except (RuntimeError, SingularMatrix):  # σ an eigenvalue: a singular factorisation
                shift += 1e-10 * 10 ** attempt * max(abs(shift), scale)
        else:
            return []
    order = np.argsort(np.abs(vals - sigma))[:k]
    return [(float(vals[i]), unit(vecs[:, i])) for i in order]

