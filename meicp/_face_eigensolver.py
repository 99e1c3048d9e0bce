"""Eigenpairs of the faces of one large symmetric pencil from a start vector (the face solve of
meicp._polish from FACE_KRYLOV_MIN unknowns): one factorisation pattern for every face, and
Rayleigh–Ritz on the shift-invert Krylov space of the iterate. Its factorisations keep a time
limit like every other (meicp._operators).
"""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import factorize as backends
from ._deadline import Deadline
from .factorize import SingularMatrix, factorize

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

    def _factorize(self, keep, sigma: float, deadline: Deadline | None = None) -> None:
        """Factor N = σB − A on the face (pinned dofs: +c on the diagonal). With σ above the
        face's spectrum N is positive definite: PARDISO then takes its Cholesky mode (solves
        1.7× faster than its LDLᵀ at 10⁶ unknowns) and falls back to LDLᵀ when it refuses.
        With ``deadline``, in the slack of the promise (a polish: the grace of meicp._deadline)
        and only when the predicted factorisation fits (OutOfTime otherwise)."""
        P = self._pattern
        values = sigma * self._b - self._a
        pinned = ~keep
        values[pinned[self._row] | pinned[P.indices]] = 0.0
        values[self._diag & pinned[self._row]] = max(self.norm_A, abs(sigma) * self.norm_B)
        N = sp.csr_matrix((values, P.indices, P.indptr), shape=(self.n, self.n))
        label = "polish face: factorisation of σB − A"
        if self.factor is not None:
            try:
                self.factor.refactorize_within(N, deadline, label, grace=True)
                self.factorizations += 1
                return
            except SingularMatrix:
                if self.factor.kind == "symmetric":
                    raise
        proves = backends.get(backends.choose(self.n)).proves_definiteness
        kind = "spd" if self.factor is None and proves else "symmetric"
        try:
            self.factor = factorize(N, kind, deadline=deadline, label=label, grace=True)
        except SingularMatrix:         # not positive definite: σ is inside the spectrum
            if kind == "symmetric":
                raise
            self.factor = factorize(N, "symmetric", deadline=deadline, label=label, grace=True)
        self.factorizations += 1

    def pairs(self, keep, x0, sigma: float, *, tol: float = 1e-15, max_dim: int = 30,
              k: int = 3, deadline: Deadline | None = None):
        """Up to k eigenpairs (λ, unit x) of the face, the one x0 approximates best first, from
        Rayleigh–Ritz on span{x0, Tx0, T²x0, ...}, T = (A_JJ − σB_JJ)⁻¹B_JJ. x vanish off
        ``keep``. Stops when the first pair's ‖A_JJx − λB_JJx‖∞ / (‖A‖₁ + |λ|‖B‖₁) <= tol (or
        when the space has ``max_dim`` vectors: the pairs are then the best found). With
        ``deadline``: OutOfTime when the factorisation cannot fit (the promise's slack)."""
        keep = np.ones(self.n, dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
        scale = self.norm_A / max(self.norm_B, 1e-300)
        for attempt in range(4):
            try:
                self._factorize(keep, sigma, deadline)
                break
            except SingularMatrix:    # σ exactly an eigenvalue
                sigma += 1e-10 * 10 ** attempt * max(abs(sigma), scale)
        else:
            return []
        V = np.empty((self.n, max_dim), order="F")   # the basis only: A and B products are redone
        H = np.zeros((max_dim, max_dim))
        v = np.where(keep, np.asarray(x0, dtype=np.float64), 0.0)
        m = 0
        end = None if deadline is None or not deadline.limited else deadline.hard_at
        while m < max_dim:
            if end is not None and m and time.perf_counter() >= end:
                break                                # the promise: the pairs found so far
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
