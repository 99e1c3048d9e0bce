"""The canonical problem MEiCP(A, B, free), its quadratic form and the one residual that
judges them (formulations/conventions.md §2).

    w = λ·B·x − A·x,   w_F = 0,   x_C ≥ 0,   w_C ≥ 0,   x_Cᵀ w_C = 0,   x ≠ 0.

Every method's pair becomes a Solution (meicp/_solution.py) made by :func:`judge`, which
recomputes the residual from (λ, x) alone: a back-end's own report never decides ``success``.

Over 400 lines: the problem and its judge are one contract. The residual is computed in the
units the problem fixes when it is made (``scale_exponent``, ``scaled_norms``: validation and
judgment share them, so that nothing overflows), and a QuadraticMEiCP is judged on its own
linearization; apart, either half would reach into the other's internals. The public classes
carry their numpydoc sections.
"""
from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ._errors import InputError
from ._inputs import (
    as_matrix,
    exponent,
    free_mask,
    is_symmetric_to,
    ldexp_safe,
    max_abs,
    scaled_norm1,
)
from ._linalg import is_spd
from ._solution import Solution, Stats, final_status

#: A and B whose largest entries differ by more than 2^MAX_SCALE_GAP are refused: eigenvalues of
#: order ‖A‖/‖B‖ would not be representable (2^1000 ≈ 1e301).
MAX_SCALE_GAP = 1000
#: solve() hands a method A·2^−e, B·2^−e (exact; the same λ and x) when |e| exceeds this: the
#: methods' own arithmetic is not overflow-safe the way the residual is
RESCALE_EXPONENT = 256


