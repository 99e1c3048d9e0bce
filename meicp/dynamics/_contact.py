r"""The contact step of the time integration: one convex QP over the contact cone per step.

(The scheme that makes each step this QP is in meicp/dynamics/_integrator.py.)

The complementarity problem of each step, as a convex QP
--------------------------------------------------------
With y = θ r̄ (inertial) or y = r̄ (viscous), each step is the linear complementarity problem

    S z₊ − b = E_Cᵀ y,     0 ≤ z₊,C ⟂ y ≥ 0,

which is exactly the KKT system of

    minimise ½ zᵀ S z − bᵀ z   subject to  z_C ≥ 0,

y being the multiplier of the bound. S is symmetric (K, M, C are), so the QP is convex, and
strictly convex with a unique minimiser, exactly when S is positive definite: always for a stable
K; for an unstable K (pre-stress) when the step is small enough: θ·s·dt < 1 for the fastest
contact-free growth rate s (s² the largest eigenvalue of (−K, M) without damping; s the largest
eigenvalue of (−K, C) in the viscous regime; damping in the visco-elastic regime relaxes it).
``simulate`` checks this once and says how to fix it. Non-penetration (z_C ≥ 0) and non-tensile
reactions (y ≥ 0) are the QP's feasibility and dual feasibility, so they hold at every step.

Solving it. The QP is set up once in Clarabel (meicp._clarabel_qp, shared with the QP
iteration: CSC upper triangle of S, the bound as −E_C z + s = 0, s ≥ 0) and each step only
changes the linear term (``solver.update(q=...)``, presolve off; formulations/conventions.md §5).
The QP is positively homogeneous in b, so b is scaled to unit size before Clarabel sees it (its
absolute tolerances would otherwise swamp a 1e-6 perturbation). Clarabel's interior-point answer
(accurate to about 1e-10) gives the active set; a direct solve of S_JJ z_J = b_J on the inactive
dofs J (a sparse LU cached per active set) then gives the exact minimiser, accepted only if the KKT
conditions hold (z_C ≥ 0 on J, y ≥ 0 on the active set; sufficient for a convex QP); where they fail
(a dof with z and y both tiny), primal-dual active-set corrections (release held dofs with y < 0,
hold free ones with z < 0) fix the guess. Each step first runs those corrections from the last
step's active set, which is usually right or one correction away, and calls Clarabel only when a few
rounds do not reach the KKT conditions. Without contact dofs every step is one solve with the LU of
S, which the positive-definiteness check (its inertia) computed. So the trajectory is exact to
round-off, not to an interior-point tolerance; ``reuse_active_set=False`` sends every step to
Clarabel first (a check: same answer).

"""
from __future__ import annotations

from collections import OrderedDict

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._clarabel_qp import ACCEPTED, BoundQP
from .._errors import SolverError
from ..factorize import Factor, factorize

#: relative tolerance of the KKT check that accepts a direct active-set solve
KKT_TOL = 1e-10
#: Clarabel's tolerances: its interior-point answer only guesses the active set
QP_TOL = 1e-10
#: active-set corrections tried after a Clarabel solve before its answer is kept as it is
ACTIVE_SET_ROUNDS = 6
#: LU factors kept (one per active set met recently)
FACTOR_CACHE = 8


