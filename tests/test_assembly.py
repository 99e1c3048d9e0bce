"""The point model and its matrices against the seed's formulas and mechanics."""
import gc
import re
import sys
import weakref

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import meicp
from meicp import MEiCPError, scenes
from meicp.assembly import (
    BondGraph,
    Boundary,
    adjacency_matrix,
    bond_forces_from_strain,
    bonds,
    canonical_problem,
    degrees,
    geometric_stiffness,
    in_range_pairs,
    jittered_lattice,
    lattice,
    mass_matrix,
    mean_spacing,
    pair_constants,
    point_masses,
    random_points,
    stiffness_matrix,
    two_layers,
    viscosity_matrix,
)
from meicp.assembly import _bonding as bonding
from meicp.assembly import _matrices as matrices


def O(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c * c, c * s], [c * s, s * s]])


def angle(p, q):
    d = q - p
    return np.arctan2(d[1], d[0])


def test_adjacency_of_the_seed_4_node_cell_entry_by_entry():
    sc = scenes.build("seed-quad4")
    p = sc.points
    # the seed's angles (Figure 3): α 1–2, β 2–3, γ 1–3, θ 2–4, φ 3–4, δ 1–4 (1-based nodes)
    a, b, g, t, f, d = (angle(p[0], p[1]), angle(p[1], p[2]), angle(p[0], p[2]),
                        angle(p[1], p[3]), angle(p[2], p[3]), angle(p[0], p[3]))
    P = O(a) + O(d) + O(g)
    Q = O(a) + O(b) + O(t)
    R = O(f) + O(b) + O(g)
    S = O(f) + O(d) + O(t)
    seed = np.block([[P, O(a), O(g), O(d)],
                     [O(a), Q, O(b), O(t)],
                     [O(g), O(b), R, O(f)],
                     [O(d), O(t), O(f), S]])
    assert len(sc.bonds) == 6
    assert np.abs(sc.adjacency.toarray() - seed).max() < 1e-14


def test_O_does_not_depend_on_bond_direction():
    assert np.allclose(O(0.3), O(0.3 + np.pi))


@pytest.fixture(scope="module")
def seed16():
    return scenes.build("seed-16")


def test_adjacency_symmetric_traces_are_degrees_and_unconnected_blocks_vanish(seed16):
    A = seed16.adjacency.toarray()
    n = seed16.n_points
    assert np.array_equal(A, A.T)
    deg = degrees(n, seed16.bonds)
    traces = np.array([A[2 * i, 2 * i] + A[2 * i + 1, 2 * i + 1] for i in range(n)])
    assert np.allclose(traces, deg)
    linked = np.zeros((n, n), dtype=bool)
    linked[seed16.bonds[:, 0], seed16.bonds[:, 1]] = True
    linked |= linked.T
    for i in range(n):
        for j in range(n):
            block = A[2 * i:2 * i + 2, 2 * j:2 * j + 2]
            if i != j and not linked[i, j]:
                assert not block.any()
            elif i != j:
                assert np.trace(block) == pytest.approx(1.0)  # c² + s²
    assert not linked.all()  # the seed notes unconnected pairs: there are some here too


def rigid_modes(points):
    n = len(points)
    tx = np.tile([1.0, 0.0], n)
    ty = np.tile([0.0, 1.0], n)
    rot = np.column_stack([-points[:, 1], points[:, 0]]).ravel()
    return tx, ty, rot


@pytest.mark.parametrize("name", ["seed-quad4", "seed-16", "two-layer"])
def test_stiffness_and_viscosity_annihilate_rigid_motions_and_are_psd(name):
    sc = scenes.build(name)
    for M in (sc.elastic_stiffness, sc.viscosity):
        Md = M.toarray()
        scale = np.abs(Md).max()
        for mode in rigid_modes(sc.points):
            assert np.abs(Md @ mode).max() <= 1e-12 * scale * np.abs(mode).max()
        ev = np.linalg.eigvalsh(Md)
        assert ev.min() >= -1e-12 * scale
        assert np.sum(ev > 1e-9 * scale) <= Md.shape[0] - 3  # exactly the 3 rigid modes at least