class MEiCP:
    """The mixed eigenvalue complementarity problem MEiCP(A, B, free).

    Find λ and x ≠ 0 with w = λBx − Ax, w_F = 0, 0 ≤ x_C ⟂ w_C ≥ 0 (formulations/conventions.md
    §1). F = ∅ is the classical EiCP; C = ∅ the generalized eigenproblem Ax = λBx. Validation
    happens here, before any back-end sees the data.

    Parameters
    ----------
    A, B : array_like or sparse matrix
        Real n×n matrices, dense or scipy.sparse, finite.
    free : array_like of int or bool, optional
        The index set F (indices or a boolean mask); C is every other index. Default: empty.
    name : str, optional
        A label for messages and benchmark rows.
    quadratic : QuadraticMEiCP, optional
        A hint: the quadratic problem this one is the 2n linearization of (``solve`` hands that
        form to the methods that take it natively).
    near_null_space : ndarray, optional
        A hint: low-energy vectors of −A as columns (a point model's rigid-body modes on its
        kept dofs), on which an AMG preconditioner is built for large stiffness-like pencils.
        Hints change the solvers' speed, never the answer.

    Raises
    ------
    InputError
        A or B not real, square, finite or of one shape; an index of ``free`` out of range;
        A = B = 0; or A and B so far apart in scale that no eigenvalue could be judged.

    Examples
    --------
    >>> import numpy as np, meicp
    >>> p = meicp.MEiCP(np.array([[2.0, 1.0], [1.0, 2.0]]), np.eye(2))
    >>> round(meicp.solve(p).lam, 12)
    3.0
    """

    def __init__(self, A: Any, B: Any, free: Any = None, name: str | None = None, *,
                 quadratic: QuadraticMEiCP | None = None,
                 near_null_space: np.ndarray | None = None):
        self.A = as_matrix(A, "A")
        self.B = as_matrix(B, "B")
        if self.A.shape != self.B.shape:
            raise InputError(f"A and B must have the same shape, got {self.A.shape} and "
                             f"{self.B.shape}.")
        self.n = self.A.shape[0]
        self.free = free_mask(free, self.n)
        self.free_idx = np.flatnonzero(self.free)
        self.comp_idx = np.flatnonzero(~self.free)
        self.name = name or f"MEiCP(n={self.n}, |F|={self.free_idx.size})"
        top_a, top_b = max_abs(self.A), max_abs(self.B)
        if top_a == 0.0 and top_b == 0.0:
            raise InputError("A and B are both zero: every x on the cone solves w = λBx − Ax = 0 "
                             "for every λ, so there is nothing to find; check how they were built.")
        if top_a > 0.0 and top_b > 0.0 and abs(exponent(top_a) - exponent(top_b)) > MAX_SCALE_GAP:
            raise InputError(
                f"A and B differ in scale by about 2^{abs(exponent(top_a) - exponent(top_b))} "
                f"(largest entries {top_a:.1e} and {top_b:.1e}): eigenvalues of order ‖A‖/‖B‖ "
                "would leave the float range, so no solution could be judged; rescale the "
                "unknowns or the units of one of them.")
        #: the residual works in units of 2^scale_exponent ≈ the largest |entry| of A and B, so
        #: that no product or norm leaves the float range (formulations/conventions.md §2)
        self.scale_exponent = exponent(max(top_a, top_b))
        #: the QuadraticMEiCP this is the 2n linearization of, or None (a hint: the class
        #: docstring)
        self.quadratic = quadratic
        #: low-energy vectors of −A as columns, or None (a hint: the class docstring)
        self.near_null_space = near_null_space

    def __repr__(self) -> str:
        kind = "sparse" if self.is_sparse else "dense"
        return (f"MEiCP(n={self.n}, |F|={self.free_idx.size}, |C|={self.comp_idx.size}, {kind}, "
                f"symmetric={self.is_symmetric}, name={self.name!r})")

    @property
    def is_sparse(self) -> bool:
        """Whether A or B is a scipy.sparse matrix (then methods keep to sparse work)."""
        return sp.issparse(self.A) or sp.issparse(self.B)

    @cached_property
    def scaled_norms(self) -> tuple[float, float]:
        """(‖A‖₁, ‖B‖₁)·2^−scale_exponent: finite and at most n, whatever the entries' size."""
        return (scaled_norm1(self.A, self.scale_exponent),
                scaled_norm1(self.B, self.scale_exponent))

    @cached_property
    def norm_A(self) -> float:
        """‖A‖₁ (inf only if it exceeds the float range; the residual uses ``scaled_norms``)."""
        return ldexp_safe(self.scaled_norms[0], self.scale_exponent)

    @cached_property
    def norm_B(self) -> float:
        """‖B‖₁ (inf only if it exceeds the float range; the residual uses ``scaled_norms``)."""
        return ldexp_safe(self.scaled_norms[1], self.scale_exponent)

    @cached_property
    def is_symmetric(self) -> bool:
        """A and B both symmetric (to 1e-12 relative)."""
        return is_symmetric_to(self.A, self.norm_A) and is_symmetric_to(self.B, self.norm_B)

    @cached_property
    def B_is_spd(self) -> bool:
        """B symmetric (to 1e-12 relative) and positive definite (a Cholesky factor exists)."""
        return is_symmetric_to(self.B, self.norm_B) and is_spd(self.B)

    def require_symmetric_spd(self, method: str) -> None:
        """Raise InputError unless A, B are symmetric and B is positive definite.

        What to use instead is added by :meth:`meicp.registry.Method.require`.

        Parameters
        ----------
        method : str
            The name of the method that needs it, for the message.

        Raises
        ------
        InputError
            A or B is not symmetric, or B is not positive definite.
        """
        if not self.is_symmetric:
            which = "A" if not is_symmetric_to(self.A, self.norm_A) else "B"
            raise InputError(
                f"method {method!r} needs symmetric A and B, but {which} is not symmetric")
        if not self.B_is_spd:
            raise InputError(
                f"method {method!r} needs B symmetric positive definite, and B is not (check "
                "the model: enough fixed dofs, positive masses)")

    def rescaled(self) -> "MEiCP":
        """The same problem in units of 2^scale_exponent when that exponent is extreme.

        A and B are divided by 2^e, e = ``scale_exponent``, when |e| > RESCALE_EXPONENT: exact,
        with the same solutions (λ, x), and safe for methods whose arithmetic would overflow.

        Returns
        -------
        MEiCP
            The rescaled problem (with the same free set and hints), or this problem itself
            when |e| <= RESCALE_EXPONENT.
        """
        e = self.scale_exponent
        if abs(e) <= RESCALE_EXPONENT:
            return self

        def scale(M):
            if sp.issparse(M):
                M = M.copy()
                M.data = np.ldexp(M.data, -e)
                return M
            return np.ldexp(M, -e)
        return MEiCP(scale(self.A), scale(self.B), self.free, name=f"{self.name} (·2^{-e})",
                     quadratic=self.quadratic, near_null_space=self.near_null_space)

    def w(self, lam: float, x: np.ndarray) -> np.ndarray:
        """The complementary vector w = λBx − Ax, formed as it is (no scaling).

        Parameters
        ----------
        lam : float
            The eigenvalue λ.
        x : ndarray
            A vector of length n.

        Returns
        -------
        ndarray
            w, length n (it may overflow for extreme scales: :func:`residual` does not).
        """
        return lam * (self.B @ x) - self.A @ x

    def project(self, x: ArrayLike) -> np.ndarray:
        """x projected on the cone {x_C >= 0} (a copy).

        Parameters
        ----------
        x : array_like
            A vector of length n.

        Returns
        -------
        ndarray
            A float64 copy of x with its negative complementarity entries set to zero.
        """
        y = np.array(x, dtype=np.float64)
        y[self.comp_idx] = np.maximum(y[self.comp_idx], 0.0)
        return y

    def rayleigh(self, x: np.ndarray) -> float:
        """The Rayleigh quotient xᵀAx / xᵀBx of x.

        Parameters
        ----------
        x : ndarray
            A vector of length n.

        Returns
        -------
        float
            xᵀAx / xᵀBx, or −inf when xᵀBx <= 0.
        """
        q = float(x @ (self.B @ x))
        return float(x @ (self.A @ x)) / q if q > 0 else -np.inf

    def start_on_cone(self, x0: ArrayLike | None,
                      v: np.ndarray | None) -> tuple[np.ndarray | None, str]:
        """The start of a method on the cone, from a given x0 or else from ±v.

        x0 projected on the cone when that is nonzero; else the better (larger Rayleigh
        quotient) of ±v projected.

        Parameters
        ----------
        x0 : array_like or None
            The caller's start (length n), or None.
        v : ndarray or None
            A fallback direction, typically the top eigenvector of (A, B), or None.

        Returns
        -------
        x : ndarray or None
            The start on the cone; None when x0, v and −v all project to zero (or are None).
        origin : str
            Where it came from: "x0", "projected top eigenvector", or "" with x = None.
        """
        if x0 is not None:
            x = self.project(x0)
            if np.any(x):
                return x, "x0"
        cands = [c for c in (self.project(v),
                             self.project(-v)) if np.any(c)] if v is not None else []
        if not cands:
            return None, ""
        return max(cands, key=self.rayleigh), "projected top eigenvector"

    def face(self, support: ArrayLike) -> tuple[np.ndarray | sp.spmatrix,
                                                 np.ndarray | sp.spmatrix, np.ndarray]:
        """The principal submatrices of A and B on the face J = F ∪ support.

        Parameters
        ----------
        support : array_like of int
            Indices of complementarity dofs (a subset of C) that may be nonzero.

        Returns
        -------
        A_JJ, B_JJ : ndarray or sparse matrix
            The rows and columns J of A and B (sparse where A, B are).
        J : ndarray of int
            The sorted indices F ∪ support.
        """
        J = np.union1d(self.free_idx, np.asarray(support, dtype=np.int64))
        if sp.issparse(self.A):
            AJ = self.A[J][:, J]
        else:
            AJ = self.A[np.ix_(J, J)]
        if sp.issparse(self.B):
            BJ = self.B[J][:, J]
        else:
            BJ = self.B[np.ix_(J, J)]
        return AJ, BJ, J


