"""Parameter sweeps of a scene on dask.distributed: a results table (CSV) and a phase diagram.

    meicp sweep --grid shortening=0,0.03,0.06,0.09 stiffness_contrast=30,100,300 --out sweep-out

Every grid point (the Cartesian product of the ``--grid`` values, on top of the fixed
``--param`` values) is one task: build the scene, solve its problem for the largest λ (from the
solver's default start and from the held-contact start, meicp.physics.largest_growth), classify
the mode (meicp.physics.classify_mode), and give the stability verdict (Scene.stability: stable
or unstable by proof, else undecided). The tasks run on a dask.distributed LocalCluster on this
machine (one single-threaded worker per core by default) or, with ``--scheduler ADDRESS``, on an
existing cluster; a tqdm bar shows progress. Each row of the table holds the parameters, λ, the
growth rate, the phase (stable, folding, boudinage or other when proven; undecided when neither
a growth mode nor a bound < 0 was found), the verdict and its proven bound, the mode's
wavelength, the residual and the seconds the task took. The phase diagram colours the phase
over two swept parameters (one panel per value of the others; undecided points hollow) or, with
one swept parameter, draws the growth rate.

Runs never lose work: every grid value is checked before any cluster starts; each row is
appended to sweep.csv and flushed as it finishes (the file is put in grid order at the end); a
task that raises is rerun (dask's ``retries``), then becomes an error row, and so does a point
whose worker died on each of dask's attempts; Ctrl-C keeps the finished rows and says where. An
--out folder that already holds results is refused unless --overwrite. Workers import
meicp.sweep.run_point by name: a cluster of your own needs meicp installed, the same version.
"""
from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import logging
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import physics
from ._errors import BackendUnavailable, InputError, MEiCPError, NotSolved
from ._rows import RowWriter, claim_folder, count_rows, replace_csv
from ._text import parse_assignments, parse_value, table, typed
from .scenes import build, parameters

PHASE_COLOURS = {"stable": "0.6", "folding": "tab:red", "boudinage": "tab:blue",
                 "other": "tab:olive", "undecided": "tab:purple", "error": "black"}
#: markers of the phase diagram: filled squares for proven phases, these for the rest
PHASE_MARKERS = {"undecided": "o", "error": "x"}
RESULT_COLUMNS = ["lam", "growth_rate", "phase", "mode", "wavelength", "normal_fraction",
                  "verdict", "upper_bound", "residual", "success", "method", "seconds", "error"]
#: seconds of proof search per grid point (meicp._verdict.stability), after the local solves
PROOF_SECONDS = 30.0
MAX_PANELS = 12
#: dask reruns a task that raised this many times before its exception becomes an error row
RETRIES = 2
#: the files of one sweep in its --out folder: a folder holding one of them is not reused
#: without --overwrite, so that it never mixes two runs
OUTPUTS = ("sweep.csv", "phase-diagram.png")

log = logging.getLogger(__name__)


def parse_values(text: str) -> list:
    """"0,0.05,0.1" → [0, 0.05, 0.1]; "0:0.1:5" → 5 values from 0 to 0.1 (linspace). Values are
    JSON where possible (numbers, true/false), else strings."""
    if text.count(":") == 2 and "," not in text:
        lo, hi, num = text.split(":")
        try:
            count = int(num)
            values = np.linspace(float(lo), float(hi), count)
        except ValueError:
            raise InputError(f"a range is START:STOP:COUNT with numbers, got {text!r}.") from None
        if count < 1:
            raise InputError(f"a range needs COUNT >= 1, got {text!r}.")
        return [float(v) for v in values]
    out = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise InputError(f"empty value in {text!r}: separate values by single commas.")
        out.append(parse_value(item))
    return out


def parse_grid(items, signature=None) -> dict[str, list]:
    """["shortening=0,0.1", "nx=8"] → {"shortening": [0, 0.1], "nx": [8]}; with the scene's
    ``signature`` each value is typed from its parameter's default (meicp._text.typed)."""
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"grid entries are NAME=VALUES, got {item!r}.")
        name, values = item.split("=", 1)
        if name in grid:
            raise InputError(f"parameter {name!r} appears twice in the grid: give its values once.")
        grid[name] = [typed(name, v, signature) for v in parse_values(values)]
    return grid


