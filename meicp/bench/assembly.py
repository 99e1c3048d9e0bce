"""Assembly benchmark: bonds + layout + A + K + C + M against cKDTree.query_pairs alone.

    python -m meicp.bench.assembly [--sizes 10000 100000 1000000] [--kinds random lattice]
                                   [--repeats 3] [--clock process] [--numpy]
    python -m meicp.bench.assembly --parts | --memory | --cache | --first-call
    python -m meicp.bench.assembly --public [--sizes 200000 1000000] [--repeats 5] [--clock wall]

Two point kinds, radius 1.5 (unit mean spacing): ``random``, uniform points
``rng.random((N, 2)) * sqrt(N)`` (about 7 in-range neighbours on average, 28 % of the nodes with
more than 8, so over half the pairs are contested by the reduction), and ``lattice``, a
jittered square lattice (jitter 0.2: 8 neighbours, none contested). Each figure is the median
of ``repeats`` runs after one warm-up, as a ratio to ``cKDTree(points).query_pairs(radius,
output_type="ndarray")`` (default tree, build included) on the same points, timed in the same
run before and after the steps: the bonds (pairs and reduction), the shared CSR
layout (BondGraph), then A, K, C (viscosity) and M. ``assembly`` is bonds + layout + A + K + M
(issue 15's measure), ``total`` adds C. The write-only floor is the time to fill the output
arrays (three CSR data arrays and one shared column-index array) in fresh memory with a
constant: no assembly can be faster. The bytes per bond count each distinct buffer of A, K, C
and M once (the three bond matrices share their index arrays). ``--numpy`` runs the numpy
paths even when numba is installed; ``--clock process`` (the default) counts this process's CPU
time, steadier than wall time on a shared machine for this single-threaded work. ``--memory``
reports instead the peak resident memory (VmHWM) of a fresh process that builds the bonds, the
graph and A, K, M, per bond; ``--cache`` what the documented functions' shared BondGraph saves;
``--first-call`` numba's start-up cost; ``--parts`` the steps of the reduction.

``--public`` is issue 22's measure: the documented functions as a user calls them, bonds +
adjacency_matrix + stiffness_matrix + mass_matrix of random points, against query_pairs of the
same points, the two timed alternately in each of ``repeats`` rounds (medians; numba warm, the
graph cache emptied before each round), and then each in a fresh process, once: the one-shot
cost, numba's import and cache load included.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from .. import assembly
from .._parser import study_parser
from .._text import header, row
from ..assembly import BondGraph, bonds, jittered_lattice, mass_matrix, pair_constants
from . import timed

CLOCKS = {"wall": time.perf_counter, "process": time.process_time}
RADIUS = 1.5


def points_of(kind: str, n: int) -> np.ndarray:
    """The benchmark's point sets: uniform random points at unit density, or a jittered lattice."""
    if kind == "random":
        return np.random.default_rng(0).random((n, 2)) * np.sqrt(n)
    if kind == "lattice":
        side = int(round(np.sqrt(n)))
        return jittered_lattice(side, side, 1.0, 0.2, seed=0)
    raise ValueError(f"unknown point kind {kind!r}: random or lattice")


def run(sizes=(10_000, 100_000, 1_000_000), kinds=("random", "lattice"), repeats=3,
        clock="process", numpy_only=False):
    tick = CLOCKS[clock]
    saved = assembly._bonding.COMPILED_FROM
    if numpy_only:
        assembly._bonding.COMPILED_FROM = np.iinfo(np.int64).max
    try:
        rows = []
        for n in sizes:
            for kind in kinds:
                rows.append(_row(kind, points_of(kind, n), repeats, tick))
    finally:
        assembly._bonding.COMPILED_FROM = saved
    return rows