class QuadraticMEiCP:
    """The quadratic (visco-elastic) problem (λ²M + λC + K)v = w, w_F = 0, 0 ≤ v_C ⟂ w_C ≥ 0.

    It is judged on its 2n linearization of formulations/conventions.md §1, z = (v, λv):
    Ã = [[−K, 0], [0, I]], B̃ = [[C, M], [I, 0]], complementarity on v_C only. A method that takes
    the quadratic form natively (trait ``quadratic`` in the registry) gets this object; every
    other method gets ``linearized()``. Solutions carry z (length 2n); ``v = z[:n]``.

    Parameters
    ----------
    M, C, K : array_like or sparse matrix
        The mass, damping (viscosity) and stiffness matrices, n×n.
    free : array_like of int or bool, optional
        The free set F, as for MEiCP; complementarity on the rest (``comp_idx``).
    name : str, optional
        A label for messages.
    linear_name : str, optional
        The label of its 2n linearization (default: ``name`` + " (2n linearization)").

    Raises
    ------
    InputError
        M, C, K not real, square, finite or of one shape.
    """

    def __init__(self, M: Any, C: Any, K: Any, free: Any = None, name: str | None = None,
                 linear_name: str | None = None):
        self.M = as_matrix(M, "M")
        self.C = as_matrix(C, "C (damping/viscosity)")
        self.K = as_matrix(K, "K")
        if not (self.M.shape == self.C.shape == self.K.shape):
            raise InputError(f"M, C and K must have the same shape, got {self.M.shape}, "
                             f"{self.C.shape} and {self.K.shape}.")
        self.n = self.M.shape[0]
        self.free = free_mask(free, self.n)
        self.free_idx = np.flatnonzero(self.free)
        self.comp_idx = np.flatnonzero(~self.free)
        self.name = name or f"QuadraticMEiCP(n={self.n}, |F|={self.free_idx.size})"
        #: the name of its 2n linearization
        self.linear_name = linear_name or f"{self.name} (2n linearization)"

    def __repr__(self) -> str:
        return (f"QuadraticMEiCP(n={self.n}, |F|={self.free_idx.size}, |C|={self.comp_idx.size}, "
                f"name={self.name!r})")

    @cached_property
    def linear(self) -> MEiCP:
        """The 2n linearization MEiCP(Ã, B̃, F ∪ {n, …, 2n−1}), built once (``linearized()``)."""
        n = self.n
        if any(sp.issparse(M) for M in (self.M, self.C, self.K)):
            eye = sp.identity(n, format="csr")
            A2 = sp.block_array([[-sp.csr_matrix(self.K), None], [None, eye]], format="csr")
            B2 = sp.block_array([[sp.csr_matrix(self.C), sp.csr_matrix(self.M)], [eye, None]],
                                format="csr")
        else:
            Z, eye = np.zeros((n, n)), np.eye(n)
            A2 = np.block([[-self.K, Z], [Z, eye]])
            B2 = np.block([[self.C, self.M], [eye, Z]])
        free2 = np.concatenate([self.free, np.ones(n, dtype=bool)])
        return MEiCP(A2, B2, free2, name=self.linear_name, quadratic=self)

    def linearized(self) -> MEiCP:
        """The 2n MEiCP(Ã, B̃, F ∪ {n, …, 2n−1}) of formulations/conventions.md §1.

        Returns
        -------
        MEiCP
            The linearization in z = (v, λv), complementarity on v_C only; its ``quadratic``
            hint points back to this problem. Built once and cached.
        """
        return self.linear

    def symmetric_reduction(self, shift: float = 0.0) -> tuple[sp.csr_array, sp.csr_array]:
        """The symmetric 2n reduction (G, D) in z = (v, v/λ), shifted by μ (λ_G = λ + μ).

        For a problem with M, −K symmetric positive definite and C symmetric:
        G = [[μM − C, −K], [−K, −μK]], D = [[M, 0], [0, −K]]. Its first block row is
        (λ²M + λC + K)v/λ = w/λ, the second −K(v − λ·v/λ) = 0: with the second block free its
        solutions with λ > 0 are the quadratic's (ipopt's predictor, μ = 0); with M = I, μ > 0,
        all complementary, the peer's RANDQEICP.

        Parameters
        ----------
        shift : float, optional
            The shift μ (default 0).

        Returns
        -------
        G, D : scipy.sparse.csr_array
            The symmetric 2n×2n pencil.
        """
        M, C, K = (sp.csr_matrix(P) for P in (self.M, self.C, self.K))
        if shift:
            G = sp.block_array([[shift * M - C, -K], [-K, -shift * K]], format="csr")
        else:
            G = sp.block_array([[-C, -K], [-K, None]], format="csr")
        return G, sp.block_array([[M, None], [None, -K]], format="csr")

    def lift(self, lam: float, v: ArrayLike) -> np.ndarray:
        """z = (v, λv) from a displacement vector v (length n); a length-2n z passes through.

        Parameters
        ----------
        lam : float
            The eigenvalue λ.
        v : array_like
            The displacement vector (length n), or z itself (length 2n).

        Returns
        -------
        ndarray
            z, length 2n (float64).

        Raises
        ------
        InputError
            v is of neither length n nor 2n.
        """
        v = np.asarray(v, dtype=np.float64).ravel()
        if v.size == 2 * self.n:
            return v
        if v.size != self.n:
            raise InputError(f"v must have length n = {self.n} (or 2n for z), got {v.size}.")
        return np.concatenate([v, lam * v])


