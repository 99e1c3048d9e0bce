"""The lean path's loops, compiled by numba (installed with ``pip install "meicp[fast]"``).

Imported only by meicp._compiled when compiled code pays (``import meicp`` never loads numba).
Four things live here:

- :func:`ascend`, the spectral projected gradient ascent of meicp._formulations.spg, step for
  step (the same formulas in the same order, the same BLAS calls for its products), for
  matrices given as a ``(dense, indptr, indices, data)`` tuple: ``dense`` a C-ordered n×n
  array, or an empty 0×0 one when the matrix is held in CSR form by the other three (whose
  products are summed in scipy's order); B = I is flagged and never multiplied.
- :func:`spg_solve`, a whole solve of a small dense problem by spg as meicp._solve runs it: the
  default start set, each start's run, the face polish of meicp._polish and the judgement of
  meicp._problem, decision for decision. Its eigensolves are the LAPACK calls scipy makes
  (dsygvx, dsygvd through scipy's cython_lapack, the same arguments and workspace; for B = I
  the dsyevx and dsyevd they call after a reduction that is exact there), so the numbers are
  those of the numpy code; the sums of its loops are formed in order.
- :func:`lam_accuracy`, meicp._accuracy.accuracy of the judged pair (λ's condition estimate
  and forward-error bound) on such a problem, the same steps; its eigensolve and Cholesky
  factor are LAPACK's too, so its numbers are the numpy code's to round-off.
- :func:`enumerate_faces`, meicp._formulations.enumerate's search of the faces (its
  ``_python_faces``, step for step): each face's eigenpairs by the LAPACK call scipy makes
  (:func:`sygvd`, :func:`ggev`), their rigorous enclosure (:func:`enclose`, meicp._enclosure's
  bounds with the same a-priori constants), the face bound and the candidates' checks.

Compiled code is cached on disk (``cache=True``); a LAPACK routine's address is therefore passed
in at run time (:func:`lapack_addresses`), never compiled in.

Over 400 lines: one room, the compiled mirror of the small-problem solves (spg's, and the
enumeration of the faces), in one file because numba's cache is keyed by the file a function is
in: a kernel calling another from a second file would keep running the old one after that file
changed.
"""
from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

#: stop reasons of :func:`ascend`, as meicp._formulations.spg.STATUS_MAP's keys
RUNNING, CONVERGED, ITERATION_LIMIT = 0, 1, 2


@njit(cache=True, nogil=True)
def matvec(M, x, out):
    """out = M·x for M = (dense, indptr, indices, data)."""
    dense, indptr, indices, data = M
    n = x.shape[0]
    if dense.shape[0] == n:
        out[:] = np.dot(dense, x)            # BLAS dgemv
    else:
        for i in range(n):
            s = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                s += data[k] * x[indices[k]]
            out[i] = s


@njit(cache=True, nogil=True)
def dot(a, b):
    return np.dot(a, b)                      # BLAS ddot, as numpy's a @ b


@njit(cache=True, nogil=True)
def scaled_residual(w, s, x, free, comp):
    """max(‖ŵ_F‖∞ / s, ‖min(x̂_C, ŵ_C / s)‖∞) with x̂ = x/‖x‖₂ given as x and its norm folded
    into w and s by the caller (meicp._problem.residual_formula for one candidate)."""
    out = 0.0
    for k in range(free.shape[0]):
        i = free[k]
        r = abs(w[i] / s) if s > 0 else 0.0
        if r > out:
            out = r
    for k in range(comp.shape[0]):
        i = comp[k]
        ratio = w[i] / s if s > 0 else 0.0
        r = abs(min(x[i], ratio))
        if r > out:
            out = r
    return out


@njit(cache=True, nogil=True)
def _ratio(lam, a1, a2, b1, b2, t):
    return (lam + 2 * t * a1 + t * t * a2) / (1 + 2 * t * b1 + t * t * b2)


@njit(cache=True, nogil=True)
def best_step(lam, a1, a2, b1, b2):
    """argmax of R on (0, 1] among t = 1 and the real roots in (0, 1] of the stationarity
    quadratic (a2·b1 − a1·b2)t² + (a2 − λ·b2)t + (a1 − λ·b1) (spg._best_step; a root with an
    imaginary part below 1e-12 counts as real, as there)."""
    p, q, r = a2 * b1 - a1 * b2, a2 - lam * b2, a1 - lam * b1
    best_t, best_r = 1.0, _ratio(lam, a1, a2, b1, b2, 1.0)
    roots = np.empty(2)
    count = 0
    if p != 0.0:
        disc = q * q - 4.0 * p * r
        if disc >= 0.0:
            sq = np.sqrt(disc)
            h = -0.5 * (q + sq) if q >= 0 else -0.5 * (q - sq)
            if h != 0.0:
                roots[0], roots[1] = h / p, r / h
                count = 2
            else:                     # q = 0 and disc = 0: a double root at 0
                roots[0] = 0.0
                count = 1
        elif np.sqrt(-disc) / (2.0 * abs(p)) < 1e-12:
            roots[0] = -q / (2.0 * p)
            roots[1] = roots[0]
            count = 2
    elif q != 0.0:
        roots[0] = -r / q
        count = 1
    for k in range(count):
        t = roots[k]
        if 0.0 < t <= 1.0:
            v = _ratio(lam, a1, a2, b1, b2, t)
            if v > best_r:
                best_t, best_r = t, v
    return best_t, best_r


@njit(cache=True, nogil=True)
def ascend(A, B, b_identity, free, comp, scale_A, scale_B, x, ax, bx, g, state, recent, tol,
           maxiter, iterations, gamma, refresh):
    """Up to ``iterations`` SPG steps (meicp._formulations.spg._ascend) from the state kept in
    the arrays: x, Ax, Bx, the gradient g, ``state`` = [λ, α, it, residual, status, ring
    position, ring count] and ``recent`` (the last values of λ, a ring). Returns the status
    (RUNNING while neither tol nor maxiter is reached). The caller starts the state with
    :func:`start` and may stop between calls (a time limit)."""
    n = x.shape[0]
    memory = recent.shape[0]
    d = np.empty(n)
    ad = np.empty(n)
    bd = np.empty(n)
    x_new = np.empty(n)
    g_new = np.empty(n)
    lam, alpha, it = state[0], state[1], int(state[2])
    pos, count = int(state[5]), int(state[6])
    status = RUNNING
    res = state[3]
    stop = min(maxiter, it + iterations)
    while True:
        nx = np.sqrt(dot(x, x))
        s = scale_A + abs(lam) * scale_B
        # ŵ = −g/(2‖x‖) and x̂ = x/‖x‖: the residual of the unit pair (residual_formula)
        res = 0.0
        for k in range(free.shape[0]):
            i = free[k]
            r = abs(-0.5 * g[i] / nx / s) if s > 0 else 0.0
            if r > res:
                res = r
        for k in range(comp.shape[0]):
            i = comp[k]
            ratio = -0.5 * g[i] / nx / s if s > 0 else 0.0
            r = abs(min(x[i] / nx, ratio))
            if r > res:
                res = r
        if res <= tol:
            status = CONVERGED
            break
        if it == maxiter:
            status = ITERATION_LIMIT
            break
        if it == stop:
            break
        for i in range(n):
            d[i] = x[i] + alpha * g[i]
        for k in range(comp.shape[0]):
            i = comp[k]
            if d[i] < 0.0:
                d[i] = 0.0
        for i in range(n):
            d[i] -= x[i]
        matvec(A, d, ad)
        if b_identity:
            bd[:] = d
        else:
            matvec(B, d, bd)
        a1, a2 = dot(d, ax), dot(d, ad)
        b1, b2 = dot(d, bx), dot(d, bd)
        slope = dot(g, d)
        floor = recent[0]
        for k in range(1, count):
            floor = min(floor, recent[k])
        t, rt = 1.0, _ratio(lam, a1, a2, b1, b2, 1.0)
        if rt < floor + gamma * slope:
            t, rt = best_step(lam, a1, a2, b1, b2)
        q = 1 + 2 * t * b1 + t * t * b2
        for i in range(n):
            x_new[i] = x[i] + t * d[i]
        if (it + 1) % refresh == 0:              # recomputed from x: no drift
            matvec(A, x_new, ad)
            if b_identity:
                bd[:] = x_new
            else:
                matvec(B, x_new, bd)
            sc = 1.0 / np.sqrt(dot(x_new, bd))
            for i in range(n):
                x_new[i] *= sc
                ad[i] *= sc
                bd[i] *= sc
            lam_new = dot(x_new, ad)
        else:
            sc = 1.0 / np.sqrt(q)
            for i in range(n):
                x_new[i] *= sc
                ad[i] = (ax[i] + t * ad[i]) * sc
                bd[i] = (bx[i] + t * bd[i]) * sc
            lam_new = rt
        ss, curvature = 0.0, 0.0
        for i in range(n):
            g_new[i] = 2.0 * (ad[i] - lam_new * bd[i])
            step = x_new[i] - x[i]
            ss += step * step
            curvature -= step * (g_new[i] - g[i])
        alpha = ss / curvature if curvature > 0 else 1e30
        alpha = min(max(alpha, 1e-30), 1e30)
        x[:] = x_new
        ax[:] = ad
        bx[:] = bd
        g[:] = g_new
        lam = lam_new
        recent[pos] = lam
        pos = (pos + 1) % memory
        count = min(count + 1, memory)
        it += 1
    state[0], state[1], state[2], state[3], state[4] = lam, alpha, it, res, status
    state[5], state[6] = pos, count
    return status


