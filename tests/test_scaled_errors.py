"""Only the error family escapes largest() and stability() (issue: a plain ValueError from
scipy.linalg.eigh reached the user from the DNN bound on a badly scaled problem): random
diagonal congruences D·A·D, D·B·D, D from 1e-4 to 1e4, symmetric or not, with and without free
sets, driven through both; whatever fails inside is a skipped bound or a MEiCPError."""
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meicp
from meicp import MEiCPError

SETTINGS = settings(max_examples=20, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def scaled_problem(seed: int, n: int, free: bool, symmetric: bool) -> meicp.MEiCP:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    if symmetric:
        A = A + A.T
    S = rng.standard_normal((n, n))
    B = S @ S.T / n + np.eye(n)
    d = 10.0 ** rng.uniform(-4, 4, n)
    mask = (rng.random(n) < 0.3) if free else None
    return meicp.MEiCP(d[:, None] * A * d, d[:, None] * B * d, mask)


@SETTINGS
@given(seed=st.integers(0, 2 ** 31 - 1), n=st.integers(3, 8), free=st.booleans(),
       symmetric=st.booleans())
def test_diagonal_scalings_raise_nothing_outside_the_error_family(seed, n, free, symmetric):
    problem = scaled_problem(seed, n, free, symmetric)
    for call in (lambda: meicp.largest(problem, time_limit=3),
                 lambda: meicp.stability(problem, time_limit=3)):
        try:
            out = call()
        except MEiCPError:
            continue
        # a bound is a bound: never below a valid solution the call itself returns
        sol = out.solution if isinstance(out, meicp.Stability) else out
        if sol is not None and sol.success:
            assert sol.lam <= out.upper_bound + meicp.certify_gap(problem, sol.lam, 1e-9)


def test_a_failing_bound_is_skipped_and_the_search_goes_on(monkeypatch):
    """A back-end that raises (as eigh did on NaN) costs that bound only."""
    from meicp import _dnn

    def broken(*args, **kwargs):
        raise ValueError("array must not contain infs or NaNs")
    monkeypatch.setattr(_dnn, "dnn_bound", broken)
    rng = np.random.default_rng(0)
    A = rng.standard_normal((5, 5))
    problem = meicp.MEiCP(A + A.T, np.eye(5))
    sol = meicp.largest(problem)
    assert sol.success and sol.certified          # branch and bound certifies without it
    monkeypatch.setattr(meicp._largest, "_linear_bounds",
                        lambda *a, **k: (_ for _ in ()).throw(KeyError("internal")))
    try:
        meicp.largest(problem)
    except MEiCPError as exc:
        assert "KeyError" in str(exc)
    else:
        raise AssertionError("an internal failure must surface as a MEiCPError")
