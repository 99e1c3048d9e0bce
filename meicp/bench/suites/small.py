"""Suite "small" of `meicp bench`: solve(), solve_batch() and one dense eigh against n, on every
public instance and the random families (small.md, small.png).

    meicp bench --suite small --out DIR [--quick]

Problems: the 48 public instances (meicp.peer) and, at n = 5, 10, 20, 50, 100, 200, 400, 800,
``PER_SIZE`` seeded problems of each random family (meicp.instances): "symmetric" (A symmetric,
B positive definite, every index in the cone), "mixed" (the same with a quarter of the indices
free) and "nonsymmetric" (A = S + W, W skew, B positive definite, a quarter free). Per problem,
interleaved repeat by repeat so that the machine's load falls on all alike:

- ``eigh``: one dense eigensolve of the same pencil, every eigenpair (scipy.linalg.eigh(A, B) of
  the densified pencil; scipy.linalg.eig for a nonsymmetric one), BLAS on one thread;
- ``solve``: ``meicp.solve(problem)`` as a user calls it (method "auto", tol 1e-10);
- ``solve_batch``: ``meicp.solve_batch`` of fresh copies of the problems of one family and size
  (of ``COPIES`` copies of a public instance), per problem;
- ``solve (ordinary path)``: at n ≤ 100, a loop over solve() with the lean path and the
  compiled kernels off: what solve() cost before them (and still costs until the kernels pay).

A subset (the rows one change touches) is measured by the same functions from the command line
(meicp.bench.small), its table printed and written to DIR/small.md when --out is given:

    python -m meicp.bench.small [--families F ...] [--sizes N ...] [--names NAME ...]
        [--throughput COUNT] [--out DIR]

Seconds are medians of the repeats after a warm-up (wall clock; the CPU seconds beside). The
compiled kernels are loaded before the first measurement (a session that solves many small
problems has them: meicp._compiled); their cost in a fresh process is measured on its own, in a
subprocess ("first call"). The goal of issue 22 is solve ≤ max(3·eigh, 1 ms) per problem;
``throughput`` times solve_batch on 10⁴ problems of n = 20 (10³ with --quick).
"""
from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial
from typing import TypeVar

import numpy as np
import scipy.linalg as sla

from ... import _compiled as compiled
from ... import _lean as lean
from ... import instances as random_problems
from ... import peer
from ..._batch import solve_batch
from ..._linalg import dense
from ..._problem import MEiCP
from ..._solve import solve
from ..._text import table
from ..measure import Row, nnz

SIZES = (5, 10, 20, 50, 100, 200, 400, 800)
QUICK_SIZES = (5, 20, 50)
FAMILIES = ("symmetric", "mixed", "nonsymmetric")
#: seeded problems per family and size (fewer at the largest sizes), and copies of a public
#: instance in its solve_batch
PER_SIZE = {5: 16, 10: 16, 20: 16, 50: 16, 100: 8, 200: 4, 400: 2, 800: 1}
COPIES = 8
REPEATS, QUICK_REPEATS = 5, 3
#: the ordinary path is timed up to this size (it is what solve() cost before the lean path)
ORDINARY_MAX_N = 100
#: a problem whose solve takes longer than this is timed once after the warm-up
SLOW_SECONDS = 2.0
THROUGHPUT = (10_000, 20)
METHODS = ("eigh", "solve", "solve_batch", "solve (ordinary path)")
GOAL_FLOOR = 1e-3
T = TypeVar("T")


