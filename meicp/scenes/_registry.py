"""The named scenes: a builder per name, registered by ``@register(name)``; ``build`` types and
checks the parameters from the builder's signature before calling it."""
from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from .._errors import InputError
from .._text import signature_of, typed
from ._scene import Scene

_SCENES: dict[str, Callable[..., Scene]] = {}


def register(name: str) -> Callable[[Callable[..., Scene]], Callable[..., Scene]]:
    """Decorator registering a builder as the scene ``name``.

    The builder's docstring is what ``meicp scenes`` prints, its signature the scene's
    parameters (:func:`build` types and checks them from it); it returns a :class:`Scene`.
    Adding a scene: formulations/ADDING.md.

    Parameters
    ----------
    name : str
        The scene's name (``build(name)``); a name registered already is replaced.

    Returns
    -------
    callable
        The decorator; it returns the builder unchanged.
    """
    def wrap(builder: Callable[..., Scene]) -> Callable[..., Scene]:
        _SCENES[name] = builder
        return builder
    return wrap


def names() -> list[str]:
    """The names of the built-in scenes.

    Returns
    -------
    list of str
        In registration order (the order ``meicp scenes`` lists them in).
    """
    return list(_SCENES)


def build(name: str | Scene, **params: Any) -> Scene:
    """Build the named scene.

    Parameters
    ----------
    name : str or Scene
        One of :func:`names`, or a Scene: one that :func:`build` made is built again with its
        own parameters, ``params`` replacing some of them; one made by hand is returned as it
        is (it has no parameters to replace: InputError when ``params`` are given).
    **params
        Override the scene's defaults (:func:`describe`); each is typed from the builder's
        annotation or default (meicp._text.typed: "8" or 8.0 → 8 for an int, 2.5 refused).
        Ranges are the builder's own checks.

    Returns
    -------
    Scene
        The model; its matrices are built on first use.

    Raises
    ------
    InputError
        An unknown scene or parameter, or a value of the wrong type or range.

    Examples
    --------
    >>> scene = build("layer-in-matrix", shortening=0.06)
    >>> scene.problem().n
    1288
    >>> build(scene, shortening=0.0).params["shortening"]       # a Scene stands for its name
    0.0
    """
    if isinstance(name, Scene):
        made = getattr(name, BUILT_BY, None)
        if made is None:
            if params:
                raise InputError(f"{name!r} was made by hand, not by meicp.scenes.build: it has "
                                 f"no parameters to replace ({', '.join(params)}); build it "
                                 "again yourself, or pass a scene name.")
            return name
        name, params = made[0], {**made[1], **params}
    signature = parameters(name)
    accepted = signature.parameters
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise InputError(f"scene {name!r} has no parameter {', '.join(unknown)}: "
                         f"it accepts {', '.join(accepted)}.")
    values = {k: typed(k, v, signature, what="scene parameter") for k, v in params.items()}
    scene = _SCENES[name](**values)
    setattr(scene, BUILT_BY, (name, values))   # build(scene, ...) builds it again from these
    return scene


#: the attribute of a built Scene holding (name, parameters) it was built from
BUILT_BY = "_built_by"


def scene_name(scene: str | Scene) -> str:
    """The registered name a scene argument stands for: a name as it is, a Scene built by
    :func:`build` by the name it was built from (InputError for a Scene made by hand)."""
    if isinstance(scene, Scene):
        made = getattr(scene, BUILT_BY, None)
        if made is None:
            raise InputError(f"{scene!r} was made by hand, not by meicp.scenes.build: it has no "
                             "registered builder; pass a scene name.")
        return made[0]
    if not isinstance(scene, str):
        raise InputError(f"a scene is a name (meicp.scenes.names()) or a meicp.scenes.Scene, "
                         f"got {type(scene).__name__} {scene!r}.")
    return scene


def parameters(name: str | Scene) -> inspect.Signature:
    """The named scene's parameters with their defaults (the signature of its builder).

    Parameters
    ----------
    name : str or Scene
        One of :func:`names`, or a Scene that :func:`build` made (its builder's parameters).

    Returns
    -------
    inspect.Signature
        The builder's signature, its annotations resolved to types.

    Raises
    ------
    InputError
        An unknown scene (the message lists the others).

    Examples
    --------
    >>> from meicp.scenes import parameters
    >>> list(parameters("lattice").parameters)
    ['nx', 'ny', 'regime', 'shortening', 'lid', 'stiffness', 'viscosity', 'density']
    """
    name = scene_name(name)
    if name not in _SCENES:
        raise InputError(f"unknown scene {name!r}: choose one of {', '.join(_SCENES)}.")
    return signature_of(_SCENES[name])


def describe(name: str | Scene) -> str:
    """The scene's docstring and its parameters with their defaults (``meicp scenes``).

    Parameters
    ----------
    name : str or Scene
        One of :func:`names`, or a Scene that :func:`build` made.

    Returns
    -------
    str
        ``name(parameters)`` on the first line, then the builder's docstring.

    Raises
    ------
    InputError
        An unknown scene.

    Examples
    --------
    >>> from meicp.scenes import describe
    >>> print(describe("seed-quad4"))
    seed-quad4(regime: str = 'elastic', ..., shortening: float = 0.0)
    The seed's 4-node cell (Figures 2B and 3): ...
    """
    signature = parameters(name)
    name = scene_name(name)
    return f"{name}{signature}\n{inspect.getdoc(_SCENES[name])}"
