"""The bond graph (seed Figure 1): every pair within range, reduced to at most 8 bonds per node.

Reduction rule (deterministic): in-range pairs are taken shortest first, lengths compared as
round(L/radius, 12) so that lattice ties are exact, ties broken by the indices (i, j); a pair
becomes a bond when both its ends still have fewer than ``max_bonds`` bonds. The result is
maximal: every dropped pair has an end that already had ``max_bonds``.

Only contested pairs, those touching a node with more than ``max_bonds`` in-range pairs, are
ranked: a node with fewer pairs never refuses one, so the others are bonds in any order. The
contested pairs are sorted once by length (``np.argsort``; runs of equal rounded length are then
re-sorted by (i, j)) and taken in that order by one of two exact implementations of the rule:

- with numba (``pip install "meicp[fast]"``) and at least ``COMPILED_FROM`` points, the
  sequential loop itself, compiled (meicp.assembly._compiled);
- otherwise vectorised rounds that give exactly the sequential answer (greedy_rounds).

Why both (``python -m meicp.bench.assembly --parts``: ratios to ``cKDTree.query_pairs`` on
2·10⁵ and 10⁶ random points, where 55 % of the pairs are contested): after the sort (0.25–0.4×)
the compiled loop takes 0.02–0.03×, the rounds 0.9–1.3× (a sort grouping the pairs by node, then
passes over the shrinking undecided set), which would put the whole assembly over its 3×
budget. But numba's first call in a fresh process costs about 0.4 s of CPU even from its disk
cache (2.2 s when it must compile; ``--first-call``), more than the rounds take on the models
below ``COMPILED_FROM`` points, and numba may be missing (it lags new Python and NumPy
releases), so the rounds stay as the small-model and no-numba path. Both are held to the same
bits by the tests.

The pairs in range come, on the models that take the compiled loops, from a grid of cells a
little wider than the radius (each cell against itself and four neighbours, the pairs' lengths
and the contested set found in the same pass: 0.22× query_pairs on 10⁶ random points, where the
tree below takes 0.66×); otherwise from a KD-tree built with
sliding-midpoint splits (``balanced_tree=False``, ``compact_nodes=False``), which finds the same
pairs as the default median-split tree in 0.6–0.75 of its time, build plus query. All three
keep a pair when (x_i − x_j)² + (y_i − y_j)² <= radius², query_pairs' test; the order in which
they come does not matter (the reduction sorts them, the output is lexicographic).
"""
from __future__ import annotations

import functools
import logging

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from .._errors import InputError
from ._points import check_points

logger = logging.getLogger("meicp")

#: Models of at least this many points use the compiled loops when numba is installed. Smaller
#: ones take the numpy paths: at 5·10⁴ random points those build the bonds and the graph in
#: about 0.1 s, the compiled loops in 0.05 s, but numba's first call in a fresh process costs
#: about 0.4 s of CPU even from its disk cache (2.2 s when it must compile), which a small model
#: (every scene, the CLI, the tests) should not pay.
COMPILED_FROM = 50_000
#: the grid search takes point sets whose bounding box holds at most this many cells of side
#: ``radius`` per point (the seed's rule, 1.5 at unit density: 0.44); sparser sets (a few far
#: outliers stretch the box) take the KD-tree
GRID_CELLS = 8


def compiled_loops(n_points: int):
    """meicp.assembly._compiled when numba is installed (and not disabled) and the model has at
    least COMPILED_FROM points; None otherwise, and the caller runs its numpy path."""
    return _compiled_module() if n_points >= COMPILED_FROM else None


@functools.cache
def _compiled_module():
    try:
        import numba
    except ImportError:
        return None
    if numba.config.DISABLE_JIT:  # the loops would run as Python: far slower than numpy
        return None
    try:
        from . import _compiled as compiled
    except (RuntimeError, OSError) as exc:  # numba found no writable cache directory
        logger.warning("meicp: the compiled assembly loops are not used (%s); set NUMBA_CACHE_DIR "
                       "to a writable directory to use them", exc)
        return None
    return compiled


