"""The `meicp` command.

    meicp demo [--out DIR]            the seed's 16-point scene solved by every method, figures
    meicp plot SCENE [--out DIR]      the seed's figures for a scene
    meicp solve SCENE [--method M]    solve one scene and print the solution
    meicp bench [--quick] [--suite S]  run time against error, every method, side by side;
                                      --suite STUDY [ARGS]: a study (meicp bench --help)
    meicp methods [--options [NAME]]  the methods: what each accepts, its cost, its accuracy;
                                      with --options, the options of NAME (or of every method)
    meicp scenes                      list the scenes and their parameters
    meicp sweep --grid NAME=VALUES    a parameter sweep on dask.distributed (see meicp sweep --help)
    meicp --version

`solve`, `methods` and `scenes` print one JSON document with ``--json`` (for scripts). Exit
codes: 0 done, 1 not solved (or a back-end or package missing), 2 bad usage. A user error is one
line on stderr, "meicp: error: ...", found before any work starts where it can be (``--param``
values typed and checked from the scene's signature, ``--out``, ``--tol``, counts); an
unexpected exception keeps its traceback, since it is a bug.
"""
from __future__ import annotations

import argparse
import importlib.metadata
import json
import logging
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import __version__, scenes, sweep
from ._errors import InputError, MEiCPError
from ._parser import OneLineParser
from ._solve import methods, show_options, solve
from ._text import expected, growth_text, parse_assignments, table
from .bench import runner, studies
from .registry import all_methods, require

#: below this no residual can get: an exact pair's residual (conventions §2, scale-free) rounds
#: to a few units of double precision's 2.2e-16
TOL_FLOOR = 1e-15
#: count options that must be at least 1 wherever a subcommand has them
COUNTS = ("repeats", "starts", "workers")
#: options that must be integers >= 0 (numpy's random seeds)
SEEDS = ("seed",)
#: the optional package a subcommand needs, checked before it starts
NEEDS = {"sweep": "dask.distributed"}


def scene_params(args) -> dict:
    """The ``--param KEY=VALUE`` values of a command, typed from the scene's own parameters."""
    return parse_assignments(args.param, scenes.parameters(args.scene), what="scene parameters")


def write_figures(scene, out: Path, solution=None) -> list[Path]:
    from . import plot
    stem = scene.name
    # seed Figure 1 shows the reduction to <= 8 bonds: of a scene where it drops no pair, the two
    # panels would be the same (figure2 draws that mesh)
    figures = {"figure1": plot.figure1(scene)} if plot.reduction_drops(scene) else {}
    figures["adjacency-spy"] = plot.spy(scene)
    if scene.interface_bonds().any():
        figures["figure2"] = plot.figure2(scene)
    if solution is not None:
        figures["mode"] = plot.mode(scene, solution.x,
                                    title=f"{scene.name}: the mode of the largest λ = "
                                          f"{solution.lam:.6g} ({solution.method}, residual "
                                          f"{solution.residual:.1e})")
    return [plot.save_figure(fig, out / f"{stem}-{what}.png") for what, fig in figures.items()]


def cmd_demo(args):
    scene = scenes.build("seed-16")
    problem = scene.problem()
    print(f"{scene}\n{problem}\n")
    rows, best = [], None
    for name in methods():
        t = time.perf_counter()
        try:
            sol = solve(problem, method=name, tol=args.tol, seed=0)
        except MEiCPError as exc:
            rows.append(dict(method=name, message=f"not applicable: {exc}"))
            continue
        rows.append(dict(method=name, **{"λ": sol.lam}, residual=sol.residual, success=sol.success,
                         iterations=sol.nit, seconds=time.perf_counter() - t))
        if sol.success and (best is None or sol.lam > best.lam):
            best = sol
    print(table(rows, ["method", "λ", "residual", "success", "iterations", "seconds", "message"]))
    out = Path(args.out)
    paths = write_figures(scene, out, best)
    paths += write_figures(scenes.build("two-layer"), out)
    print(f"\nfigures written to {out.resolve()}:")
    for p in paths:
        print(f"  {p}")
    return 0


