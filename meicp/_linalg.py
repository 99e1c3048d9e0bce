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
iterate, which picks the eigenpair the iterate approximates.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import factorize as backends
from ._amg import lowest_eigpair
from ._errors import SolverError
from .factorize import SingularMatrix, factorize

#: Pencils up to this size are solved densely (LAPACK); larger sparse ones by shift-invert.
DENSE_MAX = 800
#: At most this many eigenvalues above a shift are computed to pick the largest.
MAX_ABOVE = 24
#: Sparse pencils this small still go to shift-invert when this sparse (density nnz/n²).
SPARSE_MIN, SPARSE_DENSITY = 150, 0.05


def sparse_path(A, B) -> bool:
    """Shift-invert (sparse LU) rather than dense LAPACK: large sparse pencils, and small ones that
    are very sparse (a factorisation of a 1 %-dense 800×800 matrix is ~10× cheaper than eigh)."""
    if not (sp.issparse(A) and sp.issparse(B)):
        return False
    n = A.shape[0]
    return n > DENSE_MAX or (n > SPARSE_MIN and max(A.nnz, B.nnz) < SPARSE_DENSITY * n * n)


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


def _shifted_factor(A, B, sigma: float, scale: float):
    """Factor A − σB (symmetric LDLᵀ with its inertia), nudging σ off an exact eigenvalue."""
    for attempt in range(4):
        try:
            return sigma, factorize((A - sigma * B).tocsr(), "symmetric")
        except SingularMatrix:  # exactly singular: σ is an eigenvalue
            sigma += (1e-10 * 10 ** attempt) * max(abs(sigma), scale)
    raise SolverError(f"A − σB stayed singular near σ = {sigma:g}")


def _inverse_operator(B) -> spla.LinearOperator:
    """B⁻¹ for B SPD: a division for a diagonal B (a lumped mass matrix), else a factorisation."""
    n = B.shape[0]
    if sp.issparse(B) and B.nnz == np.count_nonzero(B.diagonal()):
        d = np.asarray(B.diagonal(), dtype=np.float64)
        return spla.LinearOperator((n, n), matvec=lambda v: v.ravel() / d, dtype=np.float64)
    return factorize(B, "spd").operator()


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
                    near_null=None, rtol: float = 1e-10):
    """Largest eigenvalue λ and unit eigenvector of the symmetric pencil (A, B), B SPD.

    Dense LAPACK below DENSE_MAX; above, shift-invert at a σ shown (by inertia) to lie above
    all but a few eigenvalues. With ``near_null`` (the low-energy vectors of −A, e.g. a point
    model's rigid-body modes) and at least AMG_MIN unknowns, AMG-preconditioned LOBPCG on
    (−A, B) to the relative residual ``rtol`` instead, falling back to shift-invert when it does
    not converge: its λ is not certified to be the largest, so callers that need a proof (the QP
    shift) pass no ``near_null``. ``sparse`` forces one path (None: by size). Returns
    (λ, x, EigInfo).
    """
    n = A.shape[0]
    if sparse is None:
        sparse = sparse_path(A, B)
    if not sparse or n < 4:
        lam, vec = sla.eigh(dense(A), dense(B), subset_by_index=[n - 1, n - 1])
        return float(lam[0]), unit(vec[:, 0]), EigInfo("dense eigh")
    A = sp.csr_matrix(A)
    B = sp.csr_matrix(B)
    if near_null is not None and n >= AMG_MIN:
        found = lowest_eigpair(-A, B, near_null, rtol=rtol)
        if found is not None:
            mu, x, info = found
            return -mu, x, EigInfo("AMG-preconditioned LOBPCG",
                                   backend=f"pyamg, {info.iterations} iterations")
    scale = float(abs(A).sum(axis=0).max() / max(abs(B).sum(axis=0).max(), 1e-300))
    sigma = 0.0 if sigma_hint is None else float(sigma_hint)
    factorizations = 0
    theta = delta = None
    for _ in range(12):
        sigma, factor = _shifted_factor(A, B, sigma, scale)
        factorizations += 1
        above = None if factor.inertia is None else factor.inertia[0]
        how = "shift-invert eigsh"
        if above == 0:
            vals, vecs = spla.eigsh(A, k=1, M=B, sigma=sigma, which="LM", OPinv=factor.operator(),
                                       v0=arpack_start(n))
            info = EigInfo(how, sigma, factorizations, factor.backend)
            return float(vals[0]), unit(vecs[:, 0]), info
        if above is not None and above <= MAX_ABOVE and above < n - 1:
            # in shift-invert mode `which` refers to ν = 1/(λ − σ): 'LA' gives the λ above σ
            vals, vecs = spla.eigsh(A, k=above, M=B, sigma=sigma, which="LA",
                                    OPinv=factor.operator(),
                                       v0=arpack_start(n))
            i = int(np.argmax(vals))
            info = EigInfo(how, sigma, factorizations, factor.backend)
            return float(vals[i]), unit(vecs[:, i]), info
        del factor       # release it (gigabytes at 10⁶ unknowns) before the next one
        if theta is None:  # a lower bound on λ_max from plain Lanczos, then step above it
            theta = float(spla.eigsh(A, k=1, M=B, Minv=_inverse_operator(B), which="LA", tol=1e-6,
                                     v0=arpack_start(n), return_eigenvectors=False)[0])
            delta = 1e-6 * scale + 1e-4 * abs(theta)
        else:
            delta *= 10.0
        sigma = theta + delta
    raise SolverError("could not place a shift above the largest eigenvalue")