@njit(cache=True, nogil=True)
def start(A, B, b_identity, x, ax, bx, g, state, recent):
    """The state of :func:`ascend` at x (normalised to xᵀBx = 1 in place)."""
    n = x.shape[0]
    if b_identity:
        bx[:] = x
    else:
        matvec(B, x, bx)
    matvec(A, x, ax)
    sc = 1.0 / np.sqrt(dot(x, bx))
    top = 0.0
    for i in range(n):
        x[i] *= sc
        ax[i] *= sc
        bx[i] *= sc
    lam = dot(x, ax)
    for i in range(n):
        g[i] = 2.0 * (ax[i] - lam * bx[i])
        top = max(top, abs(g[i]))
    state[0], state[1], state[2], state[3], state[4] = lam, 1.0 / max(top, 1e-300), 0, np.inf, 0
    recent[0] = lam
    state[5], state[6] = 1 % recent.shape[0], 1


# -- the whole spg solve of a small dense problem (meicp._lean) ------------------------------
# Each function mirrors the numpy code named in its docstring, decision for decision; the
# eigensolves are LAPACK's symmetric ones (numba's eigh) on the Cholesky-reduced pencil.

@njit(cache=True, nogil=True)
def unit(x):
    """(ok, x/‖x‖₂) formed after scaling by the largest |entry| (meicp._problem.unit)."""
    top = 0.0
    for v in x:
        top = max(top, abs(v))
    if not (np.isfinite(top) and top > 0.0):
        return False, x.copy()
    y = x / top
    return True, y / np.sqrt(dot(y, y))


@njit(cache=True, nogil=True)
def normalise(x, comp):
    """meicp._problem.normalise: unit, with Σx_C ≥ 0 (or the largest |x_i| > 0 when C = ∅)."""
    ok, y = unit(x)
    if not ok:
        return y
    total, nonzero = 0.0, False
    for i in comp:
        total += y[i]
        nonzero = nonzero or y[i] != 0.0
    if nonzero:
        if total < 0.0:
            y = -y
    elif comp.shape[0] == 0 and y[np.argmax(np.abs(y))] < 0.0:
        y = -y
    return y


@njit(cache=True, nogil=True)
def product(M, identity, x):
    return x.copy() if identity else np.dot(M, x)


@njit(cache=True, nogil=True)
def scaled_w(A, B, identity, e, sa, sb, lam, xh):
    """meicp._problem.scaled_w: (ŵ·2^−k, s·2^−k, k) of a unit x̂."""
    p = math.frexp(max(1.0, abs(lam)))[1]
    lam_p, one_p = math.ldexp(lam, -p), math.ldexp(1.0, -p)
    if abs(e) <= 900:
        ax, bx = np.dot(A, xh), product(B, identity, xh)
        for i in range(xh.shape[0]):
            ax[i], bx[i] = math.ldexp(ax[i], -e), math.ldexp(bx[i], -e)
    else:
        y = np.empty_like(xh)
        for i in range(xh.shape[0]):
            y[i] = math.ldexp(xh[i], -e)
        ax, bx = np.dot(A, y), product(B, identity, y)
    return lam_p * bx - one_p * ax, one_p * sa + abs(lam_p) * sb, e + p


@njit(cache=True, nogil=True)
def residual(A, B, identity, free, comp, e, sa, sb, lam, x):
    """meicp._problem.residual of (λ, x)."""
    ok, xh = unit(x)
    if not ok or not np.isfinite(lam):
        return np.inf
    w, s, _ = scaled_w(A, B, identity, e, sa, sb, lam, xh)
    return scaled_residual(w, s, xh, free, comp)


# LAPACK through scipy's cython_lapack: the routine's address is passed in at run time (an
# address compiled in would not survive numba's cache), and called with pointer arguments
@intrinsic
def call_pointer(typingctx, address, args):
    """Call the void C function at ``address`` with the pointers in the tuple ``args``."""
    if not (isinstance(address, types.Integer) and isinstance(args, types.UniTuple)):
        return None
    count = args.count

    def codegen(context, builder, signature, values):
        where, pack = values
        items = cgutils.unpack_tuple(builder, pack, count)
        pointer = ir.IntType(8).as_pointer()
        function = builder.inttoptr(where, ir.FunctionType(ir.VoidType(),
                                                           [pointer] * count).as_pointer())
        builder.call(function, [builder.inttoptr(v, pointer) for v in items])
        return context.get_dummy_value()
    return types.void(address, args), codegen


#: the LAPACK routines :func:`sygvx`, :func:`sygvd_values` (and :func:`sygvd`),
#: :func:`cholesky`, :func:`lowest_eigenvalue`, :func:`ggev`, :func:`syevx` and
#: :func:`syevd_values` call, by position in the address array (:func:`lapack_addresses`)
LAPACK = ("dsygvx", "dsygvd", "dpotrf", "dsyevr", "dggev", "dsyevx", "dsyevd")


_ADDRESSES: list = []


def lapack_addresses() -> np.ndarray:
    """The addresses of the LAPACK routines (LAPACK) in scipy's cython_lapack, looked up once."""
    if not _ADDRESSES:
        from numba.extending import get_cython_function_address
        _ADDRESSES.append(np.array([get_cython_function_address("scipy.linalg.cython_lapack", r)
                                    for r in LAPACK], dtype=np.int64))
    return _ADDRESSES[0]


@njit(cache=True, nogil=True)
def _chars(text):
    out = np.empty(len(text), np.uint8)
    for i, c in enumerate(text):
        out[i] = ord(c)
    return out


@njit(cache=True, nogil=True)
def sygvx(lapack, A, B, il, iu):
    """Eigenpairs il..iu (1-based, ascending) of the pencil (A, B), B positive definite: dsygvx
    called as scipy.linalg.eigh(A, B, subset_by_index=[il − 1, iu − 1]) calls it (the lower
    triangles, abstol 0, the optimal workspace), so the same bits. (ok, values, vectors)."""
    n = A.shape[0]
    a, b = np.asfortranarray(A), np.asfortranarray(B)
    k = iu - il + 1
    ints = np.array([1, n, il, iu, 0, 0, -1], np.int32)      # itype n il iu m info lwork
    reals = np.array([0.0, 1.0, 0.0])                           # vl vu abstol
    jobz, rng, uplo = _chars("V"), _chars("I"), _chars("L")
    w = np.empty(n)
    z = np.empty((k, n)).T                                      # Fortran n×k
    iwork, ifail = np.empty(5 * n, np.int32), np.empty(n, np.int32)
    query = np.empty(1)
    for attempt in range(2):
        work = query if attempt == 0 else np.empty(int(query[0]))
        ints[6] = -1 if attempt == 0 else work.shape[0]
        call_pointer(lapack[0], (
            ints[0:].ctypes.data, jobz.ctypes.data, rng.ctypes.data, uplo.ctypes.data,
            ints[1:].ctypes.data, a.ctypes.data, ints[1:].ctypes.data, b.ctypes.data,
            ints[1:].ctypes.data, reals[0:].ctypes.data, reals[1:].ctypes.data,
            ints[2:].ctypes.data, ints[3:].ctypes.data, reals[2:].ctypes.data,
            ints[4:].ctypes.data, w.ctypes.data, z.ctypes.data, ints[1:].ctypes.data,
            work.ctypes.data, ints[6:].ctypes.data, iwork.ctypes.data, ifail.ctypes.data,
            ints[5:].ctypes.data))
        if ints[5] != 0:
            return False, w[:0], z[:, :0]
    return True, w[:ints[4]].copy(), z[:, :ints[4]]


@njit(cache=True, nogil=True)
def syevx(lapack, A, il, iu):
    """:func:`sygvx` of the pencil (A, I): dsyevx, the routine dsygvx calls after its Cholesky
    factorisation of B and its reduction (both exact for B = I: multiplications by one and
    subtractions of zero), so the same bits without that work (a third of the call at n = 50)."""
    n = A.shape[0]
    a = np.asfortranarray(A)
    k = iu - il + 1
    ints = np.array([n, il, iu, 0, 0, -1], np.int32)           # n il iu m info lwork
    reals = np.array([0.0, 1.0, 0.0])                           # vl vu abstol
    jobz, rng, uplo = _chars("V"), _chars("I"), _chars("L")
    w = np.empty(n)
    z = np.empty((k, n)).T                                      # Fortran n×k
    iwork, ifail = np.empty(5 * n, np.int32), np.empty(n, np.int32)
    query = np.empty(1)
    for attempt in range(2):
        work = query if attempt == 0 else np.empty(int(query[0]))
        ints[5] = -1 if attempt == 0 else work.shape[0]
        call_pointer(lapack[5], (
            jobz.ctypes.data, rng.ctypes.data, uplo.ctypes.data, ints[0:].ctypes.data,
            a.ctypes.data, ints[0:].ctypes.data, reals[0:].ctypes.data, reals[1:].ctypes.data,
            ints[1:].ctypes.data, ints[2:].ctypes.data, reals[2:].ctypes.data,
            ints[3:].ctypes.data, w.ctypes.data, z.ctypes.data, ints[0:].ctypes.data,
            work.ctypes.data, ints[5:].ctypes.data, iwork.ctypes.data, ifail.ctypes.data,
            ints[4:].ctypes.data))
        if ints[4] != 0:
            return False, w[:0], z[:, :0]
    return True, w[:ints[3]].copy(), z[:, :ints[3]]


