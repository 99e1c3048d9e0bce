"""Formatting and parsing on the ground floor: Markdown tables and KEY=VALUE assignments.

The command line, the sweep, the benchmarks and the examples print their tables and read their
parameters through these two, so that every table looks alike and every ``--param`` is read
alike. Nothing here knows about problems or scenes; a caller that knows the target function
passes its signature (:func:`signature_of`, whose annotations are resolved to types by
``typing.get_type_hints``), and the values are typed from its annotations and defaults.
"""
from __future__ import annotations

import inspect
import json
import math
import types
import typing
from collections.abc import Callable
from typing import Any

from ._errors import InputError


def cell(value) -> str:
    """One table cell: floats to 6 significant digits (scientific outside 1e-3 … 1e5), ``|``
    escaped in text."""
    if isinstance(value, float):
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
            return f"{value:.3e}"
        return f"{value:.6g}"
    return str(value).replace("|", "\\|")


#: how a growth rate that does not exist (the largest λ < 0: no mode grows) is printed, everywhere
NO_GROWTH = "no growth"


def growth_text(rate: float, digits: int = 6) -> str:
    """A growth rate as the command line, the sweep and the examples print it: ``digits``
    significant digits, or NO_GROWTH where it is NaN (``Scene.growth_rate`` of a λ < 0).

    >>> growth_text(0.0650806), growth_text(float("nan"))
    ('0.0650806', 'no growth')
    """
    rate = float(rate)
    return f"{rate:.{digits}g}" if math.isfinite(rate) else NO_GROWTH


def row(cells) -> str:
    """One Markdown table line from already formatted cells."""
    return "| " + " | ".join(cells) + " |"


def header(columns) -> str:
    """The first two lines of a Markdown table: the column names and the rule."""
    return row(columns) + "\n|" + "---|" * len(columns)


def table(rows, columns) -> str:
    """A Markdown table of dict rows, one column per name in ``columns`` (missing keys blank)."""
    return "\n".join([header(columns)] + [row(cell(r.get(c, "")) for c in columns) for r in rows])


def parse_value(text: str):
    """A value as JSON where it parses (numbers, true/false, null, lists), else the text itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


#: the words read as a bool (case-insensitive): lid=False, lid=false, lid=no, lid=0 all mean no
TRUE_WORDS = ("true", "yes", "on", "1")
FALSE_WORDS = ("false", "no", "off", "0")
#: the annotations read as a kind of value
KINDS = (bool, int, float, str)


def signature_of(function: Callable[..., Any]) -> inspect.Signature:
    """``function``'s signature with its annotations resolved to types (``typing.get_type_hints``:
    also those written as text, as ``from __future__ import annotations`` leaves them)."""
    signature = inspect.signature(function)
    hints = typing.get_type_hints(function)
    return signature.replace(parameters=[p.replace(annotation=hints.get(p.name, p.annotation))
                                         for p in signature.parameters.values()])


def _kind_of(note: Any) -> tuple[Any, bool]:
    """(kind, optional) an annotation says: bool, int, float, str, tuple (``tuple[...]`` of
    numbers), str for a ``Literal`` of texts; None when it says none of these (a union of
    several, an object)."""
    origin = typing.get_origin(note)
    if origin is typing.Union or origin is types.UnionType:
        args = typing.get_args(note)
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _kind_of(rest[0])[0], len(rest) < len(args)
        return None, False
    if origin is typing.Literal:
        values = typing.get_args(note)
        return (str if all(isinstance(v, str) for v in values) else None), False
    if origin is tuple:
        return tuple, False
    return (note if note in KINDS else None), False


def expected(param: inspect.Parameter) -> tuple[Any, bool]:
    """(kind, optional) for a parameter: kind is bool, int, float, str or tuple (numbers, as many
    as the default holds) from its annotation (resolved: :func:`signature_of`), else from its
    default; None when neither says."""
    note = param.annotation
    if note is not inspect.Parameter.empty and not isinstance(note, str):
        kind, optional = _kind_of(note)
        if kind is not None:
            return kind, optional
    default = param.default
    for kind in (bool, int, float, str):        # bool first: a bool is also an int
        if isinstance(default, kind):
            return kind, False
    if isinstance(default, tuple) and default and all(isinstance(v, (int, float)) for v in default):
        return tuple, False
    return None, False


def describe_kind(kind, default) -> str:
    if kind is tuple:
        return f"{len(default)} numbers, comma-separated"
    return {bool: "true/false, yes/no or 1/0", int: "an integer", float: "a finite number",
            str: "a text"}[kind]


def convert(kind, value, default):
    """``value`` (a text or an already parsed JSON value) as ``kind``; ValueError if it is not
    one."""
    if kind is bool:
        if isinstance(value, bool):
            return value
        word = str(value).strip().lower()
        if word in TRUE_WORDS or word in FALSE_WORDS:
            return word in TRUE_WORDS
        raise ValueError
    if kind is str:
        return value if isinstance(value, str) else json.dumps(value)
    if kind is tuple:
        items = parse_value(value) if isinstance(value, str) else value
        items = items.tolist() if hasattr(items, "tolist") else items       # a numpy array
        items = value.split(",") if isinstance(items, str) else items
        if not isinstance(items, (list, tuple)) or len(items) != len(default):
            raise ValueError
        return tuple(convert(float, v, None) for v in items)
    if isinstance(value, bool):                 # True is not the number 1 here
        raise ValueError
    number = float(value.strip()) if isinstance(value, str) else float(value)
    if not math.isfinite(number):
        raise ValueError
    if kind is int:
        if number != int(number):
            raise ValueError
        if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
            return int(value.strip())         # exact beyond 2^53
        return int(number)
    return number


def typed(name: str, value: Any, signature: inspect.Signature | None = None,
          what: str = "parameter") -> Any:
    """``value`` for the parameter ``name`` of ``signature``, converted to the type its annotation
    (else its default) says: "False", "no", "0" → False; "1e3" → 1000.0; "2.5" for an int, "abc"
    for a number or "maybe" for a bool → InputError naming the parameter and the type it takes.
    "none" / "null" is None where the annotation allows None. A text for a parameter whose type
    neither says (or that ``signature`` lacks) is read as JSON where it parses
    (:func:`parse_value`).
    Ranges are the target function's own checks."""
    param = None if signature is None else signature.parameters.get(name)
    if param is None:
        return parse_value(value) if isinstance(value, str) else value
    kind, optional = expected(param)
    if kind is None:
        return parse_value(value) if isinstance(value, str) else value
    spelled_none = isinstance(value, str) and value.strip().lower() in ("none", "null")
    if optional and (value is None or spelled_none):
        return None
    try:
        return convert(kind, value, param.default)
    except (ValueError, TypeError, OverflowError):
        shown = repr(value) if isinstance(value, str) else str(value)
        default = ("" if param.default is inspect.Parameter.empty
                   else f" (default {param.default!r})")
        raise InputError(f"{what} {name} is {describe_kind(kind, param.default)}{default}, "
                         f"got {shown}.") from None


def parse_assignments(items, signature: inspect.Signature | None = None,
                      what: str = "parameters") -> dict:
    """["KEY=VALUE", ...] → {KEY: value}: values typed from ``signature``, else parsed as JSON
    where possible (see :func:`typed`); ``what`` names them in the error. A key given twice keeps
    its last value."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"{what} are KEY=VALUE, got {item!r}.")
        key, text = item.split("=", 1)
        out[key] = typed(key, text, signature, what=what.removesuffix("s"))
    return out