def cmd_plot(args):
    scene = scenes.build(args.scene, **scene_params(args))
    out = Path(args.out)
    for p in write_figures(scene, out):
        print(p)
    return 0


def cmd_solve(args):
    scene = scenes.build(args.scene, **scene_params(args))
    problem = scene.problem()
    # -v: the method logs each iteration at INFO (shown at -v and -vv)
    sol = solve(problem, method=args.method, tol=args.tol, starts=args.starts, seed=args.seed,
                verbose=args.verbose >= 1)
    rate = scene.growth_rate(sol)
    figure = None
    if args.out:
        from . import plot
        figure = plot.save_figure(
            plot.mode(scene, sol.x, title=f"{scene.name}: the mode of λ = {sol.lam:.6g} "
                                          f"({sol.method}, residual {sol.residual:.1e})"),
            Path(args.out) / f"{scene.name}-mode.png")
    if args.json:
        print(solution_json(scene, sol, rate, figure, with_x=args.x))
    else:
        print(problem)
        print(sol)
        print(f"growth rate: {growth_text(rate)}")
        if figure is not None:
            print(figure)
    return 0 if sol.success else 1


def finite(value):
    """A float for JSON: None where it is not finite (JSON has no inf or NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def solution_json(scene, sol, rate, figure=None, with_x=False) -> str:
    """The solution of `meicp solve --json` as one JSON document (x only when asked)."""
    doc = dict(scene=scene.name, params=scene.params, lam=finite(sol.lam),
               success=bool(sol.success),
               status=sol.status, residual=finite(sol.residual),
               upper_bound=finite(sol.upper_bound),
               certified=bool(sol.certified), method=sol.method, time=sol.time, nit=int(sol.nit),
               message=sol.message, growth_rate=finite(rate))
    if figure is not None:
        doc["figure"] = str(figure)
    if with_x:
        doc["x"] = [float(v) for v in np.asarray(sol.x, dtype=np.float64)]
    return json.dumps(doc, default=str)


def methods_table() -> str:
    """The registry's own description of every method, as a Markdown table."""
    rows = [dict(method=f"`{m.name}`", accepts=m.domain, cost=m.cost, accuracy=m.accuracy)
            for m in all_methods().values()]
    return table(rows, ["method", "accepts", "cost", "accuracy"])


def methods_json() -> str:
    """`meicp methods --json`: every installed method, its words and its options."""
    doc = [dict(name=m.name, accepts=m.domain, cost=m.cost, accuracy=m.accuracy, package=m.package,
                options={o.name: dict(default=o.default, meaning=o.meaning) for o in m.options})
           for m in all_methods().values()]
    return json.dumps(doc, default=str)


def cmd_methods(args):
    if args.json:
        print(methods_json())
    elif args.options is not None:
        print(show_options(args.options or None))
    else:
        print(methods_table())
    return 0


def cmd_bench(args):
    return runner.run_from_args(args)


def scenes_json() -> str:
    """`meicp scenes --json`: every scene, its description and its parameters with defaults."""
    doc = []
    for name in scenes.names():
        signature = scenes.parameters(name)
        params = {p.name: dict(default=p.default, type=getattr(expected(p)[0], "__name__", None))
                  for p in signature.parameters.values()}
        doc.append(dict(name=name, description=scenes.describe(name).split("\n", 1)[1],
                        parameters=params))
    return json.dumps(doc, default=str)


def cmd_scenes(args):
    if args.json:
        print(scenes_json())
        return 0
    for name in scenes.names():
        print(scenes.describe(name), end="\n\n")
    return 0