@njit(cache=True, nogil=True)
def syevd_values(lapack, A):
    """:func:`sygvd_values` of the pencil (A, I): dsyevd with the workspace dsygvd hands it
    (2n + 1), after a reduction that is exact for B = I, so the same bits without it."""
    n = A.shape[0]
    a = np.asfortranarray(A)
    ints = np.array([n, 2 * n + 1, 1, 0], np.int32)             # n lwork liwork info
    jobz, uplo = _chars("N"), _chars("L")
    w, work, iwork = np.empty(n), np.empty(2 * n + 1), np.empty(1, np.int32)
    call_pointer(lapack[6], (
        jobz.ctypes.data, uplo.ctypes.data, ints[0:].ctypes.data, a.ctypes.data,
        ints[0:].ctypes.data, w.ctypes.data, work.ctypes.data, ints[1:].ctypes.data,
        iwork.ctypes.data, ints[2:].ctypes.data, ints[3:].ctypes.data))
    return ints[3] == 0, w


@njit(cache=True, nogil=True)
def eigen_values(lapack, A, B, identity):
    """Every eigenvalue of (A, B) (B = I when ``identity``), ascending. (ok, values)."""
    return syevd_values(lapack, A) if identity else sygvd_values(lapack, A, B)


@njit(cache=True, nogil=True)
def eigen_pairs(lapack, A, B, identity, il, iu):
    """Eigenpairs il..iu of (A, B) (B = I when ``identity``). (ok, values, vectors)."""
    return syevx(lapack, A, il, iu) if identity else sygvx(lapack, A, B, il, iu)


@njit(cache=True, nogil=True)
def sygvd_values(lapack, A, B):
    """Every eigenvalue of (A, B), ascending: dsygvd as scipy.linalg.eigvalsh(A, B) calls it
    (jobz N, the lower triangles, scipy's workspace 2n + 1). (ok, values)."""
    n = A.shape[0]
    a, b = np.asfortranarray(A), np.asfortranarray(B)
    ints = np.array([1, n, 2 * n + 1, 1, 0], np.int32)          # itype n lwork liwork info
    jobz, uplo = _chars("N"), _chars("L")
    w, work, iwork = np.empty(n), np.empty(2 * n + 1), np.empty(1, np.int32)
    call_pointer(lapack[1], (
        ints[0:].ctypes.data, jobz.ctypes.data, uplo.ctypes.data, ints[1:].ctypes.data,
        a.ctypes.data, ints[1:].ctypes.data, b.ctypes.data, ints[1:].ctypes.data,
        w.ctypes.data, work.ctypes.data, ints[2:].ctypes.data, iwork.ctypes.data,
        ints[3:].ctypes.data, ints[4:].ctypes.data))
    return ints[4] == 0, w


@njit(cache=True, nogil=True)
def cholesky(lapack, M):
    """(ok, L) with M = LLᵀ, L lower (Fortran order; its upper triangle is M's): dpotrf on the
    lower triangle, as scipy.linalg.cholesky(M, lower=True) calls it."""
    n = M.shape[0]
    a = np.asfortranarray(M)
    ints = np.array([n, 0], np.int32)                            # n info
    uplo = _chars("L")
    call_pointer(lapack[2], (uplo.ctypes.data, ints[0:].ctypes.data, a.ctypes.data,
                             ints[0:].ctypes.data, ints[1:].ctypes.data))
    return ints[1] == 0, a


@njit(cache=True, nogil=True)
def lowest_eigenvalue(lapack, M, lwork, liwork):
    """(ok, the smallest eigenvalue of symmetric M): dsyevr as scipy.linalg.lapack.dsyevr(M,
    compute_v=0, range="I", lower=1, il=1, iu=1, lwork=lwork, liwork=liwork) calls it."""
    n = M.shape[0]
    a = np.asfortranarray(M)
    ints = np.array([n, 1, 1, 0, 1, lwork, liwork, 0], np.int32)  # n il iu m ldz lwork liwork info
    reals = np.array([0.0, 1.0, 0.0])                             # vl vu abstol
    jobz, rng, uplo = _chars("N"), _chars("I"), _chars("L")
    w, z, isuppz = np.empty(n), np.empty(1), np.empty(2, np.int32)
    work, iwork = np.empty(max(lwork, 1)), np.empty(max(liwork, 1), np.int32)
    call_pointer(lapack[3], (
        jobz.ctypes.data, rng.ctypes.data, uplo.ctypes.data, ints[0:].ctypes.data,
        a.ctypes.data, ints[0:].ctypes.data, reals[0:].ctypes.data, reals[1:].ctypes.data,
        ints[1:].ctypes.data, ints[2:].ctypes.data, reals[2:].ctypes.data, ints[3:].ctypes.data,
        w.ctypes.data, z.ctypes.data, ints[4:].ctypes.data, isuppz.ctypes.data,
        work.ctypes.data, ints[5:].ctypes.data, iwork.ctypes.data, ints[6:].ctypes.data,
        ints[7:].ctypes.data))
    return ints[7] == 0, w[0]


@njit(cache=True, nogil=True)
def unit_columns(Z):
    """Each column over its norm (meicp._linalg.unit)."""
    out = np.empty_like(Z)
    for c in range(Z.shape[1]):
        v = Z[:, c].copy()
        out[:, c] = v / np.sqrt(np.dot(v, v))
    return out


@njit(cache=True, nogil=True)
def face(A, B, J):
    """(A_JJ, B_JJ)."""
    m = J.shape[0]
    AJ, BJ = np.empty((m, m)), np.empty((m, m))
    for a in range(m):
        for b in range(m):
            AJ[a, b] = A[J[a], J[b]]
            BJ[a, b] = B[J[a], J[b]]
    return AJ, BJ


@njit(cache=True, nogil=True)
def pairs_near(lapack, AJ, BJ, identity, sigma, k):
    """meicp._linalg.eigpairs_near, dense and symmetric: the (up to) k eigenpairs nearest σ,
    nearest first, unit vectors (B = I when ``identity``). (ok, values, vectors as columns)."""
    ok, every = eigen_values(lapack, AJ, BJ, identity)
    if not ok:
        return False, every[:0], np.empty((AJ.shape[0], 0))
    near = np.sort(np.argsort(np.abs(every - sigma))[:k])
    ok, vals, vecs = eigen_pairs(lapack, AJ, BJ, identity, near[0] + 1, near[-1] + 1)
    if not ok:
        return False, vals, np.empty((AJ.shape[0], 0))
    order = np.argsort(np.abs(vals - sigma))[:k]
    return True, vals[order], unit_columns(vecs[:, order])


@njit(cache=True, nogil=True)
def top_pair(lapack, A, B, identity):
    """λ_max(A, B) and its unit eigenvector (meicp._linalg.largest_eigpair, dense; B = I when
    ``identity``)."""
    n = A.shape[0]
    ok, vals, vecs = eigen_pairs(lapack, A, B, identity, n, n)
    if not ok:
        return False, np.nan, np.zeros(n)
    v = vecs[:, 0].copy()
    return True, vals[0], v / np.sqrt(np.dot(v, v))


@njit(cache=True, nogil=True)
def rayleigh(A, B, identity, x):
    bx = product(B, identity, x)
    q = dot(x, bx)
    return dot(x, np.dot(A, x)) / q if q > 0 else -np.inf


@njit(cache=True, nogil=True)
def projected(x, comp):
    y = x.copy()
    for i in comp:
        y[i] = max(y[i], 0.0)
    return y


@njit(cache=True, nogil=True)
def cluster_projection(vals, V, count, BJ, identity, xJ, scale):
    """meicp._polish._cluster_projection: the B-orthogonal projection of x onto the eigenspace
    of a cluster of the nearest eigenvalues; (False, ...) when there is none."""
    if count < 2:
        return False, 0.0, xJ
    lam1 = vals[0]
    tol = 1e-8 * (scale + abs(lam1))
    members = np.zeros(count, np.bool_)
    size, total = 0, 0.0
    for c in range(count):
        if abs(vals[c] - lam1) <= tol:
            members[c] = True
            size += 1
            total += vals[c]
    if size < 2:
        return False, 0.0, xJ
    M = np.empty((V.shape[0], size))
    q = 0
    for c in range(count):
        if members[c]:
            M[:, q] = V[:, c]
            q += 1
    BV = M.copy() if identity else np.dot(BJ, M)
    coef = np.linalg.lstsq(np.dot(M.T, BV), np.dot(BV.T, xJ))[0]
    x = np.dot(M, coef)
    bx = x.copy() if identity else np.dot(BJ, x)
    if not dot(x, bx) > 0:
        return False, 0.0, xJ
    return True, total / size, x


#: meicp._polish.CLUSTER, copied (numba's cache is keyed by this file, so a constant read from
#: another would not recompile the kernels when it changed; a test holds the two equal)
CLUSTER = 1e-8


