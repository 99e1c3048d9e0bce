"""The grid search of the pairs in range (meicp.assembly._compiled.grid_search, used on large
models with numba) finds exactly cKDTree.query_pairs' pairs, ties at the radius included, and
hands very spread-out point sets to the KD-tree."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from meicp.assembly import _bonding as bonding
from meicp.assembly import bonds, in_range_pairs, jittered_lattice, lattice

pytest.importorskip("numba", reason="the grid search is one of the compiled loops (meicp[fast])")


@pytest.fixture
def compiled(monkeypatch):
    monkeypatch.setattr(bonding, "COMPILED_FROM", 0)
    assert bonding.compiled_loops(10) is not None


def test_the_grid_finds_the_kd_trees_pairs(compiled):
    rng = np.random.default_rng(3)
    sets = [(rng.random((3000, 2)) * 50, 1.5), (lattice(40, 30), 1.0), (lattice(40, 30), 2.0),
            (lattice(25, 25, 0.1), 0.2), (jittered_lattice(30, 30, 1.0, 0.2, seed=1), 1.5),
            (np.round(rng.random((800, 2)) * 20, 1), np.sqrt(2.0)),   # many exact ties
            (rng.random((500, 2)) * 1e-3, 1.0)]                      # one cell holds them all
    for pts, radius in sets:
        ours = in_range_pairs(pts, radius)
        assert np.all(ours[:, 0] < ours[:, 1])
        assert {tuple(p) for p in ours.tolist()} == cKDTree(pts).query_pairs(radius)
        assert len(np.unique(ours, axis=0)) == len(ours)


def test_spread_out_points_take_the_kd_tree(compiled, monkeypatch):
    rng = np.random.default_rng(4)
    pts = np.vstack([rng.random((200, 2)) * 10, [[1e6, 1e6]]])      # one far outlier
    calls = []
    grid = bonding._compiled_module().grid_search
    monkeypatch.setattr(bonding._compiled_module(), "grid_search",
                        lambda *a: calls.append(grid(*a)) or calls[-1])
    ours = in_range_pairs(pts, 1.5)
    assert calls and not calls[0][0]                                  # the grid refused
    assert {tuple(p) for p in ours.tolist()} == cKDTree(pts).query_pairs(1.5)


def test_bonds_are_the_same_through_the_grid(monkeypatch):
    pts = np.random.default_rng(5).random((20_000, 2)) * np.sqrt(20_000)
    monkeypatch.setattr(bonding, "COMPILED_FROM", 2**62)
    by_tree = bonds(pts, 1.5)
    monkeypatch.setattr(bonding, "COMPILED_FROM", 0)
    assert np.array_equal(bonds(pts, 1.5), by_tree)


def test_the_radix_argsort_orders_as_numpy_does():
    from meicp.assembly import _compiled
    rng = np.random.default_rng(6)
    for values in (rng.random(5000) * 1.5 + 1e-9, np.round(rng.random(3000), 2) + 0.5,
                   np.full(10, 0.7), np.array([1.0]), 10.0 ** rng.uniform(-300, 300, 2000)):
        order = _compiled.argsort_positive(values)
        assert np.array_equal(order, np.argsort(values, kind="stable"))


def test_the_compiled_graph_refuses_bad_bonds_as_the_numpy_one_does(monkeypatch):
    import meicp
    from meicp.assembly import BondGraph
    pts = lattice(4, 3)
    good = bonds(pts, 1.5)
    cases = [(np.vstack([good, [[0, 99]]]), "must lie in"), (np.vstack([good, [[5, 5]]]),
                                                             "to itself"),
             (good, "coincide")]
    for threshold in (2**62, 0):
        monkeypatch.setattr(bonding, "COMPILED_FROM", threshold)
        for b, words in cases:
            p = pts.copy()
            if words == "coincide":
                p[good[3, 1]] = p[good[3, 0]]
            with pytest.raises(meicp.InputError, match=words):
                BondGraph(p, b)
        g = BondGraph(pts, good)
        assert g.order is None and np.array_equal(g.i, good[:, 0])