def _row(kind, pts, repeats, tick):
    b = bonds(pts, RADIUS)
    # two materials (lower half B), so that K and C carry one constant per bond
    labels = (pts[:, 1] < np.median(pts[:, 1])).astype(int)
    k = pair_constants(labels, b, 1.0, 1e-2)
    mu = pair_constants(labels, b, 1e3, 1.0)
    g = BondGraph(pts, b)
    masses = np.ones(len(pts))
    mats = (g.adjacency(), g.stiffness(k), g.viscosity(mu), mass_matrix(masses))
    steps = dict(
        pairs=lambda: cKDTree(pts).query_pairs(RADIUS, output_type="ndarray"),
        bonds=lambda: bonds(pts, RADIUS),
        layout=lambda: BondGraph(pts, b),
        A=g.adjacency,
        K=lambda: g.stiffness(k),
        C=lambda: g.viscosity(mu),
        M=lambda: mass_matrix(masses),
        # the floor: writing the output arrays once into fresh memory, nothing computed
        floor=lambda: [np.full(M.nnz, 1.0) for M in mats[:3]] +
                      [np.full(mats[0].nnz, 1, dtype=mats[0].indices.dtype)])
    # each step repeated back to back after a warm-up (bench.timed), so that its memory is
    # reused and first-touch page faults, which virtual machines make large and erratic, stay
    # out of the figures; query_pairs is timed before and after the steps, which evens out a
    # drift in the machine's load
    seconds = {name: [] for name in steps}
    for name, fn in list(steps.items()) + [("pairs", steps["pairs"])]:
        seconds[name] += [timed(fn, 1, warmup=k == 0, clock=tick)[0] for k in range(repeats)]
    t = {name: float(np.median(v)) for name, v in seconds.items()}
    parts = ["bonds", "layout", "A", "K", "C", "M"]
    ratio = {name: t[name] / t["pairs"] for name in parts + ["floor"]}
    ratio["assembly"] = sum(ratio[p] for p in parts if p != "C")
    ratio["total"] = sum(ratio[p] for p in parts)
    buffers = {a.__array_interface__["data"][0]: a.nbytes
               for M in mats for a in (M.data, M.indices, M.indptr)}
    loops = "compiled" if assembly._bonding.compiled_loops(len(pts)) is not None else "numpy"
    return dict(kind=kind, points=len(pts), bonds=len(b), loops=loops,
                pairs_s=t["pairs"], ratio=ratio,
                bytes_per_bond=sum(buffers.values()) / len(b))


def table(rows) -> str:
    parts = ["bonds", "layout", "A", "K", "C", "M"]
    lines = [header(["points", "kind", "bonds", "loops", "query_pairs (s)",
                     *(f"{p} / qp" for p in parts),
                     "assembly / qp", "total / qp", "write-only floor / qp",
                     "matrix bytes per bond"])]
    for r in rows:
        x = r["ratio"]
        lines.append(row([f"{r['points']:,}", r["kind"], f"{r['bonds']:,}", r["loops"],
                          f"{r['pairs_s']:.3f}",
                          *(f"{x[p]:.2f}" for p in parts), f"**{x['assembly']:.2f}**",
                          f"{x['total']:.2f}",
                          f"{x['floor']:.2f}", f"{r['bytes_per_bond']:.0f}"]))
    return "\n".join(lines)


_MEMORY_CHILD = """
import json, sys
import numpy as np
from meicp import assembly
from meicp.bench.assembly import RADIUS, points_of
kind, n, numpy_only = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
if numpy_only:
    assembly._bonding.COMPILED_FROM = np.iinfo(np.int64).max
pts = points_of(kind, n)
if assembly._bonding.compiled_loops(n) is not None:  # numba's own memory (about 100 MB) is not
    saved, assembly._bonding.COMPILED_FROM = assembly._bonding.COMPILED_FROM, 0  # the model's: load
    tiny = assembly.lattice(4, 4)                                             # the loops first
    assembly.BondGraph(tiny, assembly.bonds(tiny, RADIUS))
    assembly._bonding.COMPILED_FROM = saved
def vmhwm():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM"))
before = vmhwm()
b = assembly.bonds(pts, RADIUS)
g = assembly.BondGraph(pts, b)
mats = g.adjacency(), g.stiffness(1.0), assembly.mass_matrix(np.ones(n))
print(json.dumps(dict(bonds=len(b), before=before, peak=vmhwm())))
"""