@njit(cache=True, nogil=True)
def active_set(lapack, A, B, identity, free_mask, free, comp, e, sa, sb, norm_a, norm_b, lam0, x,
               support, scale, max_rounds, seen, n_seen, exact, sign_tol):
    """meicp._polish._active_set from one support guess (a mask over C's positions): returns
    (found, residual, λ, x, rounds, support size, faces seen)."""
    n, nc = x.shape[0], comp.shape[0]
    best_res, best_lam, best_x = np.inf, 0.0, x
    best_rounds, best_size, found, stalled = 0, 0, False, 0
    x_cur = x
    sup = support.copy()
    for rounds in range(1, max_rounds + 1):
        repeat = False
        for r in range(n_seen):
            if np.array_equal(seen[r], sup):
                repeat = True
                break
        if repeat or n_seen >= seen.shape[0]:
            break
        seen[n_seen] = sup
        n_seen += 1
        keep = free_mask.copy()
        for q in range(nc):
            if sup[q]:
                keep[comp[q]] = True
        J = np.flatnonzero(keep)
        if J.shape[0] == 0:
            break
        AJ, BJ = face(A, B, J)
        ok, near_vals, near = pairs_near(lapack, AJ, BJ, identity, lam0, 6)
        if not ok:
            break
        count = near_vals.shape[0]
        has_cluster, lam_cl, x_cl = cluster_projection(near_vals, near, count, BJ, identity,
                                                       x_cur[J], norm_a / norm_b)
        total = count + (1 if has_cluster else 0)
        cand_res = np.empty(total)
        cand_lam = np.empty(total)
        cand_x = np.zeros((total, n))
        any_support = False
        for q in range(nc):
            any_support = any_support or sup[q]
        for c in range(total):
            xc = np.zeros(n)
            if c < count:
                xc[J] = near[:, c]
                lam_c = near_vals[c]
            else:
                xc[J] = x_cl
                lam_c = lam_cl
            if not any_support and dot(xc, x_cur) < 0:
                xc = -xc
            xc = normalise(xc, comp)
            cand_res[c] = residual(A, B, identity, free, comp, e, sa, sb, lam_c, xc)
            cand_lam[c], cand_x[c] = lam_c, xc
        # the nearest exact pair, else the smallest residual in the nearest one's cluster
        # (meicp._polish._closest)
        pick, near_tol = 0, CLUSTER * (norm_a / norm_b + abs(cand_lam[0]))
        for c in range(total):
            if abs(cand_lam[c] - cand_lam[0]) <= near_tol and cand_res[c] < cand_res[pick]:
                pick = c
        for c in range(total):
            if cand_res[c] <= exact:
                pick = c
                break
        res, lam_new, x_new = cand_res[pick], cand_lam[pick], cand_x[pick].copy()
        if res < best_res:
            best_res, best_lam, best_x = res, lam_new, x_new
            best_rounds, best_size, found, stalled = rounds, int(sup.sum()), True, 0
        else:
            stalled += 1
            if stalled >= 3:
                break
        if res <= exact:
            break
        w_new = lam_new * product(B, identity, x_new) - np.dot(A, x_new)
        changed = False
        for q in range(nc):
            i = comp[q]
            if sup[q] and x_new[i] < -sign_tol:
                sup[q] = False             # negative: dropped
                changed = True
            elif not sup[q] and w_new[i] < -sign_tol * scale:
                sup[q] = True              # violated: added
                changed = True
        if not changed:
            break
        x_cur = x_new
    return found, best_res, best_lam, best_x, best_rounds, best_size, n_seen


@njit(cache=True, nogil=True)
def polish(lapack, A, B, identity, free_mask, free, comp, e, sa, sb, norm_a, norm_b, lam, x,
           max_faces, exact, sign_tol, target):
    """meicp._polish.polish on a small dense problem: (improved, λ, x, rounds, support size)."""
    nc = comp.shape[0]
    x = normalise(x, comp)
    best_res = residual(A, B, identity, free, comp, e, sa, sb, lam, x)
    if not np.isfinite(best_res) or best_res <= target:
        return False, lam, x, 0, 0
    w = lam * product(B, identity, x) - np.dot(A, x)
    scale = norm_a + abs(lam) * norm_b
    guesses = np.zeros((5 if nc else 1, nc), np.bool_)
    xc, wc = x[comp], w[comp]
    guesses[0] = xc * scale > wc
    if nc:
        top_x, top_w = xc.max(), max(wc.max(), 0.0)
        guesses[1], guesses[2], guesses[3] = xc > 1e-3 * top_x, xc > 1e-6 * top_x, xc > 1e-9 * top_x
        guesses[4] = wc < 1e-3 * top_w
    seen = np.zeros((max_faces, nc), np.bool_)
    n_seen = 0
    improved, best_lam, best_x, best_rounds, best_size = False, lam, x, 0, 0
    for g in range(guesses.shape[0]):
        repeat = False
        for r in range(n_seen):
            if np.array_equal(seen[r], guesses[g]):
                repeat = True
                break
        if repeat:
            continue
        if n_seen >= max_faces:
            break
        found, res, lam_f, x_f, rounds, size, n_seen = active_set(
            lapack, A, B, identity, free_mask, free, comp, e, sa, sb, norm_a, norm_b, lam, x,
            guesses[g], scale, min(10, max_faces - n_seen), seen, n_seen, exact, sign_tol)
        if found and res < best_res:
            best_res, best_lam, best_x, best_rounds, best_size = res, lam_f, x_f, rounds, size
            improved = True
        if best_res <= exact:
            break
    return improved, best_lam, best_x, best_rounds, best_size


@njit(cache=True, nogil=True)
def spg_run(lapack, A, B, identity, free, comp, norm_a, norm_b, x0, has_x0, tol, maxiter, memory,
            gamma, refresh, start_eigen):
    """meicp._formulations.spg.run without equilibration: its start on the cone (x0 projected,
    else the better projection of ±v, else x_C = 1) and the ascent. Returns (λ, x, iterations,
    status, residual, how: 0 x0, 1 projected top eigenvector, 2 ones)."""
    n = A.shape[0]
    how, x = -1, np.zeros(n)
    if has_x0:
        x = projected(x0, comp)
        if np.any(x != 0.0):
            how = 0
    if how < 0 and start_eigen:
        _, _, v = top_pair(lapack, A, B, identity)
        plus, minus = projected(v, comp), projected(-v, comp)
        if np.any(plus != 0.0) and np.any(minus != 0.0):
            how = 1
            x = minus if rayleigh(A, B, identity, minus) > rayleigh(A, B, identity, plus) else plus
        elif np.any(plus != 0.0):
            how, x = 1, plus
        elif np.any(minus != 0.0):
            how, x = 1, minus
    if how < 0:
        how, x = 2, np.zeros(n)
        x[comp] = 1.0
        if comp.shape[0] == 0:
            x[free] = 1.0
    empty_i, empty_d = np.zeros(1, np.int64), np.zeros(1)
    Am, Bm = (A, empty_i, empty_i, empty_d), (B, empty_i, empty_i, empty_d)
    ax, bx, g = np.empty(n), np.empty(n), np.empty(n)
    state, recent = np.zeros(7), np.zeros(max(memory, 1))
    start(Am, Bm, identity, x, ax, bx, g, state, recent)
    status = ascend(Am, Bm, identity, free, comp, norm_a, norm_b, x, ax, bx, g, state, recent,
                    tol, maxiter, maxiter, gamma, refresh)
    return state[0], x, int(state[2]), status, state[3], how


#: what :func:`spg_solve` reports beside the pair, by position in its ``info`` array
INFO = ("nit", "status", "iterations", "how", "rounds", "support", "spg_residual", "top",
        "bailed", "planned", "best_start", "kind0", "kind1", "kind2", "kind3")
# kind0…: the start set's candidates by number: 0 the better projection of ±v, 1 x_C = 1, 2 |v|,
# 3 the other projection (meicp._lean.KINDS names them)


@njit(cache=True, nogil=True)
def spg_solve(lapack, A, B, identity, free_mask, free, comp, e, sa, sb, norm_a, norm_b, tol, coarse,
              maxiter, x0, has_x0, start_set, memory, gamma, refresh, start_eigen, exact,
              sign_tol, target, coarse_faces, final_faces, cap_min, cap_factor, level):
    """meicp._solve's starts for spg on a small dense problem (one start, the default start set
    without x0), each run, polished and judged as in meicp._stages.run_start: returns (λ, x,
    residual, w, the (λ, residual) of each start, info (INFO), the top eigenvector). ``bailed`` is
    1 when a start needed a refinement stage, which this does not do (the caller then solves
    the problem the ordinary way)."""
    n = A.shape[0]
    info = np.zeros(len(INFO))
    cap_none = 20000 if maxiter < 0 else maxiter
    gap_scale = sa / sb if sb > 0 else np.inf
    starts = np.zeros((4, n))
    count, top, top_v = 1, np.nan, np.zeros(n)
    have_first = has_x0
    if has_x0:
        starts[0] = x0
    elif start_set:
        ok, top, top_v = top_pair(lapack, A, B, identity)
        if not ok:
            info[8] = 1.0                                    # LAPACK failed: not here
            return 0.0, top_v, np.inf, top_v, np.zeros((0, 2)), info, top_v
        plus, minus = projected(top_v, comp), projected(-top_v, comp)
        if rayleigh(A, B, identity, minus) > rayleigh(A, B, identity, plus):
            plus, minus = minus, plus
        ones = np.zeros(n)
        ones[comp] = 1.0
        count = 0
        for c in range(4):
            cand = plus if c == 0 else ones if c == 1 else np.abs(top_v) if c == 2 else minus
            fresh = np.any(cand != 0.0)
            for o in range(count):
                fresh = fresh and not np.array_equal(cand, starts[o])
            if fresh:
                starts[count] = cand
                info[11 + count] = c
                count += 1
        have_first = count > 0
        count = max(count, 1)
    found = np.zeros((count, 2))
    n_found = 0
    best_ok, best_success, best_lam, best_res = False, False, 0.0, np.inf
    best_x = np.zeros(n)
    nit_total, first_nit = 0, 0
    run_tol = max(tol, coarse)
    for k in range(count):
        extra = k > 0
        if extra and (not best_ok or not best_success
                      or best_lam >= top - tol * (gap_scale + abs(best_lam))):
            continue                                         # settled: no start can do better
        x_start, has_start = starts[k], have_first or extra
        cap = cap_none if (not extra or maxiter >= 0) else max(cap_min, cap_factor * first_nit)
        if extra:                                            # screened at the coarse tolerance
            lam_s, x_s, it_s, _, _, _ = spg_run(lapack, A, B, identity, free, comp, norm_a, norm_b,
                                                x_start, True, run_tol, cap, memory, gamma,
                                                refresh, start_eigen)
            nit_total += it_s
            if best_ok and best_success and np.isfinite(lam_s) and not (
                    lam_s > best_lam + level * (gap_scale + abs(best_lam))):
                found[n_found, 0], found[n_found, 1] = lam_s, np.inf
                n_found += 1
                continue
            x_start = x_s
        lam, x, it, status, spg_res, how = spg_run(lapack, A, B, identity, free, comp, norm_a,
                                                   norm_b, x_start, has_start, run_tol, cap,
                                                   memory, gamma, refresh, start_eigen)
        rounds, size = -1, 0
        if np.all(np.isfinite(x)) and np.any(x != 0.0):
            improved, lam_p, x_p, r_p, s_p = polish(
                lapack, A, B, identity, free_mask, free, comp, e, sa, sb, norm_a, norm_b, lam, x,
                coarse_faces if run_tol > tol else final_faces, exact, sign_tol, target)
            if improved:
                lam, x, rounds, size = lam_p, x_p, r_p, s_p
        if run_tol > tol and residual(A, B, identity, free, comp, e, sa, sb, lam, x) > tol:
            info[8] = 1.0                                    # a refinement stage: not here
            return best_lam, best_x, best_res, best_x, found[:n_found], info, top_v
        nit_total += it
        if k == 0:
            first_nit = it
        x = normalise(x, comp)
        res = residual(A, B, identity, free, comp, e, sa, sb, lam, x)
        success = res <= tol
        found[n_found, 0], found[n_found, 1] = lam, res
        n_found += 1
        better = (not best_ok or (success != best_success and success)
                  or (success == best_success and (lam > best_lam if success else res < best_res)))
        if better:
            best_ok, best_success, best_lam, best_res, best_x = True, success, lam, res, x
            info[1], info[2], info[3], info[4], info[5] = status, it, how, rounds, size
            info[6], info[10] = spg_res, k
    info[0], info[7], info[9] = nit_total, top, count
    w = np.full(n, np.nan)
    if np.isfinite(best_res):
        w_scaled, _, k = scaled_w(A, B, identity, e, sa, sb, best_lam, best_x)
        for i in range(n):
            w[i] = math.ldexp(w_scaled[i], k)
    return best_lam, best_x, best_res, w, found[:n_found], info, top_v


