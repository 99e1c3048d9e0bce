"""Physics: pre-stress, the three regimes against closed forms, critical shortening, Euler, Biot,
mode classification. Closed forms are derived in the comments; every figure is recomputed."""
import numpy as np
import pytest

import meicp
import meicp.scenes
from meicp import MEiCPError, assembly, physics
from meicp.assembly import MATERIAL_A, MATERIAL_B
from meicp.scenes import Scene

REGIMES = ("elastic", "viscous", "visco-elastic")
K_A, K_B, MU_A, MU_B, RHO = 5.0, 1.0, 3.0, 0.5, 2.0   # critical values 1/3, 1/6, 1/9: not dyadic
K_H = K_A                                   # A–A bonds
K_V = 2 * K_A * K_B / (K_A + K_B)           # A–B bonds: series value
MU_V = 2 * MU_A * MU_B / (MU_A + MU_B)
MASS = RHO                                  # density × a³, a = 1


def closed_form(kappa: float, regime: str) -> list[float]:
    """Eigenvalues of one decoupled dof with mass MASS, dashpot MU_V, stiffness kappa:
    elastic μ = −κ/m; viscous λ = −κ/μ; visco-elastic the real roots of mλ² + μλ + κ = 0."""
    if regime == "elastic":
        return [-kappa / MASS]
    if regime == "viscous":
        return [-kappa / MU_V]
    disc = MU_V ** 2 - 4 * MASS * kappa
    if disc < 0:
        return []
    return sorted({(-MU_V - np.sqrt(disc)) / (2 * MASS), (-MU_V + np.sqrt(disc)) / (2 * MASS)})


def one_dof(shortening: float, regime: str, contact: bool = True) -> Scene:
    """Point 1 at (1, 0) on a horizontal A–A bond to a wall point 0 and a vertical A–B bond to a
    ground point 2 below; only u_1y moves (u_1y >= 0 with ``contact``). Shortening s puts the
    horizontal bond in compression N = −k_H·s, whose geometric stiffness −k_H·s acts on u_1y:
    κ = k_V − k_H·s, critical at s = k_V/k_H."""
    pts = [[0.0, 0.0], [1.0, 0.0], [1.0, -1.0]]
    labels = [MATERIAL_A, MATERIAL_A, MATERIAL_B]
    return Scene("one-dof", pts, labels, radius=1.2, fixed=[0, 1, 2, 4, 5],
                 contact=[3] if contact else [], regime=regime, stiffness_constants=(K_A, K_B),
                 viscosity_constants=(MU_A, MU_B), density=(RHO, 1.0),
                 strain=assembly.far_field_strain(shortening=shortening, ratio=0.5))


def two_dof(shortening: float, regime: str, contact: bool = True) -> Scene:
    """Points 1, 2 on a horizontal chain wall–1–2–wall, each on a vertical spring to the ground;
    only u_1y, u_2y move. K = k_V·I − k_H·s·[[2, −1], [−1, 2]]: κ = k_V − k_H·s for (1, 1) and
    k_V − 3k_H·s for (1, −1). With u_y >= 0 the antisymmetric mode leaves the cone; instead one
    point moves alone, (1, 0): κ = K₁₁ = k_V − 2k_H·s with w₂ = K₂₁·1 = k_H·s >= 0."""
    pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [1.0, -1.0], [2.0, -1.0]]
    labels = [MATERIAL_A] * 4 + [MATERIAL_B] * 2
    moving = [3, 5]                          # u_1y, u_2y
    fixed = [d for d in range(12) if d not in moving]
    return Scene("two-dof", pts, labels, radius=1.2, fixed=fixed,
                 contact=moving if contact else [], regime=regime, stiffness_constants=(K_A, K_B),
                 viscosity_constants=(MU_A, MU_B), density=(RHO, 1.0),
                 strain=assembly.far_field_strain(shortening=shortening, ratio=0.5))


def eigenvalues(problem) -> np.ndarray:
    return np.array([s.lam for s in meicp.spectrum(problem)])


