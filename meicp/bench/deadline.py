"""time_limit as a promise on any sparsity: the wall time of solve, largest and stability with
time_limit=T against max(1.5·T, T + 1 s), over patterns that fill in and patterns that do not.

    nice -n 10 python -m meicp.bench.deadline [--patterns ...] [--sizes ...] [--limits 1 3 10]
        [--functions solve largest stability] [--out docs/bench/deadline]
    nice -n 10 python -m meicp.bench.deadline --calibrate [--sizes ...]
    nice -n 10 python -m meicp.bench.deadline --calibrate-builds [--sizes ...]
    python -m meicp.bench.deadline --summarise ROWS.jsonl [MORE.jsonl ...]

``--calibrate`` measures the predictions themselves: for each pattern and size, one
factorisation of A (indefinite) by each installed back-end, its symbolic analysis's predicted
factor entries and seconds against the factor's entries and the seconds it took (one BLAS
thread, in this process). ``--calibrate-builds`` measures the prediction of IPOPT's set-up
(meicp._deadline.ipopt_build_seconds) against the build of each form's solver, from scratch.

Patterns (:func:`problem`): the issue's random sparse A (about 6 entries a row plus a random
diagonal; symmetric, nonsymmetric, and symmetric with half the indices free), B = I; the
lattice scene (its elastic problem, the size chosen by nx × ny near n); a band of half-width
8 and an arrow-head (a tridiagonal matrix with a dense first row and column), both symmetric
indefinite. Every cell runs in a fresh process (so that the first call's lazy loads count, as
for a user), timed there around the call alone, and killed 2× the promise + 20 s after its
problem is built (then reported as "killed"). The table gives the wall time, the promise,
whether it was kept, the status, and for a stop short of an answer what the refusal said was
predicted.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import time
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._deadline import Deadline, OutOfTime, promise
from .._largest import largest
from .._parser import study_parser
from .._problem import MEiCP
from .._solve import solve
from .._text import header, row, table
from .._verdict import stability

PATTERNS = ("random symmetric", "random nonsymmetric", "random half free", "lattice", "banded",
            "arrow-head")
SIZES = (2_000, 10_000, 30_000, 100_000)
LIMITS = (1.0, 3.0, 10.0)
FUNCTIONS = ("solve", "largest", "stability")
#: --calibrate leaves out analyses and factorisations (predicted) longer than this
CALIBRATE_MAX_SECONDS = 60.0
#: the problem's build (and the imports) in a cell's process at most this long
BUILD_SECONDS = 600.0
COLUMNS = ["pattern", "n", "function", "T", "seconds", "promise", "kept", "status", "lam",
           "predicted"]


def problem(pattern: str, n: int, seed: int = 0):
    """The benchmark's problem of ``pattern`` with about n unknowns (module docstring)."""
    if pattern == "lattice":
        from .. import scenes
        ny = max(int(round(np.sqrt(n / 2.0 / 1.25))), 2)
        nx = max(int(round(n / 2.0 / ny)), 2)
        return scenes.build("lattice", nx=nx, ny=ny).problem()
    rng = np.random.default_rng(seed)
    eye = sp.identity(n, format="csr")
    if pattern.startswith("random"):
        m = n * 3
        r, c = rng.integers(0, n, m), rng.integers(0, n, m)
        A = sp.coo_matrix((rng.standard_normal(m), (r, c)), shape=(n, n)).tocsr()
        if pattern == "random nonsymmetric":
            A = A + sp.coo_matrix((rng.standard_normal(m), (c, r)), shape=(n, n)).tocsr()
        else:
            A = A + A.T
        A = (A + sp.diags(3.0 * rng.standard_normal(n))).tocsr()
        free = np.arange(n // 2) if pattern == "random half free" else None
        return MEiCP(A, eye, free, name=f"{pattern} n={n}")
    if pattern == "banded":
        offsets = range(1, 9)
        upper = sp.diags([rng.standard_normal(n - k) for k in offsets], list(offsets))
        A = (upper + upper.T + sp.diags(3.0 * rng.standard_normal(n))).tocsr()
        return MEiCP(A, eye, name=f"banded n={n}")
    if pattern == "arrow-head":
        d = 3.0 * rng.standard_normal(n)
        off = rng.standard_normal(n - 1)
        A = sp.diags([off, d, off], [-1, 0, 1], format="lil")
        A[0, :] = rng.standard_normal(n) / np.sqrt(n)
        A[:, 0] = A[0, :].T
        return MEiCP(sp.csr_matrix(A), eye, name=f"arrow-head n={n}")
    raise ValueError(f"unknown pattern {pattern!r}: choose one of {', '.join(PATTERNS)}")


def _cell(pattern: str, n: int, function: str, T: float, out) -> None:
    """One cell, in its own process: build, then time the call alone."""
    p = problem(pattern, n, seed=1)
    out.put("built")          # the kill timer starts here: a build under load is not the call's
    t = time.perf_counter()
    if function == "stability":
        v = stability(p, time_limit=T)
        seconds = time.perf_counter() - t
        sol, status, message = v.solution, v.verdict, v.proof
        if sol is not None:
            message = f"{message}; {sol.message}"
    else:
        sol = (solve if function == "solve" else largest)(p, time_limit=T)
        seconds = time.perf_counter() - t
        status, message = sol.status, sol.message
    lam = float("nan") if sol is None else float(sol.lam)
    out.put(dict(seconds=seconds, status=status, lam=lam, message=message, n=p.n))


def predicted(message: str) -> str:
    """What a refusal in ``message`` said was predicted ("" when nothing was refused)."""
    i = message.find("needs about")
    if i < 0:
        i = message.find("not started:")
        return "" if i < 0 else message[i:i + 70]
    j = message.find(", time_limit", i)
    return message[i:j if j > 0 else i + 200]


def run_cell(pattern: str, n: int, function: str, T: float) -> dict[str, Any]:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_cell, args=(pattern, n, function, T, queue))
    proc.start()
    limit = 2.0 * promise(T) + 20.0          # from the end of the build (imports come first)
    row = dict(pattern=pattern, n=n, function=function, T=T, promise=promise(T))
    try:
        queue.get(timeout=BUILD_SECONDS)     # "built" (a lattice of 10⁵ took 38 s at load 15)
        got = queue.get(timeout=limit)
    except Exception:                        # the queue's Empty: killed
        proc.kill()
        proc.join()
        row.update(seconds=f"> {limit:.0f} (killed)", kept="NO", status="killed", lam="",
                   predicted="")
        return row
    proc.join()
    kept = got["seconds"] <= promise(T)
    row.update(n=got["n"], seconds=round(got["seconds"], 2), kept="yes" if kept else "NO",
               status=got["status"], lam=f"{got['lam']:.6g}", predicted=predicted(got["message"]))
    return row


