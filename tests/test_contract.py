"""The contract between callers, solve and the methods: the error family, Solution.status, the
typed stats and the options each method declares."""
import numpy as np
import pytest
import scipy.sparse as sp

import meicp
from meicp import (
    STATUSES,
    BackendUnavailable,
    InputError,
    MEiCP,
    MEiCPError,
    NotSolved,
    SolverError,
    peer,
    physics,
    registry,
    scenes,
)
from meicp._solution import METHOD_STATUSES


# -- the error family --------------------------------------------------------------------------
@pytest.mark.parametrize("cls, kind", [(InputError, ValueError), (BackendUnavailable, ImportError),
                                       (SolverError, RuntimeError), (NotSolved, RuntimeError),
                                       (peer.PeerDataMissing, FileNotFoundError)])
def test_each_member_is_a_meicp_error_and_a_standard_exception(cls, kind):
    err = cls("what is wrong and how to fix it")
    assert isinstance(err, MEiCPError) and isinstance(err, kind)
    assert str(err) == "what is wrong and how to fix it"


def test_bad_input_is_an_input_error():
    with pytest.raises(InputError, match="must be square"):
        MEiCP(np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(InputError, match="unknown scene"):
        scenes.build("moon")


def test_missing_peer_data_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="public EiCP test sets are not in"):
        peer.data_dir(tmp_path / "nowhere")


def test_a_numerical_failure_of_the_eigensolver_is_a_solver_error(monkeypatch):
    import meicp._linalg as linalg
    from meicp.factorize import SingularMatrix

    def singular(*args, **kwargs):
        raise SingularMatrix("Factor is exactly singular")
    monkeypatch.setattr(linalg, "factorize", singular)
    A = sp.diags_array(np.arange(1.0, 1001.0), format="csr")
    with pytest.raises(SolverError, match="stayed singular"):
        linalg.largest_eigpair(A, sp.identity(1000, format="csr"), sparse=True)


def test_an_analysis_without_a_solution_raises_not_solved():
    # enumeration is exact to round-off, ~1e-17: a tolerance of 1e-300 cannot be met
    with pytest.raises(NotSolved, match="did not reach tol"):
        physics.largest_growth(scenes.build("seed-16"), method="enumerate", tol=1e-300)


# -- Solution.status ---------------------------------------------------------------------------
def small_problems():
    rng = np.random.default_rng(3)
    R = rng.standard_normal((6, 6))
    return [MEiCP((R + R.T) / 2, np.eye(6), free=[0]), scenes.build("seed-16").problem()]


@pytest.mark.parametrize("method", ["auto", "enumerate", "spg", "clarabel", "cvxpy", "ipopt"])
def test_status_is_solved_exactly_when_success(method):
    for p in small_problems():
        for kwargs in (dict(), dict(tol=1e-300, polish=False), dict(maxiter=1, polish=False)):
            sol = meicp.solve(p, method=method, **kwargs)
            assert sol.status in STATUSES
            within = sol.residual <= kwargs.get("tol", 1e-10)
            assert (sol.status == "solved") == sol.success == within


def test_statuses_say_why_a_pair_falls_short():
    p = scenes.build("lattice", nx=30, ny=15).problem()
    assert meicp.solve(p, method="spg", maxiter=2, polish=False).status == "max_iter"
    assert meicp.solve(p, method="clarabel", maxiter=1, polish=False).status == "max_iter"
    assert meicp.solve(p, method="ipopt", maxiter=2, polish=False).status == "max_iter"
    assert meicp.solve(p, method="ipopt", time_limit=1e-3, polish=False).status == "time_limit"
    assert meicp.solve(p, method="spg", time_limit=1e-4, polish=False,
                       start="ones").status == "time_limit"
    rotation = MEiCP(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.eye(2), free=[0, 1])  # no real λ
    sol = meicp.solve(rotation, method="eig")
    assert sol.status == "no_solution" and not sol.success
    # its own test met, the residual above tol: stalled
    assert meicp.solve(small_problems()[0], method="enumerate", tol=1e-300).status == "stalled"


def test_a_method_reports_only_statuses_of_the_vocabulary():
    from meicp.registry import Raw
    with pytest.raises(ValueError, match="not one of"):
        Raw(0.0, np.ones(2), status="refused")
    assert set(METHOD_STATUSES) - {"converged"} < set(STATUSES)


def test_typed_stats_replace_free_info_keys():
    p = scenes.build("lattice", nx=8, ny=4).problem()
    sol = meicp.solve(p, method="clarabel", starts=2, seed=0)
    assert sol.stats.setup_seconds > 0 and sol.extras["qp_solves"] > 0
    assert sol.stats.face_solves >= 0 and len(sol.stats.starts) == 2
    assert np.isnan(meicp.solve(p, method="spg").stats.setup_seconds)     # spg has no set-up
    assert not hasattr(sol, "info")


# -- options -----------------------------------------------------------------------------------
def test_an_unknown_option_names_itself_and_lists_the_method_s_options():
    p = small_problems()[0]
    with pytest.raises(InputError, match=r"method 'spg' has no option 'foo': its options are "
                                         r"start, memory, gamma, refresh, equilibrate"):
        meicp.solve(p, method="spg", foo=1)
    with pytest.raises(InputError, match="'enumerate' has no option 'start': it takes no options"):
        meicp.solve(p, method="enumerate", start="ones")
    with pytest.raises(InputError, match="has no option 'form'"):    # auto picks enumerate here
        meicp.solve(p, form="gap")


def test_legitimate_options_pass():
    p = scenes.build("lattice", nx=8, ny=4).problem()
    assert meicp.solve(p, method="ipopt", form="gap", lam_min=-1.0, predictor=False).success
    assert meicp.solve(p, method="clarabel", reuse_solver=False, margin=1e-5, record=True).success
    assert meicp.solve(p, method="spg", start="ones", equilibrate=False).success


def test_every_method_documents_its_options():
    for name, m in registry.all_methods().items():
        text = meicp.show_options(name)
        for o in m.options:
            assert o.name in text and o.meaning
    def run(problem, *, tol, x0=None, maxiter=None, time_limit=None, seed=None, verbose=False,
            depth: int = 3):
        """Options:
            width: not this method's."""
    with pytest.raises(TypeError, match="must name the same options"):
        registry.read_options("toy", run)


def test_methods_options_command_prints_them(capsys):
    from meicp._cli import main
    assert main(["methods", "--options", "ipopt"]) == 0
    out = capsys.readouterr().out
    assert "ipopt options:" in out and "predictor" in out
    assert "lam_min : float or None (default None)" in out
    assert main(["methods", "--options", "nope"]) == 2
    assert "unknown method 'nope'" in capsys.readouterr().err


def test_accepts_is_the_predicate_of_check():
    spg = registry.get("spg")
    nonsymmetric = MEiCP(np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2))
    assert spg.accepts(small_problems()[0]) and not spg.accepts(nonsymmetric)
    assert registry.get("ipopt").accepts(nonsymmetric)