def memory(sizes=(100_000, 1_000_000), kinds=("random", "lattice"), numpy_only=False):
    """Peak resident memory (VmHWM, Linux) of a fresh process building bonds, graph, A, K and M,
    above its peak after making the points (and importing numba when it is used), per bond."""
    rows = []
    for n in sizes:
        for kind in kinds:
            out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, kind, str(n),
                                  str(int(numpy_only))],
                                 check=True, capture_output=True, text=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            rows.append(dict(kind=kind, points=n, bonds=r["bonds"], peak_mb=r["peak"] / 2**20,
                             per_bond=(r["peak"] - r["before"]) / r["bonds"]))
    return rows


def memory_table(rows) -> str:
    lines = [header(["points", "kind", "bonds", "peak RSS (MB)",
                     "bytes per bond above the points"])]
    lines += [row([f"{r['points']:,}", r["kind"], f"{r['bonds']:,}", f"{r['peak_mb']:.0f}",
                   f"{r['per_bond']:.0f}"])
              for r in rows]
    return "\n".join(lines)


def parts(sizes=(200_000, 1_000_000), kind="random", repeats=3, clock="process"):
    """The steps of bonds(), each as a ratio to the default tree's query_pairs: the pair search
    (bonds' own tree), the sort of the contested pairs, the reduction by the compiled loop and by
    the numpy rounds (same order, same answer), and the lexicographic output."""
    tick = CLOCKS[clock]
    rows = []
    for n in sizes:
        pts = points_of(kind, n)
        loops = assembly._bonding.compiled_loops(n)
        median = lambda fn: timed(fn, repeats, clock=tick)[0]  # noqa: E731
        q = median(lambda: cKDTree(pts).query_pairs(RADIUS, output_type="ndarray"))
        P = assembly.in_range_pairs(pts, RADIUS)
        i, j = P.T.copy()
        L = np.hypot(pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1])
        over = np.bincount(P.ravel(), minlength=n) > 8
        c = np.flatnonzero(over[i] | over[j])
        order = c[assembly._bonding.shortest_first(i[c], j[c], L[c], RADIUS)]
        a, b = i[order], j[order]
        step = dict(kind=kind, points=n, pairs=len(P), contested=len(c) / len(P), qp_s=q,
                   search=median(lambda: assembly.in_range_pairs(pts, RADIUS)) / q,
                   sort=median(lambda: assembly._bonding.shortest_first(
                       i[c], j[c], L[c], RADIUS)) / q,
                   rounds=median(lambda: assembly._bonding.greedy_rounds(a, b, 8)) / q,
                   compiled=np.nan, output=np.nan)
        if loops is not None:
            keep = np.ones(len(P), dtype=bool)
            keep[order] = loops.greedy_in_order(n, a, b, 8)
            step["compiled"] = median(lambda: loops.greedy_in_order(n, a, b, 8)) / q
            step["output"] = median(lambda: loops.lexicographic_rows(n, i, j, keep)) / q
        rows.append(step)
    lines = [header(["points", "kind", "pairs", "contested", "pair search / qp", "sort / qp",
                     "compiled loop / qp", "numpy rounds / qp", "lexicographic output / qp"])]
    lines += [row([f"{r['points']:,}", r["kind"], f"{r['pairs']:,}", f"{r['contested']:.0%}",
                   f"{r['search']:.2f}",
                   f"{r['sort']:.2f}", f"{r['compiled']:.3f}", f"{r['rounds']:.2f}",
                   f"{r['output']:.2f}"])
              for r in rows]
    return "\n".join(lines)


_TINY = (np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0, 1]]))