def run(patterns=PATTERNS, sizes=SIZES, limits=LIMITS, functions=FUNCTIONS, out=None):
    rows = []
    path = None if out is None else Path(out)
    if path is not None:
        path.mkdir(parents=True, exist_ok=True)
    for pattern in patterns:
        for n in sizes:
            for function in functions:
                for T in limits:
                    row = run_cell(pattern, n, function, T)
                    rows.append(row)
                    print(json.dumps(row), flush=True)
                    if path is not None:
                        with open(path / "rows.jsonl", "a") as f:
                            f.write(json.dumps(row) + "\n")
    return rows


def summary(rows: list[dict[str, Any]]) -> str:
    """Every cell in one Markdown grid (the README's table): a row per pattern and size, a column
    per function and T, each entry the wall seconds, in bold when past the promise."""
    columns = sorted({(r["function"], float(r["T"])) for r in rows},
                     key=lambda c: (FUNCTIONS.index(c[0]), c[1]))
    grid: dict[tuple[str, int], dict[tuple[str, float], str]] = {}
    for r in rows:
        seconds = r["seconds"]
        text = f"{seconds:.2f}" if isinstance(seconds, (int, float)) else "killed"
        grid.setdefault((r["pattern"], int(r["n"])), {})[(r["function"], float(r["T"]))] = \
            text if r["kept"] == "yes" else f"**{text}**"
    head = ["pattern", "n"] + [f"{f} T={T:g} (≤ {promise(T):g})" for f, T in columns]
    lines = [header(head)]
    for (pattern, n), cells in grid.items():
        lines.append(row([pattern, f"{n:,}"] + [cells.get(c, "–") for c in columns]))
    kept = sum(r["kept"] == "yes" for r in rows)
    return "\n".join(lines) + f"\n\n{kept} of {len(rows)} cells within the promise."


