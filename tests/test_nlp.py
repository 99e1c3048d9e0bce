"""Method "ipopt" (meicp/formulations/nlp/) against exact enumeration, spg and bad input."""
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from meicp import MEiCP, MEiCPError, QuadraticMEiCP, instances, residual, scenes, solve, spectrum
from meicp._formulations import nlp
from meicp.instances import sliding_friction


def in_spectrum(lam, lams):
    return any(abs(lam - mu) <= 1e-7 * max(1.0, abs(mu)) for mu in lams)


def exact(problem):
    """Every solution by enumeration (of the 2n linearization for a quadratic problem)."""
    linear = problem.linearized() if isinstance(problem, QuadraticMEiCP) else problem
    return spectrum(linear)


def check_family(family, count, draw_seed, min_valid, **options):
    """Every valid result is an enumerated solution; at least ``min_valid`` runs are valid."""
    valid = 0
    for p in instances.draw(family, count, draw_seed):
        sol = solve(p, method="ipopt", **options)
        if sol.success:
            valid += 1
            assert in_spectrum(sol.lam, [s.lam for s in exact(p)]), (family, sol)
    assert valid >= min_valid, f"{family}: {valid} of {count} valid"
    return valid


@pytest.mark.parametrize("family", ["symmetric, F = ∅", "symmetric, mixed F"])
def test_symmetric_agrees_with_enumeration(family):
    for p in instances.draw(family, 10, seed=1):
        sol = solve(p, method="ipopt")
        assert sol.success, sol.message
        assert sol.extras["form"] == "rayleigh"
        matches = [s for s in exact(p) if in_spectrum(sol.lam, [s.lam])]
        assert matches, sol
        # the same eigenvector as one enumerated solution of that λ
        assert min(np.abs(s.x - sol.x).max() for s in matches) < 1e-6


def test_nonsymmetric_A_with_spd_B_agrees_with_enumeration():
    valid = check_family("nonsymmetric A, B SPD", 12, 2, min_valid=12, starts=3, seed=0)
    assert valid == 12


def test_friction_like_A_and_B_agree_with_enumeration():
    check_family("friction-like A, B", 12, 3, min_valid=11, starts=2, seed=0)


def test_indefinite_B_results_are_enumerated_solutions():
    # B indefinite: no Rayleigh quotient, fewer problems have solutions (nlp.md: 36 of 50)
    check_family("B indefinite", 12, 4, min_valid=4, starts=3, seed=0)


def test_nonsymmetric_start_uses_the_symmetric_predictor():
    p = instances.draw("nonsymmetric A, B SPD", 1, 5)[0]
    with_pred = solve(p, method="ipopt")
    assert "predictor" in with_pred.message and with_pred.extras["form"] == "gap"
    assert "predictor" not in solve(p, method="ipopt", predictor=False).message
    assert "predictor" not in solve(p, method="ipopt", x0=np.ones(p.n)).message


def test_sliding_friction_lattice_agrees_with_enumeration():
    p = sliding_friction(scenes.build("lattice", nx=6, ny=3), 0.3)
    assert not p.is_symmetric and p.comp_idx.size == 8
    lams = [s.lam for s in spectrum(p)]
    sol = solve(p, method="ipopt")
    assert sol.success and in_spectrum(sol.lam, lams), sol


@pytest.mark.parametrize("family", ["quadratic", "quadratic, −K SPD"])
def test_quadratic_agrees_with_enumeration_of_its_linearization(family):
    check_family(family, 10, 6, min_valid=9, starts=2, seed=0)
    q = instances.draw(family, 1, 19)[0]
    sol = solve(q, method="ipopt")
    assert sol.x.size == 2 * q.n
    assert np.allclose(sol.x[q.n:], sol.lam * sol.x[:q.n], atol=1e-12)     # z = (v, λv)


def test_quadratic_with_lam_min_returns_only_growing_modes():
    found = 0
    for q in instances.draw("quadratic", 12, seed=7):
        growing = [s.lam for s in exact(q) if s.lam >= 0]
        sol = solve(q, method="ipopt", lam_min=0.0, starts=2, seed=0)
        if sol.success:
            assert sol.lam >= 0 and in_spectrum(sol.lam, growing), sol
            found += 1
    assert found >= 9


def test_quadratic_scene_natively_and_as_linearization():
    sc = scenes.build("seed-16", regime="visco-elastic")
    b = sc.boundary
    q = QuadraticMEiCP(b.reduce(sc.mass), b.reduce(sc.viscosity), b.reduce(sc.stiffness),
                       b.free_reduced)
    lams = [s.lam for s in spectrum(sc.problem())]          # the scene's own 2n MEiCP
    native = solve(q, method="ipopt")
    assert native.success and in_spectrum(native.lam, lams), native
    assert native.lam < 0                                   # no pre-stress: the body is stable


def test_agrees_with_spg_on_symmetric_instances():
    both = 0
    for p in instances.draw("symmetric, mixed F", 10, seed=8):
        a, b = solve(p, method="ipopt"), solve(p, method="spg")
        if a.success and b.success:
            both += 1
            lams = [s.lam for s in exact(p)]
            assert in_spectrum(a.lam, lams) and in_spectrum(b.lam, lams)
    assert both == 10


