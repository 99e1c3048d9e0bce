"""A sweep's tasks on dask.distributed: one grid point per task (:func:`run_point`, which
workers import by name), rows appended to the CSV as they finish, failed tasks rerun and then
kept as error rows.

A grid point is no batch of plain solves (its local solves from several starts feed a stability
verdict), so the sweep takes from meicp.solve_batch what applies to it: each worker loads the
compiled kernels of the lean path at its first point (meicp._compiled; in the background when
numba's cache is cold), so that every small solve of its later points is one compiled call.
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import _compiled as compiled
from .. import physics
from .._errors import BackendUnavailable, InputError, MEiCPError, NotSolved
from .._progress import progress as progress_of
from .._rows import RowWriter, replace_csv
from ..scenes import build
from ._grid import check_values, grid_points

RESULT_COLUMNS = ["lam", "growth_rate", "phase", "mode", "wavelength", "normal_fraction",
                  "verdict", "upper_bound", "residual", "success", "method", "seconds", "error"]

#: seconds of proof search per grid point (meicp._verdict.stability), after the local solves
PROOF_SECONDS = 30.0

#: dask reruns a task that raised this many times before its exception becomes an error row
RETRIES = 2

log = logging.getLogger(__name__)

def run_point(scene: str, params: dict, regime: str | None = None, method: str = "auto",
              tol: float = 1e-10, starts: int = 1, seed: int = 0,
              time_limit: float | None = PROOF_SECONDS) -> dict:
    """The row of one grid point: build, solve, verdict, mode (runs on a worker).

    Build the scene, solve for the largest λ (meicp.physics.largest_growth: the default start
    and the held-contact start), give the stability verdict (Scene.stability, from that
    solution: a growth mode proves "unstable", a proven bound < 0 "stable", searched for at
    most ``time_limit`` seconds; else "undecided", which is the row's phase too), classify the
    mode (meicp.physics.classify_mode). Never raises for a bad point: an MEiCPError (a numerical
    failure of meicp's own solvers is a SolverError), or one of a third-party back-end
    (LinAlgError, ARPACK's RuntimeError), becomes the row's ``error`` (phase "error"), so one
    point cannot end a long sweep.

    Parameters
    ----------
    scene : str
        The scene's name (``meicp.scenes.names()``).
    params : dict
        The scene's parameters at this point.
    regime : {"elastic", "viscous", "visco-elastic"}, optional
        The regime; the scene's own when None.
    method : str, optional
        The method of the solve (default "auto").
    tol : float, optional
        The residual a solution must reach.
    starts : int, optional
        Solver starts (besides the held-contact start).
    seed : int, optional
        The seed of the random starts.
    time_limit : float or None, optional
        Seconds for the verdict's proof search (default PROOF_SECONDS); None: no limit.

    Returns
    -------
    dict
        ``params`` and RESULT_COLUMNS: ``lam`` (the verdict's λ), ``growth_rate`` (NaN when
        there is none), ``phase`` (stable, folding, boudinage, other, undecided or error),
        ``mode`` (the mode's kind, "" without one), ``wavelength``, ``normal_fraction``,
        ``verdict`` (stable, unstable, undecided), ``upper_bound`` (the proven bound),
        ``residual``, ``success``, ``method``, ``seconds`` and ``error`` ("" or
        "ErrorType: message").

    Examples
    --------
    >>> from meicp.sweep import run_point
    >>> row = run_point("two-layer", {"nx": 8, "shortening": 0.3})
    >>> row["verdict"], row["phase"]
    ('unstable', 'folding')
    >>> run_point("two-layer", {"nx": 2})["error"]
    'InputError: nx must be an integer >= 3, got 2.'
    """
    t0 = time.perf_counter()
    row = dict(params)
    compiled.load(wait=False)           # a worker's small solves: one compiled call each
    try:
        sc = build(scene, **params)
        try:
            sol = physics.largest_growth(sc, regime, method=method, tol=tol, starts=starts,
                                         seed=seed)
        except NotSolved:        # no local solution: the verdict searches on its own
            sol = None
        verdict = sc.stability(regime, found=[sol] if sol is not None else [], tol=tol, seed=seed,
                               time_limit=time_limit)
        sol = verdict.solution
        row.update(verdict=verdict.verdict, upper_bound=verdict.upper_bound, lam=verdict.lam,
                   phase=physics.STABLE if verdict.stable else verdict.verdict, error="")
        if sol is None or not sol.success:   # no real λ at all (exact methods), or none found
            row.update(growth_rate=math.nan, residual=math.nan if sol is None else sol.residual,
                       success=verdict.lam == -math.inf, mode="", normal_fraction=math.nan,
                       method=method if sol is None else sol.method, wavelength=math.nan)
        else:
            shape = physics.classify_mode(sc, sol.x)
            row.update(growth_rate=sc.growth_rate(sol, regime), residual=sol.residual,
                       success=sol.success, method=sol.method, mode=shape.kind,
                       normal_fraction=shape.normal_fraction, wavelength=shape.wavelength)
            if verdict.unstable:
                row["phase"] = shape.kind
    except (MEiCPError, np.linalg.LinAlgError, RuntimeError) as exc:
        row.update(lam=math.nan, growth_rate=math.nan, residual=math.nan, success=False, method="",
                   mode="", normal_fraction=math.nan, wavelength=math.nan, phase="error",
                   verdict="", upper_bound=math.nan, error=f"{type(exc).__name__}: {exc}")
    row["seconds"] = time.perf_counter() - t0
    return row

def _client(scheduler: str | None, n_workers: int | None):
    """(client, cluster): a Client on ``scheduler``, or on a new LocalCluster (cluster is then
    returned so that the caller closes it)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:
        raise BackendUnavailable("the sweep runs on dask.distributed, which is not importable "
                                 f"({exc}): "
                         "pip install \"meicp[sweep]\".") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise InputError(f"no dask scheduler answers at {scheduler!r} ({exc}): start one with "
                             "`dask scheduler` or leave --scheduler out for a local "
                             "cluster.") from None
    workers = n_workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster

def error_row(params: dict, message: str, seconds: float = math.nan) -> dict:
    """The row of a point whose task failed past run_point's own handling.

    An unexpected exception, or a worker killed on every retry: phase "error" and the reason.

    Parameters
    ----------
    params : dict
        The point's parameters.
    message : str
        Why it failed (the row's ``error``).
    seconds : float, optional
        The time the task took, if known (default NaN).

    Returns
    -------
    dict
        ``params`` and RESULT_COLUMNS, NaN or empty where there is no result.

    Examples
    --------
    >>> from meicp.sweep import error_row
    >>> row = error_row({"nx": 8}, "KilledWorker: ...")
    >>> row["phase"], row["success"], row["error"]
    ('error', False, 'KilledWorker: ...')
    """
    return dict(params, lam=math.nan, growth_rate=math.nan, residual=math.nan, success=False,
                method="", mode="", normal_fraction=math.nan, wavelength=math.nan, phase="error",
                verdict="", upper_bound=math.nan, error=message, seconds=seconds)

def sweep(grid: dict[str, list], *, scene: str = "layer-in-matrix", fixed: dict | None = None,
          regime: str | None = None, method: str = "auto", tol: float = 1e-10, starts: int = 1,
          seed: int = 0, scheduler: str | None = None, n_workers: int | None = None,
          progress: bool = True, csv_path: str | Path | None = None,
          retries: int = RETRIES) -> list[dict]:
    """Run ``scene`` over the grid on dask.distributed, one task per point (the module docstring).

    Every grid value is checked here first (check_values), before any cluster starts. Each task
    is submitted with ``retries`` (dask reruns a task that raised); a task that still raises, or
    whose worker died on each of dask's attempts (``distributed.scheduler.allowed-failures``),
    becomes an error row and the sweep goes on. With ``csv_path`` each row is appended to that
    CSV as it finishes; at the end the file is rewritten in grid order. On KeyboardInterrupt the
    remaining tasks are cancelled, the finished rows stay in the file and the interrupt is
    re-raised. LocalCluster workers are single-threaded processes (dask sets
    OPENBLAS_NUM_THREADS=1 and the like in them).

    Parameters
    ----------
    grid : dict
        Parameter name → its values (:func:`parse_grid`).
    scene : str, optional
        The scene's name (default "layer-in-matrix").
    fixed : dict, optional
        Parameters held at one value at every point.
    regime, method, tol, starts, seed
        As for :func:`run_point`, at every point.
    scheduler : str, optional
        The address of a running dask scheduler. Default: a new LocalCluster on this machine.
    n_workers : int, optional
        The LocalCluster's workers (default one per core).
    progress : bool, optional
        Show progress (default True): a tqdm bar on a terminal, one log line per point on the
        "meicp.progress" logger otherwise.
    csv_path : str or Path, optional
        The CSV that receives each row as it finishes, then the table in grid order.
    retries : int, optional
        Reruns of a task that raised (default RETRIES).

    Returns
    -------
    list of dict
        One row per point (:func:`run_point`, or :func:`error_row`), in grid order.

    Raises
    ------
    InputError
        A bad grid or grid value, n_workers or retries; a scheduler that does not answer.
    BackendUnavailable
        dask.distributed is not installed.
    """
    points = grid_points(grid, fixed)
    check_values(scene, grid, points[0])
    if n_workers is not None and (int(n_workers) != n_workers or n_workers < 1):
        raise InputError(f"n_workers must be a positive integer, got {n_workers!r}.")
    if int(retries) != retries or retries < 0:
        raise InputError(f"retries must be an integer >= 0, got {retries!r}.")
    client, cluster = _client(scheduler, n_workers)
    writer, futures = None, []
    try:
        from dask.distributed import as_completed
        if csv_path is not None:                # only once a cluster answers: no empty table
            writer = RowWriter(csv_path, list(points[0]) + RESULT_COLUMNS)
        log.info("sweep %s: %d points on %s", scene, len(points), client.scheduler.address)
        futures = [client.submit(run_point, scene, p, regime, method, tol, starts, seed, pure=False,
                                 retries=int(retries)) for p in points]
        index = {f.key: k for k, f in enumerate(futures)}
        rows: list[dict[str, Any]] = [{} for _ in points]     # filled as the tasks finish
        # a bar on a terminal, a log line per point otherwise (meicp._progress)
        with progress_of(f"sweep {scene}", total=len(points), unit="point",
                                show=None if progress else False) as step:
            for fut in as_completed(futures):
                k = index[fut.key]
                try:
                    rows[k] = fut.result()
                except (Exception, asyncio.CancelledError) as exc:   # incl. KilledWorker
                    rows[k] = error_row(points[k], f"{type(exc).__name__}: {exc}")
                    log.warning("sweep %s: point %s failed: %s", scene, points[k], rows[k]["error"])
                if writer is not None:
                    writer.write(rows[k])
                step(", ".join(f"{name}={value}" for name, value in points[k].items()
                               if name in grid) + f": {rows[k].get('phase', '')}")
    except BaseException:                       # Ctrl-C, or the client itself failing
        with contextlib.suppress(Exception):
            client.cancel(futures)
        raise
    finally:
        if writer is not None:
            writer.close()
        client.close()
        if cluster is not None:
            cluster.close()
    if csv_path is not None:
        write_csv(rows, csv_path)
    return rows

def write_csv(rows: list[dict], path: str | Path) -> Path:
    """Write the results table as CSV: the parameters first (in grid order), then RESULT_COLUMNS.

    The table goes to ``path.part`` first, which then replaces ``path`` at once: an existing
    table is never left half-written.

    Parameters
    ----------
    rows : list of dict
        The rows (:func:`sweep`), each with the same parameters.
    path : str or Path
        The CSV file; its folder is made.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from meicp.sweep import error_row, write_csv
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_csv([error_row({"nx": 8}, "...")], pathlib.Path(folder) / "sweep.csv")
    ...     print(path.read_text().splitlines()[0])
    nx,lam,growth_rate,phase,mode,wavelength,normal_fraction,verdict,upper_bound,residual,...
    """
    params = [k for k in rows[0] if k not in RESULT_COLUMNS]
    return replace_csv(rows, path, params + RESULT_COLUMNS)