def in_range_pairs(points: ArrayLike, radius: float) -> np.ndarray:
    """All pairs (i, j), i < j, at most ``radius`` apart (seed Figure 1A), in no particular order.

    By a grid of cells on large models with the compiled loops (the module docstring), else by
    KD-tree; both decide (x_i − x_j)² + (y_i − y_j)² <= radius², the same pairs.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    radius : float
        The largest distance of a pair, in the points' length unit (> 0).

    Returns
    -------
    ndarray of int
        The pairs, (p, 2), i < j per row.

    Raises
    ------
    InputError
        Bad points, or a radius that is not positive and finite.
    """
    pts = check_points(points)
    if not (np.isfinite(radius) and radius > 0):
        raise InputError(f"radius must be a positive finite number, got {radius}.")
    loops = compiled_loops(pts.shape[0])
    if loops is not None:
        found, i, j, _, _ = loops.grid_search(np.ascontiguousarray(pts[:, 0]),
                                              np.ascontiguousarray(pts[:, 1]), float(radius),
                                              GRID_CELLS * pts.shape[0], -1)
        if found:
            return np.stack([i, j], axis=1)
    return _tree_pairs(pts, radius)


def _tree_pairs(pts: np.ndarray, radius: float) -> np.ndarray:
    tree = cKDTree(pts, balanced_tree=False, compact_nodes=False)
    pairs = tree.query_pairs(float(radius), output_type="ndarray")
    return pairs.astype(np.int64, copy=False).reshape(-1, 2)


def shortest_first(i: np.ndarray, j: np.ndarray, length: np.ndarray, radius: float) -> np.ndarray:
    """The permutation that orders pairs by round(length/radius, 12), then i, then j.

    One argsort of the lengths (rounding is monotone, so it orders the rounded lengths too);
    only the runs of equal rounded length, lattice ties, are sorted again, by (i, j): so any
    order of equal lengths from the first sort gives the same result, and large inputs take
    the compiled radix sort (0.4 of np.argsort's time on 2·10⁶ lengths).
    """
    loops = compiled_loops(length.size)
    order = loops.argsort_positive(length) if loops is not None else np.argsort(length)
    rounded = np.round(length[order] / radius, 12)
    tie = rounded[1:] == rounded[:-1]
    if tie.any():
        in_run = np.zeros(order.size, dtype=bool)
        in_run[:-1] |= tie
        in_run[1:] |= tie
        at = np.flatnonzero(in_run)
        run = np.cumsum(np.concatenate(([True], ~tie)))[at]   # which run each tied pair is in
        tied = order[at]
        order[at] = tied[np.lexsort((j[tied], i[tied], run))]
    return order


def greedy_rounds(first: np.ndarray, second: np.ndarray, max_bonds: int) -> np.ndarray:
    """The sequential greedy rule (see greedy_reduction) in vectorised rounds, exactly.

    Each pair has two incidences, one at each end, grouped by node in the pairs' order. A round
    looks at the undecided pairs only: at an incidence, ``bonds_before`` counts the bonds already
    decided earlier at that node and ``undecided_before`` the undecided pairs earlier there. A
    pair is certainly kept when at both ends bonds_before + undecided_before < max_bonds, and
    certainly dropped when at an end bonds_before >= max_bonds; the first undecided pair always
    qualifies, so each round decides some. Decided pairs leave the lists (and add to the later
    incidences' bonds_before), so the rounds shrink: on point clouds each keeps about a quarter
    of the undecided pairs of the one before.
    """
    m = first.size
    node = np.concatenate([first, second])
    pair = np.concatenate([np.arange(m), np.arange(m)])
    by_node = np.argsort(node * m + pair)         # grouped by node, in the pairs' order
    node, pair = node[by_node], pair[by_node]
    bonds_before = np.zeros(node.size, dtype=np.int64)
    original = np.arange(m)                       # undecided pair -> its index in the input
    keep = np.zeros(m, dtype=bool)
    while pair.size:
        s = node.size
        group_start = np.flatnonzero(np.concatenate(([True], node[1:] != node[:-1])))
        start = np.repeat(group_start, np.diff(np.append(group_start, s)))
        undecided_before = np.arange(s) - start
        blocked = bonds_before + undecided_before >= max_bonds
        sure_in = np.bincount(pair[blocked], minlength=original.size) == 0
        sure_out = np.bincount(pair[bonds_before >= max_bonds], minlength=original.size) > 0
        keep[original[sure_in]] = True
        new_bond = sure_in[pair].astype(np.int64)
        done = np.cumsum(new_bond) - new_bond    # new bonds earlier in the list, then per node
        bonds_before += done - done[start]
        undecided = ~(sure_in | sure_out)
        stays = undecided[pair]
        renumber = np.cumsum(undecided) - 1
        node, pair, bonds_before = node[stays], renumber[pair[stays]], bonds_before[stays]
        original = original[undecided]
    return keep


