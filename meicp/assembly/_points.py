"""The point model (seed, 2D PHYSICAL MODEL): point clouds, material labels and point masses.

Material labels are integers: 0 is material A (the seed's round dots; the stiff layer),
1 is material B (squares; the matrix). Points are numbered in the order they are generated and
the dof order is the seed's: (u₁ₓ, u₁ᵧ, u₂ₓ, u₂ᵧ, …).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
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


def random_points(n: int, box: tuple[float, float] = (1.0, 1.0), min_spacing: float = 0.0,
                  seed: int | np.random.Generator | None = 0,
                  max_rounds: int = 200) -> np.ndarray:
    """n uniform random points in [0, w]×[0, h], no two closer than ``min_spacing``.

    Random sequential addition in batches: candidates too close to an accepted point, or to an
    earlier candidate of the same batch, are dropped. Deterministic for a given seed.

    Parameters
    ----------
    n : int
        The number of points, >= 1.
    box : tuple of float, optional
        (w, h), the box's width and height (length units).
    min_spacing : float, optional
        The least distance between two points (default 0: none).
    seed : int or Generator or None, optional
        For the random numbers.
    max_rounds : int, optional
        The most batches of candidates.

    Returns
    -------
    ndarray
        The points, (n, 2).

    Raises
    ------
    InputError
        n < 1, a box that is not positive, a negative spacing, more points than fit at that
        spacing, or not all placed within ``max_rounds``.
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


def lattice(nx: int, ny: int, spacing: float = 1.0,
            origin: ArrayLike = (0.0, 0.0)) -> np.ndarray:
    """A regular square lattice of nx × ny points, numbered row by row (x fastest).

    Parameters
    ----------
    nx, ny : int
        The points per row and the rows, each >= 1.
    spacing : float, optional
        The lattice spacing a (length units; default 1).
    origin : array_like, optional
        The first point, (x, y).

    Returns
    -------
    ndarray
        The points, (nx·ny, 2).

    Raises
    ------
    InputError
        nx or ny < 1, or a spacing that is not positive.
    """
    if nx < 1 or ny < 1:
        raise InputError(f"lattice needs nx, ny >= 1, got {nx}, {ny}.")
    if not spacing > 0:
        raise InputError(f"spacing must be positive, got {spacing}.")
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.column_stack([ix.ravel(), iy.ravel()]) * float(spacing) + np.asarray(origin, float)


def jittered_lattice(nx: int, ny: int, spacing: float = 1.0, jitter: float = 0.2,
                     seed: int | np.random.Generator | None = 0,
                     origin: ArrayLike = (0.0, 0.0)) -> np.ndarray:
    """The square lattice with each point moved uniformly by at most ``jitter``·spacing per axis.

    Parameters
    ----------
    nx, ny : int
        The points per row and the rows, each >= 1.
    spacing : float, optional
        The lattice spacing a (length units; default 1).
    jitter : float, optional
        The largest move per axis, a fraction of the spacing in [0, 0.5) (default 0.2).
    seed : int or Generator or None, optional
        For the random moves.
    origin : array_like, optional
        The first point of the unjittered lattice, (x, y).

    Returns
    -------
    ndarray
        The points, (nx·ny, 2), numbered row by row.

    Raises
    ------
    InputError
        jitter outside [0, 0.5), or a bad lattice (:func:`lattice`).
    """
    if not 0 <= jitter < 0.5:
        raise InputError(f"jitter must lie in [0, 0.5) (a fraction of the spacing), got {jitter}.")
    pts = lattice(nx, ny, spacing, origin)
    rng = np.random.default_rng(seed)
    return pts + rng.uniform(-jitter, jitter, pts.shape) * spacing


def two_layers(nx: int, rows_a: int, rows_b: int, spacing: float = 1.0, jitter: float = 0.0,
               seed: int | np.random.Generator | None = 0) -> tuple[np.ndarray, np.ndarray]:
    """Seed Figure 2A: material A (rows_a rows) over material B (rows_b rows).

    Parameters
    ----------
    nx : int
        The points per row.
    rows_a, rows_b : int
        The rows of material A (above) and of material B (below).
    spacing : float, optional
        The lattice spacing (length units; default 1).
    jitter : float, optional
        The largest random move per axis, a fraction of the spacing (default 0).
    seed : int or Generator or None, optional
        For the jitter.

    Returns
    -------
    points : ndarray
        (n, 2), n = nx·(rows_a + rows_b), numbered row by row from the bottom.
    labels : ndarray of int
        (n,): MATERIAL_B in the lower rows, MATERIAL_A above.
    """
    pts = jittered_lattice(nx, rows_a + rows_b, spacing, jitter, seed)
    row = np.repeat(np.arange(rows_a + rows_b), nx)
    labels = np.where(row < rows_b, MATERIAL_B, MATERIAL_A)
    return pts, labels


def layer_in_matrix(nx: int, rows_below: int, rows_layer: int, rows_above: int,
                    spacing: float = 1.0, jitter: float = 0.0,
                    seed: int | np.random.Generator | None = 0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """A layer of material A (rows_layer rows) embedded in material B.

    Parameters
    ----------
    nx : int
        The points per row.
    rows_below, rows_layer, rows_above : int
        The rows of matrix below, of the layer, and of matrix above.
    spacing : float, optional
        The lattice spacing (length units; default 1).
    jitter : float, optional
        The largest random move per axis, a fraction of the spacing (default 0).
    seed : int or Generator or None, optional
        For the jitter.

    Returns
    -------
    points : ndarray
        (n, 2), numbered row by row from the bottom.
    labels : ndarray of int
        (n,): MATERIAL_A in the layer, MATERIAL_B elsewhere.
    """
    ny = rows_below + rows_layer + rows_above
    pts = jittered_lattice(nx, ny, spacing, jitter, seed)
    row = np.repeat(np.arange(ny), nx)
    in_layer = (row >= rows_below) & (row < rows_below + rows_layer)
    return pts, np.where(in_layer, MATERIAL_A, MATERIAL_B)


def mean_spacing(points: ArrayLike) -> float:
    """a: the mean distance from each point to its nearest neighbour.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).

    Returns
    -------
    float
        a, in the points' length unit (1 for a single point).
    """
    pts = check_points(points)
    if pts.shape[0] < 2:
        return 1.0
    d, _ = cKDTree(pts).query(pts, k=2)
    return float(d[:, 1].mean())


def point_masses(points: ArrayLike, labels: ArrayLike, densities: ArrayLike) -> np.ndarray:
    """Mass of each point: density of its material × a³, a the mean nearest-neighbour distance.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    labels : array_like of int
        The material of each point, (n,).
    densities : array_like
        One positive density per material, (A, B, ...).

    Returns
    -------
    ndarray
        The mass of each point, (n,).

    Raises
    ------
    InputError
        Labels not one per point or out of range, or a density that is not positive.
    """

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