def test_geometric_stiffness_annihilates_translations_and_matches_its_formula():
    pts = random_points(12, min_spacing=0.1, seed=2)
    b = bonds(pts, 0.5)
    N = np.random.default_rng(0).standard_normal(len(b))
    G = geometric_stiffness(pts, b, N).toarray()
    tx, ty, _ = rigid_modes(pts)
    assert np.abs(G @ tx).max() < 1e-12 and np.abs(G @ ty).max() < 1e-12
    ref = np.zeros_like(G)
    for (i, j), f in zip(b, N):
        d = pts[j] - pts[i]
        L = np.linalg.norm(d)
        Pm = (np.eye(2) - np.outer(d, d) / L**2) * f / L
        for r, c, s in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            ref[2 * r:2 * r + 2, 2 * c:2 * c + 2] += s * Pm
    assert np.abs(G - ref).max() < 1e-12


def test_matrices_do_not_depend_on_bond_order_or_orientation():
    pts = random_points(30, min_spacing=0.05, seed=1)
    b = bonds(pts, 0.35)
    k = np.random.default_rng(1).uniform(1, 2, len(b))
    perm = np.random.default_rng(2).permutation(len(b))
    shuffled = b[perm][:, ::-1]
    for f in (stiffness_matrix, viscosity_matrix, geometric_stiffness):
        assert abs(f(pts, b, k) - f(pts, shuffled, k[perm])).max() < 1e-14
    assert abs(adjacency_matrix(pts, b) - adjacency_matrix(pts, shuffled)).max() < 1e-14
    assert np.allclose(bond_forces_from_strain(pts, shuffled, k[perm], np.diag([-0.1, 0.05])),
                       bond_forces_from_strain(pts, b, k, np.diag([-0.1, 0.05]))[perm])


def test_matrices_are_csr_with_sorted_indices_and_one_shared_pattern():
    sc = scenes.build("two-layer")
    K, C, A = sc.elastic_stiffness, sc.viscosity, sc.adjacency
    for M in (K, C, A):
        assert sp.isspmatrix_csr(M) or M.format == "csr"
        M2 = M.copy()
        M2.sort_indices()
        assert np.array_equal(M2.indices, M.indices)
    assert np.array_equal(K.indices, C.indices) and np.array_equal(K.indptr, A.indptr)


def sequential_greedy(points, radius, max_bonds=8):
    """The reduction rule written the obvious way: shortest first, (i, j) ties, both ends < max."""
    P = in_range_pairs(points, radius)
    L = np.linalg.norm(points[P[:, 1]] - points[P[:, 0]], axis=1)
    order = np.lexsort((P[:, 1], P[:, 0], np.round(L / radius, 12)))
    deg = np.zeros(len(points), dtype=int)
    kept = []
    for i, j in P[order]:
        if deg[i] < max_bonds and deg[j] < max_bonds:
            kept.append((i, j))
            deg[i] += 1
            deg[j] += 1
    kept = np.array(kept, dtype=np.int64).reshape(-1, 2)
    return kept[np.lexsort((kept[:, 1], kept[:, 0]))]


HAS_NUMBA = bonding.compiled_loops(bonding.COMPILED_FROM) is not None
PATHS = ["numpy", pytest.param("compiled", marks=pytest.mark.skipif(
    not HAS_NUMBA, reason="numba (the optional meicp[fast] extra) is not installed"))]


@pytest.fixture(params=PATHS)
def loops(request, monkeypatch):
    """Run the test through the numpy path or through the compiled loops, whatever the size."""
    monkeypatch.setattr(bonding, "COMPILED_FROM", 0 if request.param == "compiled" else 2**62)
    return request.param


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 120), radius=st.floats(0.05, 0.6), max_bonds=st.integers(1, 9),
       seed=st.integers(0, 10**6))