# -- pre-stress --------------------------------------------------------------------------------
def test_far_field_strains():
    assert np.array_equal(assembly.shortening_strain(0.1), [[-0.1, 0], [0, 0.05]])
    assert np.array_equal(assembly.extension_strain(0.1, ratio=1.0), [[0.1, 0], [0, -0.1]])
    assert np.array_equal(assembly.simple_shear_strain(0.2), [[0, 0.1], [0.1, 0]])
    assert assembly.far_field_strain() is None
    with pytest.raises(MEiCPError, match="only one"):
        assembly.far_field_strain(shortening=0.1, extension=0.1)
    with pytest.raises(MEiCPError, match=">= 0"):
        meicp.scenes.build("layer-in-matrix", shortening=-0.01)


def _unbalanced_force(scene):
    """Largest net pre-stress force on a point off the walls, base and lid (and the largest N)."""
    g, N = scene.graph, scene.bond_forces
    t = np.column_stack([g.c, g.s])
    f = np.zeros((scene.n_points, 2))
    np.add.at(f, g.i, N[:, None] * t)       # a bond in tension pulls i towards j
    np.add.at(f, g.j, -N[:, None] * t)
    boundary = np.unique(np.concatenate([scene.boundary.fixed, scene.boundary.contact]) // 2)
    inside = np.setdiff1d(np.arange(scene.n_points), boundary)
    interface = np.flatnonzero(scene.interface_bonds())
    assert np.intersect1d(g.i[interface], inside).size > 0     # interface points are checked
    return np.abs(f[inside]).max(), np.abs(N).max()


@pytest.mark.parametrize("load", [dict(shortening=0.03), dict(extension=0.03)])
def test_prestress_is_in_equilibrium_across_the_interfaces(load):
    """With the free layer-normal strain (ν = 1/2) the bond forces balance at every point off the
    walls, base and lid, the two interfaces included."""
    scene = meicp.scenes.build("layer-in-matrix", nx=10, rows_below=3, rows_above=3, **load)
    unbalanced, largest = _unbalanced_force(scene)
    assert largest > 1.0 and unbalanced < 1e-12 * largest


def test_pure_shear_would_not_be_in_equilibrium():
    """The reason for ν = 1/2: pure shear (ν = 1) pulls the stiff layer's rows off the matrix."""
    scene = meicp.scenes.build("layer-in-matrix", nx=10, rows_below=3, rows_above=3)
    scene.strain = assembly.shortening_strain(0.03, ratio=1.0)
    unbalanced, largest = _unbalanced_force(scene)
    assert unbalanced > 0.1 * largest


def test_simple_shear_is_affine():
    """Simple shear is imposed as a homogeneous (affine) strain: in equilibrium in a uniform body,
    not across a stiffness contrast, where σ_xy would have to be continuous (module docstring)."""
    uniform = meicp.scenes.build("layer-in-matrix", nx=10, rows_below=3, rows_above=3, shear=0.05,
                                 stiffness_contrast=1.0)
    unbalanced, largest = _unbalanced_force(uniform)
    assert largest > 0.01 and unbalanced < 1e-12
    layered = meicp.scenes.build("layer-in-matrix", nx=10, rows_below=3, rows_above=3, shear=0.05)
    assert _unbalanced_force(layered)[0] > 0.1 * _unbalanced_force(layered)[1]


def test_bond_forces_agree_with_assembly():
    from meicp.assembly import bond_forces_from_strain
    scene = meicp.scenes.build("layer-in-matrix", nx=8, rows_below=2, rows_above=2, shortening=0.02,
                               shear=0.01, jitter=0.2)
    expected = bond_forces_from_strain(scene.points, scene.bonds, scene.bond_stiffness,
                                       scene.strain)
    assert np.allclose(scene.bond_forces, expected, rtol=1e-14, atol=1e-16)


# -- the three regimes against closed forms -------------------------------------------------------
@pytest.mark.parametrize("regime", REGIMES)
@pytest.mark.parametrize("s", [0.0, 0.2, 0.5, 0.9])
@pytest.mark.parametrize("contact", [True, False])
def test_one_dof_every_regime(regime, s, contact):
    scene = one_dof(s, regime, contact)
    expected = closed_form(K_V - K_H * s, regime)
    got = eigenvalues(scene.problem())
    assert np.allclose(got, expected, rtol=1e-10, atol=1e-12), (got, expected)
    if expected:
        sol = meicp.solve(scene.problem())
        assert sol.success and sol.lam == pytest.approx(max(expected), rel=1e-10, abs=1e-12)
        rate = scene.growth_rate(sol)
        top = max(expected)
        if top < 0:
            assert np.isnan(rate)
        else:
            assert rate == pytest.approx(np.sqrt(top) if regime == "elastic" else top, rel=1e-10)
        u = scene.expand(sol.x)
        assert u.shape == (6,) and u[3] != 0 and np.count_nonzero(u) == 1


def test_one_dof_underdamped_has_no_real_growth_rate():
    """mλ² + μλ + κ with μ² < 4mκ: complex roots, so the 2n reduction has no (real) solution."""
    assert MU_V ** 2 < 4 * MASS * K_V
    assert meicp.spectrum(one_dof(0.0, "visco-elastic").problem()) == []


@pytest.mark.parametrize("regime", REGIMES)
@pytest.mark.parametrize("s", [0.0, 0.1, 0.3, 0.45])
def test_two_dof_every_regime(regime, s):
    scene = two_dof(s, regime, contact=True)
    expected = sorted(set(closed_form(K_V - K_H * s, regime))
                      | set(closed_form(K_V - 2 * K_H * s, regime)))
    got = np.unique(np.round(eigenvalues(scene.problem()), 10))
    assert np.allclose(got, np.round(expected, 10), atol=1e-9), (got, expected)
    free = two_dof(s, regime, contact=False)
    top_free = max(closed_form(K_V - 3 * K_H * s, regime), default=None)
    if top_free is not None:
        assert meicp.solve(free.problem()).lam == pytest.approx(top_free, rel=1e-9, abs=1e-12)


def test_two_dof_single_point_mode_shape():
    """Past s = k_V/(2k_H) under contact, the fastest mode lifts one point only."""
    scene = two_dof(0.45, "viscous")
    sol = meicp.solve(scene.problem())
    assert sol.lam == pytest.approx(-(K_V - 2 * K_H * 0.45) / MU_V, rel=1e-10)
    u = scene.expand(sol.x)
    assert sorted(np.round(np.abs(u[[3, 5]]), 12)) == [0.0, 1.0]


def test_quadratic_form_is_the_2n_reduction():
    scene = two_dof(0.3, "visco-elastic")
    q = scene.quadratic_problem()
    assert isinstance(q, meicp.QuadraticMEiCP) and q.n == 2
    lin, direct = q.linearized(), scene.problem()
    for a, b in ((lin.A, direct.A), (lin.B, direct.B)):
        assert abs(a - b).max() == 0
    assert np.array_equal(lin.free, direct.free)
    lam = max(closed_form(K_V - 2 * K_H * 0.3, "visco-elastic"))
    assert meicp.residual(q, lam, [1.0, 0.0]) < 1e-15          # v alone, lifted to (v, λv)
    sol = meicp.solve(direct)
    assert sol.lam == pytest.approx(lam, rel=1e-10)
    v = np.sort(np.abs(scene.expand(sol.x)[[3, 5]]))   # one point lifts (either one)
    assert np.allclose(v, [0.0, 1.0 / np.hypot(1.0, lam)])   # x = z = (v, λv)/‖·‖: v part


def test_scene_builds_only_what_its_regime_needs():
    elastic = meicp.scenes.build("layer-in-matrix", nx=6, rows_below=2, rows_above=2,
                                 shortening=0.02, regime="elastic")
    elastic.problem()
    assert "mass" in elastic.__dict__ and "viscosity" not in elastic.__dict__
    viscous = meicp.scenes.build("layer-in-matrix", nx=6, rows_below=2, rows_above=2,
                                 shortening=0.02)
    viscous.problem()
    assert "viscosity" in viscous.__dict__ and "mass" not in viscous.__dict__
    full = meicp.scenes.build("layer-in-matrix", nx=6, rows_below=2, rows_above=2,
                              regime="visco-elastic")
    full.quadratic_problem()
    assert "_problem_visco-elastic" not in full.__dict__ and "viscosity" in full.__dict__


def test_quadratic_problem_needs_a_definite_viscosity():
    scene = one_dof(0.0, "visco-elastic")
    scene.viscosity_constants = (0.0, 0.0)
    with pytest.raises(MEiCPError, match="viscosity matrix is not positive definite"):
        scene.quadratic_problem()


# -- critical shortening ---------------------------------------------------------------------
@pytest.mark.parametrize("regime", REGIMES)
def test_critical_shortening_of_the_analytic_systems(regime):
    one = physics.critical_shortening(lambda s: one_dof(s, regime), rtol=1e-5)
    assert one.value == pytest.approx(K_V / K_H, rel=1e-5)
    assert one.stable < K_V / K_H <= one.unstable
    two = physics.critical_shortening(lambda s: two_dof(s, regime), rtol=1e-5)
    assert two.value == pytest.approx(K_V / (2 * K_H), rel=1e-5)
    free = physics.critical_shortening(lambda s: two_dof(s, regime, contact=False), rtol=1e-5)
    assert free.value == pytest.approx(K_V / (3 * K_H), rel=1e-5)


def test_critical_shortening_checks_its_bracket():
    with pytest.raises(MEiCPError, match="already unstable"):
        physics.critical_shortening(lambda s: one_dof(s, "viscous"), lo=0.9)
    with pytest.raises(MEiCPError, match="still stable"):
        physics.critical_shortening(lambda s: one_dof(s, "viscous"), hi=0.1)
    with pytest.raises(MEiCPError, match="searched"):
        physics.critical_shortening("layer-in-matrix", shortening=0.1)


# -- the layer-in-matrix scene ---------------------------------------------------------------
SMALL = dict(nx=12, rows_below=3, rows_above=3)     # a small version: n = 160, |C| = 20
TINY = dict(nx=5, rows_below=2, rows_above=2)       # n = 36, |C| = 6: exact enumeration is cheap


def test_default_scene_is_stable_at_rest_and_folds_past_five_percent():
    rest = meicp.scenes.build("layer-in-matrix", shortening=0.0)
    sol = meicp.solve(rest.problem())
    assert sol.success and sol.lam < 0 and np.isnan(rest.growth_rate(sol))
    loaded = meicp.scenes.build("layer-in-matrix", shortening=0.06)
    sol = meicp.solve(loaded.problem())
    assert sol.success and sol.lam > 0 and loaded.growth_rate(sol) == sol.lam
    shape = physics.classify_mode(loaded, sol.x)
    assert shape.kind == "folding" and shape.sign_changes >= 2 and 15 < shape.wavelength < 40


def test_critical_shortening_bisection_agrees_with_the_eicp_in_every_symmetric_regime():
    direct = physics.critical_shortening_eicp("layer-in-matrix", **SMALL)
    assert 0.02 < direct < 0.2
    found = physics.critical_shortening("layer-in-matrix", rtol=1e-3, **SMALL)   # from s = 0
    assert found.regime == "viscous" and found.stable <= direct <= found.unstable * (1 + 1e-9)
    for regime in ("viscous", "elastic"):
        found = physics.critical_shortening("layer-in-matrix", regime=regime, rtol=1e-3,
                                            lo=0.8 * direct, hi=1.2 * direct, **SMALL)
        assert found.stable <= direct <= found.unstable * (1 + 1e-9), (regime, found, direct)
        lams = dict(found.evaluations)
        assert lams[found.stable] < 0 <= lams[found.unstable]
        assert found.bracketed      # |C| = 20: the DNN at λ/2 proves every stable step


def test_critical_shortening_is_regime_independent_with_the_2n_reduction():
    direct = physics.critical_shortening_eicp("layer-in-matrix", **TINY)
    for regime in ("viscous", "visco-elastic"):
        exact = "enumerate" if regime == "visco-elastic" else "auto"    # the 2n form, exactly
        found = physics.critical_shortening("layer-in-matrix", regime=regime, rtol=1e-2,
                                            lo=0.95 * direct, hi=1.05 * direct, method=exact,
                                            **TINY)
        assert found.stable <= direct <= found.unstable * (1 + 1e-9), (regime, found, direct)


@pytest.mark.parametrize("s", [0.0, 0.2, 0.35, 0.6])
def test_default_solver_finds_the_largest_lambda_on_a_tiny_scene(s):
    problem = meicp.scenes.build("layer-in-matrix", shortening=s, **TINY).problem()
    exact = meicp.spectrum(problem)[-1].lam
    found = meicp.solve(problem, method="spg")
    assert found.success and found.lam == pytest.approx(exact, rel=1e-9, abs=1e-12)


def test_2n_solutions_solve_the_quadratic_problem():
    """Every solution of the 2n reduction (exact enumeration) gives v with
    w = (λ²M + λC + K)v, w_F = 0, 0 <= v_C ⟂ w_C >= 0, checked on the quadratic's own matrices.
    The 2n backward error (<= 1e-9) reaches the quadratic amplified by about 1 + |λ|: the fast
    decaying modes (λ ~ −4000 here) have ‖v‖ ~ 1e-4‖z‖."""
    scene = meicp.scenes.build("layer-in-matrix", shortening=0.5, regime="visco-elastic", **TINY)
    q = scene.quadratic_problem()
    sols = meicp.spectrum(scene.problem())
    assert len(sols) > 10 and sols[-1].lam > 0
    for sol in sols:
        lam, v, y = sol.lam, sol.x[:q.n], sol.x[q.n:]
        assert np.allclose(y, lam * v, atol=1e-10)
        w = lam ** 2 * (q.M @ v) + lam * (q.C @ v) + q.K @ v
        norms = [abs(m).sum(axis=0).max() for m in (q.K, q.C, q.M)]
        scale = (norms[0] + abs(lam) * norms[1] + lam * lam * norms[2]) * np.linalg.norm(v)
        bound = 1e-9 * (1 + abs(lam))
        assert np.abs(w[q.free_idx]).max() < bound * scale
        c = q.comp_idx
        assert np.abs(np.minimum(v[c] / np.linalg.norm(v), w[c] / scale)).max() < bound


def test_largest_2n_root_is_where_the_quadratic_stops_being_copositive():
    """For λ >= 0, Q(λ) = λ²M + λC + K grows with λ (M, C positive definite); the largest λ of the
    visco-elastic problem is the λ where Q(λ) becomes copositive on the cone: bisection on the
    sign of the largest eigenvalue of the EiCP (−Q(λ), M), independent of the 2n reduction."""
    scene = meicp.scenes.build("layer-in-matrix", shortening=0.5, regime="visco-elastic", **TINY)
    q = scene.quadratic_problem()
    top = meicp.solve(scene.problem(), method="enumerate").lam

    M, C, K = (m.toarray() for m in (q.M, q.C, q.K))     # dense: cheap enumeration at n = 36

    def not_copositive(lam):
        return meicp.solve(meicp.MEiCP(-(lam * lam * M + lam * C + K), M, q.free)).lam > 0

    lo, hi = 0.5 * top, 2.0 * top
    assert top > 0 and not_copositive(lo) and not not_copositive(hi)     # a true bracket
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not_copositive(mid) else (lo, mid)
    assert top == pytest.approx(0.5 * (lo + hi), rel=1e-5)


# -- Euler: a lattice column ------------------------------------------------------------------
def test_lattice_column_approaches_the_euler_load():
    """Pinned–pinned column, slenderness 20: s_E = π²/(12·20²). The error falls like 1/(ny − 1)
    (the lattice's surface rows), roughly halving with each refinement."""
    euler = np.pi ** 2 / (12 * 20 ** 2)
    errors = [physics.critical_shortening_eicp("column", ny=ny, slenderness=20) / euler - 1
              for ny in (3, 5, 9)]
    assert all(e > 0 for e in errors)
    assert errors[0] > errors[1] > errors[2]
    for coarse, fine in zip(errors, errors[1:]):
        assert 0.4 < fine / coarse < 0.6
    assert errors[-1] < 0.2


def test_column_bisection_matches_the_eicp():
    direct = physics.critical_shortening_eicp("column", ny=3, slenderness=10)
    found = physics.critical_shortening("column", ny=3, slenderness=10, rtol=1e-4)
    assert found.stable <= direct <= found.unstable * (1 + 1e-9)


# -- Biot: the viscous limit --------------------------------------------------------------------
def test_biot_formula_maximum():
    h, c = 1.5, 200.0
    wl = np.linspace(5, 100, 20001)
    best = wl[np.argmax(physics.biot_growth_rate(wl, h, c))]
    assert best == pytest.approx(physics.biot_dominant_wavelength(h, c), rel=1e-3)


def test_fold_growth_curve_has_a_maximum_that_moves_like_biot():
    """A stiff viscous layer in a viscous matrix: the fold growth rate has an interior maximum,
    whose wavelength grows with the viscosity contrast c as Biot's c^(1/3) (±20% for 10×) and
    whose rate grows about as c^(2/3)."""
    low = physics.fold_growth_curve(range(12, 44, 2), viscosity_contrast=100, rows_matrix=16)
    high = physics.fold_growth_curve(range(28, 84, 4), viscosity_contrast=1000, rows_matrix=24)
    for curve in (low, high):
        assert curve.has_interior_maximum
    ratio = high.dominant_wavelength / low.dominant_wavelength
    assert ratio == pytest.approx(10 ** (1 / 3), rel=0.2)
    assert high.largest_rate / low.largest_rate == pytest.approx(10 ** (2 / 3), rel=0.3)


# -- mode classification --------------------------------------------------------------------------
def _reduced(scene, u):
    """A full displacement field (n_points × 2) as a reduced vector of scene.problem()."""
    b = scene.boundary
    return b.sign * np.asarray(u, dtype=float).ravel()[b.kept]


def test_classify_synthetic_fold_and_boudinage():
    scene = meicp.scenes.build("layer-in-matrix", nx=49)
    x, y = scene.points.T
    wavelength = 16.0
    k = 2 * np.pi / wavelength
    in_layer = scene.labels == MATERIAL_A
    mid = y[in_layer].mean()
    decay = np.exp(-k * np.abs(y - mid))
    fold = np.column_stack([-(y - mid) * k * np.cos(k * x) * decay, np.sin(k * x) * decay])
    shape = physics.classify_mode(scene, _reduced(scene, fold))
    assert shape.kind == "folding" and shape.wavelength == pytest.approx(wavelength, rel=0.05)
    assert shape.sign_changes == 5                      # 48 / 8: one per half wave, inside
    boudin = np.where(in_layer[:, None],
                      np.column_stack([np.sin(k * x), -(y - mid) * k * np.cos(k * x)]), 0.0)
    shape = physics.classify_mode(scene, _reduced(scene, boudin))
    assert shape.kind == "boudinage" and shape.wavelength == pytest.approx(wavelength, rel=0.05)
    assert shape.thinning_correlation < -0.9
    shear = np.where(in_layer[:, None], np.column_stack([(y - mid) * np.sin(k * x), 0 * x]), 0.0)
    assert physics.classify_mode(scene, _reduced(scene, shear)).kind == "other"


def test_classify_needs_a_layer():
    scene = meicp.scenes.build("lattice", nx=6, ny=4)       # one material: no layer in a matrix
    with pytest.raises(MEiCPError, match="no layer"):
        physics.classify_mode(scene, np.ones(scene.boundary.n_kept))


def test_fold_cell_mode_is_a_half_wave_fold():
    scene = meicp.scenes.build("fold-cell", wavelength=20, rows_matrix=8)
    sol = meicp.solve(scene.problem())
    shape = physics.classify_mode(scene, sol.x)
    assert sol.lam > 0 and shape.kind == "folding" and shape.sign_changes == 1
    assert shape.wavelength == pytest.approx(20, rel=0.1)


# -- the full visco-elastic problem: 2n reduction against the direct NLP -------------------------
@pytest.mark.parametrize("shortening", [0.0, 0.5])
def test_direct_nlp_agrees_with_the_2n_reduction(shortening):
    """(λ²M + λC + K)v = w solved by 'ipopt' on the quadratic form directly, against exact
    enumeration of the 2n linearization of formulations/conventions.md §1: the same largest λ."""
    scene = meicp.scenes.build("layer-in-matrix", **TINY, shortening=shortening,
                               regime="visco-elastic")
    q = scene.quadratic_problem()
    exact = meicp.spectrum(q.linearized())
    direct = meicp.solve(q, method="ipopt", starts=5, seed=0)
    if not exact:                  # an underdamped body: no real λ, and none may be claimed
        assert not direct.success
        return
    assert direct.success and direct.residual <= 1e-10
    assert direct.lam == pytest.approx(exact[-1].lam, rel=1e-8, abs=1e-10)
    two_n = meicp.solve(scene.problem(), method="enumerate")
    assert two_n.lam == pytest.approx(direct.lam, rel=1e-8, abs=1e-10)
    # the modes may be mirror images (a symmetric scene): check the quadratic equation itself
    v = direct.x[:q.n]
    w = (direct.lam ** 2 * q.M + direct.lam * q.C + q.K) @ v
    assert np.abs(w[q.free_idx]).max() < 1e-9 and np.all(v[q.comp_idx] >= -1e-12)
    assert np.all(w[q.comp_idx] >= -1e-9) and abs(v[q.comp_idx] @ w[q.comp_idx]) < 1e-9


def test_direct_nlp_finds_the_growing_visco_elastic_mode_of_the_default_scene():
    """Past the threshold the quadratic problem grows like the viscous one (same sign of λ):
    'ipopt' gets it through its viscous-relative predictor."""
    scene = meicp.scenes.build("layer-in-matrix", shortening=0.06, regime="visco-elastic")
    sol = meicp.solve(scene.quadratic_problem(), method="ipopt")
    viscous = meicp.solve(meicp.scenes.build("layer-in-matrix", shortening=0.06).problem())
    assert sol.success and viscous.success and sol.lam > 0 and viscous.lam > 0
    assert np.isfinite(scene.growth_rate(sol))


def test_visco_elastic_scene_problem_is_solved_through_its_quadratic_form():
    """A visco-elastic scene's problem() is a 2n linearization that knows its quadratic form:
    solve() hands that to ipopt (with its predictor), which finds the largest λ that exact
    enumeration finds. On the 2n form alone ipopt ended at λ = −0.263 (a valid but smaller
    solution), calling the unstable scene stable."""
    sc = meicp.scenes.build("lattice", nx=12, ny=2, shortening=0.4, lid=False,
                            regime="visco-elastic")
    p = sc.problem()
    assert p.quadratic is not None and p.quadratic.linearized() is p
    exact = meicp.solve(p, method="enumerate")
    for method in ("auto", "ipopt"):
        sol = meicp.solve(p, method=method)
        assert sol.success and sol.x.size == p.n
        assert sol.lam == pytest.approx(exact.lam, rel=1e-9) and exact.lam > 0
    assert physics.largest_growth(sc).lam == pytest.approx(exact.lam, rel=1e-9)