#: Faces of symmetric pencils at least this large take FaceEigensolver instead of ARPACK's k = 6
#: nearest the iterate's λ: in the dense spectrum of a 10⁶-unknown lattice ARPACK ran for over
#: ten minutes, and the eigenvalue nearest the iterate's λ was not the one it approximated (spg's
#: λ at residual 1e-6 was 7× off there). Below, both found the same exact pair; spg + polish on
#: the lattice with each (seconds, ARPACK / Krylov): n = 2,400: 0.096 / 0.086; 9,800: 0.43 / 0.34;
#: 24,648: 1.35 / 0.99; 99,224: 4.8 / 3.1.
FACE_KRYLOV_MIN = 5_000


class FaceEigensolver:
    """Eigenpairs of the faces of one symmetric pencil (A, B), B SPD, from a start vector.

    A face keeps the dofs in ``keep`` (a boolean mask) and pins the others to zero. Pinned, not
    removed: every face's A − σB has the same sparsity pattern (the pinned rows and columns keep
    their entries as explicit zeros, a nonzero on the diagonal, and B is zero there), so the
    factorisation is analysed once (PARDISO's ordering is most of its cost at 10⁶ unknowns) and
    each further face or shift is a refactorisation. The pinned dofs decouple exactly: on
    vectors that vanish there, the pinned operator is the face's own (A_JJ − σB_JJ)⁻¹B_JJ.

    :meth:`pairs` does Rayleigh–Ritz on the Krylov space of x0 under that operator (Lanczos with
    full reorthogonalisation) and stops when the Ritz pair x0 approximates best (the largest
    B-overlap with x0) has a relative residual below ``tol``. A local maximiser of the Rayleigh
    quotient on the cone is the top eigenvector of its face within the invariant subspace of the
    iterate (its symmetry class, on a symmetric lattice), so with σ above the face's spectrum
    that pair is among the first to converge, in a few solves. Memory: one factorisation and
    ``max_dim`` vectors.
    """

    def __init__(self, A, B):
        A, B = sp.csr_matrix(A), sp.csr_matrix(B)
        A.sort_indices()
        self.n = n = A.shape[0]
        self.A, self.B = A, B
        # one pattern for A − σB (A's, B's and the diagonal), A's and B's values aligned on it
        row = np.repeat(np.arange(n, dtype=np.int32), np.diff(A.indptr))
        diag = A.indices == row
        b_diagonal = B.nnz == np.count_nonzero(B.diagonal())
        # a lumped B, A's diagonal stored: A's pattern
        if b_diagonal and np.count_nonzero(diag) == n:
            self._pattern = A
            self._a = A.data
            self._b = np.zeros(A.nnz)
            self._b[diag] = B.diagonal()
        else:
            d = np.arange(n)
            Ac, Bc = A.tocoo(), B.tocoo()
            rows, cols = np.concatenate([Ac.row, Bc.row, d]), np.concatenate([Ac.col, Bc.col, d])
            a = sp.csr_matrix((np.concatenate([Ac.data, np.zeros(Bc.nnz + n)]), (rows, cols)),
                              shape=(n, n))
            values = np.concatenate([np.zeros(Ac.nnz), Bc.data, np.zeros(n)])
            b = sp.csr_matrix((values, (rows, cols)),
                              shape=(n, n))
            a.sort_indices()
            b.sort_indices()
            self._pattern, self._a, self._b = a, a.data, b.data
            row = np.repeat(np.arange(n, dtype=np.int32), np.diff(a.indptr))
            diag = a.indices == row
        self._row, self._diag = row, diag
        self.norm_A, self.norm_B = spla.norm(A, 1), spla.norm(B, 1)
        self.factor = None
        self.factorizations = 0
        self.solves = 0

    def _factorize(self, keep, sigma: float) -> None:
        """Factor N = σB − A on the face (pinned dofs: +c on the diagonal). With σ above the
        face's spectrum N is positive definite: PARDISO then takes its Cholesky mode (solves
        1.7× faster than its LDLᵀ at 10⁶ unknowns) and falls back to LDLᵀ when it refuses."""
        P = self._pattern
        values = sigma * self._b - self._a
        pinned = ~keep
        values[pinned[self._row] | pinned[P.indices]] = 0.0
        values[self._diag & pinned[self._row]] = max(self.norm_A, abs(sigma) * self.norm_B)
        N = sp.csr_matrix((values, P.indices, P.indptr), shape=(self.n, self.n))
        if self.factor is not None:
            try:
                self.factor.refactorize(N)
                self.factorizations += 1
                return
            except SingularMatrix:
                if self.factor.kind == "symmetric":
                    raise
        proves = backends.get(backends.choose(self.n)).proves_definiteness
        kind = "spd" if self.factor is None and proves else "symmetric"
        try:
            self.factor = factorize(N, kind)
        except SingularMatrix:         # not positive definite: σ is inside the spectrum
            if kind == "symmetric":
                raise
            self.factor = factorize(N, "symmetric")
        self.factorizations += 1

    def pairs(self, keep, x0, sigma: float, *, tol: float = 1e-15, max_dim: int = 30,
              k: int = 3):
        """Up to k eigenpairs (λ, unit x) of the face, the one x0 approximates best first, from
        Rayleigh–Ritz on span{x0, Tx0, T²x0, ...}, T = (A_JJ − σB_JJ)⁻¹B_JJ. x vanish off
        ``keep``. Stops when the first pair's ‖A_JJx − λB_JJx‖∞ / (‖A‖₁ + |λ|‖B‖₁) <= tol (or
        when the space has ``max_dim`` vectors: the pairs are then the best found)."""
        keep = np.ones(self.n, dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
        scale = self.norm_A / max(self.norm_B, 1e-300)
        for attempt in range(4):
            try:
                self._factorize(keep, sigma)
                break
            except SingularMatrix:    # σ exactly an eigenvalue
                sigma += 1e-10 * 10 ** attempt * max(abs(sigma), scale)
        else:
            return []
        V = np.empty((self.n, max_dim), order="F")   # the basis only: A and B products are redone
        H = np.zeros((max_dim, max_dim))
        v = np.where(keep, np.asarray(x0, dtype=np.float64), 0.0)
        m = 0
        while m < max_dim:
            for _ in range(2):                       # B-orthogonalise twice (CGS2), B symmetric
                v -= V[:, :m] @ (V[:, :m].T @ self._on(keep, self.B @ v))
            bv = self._on(keep, self.B @ v)
            q = float(v @ bv)
            if not q > 1e-28 * float(v @ v) * self.norm_B:
                break                                # the space is invariant: nothing new
            v, bv = v / np.sqrt(q), bv / np.sqrt(q)
            V[:, m] = v
            H[m, :m + 1] = H[:m + 1, m] = V[:, :m + 1].T @ self._on(keep, self.A @ v)
            m += 1
            theta, Z = np.linalg.eigh(H[:m, :m])
            first = int(np.argmax(np.abs(Z[0])))    # B-overlap with x0 = first coordinate
            if self._ritz(keep, V[:, :m] @ Z[:, first], theta[first])[1] <= tol or m == max_dim:
                break
            v = self._on(keep, -self.factor.solve(bv))  # T v = (A − σB)⁻¹Bv = −N⁻¹Bv
            self.solves += 1
        if m == 0:
            return []
        theta, Z = np.linalg.eigh(H[:m, :m])
        order = np.argsort(-np.abs(Z[0]))[:k]
        return [(float(theta[i]), self._ritz(keep, V[:, :m] @ Z[:, i], theta[i])[0]) for i in order]

    @staticmethod
    def _on(keep, y):
        """y with the pinned entries zeroed (the face's rows)."""
        y[~keep] = 0.0
        return y

    def _ritz(self, keep, x, theta):
        """(unit x, the face residual ‖A_JJx − θB_JJx‖∞ / (‖A‖₁ + |θ|‖B‖₁)) of a Ritz pair."""
        x = x / np.linalg.norm(x)
        r = self._on(keep, self.A @ x - theta * (self.B @ x))
        return x, float(np.abs(r).max() / (self.norm_A + abs(theta) * self.norm_B))


def eigpairs_near(A, B, sigma: float, *, symmetric: bool = True, k: int = 3):
    """The (up to) k eigenpairs of (A, B) nearest σ, nearest first, as [(λ, unit x), ...].

    Dense LAPACK for small pencils, shift-invert at σ (eigsh, or eigs when nonsymmetric) for large
    sparse ones (very large faces: FaceEigensolver). Real eigenpairs only for nonsymmetric
    pencils."""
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
                if symmetric:  # symmetric LDLᵀ: less fill than eigsh's own (COLAMD) LU
                    inv = factorize((A - shift * B).tocsr(), "symmetric").operator()
                    vals, vecs = spla.eigsh(A, k=kk, M=B, sigma=shift, which="LM", OPinv=inv,
                                            v0=arpack_start(n))
                else:
                    vals, vecs = spla.eigs(A, k=kk, M=B, sigma=shift, which="LM",
                                           v0=arpack_start(n))
                    real = real_eigenvalues(vals)
                    vals, vecs = vals[real].real, vecs[:, real].real
                break
            except RuntimeError:  # σ an eigenvalue: the factorisation is singular
                shift += 1e-10 * 10 ** attempt * max(abs(shift), scale)
        else:
            return []
    order = np.argsort(np.abs(vals - sigma))[:k]
    return [(float(vals[i]), unit(vecs[:, i])) for i in order]