def test_bond_reduction_is_the_documented_greedy_rule_and_maximal(n, radius, max_bonds, seed):
    pts = np.random.default_rng(seed).random((n, 2))
    pairs = in_range_pairs(pts, radius)
    if len(pairs) == 0:
        with pytest.raises(MEiCPError, match="gives no bonds"):
            bonds(pts, radius, max_bonds)
        return
    b = bonds(pts, radius, max_bonds)
    assert np.array_equal(b, sequential_greedy(pts, radius, max_bonds))
    if HAS_NUMBA:  # the compiled loops give the same bits
        saved, bonding.COMPILED_FROM = bonding.COMPILED_FROM, 0
        try:
            assert np.array_equal(bonds(pts, radius, max_bonds), b)
        finally:
            bonding.COMPILED_FROM = saved
    assert np.all(b[:, 0] < b[:, 1])
    deg = degrees(n, b)
    assert deg.max() <= max_bonds
    kept = {tuple(r) for r in b.tolist()}
    for i, j in pairs.tolist():  # maximal: a dropped pair has a saturated end
        if (i, j) not in kept:
            assert deg[i] == max_bonds or deg[j] == max_bonds


def point_sets_with_ties(count):
    """Random point sets whose in-range pairs tie in length: subsets of an integer lattice
    (scaled, shifted, some jittered by less than the rounding of lengths), and uniform points."""
    rng = np.random.default_rng(2024)
    for k in range(count):
        side = int(rng.integers(3, 16))
        grid = lattice(side, side)
        pts = grid[rng.random(len(grid)) < rng.uniform(0.4, 1.0)]
        if len(pts) < 2:
            pts = grid
        scale = float(rng.choice([1.0, 0.1, 3.0, 1 / 3]))
        pts = pts * scale + rng.uniform(-5, 5, 2)
        if k % 4 == 3:  # lengths equal after round(L/r, 12), not bit for bit
            pts = pts + rng.uniform(-1e-14, 1e-14, pts.shape) * scale
        if k % 5 == 4:
            pts = rng.random((int(rng.integers(2, 200)), 2)) * 4
            scale = 0.3
        radius = scale * float(rng.choice([1.0, 1.5, 2.0, 2.3, 2.9, 3.2]))
        yield pts, radius, int(rng.integers(1, 10))


def test_bonds_match_the_sequential_rule_on_ties_on_both_paths(loops):
    checked = ties = 0
    for pts, radius, max_bonds in point_sets_with_ties(120):
        if len(in_range_pairs(pts, radius)) == 0:
            continue
        L = np.linalg.norm(np.diff(pts[in_range_pairs(pts, radius)], axis=1)[:, 0], axis=1)
        ties += len(np.unique(np.round(L / radius, 12))) < len(L)
        assert np.array_equal(bonds(pts, radius, max_bonds),
                              sequential_greedy(pts, radius, max_bonds))
        checked += 1
    assert checked > 100 and ties > 80


def test_greedy_reduction_paths_agree_on_a_large_random_cloud(monkeypatch):
    """10⁴ points, the benchmark's density: the rounds and the compiled loop on the same order."""
    if not HAS_NUMBA:
        pytest.skip("numba (the optional meicp[fast] extra) is not installed")
    n = 10_000
    pts = np.random.default_rng(7).random((n, 2)) * np.sqrt(n)
    P = in_range_pairs(pts, 1.5)
    L = np.hypot(*(pts[P[:, 1]] - pts[P[:, 0]]).T)
    order = bonding.shortest_first(P[:, 0], P[:, 1], L, 1.5)
    a, b = P[order, 0], P[order, 1]
    rounds = bonding.greedy_rounds(a, b, 8)
    loops = bonding.compiled_loops(bonding.COMPILED_FROM)
    assert np.array_equal(loops.greedy_in_order(n, a, b, 8), rounds)
    assert 0 < rounds.sum() < len(rounds)
    monkeypatch.setattr(bonding, "COMPILED_FROM", 0)
    compiled_bonds = bonds(pts, 1.5)
    monkeypatch.setattr(bonding, "COMPILED_FROM", 2**62)
    assert np.array_equal(compiled_bonds, bonds(pts, 1.5))


