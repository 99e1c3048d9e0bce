"""Sparse symmetric factorisations behind one interface: ``factorize(M, kind) -> Factor``.

A :class:`Factor` has ``solve(b)``, ``operator()`` (a LinearOperator applying M⁻¹), ``inertia``
((positive, negative, zero) eigenvalue counts, or None where the back-end cannot prove them) and
``refactorize(M2)`` for a matrix with the same sparsity pattern. ``kind`` is "spd" (the caller
knows M is symmetric positive definite: a back-end that proves definiteness then refuses a
matrix that is not) or "symmetric" (any symmetric matrix: LDLᵀ with the inertia, what shifted
pencils A − σB and definiteness tests need).

The back-ends are a registry (one module each in ``_backends/``): "superlu" (SciPy's SuperLU,
always there) and "pardiso" (MKL PARDISO, the `fast` extra, from 5,000 unknowns). A back-end is
chosen per matrix by its size (:func:`choose`); the environment variable MEICP_FACTORIZATION =
superlu | pardiso forces one everywhere, and :func:`forced` within a block. Adding a back-end:
formulations/ADDING.md.
"""
from . import _backends  # noqa: F401  (registers every back-end)
from ._core import (
           ENV,
           KINDS,
           REPORT,
           Analysis,
           Factor,
           Prediction,
           SingularMatrix,
           analysed,
           available,
           backends,
           choose,
           factorize,
           forced,
           get,
           predicting_backend,
           register_backend,
           registered_backend,
           start_predicted,
           unregister_backend,
)

__all__ = ["ENV", "KINDS", "REPORT", "Analysis", "Factor", "Prediction", "SingularMatrix",
           "analysed", "available", "backends", "choose", "factorize", "forced", "get",
           "predicting_backend", "register_backend", "registered_backend", "start_predicted",
           "unregister_backend"]
