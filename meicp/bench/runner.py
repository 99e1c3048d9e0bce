"""`meicp bench`: run time against error for every method, side by side in one run.

    meicp bench [--quick] [--suite peer|scenes|stress|scaling|all] [--methods ...] [--out DIR]
                [--peer-toolbox TOOLBOX] [--toolbox-start] [--overwrite]

Writes into DIR (refused when DIR already holds a run's results, unless --overwrite):
  results.csv, results.json   one row per (instance, method, tol), results.csv written row by
                              row as each finishes (Ctrl-C or a crash keeps every finished row):
                              seconds (median of repeats
                              after a warm-up), set-up seconds where the method reports them,
                              iterations, λ (peer sets: unshifted), residual, lam_error (against
                              the face-polished reference of the same solution), success;
                              the machine (CPUs, BLAS threads, library versions) in the JSON
  results.npz                 every returned x, so that residuals can be recomputed
  work-precision.png          seconds against achieved residual and eigenvalue error as the
                              tolerance is tightened (1e-4 … 1e-12, polish off), same instances
  scaling.png                 seconds against n (lattice scenes up to 10⁶ unknowns where the
                              method can go), log-log with fitted slopes, beside the floors
                              (meicp/bench/suites/scaling.py)
  performance-profile.png     Dolan–Moré profile over the peer sets
  peer.md, summary.md         the peer beside every method, with meicp.largest's proven bound;
                              per-method shifted geometric means
  scaling.md                  seconds, ratio to the floor (the fastest extreme eigensolve of the
                              same pencil), residual and memory per unknown per lattice size
The peer suite: with --peer-toolbox TOOLBOX (a checkout of the BDCA_SEiCP_SQEiCP toolbox; needs
octave-cli) the toolbox's BDCA runs on each instance in this run, interleaved with the methods
(rows "peer-bdca"); without it its stored figures are shown, labelled "peer-bdca (stored)".
Every method runs from its own default start; --toolbox-start adds the variants "M@x0" that
start from the toolbox's stored x0.
Baselines in the same run: `eigsh` (shift-invert Lanczos, inertia-placed shift) and `eigh`
(dense LAPACK) on the same (A, B) with no complementarity: the floor a complementarity solve
cannot beat.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._errors import InputError
from .._solve import methods as registered_methods
from . import benchmarked_methods, results, studies
from .measure import FROM_STORED_START, instance_rows, work_precision_rows
from .suites import SUITES
from .suites.peer import BOUND_TIME_LIMIT, PeerRows


class Interrupted(Exception):
    """The run stopped early (Ctrl-C or an error); ``rows`` finished rows are in ``path``."""

    def __init__(self, rows: int, path: Path, cause: BaseException):
        self.rows, self.path, self.cause = rows, path, cause
        what = "interrupted" if isinstance(cause, KeyboardInterrupt) else \
            f"stopped by {type(cause).__name__}: {cause}"
        super().__init__(f"meicp bench {what}; the {rows} finished rows are in {path}")


def run(methods=None, suites=tuple(SUITES), quick=False, out="meicp-bench",
        repeats=None, progress=True, max_n=None, max_memory_gb=8.0, overwrite=False,
        peer_toolbox=None, toolbox_start=False, bound_time_limit=BOUND_TIME_LIMIT, names=None):
    """Run the suites, write the files into ``out`` and return the rows.

    The fixed-problem suites' instances are solved first (per instance: the peer's row on the
    peer sets, every method, the baselines, the certified bound), then the work-precision runs
    on the first of them (peer and scene families), then the suites that decide as they go
    (scaling). ``peer_toolbox``: a meicp.bench.peer_toolbox.PeerToolbox (or anything with its
    ``run`` and ``machine``) to run the peer in this run; None: its stored figures.
    ``toolbox_start``: add the variants "M@x0" that start from the instance's stored x0.
    ``names``: only the fixed-problem instances of these names or families (None: all).

    Each row is appended to results.csv as it finishes. On Ctrl-C or an error the JSON, npz,
    tables and plots are written from the finished rows and :class:`Interrupted` is raised."""
    out = results.prepare(out, overwrite)
    methods = benchmarked_methods(methods)
    if toolbox_start:
        methods += [m + FROM_STORED_START for m in methods]
    repeats = (1 if quick else 3) if repeats is None else repeats
    chosen = [SUITES[name] for name in SUITES if name in suites]
    instances = [i for suite in chosen if hasattr(suite,
                                                  "instances") for i in suite.instances(quick)]
    if names:
        instances = chosen_instances(instances, names)
    wp_instances = [i for i in instances if i.family in ("RANDEICP", "NEP",
                                                         "scene")][: (1 if quick else 6)]
    tols = [1e-4, 1e-8, 1e-12] if quick else [1e-4, 1e-6, 1e-8, 1e-10, 1e-12]
    peer_rows = PeerRows(peer_toolbox, repeats, bound_time_limit)
    measured = [instance_rows(instances, methods, repeats, 60.0 if quick else 300.0, progress,
                              before=peer_rows.before, after=peer_rows.after),
                work_precision_rows(wp_instances, methods, tols, repeats, 30.0 if quick else 120.0,
                                    progress)]
    measured += [suite.rows(methods, quick, progress, max_n=max_n, max_memory_gb=max_memory_gb)
                 for suite in chosen if hasattr(suite, "rows")]
    log = results.RowLog(out)
    try:
        for source in measured:
            for row, x in source:
                log.add(row, x)
    except (KeyboardInterrupt, Exception) as exc:
        log.close()
        try:   # the other files, of the finished rows; a second Ctrl-C here leaves the CSV alone
            results.write(out, log.rows, log.xs, methods, echo=False)
        except (KeyboardInterrupt, Exception):
            pass
        raise Interrupted(len(log.rows), log.path, exc) from exc
    log.close()
    try:
        results.write(out, log.rows, log.xs, methods)
    except KeyboardInterrupt as exc:   # every row is in results.csv already
        raise Interrupted(len(log.rows), log.path, exc) from exc
    return log.rows


def chosen_instances(instances, names):
    """The instances named in ``names`` (an instance's name or its family); InputError naming
    any that matches none."""
    unknown = [n for n in names if not any(n in (i.name, i.family) for i in instances)]
    if unknown:
        raise InputError(f"--names: no instance or family {', '.join(unknown)} in the chosen "
                         f"suites; families: {', '.join(sorted({i.family for i in instances}))}.")
    return [i for i in instances if i.name in names or i.family in names]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="meicp bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(ap)
    return run_from_args(ap.parse_args(argv))


def add_arguments(ap):
    ap.add_argument("--quick", action="store_true",
                    help="a few small instances, one repeat (30-36 s at load average 7 on a "
                         "shared 2-core machine)")
    ap.add_argument("--suite", choices=[*SUITES, "all", *studies.names()], default="all",
                    help="the suite to run (default: all of them), or a study (below), which "
                         "takes its own flags")
    ap.add_argument("--methods", nargs="+", default=None, help="default: every registered method")
    ap.add_argument("--out", default="meicp-bench", help="output folder (default: meicp-bench)")
    ap.add_argument("--repeats", type=int, default=None, help="default: 3 (1 with --quick)")
    ap.add_argument("--max-n", type=int, default=None,
                    help="scaling suite: largest lattice size in unknowns (default: 10⁶; 4000000 "
                         "adds "
                         "the 4·10⁶ point)")
    ap.add_argument("--overwrite", action="store_true",
                    help="replace the results already in --out (without it such a folder is "
                         "refused)")
    ap.add_argument("--peer-toolbox", metavar="TOOLBOX", default=None,
                    help="peer suite: run the BDCA toolbox from this checkout of "
                         "https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP through octave-cli in "
                         "this run "
                         "(default: its stored figures, labelled as stored)")
    ap.add_argument("--toolbox-start", action="store_true",
                    help="peer suite: also run each method from the toolbox's stored x0 (methods "
                         "M@x0)")
    ap.add_argument("--bound-time-limit", type=float, default=BOUND_TIME_LIMIT,
                    help="peer suite: seconds of meicp.largest per instance for the certified "
                         "bound "
                         f"(default {BOUND_TIME_LIMIT:g}; 0: no bound)")
    ap.add_argument("--names", nargs="+", metavar="NAME", default=None,
                    help="only these instances of the fixed-problem suites (names such as "
                         "RANDQEICP_0.50_200, or families such as RANDQEICP)")
    ap.add_argument("--max-memory-gb", type=float, default=8.0,
                    help="scaling suite: a run goes on to the next size only while its memory "
                         "projected "
                         "there stays below this (default 8)")


def run_from_args(args):
    suites = tuple(SUITES) if args.suite == "all" else (args.suite,)
    unknown = set(args.methods or []) - set(registered_methods())
    if unknown:
        raise InputError(f"unknown method(s) {', '.join(sorted(unknown))}: choose from "
                         f"{', '.join(registered_methods())}.")
    if args.max_n is not None and args.max_n < 1:
        raise InputError(f"--max-n must be a positive number of unknowns, got {args.max_n}.")
    if not args.max_memory_gb > 0:
        raise InputError("--max-memory-gb must be a positive number of gigabytes, got "
                         f"{args.max_memory_gb}.")
    if args.repeats is not None and args.repeats < 1:
        raise InputError(f"--repeats must be at least 1, got {args.repeats}.")
    if args.bound_time_limit < 0:
        raise InputError(f"--bound-time-limit must be seconds >= 0, got {args.bound_time_limit}.")
    toolbox = None
    if args.peer_toolbox is not None:
        from .peer_toolbox import PeerToolbox
        toolbox = PeerToolbox(args.peer_toolbox)        # checks the folder and octave-cli
    results.prepare(args.out, args.overwrite)          # refused before any work
    try:
        run(args.methods, suites, args.quick, args.out, args.repeats, max_n=args.max_n,
            max_memory_gb=args.max_memory_gb, overwrite=args.overwrite, peer_toolbox=toolbox,
            toolbox_start=args.toolbox_start, bound_time_limit=args.bound_time_limit or None,
            names=args.names)
    except Interrupted as stop:
        print(stop, file=sys.stderr)
        return 130 if isinstance(stop.cause, KeyboardInterrupt) else 1
    finally:
        if toolbox is not None:
            toolbox.close()
    return 0


if __name__ == "__main__":
    main()