def greedy_reduction(n: int, first: np.ndarray, second: np.ndarray, max_bonds: int) -> np.ndarray:
    """Kept mask of the pairs (first[e], second[e]), taken in the order given, each kept while both
    its ends have fewer than ``max_bonds`` kept pairs: compiled loop or numpy rounds."""
    loops = compiled_loops(n)
    if loops is not None:
        return loops.greedy_in_order(n, first, second, max_bonds)
    return greedy_rounds(first, second, max_bonds)


def bonds(points: ArrayLike, radius: float, max_bonds: int = 8) -> np.ndarray:
    """Bonds of the point model: (m, 2) int array, i < j per row, rows in lexicographic order.

    All pairs at most ``radius`` apart (:func:`in_range_pairs`), then the shortest-first greedy
    reduction to at most ``max_bonds`` bonds per node described in this module's docstring
    (seed Figure 1B).

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    radius : float
        Points at most this far apart are bonded before the reduction (in the points' length
        unit; about 1.5 mean spacings on a lattice with diagonals).
    max_bonds : int, optional
        The most bonds a point keeps (default 8).

    Returns
    -------
    ndarray of int
        The bonds, (m, 2), i < j per row, rows in lexicographic order.

    Raises
    ------
    InputError
        Bad points, radius or max_bonds; a radius that gives no bonds; coinciding points.
    """
    pts = check_points(points)
    if int(max_bonds) != max_bonds or max_bonds < 1:
        raise InputError(f"max_bonds must be a positive integer, got {max_bonds}.")
    max_bonds = int(max_bonds)
    n = pts.shape[0]
    x, y = pts[:, 0].copy(), pts[:, 1].copy()
    loops = compiled_loops(n)
    found = False
    if loops is not None:
        if not (np.isfinite(radius) and radius > 0):
            raise InputError(f"radius must be a positive finite number, got {radius}.")
        # the pairs with their lengths and the contested set, in one search
        found, i, j, length, contested = loops.grid_search(x, y, float(radius),
                                                           GRID_CELLS * n, max_bonds)
    if not found:
        pairs = in_range_pairs(pts, radius)
        i, j = pairs.T.copy()                 # contiguous columns: gathers below are faster
        length = np.hypot(x[j] - x[i], y[j] - y[i])
        over = (np.bincount(i, minlength=n) + np.bincount(j, minlength=n)) > max_bonds
        contested = np.flatnonzero(over[i] | over[j])
    if i.size == 0:
        if pts.shape[0] < 2:
            raise InputError("a single point has no bonds: the model needs at least two points.")
        d, _ = cKDTree(pts).query(pts, k=2)
        raise InputError(f"radius {radius:g} gives no bonds: the closest pair of points is "
                         f"{d[:, 1].min():.3g} apart; use a radius larger than that "
                         f"(about 1.5× the mean spacing {d[:, 1].mean():.3g}).")
    if np.any(length == 0.0):
        k = int(np.argmax(length == 0.0))
        raise InputError(f"points {i[k]} and {j[k]} coincide: a bond needs two distinct points; "
                         "remove duplicate points.")
    keep = np.ones(i.size, dtype=bool)
    if contested.size:
        order = contested[shortest_first(i[contested], j[contested], length[contested], radius)]
        keep[order] = greedy_reduction(n, i[order], j[order], max_bonds)
    if loops is not None:
        return loops.lexicographic_rows(n, i, j, keep)
    key = np.sort(i[keep] * n + j[keep])
    first = key // n
    return np.stack([first, key - first * n], axis=1)


def degrees(n: int, bond_array: ArrayLike) -> np.ndarray:
    """Number of bonds at each of the n points.

    Parameters
    ----------
    n : int
        The number of points.
    bond_array : array_like of int
        The bonds, (m, 2).

    Returns
    -------
    ndarray of int
        The degree of each point, (n,).
    """

    b = np.asarray(bond_array, dtype=np.int64).reshape(-1, 2)
    return np.bincount(b.ravel(), minlength=n)
