"""Boundary conditions and the canonical MEiCP of each regime (formulations/conventions.md §3).

Each of the 2n dofs (u₁ₓ, u₁ᵧ, u₂ₓ, …) is fixed (v = 0, eliminated), free (w = 0) or contact
(v ≥ 0, w ≥ 0, vᵀw = 0). Fixed dofs are removed before any matrix reaches a solver;
:meth:`Boundary.expand` puts zeros back.

| regime          | canonical pair                                               | eigenvalue |
|-----------------|--------------------------------------------------------------|------------|
| "elastic"       | A = −K, B = M                                                | μ = λ²     |
| "viscous"       | A = −K, B = viscosity                                        | λ          |
| "visco-elastic" | Ã = [[−K, 0], [0, I]], B̃ = [[C_v, M], [I, 0]], z = (v, λv)  | λ          |
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError
from .._linalg import is_spd
from .._problem import MEiCP, QuadraticMEiCP
from ._regimes import Regime
from ._regimes import regime as regime_of

FIXED, FREE, CONTACT = 0, 1, 2


def dof(point: ArrayLike, axis: str | int) -> np.ndarray:
    """Global dof numbers of points along axis 'x' (0) or 'y' (1).

    Parameters
    ----------
    point : int or array_like of int
        Point numbers.
    axis : {"x", "y", 0, 1}
        The displacement component.

    Returns
    -------
    ndarray of int
        2·point + axis, the shape of ``point``.

    Raises
    ------
    InputError
        Any other axis.
    """
    a = {"x": 0, "y": 1, 0: 0, 1: 1}.get(axis)
    if a is None:
        raise InputError(f"axis must be 'x' or 'y', got {axis!r}.")
    return 2 * np.asarray(point, dtype=np.int64) + a


class Boundary:
    """Roles of the 2n dofs: ``fixed`` and ``contact`` dof numbers; every other dof is free.

    ``contact_sign`` (one ±1 per contact dof, default +1) orients each unilateral constraint:
    sign·u ≥ 0, so a lid above a point is contact dof u_y with sign −1. The reduced unknowns are
    z = D·u_kept with D = diag(sign) (+1 off the contact dofs), which puts every constraint in
    the canonical form z_C ≥ 0: reduced matrices are D·M_kept·D and expand(z) = D·z.

    Parameters
    ----------
    n_points : int
        The number of points n (2n dofs; dof 2i is u_ix, 2i+1 is u_iy).
    fixed : array_like of int, optional
        The fixed dofs (eliminated).
    contact : array_like of int, optional
        The contact dofs, each with a unilateral constraint sign·u ≥ 0.
    contact_sign : array_like, optional
        One ±1 per contact dof (default +1).

    Attributes
    ----------
    n_points : int
        As given.
    fixed, contact : ndarray of int
        The fixed and the contact dofs, sorted, without repeats.
    role : ndarray of int8
        FIXED, FREE or CONTACT per dof, (2n,).
    kept : ndarray of int
        The global dof of each reduced dof, (n_kept,).
    free_reduced : ndarray of bool
        The free dofs among the reduced ones, (n_kept,).
    sign : ndarray
        D on the reduced dofs, (n_kept,): the contact sign, +1 elsewhere.

    Raises
    ------
    InputError
        Dofs out of range or both fixed and contact, a contact_sign that is not ±1 per contact
        dof, every dof fixed.
    """

    def __init__(self, n_points: int, fixed: ArrayLike = (), contact: ArrayLike = (),
                 contact_sign: ArrayLike | None = None):
        self.n_points = int(n_points)
        ndof = 2 * self.n_points
        fixed = np.unique(np.asarray(fixed, dtype=np.int64).ravel())
        contact = np.asarray(contact, dtype=np.int64).ravel()
        sign = (np.ones(contact.size) if contact_sign is None
                else np.asarray(contact_sign, dtype=np.float64).ravel())
        if sign.shape != contact.shape or not np.all(np.abs(sign) == 1):
            raise InputError("contact_sign must hold one +1 or −1 per contact dof.")
        contact, first = np.unique(contact, return_index=True)
        sign = sign[first]
        for name, idx in (("fixed", fixed), ("contact", contact)):
            if idx.size and (idx.min() < 0 or idx.max() >= ndof):
                raise InputError(f"{name} dofs must lie in [0, {ndof - 1}] (dof 2i is u_ix, 2i+1 "
                                 "is u_iy).")
        both = np.intersect1d(fixed, contact)
        if both.size:
            raise InputError(f"dofs {both[:5].tolist()} are both fixed and contact: give each dof "
                             "one role.")
        if fixed.size == ndof:
            raise InputError("every dof is fixed: nothing is left to move; free or contact some "
                             "dofs.")
        self.fixed = fixed
        self.contact = contact
        role = np.full(ndof, FREE, dtype=np.int8)
        role[fixed] = FIXED
        role[contact] = CONTACT
        self.role = role                                         # FIXED, FREE or CONTACT per dof
        self.kept = np.flatnonzero(role != FIXED)                # reduced → global dof
        self.free_reduced = role[self.kept] == FREE              # mask on the reduced dofs
        flip = np.ones(ndof)
        flip[contact] = sign
        self.sign = flip[self.kept]                              # D on the reduced dofs
        self._flipped = bool(np.any(self.sign < 0))

    @property
    def n_dofs(self) -> int:
        """The number of dofs of the model, 2n."""
        return 2 * self.n_points

    @property
    def n_kept(self) -> int:
        """The number of reduced (non-fixed) dofs."""
        return self.kept.size

    def reduce(self, M: sp.spmatrix | sp.sparray | np.ndarray) -> sp.csr_matrix | sp.csr_array:
        """D·M·D restricted to the kept (non-fixed) dofs, CSR.

        Parameters
        ----------
        M : sparse or ndarray
            A 2n × 2n matrix of the model.

        Returns
        -------
        scipy.sparse.csr_matrix or csr_array
            n_kept × n_kept (a csr_array when some contact sign is −1).
        """
        M = sp.csr_matrix(M)[self.kept][:, self.kept].tocsr()
        if self._flipped:
            D = sp.diags_array(self.sign, format="csr")
            M = (D @ M @ D).tocsr()
        return M

    def expand(self, x_reduced: ArrayLike) -> np.ndarray:
        """A reduced vector mapped back to all 2n dofs (zeros at fixed dofs).

        Parameters
        ----------
        x_reduced : array_like
            A vector on the reduced dofs, (n_kept,) (z = D·u_kept).

        Returns
        -------
        ndarray
            u on all dofs, (2n,): D·z at the kept dofs, 0 at the fixed ones.

        Raises
        ------
        InputError
            ``x_reduced`` not of length n_kept.
        """
        x = np.asarray(x_reduced, dtype=np.float64).ravel()
        if x.size != self.n_kept:
            raise InputError(f"a reduced vector has {self.n_kept} entries here, got {x.size}.")
        out = np.zeros(self.n_dofs)
        out[self.kept] = self.sign * x
        return out

    def __repr__(self) -> str:
        return (f"Boundary(points={self.n_points}, fixed={self.fixed.size}, "
                f"contact={self.contact.size}, free={int(self.free_reduced.sum())})")


def _require_spd_on_kept(M, what: str, hint: str):
    if not is_spd(M):
        raise InputError(f"the {what} matrix is not positive definite on the kept dofs: {hint}")


#: what to fix when a viscous regime's viscosity matrix is singular on the kept dofs
_VISCOSITY_HINT = ("fix enough dofs to remove rigid motions and make sure every point is in a "
                   "rigid bond network with positive viscosities (no floating points or "
                   "mechanisms).")


def canonical_problem(regime: str | Regime, boundary: Boundary,
                      K: sp.spmatrix | sp.sparray | np.ndarray,
                      mass: sp.spmatrix | sp.sparray | np.ndarray | None = None,
                      viscosity: sp.spmatrix | sp.sparray | np.ndarray | None = None,
                      name: str | None = None, check: bool = True,
                      near_null_space: np.ndarray | None = None) -> MEiCP:
    """The canonical MEiCP of a regime, fixed dofs eliminated (see the module table).

    K is the total stiffness (elastic plus geometric), 2n × 2n; ``mass`` and ``viscosity`` are
    needed only by the regimes that use them. With ``check`` the viscosity matrix is verified
    positive definite on the kept dofs (it fails without enough fixed dofs: a dashpot network
    alone has rigid-motion null vectors). ``near_null_space``: low-energy vectors of K on the
    kept dofs (the rigid-body modes), a hint for AMG (meicp._amg) on the regimes whose problem
    is K's own size.

    Parameters
    ----------
    regime : str or Regime
        "elastic", "viscous" or "visco-elastic".
    boundary : Boundary
        The dofs' roles.
    K : sparse or ndarray
        The total stiffness, 2n × 2n.
    mass, viscosity : sparse or ndarray, optional
        The mass and viscosity matrices, 2n × 2n, where the regime needs them.
    name : str, optional
        The problem's name.
    check : bool, optional
        Verify the viscosity matrix positive definite on the kept dofs (default True).
    near_null_space : ndarray, optional
        Rigid-body modes of K on the kept dofs, (n_kept, r), for AMG.

    Returns
    -------
    MEiCP
        (A, B, free) on the reduced dofs, as in the module table (the visco-elastic one the
        2n linearization, remembering its quadratic form).

    Raises
    ------
    InputError
        A matrix the regime needs is missing, or (``check``) the viscosity matrix is not
        positive definite on the kept dofs.
    """
    r = regime_of(regime)
    if r.inertia and mass is None:
        raise InputError(f"the {r} regime needs the mass matrix.")
    if r.viscosity and viscosity is None:
        raise InputError(f"the {r} regime needs the viscosity matrix.")
    if r.quadratic:
        # the 2n linearization of (λ²M + λC + K)v = w, remembering its quadratic form (solve()
        # gives that to the methods that take it natively)
        return quadratic_problem(boundary, K, mass, viscosity, name=name, check=check,
                                 linear_name=name).linearized()
    if r.viscosity:
        B = boundary.reduce(viscosity)
        if check:
            _require_spd_on_kept(B, "viscosity", _VISCOSITY_HINT)
    else:
        B = boundary.reduce(mass)
    return MEiCP(-boundary.reduce(K), B, boundary.free_reduced, name=name,
                 near_null_space=near_null_space)


def quadratic_problem(boundary: Boundary, K: sp.spmatrix | sp.sparray | np.ndarray,
                      mass: sp.spmatrix | sp.sparray | np.ndarray | None,
                      viscosity: sp.spmatrix | sp.sparray | np.ndarray | None,
                      name: str | None = None, check: bool = True,
                      linear_name: str | None = None) -> QuadraticMEiCP:
    """The visco-elastic problem (λ²M + λC + K)v = w in its direct quadratic form.

    Fixed dofs eliminated: QuadraticMEiCP(M_r, C_r, K_r, free); with ``check`` C_r is verified
    positive definite. Its linearization is canonical_problem("visco-elastic", ...).

    Parameters
    ----------
    boundary : Boundary
        The dofs' roles.
    K, mass, viscosity : sparse or ndarray
        The total stiffness, mass and viscosity matrices, 2n × 2n (mass and viscosity
        required: None raises InputError).
    name : str, optional
        The problem's name.
    check : bool, optional
        Verify C_r positive definite (default True).
    linear_name : str, optional
        The name of its linearization.

    Returns
    -------
    QuadraticMEiCP
        (M_r, C_r, K_r, free) on the reduced dofs.

    Raises
    ------
    InputError
        No mass or viscosity matrix, or (``check``) C_r not positive definite.
    """

    if mass is None:
        raise InputError("the visco-elastic regime needs the mass matrix.")
    if viscosity is None:
        raise InputError("the visco-elastic regime needs the viscosity matrix.")
    Cr = boundary.reduce(viscosity)
    if check:
        _require_spd_on_kept(Cr, "viscosity", _VISCOSITY_HINT)
    return QuadraticMEiCP(boundary.reduce(mass), Cr, boundary.reduce(K), boundary.free_reduced,
                          name=name, linear_name=linear_name)
