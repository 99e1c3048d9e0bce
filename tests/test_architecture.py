"""The house rules of ARCHITECTURE.md, checked on the source itself (parsed with ast, not imported):
every import within meicp, function-level ones included, goes to the same floor or a lower one;
the import graph has no circle; nothing imports the command line; a module over 400 lines says
why in its docstring (and the run's summary shows why); no method's name is a key of a decision
outside its own module; every module behind the public names is private; ``import meicp`` loads
neither MKL nor numba nor matplotlib."""
import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "meicp"
LIMIT = 400

#: the floors of ARCHITECTURE.md, lowest first: a module (or package prefix) → its floor
FLOORS = {
    "meicp._errors": 0, "meicp._parser": 0, "meicp._text": 0, "meicp._progress": 0,
    "meicp._solution": 0,
    "meicp._rows": 0, "meicp._deadline": 0, "meicp._stoppable": 0,
    "meicp._linalg": 1, "meicp._operators": 1, "meicp._face_eigensolver": 1, "meicp._inputs": 1,
    "meicp.factorize": 1,
    "meicp._amg": 1,
    "meicp._proofs": 1, "meicp._kernels": 1, "meicp._enclosure": 1,
    "meicp._problem": 2, "meicp._clarabel_qp": 2, "meicp._equilibrate": 2, "meicp._accuracy": 2,
    "meicp.registry": 3, "meicp._compiled": 3, "meicp._polish": 3, "meicp.assembly": 3,
    "meicp.peer": 3,
    "meicp.instances": 3, "meicp._bounds": 3, "meicp._dnn": 3, "meicp._reduction": 3,
    "meicp._copositive": 3, "meicp._zero_set": 3,
    "meicp._formulations": 4, "meicp._start_set": 4,
    "meicp._solve": 5, "meicp._stages": 5, "meicp._lean": 5, "meicp._batch": 5,
    "meicp.scenes": 6, "meicp._largest": 6, "meicp._verdict": 6,
    "meicp.physics": 7, "meicp.dynamics": 7,
    "meicp.plot": 8, "meicp.sweep": 8,
    "meicp.bench": 9,
    "meicp._cli": 10, "meicp.__main__": 10,
    "meicp": 10,                       # the package's __init__: the public names
}


def modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = list(f.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = modules()


def imported(name: str, f: Path, node) -> list[tuple[str, int]]:
    """(module, line) of every meicp module an import statement brings in."""
    if isinstance(node, ast.Import):
        return [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "meicp"]
    if node.level:
        package = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
        tail = [node.module] if node.module else []
        base = ".".join(package[:len(package) - node.level + 1] + tail)
    else:
        base = node.module or ""
    if base.split(".")[0] != "meicp":
        return []
    assert base in MODULES, \
        f"{f}:{node.lineno}: 'from {'.' * node.level}{node.module or ''}' is no module"
    return [(f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base,
             node.lineno) for a in node.names]


def graph() -> dict[str, dict[str, int]]:
    edges = {}
    for name, f in MODULES.items():
        out = {}
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target, line in imported(name, f, node):
                    if target != name:
                        out.setdefault(target, line)
        edges[name] = out
    return edges


def floor(name: str) -> int:
    key = max((k for k in FLOORS if name == k or name.startswith(k + ".")), key=len, default=None)
    assert key is not None, f"{name} is on no floor: add it to FLOORS here and to ARCHITECTURE.md"
    return FLOORS[key]


def test_imports_go_down_or_sideways_never_up():
    edges = graph()
    up = [f"{a} (floor {floor(a)}) imports {b} (floor {floor(b)}) at line {line}"
          for a, targets in edges.items() for b, line in targets.items() if floor(b) > floor(a)]
    assert not up, "\n".join(up)


def test_no_import_circle_counting_function_level_imports():
    edges, state, stack = graph(), {}, []

    def visit(v):
        state[v] = "open"
        stack.append(v)
        for w in edges[v]:
            if state.get(w) == "open":
                return stack[stack.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        state[v] = "done"
        stack.pop()
        return None

    for v in sorted(edges):
        if v not in state:
            circle = visit(v)
            assert circle is None, " → ".join(circle)


def test_nothing_imports_the_command_line():
    """Only ``python -m meicp`` (meicp/__main__.py) runs it."""
    assert [m for m,
            targets in graph().items() if "meicp._cli" in targets and m != "meicp.__main__"] == []


#: the paragraph of a long module's docstring that says why it is one room
REASON = re.compile(r"^Over 400 lines: (.+?)(?:\n\n|\Z)", flags=re.M | re.S)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_a_long_module_says_why(name, record_property):
    """A size is a sign of one concern per room, not a target: a module over LIMIT lines has a
    paragraph "Over 400 lines: <why it is one concern>", which the run's summary shows."""
    text = MODULES[name].read_text()
    lines = len(text.splitlines())
    if lines > LIMIT:
        doc = ast.get_docstring(ast.parse(text)) or ""
        reason = REASON.search(doc)
        assert reason, (f"{name} has {lines} lines: split it by concern, or say why it is one "
                        f"room in a docstring paragraph starting 'Over {LIMIT} lines: '")
        record_property("long_module", f"{name} ({lines} lines): {' '.join(reason[1].split())}")


def test_the_checks_see_what_they_check():
    """The parsing above finds what is there (a check that sees nothing passes for nothing)."""
    edges = graph()
    assert "meicp.registry" in edges["meicp._formulations.spg"]       # a method registers itself
    assert "meicp._linalg" in edges["meicp._problem"]
    assert len(MODULES) > 50 and floor("meicp.bench.suites.peer") == 9


def test_a_plain_import_reaches_the_public_names_and_loads_nothing_heavy():
    """Figures only where something is drawn; numba only where a large assembly compiles; MKL
    only where a large factorisation asks for PARDISO."""
    code = ("import sys, meicp; meicp.physics.critical_shortening; meicp.dynamics.simulate; "
            "meicp.scenes.build; from meicp.factorize._backends import _mkl; "
            "print([m for m in ('matplotlib', 'numba', 'mkl', 'casadi', 'cvxpy', 'dask') "
            "if m in sys.modules], bool(_mkl._LOADED))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parent)
    assert out.stdout.strip() == "[] False"


#: the public modules and packages; every other module's name (or a package above it) starts
#: with an underscore
PUBLIC = {"meicp", "meicp.__main__", "meicp.registry", "meicp.factorize", "meicp.scenes",
          "meicp.assembly", "meicp.physics", "meicp.dynamics", "meicp.plot", "meicp.sweep",
          "meicp.instances", "meicp.peer", "meicp.bench"}


def test_the_modules_behind_the_public_names_are_private():
    import meicp
    public = []
    for name in MODULES:
        parts = name.split(".")
        if name in PUBLIC or any(p.startswith("_") for p in parts[1:]):
            continue
        if name.startswith("meicp.bench."):       # the commands: python -m meicp.bench.NAME
            continue
        public.append(name)
    assert public == [], f"modules neither private nor in PUBLIC: {public}"
    # the public functions are functions, not modules that shadow them
    assert meicp.solve.__name__ == "solve" and meicp.largest.__name__ == "largest"
    assert meicp.stability.__name__ == "stability" and callable(meicp.stability)
    for name in meicp.__all__:
        assert getattr(meicp, name) is not None


def _own_modules() -> dict[str, str]:
    """Each registered method's name → its own module (a package's modules are all its own)."""
    from meicp import registry
    return {name: m.run.__module__ for name, m in registry.all_methods().items()}


def test_no_method_name_is_a_key_of_a_decision_outside_its_own_module():
    """A method's traits decide for it (meicp.registry): its name appears in no condition (if,
    while, a conditional expression, a comprehension's filter, a comparison) outside its own
    module, so that adding a method touches no other file."""
    import meicp
    own = _own_modules()
    found = []
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.If, ast.IfExp, ast.While, ast.Assert)):
                tests = [node.test]
            elif isinstance(node, ast.comprehension):
                tests = list(node.ifs)
            elif isinstance(node, ast.Compare):
                tests = [node]
            elif isinstance(node, ast.match_case):
                tests = [node.pattern]
            else:
                continue
            for sub in (s for t in tests for s in ast.walk(t)):
                if isinstance(sub, (ast.Constant, ast.MatchValue)) and \
                        getattr(sub, "value", None) in meicp.methods():
                    name = sub.value
                    if not (module == own[name] or module.startswith(own[name] + ".")):
                        found.append(f"{module}:{sub.lineno}: {name!r}")
    assert found == [], "\n".join(found)
