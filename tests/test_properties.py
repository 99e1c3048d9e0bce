"""Property tests: never a wrong success, and the metamorphic relations of the MEiCP.

For every registered method that takes symmetric problems, on random well-posed instances:
  A → cA: λ → cλ;   B → cB: λ → λ/c;   a permutation of the unknowns (and of F): λ unchanged;
  A → DAD, B → DBD (D positive diagonal): λ unchanged, x → D⁻¹x up to normalisation;
  A → A + sB: λ → λ + s.
Each transformed result that claims success must map back into the exact spectrum of the original
(from enumeration), and with enough starts onto its largest λ, except under diagonal congruence:
it changes the geometry a local method ascends (its basins), so there only membership of the
spectrum and the mapping of x are required.
"""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meicp
from meicp import MEiCP, MEiCPError, registry
from meicp.instances import random_symmetric

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def examples(method):
    """Hypothesis settings per method: 'cvxpy' is the teaching twin of 'clarabel' (their iterates
    are equal, tests/test_qp.py) and compiles a model per start, so a few examples suffice."""
    return settings(SETTINGS, max_examples=5 if method == "cvxpy" else 25)


def symmetric_methods():
    probe = random_symmetric(4, np.random.default_rng(0), 0.25)
    out = []
    for name in meicp.methods():
        try:
            registry.get(name).check(probe)
            out.append(name)
        except MEiCPError:
            pass
    return out


METHODS = symmetric_methods()


def instance(seed, free_fraction):
    rng = np.random.default_rng(seed)
    return random_symmetric(int(rng.integers(2, 7)), rng, free_fraction, ("spd", "diag")[seed % 2])


def solve(p, method):
    starts = 20 if registry.get(method).uses_start else 1
    return meicp.solve(p, method=method, starts=starts, seed=3, tol=1e-10)


def check_maps_back(sol, spec, to_original, largest=True):
    """success ⇒ the mapped λ is an exact eigenvalue of the original (and its largest)."""
    if not sol.success:
        assert sol.message  # an honest failure says why
        return
    assert sol.residual <= 1e-10
    lam = to_original(sol.lam)
    assert any(abs(lam - s.lam) <= 1e-7 * (1 + abs(s.lam)) for s in spec), \
        (lam, [s.lam for s in spec])
    if largest:
        assert lam == pytest.approx(spec[-1].lam, rel=1e-7, abs=1e-7)


@pytest.mark.parametrize("method", METHODS)
def test_never_a_wrong_success(method):
    @examples(method)
    @given(seed=st.integers(0, 10**6), free=st.sampled_from([0.0, 0.3, 0.6]))
    def prop(seed, free):
        p = instance(seed, free)
        spec = meicp.spectrum(p)
        sol = solve(p, method)
        assert sol.success == (meicp.residual(p, sol.lam, sol.x) <= 1e-10)
        check_maps_back(sol, spec, lambda lam: lam)

    prop()


@pytest.mark.parametrize("method", METHODS)
def test_scaling_A_and_B(method):
    @examples(method)
    @given(seed=st.integers(0, 10**6), c=st.floats(1e-3, 1e3), free=st.sampled_from([0.0, 0.4]))
    def prop(seed, c, free):
        p = instance(seed, free)
        spec = meicp.spectrum(p)
        check_maps_back(solve(MEiCP(c * p.A, p.B, p.free), method), spec, lambda lam: lam / c)
        check_maps_back(solve(MEiCP(p.A, c * p.B, p.free), method), spec, lambda lam: lam * c)

    prop()


@pytest.mark.parametrize("method", METHODS)
def test_permutation(method):
    @examples(method)
    @given(seed=st.integers(0, 10**6), free=st.sampled_from([0.0, 0.4]))
    def prop(seed, free):
        p = instance(seed, free)
        spec = meicp.spectrum(p)
        perm = np.random.default_rng(seed + 1).permutation(p.n)
        q = MEiCP(p.A[np.ix_(perm, perm)], p.B[np.ix_(perm, perm)], p.free[perm])
        sol = solve(q, method)
        check_maps_back(sol, spec, lambda lam: lam)
        if sol.success:
            x = np.empty(p.n)
            x[perm] = sol.x
            assert meicp.residual(p, sol.lam, x) <= 1e-9

    prop()


@pytest.mark.parametrize("method", METHODS)
def test_diagonal_congruence(method):
    @examples(method)
    @given(seed=st.integers(0, 10**6), spread=st.floats(0.0, 3.0), free=st.sampled_from([0.0, 0.4]))
    def prop(seed, spread, free):
        p = instance(seed, free)
        spec = meicp.spectrum(p)
        d = 10.0 ** np.random.default_rng(seed + 2).uniform(-spread, spread, p.n)
        q = MEiCP(d[:, None] * p.A * d, d[:, None] * p.B * d, p.free)
        sol = solve(q, method)
        check_maps_back(sol, spec, lambda lam: lam, largest=False)
        if sol.success:  # x of the original is D·x' (the scaled problem's x is D⁻¹x)
            x = d * sol.x
            assert meicp.residual(p, sol.lam, x) <= 1e-7

    prop()


@pytest.mark.parametrize("method", METHODS)
def test_shift(method):
    @examples(method)
    @given(seed=st.integers(0, 10**6), s=st.floats(-50.0, 50.0), free=st.sampled_from([0.0, 0.4]))
    def prop(seed, s, free):
        p = instance(seed, free)
        spec = meicp.spectrum(p)
        check_maps_back(solve(MEiCP(p.A + s * p.B, p.B, p.free), method), spec, lambda lam: lam - s)

    prop()


@SETTINGS
@given(seed=st.integers(0, 10**6), c=st.floats(1e-2, 1e2), s=st.floats(-10, 10))
def test_the_exact_spectrum_transforms_as_a_whole(seed, c, s):
    p = instance(seed, 0.3)
    lams = np.array([t.lam for t in meicp.spectrum(p)])
    scaled = np.array([t.lam for t in meicp.spectrum(MEiCP(c * p.A + s * p.B, p.B, p.free))])
    assert scaled.shape == lams.shape
    assert np.allclose(np.sort((scaled - s) / c), lams, rtol=1e-8, atol=1e-8)
