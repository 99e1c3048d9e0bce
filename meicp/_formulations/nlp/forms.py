"""The three NLP forms of method "ipopt" (rayleigh, gap, fb) as CasADi expressions.

Built once per sparsity pattern (meicp/formulations/nlp/solver.py caches them); the matrices'
nonzeros are the NLP's parameters. The rayleigh and gap derivatives are written out, the fb
form (only measured) uses CasADi's AD; formulations/nlp.md has the forms and the measurements.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .scaling import Pieces, sorted_csc, sparsity

#: ‖x‖² = 1 is imposed as partial sums over blocks of this many entries (see norm_chain)
NORM_BLOCK = 16


def norm_chain(ca, x, t, n: int):
    """‖x‖² = 1 as partial sums over blocks: t_j − t_{j−1} − ‖x_(j)‖² = 0, t_m = 1 by its bounds.

    A single dense row xᵀx − 1 beside the dense column ∂w/∂λ would leave no sparse structure to
    exploit in the constraint Jacobian (with AD, CasADi coloured it with n directions: 0.13 s per
    evaluation and 7 s to build at n = 6240; blocks of NORM_BLOCK: 0.01 s and 0.07 s).
    Returns (residuals, S, L): S the m × n block-sum matrix, L the shift t_j → t_{j−1}."""
    m = -(-n // NORM_BLOCK)
    blocks = sorted_csc(sp.csc_matrix((np.ones(n), (np.arange(n) // NORM_BLOCK, np.arange(n))),
                                      shape=(m, n)))
    shift = sorted_csc(sp.eye(m, k=-1, format="csc"))
    S, L = ca.DM(sparsity(ca, blocks), blocks.data), ca.DM(sparsity(ca, shift), shift.data)
    return t - ca.mtimes(L, t) - ca.mtimes(S, x**2), S, L


def chain_start(x) -> np.ndarray:
    n = x.size
    sums = np.add.reduceat(x**2, np.arange(0, n, NORM_BLOCK))
    return np.cumsum(sums)


@dataclass
class Layout:
    """Where λ, x, w_C and t sit in the NLP's variable vector (λ and x only for rayleigh: x)."""
    n: int
    nc: int
    m: int
    form: str

    @property
    def size(self) -> int:
        if self.form == "rayleigh":
            return self.n
        return 1 + self.n + (self.nc if self.form == "gap" else 0) + self.m

    def x(self, z):
        return z if self.form == "rayleigh" else z[1:1 + self.n]


def selection(ca, idx, n: int):
    """The n × |idx| 0/1 matrix E with E[idx[j], j] = 1: E·v puts v at idx, Eᵀ·x reads x[idx]."""
    idx = np.asarray(idx, dtype=np.int64)
    E = sorted_csc(sp.csc_matrix((np.ones(idx.size), (idx, np.arange(idx.size))),
                                 shape=(n, idx.size)))
    return ca.DM(sparsity(ca, E), E.data)


def derivative_functions(ca, z, p, g, jac, hessian):
    """jac_g and hess_lag for nlpsol from explicit expressions; ``hessian(σ, y)`` is the Hessian
    of σf + yᵀg (its upper triangle is passed). The gradient of f is left to CasADi (one reverse
    sweep; a hand-written sparse one made IPOPT diverge: the interface wants it dense)."""
    sigma, y = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
    return {"jac_g": ca.Function("jac_g", [z, p], [g, jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [z, p, sigma, y], [ca.triu(hessian(sigma, y))],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])}


