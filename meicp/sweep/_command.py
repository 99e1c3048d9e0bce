"""`meicp sweep`: its options, and the run that writes sweep.csv and the phase diagram."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._rows import claim_folder, count_rows
from .._text import growth_text, parse_assignments, table
from ..scenes import parameters
from ._grid import grid_points, parse_grid
from ._plot import phase_diagram, swept_names
from ._run import RETRIES, sweep

#: the files of one sweep in its --out folder: a folder holding one of them is not reused
#: without --overwrite, so that it never mixes two runs
OUTPUTS = ("sweep.csv", "phase-diagram.png")

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``meicp sweep`` to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser (or subparser) of ``meicp sweep``; ``--grid`` is required, every other
        option has a default.

    Examples
    --------
    >>> import argparse
    >>> from meicp.sweep import add_arguments
    >>> parser = argparse.ArgumentParser(prog="meicp sweep")
    >>> add_arguments(parser)
    >>> args = parser.parse_args(["--grid", "shortening=0,0.03"])
    >>> args.scene, args.grid, args.out
    ('layer-in-matrix', ['shortening=0,0.03'], 'meicp-out')
    """
    parser.add_argument("--grid", nargs="+", required=True, metavar="NAME=VALUES",
                        help="parameters to sweep: NAME=v1,v2,... or NAME=START:STOP:COUNT")
    parser.add_argument("--scene", default="layer-in-matrix",
                        help="scene (default layer-in-matrix)")
    parser.add_argument("--param", nargs="*", metavar="KEY=VALUE", help="fixed scene parameters")
    parser.add_argument("--regime", default=None, choices=["elastic", "viscous", "visco-elastic"],
                        help="regime (default: the scene's own)")
    parser.add_argument("--method", default="auto",
                        help="the method of every point's solve (default auto)")
    parser.add_argument("--tol", type=float, default=1e-10,
                        help="the residual a point's solution must reach (default 1e-10)")
    parser.add_argument("--starts", type=int, default=1, help="solver starts per point (default 1)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random starts (default 0)")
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

def main(args: argparse.Namespace) -> int:
    """Run ``meicp sweep``: the sweep, sweep.csv (row by row), phase-diagram.png, the table.

    The --out folder is claimed before any work (refused if it holds OUTPUTS, unless
    --overwrite); the table and the points that failed are printed, and the phase diagram is
    drawn when a parameter varies.

    Parameters
    ----------
    args : argparse.Namespace
        The options parsed by a parser that :func:`add_arguments` filled.

    Returns
    -------
    int
        The exit status: 0, 1 when a point is an error row, 130 when interrupted (the finished
        rows are kept in sweep.csv).

    Raises
    ------
    InputError
        An unknown scene, a malformed --grid or --param, a value the scene refuses, or an
        --out folder that cannot be used.
    BackendUnavailable
        dask.distributed is not installed (``pip install "meicp[sweep]"``).
    """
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
    print(table([dict(r, growth_rate=growth_text(r["growth_rate"])) for r in rows], columns))
    errors = [r for r in rows if r["phase"] == "error"]
    for r in errors:
        print(f"error at {', '.join(f'{k}={r[k]}' for k in grid)}: {r['error']}")
    print(f"\ntable: {csv_path}")
    if swept_names(rows, list(grid)):
        figure = phase_diagram(rows, out / "phase-diagram.png", args.x, args.y,
                               title=f"{args.scene}: phase by parameter")
        print(f"phase diagram: {figure}")
    return 1 if errors else 0