def test_gap_form_on_a_symmetric_problem_agrees_with_rayleigh_on_validity():
    for p in instances.draw("symmetric, F = ∅", 6, seed=9):
        gap = solve(p, method="ipopt", form="gap", starts=2, seed=0)
        assert gap.success and gap.extras["form"] == "gap"
        assert in_spectrum(gap.lam, [s.lam for s in exact(p)])


def test_fb_form_finds_enumerated_solutions():
    check_family("friction-like A, B", 6, 10, min_valid=5, form="fb")


def test_all_free_is_the_generalized_eigenproblem():
    rng = np.random.default_rng(11)
    p = instances.nonsymmetric(rng, 6, n_free=6, skew=0.1)
    sol = solve(p, method="ipopt")
    real = [mu.real for mu in np.linalg.eigvals(np.linalg.solve(p.B, p.A)) if abs(mu.imag) < 1e-9]
    assert sol.success and in_spectrum(sol.lam, real)


# -- IPOPT's report never decides success -----------------------------------------------------
def test_success_comes_from_the_residual_not_from_ipopt():
    p = instances.draw("symmetric, F = ∅", 1, 12)[0]
    sol = solve(p, method="ipopt", tol=1e-300)
    assert "Solve_Succeeded" in sol.message and not sol.success
    short = solve(p, method="ipopt", maxiter=1, polish=False)
    assert "Maximum_Iterations_Exceeded" in short.message and not short.success


def test_status_iterations_and_time_are_reported():
    p = instances.draw("nonsymmetric A, B SPD", 1, 13)[0]
    sol = solve(p, method="ipopt")
    assert sol.extras["ipopt_status"] in sol.message
    assert sol.nit >= sol.extras["ipopt_iterations"] > 0
    assert sol.extras["ipopt_seconds"] > 0 and "iterations" in sol.message


def test_time_limit_stops_ipopt(monkeypatch):
    """The iteration callback stops IPOPT at the deadline (every stage counted as negligible, so
    that IPOPT starts at all: tests/test_time_limit.py has the refusal)."""
    import meicp._deadline
    from meicp._formulations import nlp as nlp_package
    from meicp._formulations.nlp import solver
    monkeypatch.setattr(meicp._deadline, "NEGLIGIBLE", float("inf"))
    monkeypatch.setattr(solver, "require_first_iteration", lambda *a: None)
    monkeypatch.setattr(nlp_package, "require_first_iteration", lambda *a: None)
    monkeypatch.setattr(solver, "kkt_prediction", lambda *a: None)
    p = scenes.build("lattice", nx=30, ny=15).problem()
    sol = solve(p, method="ipopt", time_limit=1e-3, polish=False)
    assert "stopped at the time limit" in sol.message and sol.status == "time_limit"


def test_warm_start_from_a_solution_takes_few_iterations():
    p = sliding_friction(scenes.build("lattice", nx=8, ny=4), 0.3)
    cold = solve(p, method="ipopt", predictor=False, polish=False)
    warm = solve(p, method="ipopt", x0=cold.x, polish=False)
    assert warm.nit < cold.nit and abs(warm.lam - cold.lam) <= 1e-6 * abs(cold.lam)


# -- building once per pattern ----------------------------------------------------------------
def test_solver_is_built_once_per_sparsity_pattern(monkeypatch):
    builds = []
    real_build = nlp.solver.build
    monkeypatch.setattr(nlp.solver, "build", lambda *a: builds.append(a[1]) or real_build(*a))
    nlp.clear_cache()
    p = scenes.build("lattice", nx=8, ny=4).problem()
    first = solve(p, method="ipopt", form="gap")
    assert not first.stats.reused_setup and first.stats.setup_seconds > 0
    n_built = len(builds)
    again = solve(p, method="ipopt", form="gap")
    assert again.stats.reused_setup and again.stats.setup_seconds == 0.0
    # other values on the same pattern (B is diagonal): the same solver, the other problem's
    # answer; A + cB moves every solution λ by c
    c = 0.25
    other = solve(MEiCP(p.A + c * p.B, p.B, p.free), method="ipopt", form="gap")
    assert other.stats.reused_setup and other.success
    assert residual(p, other.lam - c, other.x) <= 1e-10
    assert len(builds) == n_built
    solve(scenes.build("lattice", nx=9, ny=4).problem(), method="ipopt", form="gap")
    assert len(builds) > n_built                      # a new pattern builds


@pytest.mark.parametrize("form", ["rayleigh", "gap"])
def test_sparse_input_is_never_densified(monkeypatch, form):
    p = scenes.build("lattice", nx=30, ny=15).problem()      # n = 840: no dense start either
    for cls in (sp.csr_matrix, sp.csc_matrix, sp.coo_matrix):
        for name in ("toarray", "todense"):
            monkeypatch.setattr(cls, name, lambda self, *a, **k: pytest.fail("densified"))
    sol = solve(p, method="ipopt", form=form, polish=False, maxiter=3)
    assert sol.extras["form"] == form


