"""Named, reproducible set-ups: points, materials, bonds, boundary conditions and a regime.

    scene = meicp.scenes.build("layer-in-matrix", shortening=0.02)
    problem = scene.problem()        # the canonical MEiCP of the scene's regime, fixed dofs gone
    sol = meicp.solve(problem)
    u = scene.expand(sol.x)          # back to all 2n dofs, in the seed's order (u1x, u1y, ...)

:class:`Scene` holds a model (``_scene.py``); the named scenes are builders registered by name
(``_builders.py``, through :func:`register`), typed and checked by :func:`build`.
"""
from . import _builders  # noqa: F401  (registers the built-in scenes)
from ._registry import build, describe, names, parameters, register
from ._scene import Scene

__all__ = ["Scene", "build", "describe", "names", "parameters", "register"]
