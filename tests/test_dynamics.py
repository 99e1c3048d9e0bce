"""Time integration of equation (1) with unilateral contact (meicp.dynamics).

Checked here: input errors, the discrete energy law (conservation without viscosity and contact,
decay with them), second-order convergence to the exact solution, non-penetration and
non-tensile reactions, agreement of the step with an independent CVXPY solve of its QP, the
static limit, and the cross-check of growth rates against the MEiCP eigenvalue.
"""
import numpy as np
import pytest
import scipy.linalg as sla

import meicp
from meicp import MEiCPError, scenes
from meicp import dynamics as dyn
from meicp.assembly import dof, lattice


def walled_strip(nx=6, ny=3, regime="elastic", contact=False, shortening=0.0):
    """A lattice with clamped side walls and, unless ``contact``, no obstacle at all."""
    pts = lattice(nx, ny)
    ix = np.arange(nx * ny) % nx
    walls = np.flatnonzero((ix == 0) | (ix == nx - 1))
    base = np.flatnonzero((ix > 0) & (ix < nx - 1) & (np.arange(nx * ny) < nx))
    return scenes.Scene("strip", pts, np.zeros(len(pts), dtype=np.int64), radius=1.5,
                        fixed=np.concatenate([dof(walls, "x"), dof(walls, "y")]),
                        contact=dof(base, "y") if contact else (), regime=regime,
                        strain=scenes.pure_shear(shortening) if shortening else None)


def random_state(scene, rng, scale=1e-2, gap=1.0):
    """(u0, v0) zero at fixed dofs and not penetrating; contact dofs ``gap`` times closer to
    their obstacle than the typical displacement (so that the obstacle is soon met)."""
    b = scene.boundary
    z = rng.standard_normal(b.n_kept)
    contact = ~b.free_reduced
    z[contact] = gap * np.abs(z[contact])
    return scale * b.expand(z), scale * b.expand(rng.standard_normal(b.n_kept))


def reduced(scene, regime=None):
    b = scene.boundary
    regime = regime or scene.regime
    K = b.reduce(scene.stiffness)
    M = None if regime == "viscous" else b.reduce(scene.mass)
    C = b.reduce(scene.viscosity) if regime != "elastic" else None
    return b, K, M, C


def energy_law_terms(scene, tr, force=None):
    """Right-hand side of the discrete energy law of the module docstring, one value per step
    (``force``: the load as a function of t, evaluated at t_k + θ·dt), and its contact work and
    impact loss (both must be <= 0)."""
    b, K, M, C = reduced(scene, tr.regime)
    Z = tr.u[:, b.kept] * b.sign
    R = tr.reaction[:, b.kept] * b.sign
    dZ = np.diff(Z, axis=0)
    th, dt = tr.theta, tr.dt
    quad = lambda A, X: np.einsum("ij,ij->i", X, (A @ X.T).T)  # noqa: E731
    contact_work = -np.einsum("ij,ij->i", Z[:-1], R[1:])
    visc = -quad(C, dZ) / dt if C is not None else 0.0
    impact = np.zeros(len(dZ))
    if tr.regime == "viscous":
        num = -(th - 0.5) * quad(K, dZ)
    else:
        V = tr.v[:, b.kept] * b.sign
        V_pre = dZ / (th * dt) - (1 - th) / th * V[:-1]           # before the impact projection
        num = -(th - 0.5) * (quad(M, V_pre - V[:-1]) + quad(K, dZ))
        impact = 0.5 * (quad(M, V[1:]) - quad(M, V_pre))
    load = 0.0
    if force is not None:
        f = np.array([force(t + th * dt)[b.kept] * b.sign for t in tr.t[:-1]])
        load = np.einsum("ij,ij->i", dZ, f)
    return visc + num + contact_work + load + impact, contact_work, impact


# -- bad input ------------------------------------------------------------------------------------
@pytest.fixture
def small():
    return scenes.build("lattice", nx=5, ny=2, lid=False)