def unsorted_csc(M):
    """M as CSC with each column's row indices in reverse order (CasADi would abort on it)."""
    M = sp.csc_matrix(M)
    M.indices = np.concatenate([M.indices[a:b][::-1] for a, b in zip(M.indptr[:-1], M.indptr[1:])])
    M.data = np.concatenate([M.data[a:b][::-1] for a, b in zip(M.indptr[:-1], M.indptr[1:])])
    M.has_sorted_indices = False
    return M


def test_unsorted_csc_never_reaches_casadi():
    import casadi
    p = instances.symmetric(np.random.default_rng(14), 6)
    A = unsorted_csc(p.A)
    fixed = nlp.sorted_csc(A)
    assert fixed.has_sorted_indices and not A.has_sorted_indices      # sorted on a copy
    assert np.array_equal(fixed.toarray(), p.A)
    with pytest.raises(MEiCPError, match="unsorted"):
        nlp.scaling.sparsity(casadi, A)
    p.A, p.B = A, unsorted_csc(p.B)                  # bypass MEiCP's own normalisation
    assert solve(p, method="ipopt").success


# -- quiet unless verbose ---------------------------------------------------------------------
def test_ipopt_prints_nothing_unless_verbose(capfd):
    p = instances.draw("friction-like A, B", 1, 15)[0]
    nlp.clear_cache()
    solve(p, method="ipopt")
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    solve(p, method="ipopt", verbose=True)
    out, _ = capfd.readouterr()
    assert "Ipopt" in out


# -- bad input: MEiCPError before CasADi builds or runs anything --------------------------------
@pytest.fixture
def no_casadi_calls(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("CasADi was called")
    monkeypatch.setattr(nlp.solver, "cached_solver", refuse)
    monkeypatch.setattr(nlp.solver, "build", refuse)


@pytest.mark.parametrize("options, words", [
    (dict(form="newton"), "form must be one of"),
    (dict(lam_min=1.0, lam_max=0.0), "lam_min must be below lam_max"),
    (dict(lam_min="zero"), "lam_min must be a number"),
    (dict(lam_max=float("nan")), "lam_max must be a number"),
    (dict(predictor="yes"), "predictor must be True or False"),
])
def test_bad_options_raise_before_casadi(no_casadi_calls, options, words):
    p = instances.draw("nonsymmetric A, B SPD", 1, 16)[0]
    with pytest.raises(MEiCPError, match=words):
        solve(p, method="ipopt", **options)


def test_rayleigh_form_refuses_what_it_cannot_take(no_casadi_calls):
    rng = np.random.default_rng(17)
    with pytest.raises(MEiCPError, match="use form 'gap'"):
        solve(instances.nonsymmetric(rng, 5), method="ipopt", form="rayleigh")
    with pytest.raises(MEiCPError, match="use form 'gap'"):
        solve(instances.indefinite(rng, 5), method="ipopt", form="rayleigh")
    with pytest.raises(MEiCPError, match="use form 'gap'"):
        solve(instances.quadratic(rng, 3), method="ipopt", form="rayleigh")
    with pytest.raises(MEiCPError, match="no λ variable to bound"):
        solve(instances.symmetric(rng, 5), method="ipopt", form="rayleigh", lam_min=0.0)


def test_missing_casadi_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)     # `import casadi` now fails
    p = instances.draw("symmetric, F = ∅", 1, 18)[0]
    with pytest.raises(MEiCPError, match="pip install casadi"):
        solve(p, method="ipopt")


@pytest.mark.parametrize("case", ["rayleigh", "gap", "gap-quadratic"])
def test_written_out_derivatives_match_casadi_ad(case):
    import casadi as ca
    rng = np.random.default_rng(20)
    if case == "rayleigh":
        problem, form = scenes.build("lattice", nx=8, ny=4).problem(), "rayleigh"
    elif case == "gap":
        problem, form = sliding_friction(scenes.build("lattice", nx=8, ny=4), 0.3), "gap"
    else:
        problem, form = instances.quadratic(rng, 20, n_free=5), "gap"   # n > 16: several blocks
    pieces = nlp.scaling.scaled(problem)
    d, written = nlp.forms.build(ca, form, pieces, problem.n)
    z, p, f, g = d["x"], d["p"], d["f"], d["g"]
    sigma, y = ca.MX.sym("s"), ca.MX.sym("y", g.numel())
    jac = ca.Function("j", [z, p], [ca.jacobian(g, z)])
    hess = ca.Function("h", [z, p, sigma, y], [ca.triu(ca.hessian(sigma * f + ca.dot(y, g), z)[0])])
    zv, yv = rng.standard_normal(z.numel()), rng.standard_normal(g.numel())
    pv = np.concatenate([P.data for P in pieces.coeffs])
    J_written = np.array(written["jac_g"](zv, pv)[1])
    H_written = np.array(written["hess_lag"](zv, pv, 0.7, yv))
    assert np.abs(J_written - np.array(jac(zv, pv))).max() <= 1e-12
    assert np.abs(H_written - np.array(hess(zv, pv, 0.7, yv))).max() <= 1e-12
