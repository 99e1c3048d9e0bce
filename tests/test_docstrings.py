"""The public docstrings: their examples run and say what they show (doctest), and the public
names of the namespaces in NAMESPACES carry numpydoc sections."""
import dataclasses
import doctest
import functools
import importlib
import inspect
import re

import pytest

#: the modules whose docstrings hold examples (``>>>``)
MODULES = ["meicp._problem", "meicp._text", "meicp.scenes._registry", "meicp.scenes._scene",
           "meicp._errors", "meicp.dynamics._contact", "meicp.dynamics._growth",
           "meicp.dynamics._integrator", "meicp.sweep._command", "meicp.sweep._grid",
           "meicp.sweep._run", "meicp.instances", "meicp.peer", "meicp.registry"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


# -- numpydoc sections on the public names ------------------------------------------------------
#: the namespaces whose public functions and classes must carry numpydoc sections (the names in
#: a namespace's __all__, else the functions and classes its module defines without a leading
#: underscore); add a namespace here once its docstrings are done
NAMESPACES = ["meicp", "meicp._errors", "meicp.assembly", "meicp.bench", "meicp.dynamics",
              "meicp.factorize", "meicp.instances", "meicp.peer", "meicp.physics", "meicp.plot",
              "meicp.registry", "meicp.scenes", "meicp.sweep"]

#: a numpydoc section header: its title, then a line of dashes
SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}$", flags=re.M)


def public_names(namespace: str) -> dict[str, object]:
    """The public functions and classes of a namespace, by qualified name."""
    module = importlib.import_module(namespace)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [k for k, v in vars(module).items() if not k.startswith("_")
                 and getattr(v, "__module__", None) == namespace]
    out = {}
    for name in names:
        obj = getattr(module, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            out[f"{namespace}.{name}"] = obj
    return out


def members(cls: type) -> tuple[dict[str, object], dict[str, object]]:
    """The public methods a class defines itself, and its public properties (cached or not)."""
    methods, properties = {}, {}
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(attr, (staticmethod, classmethod)):
            methods[name] = attr.__func__
        elif inspect.isfunction(attr):
            methods[name] = attr
        elif isinstance(attr, (property, functools.cached_property)):
            properties[name] = attr
    return methods, properties


def sections(obj: object) -> tuple[str, dict[str, str]]:
    """The summary of obj's docstring (its first paragraph) and its sections, title → body."""
    doc = inspect.getdoc(obj) or ""
    parts = SECTION.split(doc)
    summary = parts[0].strip().split("\n\n")[0]
    return summary, {title: body for title, body in zip(parts[1::2], parts[2::2])}


def documented(body: str) -> set[str]:
    """The names a Parameters section documents: its unindented entries, "a, b : type" or a
    bare "a, b", with the stars of *args and **kwargs dropped."""
    out = set()
    for line in body.splitlines():
        if line and not line[0].isspace():
            out.update(n.strip().lstrip("*") for n in line.split(" : ")[0].split(","))
    return out


def function_problems(name: str, func, skip_first: bool = False) -> list[str]:
    summary, found = sections(func)
    problems = []
    if not summary or "\n" in summary:
        problems.append(f"{name}: the docstring opens with a summary of one line")
    signature = inspect.signature(func)
    params = list(signature.parameters.values())[1 if skip_first else 0:]
    if params:
        missing = {p.name for p in params} - documented(found.get("Parameters", ""))
        if "Parameters" not in found:
            problems.append(f"{name}: no Parameters section")
        elif missing:
            problems.append(f"{name}: Parameters does not document {', '.join(sorted(missing))}")
    unannotated = [p.name for p in params if p.annotation is p.empty]
    if unannotated:
        problems.append(f"{name}: parameters without a type annotation: {', '.join(unannotated)}")
    returns = signature.return_annotation
    if returns is signature.empty:
        problems.append(f"{name}: no return annotation (-> None when it returns nothing)")
    elif returns not in (None, "None") and not {"Returns", "Yields"} & set(found):
        problems.append(f"{name}: returns {returns} but has no Returns (or Yields) section")
    return problems


def class_problems(name: str, cls: type) -> list[str]:
    summary, found = sections(cls)
    problems = []
    if not summary or "\n" in summary:
        problems.append(f"{name}: the docstring opens with a summary of one line")
    if dataclasses.is_dataclass(cls) and "Attributes" not in found:
        problems.append(f"{name}: a dataclass without an Attributes section")
    elif not {"Parameters", "Attributes"} & set(found):
        problems.append(f"{name}: neither a Parameters nor an Attributes section")
    methods, properties = members(cls)
    for m, func in methods.items():
        static = isinstance(vars(cls)[m], staticmethod)
        problems += function_problems(f"{name}.{m}", func, skip_first=not static)
    for p, prop in properties.items():
        if not (inspect.getdoc(prop) or "").strip():
            problems.append(f"{name}.{p}: a property without a docstring")
    return problems


@pytest.mark.parametrize("namespace", NAMESPACES)
def test_public_names_have_numpydoc_sections(namespace):
    """Every public function: a one-line summary, a Parameters section naming each parameter
    (when it takes any), a Returns or Yields section (when it returns something), annotations.
    Every public class: a Parameters or Attributes section (Attributes for a dataclass), and
    the same for the methods it defines; a docstring on each property."""
    names = public_names(namespace)
    problems = []
    for name, obj in names.items():
        problems += (class_problems(name, obj) if inspect.isclass(obj)
                     else function_problems(name, obj))
    assert names and not problems, "\n".join(problems)


def test_the_section_check_sees_what_it_checks():
    """The parsing above finds sections, parameters and missing pieces (a check that sees
    nothing passes for nothing)."""
    from meicp import dynamics, scenes

    assert {"Parameters", "Returns", "Raises", "Examples"} <= set(sections(dynamics.simulate)[1])
    assert documented(sections(dynamics.simulate)[1]["Parameters"]) >= {"scene", "u0", "dt"}
    assert "meicp.scenes.Scene" in public_names("meicp.scenes")
    assert "expand" in members(scenes.Scene)[0] and "stiffness" in members(scenes.Scene)[1]

    def bare(a: int, *rest: str, **more: float):
        """Two lines
        of summary.

        Parameters
        ----------
        a, *rest : int
        """
        return a

    assert sorted(function_problems("bare", bare)) == [
        "bare: Parameters does not document more",
        "bare: no return annotation (-> None when it returns nothing)",
        "bare: the docstring opens with a summary of one line"]
