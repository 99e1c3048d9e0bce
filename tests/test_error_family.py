"""No plain exception from inside solve(): whatever the scaling of a valid problem, every exception
that escapes meicp.solve is a MEiCPError (InputError, SolverError, NotSolved, ...) or a
KeyboardInterrupt. Hypothesis draws small problems (symmetric or not, B definite, indefinite or
singular, any free set) congruence- or row-scaled by diagonals from 1e-8 to 1e8, and every
registered method.

Also the answers of the congruence families D·A·D, D·B·D (D from 1e-4 to 1e4): no success whose
λ is more than 1e-6 relative from every exact λ unless it says it cannot be trusted
(formulations/conventions.md §6; the full table: python -m meicp.bench.congruence).
"""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meicp
from meicp import MEiCPError
from meicp.bench.congruence import FAMILIES, instances, right

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@st.composite
def scaled_problems(draw):
    n = draw(st.integers(1, 7))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    kind = draw(st.sampled_from(["symmetric", "nonsymmetric"]))
    if kind == "symmetric":
        A = (A + A.T) / 2
    b = draw(st.sampled_from(["spd", "diagonal", "indefinite", "singular"]))
    G = rng.standard_normal((n, n))
    B = {"spd": G @ G.T / n + np.eye(n), "diagonal": np.diag(rng.uniform(0.1, 10.0, n)),
         "indefinite": (G + G.T) / 2, "singular": np.diag(np.r_[np.ones(n - 1), 0.0])}[b]
    span = draw(st.sampled_from([0.0, 2.0, 4.0, 8.0]))
    d = 10.0 ** rng.uniform(-span, span, n)
    if draw(st.booleans()):          # a congruence: the same λ
        A, B = d[:, None] * A * d[None, :], d[:, None] * B * d[None, :]
    else:                            # rows only: w_C scaled, the same λ
        A, B = d[:, None] * A, d[:, None] * B
    free = rng.random(n) < draw(st.sampled_from([0.0, 0.3, 1.0]))
    try:
        return meicp.MEiCP(A, B, free)
    except MEiCPError:               # refused when built: in the family, nothing to solve
        return None


@pytest.mark.parametrize("method", ["auto"] + meicp.methods())
@SETTINGS
@given(p=scaled_problems(), starts=st.integers(1, 2))
def test_only_the_error_family_escapes_solve(method, p, starts):
    if p is None:
        return
    if method == "cvxpy" and p.n > 4:
        return                       # compiles a model per start: the small ones suffice
    try:
        sol = meicp.solve(p, method=method, starts=starts, seed=0)
    except MEiCPError:
        return
    assert sol.success == (sol.residual <= 1e-10)
    assert (sol.status == "solved") == sol.success


@pytest.mark.parametrize("family", list(FAMILIES))
def test_the_congruence_families_give_no_untrusted_success_unflagged(family):
    for p, exact in instances(family, 10, seed=3):
        sol = meicp.solve(p)
        if sol.success and not right(sol.lam, exact):
            assert sol.stats.lam_trusted is False and "not trusted" in sol.message
            assert not sol.trusted


def test_an_ill_conditioned_lambda_is_flagged_not_hidden():
    """Without the equilibration the D·A·D problems give λ far from the exact ones, with a tiny
    residual: the forward-error bound catches every such λ."""
    from meicp import _equilibrate
    flagged = wrong = 0
    old = _equilibrate.SPREAD_MIN
    _equilibrate.SPREAD_MIN = float("inf")
    try:
        for p, exact in instances("nonsymmetric, |F| = 2", 15, seed=0):
            sol = meicp.solve(p)
            if sol.success and not right(sol.lam, exact):
                wrong += 1
                assert sol.stats.lam_trusted is False
            flagged += sol.stats.lam_trusted is False
    finally:
        _equilibrate.SPREAD_MIN = old
    assert wrong > 0 and flagged >= wrong      # the case is there, and it is caught


def test_an_equilibrated_solve_reports_its_scaling_and_its_accuracy():
    p, exact = instances("symmetric, F = ∅", 1, seed=5)[0]
    sol = meicp.solve(p)
    assert sol.success and right(sol.lam, exact)
    assert sol.stats.equilibration > 1e3 and sol.stats.lam_trusted is True
    assert 0 < sol.stats.lam_error_bound <= 1e-6 * abs(sol.lam) and sol.stats.condition >= 1
    assert meicp.residual(p, sol.lam, sol.x) == sol.residual     # judged in the user's units


def test_a_plain_exception_inside_becomes_a_solver_error_naming_it(monkeypatch):
    """The backstop: a back-end's plain exception leaves solve() as a SolverError, chained."""
    from meicp import _compiled as compiled
    from meicp import _lean as lean
    from meicp._formulations import spg

    def broken(*args, **kwargs):
        raise ValueError("array must not contain infs or NaNs")

    monkeypatch.setattr(spg, "_ascend", broken)
    monkeypatch.setattr(compiled, "spg_ascent", broken)             # its compiled twin
    monkeypatch.setattr(lean, "attempt", lambda call, x0: None)     # the path they are on
    p = meicp.instances.random_symmetric(5, np.random.default_rng(0))
    with pytest.raises(meicp.SolverError, match="ValueError: array must not contain") as info:
        meicp.solve(p, method="spg")
    assert isinstance(info.value.__cause__, ValueError)
