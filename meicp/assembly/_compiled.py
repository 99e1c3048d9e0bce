"""The assembly's sequential loops, compiled by numba (installed with
``pip install "meicp[fast]"``).

Each function is the plain loop over pairs or bonds, O(m + n). ``bonding.compiled_loops`` hands
this module out only when numba imports and the input is large enough to repay numba's first
call in a fresh process; otherwise bonding.py and matrices.py run their numpy equivalents, which
the tests hold to the same bits. Compiled code is cached on disk (``cache=True``): beside this
file when it is writable, else in numba's per-user cache directory.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def greedy_in_order(n, first, second, max_bonds):
    """The reduction rule as stated: pairs (first[e], second[e]) taken in the order given, each
    kept while both its ends have fewer than ``max_bonds`` kept pairs. Returns the kept mask."""
    count = np.zeros(n, np.int64)
    keep = np.zeros(first.shape[0], np.bool_)
    for e in range(first.shape[0]):
        a, b = first[e], second[e]
        if count[a] < max_bonds and count[b] < max_bonds:
            count[a] += 1
            count[b] += 1
            keep[e] = True
    return keep


@njit(cache=True, nogil=True)
def lexicographic_rows(n, i, j, keep):
    """The kept pairs (i < j, indices below n) as an (m, 2) array in lexicographic order: a
    counting sort on i, then an insertion sort of each row's few j."""
    start = np.zeros(n + 1, np.int64)
    for e in range(i.shape[0]):
        if keep[e]:
            start[i[e] + 1] += 1
    for r in range(n):
        start[r + 1] += start[r]
    out = np.empty((start[n], 2), np.int64)
    fill = start[:n].copy()
    for e in range(i.shape[0]):
        if keep[e]:
            p = fill[i[e]]
            fill[i[e]] = p + 1
            out[p, 0] = i[e]
            out[p, 1] = j[e]
    for r in range(n):
        for p in range(start[r] + 1, start[r + 1]):
            v, q = out[p, 1], p
            while q > start[r] and out[q - 1, 1] > v:
                out[q, 1] = out[q - 1, 1]
                q -= 1
            out[q, 1] = v
    return out


@njit(cache=True, nogil=True)
def csr_layout(n, i, j, indices):
    """The CSR layout of BondGraph (arrangement in BondGraph._layout) for bonds i < j in
    lexicographic order: fills ``indices`` and returns indptr and the pair positions
    (lower q0, q1, diagonal q0, q1, upper q0, q1) of every block's two rows.

    The lower blocks of row r are the bonds with j = r; their columns are first gathered per
    row (one scattered write of a small integer per bond), then every row is written in order,
    which on randomly numbered points takes 0.75 of writing each block where it goes.
    """
    m = i.shape[0]
    n_upper = np.zeros(n, np.int64)
    n_lower = np.zeros(n, np.int64)
    for e in range(m):
        n_upper[i[e]] += 1
        n_lower[j[e]] += 1
    bptr = np.zeros(n + 1, np.int64)                 # first block of each block row
    lptr = np.zeros(n + 1, np.int64)                 # first lower block of each row, in lower_col
    for r in range(n):
        bptr[r + 1] = bptr[r] + n_lower[r] + 1 + n_upper[r]
        lptr[r + 1] = lptr[r] + n_lower[r]
    indptr = np.empty(2 * n + 1, np.int64)
    for r in range(n):
        indptr[2 * r] = 4 * bptr[r]
        indptr[2 * r + 1] = 4 * bptr[r] + 2 * (bptr[r + 1] - bptr[r])
    indptr[2 * n] = 4 * bptr[n]
    lo0, lo1 = np.empty(m, np.int64), np.empty(m, np.int64)
    up0, up1 = np.empty(m, np.int64), np.empty(m, np.int64)
    d0, d1 = np.empty(n, np.int64), np.empty(n, np.int64)
    lower_col = np.empty(m, indices.dtype)
    lower_fill = lptr[:n].copy()
    row_start = 0
    for e in range(m):
        a, b = i[e], j[e]
        if e > 0 and a != i[e - 1]:
            row_start = e
        q = 2 * bptr[a] + n_lower[a] + 1 + (e - row_start)   # block (a, b) in row a
        up0[e], up1[e] = q, q + bptr[a + 1] - bptr[a]
        k = lower_fill[b]                                    # block (b, a) in row b: by i
        lower_fill[b] = k + 1
        lower_col[k] = a
        p = 2 * bptr[b] + k - lptr[b]
        lo0[e], lo1[e] = p, p + bptr[b + 1] - bptr[b]
    e = 0
    for r in range(n):                               # row r: lower, diagonal, upper columns
        nb = bptr[r + 1] - bptr[r]
        q = 2 * bptr[r]
        for k in range(lptr[r], lptr[r + 1]):
            c = lower_col[k]
            indices[2 * q], indices[2 * q + 1] = 2 * c, 2 * c + 1
            indices[2 * (q + nb)], indices[2 * (q + nb) + 1] = 2 * c, 2 * c + 1
            q += 1
        d0[r], d1[r] = q, q + nb
        indices[2 * q], indices[2 * q + 1] = 2 * r, 2 * r + 1
        indices[2 * (q + nb)], indices[2 * (q + nb) + 1] = 2 * r, 2 * r + 1
        q += 1
        while e < m and i[e] == r:
            c = j[e]
            indices[2 * q], indices[2 * q + 1] = 2 * c, 2 * c + 1
            indices[2 * (q + nb)], indices[2 * (q + nb) + 1] = 2 * c, 2 * c + 1
            q += 1
            e += 1
    return indptr, lo0, lo1, d0, d1, up0, up1