@njit(cache=True, nogil=True)
def csr_face_product(M, J, keep, pos, xJ, absolute):
    """(M_JJ·x_J, and |M_JJ|·|x_J| when ``absolute``) for M = (dense, indptr, indices, data) in
    CSR, J = flatnonzero(keep), pos[J] = 0, 1, …: each row's stored entries with a column in J
    summed in their stored order, as scipy's product of M[J][:, J] sums them; and the face's
    number of stored entries and of nonzero diagonal ones (B_JJ.nnz, count_nonzero(diag))."""
    _, indptr, indices, data = M
    m = xJ.shape[0]
    out, out_abs = np.zeros(m), np.zeros(m)
    stored, diagonal = 0, 0
    for a in range(m):
        i = J[a]
        s, t = 0.0, 0.0
        for kk in range(indptr[i], indptr[i + 1]):
            c = indices[kk]
            if keep[c]:
                s += data[kk] * xJ[pos[c]]
                if absolute:
                    t += abs(data[kk]) * abs(xJ[pos[c]])
                stored += 1
                if c == i and data[kk] != 0.0:
                    diagonal += 1
        out[a], out_abs[a] = s, t
    return out, out_abs, stored, diagonal


@njit(cache=True, nogil=True)
def _estimable(lam, x):
    """Whether λ's accuracy is estimated at (λ, x): both finite, x nonzero."""
    if not np.isfinite(lam):
        return False
    nonzero = False
    for v in x:
        if not np.isfinite(v):
            return False
        nonzero = nonzero or v != 0.0
    return nonzero


@njit(cache=True, nogil=True)
def _face_of(x, w, free_mask, comp, scale):
    """The face of (x, w) as meicp._accuracy reads it: F and the i ∈ C with x_i·scale > w_i."""
    keep = free_mask.copy()
    for i in comp:
        if x[i] * scale > w[i]:
            keep[i] = True
    return keep


@njit(cache=True, nogil=True)
def _norms1(AJ, BJ):
    """‖A_JJ‖₁ and ‖B_JJ‖₁ (largest column sums)."""
    m = AJ.shape[0]
    na, nb = 0.0, 0.0
    for c in range(m):
        sa, sb = 0.0, 0.0
        for q in range(m):
            sa += abs(AJ[q, c])
            sb += abs(BJ[q, c])
        na, nb = max(na, sa), max(nb, sb)
    return na, nb


@njit(cache=True, nogil=True)
def _lower_solve(L, r):
    """L⁻¹r by forward substitution (L lower triangular)."""
    z = r.copy()
    for i in range(z.shape[0]):
        t = z[i]
        for j in range(i):
            t -= L[i, j] * z[j]
        z[i] = t / L[i, i]
    return z


@njit(cache=True, nogil=True)
def _accuracy_out(out, r_bound, xJ, xbx, na, nb, lam, rigorous, bound, trust):
    """Fill ``out`` (ACCURACY) from the face's numbers: the condition estimate with y = x_J (the
    face is symmetric) and, without a rigorous bound, the first-order one."""
    ybx = abs(xbx)
    ny = np.sqrt(dot(xJ, xJ))
    first_order = np.sqrt(dot(r_bound, r_bound)) * ny / ybx if ybx > 0 else np.inf
    condition = ((na + abs(lam) * nb) * ny / (abs(lam) * ybx) if ybx > 0 and lam != 0
                 else np.inf)
    if not rigorous:
        bound = first_order
    out[0], out[1], out[2] = 1.0, condition, bound
    out[3], out[4] = 1.0 if rigorous else 0.0, 1.0 if bound <= trust * abs(lam) else 0.0
    return out


@njit(cache=True, nogil=True)
def lam_accuracy_sparse(lapack, A, B, Ad, Bd, free_mask, comp, norm_a, norm_b, lam, x, trust):
    """:func:`lam_accuracy` of a problem held in CSR (A, B as (dense, indptr, indices, data),
    Ad, Bd dense copies), as meicp._accuracy.accuracy computes it there: w, r and r's rounding
    by the sparse products in scipy's order, and the residual bound of a diagonal B_JJ
    (sqrt(Σ(|r| + rounding)²/d)/‖x_J‖_B) when B_JJ stores its diagonal only, else the dense
    one of :func:`lam_accuracy` on B_JJ densified."""
    out = np.array([0.0, np.nan, np.nan, 0.0, 0.0])
    if not _estimable(lam, x):
        return out
    x = normalise(x, comp)
    n = x.shape[0]
    bx_full, ax_full = np.empty(n), np.empty(n)
    matvec(B, x, bx_full)
    matvec(A, x, ax_full)
    w = lam * bx_full - ax_full
    keep = _face_of(x, w, free_mask, comp, norm_a + abs(lam) * norm_b)
    J = np.flatnonzero(keep)
    m = J.shape[0]
    if m == 0:
        return out
    pos = np.full(n, -1, np.int64)
    for a in range(m):
        pos[J[a]] = a
    xJ = x[J]
    nrm = np.sqrt(dot(xJ, xJ))
    if not nrm > 0:
        return out
    xJ = xJ / nrm
    ax, ax_abs, _, _ = csr_face_product(A, J, keep, pos, xJ, True)
    bx, bx_abs, stored, diagonal = csr_face_product(B, J, keep, pos, xJ, True)
    r = ax - lam * bx
    rounding = (m + 2) * np.finfo(np.float64).eps * (ax_abs + abs(lam) * bx_abs)
    r_bound = np.abs(r) + rounding
    AJ, BJ = face(Ad, Bd, J)
    na, nb = _norms1(AJ, BJ)
    xbx = dot(xJ, bx)
    rigorous, bound = False, np.nan
    if xbx > 0:
        if stored == diagonal:                   # B_JJ diagonal
            total = 0.0
            for a in range(m):
                total += r_bound[a] ** 2 / BJ[a, a]
            rigorous, bound = True, np.sqrt(total / xbx)
        else:
            ok, L = cholesky(lapack, BJ)
            low = 1.0
            if ok:
                ok, values = sygvd_values(lapack, BJ, np.eye(m))
                low = values[0]
                ok = ok and low > 0
            if ok:
                z = _lower_solve(L, r)
                rigorous = True
                bound = (np.sqrt(dot(z, z)) + np.sqrt(dot(rounding, rounding)) / np.sqrt(low)) \
                    / np.sqrt(xbx)
    return _accuracy_out(out, r_bound, xJ, xbx, na, nb, lam, rigorous, bound, trust)


@njit(cache=True, nogil=True)
def spg_batch(lapack, A, B, identity, free_mask, e, sa, sb, norm_a, norm_b, tol, coarse, maxiter,
              x0, has_x0, start_set, memory, gamma, refresh, start_eigen, exact, sign_tol, target,
              coarse_faces, final_faces, cap_min, cap_factor, level, trust):
    """:func:`spg_solve` and, for a pair within tol, :func:`lam_accuracy` of m dense problems of
    one size n in one call (meicp._batch): the problems' matrices stacked (m, n, n), their free
    masks (m, n), scale exponents, scaled and plain norms, starts and flags (m); the options
    shared. Returns the stacked results: λ, x, residual, w, the starts' (λ, residual) (m, 4, 2)
    and their counts, info (m, INFO), the top eigenvectors, and the accuracy (m, ACCURACY)."""
    m, n = A.shape[0], A.shape[1]
    lam, res = np.empty(m), np.empty(m)
    X, W, top_v = np.empty((m, n)), np.empty((m, n)), np.empty((m, n))
    found, counts = np.full((m, 4, 2), np.nan), np.zeros(m, np.int64)
    info, acc = np.zeros((m, len(INFO))), np.zeros((m, len(ACCURACY)))
    for k in range(m):
        mask = free_mask[k]
        free, comp = np.flatnonzero(mask), np.flatnonzero(~mask)
        l, x, r, w, f, inf, v = spg_solve(
            lapack, A[k], B[k], identity[k], mask, free, comp, e[k], sa[k], sb[k], norm_a[k],
            norm_b[k], tol, coarse, maxiter, x0[k], has_x0[k], start_set, memory, gamma,
            refresh, start_eigen, exact, sign_tol, target, coarse_faces, final_faces, cap_min,
            cap_factor, level)
        lam[k], res[k], X[k], W[k], top_v[k], info[k] = l, r, x, w, v, inf
        counts[k] = f.shape[0]
        found[k, :f.shape[0]] = f
        if inf[8] == 0.0 and r <= tol:
            acc[k] = lam_accuracy(lapack, A[k], B[k], identity[k], mask, comp, norm_a[k],
                                  norm_b[k], l, x, trust)
    return lam, X, res, W, found, counts, info, top_v, acc


