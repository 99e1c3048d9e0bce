"""The grid of a sweep: values from text (lists or START:STOP:COUNT), the Cartesian product
of the swept values on top of the fixed ones, and every value checked against the scene before
any cluster starts."""
from __future__ import annotations

import inspect
import itertools
from collections.abc import Iterable
from typing import Any

import numpy as np

from .._errors import InputError, MEiCPError
from .._text import parse_value, typed
from ..scenes import build


def parse_values(text: str) -> list[Any]:
    """The values of one swept parameter, from text: a list, or a range START:STOP:COUNT.

    Parameters
    ----------
    text : str
        Comma-separated values ("0,0.05,0.1"), each JSON where possible (numbers, true/false),
        else a string; or START:STOP:COUNT, COUNT values from START to STOP (linspace).

    Returns
    -------
    list
        The values, in the order given (untyped: :func:`parse_grid` types them for a scene).

    Raises
    ------
    InputError
        A malformed range, COUNT < 1, or an empty value between commas.

    Examples
    --------
    >>> from meicp.sweep import parse_values
    >>> parse_values("0,0.05,0.1")
    [0, 0.05, 0.1]
    >>> parse_values("0:0.1:3")
    [0.0, 0.05, 0.1]
    >>> parse_values("true,matrix")
    [True, 'matrix']
    """
    if ":" in text:
        parts = text.split(":")
        try:
            if len(parts) != 3 or "," in text:
                raise ValueError
            lo, hi, num = parts
            count = int(num)
            values = np.linspace(float(lo), float(hi), count)
        except ValueError:
            raise InputError(f"a range is START:STOP:COUNT with numbers (e.g. 0:0.1:6 for six "
                             f"values from 0 to 0.1), got {text!r}; or list the values, "
                             "comma-separated.") from None
        if count < 1:
            raise InputError(f"a range needs COUNT >= 1, got {text!r}.")
        return [float(v) for v in values]
    out = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise InputError(f"empty value in {text!r}: separate values by single commas.")
        out.append(parse_value(item))
    return out

def parse_grid(items: Iterable[str] | None,
               signature: inspect.Signature | None = None) -> dict[str, list[Any]]:
    """The grid of a sweep from ``--grid`` entries NAME=VALUES.

    Parameters
    ----------
    items : iterable of str or None
        Entries NAME=VALUES, VALUES as :func:`parse_values` reads them. None: no entry.
    signature : inspect.Signature, optional
        The scene's parameters (``meicp.scenes.parameters(name)``): each value is then typed
        from its parameter's annotation or default (meicp._text.typed: "8" or 8.0 → 8 for an
        int, 2.5 refused).

    Returns
    -------
    dict
        Parameter name → its list of values, in the order given.

    Raises
    ------
    InputError
        An entry without "=", a name given twice, a malformed value, or (with ``signature``) a
        value of the wrong type.

    Examples
    --------
    >>> from meicp import scenes
    >>> from meicp.sweep import parse_grid
    >>> parse_grid(["shortening=0,0.1", "nx=8"], scenes.parameters("layer-in-matrix"))
    {'shortening': [0.0, 0.1], 'nx': [8]}
    """
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"grid entries are NAME=VALUES, got {item!r}.")
        name, values = item.split("=", 1)
        if name in grid:
            raise InputError(f"parameter {name!r} appears twice in the grid: give its values once.")
        grid[name] = [typed(name, v, signature) for v in parse_values(values)]
    return grid

def grid_points(grid: dict[str, list[Any]],
                fixed: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The points of a grid: the Cartesian product of its values, each on top of ``fixed``.

    Parameters
    ----------
    grid : dict
        Parameter name → a non-empty list of values (:func:`parse_grid`).
    fixed : dict, optional
        Parameters held at one value at every point.

    Returns
    -------
    list of dict
        One dict of parameters per point, the first grid parameter varying slowest.

    Raises
    ------
    InputError
        An empty grid, a parameter without values, or one both swept and fixed.

    Examples
    --------
    >>> from meicp.sweep import grid_points
    >>> grid_points({"shortening": [0.0, 0.1], "nx": [8, 12]}, {"regime": "viscous"})[:2]
    [{'regime': 'viscous', 'shortening': 0.0, 'nx': 8},
     {'regime': 'viscous', 'shortening': 0.0, 'nx': 12}]
    """
    fixed = dict(fixed or {})
    if not grid:
        raise InputError("the grid is empty: give at least one NAME=VALUES to sweep.")
    for name, values in grid.items():
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise InputError(f"grid parameter {name!r} needs a non-empty list of values.")
        if name in fixed:
            raise InputError(f"{name!r} is both swept and fixed: give it in one place only.")
    names = list(grid)
    return [{**fixed, **dict(zip(names, combo))} for combo in itertools.product(*grid.values())]

def check_values(scene: str, grid: dict[str, list[Any]], first: dict[str, Any]) -> None:
    """Build the scene once per grid value, before any cluster starts.

    Each value is built on top of the first point, here: a misspelt parameter or a value the
    scene refuses fails at once, in one line naming it (a value that is bad only together with
    another still becomes an error row). Building a scene is cheap next to solving it.

    Parameters
    ----------
    scene : str
        The scene's name (``meicp.scenes.names()``).
    grid : dict
        Parameter name → its values; each list's first value is the one in ``first``.
    first : dict
        The first point of the grid (:func:`grid_points`), fixed parameters included.

    Raises
    ------
    InputError
        The first point does not build, or a grid value does not (the message names it).

    Examples
    --------
    >>> from meicp.sweep import check_values
    >>> check_values("two-layer", {"nx": [12, 2]}, {"nx": 12})
    Traceback (most recent call last):
    ...
    meicp._errors.InputError: grid value nx=2: nx must be an integer >= 3, got 2.
    """
    build(scene, **first)
    for name, values in grid.items():
        for value in values[1:]:
            try:
                build(scene, **{**first, name: value})
            except MEiCPError as exc:
                raise InputError(f"grid value {name}={value!r}: {exc}") from None