def calibrate(patterns=PATTERNS, sizes=SIZES):
    """Predicted against measured factorisations (module docstring, ``--calibrate``)."""
    from threadpoolctl import threadpool_limits

    from .. import factorize
    rows = []
    with threadpool_limits(limits=1, user_api="blas"):
        for backend in factorize.available():
            cls = factorize.get(backend)
            for pattern in patterns:
                for n in sizes:
                    M = sp.csr_matrix(problem(pattern, n, seed=1).A)
                    t = time.perf_counter()
                    try:       # an ordering that runs away is stopped (a worker, killed)
                        analysis = cls.analyse(M, "symmetric",
                                               Deadline(CALIBRATE_MAX_SECONDS), "calibration")
                    except OutOfTime:
                        continue
                    t_analysis = time.perf_counter() - t
                    p = analysis.prediction
                    if p is not None and p.seconds > CALIBRATE_MAX_SECONDS:
                        continue            # predicted too long to measure here
                    t = time.perf_counter()
                    factor = analysis.factor()
                    t_factor = time.perf_counter() - t
                    rows.append(dict(backend=backend, pattern=pattern, n=M.shape[0],
                                     analysis_s=round(t_analysis, 3),
                                     entries_predicted=p.entries if p else "",
                                     entries=factor.factor_entries,
                                     flops=f"{p.flops:.3g}" if p else "",
                                     predicted_s=f"{p.seconds:.3g}" if p else "",
                                     measured_s=f"{t_factor:.3g}",
                                     ratio=f"{t_factor / p.seconds:.2f}" if p else ""))
                    print(json.dumps(rows[-1]), flush=True)
                    del factor, analysis
    return rows


def calibrate_builds(patterns=PATTERNS, sizes=SIZES):
    """Predicted against measured IPOPT builds (module docstring, ``--calibrate-builds``)."""
    import casadi as ca

    from .._deadline import ipopt_build_seconds
    from .._formulations.nlp import solver
    from .._formulations.nlp.scaling import scaled
    rows = []
    for pattern in patterns:
        for n in sizes:
            p = problem(pattern, n, seed=1)
            pieces = scaled(p)
            entries = sum(P.nnz for P in pieces.coeffs)
            for form in ("rayleigh", "gap"):
                solver.clear_cache()
                t = time.perf_counter()
                solver.cached_solver(ca, form, pieces, p.n, 1e-8, 100, False)
                measured = time.perf_counter() - t
                seconds, _ = ipopt_build_seconds(form, p.n, entries)
                rows.append(dict(pattern=pattern, n=p.n, form=form, entries=entries,
                                 predicted_s=f"{seconds:.3g}", measured_s=f"{measured:.3g}",
                                 ratio=f"{measured / seconds:.2f}"))
                print(json.dumps(rows[-1]), flush=True)
    solver.clear_cache()
    return rows


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite deadline [ARGS]``, or its
    alias ``python -m meicp.bench.deadline [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--patterns", nargs="+", default=list(PATTERNS), choices=PATTERNS)
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--limits", type=float, nargs="+", default=list(LIMITS))
    ap.add_argument("--functions", nargs="+", default=list(FUNCTIONS), choices=FUNCTIONS)
    ap.add_argument("--out", default=None, help="folder for rows.jsonl and table.md")
    ap.add_argument("--calibrate", action="store_true",
                    help="predicted against measured factorisations instead")
    ap.add_argument("--calibrate-builds", action="store_true",
                    help="predicted against measured IPOPT builds instead")
    ap.add_argument("--summarise", nargs="+", metavar="ROWS", default=None,
                    help="the tables of rows.jsonl files instead (a cell measured again in a "
                         "later file replaces the earlier measurement)")
    args = ap.parse_args(argv)
    if args.summarise:
        cells: dict[tuple, dict[str, Any]] = {}
        for name in args.summarise:
            for line in Path(name).read_text().splitlines():
                r = json.loads(line)
                cells[(r["pattern"], r["n"], r["function"], float(r["T"]))] = r
        rows = list(cells.values())
        print(table(rows, COLUMNS) + "\n\n" + summary(rows))
        return
    if args.calibrate or args.calibrate_builds:
        rows = (calibrate if args.calibrate else calibrate_builds)(args.patterns, args.sizes)
        print(table(rows, list(rows[0])))
        return
    rows = run(args.patterns, args.sizes, args.limits, args.functions, args.out)
    text = table(rows, COLUMNS)
    print(text)
    print(summary(rows))
    if args.out:
        (Path(args.out) / "table.md").write_text(text + "\n")
        (Path(args.out) / "summary.md").write_text(summary(rows) + "\n")


if __name__ == "__main__":
    main(prog="python -m meicp.bench.deadline")