#: what :func:`lam_accuracy` returns, by position: meicp._accuracy.Accuracy's numbers
ACCURACY = ("estimated", "condition", "bound", "rigorous", "trusted")


@njit(cache=True, nogil=True)
def lam_accuracy(lapack, A, B, identity, free_mask, comp, norm_a, norm_b, lam, x, trust):
    """meicp._accuracy.accuracy of (λ, x) on a small dense problem with A symmetric and B
    positive definite, step for step: the face J of x, the residual r of its unit x_J there and
    r's rounding, the residual bound (‖L⁻¹r‖ + ‖rounding‖/√λ_min(B_JJ))/‖x_J‖_B from the
    Cholesky factor L of B_JJ (the first-order bound when that fails) and the condition
    estimate with y = x_J. Returns an array (ACCURACY); estimated 0 where accuracy returns
    Accuracy() (nothing estimated)."""
    out = np.array([0.0, np.nan, np.nan, 0.0, 0.0])
    if not _estimable(lam, x):
        return out
    x = normalise(x, comp)
    w = lam * product(B, identity, x) - np.dot(A, x)
    keep = _face_of(x, w, free_mask, comp, norm_a + abs(lam) * norm_b)
    J = np.flatnonzero(keep)
    m = J.shape[0]
    if m == 0:
        return out
    AJ, BJ = face(A, B, J)
    xJ = x[J]
    nrm = np.sqrt(dot(xJ, xJ))
    if not nrm > 0:
        return out
    xJ = xJ / nrm
    bx = product(BJ, identity, xJ)
    r = np.dot(AJ, xJ) - lam * bx
    ax_abs = np.dot(np.abs(AJ), np.abs(xJ))
    bx_abs = np.abs(xJ) if identity else np.dot(np.abs(BJ), np.abs(xJ))
    rounding = (m + 2) * np.finfo(np.float64).eps * (ax_abs + abs(lam) * bx_abs)
    r_bound = np.abs(r) + rounding
    na, nb = _norms1(AJ, BJ)
    xbx = dot(xJ, bx)
    rigorous, bound = False, np.nan
    if xbx > 0:
        ok, low, z = True, 1.0, r
        if not identity:
            ok, L = cholesky(lapack, BJ)
            if ok:
                ok, values = sygvd_values(lapack, BJ, np.eye(m))
                low = values[0]
                ok = ok and low > 0
            if ok:                               # z = L⁻¹r
                z = _lower_solve(L, r)
        if ok:
            rigorous = True
            bound = (np.sqrt(dot(z, z)) + np.sqrt(dot(rounding, rounding)) / np.sqrt(low)) \
                / np.sqrt(xbx)
    return _accuracy_out(out, r_bound, xJ, xbx, na, nb, lam, rigorous, bound, trust)


#: B's smallest eigenvalue needs no eigensolve in :func:`dense_properties` when its Cholesky
#: factor L (n ≤ PROOF_MAX) shows λ_min ≥ 1/‖L⁻¹‖_F² ≥ PROOF_MARGIN·max|B_ij|: LLᵀ is B to
#: ~n²·eps·max|B_ij| (1e-9 of it at n = 200), and dsyevr's λ_min is within ~n·eps·‖B‖ of the
#: exact one, so it exceeds the test's n·eps·max|B_ij| as well: the same answer
PROOF_MAX, PROOF_MARGIN = 200, 1e-6


@njit(cache=True, nogil=True)
def inverse_frobenius2(L):
    """‖L⁻¹‖_F² of a lower triangular L (its lower triangle; L⁻¹'s columns by substitution)."""
    n = L.shape[0]
    y = np.empty(n)
    total = 0.0
    for c in range(n):
        for i in range(c, n):
            s = 1.0 if i == c else 0.0
            for j in range(c, i):
                s -= L[i, j] * y[j]
            y[i] = s / L[i, i]
            total += y[i] * y[i]
    return total


#: what :func:`dense_properties` returns, by position
PROPERTIES = ("scaled_norm_a", "scaled_norm_b", "asymmetry_a", "asymmetry_b", "b_spd",
              "row_spread", "b_identity", "spg_equilibrates")


@njit(cache=True, nogil=True)
def scaled_norm1(M, e):
    """meicp._inputs.scaled_norm1 of a dense square M: the column sums of |M|·2^−e, summed row
    after row as numpy sums along axis 0, and their largest (0 when M is empty)."""
    n = M.shape[0]
    sums = np.zeros(M.shape[1])
    for i in range(n):
        for j in range(M.shape[1]):
            sums[j] += math.ldexp(abs(M[i, j]), -e)
    top = 0.0
    for v in sums:
        top = max(top, v) if not np.isnan(v) else v
    return top


@njit(cache=True, nogil=True)
def dense_properties(lapack, A, B, e, spread, lwork, liwork):
    """The checks a small dense problem's solve makes, by the same operations (meicp._batch
    computes them here for many problems): ‖A‖₁, ‖B‖₁ in units of 2^e (MEiCP.scaled_norms),
    max|M − Mᵀ| of A and B (meicp._inputs.is_symmetric_to), whether B is positive definite as
    meicp._lean.is_spd_dense decides it (−1: not asked, B not symmetric; −2: dsyevr failed),
    the spread of the row measures meicp._equilibrate.equilibration looks at first, and
    :func:`dense_checks`. Returns an array (PROPERTIES)."""
    n = A.shape[0]
    out = np.zeros(len(PROPERTIES))
    sa, sb = scaled_norm1(A, e), scaled_norm1(B, e)
    asym_a, asym_b, scale_b = 0.0, 0.0, 0.0
    for i in range(n):
        for j in range(n):
            asym_a = max(asym_a, abs(A[i, j] - A[j, i]))
            asym_b = max(asym_b, abs(B[i, j] - B[j, i]))
            scale_b = max(scale_b, abs(B[i, j]))
    norm_b = math.ldexp(sb, e)
    spd = -1.0
    if asym_b <= 1e-12 * max(norm_b, np.finfo(np.float64).tiny):
        spd = 0.0
        if scale_b != 0.0:
            ok, L = cholesky(lapack, B)
            if ok and n <= PROOF_MAX and inverse_frobenius2(L) * PROOF_MARGIN * scale_b <= 1.0:
                spd = 1.0       # λ_min ≥ 1/‖L⁻¹‖_F² ≥ PROOF_MARGIN·max|B|: dsyevr says so too
            elif ok:
                ok, low = lowest_eigenvalue(lapack, B, lwork, liwork)
                spd = -2.0 if not ok else (1.0 if low > n * np.finfo(np.float64).eps * scale_b
                                           else 0.0)
    # meicp._equilibrate._measure at e = 1: each row's largest |entry| over the matrix's
    ra, rb = np.zeros(n), np.zeros(n)
    for i in range(n):
        for j in range(n):
            ra[i] = max(ra[i], abs(A[i, j]))
            rb[i] = max(rb[i], abs(B[i, j]))
    top_a, top_b = ra.max(), rb.max()
    high, low_m = -np.inf, np.inf
    for i in range(n):
        m = max(ra[i] / top_a if top_a > 0 else 0.0, rb[i] / top_b if top_b > 0 else 0.0)
        m = m if m > 0 else 1.0
        high, low_m = max(high, m), min(low_m, m)
    identity, equilibrates = dense_checks(A, B, spread)
    out[0], out[1], out[2], out[3], out[4] = sa, sb, asym_a, asym_b, spd
    out[5], out[6], out[7] = high / low_m, 1.0 if identity else 0.0, 1.0 if equilibrates else 0.0
    return out


@njit(cache=True, nogil=True)
def dense_checks(A, B, spread):
    """(B is exactly I, spg would equilibrate): meicp._compiled.is_identity and whether
    meicp._formulations.spg.diagonal_scaling gives a scaling (its d spreads over more than
    ``spread``), by the same operations."""
    n = A.shape[0]
    identity = True
    for r in range(n):
        for c in range(n):
            if B[r, c] != (1.0 if r == c else 0.0):
                identity = False
    a, b = np.abs(np.diag(A).copy()), np.diag(B).copy()
    top_a, top_b = a.max(), b.max()
    weight = (a / top_a if top_a > 0 else np.zeros(n)) + b / top_b
    d = 1.0 / np.sqrt(weight)
    return identity, d.max() > spread * d.min()


# -- exact enumeration of the faces (meicp._formulations.enumerate, step for step) ---------------
#: meicp._proofs' constants, repeated here (a kernel reads no other module's globals: see the
#: module docstring); tests/test_enumerate_kernel.py checks that they are the same numbers.
#: These kernels divide as numpy does (error_model "numpy": x/0 is ±inf or nan, as an infinite
#: eigenvalue α/β of a singular B is in scipy), not raising as Python does
UNIT_ROUNDOFF, UNDERFLOW, SUM_SLACK = 2.0 ** -53, 2.0 ** -1000, 1.01