@njit(cache=True, nogil=True)
def bond_matrix_data(n, i, j, weight, c, s, geometric, off_sign, lo0, lo1, d0, d1, up0, up1,
                     nnz):
    """The CSR data of Σ over bonds of X = [[xx, xy], [xy, yy]] placed as [[X, off·X], [off·X,
    X]] (BondGraph.assemble, value for value): X = O = [[c², cs], [cs, s²]] times ``weight``
    per bond (none when ``weight`` is empty), or with ``geometric`` (weight N/L)·(I − O) as
    [[1 − c², −cs], [−cs, 1 − s²]]. One pass over the bonds; the diagonal blocks are summed
    first over the bonds at their lower end, then at their upper end, in bond order (as two
    bincounts added)."""
    m = i.shape[0]
    data = np.empty(nnz)
    upper = np.zeros((n, 3))
    lower = np.zeros((n, 3))
    weighted = weight.shape[0] == m
    for e in range(m):
        ce, se = c[e], s[e]
        if geometric:
            g = weight[e]
            xx, xy, yy = g * (1 - ce * ce), -g * ce * se, g * (1 - se * se)
        elif weighted:
            w = weight[e]
            xx, xy, yy = w * ce * ce, w * ce * se, w * se * se
        else:
            xx, xy, yy = ce * ce, ce * se, se * se
        a, b = i[e], j[e]
        p, q = 2 * lo0[e], 2 * up0[e]
        data[p], data[p + 1] = xx * off_sign, xy * off_sign
        data[q], data[q + 1] = xx * off_sign, xy * off_sign
        p, q = 2 * lo1[e], 2 * up1[e]
        data[p], data[p + 1] = xy * off_sign, yy * off_sign
        data[q], data[q + 1] = xy * off_sign, yy * off_sign
        upper[a, 0] += xx
        upper[a, 1] += xy
        upper[a, 2] += yy
        lower[b, 0] += xx
        lower[b, 1] += xy
        lower[b, 2] += yy
    for r in range(n):
        dxx, dxy = upper[r, 0] + lower[r, 0], upper[r, 1] + lower[r, 1]
        dyy = upper[r, 2] + lower[r, 2]
        p, q = 2 * d0[r], 2 * d1[r]
        data[p], data[p + 1] = dxx, dxy
        data[q], data[q + 1] = dxy, dyy
    return data