def version() -> str:
    """The installed distribution's version; meicp.__version__ when run from a source tree."""
    try:
        return importlib.metadata.version("meicp")
    except importlib.metadata.PackageNotFoundError:
        return __version__


# -- usage checks, before any work starts --------------------------------------------------
def check_out(out: str) -> None:
    """InputError unless ``out`` is a folder meicp can write in. A missing folder is made to try
    and removed again: the command makes it when it writes, and a run refused by a later check
    leaves nothing behind."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {out}: that is an existing file, not a folder; give a folder.")
    first = path.absolute()                  # the first folder this call would create
    while not first.parent.exists():
        first = first.parent
    made: Path | None = None if path.exists() else first
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise InputError(f"--out {out}: cannot create or write this folder ({reason}); give a "
                         "folder you can write in.") from None
    finally:
        if made is not None and made.is_dir():
            shutil.rmtree(made, ignore_errors=True)     # only the empty folders made just now


def check_tol(tol: float) -> None:
    """InputError for a tolerance no solve can reach (or that is no tolerance)."""
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"--tol must be a positive number, got {tol!r}.")
    if tol < TOL_FLOOR:
        raise InputError(f"--tol {tol:g} is below what double precision can reach: the residual of "
                         "an exact pair rounds to a few units of 2.2e-16; give --tol >= "
                         f"{TOL_FLOOR:g} (default 1e-10).")


def check_usage(args) -> None:
    """The checks every subcommand gets, from the options it has: --param values of the right
    types, counts at least 1, seeds at least 0, a reachable --tol, the optional package the
    subcommand needs, and last (it makes the folder) a writable --out."""
    if getattr(args, "param", None) and getattr(args, "scene", None):
        scene_params(args)
    for name in COUNTS:
        value = getattr(args, name, None)
        if value is not None and value < 1:
            raise InputError(f"--{name.replace('_', '-')} must be at least 1, got {value}.")
    for name in SEEDS:
        value = getattr(args, name, None)
        if value is not None and value < 0:
            raise InputError(f"--{name} must be an integer >= 0 (a random seed), got {value}.")
    if getattr(args, "tol", None) is not None:
        check_tol(args.tol)
    if args.command in NEEDS:
        require(NEEDS[args.command], f"meicp {args.command}")
    if getattr(args, "out", None):
        check_out(args.out)


def build_parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog="meicp", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"meicp {version()}")
    ap.add_argument("-v", "--verbose", action="count", default=0,
                    help="more messages from the library: -v each iteration of the solver and "
                         "progress (INFO), -vv debugging (DEBUG)")
    ap.add_argument("-q", "--quiet", action="store_true", help="errors only")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    p = sub.add_parser("demo", help="the seed's 16-point scene, every method, one table, figures")
    p.add_argument("--out", default="meicp-out", help="folder for the figures (default: meicp-out)")
    p.add_argument("--tol", type=float, default=1e-10,
                   help="the residual every method must reach (default 1e-10)")
    p.set_defaults(func=cmd_demo)
    p = sub.add_parser("plot", help="the seed's figures for a scene")
    p.add_argument("scene", choices=scenes.names(), help="the scene (meicp scenes lists them)")
    p.add_argument("--param", nargs="*", metavar="KEY=VALUE",
                   help="scene parameters (meicp scenes lists them with their defaults)")
    p.add_argument("--out", default="meicp-out", help="folder for the figures (default: meicp-out)")
    p.set_defaults(func=cmd_plot)
    p = sub.add_parser("solve", help="solve one scene")
    p.add_argument("scene", choices=scenes.names(), help="the scene (meicp scenes lists them)")
    p.add_argument("--param", nargs="*", metavar="KEY=VALUE",
                   help="scene parameters (meicp scenes lists them with their defaults)")
    p.add_argument("--method", default="auto",
                   help="a method of meicp methods, or auto (the default: it picks one and says "
                        "why)")
    p.add_argument("--tol", type=float, default=1e-10,
                   help="the residual the solution must reach (default 1e-10)")
    p.add_argument("--starts", type=int, default=1,
                   help="starts of the method; the largest valid λ is kept (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--out", default=None, help="also draw the mode into this folder")
    p.add_argument("--json", action="store_true", help="print the solution as one JSON document")
    p.add_argument("--x", action="store_true", help="with --json: include x")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("bench",
                       help="run time against error for every method, or a study (see meicp "
                            "bench --help)",
                       description=runner.__doc__,
                       epilog="studies (--suite NAME, then the study's own flags; meicp bench "
                              "--suite NAME --help lists them):\n" + studies.describe(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    runner.add_arguments(p)
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("methods",
                       help="the registered methods: what each accepts, its cost, its accuracy")
    p.add_argument("--options", nargs="?", const="", default=None, metavar="NAME",
                   help="the options of method NAME (of every method without NAME) and their "
                        "meaning")
    p.add_argument("--json", action="store_true",
                   help="the methods and their options as one JSON document")
    p.set_defaults(func=cmd_methods)
    p = sub.add_parser("scenes", help="list the scenes and their parameters")
    p.add_argument("--json", action="store_true",
                   help="the scenes and their parameters as one JSON document")
    p.set_defaults(func=cmd_scenes)
    p = sub.add_parser("sweep",
                       help="sweep scene parameters on dask.distributed: table, phase diagram",
                       description=sweep.__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    sweep.add_arguments(p)
    p.set_defaults(func=sweep.main)
    return ap


def study_call(argv: list[str]) -> tuple[list[str], str, list[str]] | None:
    """(the words up to ``bench``, the study, its own arguments) when ``argv`` is ``[global
    flags] bench ... --suite STUDY ...`` and STUDY is a study (meicp.bench.studies), else None:
    every word after ``bench`` but ``--suite STUDY`` is the study's."""
    i = next((k for k, a in enumerate(argv) if not a.startswith("-")), None)
    if i is None or argv[i] != "bench":
        return None
    rest = argv[i + 1:]
    for k, a in enumerate(rest):
        if a == "--suite" and k + 1 < len(rest) and rest[k + 1] in studies.STUDIES:
            return argv[:i + 1], rest[k + 1], rest[:k] + rest[k + 2:]
        if a.startswith("--suite=") and a.split("=", 1)[1] in studies.STUDIES:
            return argv[:i + 1], a.split("=", 1)[1], rest[:k] + rest[k + 1:]
    return None


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    study = study_call(argv)
    args = build_parser().parse_args(study[0] if study else argv)
    level = max(logging.DEBUG, logging.WARNING + 10 * (args.quiet - args.verbose))
    stderr = logging.StreamHandler()           # meicp's messages at -v/-q's level, others' warnings
    stderr.addFilter(lambda r: r.name.split(".")[0] == "meicp"
                     or r.levelno >= max(level, logging.WARNING))
    logging.basicConfig(format="%(name)s: %(message)s", handlers=[stderr])
    logging.getLogger("meicp").setLevel(level)
    # long work says how far it is (a log line per step when stderr is no terminal) unless -q
    logging.getLogger("meicp.progress").setLevel(logging.INFO if not args.quiet else level)
    try:
        check_usage(args)
        if study is not None:      # a study parses its own flags (meicp.bench.studies)
            studies.run(study[1], study[2])
            return 0
        return args.func(args)
    except MEiCPError as exc:
        return report(exc)
    except BrokenPipeError:  # `meicp solve --json | head`: the reader left; say nothing more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def report(exc: MEiCPError) -> int:
    """One line on stderr; the exit code: 2 for bad input (as argparse's), 1 for the rest."""
    print("meicp: error: " + " ".join(str(exc).split()), file=sys.stderr)
    return 2 if isinstance(exc, InputError) else 1


if __name__ == "__main__":
    sys.exit(main())