def family_problems(family: str, n: int, count: int, seed: int = 0) -> list[MEiCP]:
    """``count`` seeded problems of a random family at size n."""
    rng = np.random.default_rng([seed, n, FAMILIES.index(family)])
    if family == "symmetric":
        return [random_problems.symmetric(rng, n, 0) for _ in range(count)]
    if family == "mixed":
        return [random_problems.symmetric(rng, n, n // 4) for _ in range(count)]
    return [random_problems.nonsymmetric(rng, n, n // 4) for _ in range(count)]


def copies(problems: list[MEiCP]) -> list[MEiCP]:
    """Fresh copies (no cached checks): what a batch of new problems costs."""
    return [MEiCP(p.A, p.B, p.free, name=p.name, quadratic=p.quadratic,
                  near_null_space=p.near_null_space) for p in problems]


def eigensolve(p: MEiCP):
    """One dense eigensolve of the pencil, every pair: eigh when symmetric with B positive
    definite, else eig."""
    A, B = np.ascontiguousarray(dense(p.A)), np.ascontiguousarray(dense(p.B))
    if p.is_symmetric and p.B_is_spd:
        return lambda: sla.eigh(A, B)
    return lambda: sla.eig(A, B)


def _clocked(fn: Callable[[], T]) -> tuple[float, float, T]:
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - wall, time.process_time() - cpu, out


def _solve_each(problems: list[MEiCP]) -> list:
    return [solve(q) for q in problems]


class _OrdinaryPath:
    """solve() with the lean path and the compiled kernels off (the path before issue 22)."""

    def __enter__(self):
        self.saved = compiled._state["kernels"], lean.LEAN
        compiled._state["kernels"], lean.LEAN = None, {}

    def __exit__(self, *exc):
        compiled._state["kernels"], lean.LEAN = self.saved


def measure(name: str, family: str, problems: list[MEiCP], repeats: int,
            ordinary: bool) -> list[Row]:
    """The rows of one problem set (one public instance, or one family at one size):
    interleaved repeats of eigh, solve, solve_batch (and the ordinary path)."""
    from threadpoolctl import threadpool_limits
    p = problems[0]
    times: dict[str, list[tuple[float, float]]] = {m: [] for m in METHODS}
    eigs = [eigensolve(q) for q in problems]
    sols = [solve(q) for q in problems]                  # warm-up, and the answers
    slow = max(s.time for s in sols) > SLOW_SECONDS
    batch_in = [copies(problems) for _ in range(repeats + 1)]
    batch_out = solve_batch(batch_in[0])                 # warm-up
    if ordinary:
        with _OrdinaryPath():
            ordinary_in = [copies(problems) for _ in range(repeats + 1)]
            [solve(q) for q in ordinary_in[0]]
    rounds = 1 if slow else repeats
    for r in range(rounds):
        with threadpool_limits(limits=1, user_api="blas"):
            per = [_clocked(f)[:2] for f in eigs]
        times["eigh"].append(tuple(np.median(per, axis=0)))
        per = [_clocked(partial(solve, q))[:2] for q in problems]
        times["solve"].append(tuple(np.median(per, axis=0)))
        wall, cpu, batch_out = _clocked(partial(solve_batch, batch_in[r + 1]))
        times["solve_batch"].append((wall / len(problems), cpu / len(problems)))
        if ordinary:
            with _OrdinaryPath():
                wall, cpu, _ = _clocked(partial(_solve_each, ordinary_in[r + 1]))
            times["solve (ordinary path)"].append((wall / len(problems), cpu / len(problems)))
    rows = []
    for method, values in times.items():
        if not values:
            continue
        wall, cpu = np.median(np.array(values), axis=0)
        row = Row(name, family, p.n, nnz(p), method, 1e-10, True, seconds=float(wall),
                  cpu_seconds=float(cpu), repeats=rounds)
        if method in ("solve", "solve_batch"):
            out = sols if method == "solve" else batch_out
            row.success = all(s.success for s in out)
            row.residual = max(s.residual for s in out)
            row.lam, row.iterations = out[0].lam, out[0].nit
            row.certified = out[0].certified
            row.status = out[0].status if row.success else "stalled"
            same = all(a.lam == b.lam and np.array_equal(a.x, b.x) for a, b in zip(sols, out))
            row.message = (f"method {out[0].method}; " + ("batch answers equal solve()'s"
                           if same else "batch answers DIFFER from solve()'s"))[:160]
        rows.append(row)
    return rows


def public_sets(quick: bool) -> list[tuple[str, str, list[MEiCP]]]:
    if not peer.available():
        return []
    names = peer.names()
    if quick:
        names = ["RANDEICP_-1_1_50", "NEP_olm100", "RANDQEICP_0.05_50"]
    out = []
    for name in names:
        inst = peer.load(name)
        out.append((name, inst.family, [inst.problem] * COPIES))
    return out


def rows(methods, quick: bool, progress: bool = True, max_n: int | None = None,
         max_memory_gb: float = 8.0):
    """(row, None) per problem set and method, as each finishes (``methods``: not used; the
    suite measures solve()'s own choice)."""
    from tqdm import tqdm
    compiled.load()
    repeats = QUICK_REPEATS if quick else REPEATS
    sizes = [n for n in (QUICK_SIZES if quick else SIZES) if max_n is None or n <= max_n]
    sets = [(f"{fam} n={n}", fam, family_problems(fam, n, 4 if quick else PER_SIZE[n]))
            for fam in FAMILIES for n in sizes]
    sets += public_sets(quick)
    for name, family, problems in tqdm(sets, desc="small", disable=not progress):
        # a public instance's copies share its cached checks: solve_batch gets fresh ones
        for row in measure(name, family, problems, repeats,
                           ordinary=problems[0].n <= ORDINARY_MAX_N and family in FAMILIES):
            yield row, None
    yield throughput(*((1000, 20) if quick else THROUGHPUT)), None
    yield first_call(), None


def throughput(count: int, n: int) -> Row:
    """solve_batch on ``count`` fresh problems of the symmetric family at size n, once (after a
    warm-up on others)."""
    solve_batch(family_problems("symmetric", n, 50, seed=1))
    problems = family_problems("symmetric", n, count, seed=2)
    wall, cpu, sols = _clocked(lambda: solve_batch(problems))
    row = Row(f"{count} problems, n = {n}", "throughput", n, nnz(problems[0]), "solve_batch",
              1e-10, True, seconds=wall, cpu_seconds=cpu, repeats=1,
              success=all(s.success for s in sols), residual=max(s.residual for s in sols))
    row.message = f"{count} problems of the symmetric family in one solve_batch"
    return row


FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np, meicp
from meicp import instances
t1 = time.perf_counter()
p = instances.symmetric(np.random.default_rng(0), 20, 0)
meicp.{call}
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def first_call() -> Row:
    """A fresh process: seconds of ``import meicp``, then of its first solve_batch of one small
    problem (the compiled kernels loaded from numba's cache) against its first solve() (numpy
    code, the kernels not loaded)."""
    out = {}
    for label, call in (("solve", "solve(p)"), ("solve_batch", "solve_batch([p])")):
        run = subprocess.run([sys.executable, "-c", FIRST_CALL.format(call=call)],
                             capture_output=True, text=True, check=True)
        out[label] = [float(v) for v in run.stdout.split()]
    row = Row("first call in a fresh process", "first call", 20, 0, "solve_batch", 1e-10, True,
              seconds=out["solve_batch"][1], repeats=1, success=True)
    row.message = (f"import meicp {out['solve'][0]:.2f} s; first solve() {out['solve'][1]:.3f} s "
                   f"(numpy code); first solve_batch() {out['solve_batch'][1]:.3f} s (numba and "
                   "the kernels loaded from the cache)")
    return row


# -- the table and the figure ----------------------------------------------------------------
def _by_set(rows):
    """This suite's rows by problem set: a set it measured has a "solve" row (the other suites'
    baselines are named "eigh" too, and make no set of this table)."""
    sets: dict[str, dict[str, Row]] = {}
    for r in rows:
        if r.method in METHODS and r.family not in ("throughput", "first call"):
            sets.setdefault(r.instance, {})[r.method] = r
    return {name: members for name, members in sets.items() if "solve" in members}


def small_table(rows) -> str:
    """The ratio table: per problem set, eigh, solve, solve_batch and the ordinary path (ms,
    wall clock, CPU in parentheses), and solve against the goal max(3·eigh, 1 ms) on each
    clock; met when solved and within the goal on the CPU clock (the machine is shared: CPU
    time is the work done, wall time adds the waiting for a core)."""
    sets = _by_set(rows)
    lines, met, met_wall, batch_fast = [], 0, 0, []

    def ms(r: Row | None) -> str:
        return "-" if r is None else f"{1e3 * r.seconds:.3g} ({1e3 * r.cpu_seconds:.3g})"
    for name, m in sets.items():
        e, s, b = m.get("eigh"), m.get("solve"), m.get("solve_batch")
        if e is None or s is None:
            continue
        goal_wall = max(3 * e.seconds, GOAL_FLOOR)
        goal_cpu = max(3 * e.cpu_seconds, GOAL_FLOOR)
        ok = bool(s.success and s.cpu_seconds <= goal_cpu)
        met += ok
        met_wall += bool(s.success and s.seconds <= goal_wall)
        o = m.get("solve (ordinary path)")
        lines.append(dict(problems=name, n=s.n, method=s.message.split(";")[0][7:],
                          eigh_ms=ms(e), solve_ms=ms(s), solve_batch_ms=ms(b),
                          ordinary_ms=ms(o), solve_over_goal=f"{s.cpu_seconds / goal_cpu:.2f} "
                          f"({s.seconds / goal_wall:.2f} wall)", met="✓" if ok else "✗",
                          residual=f"{s.residual:.1e}",
                          batch="=" if b and "equal" in b.message else "≠"))
        if o and b and s.n <= 50:
            batch_fast.append((o.cpu_seconds / b.cpu_seconds, o.seconds / b.seconds))
    columns = ["problems", "n", "method", "eigh_ms", "solve_ms", "solve_batch_ms",
               "ordinary_ms", "solve_over_goal", "met", "residual", "batch"]
    extra = [r for r in rows if r.family in ("throughput", "first call")]
    notes = [f"{met} of {len(lines)} problem sets within the goal max(3·eigh, 1 ms) on the CPU "
             f"clock ({met_wall} on the wall clock)."]
    if batch_fast:
        cpu, wall = zip(*batch_fast)
        notes.append("solve_batch against a loop over solve() on the ordinary path, at n ≤ 50, "
                     f"per problem: {min(cpu):.0f}× to {max(cpu):.0f}× faster on the CPU clock "
                     f"({min(wall):.0f}× to {max(wall):.0f}× on the wall clock).")
    for r in extra:
        if r.family == "throughput":
            notes.append(f"{r.instance}: solve_batch {r.seconds:.2f} s wall, {r.cpu_seconds:.2f} s "
                         f"CPU, {'all solved' if r.success else 'NOT all solved'}.")
        else:
            notes.append(f"{r.instance}: {r.message}.")
    legend = ("Per problem set, medians after a warm-up, ms on the wall clock (CPU in "
              "parentheses): eigh, one dense eigensolve of the same pencil (every pair; eig when "
              "nonsymmetric); solve, meicp.solve(problem); solve_batch, per problem of one "
              "solve_batch of fresh copies; ordinary, per problem of a loop over solve() on fresh "
              "copies with the lean path and the compiled kernels off. solve_over_goal: solve / "
              "max(3·eigh, 1 ms) on the CPU clock (on the wall clock); met: solved and ≤ 1 on the "
              "CPU clock; batch: = when every batch answer equals solve()'s bit for bit.")
    return table(lines, columns) + "\n\n" + legend + "\n\n" + "\n".join(f"- {n}" for n in notes)


def rewrite(out) -> None:
    """small.md and small.png again from a run's results.json (without measuring)."""
    import json
    from dataclasses import fields
    from pathlib import Path
    names = {f.name for f in fields(Row)}
    data = json.loads((Path(out) / "results.json").read_text())["rows"]
    rows = [Row(**{k: v for k, v in d.items() if k in names}) for d in data]
    (Path(out) / "small.md").write_text(small_table(rows))
    plots(Path(out), rows, [], {})


def tables(rows, methods) -> dict[str, str]:
    if not _by_set(rows):
        return {}
    return {"small.md": small_table(rows)}


def plots(out, rows, methods, colors):
    sets = _by_set(rows)
    if not sets:
        return
    from matplotlib.figure import Figure

    from ...plot import save_figure
    fig = Figure(figsize=(10.5, 5.5), layout="tight")
    ax = fig.subplots()
    fam_colors = {f: f"C{k}" for k, f in enumerate(dict.fromkeys(
        r.family for m in sets.values() for r in m.values()))}
    styles = {"eigh": ("x", ":"), "solve": ("o", "-"), "solve_batch": ("s", "--")}
    for family, color in fam_colors.items():
        members = sorted((m for m in sets.values() if next(iter(m.values())).family == family),
                         key=lambda m: next(iter(m.values())).n)
        for method, (marker, line) in styles.items():
            pts = [(m[method].n, m[method].cpu_seconds) for m in members if method in m]
            if not pts:
                continue
            x, y = zip(*pts)
            random_family = family in FAMILIES
            ax.loglog(x, y, marker=marker, ls=line if random_family else "none", color=color,
                      mfc="none" if method == "solve_batch" else color, ms=5, lw=1)
    for family, color in fam_colors.items():
        ax.plot([], [], "o", color=color, label=family)
    for method, (marker, line) in styles.items():
        label = {"eigh": "one dense eigh of the pencil", "solve": "solve()",
                 "solve_batch": "solve_batch(), per problem"}[method]
        ax.plot([], [], marker=marker, ls=line, color="0.3", mfc="none"
                if method == "solve_batch" else "0.3", label=label)
    ax.axhline(GOAL_FLOOR, color="0.6", lw=0.8, ls="-.", label="1 ms")
    ax.set_xlabel("n (unknowns)")
    ax.set_ylabel("CPU seconds per problem (median)")
    ax.set_title("Small problems: solve() and solve_batch() against one dense eigh (CPU time)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, out / "small.png")



def subset(families: list[str], sizes: list[int], names: list[str],
           repeats: int = REPEATS) -> list[Row]:
    """The rows of the chosen random families at the chosen sizes and of the named public
    instances, measured as :func:`rows` measures them (the kernels loaded first)."""
    compiled.load()
    sets = [(f"{fam} n={n}", fam, family_problems(fam, n, PER_SIZE.get(n, 4)))
            for fam in families for n in sizes]
    for name in names:
        inst = peer.load(name)
        sets.append((name, inst.family, [inst.problem] * COPIES))
    out = []
    for name, family, problems in sets:
        out += measure(name, family, problems, repeats,
                       ordinary=problems[0].n <= ORDINARY_MAX_N and family in FAMILIES)
    return out