#: Products A·x̂, B·x̂ of a problem whose scale exponent lies within this many binary orders of
#: one are formed as they are and scaled after; beyond it x̂ is scaled first, so that nothing
#: overflows (the few entries of x̂ that then underflow are below 2^(−1074+|e|), negligible).
SAFE_EXPONENT = 900


def unit(x) -> np.ndarray | None:
    """x/‖x‖₂ computed without overflow (x scaled by its largest |entry| first); None when x is
    zero or not finite."""
    x = np.asarray(x, dtype=np.float64)
    top = np.abs(x).max(initial=0.0)
    if not (np.isfinite(top) and top > 0.0):
        return None
    y = x / top
    return y / np.linalg.norm(y)


def residual_formula(w, s, xh, free_idx, comp_idx):
    """max(‖ŵ_F‖∞ / s, ‖min(x̂_C, ŵ_C / s)‖∞): the residual of unit x̂ with ŵ = λBx̂ − Ax̂ and
    s = ‖A‖₁ + |λ|‖B‖₁, all in one unit. ``w`` and ``xh`` may be n-vectors or n×k arrays of k
    candidates (columns), ``s`` a number or k numbers; s = 0 happens only for A = 0, λ = 0, where
    ŵ = 0 exactly. Both parts are dimensionless, so the result does not change when A and B are
    scaled by one c > 0 (formulations/conventions.md §2)."""
    s = np.asarray(s, dtype=np.float64)
    ratio = np.divide(w, s, out=np.zeros_like(w, dtype=np.float64), where=s > 0)
    r_free = np.abs(ratio[free_idx]).max(axis=0, initial=0.0)
    r_comp = np.abs(np.minimum(xh[comp_idx], ratio[comp_idx])).max(axis=0, initial=0.0)
    return np.maximum(r_free, r_comp)