@pytest.mark.parametrize("change, words", [
    (dict(u0=np.zeros(3)), "u0 must have length"),
    (dict(v0=np.zeros(3)), "v0 must have length"),
    (dict(dt=0.0), "dt must be"),
    (dict(dt=-0.1), "dt must be"),
    (dict(dt=np.nan), "dt must be"),
    (dict(t_end=-1.0), "t_end must be"),
    (dict(t_end=np.inf), "t_end must be"),
    (dict(u0="nan"), "u0"),
    (dict(theta=0.3), "theta must lie"),
    (dict(save_every=0), "save_every"),
    (dict(regime="plastic"), "unknown regime"),
    (dict(force=np.ones(5)), "force must have length"),
    (dict(force=lambda t: np.full(20, np.nan)), "NaN"),
])
def test_bad_input_is_refused_before_the_back_end(small, monkeypatch, change, words):
    monkeypatch.setattr(dyn._integrator, "ContactQP", lambda *a,
                        **k: pytest.fail("back-end reached"))
    args = dict(u0=np.zeros(20), v0=None, t_end=1.0, dt=0.1)
    args.update(change)
    if isinstance(args["u0"], str):
        args["u0"] = np.full(20, np.nan)
    with pytest.raises(MEiCPError, match=words):
        dyn.simulate(small, args.pop("u0"), args.pop("v0"), args.pop("t_end"), args.pop("dt"),
                     **args)


def test_state_errors_name_the_dofs(small):
    u0 = np.zeros(20)
    u0[0] = 1.0                                    # point 0 is on the clamped wall
    with pytest.raises(MEiCPError, match=r"u0 is nonzero at fixed dofs \[0\]"):
        dyn.simulate(small, u0, None, 1.0, 0.1)
    u0 = np.zeros(20)
    u0[3] = -0.1                                   # point 1 rests on the base: u_y >= 0
    with pytest.raises(MEiCPError, match="penetrates an obstacle at dof 3"):
        dyn.simulate(small, u0, None, 1.0, 0.1)
    with pytest.raises(MEiCPError, match="first order"):
        dyn.simulate(small, np.zeros(20), 1.0 * (np.arange(20) == 3), 1.0, 0.1, regime="viscous")


def test_a_scene_without_the_regime_s_matrix_is_refused(small):
    from types import SimpleNamespace
    bare = SimpleNamespace(boundary=small.boundary, stiffness=small.stiffness, regime="elastic",
                           mass=None)
    with pytest.raises(MEiCPError, match="needs the scene's mass matrix"):
        dyn.simulate(bare, np.zeros(20), None, 1.0, 0.1)
    with pytest.raises(MEiCPError, match="needs the scene's viscosity matrix"):
        dyn.simulate(bare, np.zeros(20), None, 1.0, 0.1, regime="viscous")
    with pytest.raises(MEiCPError, match="takes a scene"):
        dyn.simulate(small.problem(), np.zeros(20), None, 1.0, 0.1)


def test_plain_import_reaches_simulate():
    import subprocess
    import sys
    code = "import meicp; print(meicp.dynamics.simulate.__name__)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "simulate"


def test_too_long_a_step_for_an_unstable_scene_is_refused():
    scene = scenes.build("lattice", nx=8, ny=2, shortening=0.4, lid=False)
    _, K, M, _ = reduced(scene)
    s = np.sqrt(sla.eigh(-K.toarray(), M.toarray(), eigvals_only=True)[-1])  # fastest, no contact
    with pytest.raises(MEiCPError, match="not positive definite.*reduce dt"):
        dyn.simulate(scene, np.zeros(scene.boundary.n_dofs), None, 1.0, dt=2.2 / s)
    dyn.simulate(scene, np.zeros(scene.boundary.n_dofs), None, 1.0, dt=1.8 / s)  # θ·s·dt < 1


def test_missing_clarabel_is_a_clear_error(small, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "clarabel", None)
    v0 = np.zeros(20)
    v0[3] = -1.0                                   # drive a base dof into the obstacle
    with pytest.raises(MEiCPError, match="clarabel"):
        dyn.simulate(small, np.zeros(20), v0, 1.0, 0.1, reuse_active_set=False)


