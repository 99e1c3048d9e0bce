"""Benchmarks: run time against error, measured side by side in one run.

Every benchmark here shares three things: :class:`Instance` (a named problem, the shift its λ is
reported with and the start the peer used), :func:`timed` (the one timing helper: median of
repeats after a warm-up) and :func:`machine` (the one record of the machine and the library
versions). ``meicp bench`` is runner.py with one module per suite in suites/ (peer, scenes,
stress, scaling), measure.py (one timed solve or baseline → one row) and results.py (the files
and tables); the other modules are studies, each with its own flags, run by the same command
(``meicp bench --suite STUDY``; studies.py lists them) or as ``python -m meicp.bench.NAME``.
"""
from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

from .. import registry
from .._problem import MEiCP, QuadraticMEiCP


@dataclass
class Instance:
    """A benchmark problem: ``name`` and ``family`` label its rows; its λ is reported as
    λ(problem) − ``shift`` (the peer sets are stored shifted); ``x0`` is the start to give the
    methods (the peer's own), ``peer`` the peer's published figures."""
    name: str
    family: str
    problem: MEiCP | QuadraticMEiCP
    shift: float = 0.0
    x0: np.ndarray | None = None
    peer: dict = field(default_factory=dict)

    @property
    def linear(self) -> MEiCP:
        """The problem as an MEiCP (a quadratic one's 2n linearization)."""
        p = self.problem
        return p.linearized() if isinstance(p, QuadraticMEiCP) else p


def timed(fn, repeats: int, warmup: bool = True, clock=time.perf_counter):
    """(median seconds over ``repeats`` calls after an optional warm-up call, last result); the
    warm-up takes first-touch page faults, caches and one-time set-up out of the figure."""
    if warmup:
        result = fn()
    times = []
    for _ in range(max(repeats, 1)):
        t = clock()
        result = fn()
        times.append(clock() - t)
    return float(np.median(times)), result


def machine() -> dict:
    """The machine and the library versions the figures were measured with."""
    import importlib.metadata as md

    from threadpoolctl import threadpool_info
    versions: dict[str, str | None] = {}
    for pkg in ("meicp", "numpy", "scipy", "casadi", "clarabel", "cvxpy", "matplotlib"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            versions[pkg] = None
    blas = [dict(api=i.get("user_api"), library=i.get("internal_api"), threads=i.get("num_threads"))
            for i in threadpool_info()]
    return dict(cpus=os.cpu_count(), platform=platform.platform(), python=platform.python_version(),
                versions=versions, blas=blas, blas_threads_during_solves=1,
                date=time.strftime("%Y-%m-%d %H:%M:%S"))


def benchmarked_methods(methods: list[str] | None = None) -> list[str]:
    """The methods a benchmark runs: those given (every registered one by default) that take
    complementarity dofs (the eigensolver fast path is a baseline here, not a method)."""
    return [m for m in (methods or list(registry.all_methods())) if registry.get(m).complementarity]