def test_in_range_pairs_are_the_default_kd_trees_pairs():
    from scipy.spatial import cKDTree
    rng = np.random.default_rng(3)
    for pts, radius in [(rng.random((3000, 2)) * 50, 1.5), (lattice(40, 30), 1.0),
                        (lattice(40, 30), 2.0),
                        (lattice(25, 25, 0.1), 0.2),
                        (jittered_lattice(30, 30, 1.0, 0.2, seed=1), 1.5)]:
        ours = {tuple(p) for p in in_range_pairs(pts, radius).tolist()}
        default = cKDTree(pts).query_pairs(radius)
        assert ours == default and len(ours) > 0


def test_without_numba_the_numpy_path_runs(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba now raises ImportError
    bonding._compiled_module.cache_clear()
    monkeypatch.setattr(bonding, "COMPILED_FROM", 0)
    try:
        assert bonding.compiled_loops(10**6) is None
        pts = jittered_lattice(8, 8, 1.0, 0.2, seed=3)
        assert np.array_equal(bonds(pts, 2.3), sequential_greedy(pts, 2.3))
    finally:
        bonding._compiled_module.cache_clear()


def test_layout_and_matrices_are_the_same_bits_on_both_paths(monkeypatch):
    if not HAS_NUMBA:
        pytest.skip("numba (the optional meicp[fast] extra) is not installed")
    rng = np.random.default_rng(11)
    for n in (2, 3, 17, 300, 2000):
        pts = rng.random((n, 2)) * np.sqrt(n)
        b = bonds(pts, 1.5 if n > 2 else 2.0)
        b = b[rng.permutation(len(b))][:, ::-1] if n == 300 else b   # caller's order kept
        k = rng.uniform(1, 2, len(b))
        out = {}
        for path, threshold in (("numpy", 2**62), ("compiled", 0)):
            monkeypatch.setattr(bonding, "COMPILED_FROM", threshold)
            g = BondGraph(pts, b)
            out[path] = [g.adjacency(), g.stiffness(k), g.geometric(k - 1.5)]
        for M1, M2 in zip(out["numpy"], out["compiled"]):
            for name in ("indptr", "indices", "data"):
                a1, a2 = getattr(M1, name), getattr(M2, name)
                assert a1.dtype == a2.dtype and np.array_equal(a1, a2), (n, name)


def test_documented_functions_share_one_graph_until_the_arrays_change_or_go():
    pts = jittered_lattice(12, 9, 1.0, 0.2, seed=4)
    b = bonds(pts, 1.5)
    g = BondGraph.of(pts, b)
    assert BondGraph.of(pts, b) is g and BondGraph.of(pts.copy(), b.copy()) is g  # equal values
    K = stiffness_matrix(pts, b, 2.0)
    assert BondGraph.of(pts, b) is g
    assert abs(K - BondGraph(pts, b).stiffness(2.0)).max() == 0
    pts[5] += 0.1  # changed in place: a new graph, and matrices of the new geometry
    assert BondGraph.of(pts, b) is not g
    assert abs(adjacency_matrix(pts, b) - BondGraph(pts, b).adjacency()).max() == 0
    b2 = b[::-1].copy()  # same bonds in another order: per-bond values follow the caller's order
    k = np.arange(1.0, len(b) + 1)
    assert abs(stiffness_matrix(pts, b2, k[::-1]) - stiffness_matrix(pts, b, k)).max() < 1e-14
    assert BondGraph.of(pts.tolist(), b.tolist()) is not BondGraph.of(pts.tolist(), b.tolist())
    gc.disable()  # what follows is freed by reference counting alone, with no cycle to collect
    try:
        graph_ref = weakref.ref(BondGraph.of(pts, b))
        assert matrices._last_graph.graph is graph_ref()
        moved = pts * 2
        BondGraph.of(moved, b)  # replaces the entry: the old graph is freed at once
        assert graph_ref() is None and matrices._last_graph is not None
        del moved  # the caller's array goes: the cached graph goes with it
        assert matrices._last_graph is None
    finally:
        gc.enable()


def test_seed16_reduction_matters_and_lattice_ties_are_deterministic(seed16):
    assert degrees(16, seed16.in_range_pairs).max() > 8
    assert degrees(16, seed16.bonds).max() <= 8
    pts = lattice(7, 5)
    b1, b2 = bonds(pts, 2.3, 8), bonds(pts[::-1].copy(), 2.3, 8)
    assert len(b1) == len(b2)
    assert np.array_equal(b1, bonds(pts, 2.3, 8))


def test_regular_lattice_with_diagonals_has_8_bonds_inside():
    pts = lattice(6, 6)
    deg = degrees(36, bonds(pts, 1.5))
    inner = [(iy * 6 + ix) for iy in range(1, 5) for ix in range(1, 5)]
    assert np.all(deg[inner] == 8)


def test_point_models_and_masses():
    pts = random_points(200, (2.0, 1.0), min_spacing=0.05, seed=3)
    assert pts.shape == (200, 2)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1) + np.eye(200)
    assert d.min() >= 0.05 and pts[:, 0].max() <= 2.0 and pts[:, 1].max() <= 1.0
    pts, labels = two_layers(5, 2, 3)
    assert labels.tolist().count(0) == 10 and pts[labels == 0, 1].min() > pts[labels == 1, 1].max()
    a = mean_spacing(pts)
    m = point_masses(pts, labels, (2.0, 3.0))
    assert a == pytest.approx(1.0)
    assert np.allclose(m[labels == 0], 2.0) and np.allclose(m[labels == 1], 3.0)
    jit = jittered_lattice(4, 4, 1.0, 0.2, seed=1)
    assert np.abs(jit - lattice(4, 4)).max() <= 0.2
    M = mass_matrix(m)
    assert np.allclose(M.diagonal(), np.repeat(m, 2))


