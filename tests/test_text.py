"""The ground floor's formatting and parsing (meicp._text): tables and KEY=VALUE assignments."""
import pytest

from meicp import InputError, scenes
from meicp._text import parse_assignments, table


def test_table_formats_numbers_and_escapes_bars():
    text = table([dict(a=1.0, b="x|y", c=1e-7), dict(a=123456.0)], ["a", "b", "c"])
    assert text.splitlines() == ["| a | b | c |", "|---|---|---|", "| 1 | x\\|y | 1.000e-07 |",
                                 "| 1.235e+05 |  |  |"]


def test_assignments_are_json_where_they_parse_and_typed_from_a_signature():
    sig = scenes.parameters("lattice")
    assert parse_assignments(["nx=8", "lid=false", "regime=viscous"], sig) == \
        dict(nx=8, lid=False, regime="viscous")
    # a text where the default is a bool or a number is read as one (JSON alone kept "False",
    # a true string, so lid=False meant a lid)
    assert parse_assignments(["lid=False", "shortening=.5"], sig) == dict(lid=False, shortening=0.5)
    assert parse_assignments(["lid=False"]) == dict(lid="False")          # no signature: as it is
    with pytest.raises(InputError,
                       match=r"lid is true/false, yes/no or 1/0 \(default True\), got 'maybe'"):
        parse_assignments(["lid=maybe"], sig)
    with pytest.raises(InputError, match="nx is an integer"):
        parse_assignments(["nx=wide"], sig)
    with pytest.raises(InputError, match="scene parameters are KEY=VALUE"):
        parse_assignments(["nx"], sig, what="scene parameters")


def test_values_are_typed_from_annotations_then_defaults_and_refused_naming_the_type():
    from typing import Literal, Optional

    from meicp._text import signature_of, typed

    def target(n: int = 3, x: float = 1.0, flag: bool = False, pair=(1.0, 2.0),
               cap: "float | None" = None, name: str = "a", anything=None,
               older: Optional[int] = None, mode: Literal["a", "b"] = "a",
               span: tuple[float, float] = (0.0, 1.0)):
        pass
    # annotations resolved by typing.get_type_hints: text, Optional, Literal and tuple[...] too
    sig = signature_of(target)
    assert typed("older", "none", sig) is None and typed("older", "7", sig) == 7
    assert typed("mode", "b", sig) == "b" and typed("span", "2,3", sig) == (2.0, 3.0)
    with pytest.raises(InputError, match="older is an integer"):
        typed("older", "7.5", sig)
    # texts (the command line) and already parsed JSON values (the sweep's grid) alike
    assert [typed("n", v, sig) for v in ("4", 4, 4.0, "1e2")] == [4, 4, 4, 100]
    assert [typed("x", v, sig) for v in ("2", 2, ".5")] == [2.0, 2.0, 0.5]
    assert [typed("flag", v, sig) for v in ("no", "0", "False", "ON", True, 0)] == \
        [False, False, False, True, True, False]
    assert typed("pair", "3,4", sig) == (3.0, 4.0) and typed("pair", [3, 4], sig) == (3.0, 4.0)
    assert typed("cap", "none", sig) is None and typed("cap", "2", sig) == 2.0
    assert typed("name", "7", sig) == "7" and typed("anything", "[1, 2]", sig) == [1, 2]
    for name, value, says in (("n", 4.5, "an integer"), ("n", True, "an integer"),
                              ("x", "inf", "a finite number"), ("flag", "maybe", "true/false"),
                              ("pair", "1,2,3", "2 numbers"), ("cap", "big", "a finite number")):
        with pytest.raises(InputError, match=f"parameter {name} is {says}"):
            typed(name, value, sig)