def scaled_w(problem: MEiCP, lam: float, xh: np.ndarray):
    """(ŵ·2^−k, s·2^−k, k) for unit x̂, k chosen from the problem's scale exponent and |λ| so
    that neither overflows: the residual's two ingredients in one safe unit."""
    e = problem.scale_exponent
    p = exponent(max(1.0, abs(lam)))              # λ·2^−p lies in [−1, 1]
    lam_p, one_p = math.ldexp(lam, -p), math.ldexp(1.0, -p)
    if abs(e) <= SAFE_EXPONENT:
        ax, bx = np.ldexp(problem.A @ xh, -e), np.ldexp(problem.B @ xh, -e)
    else:
        y = np.ldexp(xh, -e)
        ax, bx = problem.A @ y, problem.B @ y
    norm_a, norm_b = problem.scaled_norms
    return lam_p * bx - one_p * ax, one_p * norm_a + abs(lam_p) * norm_b, e + p


def residual(problem: MEiCP | QuadraticMEiCP, lam: float, x: Any) -> float:
    """The one accuracy figure (formulations/conventions.md §2), from (λ, x) alone.

        x̂ = x/‖x‖₂,  ŵ = λBx̂ − Ax̂,  s = ‖A‖₁ + |λ|‖B‖₁,
        residual = max(‖ŵ_F‖∞ / s, ‖min(x̂_C, ŵ_C / s)‖∞).

    Unchanged when A, B are scaled by one c > 0 and x by any α > 0; computed in units of a power
    of two so that nothing overflows.

    Parameters
    ----------
    problem : MEiCP or QuadraticMEiCP
        A QuadraticMEiCP is judged on its linearization.
    lam : float
        The eigenvalue.
    x : array_like
        The eigenvector (any scale; for a QuadraticMEiCP v of length n or z = (v, λv) of 2n).

    Returns
    -------
    float
        The residual; inf for x = 0 or non-finite input. A pair is a solution at tol exactly
        when this is at most tol.

    Examples
    --------
    >>> import numpy as np, meicp
    >>> p = meicp.MEiCP(np.array([[2.0, 1.0], [1.0, 2.0]]), np.eye(2))
    >>> meicp.residual(p, 3.0, [1.0, 1.0])
    0.0
    """
    if isinstance(problem, QuadraticMEiCP):
        x = problem.lift(lam, x) if np.isfinite(lam) else np.full(2 * problem.n, np.nan)
        problem = problem.linearized()
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.shape != (problem.n,):
        raise InputError(f"x must have length n = {problem.n}, got {x.shape[0]}.")
    lam = float(lam)
    xh = unit(x)
    if xh is None or not np.isfinite(lam):
        return float("inf")
    w, s, _ = scaled_w(problem, lam, xh)
    return float(residual_formula(w, s, xh, problem.free_idx, problem.comp_idx))