@njit(cache=True, nogil=True, error_model="numpy")
def _gamma(k):
    """γ_k = k·u/(1 − k·u) (meicp._proofs.gamma)."""
    return k * UNIT_ROUNDOFF / (1.0 - k * UNIT_ROUNDOFF)


@njit(cache=True, nogil=True, error_model="numpy")
def sygvd(lapack, A, B):
    """Every eigenpair of (A, B), B positive definite, ascending: dsygvd as
    scipy.linalg.eigh(A, B) calls it (jobz V, the lower triangles, the f2py wrapper's workspace
    1 + 6n + 2n², 3 + 5n). (ok, values, vectors)."""
    n = A.shape[0]
    a, b = np.asfortranarray(A), np.asfortranarray(B)
    lwork, liwork = 1 + 6 * n + 2 * n * n, 3 + 5 * n
    ints = np.array([1, n, lwork, liwork, 0], np.int32)       # itype n lwork liwork info
    jobz, uplo = _chars("V"), _chars("L")
    w, work, iwork = np.empty(n), np.empty(lwork), np.empty(liwork, np.int32)
    call_pointer(lapack[1], (
        ints[0:].ctypes.data, jobz.ctypes.data, uplo.ctypes.data, ints[1:].ctypes.data,
        a.ctypes.data, ints[1:].ctypes.data, b.ctypes.data, ints[1:].ctypes.data,
        w.ctypes.data, work.ctypes.data, ints[2:].ctypes.data, iwork.ctypes.data,
        ints[3:].ctypes.data, ints[4:].ctypes.data))
    return ints[4] == 0, w, a


@njit(cache=True, nogil=True, error_model="numpy")
def ggev(lapack, A, B):
    """Every eigenpair of the real pencil (A, B): dggev as scipy.linalg.eig(A, B) calls it (its
    workspace query first), λ = α/β, a complex pair's vectors made from the two real columns,
    each column over its 2-norm. (ok, values, vectors), complex."""
    n = A.shape[0]
    a, b = np.asfortranarray(A), np.asfortranarray(B)
    ints = np.array([n, 1, -1, 0], np.int32)                  # n ldvl lwork info
    jobvl, jobvr = _chars("N"), _chars("V")
    ar, ai, beta = np.empty(n), np.empty(n), np.empty(n)
    vl, vr = np.empty(1), np.empty((n, n)).T                  # Fortran n×n
    query = np.empty(1)
    for attempt in range(2):
        work = query if attempt == 0 else np.empty(max(int(query[0]), 1))
        ints[2] = -1 if attempt == 0 else work.shape[0]
        call_pointer(lapack[4], (
            jobvl.ctypes.data, jobvr.ctypes.data, ints[0:].ctypes.data, a.ctypes.data,
            ints[0:].ctypes.data, b.ctypes.data, ints[0:].ctypes.data, ar.ctypes.data,
            ai.ctypes.data, beta.ctypes.data, vl.ctypes.data, ints[1:].ctypes.data,
            vr.ctypes.data, ints[0:].ctypes.data, work.ctypes.data, ints[2:].ctypes.data,
            ints[3:].ctypes.data))
        if ints[3] != 0:
            return False, np.zeros(n, np.complex128), np.zeros((n, n), np.complex128)
    vals = np.empty(n, np.complex128)
    for k in range(n):
        vals[k] = complex(ar[k] / beta[k], ai[k] / beta[k])
    V = np.empty((n, n), np.complex128)
    V[:, :] = vr
    for k in range(n):            # scipy's _make_complex_eigvecs (and its LAPACK work-around)
        if vals[k].imag > 0 or (k + 1 < n and vals[k + 1].imag < 0):
            for i in range(n):
                V[i, k] = complex(vr[i, k], vr[i, k + 1])
                V[i, k + 1] = complex(vr[i, k], -vr[i, k + 1])
    for k in range(n):
        s = 0.0
        for i in range(n):
            s += abs(V[i, k]) ** 2
        V[:, k] /= np.sqrt(s)
    return True, vals, V


@njit(cache=True, nogil=True, error_model="numpy")
def enclose(A, B, vals, V):
    """meicp._enclosure.enclose after its eigensolve, the same bounds with the same a-priori
    constants (its module docstring: the proof holds for products and sums formed in any order):
    the Gershgorin discs of D + (BV)⁻¹R for the proposal (vals, V), both real (a symmetric
    pencil's) or both complex. Returns (ok, V with
    each column over its entry of largest modulus, radius, component label, real, off_axis,
    vector_radius)."""
    m = A.shape[0]
    radius = np.full(m, np.inf)
    label = np.zeros(m, np.int64)
    real, off_axis = np.zeros(m, np.bool_), np.zeros(m, np.bool_)
    vector_radius = np.full((m, m), np.inf)
    for k in range(m):
        if not np.isfinite(vals[k]):
            return False, V, radius, label, real, off_axis, vector_radius
        for i in range(m):
            if not np.isfinite(V[i, k]):
                return False, V, radius, label, real, off_axis, vector_radius
    V = V.copy()
    for k in range(m):            # column over its first entry of largest modulus, that one 1
        top, big = 0, -1.0
        for i in range(m):
            if abs(V[i, k]) > big:
                top, big = i, abs(V[i, k])
        pivot = V[top, k]
        for i in range(m):
            V[i, k] = V[i, k] / pivot
        V[top, k] = 1.0
    Ac, Bc = np.empty_like(V), np.empty_like(V)          # A, B in the proposal's type
    Ac[:, :] = A
    Bc[:, :] = B
    absA, absB, absV, absD = np.abs(A), np.abs(B), np.abs(V), np.abs(vals)
    g = _gamma(2 * m + 8)
    BV = Bc @ V
    R = Ac @ V - BV * vals
    BVabs = absB @ absV
    R_bound = (np.abs(R) + 2 * g * (absA @ absV + BVabs * absD)) * SUM_SLACK + UNDERFLOW
    try:
        Y = np.linalg.inv(BV)
    except Exception:             # singular to working precision: nothing is proven
        return False, V, radius, label, real, off_axis, vector_radius
    if not np.all(np.isfinite(Y)):
        return False, V, radius, label, real, off_axis, vector_radius
    absY = np.abs(Y)
    F = np.eye(m) - Y @ BV
    F_bound = (np.abs(F) + 2 * g * (absY @ np.abs(BV)) + 2 * g * (absY @ BVabs)) * SUM_SLACK
    phi = F_bound.sum(axis=1).max() * SUM_SLACK
    if not phi < 0.5:
        return False, V, radius, label, real, off_axis, vector_radius
    c = phi / (1.0 - phi) * absY.sum(axis=1).max() * SUM_SLACK
    radius = ((absY @ R_bound).sum(axis=1) + c * R_bound.sum()) * SUM_SLACK ** 2
    if not np.all(np.isfinite(radius)):
        return False, V, np.full(m, np.inf), label, real, off_axis, vector_radius
    shrink = 1 - 4 * np.finfo(np.float64).eps
    for i in range(m):            # connected unions of the discs: label propagation
        label[i] = i
    for _ in range(m):
        changed = False
        new = label.copy()
        for i in range(m):
            for j in range(m):
                if abs(vals[i] - vals[j]) * shrink <= radius[i] + radius[j] and label[j] < new[i]:
                    new[i] = label[j]
        for i in range(m):
            changed = changed or new[i] != label[i]
        label = new
        if not changed:
            break
    for k in range(m):
        off_axis[k] = abs(vals[k].imag) > radius[k] * SUM_SLACK
        alone = True
        for j in range(m):
            alone = alone and (j == k or label[j] != label[k])
        real_vector = True
        for i in range(m):
            real_vector = real_vector and V[i, k].imag == 0
        real[k] = alone and vals[k].imag == 0 and real_vector
    for k in range(m):
        if not real[k]:
            continue
        eps = np.zeros(m)
        for j in range(m):
            if j == k:
                continue
            gap = abs(vals[j] - vals[k]) * shrink - radius[k]
            if not gap > 0:
                real[k] = False
                break
            eps[j] = radius[j] / gap
        if not real[k] or not eps.max() < 1.0:
            real[k] = False
            continue
        vector_radius[:, k] = (absV @ eps) * SUM_SLACK ** 2
    return True, V, radius, label, real, off_axis, vector_radius