# -- the result's layout --------------------------------------------------------------------------
def test_result_layout_over_all_dofs(small):
    u0, v0 = random_state(small, np.random.default_rng(0))
    tr = dyn.simulate(small, u0, v0, 1.05, 0.1)
    assert tr.t.shape == (12,) and tr.u.shape == (12, 20) and tr.v.shape == (12, 20)
    assert tr.t[-1] >= 1.05 and tr.t[-1] < 1.05 + 0.1 and np.allclose(np.diff(tr.t), 0.1)
    assert np.array_equal(tr.u[0], u0) and np.array_equal(tr.v[0], v0)
    assert not np.any(tr.u[:, small.boundary.fixed])
    assert np.array_equal(tr.contact, small.boundary.contact)
    sub = dyn.simulate(small, u0, v0, 1.05, 0.1, save_every=3)
    assert np.allclose(sub.u, tr.u[::3], rtol=0, atol=1e-13) and sub.steps == tr.steps == 11
    assert dyn.simulate(small, u0, v0, 0.0, 0.1).u.shape == (1, 20)


def test_progress_bar(small, capsys):
    dyn.simulate(small, np.zeros(20), None, 1.0, 0.1, progress=True)
    assert "10/10" in capsys.readouterr().err
    dyn.simulate(small, np.zeros(20), None, 1.0, 0.1)
    assert capsys.readouterr().err == ""


# -- energy ---------------------------------------------------------------------------------------
def test_energy_is_conserved_without_viscosity_and_contact():
    scene = walled_strip()
    u0, v0 = random_state(scene, np.random.default_rng(1))
    tr = dyn.simulate(scene, u0, v0, 40.0, 0.2)
    E = tr.energy
    assert np.ptp(E) <= 1e-12 * E[0]
    assert np.ptp(tr.elastic) > 0.1 * E[0]          # energy really moves between the two forms
    # backward Euler (θ = 1) dissipates, exactly by its numerical-damping term
    tr1 = dyn.simulate(scene, u0, v0, 40.0, 0.2, theta=1.0)
    rhs, _, _ = energy_law_terms(scene, tr1)
    assert np.allclose(np.diff(tr1.energy), rhs, rtol=0, atol=1e-12 * E[0])
    assert tr1.energy[-1] < 0.5 * E[0]


def test_second_order_convergence_to_the_exact_solution():
    scene = walled_strip(regime="visco-elastic")
    b, K, M, C = reduced(scene)
    u0, v0 = random_state(scene, np.random.default_rng(2))
    n = b.n_kept
    Minv = np.diag(1 / M.diagonal())
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K.toarray(), -Minv @ C.toarray()]])
    T = 3.0
    exact = (sla.expm(A * T) @ np.concatenate([u0[b.kept], v0[b.kept]]))[:n]
    errors = [np.abs(dyn.simulate(scene, u0, v0, T, dt).u[-1, b.kept] - exact).max()
              for dt in (0.1, 0.05, 0.025)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.7) & (ratios < 4.3)), ratios


@pytest.mark.parametrize("regime, theta", [("visco-elastic", 0.5), ("elastic", 0.5),
                                           ("elastic", 1.0),
                                           ("viscous", 1.0), ("viscous", 0.5)])
def test_discrete_energy_law_with_contact(regime, theta):
    """E₊ − E = viscous + numerical dissipation − zᵀr̄ (module docstring), exactly, through
    impacts and releases; every term is <= 0 for a stable scene, so E never grows."""
    if regime == "viscous":  # the lattice's C is proportional to K: it would relax without contact
        scene = scenes.build("two-layer", nx=7, rows_a=1, rows_b=2, regime=regime,
                             viscosity=(100.0, 1.0))
    else:
        scene = scenes.build("lattice", nx=6, ny=3, regime=regime, lid=True)
    rng = np.random.default_rng(3)
    u0, v0 = random_state(scene, rng, gap=0.01)
    tr = dyn.simulate(scene, u0, None if regime == "viscous" else v0, 20.0, 0.1, theta=theta)
    rhs, contact_work, impact = energy_law_terms(scene, tr)
    E = tr.energy
    assert np.allclose(np.diff(E), rhs, rtol=0, atol=1e-9 * E[0])
    assert np.all(contact_work <= 1e-15 * E[0]) and contact_work.min() < -1e-6 * E[0]  # contact bit
    assert np.all(impact <= 0.0)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    if regime != "elastic" or theta > 0.5:
        assert E[-1] < 0.5 * E[0]                    # viscosity or numerical damping: decay


