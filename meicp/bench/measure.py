"""One measurement of ``meicp bench``: a timed solve (or a baseline eigensolve) → one :class:`Row`.

A row's ``status`` is the Solution's (meicp._solution.STATUSES), "refused" when the method
refused the problem (the message holds why) and "backend_error" when the back-end crashed;
its ``lam_error`` is measured against the same pair polished further.

Every method runs from its own default start (no x0 handed in; issue 12): the method name
``M@x0`` is the labelled variant of M that starts from the instance's stored x0 (the peer
toolbox's own start).
"""
from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .._errors import MEiCPError
from .._linalg import dense, largest_eigpair
from .._polish import polish
from .._problem import MEiCP
from .._progress import progress as progress_of
from .._solve import solve
from . import Instance, timed

SHIFT_SECONDS = 0.01   # shift of the shifted geometric mean of times
BASELINES = ("eigsh", "eigh")
COLUMNS = ["instance", "family", "n", "nnz", "method", "tol", "polish", "seconds", "cpu_seconds",
           "setup_seconds", "iterations", "lam", "lam_ref", "lam_error", "residual", "success",
           "repeats",
           "upper_bound", "certified", "memory_bytes", "message"]
# the toolbox run in this run; its stored figures
PEER_METHODS = ("peer-bdca", "peer-bdca (stored)")
FROM_STORED_START = "@x0"   # method-name suffix: the variant that starts from the instance's x0


@dataclass
class Row:
    instance: str
    family: str
    n: int
    nnz: int
    method: str
    tol: float
    polish: bool
    seconds: float = float("nan")
    cpu_seconds: float = float("nan")    # process CPU seconds (the peer's: inside Octave), median
    setup_seconds: float = float("nan")
    iterations: int = 0
    lam: float = float("nan")
    lam_ref: float = float("nan")
    lam_error: float = float("nan")
    residual: float = float("inf")
    success: bool = False
    repeats: int = 0
    # the "largest" rows: meicp.largest's proven bound (unshifted)
    upper_bound: float = float("nan")
    certified: bool | None = None
    # peak resident memory above the process's at the start (scaling)
    memory_bytes: float = float("nan")
    message: str = ""
    status: str = ""


def rows_from_csv(path) -> list[Row]:
    """The Rows of a results.csv (COLUMNS; the fields it lacks take their defaults)."""
    import csv
    from dataclasses import fields
    kinds = {f.name: f.type for f in fields(Row)}

    def value(name: str, text: str):
        kind = str(kinds[name])
        if kind == "bool | None":
            return None if text == "" else text == "True"
        if kind == "bool":
            return text == "True"
        if kind == "int":
            return int(float(text))
        if kind == "float":
            return float(text) if text != "" else float("nan")
        return text
    with open(path, newline="") as fh:
        return [Row(**{k: value(k, v) for k, v in d.items() if k in kinds})
                for d in csv.DictReader(fh)]


def nnz(p: MEiCP) -> int:
    return int(sum(M.nnz if sp.issparse(M) else np.count_nonzero(M) for M in (p.A, p.B)))


def start_of(inst: Instance, method: str) -> tuple[str, np.ndarray | None]:
    """(the registered method, the start to give it): ``M@x0`` starts from the instance's x0,
    ``M`` from its own default start."""
    if method.endswith(FROM_STORED_START):
        return method.removesuffix(FROM_STORED_START), inst.x0
    return method, None


