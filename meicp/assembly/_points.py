"""The point model (seed, 2D PHYSICAL MODEL): point clouds, material labels and point masses.

Material labels are integers: 0 is material A (the seed's round dots; the stiff layer),
1 is material B (squares; the matrix). Points are numbered in the order they are generated and
the dof order is the seed's: (u₁ₓ, u₁ᵧ, u₂ₓ, u₂ᵧ, …).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .._errors import InputError

MATERIAL_A, MATERIAL_B = 0, 1


def check_points(points) -> np.ndarray:
    """Points as a float (n, 2) array, finite, n >= 1; raise InputError otherwise."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError("points must be an (n, 2) array of x, y coordinates, got shape "
                         f"{pts.shape}.")
    if pts.shape[0] == 0:
        raise InputError("points is empty: the model needs at least one point.")
    if not np.all(np.isfinite(pts)):
        raise InputError("points has NaN or Inf coordinates: every coordinate must be finite.")
    return pts


def random_points(n: int, box=(1.0, 1.0), min_spacing: float = 0.0, seed=0,
                  max_rounds: int = 200) -> np.ndarray:
    """n uniform random points in [0, w]×[0, h], no two closer than ``min_spacing``.

    Random sequential addition in batches: candidates too close to an accepted point, or to an
    earlier candidate of the same batch, are dropped. Deterministic for a given seed.
    """
    if n < 1:
        raise InputError(f"n must be >= 1, got {n}.")
    w, h = map(float, box)
    if not (w > 0 and h > 0):
        raise InputError(f"box must have positive width and height, got {box}.")
    if min_spacing < 0:
        raise InputError(f"min_spacing must be >= 0, got {min_spacing}.")
    # a random close packing of disks reaches about 0.55 coverage; ask for at most 0.45
    if n * np.pi * (min_spacing / 2) ** 2 > 0.45 * (w + min_spacing) * (h + min_spacing):
        raise InputError(
            f"{n} points at spacing {min_spacing:g} do not fit in a {w:g}×{h:g} box: "
            "enlarge the box or reduce min_spacing.")
    rng = np.random.default_rng(seed)
    accepted = np.empty((0, 2))
    for _ in range(max_rounds):
        need = n - accepted.shape[0]
        if need == 0:
            break
        cand = rng.random((2 * need + 16, 2)) * (w, h)
        if min_spacing > 0:
            if accepted.shape[0]:
                d, _ = cKDTree(accepted).query(cand, k=1)
                cand = cand[d >= min_spacing]
            pairs = cKDTree(cand).query_pairs(min_spacing, output_type="ndarray")
            keep = np.ones(cand.shape[0], dtype=bool)
            keep[pairs[:, 1]] = False  # of two close candidates, the later goes
            cand = cand[keep]
        accepted = np.vstack([accepted, cand[:need]])
    if accepted.shape[0] < n:
        raise InputError(f"placed only {accepted.shape[0]} of {n} points at spacing "
                         f"{min_spacing:g}: "
                         "enlarge the box or reduce min_spacing.")
    return accepted


def lattice(nx: int, ny: int, spacing: float = 1.0, origin=(0.0, 0.0)) -> np.ndarray:
    """A regular square lattice of nx × ny points, numbered row by row (x fastest)."""
    if nx < 1 or ny < 1:
        raise InputError(f"lattice needs nx, ny >= 1, got {nx}, {ny}.")
    if not spacing > 0:
        raise InputError(f"spacing must be positive, got {spacing}.")
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.column_stack([ix.ravel(), iy.ravel()]) * float(spacing) + np.asarray(origin, float)


def jittered_lattice(nx: int, ny: int, spacing: float = 1.0, jitter: float = 0.2, seed=0,
                     origin=(0.0, 0.0)) -> np.ndarray:
    """The square lattice with each point moved uniformly by at most ``jitter``·spacing per axis."""
    if not 0 <= jitter < 0.5:
        raise InputError(f"jitter must lie in [0, 0.5) (a fraction of the spacing), got {jitter}.")
    pts = lattice(nx, ny, spacing, origin)
    rng = np.random.default_rng(seed)
    return pts + rng.uniform(-jitter, jitter, pts.shape) * spacing


def two_layers(nx: int, rows_a: int, rows_b: int, spacing: float = 1.0, jitter: float = 0.0,
               seed=0):
    """Seed Figure 2A: material A (rows_a rows) over material B (rows_b rows).

    Returns (points, labels); B occupies the lower rows.
    """
    pts = jittered_lattice(nx, rows_a + rows_b, spacing, jitter, seed)
    row = np.repeat(np.arange(rows_a + rows_b), nx)
    labels = np.where(row < rows_b, MATERIAL_B, MATERIAL_A)
    return pts, labels


def layer_in_matrix(nx: int, rows_below: int, rows_layer: int, rows_above: int,
                    spacing: float = 1.0, jitter: float = 0.0, seed=0):
    """A layer of material A (rows_layer rows) embedded in material B. Returns (points, labels)."""
    ny = rows_below + rows_layer + rows_above
    pts = jittered_lattice(nx, ny, spacing, jitter, seed)
    row = np.repeat(np.arange(ny), nx)
    in_layer = (row >= rows_below) & (row < rows_below + rows_layer)
    return pts, np.where(in_layer, MATERIAL_A, MATERIAL_B)


def mean_spacing(points) -> float:
    """a: the mean distance from each point to its nearest neighbour."""
    pts = check_points(points)
    if pts.shape[0] < 2:
        return 1.0
    d, _ = cKDTree(pts).query(pts, k=2)
    return float(d[:, 1].mean())


def point_masses(points, labels, densities) -> np.ndarray:
    """Mass of each point: density of its material × a³, a the mean nearest-neighbour distance."""
    labels = np.asarray(labels)
    dens = np.asarray(densities, dtype=np.float64)
    if labels.shape != (np.asarray(points).shape[0],):
        raise InputError("labels must hold one material label per point.")
    if labels.size and (labels.min() < 0 or labels.max() >= dens.size):
        raise InputError(f"material labels must lie in [0, {dens.size - 1}] (one density per "
                         "material).")
    if not np.all(dens > 0):
        raise InputError(f"densities must be positive, got {dens}.")
    return dens[labels] * mean_spacing(points) ** 3