def public_calls(pts):
    """bonds + adjacency_matrix + stiffness_matrix (one material: k = 1) + mass_matrix, as a
    user calls them (the graph cache holding another model first, so that adjacency_matrix
    lays the graph out)."""
    assembly.adjacency_matrix(*_TINY)
    b = bonds(pts, RADIUS)
    return (assembly.adjacency_matrix(pts, b), assembly.stiffness_matrix(pts, b, 1.0),
            mass_matrix(np.ones(len(pts))))


def query_pairs(pts):
    return cKDTree(pts).query_pairs(RADIUS, output_type="ndarray")


def public(sizes=(200_000, 1_000_000), repeats=5, clock="wall"):
    """Issue 22's measure (module docstring): (points, bonds, median seconds of query_pairs
    and of the four calls, their ratio, the fresh-process seconds of each and their ratio)."""
    tick = CLOCKS[clock]
    rows = []
    for n in sizes:
        pts = points_of("random", n)
        public_calls(pts)                                        # numba warm
        t_qp, t_calls = [], []
        for _ in range(repeats):
            t = tick()
            query_pairs(pts)
            t_qp.append(tick() - t)
            t = tick()
            public_calls(pts)
            t_calls.append(tick() - t)
        fresh = subprocess.run([sys.executable, "-c", _PUBLIC_CHILD.format(n=n, clock=clock)],
                               check=True, capture_output=True, text=True).stdout.split()
        qp, calls = float(np.median(t_qp)), float(np.median(t_calls))
        rows.append(dict(points=n, qp_s=qp, calls_s=calls, ratio=calls / qp,
                         fresh_qp_s=float(fresh[0]), fresh_calls_s=float(fresh[1]),
                         fresh_ratio=float(fresh[1]) / float(fresh[0]), clock=clock,
                         loops="compiled" if assembly._bonding.compiled_loops(n) else "numpy"))
    return rows


_PUBLIC_CHILD = """
import time
from meicp.bench import assembly as bench
tick = bench.CLOCKS["{clock}"]
pts = bench.points_of("random", {n})
t = tick(); bench.query_pairs(pts); qp = tick() - t
t = tick(); bench.public_calls(pts); calls = tick() - t
print(qp, calls)
"""


def public_table(rows) -> str:
    lines = [header(["points", "loops", "clock", "query_pairs (s)", "the four calls (s)",
                     "ratio", "fresh process: query_pairs (s)", "fresh process: the four "
                     "calls (s)", "fresh ratio"])]
    lines += [row([f"{r['points']:,}", r["loops"], r["clock"], f"{r['qp_s']:.3f}",
                   f"{r['calls_s']:.3f}", f"**{r['ratio']:.2f}**", f"{r['fresh_qp_s']:.3f}",
                   f"{r['fresh_calls_s']:.3f}", f"{r['fresh_ratio']:.2f}"]) for r in rows]
    return "\n".join(lines)


def cache(sizes=(100_000, 1_000_000), kind="random", repeats=3, clock="process"):
    """A, K, C and G through the documented functions, which share one cached BondGraph,
    against the same four calls each building its own graph (the behaviour before the cache)."""
    tick = CLOCKS[clock]
    rows = []
    for n in sizes:
        pts = points_of(kind, n)
        b = bonds(pts, RADIUS)
        k, mu, forces = 1.0, 1.0, np.full(len(b), -1e-3)
        tiny_pts, tiny_b = np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0, 1]])

        def documented():
            # evicts pts' graph: the next call lays it out
            assembly.adjacency_matrix(tiny_pts, tiny_b)
            return (assembly.adjacency_matrix(pts, b), assembly.stiffness_matrix(pts, b, k),
                    assembly.viscosity_matrix(pts, b, mu),
                    assembly.geometric_stiffness(pts, b, forces))

        def one_graph_each():
            return (BondGraph(pts, b).adjacency(), BondGraph(pts, b).stiffness(k),
                    BondGraph(pts, b).viscosity(mu), BondGraph(pts, b).geometric(forces))
        t_doc = timed(documented, repeats, clock=tick)[0]
        t_each = timed(one_graph_each, repeats, clock=tick)[0]
        rows.append(dict(kind=kind, points=n, bonds=len(b), cached_s=t_doc, uncached_s=t_each))
    return rows


