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
def csr_rows(n, i, j, indices):
    """The CSR layout of BondGraph (arrangement in BondGraph._layout) for bonds i < j in
    lexicographic order, written row by row: fills ``indices`` and returns indptr and what
    :func:`bond_matrix_rows` reads, (the bonds of each row's lower blocks by j then i, where
    each row's lower blocks start, where its upper bonds start, where its blocks start)."""
    m = i.shape[0]
    n_upper = np.zeros(n, np.int64)
    n_lower = np.zeros(n, np.int64)
    for e in range(m):
        n_upper[i[e]] += 1
        n_lower[j[e]] += 1
    bptr = np.zeros(n + 1, np.int64)                 # first block of each block row
    lptr = np.zeros(n + 1, np.int64)                 # first lower block of each row
    first = np.zeros(n + 1, np.int64)                # first bond with i = row
    for r in range(n):
        bptr[r + 1] = bptr[r] + n_lower[r] + 1 + n_upper[r]
        lptr[r + 1] = lptr[r] + n_lower[r]
        first[r + 1] = first[r] + n_upper[r]
    lower_bond = np.empty(m, np.int64)
    fill = lptr[:n].copy()
    for e in range(m):                               # stable: each row's lower bonds by i
        b = j[e]
        lower_bond[fill[b]] = e
        fill[b] += 1
    indptr = np.empty(2 * n + 1, np.int64)
    for r in range(n):
        indptr[2 * r] = 4 * bptr[r]
        indptr[2 * r + 1] = 4 * bptr[r] + 2 * (bptr[r + 1] - bptr[r])
    indptr[2 * n] = 4 * bptr[n]
    for r in range(n):
        nb = bptr[r + 1] - bptr[r]
        p0 = 4 * bptr[r]
        p1 = p0 + 2 * nb
        for k in range(lptr[r], lptr[r + 1]):
            col = 2 * i[lower_bond[k]]
            indices[p0], indices[p0 + 1], indices[p1], indices[p1 + 1] = col, col + 1, col, col + 1
            p0 += 2
            p1 += 2
        indices[p0], indices[p0 + 1], indices[p1], indices[p1 + 1] = 2 * r, 2 * r + 1, 2 * r, \
            2 * r + 1
        p0 += 2
        p1 += 2
        for e in range(first[r], first[r + 1]):
            col = 2 * j[e]
            indices[p0], indices[p0 + 1], indices[p1], indices[p1 + 1] = col, col + 1, col, col + 1
            p0 += 2
            p1 += 2
    return indptr, lower_bond, lptr, first, bptr


@njit(cache=True, nogil=True)
def bond_matrix_rows(n, xx, xy, yy, off_sign, lower_bond, lptr, first, bptr):
    """The CSR data of Σ over bonds of X = [[xx, xy], [xy, yy]] (one value per bond) placed as
    [[X, off·X], [off·X, X]] (BondGraph.assemble, value for value), written row by row in
    memory order: each row's lower blocks, its diagonal block (the sum over its upper bonds,
    then over its lower ones, in bond order, added as bincount(i) + bincount(j) are), its upper
    blocks."""
    data = np.empty(4 * bptr[n])
    for r in range(n):
        nb = bptr[r + 1] - bptr[r]
        p0 = 4 * bptr[r]
        p1 = p0 + 2 * nb
        lxx, lxy, lyy = 0.0, 0.0, 0.0
        for k in range(lptr[r], lptr[r + 1]):
            e = lower_bond[k]
            a, b, d = xx[e], xy[e], yy[e]
            data[p0], data[p0 + 1] = a * off_sign, b * off_sign
            data[p1], data[p1 + 1] = b * off_sign, d * off_sign
            lxx += a
            lxy += b
            lyy += d
            p0 += 2
            p1 += 2
        diag0, diag1 = p0, p1
        p0 += 2
        p1 += 2
        uxx, uxy, uyy = 0.0, 0.0, 0.0
        for e in range(first[r], first[r + 1]):
            a, b, d = xx[e], xy[e], yy[e]
            data[p0], data[p0 + 1] = a * off_sign, b * off_sign
            data[p1], data[p1 + 1] = b * off_sign, d * off_sign
            uxx += a
            uxy += b
            uyy += d
            p0 += 2
            p1 += 2
        data[diag0], data[diag0 + 1] = uxx + lxx, uxy + lxy
        data[diag1], data[diag1 + 1] = uxy + lxy, uyy + lyy
    return data