def normalise(problem: MEiCP, x) -> np.ndarray:
    """x/‖x‖₂ with a fixed sign where the problem leaves it free: Σx_C ≥ 0 when x_C ≠ 0; with no
    complementarity dofs at all, the largest |x_i| positive. With C ≠ ∅ but x_C = 0 the sign is
    kept: it decides the sign of w_C, so flipping would break w_C ≥ 0."""
    x = np.asarray(x, dtype=np.float64).ravel()
    xh = unit(x)
    if xh is None:
        return x.copy()
    x = xh
    xc = x[problem.comp_idx]
    if np.any(xc != 0.0):
        if xc.sum() < 0.0:
            x = -x
    elif problem.comp_idx.size == 0 and x[np.argmax(np.abs(x))] < 0.0:
        x = -x
    return x


def judge(problem: MEiCP, lam: float, x, *, tol: float, method: str, nit: int = 0,
          time: float = 0.0, message: str = "", status: str | None = None,
          stats: Stats | None = None, extras: dict | None = None) -> Solution:
    """Make the Solution of (λ, x): normalise x, recompute w and the residual, derive success,
    and from it the status ("solved" exactly when success, else the method's ``status``)."""
    x = normalise(problem, x)
    lam = float(lam)
    res = residual(problem, lam, x)
    if np.isfinite(res):   # ŵ formed in the residual's safe unit, then scaled back
        w_scaled, _, k = scaled_w(problem, lam, x)
        with np.errstate(over="ignore"):
            w = np.ldexp(w_scaled, k)
    else:
        w = np.full(problem.n, np.nan)
    success = bool(res <= tol)
    verdict = f"residual {res:.2e} {'<=' if success else '>'} tol {tol:.0e}"
    message = f"{message}; {verdict}" if message else verdict
    return Solution(lam=lam, x=x, w=w, success=success, residual=res, nit=int(nit),
                    time=float(time), method=method, message=message,
                    status=final_status(success, status), stats=stats or Stats(),
                    extras=dict(extras or {}))