def cache_table(rows) -> str:
    lines = [header(["points", "kind", "A, K, C, G with one cached graph (s)",
                     "a graph per call (s)", "saved"])]
    lines += [row([f"{r['points']:,}", r["kind"], f"{r['cached_s']:.2f}", f"{r['uncached_s']:.2f}",
                   f"{1 - r['cached_s'] / r['uncached_s']:.0%}"]) for r in rows]
    return "\n".join(lines)


_FIRST_CALL_CHILD = """
import sys, time
import numpy as np
from meicp import assembly
assembly._bonding.COMPILED_FROM = 0
pts = np.random.default_rng(0).random((100_000, 2)) * np.sqrt(100_000)
ticks = [time.process_time()]
for _ in range(2):
    assembly.BondGraph(pts, assembly.bonds(pts, 1.5))
    ticks.append(time.process_time())
print(ticks[1] - ticks[0], ticks[2] - ticks[1])
"""


def first_call():
    """CPU seconds of the first and second bonds + BondGraph of 10⁵ random points in a fresh
    process through the compiled loops: with numba's disk cache cold (an empty NUMBA_CACHE_DIR:
    it compiles), then warm. The first call's excess over the second is numba's start-up."""
    import os
    import tempfile
    rows = []
    with tempfile.TemporaryDirectory() as cache_dir:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
        for state in ("cold", "warm", "warm"):
            out = subprocess.run([sys.executable, "-c", _FIRST_CALL_CHILD], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            rows.append((state, float(out[0]), float(out[1])))
    lines = [header(["numba cache", "first call (CPU s)", "second call (CPU s)"])]
    lines += [row([state, f"{a:.2f}", f"{b:.2f}"]) for state, a, b in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """The study from the command line: ``meicp bench --suite assembly [ARGS]``, or its
    alias ``python -m meicp.bench.assembly [ARGS]``."""
    ap = study_parser(__doc__, prog)
    ap.add_argument("--sizes", type=int, nargs="+", default=None,
                    help="point counts (default 10⁴ 10⁵ 10⁶; 10⁵ 10⁶ with --memory)")
    ap.add_argument("--kinds", nargs="+", choices=["random", "lattice"],
                    default=["random", "lattice"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="process")
    ap.add_argument("--numpy", action="store_true",
                    help="the numpy paths even when numba is installed")
    ap.add_argument("--memory", action="store_true", help="peak memory per bond instead of times")
    ap.add_argument("--cache", action="store_true",
                    help="what the documented functions' shared graph saves (random points)")
    ap.add_argument("--first-call", action="store_true",
                    help="numba's first-call cost in a fresh process, cache cold and warm")
    ap.add_argument("--parts", action="store_true", help="the steps of bonds() (random points)")
    ap.add_argument("--public", action="store_true",
                    help="issue 22's measure: the documented calls against query_pairs, "
                         "interleaved, then once in a fresh process")
    args = ap.parse_args(argv)
    if args.public:
        print(public_table(public(args.sizes or [200_000, 1_000_000], args.repeats,
                                  args.clock)))
    elif args.parts:
        print(parts(args.sizes or [200_000, 1_000_000], repeats=args.repeats, clock=args.clock))
    elif args.first_call:
        print(first_call())
    elif args.cache:
        print(cache_table(cache(args.sizes or [100_000, 1_000_000], repeats=args.repeats,
                                clock=args.clock)))
    elif args.memory:
        print(memory_table(memory(args.sizes or [100_000, 1_000_000], args.kinds, args.numpy)))
    else:
        print(table(run(args.sizes or [10_000, 100_000, 1_000_000], args.kinds, args.repeats,
                        args.clock, args.numpy)))


if __name__ == "__main__":
    main(prog="python -m meicp.bench.assembly")