@njit(cache=True, nogil=True)
def grid_pairs(x, y, radius, max_cells):
    """Every pair (i, j), i < j, with (x_i − x_j)² + (y_i − y_j)² <= radius² (the test of
    cKDTree.query_pairs), found on a grid of cells a little wider than the radius: each cell
    against itself and four of its neighbours. Returns (ok, pairs); ok is False, and nothing
    searched, when the grid would need more than ``max_cells`` cells (very spread-out points)."""
    n = x.shape[0]
    empty = np.empty((0, 2), np.int64)
    if n < 2:
        return True, empty
    h = radius * (1.0 + 1e-9)          # a pair within the radius is never two cells apart
    x0, y0 = x.min(), y.min()
    nx = int((x.max() - x0) / h) + 1
    ny = int((y.max() - y0) / h) + 1
    if nx * ny > max_cells:
        return False, empty
    cell = np.empty(n, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    for p in range(n):
        c = min(int((y[p] - y0) / h), ny - 1) * nx + min(int((x[p] - x0) / h), nx - 1)
        cell[p] = c
        start[c + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    members = np.empty(n, np.int64)
    fill = start[:-1].copy()
    for p in range(n):
        members[fill[cell[p]]] = p
        fill[cell[p]] += 1
    xs, ys = x[members], y[members]          # coordinates in cell order: contiguous per cell
    r2 = radius * radius
    out = np.empty((max(16, 8 * n), 2), np.int64)
    count = 0
    for cy in range(ny):
        for cx in range(nx):
            c = cy * nx + cx
            for k in range(5):                 # itself, then E, NW, N, NE
                dx_c = (0, 1, -1, 0, 1)[k]
                dy_c = (0, 0, 1, 1, 1)[k]
                ex, ey = cx + dx_c, cy + dy_c
                if ex < 0 or ex >= nx or ey >= ny:
                    continue
                d = ey * nx + ex
                for a in range(start[c], start[c + 1]):
                    first = a + 1 if k == 0 else start[d]
                    for b in range(first, start[d + 1]):
                        dx, dy = xs[a] - xs[b], ys[a] - ys[b]
                        if dx * dx + dy * dy <= r2:
                            if count == out.shape[0]:
                                grown = np.empty((2 * count, 2), np.int64)
                                grown[:count] = out
                                out = grown
                            p, q = members[a], members[b]
                            out[count, 0], out[count, 1] = min(p, q), max(p, q)
                            count += 1
    return True, out[:count]


@njit(cache=True, nogil=True)
def pair_geometry(n, x, y, pairs, max_bonds):
    """The columns of the pairs in range, their lengths (np.hypot of the coordinate
    differences, as bonding.bonds forms them) and the pairs contested by the reduction (an end
    with more than ``max_bonds`` pairs), in one pass each."""
    m = pairs.shape[0]
    i, j = np.empty(m, np.int64), np.empty(m, np.int64)
    length = np.empty(m)
    degree = np.zeros(n, np.int64)
    for e in range(m):
        a, b = pairs[e, 0], pairs[e, 1]
        i[e], j[e] = a, b
        length[e] = np.hypot(x[b] - x[a], y[b] - y[a])
        degree[a] += 1
        degree[b] += 1
    count = 0
    for e in range(m):
        if degree[i[e]] > max_bonds or degree[j[e]] > max_bonds:
            count += 1
    contested = np.empty(count, np.int64)
    count = 0
    for e in range(m):
        if degree[i[e]] > max_bonds or degree[j[e]] > max_bonds:
            contested[count] = e
            count += 1
    return i, j, length, contested


@njit(cache=True, nogil=True)
def argsort_positive(values):
    """A stable argsort of positive finite float64 values: a least-significant-digit radix sort
    of their bit patterns (which order as the values do), 16 bits a pass, the keys carried
    along with the order (read in sequence), a pass skipped when its digit is the same for
    every value."""
    m = values.shape[0]
    keys = values.view(np.uint64).copy()
    order = np.arange(m)
    spare, spare_keys = np.empty(m, np.int64), np.empty(m, np.uint64)
    count = np.empty(65537, np.int64)
    for shift in range(0, 64, 16):
        count[:] = 0
        for e in range(m):
            count[((keys[e] >> shift) & 0xFFFF) + 1] += 1
        if count.max() == m:              # one digit for all: this pass changes nothing
            continue
        for d in range(65536):
            count[d + 1] += count[d]
        for e in range(m):
            d = (keys[e] >> shift) & 0xFFFF
            p = count[d]
            spare[p], spare_keys[p] = order[e], keys[e]
            count[d] = p + 1
        order, spare = spare, order
        keys, spare_keys = spare_keys, keys
    return order
