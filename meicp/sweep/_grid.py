"""The grid of a sweep: values from text (lists or START:STOP:COUNT), the Cartesian product
of the swept values on top of the fixed ones, and every value checked against the scene before
any cluster starts."""
from __future__ import annotations

import itertools

import numpy as np

from .._errors import InputError, MEiCPError
from .._text import parse_value, typed
from ..scenes import build


def parse_values(text: str) -> list:
    """"0,0.05,0.1" → [0, 0.05, 0.1]; "0:0.1:5" → 5 values from 0 to 0.1 (linspace). Values are
    JSON where possible (numbers, true/false), else strings."""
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

def parse_grid(items, signature=None) -> dict[str, list]:
    """["shortening=0,0.1", "nx=8"] → {"shortening": [0, 0.1], "nx": [8]}; with the scene's
    ``signature`` each value is typed from its parameter's default (meicp._text.typed)."""
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"grid entries are NAME=VALUES, got {item!r}.")
        name, values = item.split("=", 1)
        if name in grid:
            raise InputError(f"parameter {name!r} appears twice in the grid: give its values once.")
        grid[name] = [typed(name, v, signature) for v in parse_values(values)]
    return grid

def grid_points(grid: dict[str, list], fixed: dict | None = None) -> list[dict]:
    """The Cartesian product of the grid (first parameter slowest), each on top of ``fixed``."""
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

def check_values(scene: str, grid: dict[str, list], first: dict) -> None:
    """Build the scene once per grid value (that value on top of the first point), here, before
    any cluster starts: a misspelt parameter or a value the scene refuses fails at once, in one
    line naming it (a value that is bad only together with another still becomes an error row).
    Building is cheap next to solving (layer-in-matrix, 8400 points: 0.02 s)."""
    build(scene, **first)
    for name, values in grid.items():
        for value in values[1:]:
            try:
                build(scene, **{**first, name: value})
            except MEiCPError as exc:
                raise InputError(f"grid value {name}={value!r}: {exc}") from None