@pytest.mark.parametrize("regime, theta",
                         [("visco-elastic", 0.5), ("elastic", 0.75), ("viscous", 1.0)])
def test_discrete_energy_law_with_a_time_dependent_load(regime, theta):
    scene = scenes.build("lattice", nx=6, ny=3, regime=regime, lid=True)
    pattern = np.random.default_rng(6).standard_normal(scene.boundary.n_dofs)
    force = lambda t: np.sin(0.7 * t) * pattern  # noqa: E731
    tr = dyn.simulate(scene, np.zeros(pattern.size), None, 20.0, 0.1, theta=theta, force=force)
    rhs, contact_work, _ = energy_law_terms(scene, tr, force)
    assert np.allclose(np.diff(tr.energy), rhs, rtol=0, atol=1e-9 * np.abs(tr.energy).max())
    assert contact_work.min() < -1e-6 * np.abs(tr.energy).max()


# -- contact --------------------------------------------------------------------------------------
def test_contact_never_penetrates_nor_pulls():
    """A lattice thrown against base and lid: impacts, sticking, release."""
    scene = scenes.build("lattice", nx=7, ny=3, lid=True)
    u0, v0 = random_state(scene, np.random.default_rng(4), scale=1.0)
    tr = dyn.simulate(scene, 1e-3 * u0, v0, 30.0, 0.05)
    gap, react = tr.gap(), tr.normal_reaction()
    assert gap.min() >= -1e-14 and react.min() >= 0.0
    assert np.abs(gap[1:] * react[1:]).max() <= 1e-12 * react.max()       # complementarity
    on = gap == 0
    assert react.max() > 0.0 and on[1:].mean() > 0.05                        # contact happened
    assert np.any(on[1:] != on[:-1], axis=1).sum() > 20                      # and changed often
    assert not np.any(tr.v[:, tr.contact][on])                 # inelastic impacts: at rest on it
    # Clarabel first at every step gives the same trajectory as the active-set iteration from the
    # last step's set
    ref = dyn.simulate(scene, 1e-3 * u0, v0, 30.0, 0.05, reuse_active_set=False)
    assert ref.qp_solves == ref.steps
    assert np.abs(ref.u - tr.u).max() <= 1e-8 * np.abs(tr.u).max()


def test_a_step_is_the_documented_qp_solved_independently():
    """One step against CVXPY on min ½zᵀSz − bᵀz, z_C >= 0 (the lid flips signs: seed-16)."""
    cp = pytest.importorskip("cvxpy")
    scene = scenes.build("seed-16", regime="visco-elastic")
    b, K, M, C = reduced(scene)
    rng = np.random.default_rng(5)
    u0, _ = random_state(scene, rng)
    v0 = b.expand(-np.abs(rng.standard_normal(b.n_kept)))      # every contact dof driven in
    dt, th = 0.3, 0.5
    S = (M / dt**2 + th * C / dt + th**2 * K).toarray()
    z0, zd0 = u0[b.kept] * b.sign, v0[b.kept] * b.sign
    rhs = (S - th * K) @ z0 + M @ zd0 / dt
    z = cp.Variable(b.n_kept)
    Cidx = np.flatnonzero(~b.free_reduced)
    cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(S)) - rhs @ z), [z[Cidx] >= 0]).solve(
        solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    tr = dyn.simulate(scene, u0, v0, dt, dt)
    assert np.abs(tr.u[1, b.kept] * b.sign - z.value).max() <= 1e-7 * np.abs(z.value).max()
    assert tr.normal_reaction()[1].max() > 0 and (tr.gap()[1] == 0).any()


@pytest.mark.parametrize("rounds", [1, dyn._contact.ACTIVE_SET_ROUNDS])
def test_contact_qp_on_random_problems(monkeypatch, rounds):
    """The step solver on random SPD matrices (not M-matrices) against CVXPY; with one active-set
    round the warm start mostly fails and Clarabel plus the correction does the work."""
    cp = pytest.importorskip("cvxpy")
    import scipy.sparse as sp
    monkeypatch.setattr(dyn._contact, "ACTIVE_SET_ROUNDS", rounds)
    rng = np.random.default_rng(7)
    n, contact = 30, np.arange(0, 30, 2)
    G = rng.standard_normal((n, n))
    S = sp.csr_matrix(G @ G.T / n + 0.1 * np.eye(n))
    qp = dyn.ContactQP(S, contact)
    z = cp.Variable(n)
    b = cp.Parameter(n)
    ref = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(S.toarray())) - b @ z),
                     [z[contact] >= 0])
    used = 0
    for _ in range(12):
        b.value = rng.standard_normal(n)
        ref.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
        x, y, clarabel = qp.solve(b.value)
        used += clarabel
        assert np.abs(x - z.value).max() <= 1e-7 * np.abs(z.value).max()
        assert x[contact].min() >= 0 and y.min() >= 0 and np.abs(x[contact] * y).max() == 0
        assert np.allclose(S @ x - b.value, np.bincount(contact, y, n),
                           atol=1e-12 * np.abs(b.value).max())
    assert used >= (6 if rounds == 1 else 0)