def test_pair_constants_use_the_series_value_at_the_interface():
    labels = np.array([0, 0, 1])
    b = np.array([[0, 1], [1, 2], [0, 2]])
    assert np.allclose(pair_constants(labels, b, 10.0, 1.0), [10.0, 20 / 11, 20 / 11])
    assert np.allclose(pair_constants(labels, b, 10.0, 1.0, ab=5.0), [10.0, 5.0, 5.0])


@pytest.mark.parametrize("call, words", [
    (lambda: bonds(np.zeros((3, 3)), 1.0), "(n, 2)"),
    (lambda: bonds([[0, 0], [np.nan, 1]], 1.0), "NaN"),
    (lambda: bonds([[0, 0], [5, 5]], 1.0), "gives no bonds"),
    (lambda: bonds([[0, 0], [0, 0], [1, 0]], 2.0), "coincide"),
    (lambda: bonds([[0, 0], [1, 0]], -1.0), "positive"),
    (lambda: bonds([[0, 0], [1, 0]], 2.0, max_bonds=0), "max_bonds"),
    (lambda: adjacency_matrix([[0, 0], [1, 0]], [[0, 2]]), "lie in [0, 1]"),
    (lambda: adjacency_matrix([[0, 0], [1, 0]], [[0, 0]]), "itself"),
    (lambda: adjacency_matrix([[0, 0], [1, 0]], [[0, 1], [1, 0]]), "listed twice"),
    (lambda: stiffness_matrix([[0, 0], [1, 0]], [[0, 1]], [1.0, 2.0]), "one value per bond"),
    (lambda: stiffness_matrix([[0, 0], [1, 0]], [[0, 1]], -1.0), ">= 0"),
    (lambda: mass_matrix([1.0, 0.0]), "positive"),
    (lambda: random_points(1000, min_spacing=0.2), "do not fit"),
    (lambda: Boundary(2, fixed=[0, 1, 2, 3]), "every dof is fixed"),
    (lambda: Boundary(2, fixed=[0], contact=[0]), "both fixed and contact"),
    (lambda: Boundary(2, fixed=[9]), "lie in [0, 3]"),
    (lambda: scenes.build("no-such-scene"), "unknown scene"),
    (lambda: scenes.build("lattice", nxx=3), "no parameter nxx"),
])
def test_bad_model_input_raises_a_clear_error(call, words):
    with pytest.raises(MEiCPError, match=re.escape(words)):
        call()


