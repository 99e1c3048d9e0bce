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
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from .. import registry
from .._problem import MEiCP, QuadraticMEiCP

_Result = TypeVar("_Result")  # what the timed work returns


@dataclass
class Instance:
    """A benchmark problem, with the labels of its rows and what its λ is reported against.

    Attributes
    ----------
    name : str
        The instance's name, a label of its rows.
    family : str
        The family it belongs to (a test set, a scene), the other label.
    problem : MEiCP or QuadraticMEiCP
        The problem itself.
    shift : float
        Its λ is reported as λ(problem) − ``shift`` (the peer sets are stored shifted).
    x0 : ndarray or None
        The start to give the methods (the peer's own), or None.
    peer : dict
        The peer's published figures for it (empty when there are none).
    """
    name: str
    family: str
    problem: MEiCP | QuadraticMEiCP
    shift: float = 0.0
    x0: np.ndarray | None = None
    peer: dict[str, Any] = field(default_factory=dict)

    @property
    def linear(self) -> MEiCP:
        """The problem as an MEiCP (a quadratic one's 2n linearization)."""
        p = self.problem
        return p.linearized() if isinstance(p, QuadraticMEiCP) else p


def timed(fn: Callable[[], _Result], repeats: int, warmup: bool = True,
          clock: Callable[[], float] = time.perf_counter) -> tuple[float, _Result]:
    """The median seconds of ``repeats`` calls of ``fn``, after an optional warm-up call.

    The warm-up takes first-touch page faults, caches and one-time set-up out of the figure.

    Parameters
    ----------
    fn : callable
        The work, called with no arguments.
    repeats : int
        Timed calls (at least one is made).
    warmup : bool
        Call ``fn`` once, untimed, first.
    clock : callable
        Seconds now (``time.perf_counter``; a process-time clock for CPU seconds).

    Returns
    -------
    seconds : float
        The median of the timed calls.
    result : object
        What the last call returned.
    """
    if warmup:
        result = fn()
    times = []
    for _ in range(max(repeats, 1)):
        t = clock()
        result = fn()
        times.append(clock() - t)
    return float(np.median(times)), result


def machine() -> dict[str, Any]:
    """The machine and the library versions the figures were measured with.

    Returns
    -------
    dict
        ``cpus``, ``platform``, ``python``, ``versions`` (package → version, None when not
        installed), ``blas`` (each BLAS library and its threads), ``blas_threads_during_solves``
        and ``date``.
    """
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
    """The methods a benchmark runs: those given that take complementarity dofs.

    The eigensolver fast path (trait ``complementarity`` False) is a baseline here, not a
    method.

    Parameters
    ----------
    methods : list of str, optional
        Method names (default: every registered one whose package is installed).

    Returns
    -------
    list of str
        Those of ``methods`` that solve problems with complementarity dofs, in order.
    """
    return [m for m in (methods or list(registry.all_methods())) if registry.get(m).complementarity]