def run_method(inst: Instance, method: str, tol: float, repeats: int, polish_on: bool = True,
               time_limit: float | None = None,
               warmup: bool = True) -> tuple[Row, np.ndarray | None]:
    p, linear = inst.problem, inst.linear       # solved as given; polished on its linear form
    row = Row(inst.name, inst.family, p.n, nnz(linear), method, tol, polish_on)
    registered, x0 = start_of(inst, method)
    if method.endswith(FROM_STORED_START) and x0 is None:
        row.message, row.status = "refused: the instance has no stored start", "refused"
        return row, None
    cpu = []

    def call():   # CPU seconds beside the wall clock: the peer's are measured both ways too
        start = time.process_time()
        sol = solve(p, method=registered, tol=tol, x0=x0, seed=0, polish=polish_on,
                    time_limit=time_limit)
        cpu.append(time.process_time() - start)
        return sol

    try:
        seconds, sol = timed(call, repeats, warmup)
    except MEiCPError as exc:
        row.message, row.status = f"refused: {exc}", "refused"
        return row, None
    except Exception as exc:  # a back-end's crash is a result too: recorded, the run goes on
        row.message, row.status = f"failed: {type(exc).__name__}: {exc}"[:200], "backend_error"
        return row, None
    # the reference: the same pair polished further (one face from 10⁵ unknowns, where a face
    # eigensolve costs what the whole solve did; none from 5·10⁵, where it costs minutes)
    has_ref = p.n < 500_000
    ref = (polish(linear, sol.lam, sol.x, max_faces=1 if p.n >= 100_000 else 16) if has_ref
           else None)
    lam_ref = ref[0] if ref is not None else sol.lam
    row.seconds, row.repeats = seconds, repeats
    row.cpu_seconds = float(np.median(cpu[1:] if warmup else cpu))
    row.setup_seconds = float(sol.stats.setup_seconds)
    row.iterations, row.residual, row.success = sol.nit, sol.residual, sol.success
    row.lam, row.lam_ref = sol.lam - inst.shift, lam_ref - inst.shift
    row.lam_error = abs(sol.lam - lam_ref) / max(1.0, abs(lam_ref)) if has_ref else float("nan")
    row.message, row.status = sol.message[:160], sol.status
    return row, sol.x


def run_baseline(inst: Instance, name: str, repeats: int, warmup: bool = True) -> Row | None:
    """One eigensolve of (A, B) with no complementarity: the floor."""
    p = inst.linear
    if not (p.is_symmetric and p.B_is_spd):
        return None
    if name == "eigh":
        if p.n > 2000:
            return None
        Ad, Bd = dense(p.A), dense(p.B)
        fn = lambda: sla.eigh(Ad, Bd, subset_by_index=[p.n - 1, p.n - 1])  # noqa: E731
    else:
        As, Bs = sp.csr_matrix(p.A), sp.csr_matrix(p.B)
        fn = lambda: largest_eigpair(As, Bs, sparse=True)  # noqa: E731
    seconds, _ = timed(fn, repeats, warmup)
    return Row(inst.name, inst.family, p.n, nnz(p), name, 0.0, False, seconds=seconds,
               repeats=repeats, message="largest eigenpair, no complementarity")


def instance_rows(instances, methods, repeats: int, time_limit: float, progress: bool = True,
                  before=None, after=None):
    """(row, x) per instance: the rows of ``before(inst)`` (the peer's), every method, the
    baselines (x None), then the rows of ``after(inst)`` (the certified bound): interleaved, so
    that every figure of one instance is measured under the same load."""
    jobs = [(i, m) for i in instances for m in ("before", *methods, *BASELINES, "after")]
    with progress_of("bench", total=len(jobs), show=progress or False, unit="run") as step:
        for inst, m in jobs:
            yield from _one_job(inst, m, methods, repeats, time_limit, before, after)
            step(f"{inst.name[:24]} {m}")


def _one_job(inst: Instance, m: str, methods: list[str], repeats: int, time_limit: float,
             before: Any, after: Any) -> Iterator[tuple[Row, np.ndarray | None]]:
    """The rows of one job of :func:`instance_rows`: a hook's, a baseline's or a method's."""
    if m in ("before", "after"):
        hook = before if m == "before" else after
        if hook is not None:
            yield from hook(inst)
    elif m in BASELINES:
        row = run_baseline(inst, m, repeats)
        if row is not None:
            yield row, None
    else:
        yield run_method(inst, m, 1e-10, repeats, time_limit=time_limit)


def work_precision_rows(instances, methods, tols, repeats: int, time_limit: float,
                        progress: bool = True):
    """(row, x) for every instance, method and tolerance, polish off: the work-precision runs."""
    with progress_of("work-precision", total=len(instances), show=progress or False,
                     unit="instance") as step:
        for inst in instances:
            for m in methods:
                for t in tols:
                    yield run_method(inst, m, t, repeats, polish_on=False, time_limit=time_limit)
            step(inst.name)


def shifted_geomean(times, shift=SHIFT_SECONDS) -> float:
    t = np.asarray(times, dtype=float)
    return float(np.exp(np.mean(np.log(t + shift))) - shift) if t.size else float("nan")
