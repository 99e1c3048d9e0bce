"""Suite "scenes": every method on the named scenes' problems, small to 10⁴ unknowns."""
from __future__ import annotations

from ... import scenes
from .. import Instance


def instances(quick: bool) -> list[Instance]:
    specs = [("seed-16", {}), ("lattice", dict(nx=20, ny=10))]
    if not quick:
        specs += [("two-layer", {}), ("layer-in-matrix", {}),
                  ("two-layer", dict(nx=40, rows_a=6, rows_b=6)),
                  ("lattice", dict(nx=40, ny=20)), ("lattice", dict(nx=100, ny=50))]
    out = []
    for name, params in specs:
        label = name + "".join(f",{k}={v}" for k, v in params.items())
        out.append(Instance(label, "scene", scenes.build(name, **params).problem()))
    return out