def grid_points(grid: dict[str, list], fixed: dict | None = None) -> list[dict]:
    """The Cartesian product of the grid (first parameter slowest), each on top of ``fixed``."""
    fixed = dict(fixed or {})
    if not grid:
        raise InputError("the grid is empty: give at least one NAME=VALUES to sweep.")
    for name, values in grid.items():
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise InputError(f"grid parameter {name!r} needs a non-empty list of values.")
        if name in fixed:
            raise InputError(f"{name!r} is both swept and fixed: give it in one place only.")
    names = list(grid)
    return [{**fixed, **dict(zip(names, combo))} for combo in itertools.product(*grid.values())]


def run_point(scene: str, params: dict, regime: str | None = None, method: str = "auto",
              tol: float = 1e-10, starts: int = 1, seed: int = 0,
              time_limit: float | None = PROOF_SECONDS) -> dict:
    """One grid point (runs on a worker): build, solve for the largest λ
    (meicp.physics.largest_growth: the default start and the held-contact start), give the
    stability verdict (Scene.stability, from that solution: a growth mode proves "unstable", a
    proven bound < 0 "stable", searched for at most ``time_limit`` seconds; else "undecided",
    which is the row's phase too), classify the mode. Never raises for a bad point: an
    MEiCPError (a numerical failure of meicp's own solvers is a SolverError), or one of a
    third-party back-end (LinAlgError, ARPACK's RuntimeError), becomes the row's ``error``
    (phase "error"), so one point cannot end a long sweep."""
    t0 = time.perf_counter()
    row = dict(params)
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


def check_values(scene: str, grid: dict[str, list], first: dict) -> None:
    """Build the scene once per grid value (that value on top of the first point), here, before
    any cluster starts: a misspelt parameter or a value the scene refuses fails at once, in one
    line naming it (a value that is bad only together with another still becomes an error row).
    Building is cheap next to solving (layer-in-matrix, 8400 points: 0.02 s)."""
    build(scene, **first)
    for name, values in grid.items():
        for value in values[1:]:
            try:
                build(scene, **{**first, name: value})
            except MEiCPError as exc:
                raise InputError(f"grid value {name}={value!r}: {exc}") from None


def error_row(params: dict, message: str, seconds: float = math.nan) -> dict:
    """The row of a point whose task failed past run_point's own handling (an unexpected
    exception, a worker killed on every retry): phase "error" and the reason."""
    return dict(params, lam=math.nan, growth_rate=math.nan, residual=math.nan, success=False,
                method="", mode="", normal_fraction=math.nan, wavelength=math.nan, phase="error",
                verdict="", upper_bound=math.nan, error=message, seconds=seconds)


def sweep(grid: dict[str, list], *, scene: str = "layer-in-matrix", fixed: dict | None = None,
          regime: str | None = None, method: str = "auto", tol: float = 1e-10, starts: int = 1,
          seed: int = 0, scheduler: str | None = None, n_workers: int | None = None,
          progress: bool = True, csv_path=None, retries: int = RETRIES) -> list[dict]:
    """Run ``scene`` over the grid on dask.distributed; rows in grid order (see module docstring).

    Every grid value is checked here first (check_values), before any cluster starts. Each task
    is submitted with ``retries`` (dask reruns a task that raised); a task that still raises, or
    whose worker died on each of dask's attempts (``distributed.scheduler.allowed-failures``),
    becomes an error row and the sweep goes on. With ``csv_path`` each row is appended to that
    CSV as it finishes; at the end the file is rewritten in grid order. On KeyboardInterrupt the
    remaining tasks are cancelled, the finished rows stay in the file and the interrupt is
    re-raised. LocalCluster workers are single-threaded processes (dask sets
    OPENBLAS_NUM_THREADS=1 and the like in them)."""
    points = grid_points(grid, fixed)
    check_values(scene, grid, points[0])
    if n_workers is not None and (int(n_workers) != n_workers or n_workers < 1):
        raise InputError(f"n_workers must be a positive integer, got {n_workers!r}.")
    if int(retries) != retries or retries < 0:
        raise InputError(f"retries must be an integer >= 0, got {retries!r}.")
    try:
        from tqdm.auto import tqdm
    except ImportError as exc:
        raise BackendUnavailable(
            f"the sweep's progress bar needs tqdm ({exc}): pip install tqdm.") from None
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
        rows = [None] * len(points)
        with tqdm(total=len(points), desc=f"sweep {scene}", unit="point",
                  disable=not progress) as bar:
            for fut in as_completed(futures):
                k = index[fut.key]
                try:
                    rows[k] = fut.result()
                except (Exception, asyncio.CancelledError) as exc:   # incl. KilledWorker
                    rows[k] = error_row(points[k], f"{type(exc).__name__}: {exc}")
                    log.warning("sweep %s: point %s failed: %s", scene, points[k], rows[k]["error"])
                if writer is not None:
                    writer.write(rows[k])
                bar.update()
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