def test_boundary_reduce_expand_and_contact_signs():
    bd = Boundary(3, fixed=[0, 1], contact=[3, 5], contact_sign=[1, -1])
    assert bd.kept.tolist() == [2, 3, 4, 5]
    assert bd.free_reduced.tolist() == [True, False, True, False]
    M = sp.csr_matrix(np.arange(36, dtype=float).reshape(6, 6))
    R = bd.reduce(M).toarray()
    D = np.diag([1, 1, 1, -1])
    assert np.allclose(R, D @ M.toarray()[2:, 2:] @ D)
    z = np.array([1.0, 2.0, 3.0, 4.0])
    assert np.allclose(bd.expand(z), [0, 0, 1, 2, 3, -4])


def test_canonical_problems_of_the_three_regimes():
    sc = scenes.build("two-layer")
    nk = sc.boundary.n_kept
    el = sc.problem("elastic")
    assert np.allclose(el.A.toarray(), -sc.boundary.reduce(sc.stiffness).toarray())
    assert np.allclose(el.B.toarray(), sc.boundary.reduce(sc.mass).toarray())
    vi = sc.problem("viscous")
    assert np.allclose(vi.B.toarray(), sc.boundary.reduce(sc.viscosity).toarray())
    ve = sc.problem("visco-elastic")
    assert ve.n == 2 * nk and ve.free[nk:].all()
    assert np.array_equal(ve.free[:nk], el.free)
    B2 = ve.B.toarray()
    assert np.allclose(B2[:nk, nk:], el.B.toarray()) and np.allclose(B2[nk:, :nk], np.eye(nk))
    x = np.arange(2 * nk, dtype=float)
    assert np.allclose(sc.expand(x), sc.boundary.expand(x[:nk]))
    sol = meicp.solve(el)                         # a Solution is taken as its x
    assert np.array_equal(sc.expand(sol), sc.expand(sol.x))


def test_viscous_regime_without_fixed_dofs_is_refused_clearly():
    pts = lattice(3, 3)
    b = bonds(pts, 1.5)
    bd = Boundary(9)
    K = stiffness_matrix(pts, b, 1.0)
    C = viscosity_matrix(pts, b, 1.0)
    with pytest.raises(MEiCPError, match="rigid motions"):
        canonical_problem("viscous", bd, K, viscosity=C)


def test_a_scene_builds_only_what_its_regime_needs():
    sc = scenes.build("two-layer", regime="elastic")
    sc.problem()
    assert "mass" in sc.__dict__
    assert "viscosity" not in sc.__dict__ and "adjacency" not in sc.__dict__
    sv = scenes.build("two-layer", regime="viscous")
    sv.problem()
    assert "viscosity" in sv.__dict__ and "mass" not in sv.__dict__


def test_bondgraph_reuses_one_layout_for_every_matrix():
    pts = jittered_lattice(10, 10, 1.0, 0.2, seed=0)
    b = bonds(pts, 1.5)
    g = BondGraph(pts, b)
    K1 = g.stiffness(2.0)
    assert abs(K1 - 2.0 * stiffness_matrix(pts, b, 1.0)).max() < 1e-13
    assert abs(g.adjacency() - adjacency_matrix(pts, b)).max() == 0
