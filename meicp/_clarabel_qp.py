"""One convex QP set up once in Clarabel and solved for many data:

    minimise ½xᵀPx + qᵀx   subject to   x_C ≥ 0.

Two parts of meicp solve such QPs over and over: the QP iteration (formulations/qp.py, one QP
per step, P moving with the shift) and the contact step of the time integration
(meicp/dynamics/contact.py, one QP per time step, P fixed). Both hand Clarabel the bound as
−E_C x + s = 0, s ≥ 0, build the solver object once and change q (and P's values) by
``solver.update``, which needs presolve off (formulations/conventions.md §5).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ._errors import BackendUnavailable

#: Clarabel's statuses whose x is used
ACCEPTED = ("Solved", "AlmostSolved")


def import_clarabel(needed_by: str, instead: str = ""):
    """The clarabel module, or BackendUnavailable saying who needs it (``instead``: what else to
    use, appended to the message)."""
    try:
        import clarabel
    except ImportError as exc:
        raise BackendUnavailable(f"{needed_by} needs the clarabel package ({exc}): "
                                 f"pip install clarabel{instead}.") from None
    return clarabel


def cone_matrix(comp_idx, n: int) -> sp.csc_matrix:
    """G with Gx + s = 0, s ≥ 0 ⇔ x_C ≥ 0: the rows −e_iᵀ, i ∈ C."""
    C = np.asarray(comp_idx)
    return sp.csc_matrix((-np.ones(C.size), (np.arange(C.size), C)), shape=(C.size, n))


class BoundQP:
    """The QP above for one n and one C: settings and constraints made at construction, the
    solver by :meth:`build` (P as the CSC upper triangle Clarabel takes), new data by
    :meth:`update`, and :meth:`solve` → (status, x, z, interior-point iterations).

    ``tol`` sets Clarabel's gap and feasibility tolerances; ``linear_solver`` (its
    direct_solve_method) and ``max_threads`` are passed only when given."""

    def __init__(self, n: int, comp_idx, *, tol: float, linear_solver: str | None = None,
                 max_threads: int | None = None, needed_by: str = "this QP", instead: str = ""):
        clarabel = import_clarabel(needed_by, instead)
        self.clarabel = clarabel
        nc = np.asarray(comp_idx).size
        self.G = cone_matrix(comp_idx, n)
        self.h = np.zeros(nc)
        self.cones = [clarabel.NonnegativeConeT(nc)] if nc else []
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False          # else solver.update() is refused
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
        if linear_solver is not None:
            settings.direct_solve_method = linear_solver
        if max_threads is not None:
            settings.max_threads = max_threads
        self.settings = settings
        self.solver: Any = None              # the Clarabel solver, made by build()

    def build(self, P_upper, q) -> None:
        """A new solver object for P (upper triangle, CSC) and q: equilibration, symbolic
        analysis."""
        self.solver = self.clarabel.DefaultSolver(P_upper, q, self.G, self.h, self.cones,
                                                  self.settings)

    def update(self, *, P=None, q=None) -> None:
        """New values of P (on its pattern) and/or q for the next solve."""
        if P is None:
            self.solver.update(q=q)
        elif q is None:
            self.solver.update(P=P)
        else:
            self.solver.update(P=P, q=q)

    def solve(self, time_limit: float | None = None):
        """(status, x, z, iterations) of one solve; ``time_limit`` seconds when given."""
        if time_limit is not None:
            self.settings.time_limit = time_limit
            self.solver.update(settings=self.settings)
        sol = self.solver.solve()
        return str(sol.status), np.asarray(sol.x,
                                           dtype=np.float64), np.asarray(sol.z), int(sol.iterations)