def build(ca, form: str, pieces: Pieces, n: int):
    """(NLP dict {x, p, f, g}, nlpsol options with its derivatives) of one form; the matrices'
    nonzeros (and δ for fb) are the parameters p.

    The rayleigh and gap derivatives are written out: they are linear in the matrices, and AD
    would colour them (a dense A makes the Hessian of xᵀAx need n directions: 63 s to build at
    n = 600). The fb form, only measured, uses CasADi's AD."""
    nz_syms, P = [], []
    for k, Pk in enumerate(pieces.coeffs):
        nz = ca.MX.sym(f"p{k}", Pk.nnz)
        nz_syms.append(nz)
        P.append(ca.MX(sparsity(ca, Pk), nz))
    F, C = pieces.free_idx, pieces.comp_idx
    nf, nc, m = F.size, C.size, -(-n // NORM_BLOCK)
    MX0 = ca.MX                                       # MX0(r, c): an all-zero sparse block
    if form == "rayleigh":   # P = [−A, B]:  min −xᵀAx  s.t.  xᵀBx = 1
        x, p = ca.MX.sym("x", n), ca.vertcat(*nz_syms)
        S0, S1 = P[0] + P[0].T, P[1] + P[1].T
        f = ca.dot(x, ca.mtimes(P[0], x))
        g = ca.dot(x, ca.mtimes(P[1], x)) - 1.0
        derivs = derivative_functions(ca, x, p, g, ca.mtimes(S1, x).T,
                                       lambda sigma, y: sigma * S0 + y * S1)
        return dict(x=x, p=p, f=f, g=g), derivs
    size = 1 + n + (nc if form == "gap" else 0) + m
    z = ca.MX.sym("z", size)
    lam, x = z[0], z[1:1 + n]
    t = z[size - m:]
    P_lam = P[0]                                      # P(λ) and P'(λ)
    dP = MX0(n, n)
    for k in range(1, len(P)):
        P_lam = P_lam + lam**k * P[k]
        dP = dP + k * lam**(k - 1) * P[k]
    r, dr = ca.mtimes(P_lam, x), ca.mtimes(dP, x)    # w = P(λ)x and ∂w/∂λ
    chain, S, L = norm_chain(ca, x, t, n)
    EF, EC = selection(ca, F, n), selection(ca, C, n)
    if form == "gap":
        wc = z[1 + n:1 + n + nc]
        p = ca.vertcat(*nz_syms)
        xc = ca.mtimes(EC.T, x)
        f = ca.dot(xc, wc)
        g = ca.vertcat(ca.mtimes(EF.T, r), ca.mtimes(EC.T, r) - wc, chain)
        jac = ca.vertcat(
            ca.horzcat(ca.mtimes(EF.T, dr), ca.mtimes(EF.T, P_lam), MX0(nf, nc), MX0(nf, m)),
            ca.horzcat(ca.mtimes(EC.T, dr), ca.mtimes(EC.T, P_lam), -ca.MX.eye(nc), MX0(nc, m)),
            ca.horzcat(MX0(m, 1), -2 * ca.mtimes(S, ca.diag(x)), MX0(m, nc), ca.MX.eye(m) - L))

        def hessian(sigma, y):
            yw = ca.mtimes(EF, y[:nf]) + ca.mtimes(EC, y[nf:nf + nc])   # multipliers of w = P(λ)x
            tau = y[nf + nc:]
            h_ll = MX0(1, 1)
            for k in range(2, len(P)):
                h_ll = h_ll + k * (k - 1) * lam**(k - 2) * ca.dot(yw, ca.mtimes(P[k], x))
            h_lx = ca.mtimes(dP.T, yw).T
            return ca.vertcat(
                ca.horzcat(h_ll, h_lx, MX0(1, nc), MX0(1, m)),
                ca.horzcat(MX0(n, 1), ca.diag(-2 * ca.mtimes(S.T, tau)), sigma * EC, MX0(n, m)),
                MX0(nc + m, size))
        return dict(x=z, p=p, f=f, g=g), derivative_functions(ca, z, p, g, jac, hessian)
    # fb: φ_δ(a, b) = a + b − √(a² + b² + 2δ²) vanishes iff a, b > 0 and ab = δ²
    delta = ca.MX.sym("delta")
    xc, rc = ca.mtimes(EC.T, x), ca.mtimes(EC.T, r)
    phi = xc + rc - ca.sqrt(xc**2 + rc**2 + 2.0 * delta**2)
    return dict(x=z, p=ca.vertcat(*nz_syms, delta), f=0,
                g=ca.vertcat(ca.mtimes(EF.T, r), phi, chain)), {}