class ContactQP:
    """The contact step's QP, min ½zᵀSz − bᵀz subject to z_C ≥ 0, for one S and many b.

    Set up once per run of :func:`simulate` (its step matrix S); each :meth:`solve` takes the
    step's linear term b. The module docstring says why the step is this QP and how it is
    solved: the active-set iteration from the last step's active set first, Clarabel only when
    that fails, and the exact minimiser from a direct solve on the inactive dofs either way.

    Parameters
    ----------
    S : ndarray or sparse matrix
        The n × n step matrix, symmetric positive definite (not checked here: :func:`simulate`
        checks it through its inertia).
    contact : array_like of int
        The index set C of the bound z_C ≥ 0; the other dofs are free.
    reuse_active_set : bool, optional
        Start each solve from the last one's active set (default). False sends every solve to
        Clarabel first (a check: the same answer).
    lu : Factor, optional
        A factorisation of S itself (``meicp.factorize.factorize(S)``), reused for the face on
        which no dof is held.

    Attributes
    ----------
    S : scipy.sparse.csc_matrix
        The step matrix.
    n : int
        Its size.
    contact : ndarray of int
        C.
    active : ndarray of bool
        The last active set over C (True: the dof is held on its obstacle, z_i = 0); the next
        solve starts from it, so a caller may set it to a better first guess.

    Examples
    --------
    >>> import numpy as np
    >>> from meicp.dynamics import ContactQP
    >>> qp = ContactQP(np.array([[2.0, 0.0], [0.0, 1.0]]), contact=[1])
    >>> z, y, used_clarabel = qp.solve([1.0, -1.0])     # dof 1 pushed into its bound
    >>> z, y
    (array([0.5, 0. ]), array([1.]))
    """

    def __init__(self, S: np.ndarray | sp.spmatrix, contact: ArrayLike,
                 reuse_active_set: bool = True, lu: Factor | None = None):
        self.S = sp.csc_matrix(S)
        self.n = self.S.shape[0]
        self.contact = np.asarray(contact, dtype=np.int64)
        self.reuse = reuse_active_set
        self.scale = float(abs(self.S).sum(axis=1).max())          # ‖S‖∞, relates y to z
        self.diag = self.S.diagonal()[self.contact]                 # y_i ≈ S_ii·z_i per dof
        self.active = np.zeros(self.contact.size, dtype=bool)      # last active set (on C)
        self._factors: OrderedDict[bytes, tuple] = OrderedDict()
        if lu is not None:                                          # S itself: no dof held
            self._factors[self.active.tobytes()] = (np.arange(self.n), lu)
        self._clarabel: BoundQP | None = None

    def _factor(self, active):
        key = active.tobytes()
        if key in self._factors:
            self._factors.move_to_end(key)
            return self._factors[key]
        keep = np.ones(self.n, dtype=bool)
        keep[self.contact[active]] = False
        J = np.flatnonzero(keep)
        lu = factorize(self.S[J][:, J], "spd") if J.size else None
        self._factors[key] = (J, lu)
        if len(self._factors) > FACTOR_CACHE:
            self._factors.popitem(last=False)
        return J, lu

    def _on_face(self, b, active):
        """Solve on the face of ``active`` (z_C = 0 there): (z, y, kkt) with kkt True when the
        KKT conditions hold, that is, when ``active`` is the right active set."""
        J, lu = self._factor(active)
        z = np.zeros(self.n)
        if lu is not None:
            z[J] = lu.solve(b[J])
        y = (self.S @ z - b)[self.contact]
        zc = z[self.contact]
        tol_z = KKT_TOL * np.abs(z).max(initial=0.0)
        tol_y = KKT_TOL * max(np.abs(b).max(), self.scale * np.abs(z).max(initial=0.0))
        kkt = not (np.any(zc[~active] < -tol_z) or np.any(y[active] < -tol_y))
        if kkt:  # within tolerance: put the last rounding errors on the cone (0 <= z_C, 0 <= y)
            z[self.contact[~active]] = np.maximum(zc[~active], 0.0)
            y = np.where(active, np.maximum(y, 0.0), 0.0)
        return z, y, kkt

    def _clarabel_solver(self) -> BoundQP:
        if self._clarabel is None:
            self._clarabel = BoundQP(self.n, self.contact, tol=QP_TOL, needed_by="the contact step")
            self._clarabel.build(sp.triu(self.S, format="csc"), np.zeros(self.n))
        return self._clarabel

    def _qp(self, b):
        qp = self._clarabel_solver()
        size = np.abs(b).max()
        qp.update(q=-b / size)                     # homogeneous: solve at unit scale
        status, z, y, _ = qp.solve()
        if status not in ACCEPTED:
            raise SolverError(f"Clarabel did not solve the contact QP of a step: status {status}. "
                              "The QP is strictly convex, so this is numerical: try a smaller dt.")
        return z * size, y * size

    def _active_set(self, b, active):
        """Primal-dual active-set iteration from the guess ``active``: solve on the face, then
        release held dofs with y < 0 and hold free ones with z < 0, until the KKT conditions
        hold (returns (z, y)) or ACTIVE_SET_ROUNDS faces were tried (returns None)."""
        tol = KKT_TOL * np.abs(b).max()
        for _ in range(ACTIVE_SET_ROUNDS):
            z, y, kkt = self._on_face(b, active)
            if kkt:
                self.active = active
                return z, y
            active = np.where(active, y >= -tol, z[self.contact] < 0)
        return None

    def solve(self, b: ArrayLike) -> tuple[np.ndarray, np.ndarray, bool]:
        """The minimiser z and the bound's multiplier y for the linear term b.

        Parameters
        ----------
        b : array_like
            The linear term, length n.

        Returns
        -------
        z : ndarray
            The minimiser, length n: S z − b = E_Cᵀ y and 0 ≤ z_C ⟂ y ≥ 0, to round-off when a
            direct solve on a face passes the KKT check (relative 1e-10); else (degenerate
            cases) Clarabel's answer, projected on the cone.
        y : ndarray
            The multiplier of z_C ≥ 0 (the contact reaction), length |C|.
        used_clarabel : bool
            Whether Clarabel was called (False: the active-set iteration settled it).

        Raises
        ------
        SolverError
            Clarabel did not solve the QP (numerical: the QP is strictly convex).
        """
        b = np.asarray(b, dtype=np.float64)
        if self.contact.size == 0:
            return self._on_face(b, self.active)[0], np.zeros(0), False
        if not np.any(b):
            self.active[:] = True
            return np.zeros(self.n), np.zeros(self.contact.size), False
        if self.reuse:  # the last step's active set is usually right, or a few corrections away
            hit = self._active_set(b, self.active)
            if hit is not None:
                return hit[0], hit[1], False
        zq, yq = self._qp(b)
        # Clarabel's answer is interior (both z_C and y a little > 0): call a dof held where y is
        # the larger in the units of its diagonal, and make that exact by the active-set iteration
        hit = self._active_set(b, yq > zq[self.contact] * self.diag)
        if hit is not None:
            return hit[0], hit[1], True
        # degenerate or ill-conditioned: keep the interior point answer, projected on the cone
        zq[self.contact] = np.maximum(zq[self.contact], 0.0)
        self.active = yq > zq[self.contact] * self.diag
        return zq, np.maximum(yq, 0.0), True