@pytest.mark.parametrize("regime, t_end, dt",
                         [("viscous", 1e7, 1e5), ("visco-elastic", 300.0, 0.5)])
def test_static_limit_is_the_contact_equilibrium(regime, t_end, dt):
    """Under a constant load the damped motion settles on the static contact problem
    min ½uᵀKu − Fᵀu, sign·u_C >= 0, solved independently by CVXPY (backward Euler with a
    huge step gets there in a few steps)."""
    cp = pytest.importorskip("cvxpy")
    scene = scenes.build("lattice", nx=7, ny=3, regime=regime, lid=True)
    b, K, _, _ = reduced(scene)
    F = np.zeros(b.n_dofs)
    F[1::2] = -1.0                                  # weight
    F[2 * np.arange(7, 14) + 1] = 3.0               # the middle row pushed up against the lid
    z = cp.Variable(b.n_kept)
    Cidx = np.flatnonzero(~b.free_reduced)
    f = F[b.kept] * b.sign
    cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(K.toarray())) - f @ z),
               [z[Cidx] >= 0]).solve(solver=cp.CLARABEL)
    tr = dyn.simulate(scene, np.zeros(b.n_dofs), None, t_end, dt, force=F)
    u = b.expand(z.value)
    assert np.abs(tr.u[-1] - u).max() <= 1e-6 * np.abs(u).max()
    react = tr.normal_reaction()[-1]
    assert np.allclose(react, ((K @ z.value - f)[Cidx]), atol=1e-6 * np.abs(f).max())
    assert (react > 1e-3).sum() >= 2 and (tr.gap()[-1] > 1e-3).sum() >= 2  # both kinds of dof
    same = dyn.simulate(scene, np.zeros(b.n_dofs), None, t_end, dt, force=lambda t: F)
    assert np.array_equal(same.u, tr.u)


# -- growth rates against λ -----------------------------------------------------------------------
UNSTABLE = [  # scene, λ·dt of the runs; each regime's mode has a partial contact set
    ("lattice", dict(nx=8, ny=2, shortening=0.4, lid=False, regime="elastic"), (0.4, 0.2, 0.1)),
    ("lattice", dict(nx=8, ny=2, shortening=0.4, lid=False, regime="visco-elastic"),
     (0.4, 0.2, 0.1)),
    # base and lid (contact signs ±1); the contact-free instability is 150 times faster than λ,
    # so dt must stay below 1/45 for a convex step
    ("seed-16", dict(shortening=0.3, regime="viscous"), (0.006, 0.003, 0.0015)),
]


def mode_start(name, params):
    scene = scenes.build(name, **params)
    sol = meicp.solve(scene.problem())
    lam = scene.growth_rate(sol)
    x = scene.expand(sol.x)
    C = sol.x[scene.problem().comp_idx]
    assert sol.success and lam > 0 and 0 < (C > 1e-9).sum() < C.size   # unstable, contact matters
    return scene, sol, lam, x


@pytest.mark.parametrize("name, params, lam_dts", UNSTABLE,
                         ids=["elastic", "visco-elastic", "viscous"])