@njit(cache=True, nogil=True)
def grid_search(x, y, radius, max_cells, max_bonds):
    """Every pair (i, j), i < j, with (x_i − x_j)² + (y_i − y_j)² <= radius² (the test of
    cKDTree.query_pairs), found on a grid of cells a little wider than the radius: each cell
    against itself and four of its neighbours, the points of a cell contiguous. Returns (ok,
    i, j, length, contested): the pairs' columns, their lengths (np.hypot of the coordinate
    differences, as bonding.bonds forms them) and the pairs with an end of more than
    ``max_bonds`` pairs (bonds' contested set; max_bonds < 0: none); ok is False, and nothing
    searched, when the grid would need more than ``max_cells`` cells (very spread-out points)."""
    n = x.shape[0]
    nothing = np.empty(0, np.int64)
    if n < 2:
        return True, nothing, nothing, np.empty(0), nothing
    h = radius * (1.0 + 1e-9)          # a pair within the radius is never two cells apart
    x0, y0 = x.min(), y.min()
    nx = int((x.max() - x0) / h) + 1
    ny = int((y.max() - y0) / h) + 1
    if nx * ny > max_cells:
        return False, nothing, nothing, np.empty(0), nothing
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
    size = max(16, 4 * n)
    at_a, at_b = np.empty(size, np.int64), np.empty(size, np.int64)   # cell-order ends
    length = np.empty(size)
    degree = np.zeros(n, np.int64)                                    # in cell order
    count = 0
    for cy in range(ny):
        for cx in range(nx):
            c = cy * nx + cx
            for k in range(5):                 # itself, then E, NW, N, NE
                ex, ey = cx + (0, 1, -1, 0, 1)[k], cy + (0, 0, 1, 1, 1)[k]
                if ex < 0 or ex >= nx or ey >= ny:
                    continue
                d = ey * nx + ex
                for a in range(start[c], start[c + 1]):
                    first = a + 1 if k == 0 else start[d]
                    for b in range(first, start[d + 1]):
                        dx, dy = xs[a] - xs[b], ys[a] - ys[b]
                        if dx * dx + dy * dy <= r2:
                            if count == at_a.shape[0]:
                                at_a = np.concatenate((at_a, np.empty(count, np.int64)))
                                at_b = np.concatenate((at_b, np.empty(count, np.int64)))
                                length = np.concatenate((length, np.empty(count)))
                            at_a[count], at_b[count] = a, b
                            length[count] = np.hypot(dx, dy)   # = hypot(x_j − x_i, y_j − y_i)
                            degree[a] += 1
                            degree[b] += 1
                            count += 1
    i, j = np.empty(count, np.int64), np.empty(count, np.int64)
    n_contested = 0
    for e in range(count):
        p, q = members[at_a[e]], members[at_b[e]]
        i[e], j[e] = min(p, q), max(p, q)
        if max_bonds >= 0 and (degree[at_a[e]] > max_bonds or degree[at_b[e]] > max_bonds):
            n_contested += 1
    contested = np.empty(n_contested, np.int64)
    n_contested = 0
    for e in range(count):
        if max_bonds >= 0 and (degree[at_a[e]] > max_bonds or degree[at_b[e]] > max_bonds):
            contested[n_contested] = e
            n_contested += 1
    return True, i, j, length[:count].copy(), contested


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


@njit(cache=True, nogil=True)
def bond_geometry(n, x, y, b):
    """One pass over the bonds (m, 2) for BondGraph: (problem, where, i, j, length, c, s) with
    problem 0 when every bond joins two different points of [0, n) and the bonds come with
    i < j in strictly increasing lexicographic order (then i, j are the columns, length is
    np.hypot of the coordinate differences, c and s the direction cosines, as BondGraph forms
    them), 1: an index out of range, 2: a bond joins a point to itself, 3: not in that order
    (the caller then sorts them itself), 4: the two points of bond ``where`` coincide."""
    m = b.shape[0]
    i, j = np.empty(m, np.int64), np.empty(m, np.int64)
    length, c, s = np.empty(m), np.empty(m), np.empty(m)
    ordered = True
    for e in range(m):
        a, d = b[e, 0], b[e, 1]
        if a < 0 or a >= n or d < 0 or d >= n:
            return 1, e, i, j, length, c, s
        if a == d:
            return 2, e, i, j, length, c, s
        lo, hi = min(a, d), max(a, d)
        if lo != a or (e > 0 and (lo < i[e - 1] or (lo == i[e - 1] and hi <= j[e - 1]))):
            ordered = False
        i[e], j[e] = lo, hi
    if not ordered:
        return 3, -1, i, j, length, c, s
    for e in range(m):
        dx, dy = x[j[e]] - x[i[e]], y[j[e]] - y[i[e]]
        L = np.hypot(dx, dy)
        if L == 0.0:
            return 4, e, i, j, length, c, s
        length[e], c[e], s[e] = L, dx / L, dy / L
    return 0, -1, i, j, length, c, s