def write_csv(rows: list[dict], path) -> Path:
    """The results table as CSV: parameters first (in grid order), then RESULT_COLUMNS (replacing
    ``path`` at once, never half-written)."""
    params = [k for k in rows[0] if k not in RESULT_COLUMNS]
    return replace_csv(rows, path, params + RESULT_COLUMNS)


def _swept(rows: list[dict], names) -> list[str]:
    return [k for k in names if len({json.dumps(r[k]) for r in rows}) > 1]


def phase_diagram(rows: list[dict], path, x: str | None = None, y: str | None = None,
                  title: str | None = None) -> Path:
    """Phase (stable / folding / boudinage / other) by parameter: over x and y (one panel per
    combination of the other swept parameters), or growth rate against x when only x varies."""
    from .plot import new_axes, save_figure
    params = [k for k in rows[0] if k not in RESULT_COLUMNS]
    swept = _swept(rows, params)
    if not swept:
        raise InputError("no parameter varies across the rows: nothing to draw.")
    x = x or swept[0]
    if y is None and len(swept) > 1:
        y = next(k for k in swept if k != x)
    for name in (x, y):
        if name is not None and name not in params:
            raise InputError(f"{name!r} is not a parameter of this sweep: choose from "
                             f"{', '.join(params)}.")
    others = [k for k in swept if k not in (x, y)]
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(", ".join(f"{k}={r[k]}" for k in others), []).append(r)
    if len(groups) > MAX_PANELS:
        raise InputError(f"{len(groups)} panels (one per value of {', '.join(others)}): at most "
                         f"{MAX_PANELS}; sweep fewer parameters or choose x and y.")
    ncol = min(3, len(groups))
    nrow = -(-len(groups) // ncol)
    # no pyplot, no backend
    fig, axes = new_axes(None, nrow, ncol, figsize=(4.6 * ncol, 3.8 * nrow))
    for ax, (label, group) in zip(axes, groups.items()):
        xs = np.array([float(r[x]) for r in group])
        if y is None:
            ys = np.array([r["growth_rate"] if np.isfinite(r["growth_rate"]) else 0.0
                           for r in group])
            ax.plot(xs, ys, color="0.7", lw=0.8, zorder=1)
            ax.set_ylabel("growth rate (0: stable)")
        else:
            ys = np.array([float(r[y]) for r in group])
            ax.set_ylabel(y)
        for phase, colour in PHASE_COLOURS.items():
            sel = np.array([r["phase"] == phase for r in group])
            if not sel.any():
                continue
            marker = PHASE_MARKERS.get(phase, "s")
            if phase == "undecided":   # hollow: neither stability nor growth is proven here
                ax.scatter(xs[sel], ys[sel], s=70, marker=marker, facecolors="none",
                           edgecolors=colour, linewidths=1.5, label=phase, zorder=3)
            else:
                ax.scatter(xs[sel], ys[sel], s=70, c=colour, marker=marker, label=phase, zorder=2,
                           edgecolors="none" if phase != "error" else None)
        if y is not None:
            for r, xv, yv in zip(group, xs, ys):
                if r["phase"] in ("folding", "boudinage") and np.isfinite(r["wavelength"]):
                    ax.annotate(f"{r['wavelength']:.0f}", (xv, yv), textcoords="offset points",
                                xytext=(0, 7), ha="center", fontsize=6)
            if len({float(v) for v in ys}) > 2 and min(ys) > 0 and max(ys) / min(ys) > 20:
                ax.set_yscale("log")
        if len({float(v) for v in xs}) > 2 and min(xs) > 0 and max(xs) / min(xs) > 20:
            ax.set_xscale("log")
        ax.set_xlabel(x)
        ax.set_title(label or "", fontsize=8)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[len(groups):]:
        ax.axis("off")
    fig.suptitle(title or "phase diagram (numbers: fold or boudin wavelength)", fontsize=10)
    return save_figure(fig, path)


# -- command line ----------------------------------------------------------------------------
def add_arguments(parser) -> None:
    """The options of `meicp sweep`."""
    parser.add_argument("--grid", nargs="+", required=True, metavar="NAME=VALUES",
                        help="parameters to sweep: NAME=v1,v2,... or NAME=START:STOP:COUNT")
    parser.add_argument("--scene", default="layer-in-matrix",
                        help="scene (default layer-in-matrix)")
    parser.add_argument("--param", nargs="*", metavar="KEY=VALUE", help="fixed scene parameters")
    parser.add_argument("--regime", default=None, choices=["elastic", "viscous", "visco-elastic"],
                        help="regime (default: the scene's own)")
    parser.add_argument("--method", default="auto")
    parser.add_argument("--tol", type=float, default=1e-10)
    parser.add_argument("--starts", type=int, default=1, help="solver starts per point (default 1)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="use the dask scheduler at ADDRESS (default: a LocalCluster here)")
    parser.add_argument("--workers", type=int, default=None,
                        help="LocalCluster workers (default: one per core)")
    parser.add_argument("--x", default=None,
                        help="phase-diagram x parameter (default: first swept)")
    parser.add_argument("--y", default=None,
                        help="phase-diagram y parameter (default: second swept)")
    parser.add_argument("--out", default="meicp-out",
                        help="folder for sweep.csv (written row by row) and phase-diagram.png; "
                             "refused if it already holds them, unless --overwrite")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results already in --out")
    parser.add_argument("--retries", type=int, default=RETRIES,
                        help=f"reruns of a task that raised (default {RETRIES}); a worker that "
                             "dies is retried by dask, then the point is an error row")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args) -> int:
    """`meicp sweep`: run, write sweep.csv (row by row) and phase-diagram.png, print the table."""
    signature = parameters(args.scene)
    grid = parse_grid(args.grid, signature)
    fixed = parse_assignments(args.param, signature, what="scene parameters")
    total = len(grid_points(grid, fixed))
    out = Path(args.out)
    claim_folder(out, OUTPUTS, args.overwrite)
    csv_path = out / "sweep.csv"
    try:
        rows = sweep(grid, scene=args.scene, fixed=fixed, regime=args.regime,
                     method=args.method, tol=args.tol, starts=args.starts, seed=args.seed,
                     scheduler=args.scheduler, n_workers=args.workers,
                     progress=not args.no_progress, csv_path=csv_path, retries=args.retries)
    except KeyboardInterrupt:
        kept = count_rows(csv_path)
        print(f"meicp sweep: interrupted; the {kept} finished rows (of {total}) are in {csv_path}",
              file=sys.stderr)
        return 130
    columns = list(grid) + ["phase", "verdict", "lam", "upper_bound", "growth_rate", "wavelength",
                            "residual", "seconds"]
    print(table(rows, columns))
    errors = [r for r in rows if r["phase"] == "error"]
    for r in errors:
        print(f"error at {', '.join(f'{k}={r[k]}' for k in grid)}: {r['error']}")
    print(f"\ntable: {csv_path}")
    if _swept(rows, list(grid)):
        figure = phase_diagram(rows, out / "phase-diagram.png", args.x, args.y,
                               title=f"{args.scene}: phase by parameter")
        print(f"phase diagram: {figure}")
    return 1 if errors else 0