def test_growth_rate_matches_lambda(name, params, lam_dts):
    """From ε·(mode) the amplitude grows as e^{λt}: exactly at the scheme's discrete rate, hence
    within 1 % of λ for a fine enough dt, converging at the scheme's order."""
    scene, _, lam, x = mode_start(name, params)
    viscous = scene.regime == "viscous"
    eps = 1e-6
    W = scene.viscosity if viscous else scene.mass
    errors = []
    for dt in np.array(lam_dts) / lam:
        tr = dyn.simulate(scene, eps * x, None if viscous else lam * eps * x, 5.0 / lam, dt)
        a = dyn.mode_amplitude(tr, x, W)
        rate = dyn.measured_growth_rate(tr.t, a)
        assert abs(rate - dyn.scheme_growth_rate(lam, dt, tr.theta)) <= 1e-9 * lam
        assert np.abs(tr.u - np.outer(a, x)).max() <= 1e-9 * a.max()      # stays on the mode
        assert tr.gap().min() >= 0 and tr.normal_reaction().min() >= 0
        errors.append(abs(rate - lam) / lam)
    order = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.allclose(order, 1.0 if viscous else 2.0, atol=0.1), order
    assert errors[-1] < 0.01


def test_mode_reactions_are_the_meicp_w():
    """Off the mode's support the contact dofs stay on the obstacle with reaction r̄ = w·ā,
    ā the step's mean amplitude: the dynamics reproduces the complementarity eigenvector's w."""
    scene, sol, lam, x = mode_start(*UNSTABLE[0][:2])
    tr = dyn.simulate(scene, 1e-6 * x, 1e-6 * lam * x, 20.0, 0.5)
    a = dyn.mode_amplitude(tr, x, scene.mass)
    wC = sol.w[scene.problem().comp_idx]
    expected = np.outer((a[1:] + a[:-1]) / 2, wC)
    assert np.abs(tr.normal_reaction()[1:] - expected).max() <= 1e-9 * np.abs(expected).max()
    assert (wC > 1e-6).sum() >= 1                                           # some contact pushes


def test_growth_from_rest_and_mode_only():
    """u0 = ε·v, v0 = 0 (cosh, not a pure mode): the late growth rate is still λ within 1 %."""
    scene, _, lam, x = mode_start(*UNSTABLE[0][:2])
    tr = dyn.simulate(scene, 1e-6 * x, None, 12.0 / lam, 0.1 / lam)
    rate = dyn.measured_growth_rate(tr.t, dyn.mode_amplitude(tr, x, scene.mass), t_from=6.0 / lam)
    assert abs(rate - lam) / lam < 0.01


@pytest.mark.parametrize("regime", ["elastic", "visco-elastic", "viscous"])
def test_stable_scene_perturbation_does_not_grow(regime):
    scene = scenes.build("lattice", nx=8, ny=2, lid=False, regime=regime)
    sol = meicp.solve(scene.problem())
    assert sol.success and sol.lam < 0                     # stable: no growth rate
    x = scene.expand(sol.x)
    eps = 1e-6
    tr = dyn.simulate(scene, eps * x, None, 60.0, 0.2)
    K = scene.stiffness
    knorm = np.sqrt(np.einsum("ij,ij->i", tr.u, (K @ tr.u.T).T))
    assert knorm.max() <= knorm[0] * (1 + 1e-9)
    assert tr.gap().min() >= 0
    if regime != "elastic":
        assert knorm[-1] < 1e-2 * knorm[0]


def test_figures_are_written(tmp_path):
    from meicp import plot
    scene, _, lam, x = mode_start(*UNSTABLE[0][:2])
    tr = dyn.simulate(scene, 1e-6 * x, 1e-6 * lam * x, 10.0, 1.0)
    a = dyn.mode_amplitude(tr, x, scene.mass)
    curve = dict(t=tr.t, amplitude=a, label="dt = 1")
    paths = [plot.save_figure(plot.plot_growth([curve], rate=lam),
                              tmp_path / "g.png"),
             plot.save_figure(plot.plot_frames(scene, tr, frames=3), tmp_path / "f.png")]
    plot.animate(scene, tr, tmp_path / "m.gif", frames=3)
    paths.append(tmp_path / "m.gif")
    for p in paths:
        assert p.exists() and p.stat().st_size > 1000