@njit(cache=True, nogil=True, error_model="numpy")
def face_bound(A, B, J, pos_S, O, ok, vals, V, radius, label, real, off_axis, vector_radius):
    """meicp._formulations.enumerate._face_bound: the largest λ a solution on the face J with
    support at positions ``pos_S`` of J could have (proven; −inf: none; inf: not enclosed)."""
    if not ok:
        return np.inf
    m = J.shape[0]
    bound = -np.inf
    for k in range(m):            # clusters that may hold real eigenvalues count with their top
        if real[k]:
            continue
        top, meets = -np.inf, False
        for j in range(m):
            if label[j] == label[k]:
                top = max(top, vals[j].real + radius[j])
                meets = meets or not off_axis[j]
        if meets:
            bound = max(bound, top)
    idx = np.flatnonzero(real)
    if idx.size == 0:
        return bound
    Vr = np.empty((m, idx.size))
    E = np.empty((m, idx.size))
    for c in range(idx.size):
        for i in range(m):
            Vr[i, c] = V[i, idx[c]].real
            E[i, c] = vector_radius[i, idx[c]]
    lam, r = vals[idx].real.copy(), radius[idx].copy()
    below, above = np.zeros(idx.size, np.bool_), np.zeros(idx.size, np.bool_)
    if O.size:
        AO, BO = np.empty((O.size, m)), np.empty((O.size, m))
        for a in range(O.size):
            for b in range(m):
                AO[a, b], BO[a, b] = A[O[a], J[b]], B[O[a], J[b]]
        W = (BO @ Vr) * lam - AO @ Vr
        absV, absBO, absAO = np.abs(Vr), np.abs(BO), np.abs(AO)
        g = _gamma(2 * m + 8)
        Werr = (r * (absBO @ (absV + E)) + np.abs(lam) * (absBO @ E) + absAO @ E
                + g * (np.abs(lam) * (absBO @ absV) + absAO @ absV)) * SUM_SLACK ** 2
        for c in range(idx.size):
            for a in range(O.size):
                below[c] = below[c] or W[a, c] + Werr[a, c] < 0
                above[c] = above[c] or W[a, c] - Werr[a, c] > 0
    for c in range(idx.size):     # meicp._formulations.enumerate._excluded
        pos, neg = False, False
        for i in pos_S:
            pos = pos or Vr[i, c] - E[i, c] > 0
            neg = neg or Vr[i, c] + E[i, c] < 0
        if pos_S.size:
            out = (pos and neg) or (pos and below[c]) or (neg and not pos and above[c])
        else:
            out = below[c] and above[c]
        if not out:
            bound = max(bound, lam[c] + r[c])
    return bound


@njit(cache=True, nogil=True, error_model="numpy")
def real_pairs(A, B, vals, V, ok, radius):
    """meicp._enclosure.real_eigenpairs: the real eigenpairs to try, the exactly real ones with
    their vectors, then those rounding split into λ ± iε within their bound (one per conjugate
    pair) with the smallest right singular vector of A − λB. (λ, unit columns)."""
    m = A.shape[0]
    keep = np.zeros(m, np.bool_)
    for k in range(m):
        bound = 1e-9 * max(1.0, abs(vals[k]))
        if ok and np.isfinite(radius[k]):
            bound = max(bound, radius[k])
        keep[k] = np.isfinite(vals[k]) and abs(vals[k].imag) <= bound
    near = []
    for k in range(m):
        if keep[k] and vals[k].imag < 0:
            paired = False            # its conjugate kept with Im > 0 stands for both
            for j in range(m):
                paired = paired or (keep[j] and vals[j].imag > 0
                                    and vals[j] == np.conj(vals[k]))
            if not paired:
                near.append(k)
        elif keep[k] and vals[k].imag > 0:
            near.append(k)
    near.sort()
    exact = np.flatnonzero(keep & (vals.imag == 0))
    lams = np.empty(exact.size + len(near))
    X = np.empty((m, exact.size + len(near)))
    count = 0
    for k in exact:
        lams[count] = vals[k].real
        X[:, count] = V[:, k].real
        count += 1
    for k in near:
        lam = vals[k].real
        _, _, vh = np.linalg.svd(A - lam * B)
        lams[count] = lam
        X[:, count] = vh[-1]
        count += 1
    for c in range(count):
        s = 0.0
        for i in range(m):
            s += X[i, c] * X[i, c]
        if s != 0:
            X[:, c] /= np.sqrt(s)
    return lams, X


@njit(cache=True, nogil=True, error_model="numpy")
def _proven(A, B, J, pos_S, O, vals, V, prove):
    """The enclosure of a face's proposal (vals, V) and what the search needs of it: (its face
    bound, −inf unless ``prove``; the top of every disc, inf when not enclosed; ok, V scaled,
    the radii)."""
    m = J.shape[0]
    AJ, BJ = face(A, B, J)
    ok, Vs, radius, label, real, off_axis, vector_radius = enclose(AJ, BJ, vals, V)
    bound = -np.inf
    if prove:
        bound = face_bound(A, B, J, pos_S, O, ok, vals, Vs, radius, label, real, off_axis,
                           vector_radius)
    top = -np.inf
    for k in range(m):
        top = max(top, vals[k].real + radius[k]) if ok else np.inf
    return bound, top, ok, Vs, radius


@njit(cache=True, nogil=True, error_model="numpy")
def _accepted(A, B, free, comp, J, pos_S, cand_l, cand_V, accept, norm_a, norm_b):
    """The candidates of a face that solve the MEiCP to ``accept`` (meicp._formulations.
    enumerate._python_faces from the unit columns on): (λ, x as columns of an n×k array)."""
    n, m, k = A.shape[0], J.shape[0], cand_l.shape[0]
    cand_V = cand_V.copy()
    for c in range(k):            # unit columns
        s = 0.0
        for i in range(m):
            s += cand_V[i, c] * cand_V[i, c]
        cand_V[:, c] /= np.sqrt(s)
    if pos_S.size == 0:           # x_C = 0: the sign of x is the sign of w_C, both candidates
        both_l, both_V = np.empty(2 * k), np.empty((m, 2 * k))
        both_l[:k], both_l[k:] = cand_l, cand_l
        both_V[:, :k], both_V[:, k:] = cand_V, -cand_V
        cand_l, cand_V = both_l, both_V
    else:
        keep = np.zeros(k, np.bool_)
        for c in range(k):
            s = 0.0
            for i in pos_S:
                s += cand_V[i, c]
            if s < 0:
                cand_V[:, c] = -cand_V[:, c]
            low, big = np.inf, 0.0
            for i in range(m):
                big = max(big, abs(cand_V[i, c]))
            for i in pos_S:
                low = min(low, cand_V[i, c])
            keep[c] = low > 1e-12 * big       # strictly in the face
        cand_l, cand_V = cand_l[keep], np.ascontiguousarray(cand_V[:, keep])
    k = cand_l.shape[0]
    X = np.zeros((n, k))
    for a in range(m):
        X[J[a], :] = cand_V[a, :]
    W = (np.ascontiguousarray(B[:, J]) @ cand_V) * cand_l - np.ascontiguousarray(A[:, J]) @ cand_V
    good = np.zeros(k, np.bool_)
    for c in range(k):            # meicp._problem.residual_formula
        s = norm_a + abs(cand_l[c]) * norm_b
        res = 0.0
        for i in free:
            res = max(res, abs(W[i, c] / s) if s > 0 else 0.0)
        for i in comp:
            res = max(res, abs(min(X[i, c], W[i, c] / s if s > 0 else 0.0)))
        good[c] = res <= accept
    return cand_l[good], np.ascontiguousarray(X[:, good])


@njit(cache=True, nogil=True, error_model="numpy")
def enumerate_faces(lapack, A, B, free, comp, masks, symmetric, prove, accept, norm_a, norm_b,
                    covered, best):
    """meicp._formulations.enumerate._python_faces on the faces ``masks`` (bit i: comp[i] in the
    support), in their order: (the largest proven face bound, −inf when ``prove`` is False, the
    accepted λ, their x as columns of an n×k array before meicp._problem.normalise, False when
    LAPACK failed on a symmetric face). ``covered`` (one flag per mask, or empty: no pruning),
    ``best`` (one number, the largest λ accepted so far): a symmetric face whose every disc
    tops at most ``best`` marks its subfaces covered, and a covered face is skipped; the top
    counts in the bound (formulations/enumerate.md, Pruning)."""
    n, nc = A.shape[0], comp.shape[0]
    prune = covered.shape[0] > 0 and symmetric
    bound = -np.inf
    lams_out, xs_out = [], []
    for mask in masks:
        if prune and covered[mask]:
            continue
        S = np.array([comp[i] for i in range(nc) if (mask >> i) & 1], np.int64)
        O = np.array([comp[i] for i in range(nc) if not (mask >> i) & 1], np.int64)
        J = np.sort(np.concatenate((free, S)))
        m = J.shape[0]
        if m == 0:
            continue
        pos_S = np.searchsorted(J, S)
        AJ, BJ = face(A, B, J)
        top = np.inf
        if symmetric:
            solved, w, Z = sygvd(lapack, AJ, BJ)
            if not solved:        # scipy raises; the Python path does: no answer here
                return np.inf, np.empty(0), np.empty((n, 0)), False
            if prove or prune:
                face_top, top, _, _, _ = _proven(A, B, J, pos_S, O, w, Z, prove)
                bound = max(bound, face_top)
            lams, X = _accepted(A, B, free, comp, J, pos_S, w, Z, accept, norm_a, norm_b)
        else:
            solved, vals, Vc = ggev(lapack, AJ, BJ)
            if not solved:        # scipy raises; meicp._enclosure.enclose proves nothing then
                vals = np.full(m, np.nan + 0j)
                Vc = np.full((m, m), np.nan + 0j)
            face_top, _, ok, Vs, radius = _proven(A, B, J, pos_S, O, vals, Vc, prove)
            bound = max(bound, face_top)
            cand_l, cand_V = real_pairs(AJ, BJ, vals, Vs, ok, radius)
            if cand_l.shape[0] == 0:
                continue
            lams, X = _accepted(A, B, free, comp, J, pos_S, cand_l, cand_V, accept, norm_a,
                                norm_b)
        for c in range(lams.shape[0]):
            lams_out.append(lams[c])
            xs_out.append(X[:, c].copy())
            best[0] = max(best[0], lams[c])
        if prune and top <= best[0]:      # interlacing: no subface's λ exceeds this top
            bound = max(bound, top)
            sub = mask
            while True:
                covered[sub] = True
                if sub == 0:
                    break
                sub = (sub - 1) & mask
    lams = np.empty(len(lams_out))
    xs = np.empty((n, len(lams_out)))
    for c in range(len(lams_out)):
        lams[c] = lams_out[c]
        xs[:, c] = xs_out[c]
    return bound, lams, xs, True
