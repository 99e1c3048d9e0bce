"""The house rules of ARCHITECTURE.md, checked on the source itself (parsed with ast, not imported):
every import within meicp, function-level ones included, goes to the same floor or a lower one;
the import graph has no circle; nothing imports the command line; a module over 400 lines says
why in its docstring."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "meicp"
LIMIT = 400

#: the floors of ARCHITECTURE.md, lowest first: a module (or package prefix) → its floor
FLOORS = {
    "meicp._errors": 0, "meicp._text": 0, "meicp._solution": 0, "meicp._rows": 0,
    "meicp._deadline": 0,
    "meicp._linalg": 1, "meicp._inputs": 1, "meicp.factorize": 1,
    "meicp._amg": 1,
    "meicp._proofs": 1,
    "meicp._problem": 2, "meicp._clarabel_qp": 2,
    "meicp.registry": 3, "meicp._polish": 3, "meicp.assembly": 3, "meicp.peer": 3,
    "meicp.instances": 3, "meicp._bounds": 3, "meicp._dnn": 3, "meicp._reduction": 3,
    "meicp._formulations": 4, "meicp._start_set": 4,
    "meicp._solve": 5, "meicp._stages": 5,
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


@pytest.mark.parametrize("name", sorted(MODULES))
def test_a_long_module_says_why(name):
    text = MODULES[name].read_text()
    lines = len(text.splitlines())
    if lines > LIMIT:
        doc = ast.get_docstring(ast.parse(text)) or ""
        assert f"over {LIMIT} lines" in doc.lower(), \
            f"{name} has {lines} lines: split it by concern, or say in its docstring why it is " \
            f"over {LIMIT} lines"


def test_the_checks_see_what_they_check():
    edges = graph()
    assert "meicp.registry" in edges["meicp._formulations.spg"]       # a method registers itself
    assert "meicp._linalg" in edges["meicp._problem"]
    assert len(MODULES) > 50 and floor("meicp.bench.suites.peer") == 9


def test_a_plain_import_reaches_the_public_names_and_draws_nothing():
    import subprocess
    import sys
    code = ("import sys, meicp; meicp.physics.critical_shortening; meicp.dynamics.simulate; "
            "meicp.scenes.build; print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT.parent)
    assert out.stdout.strip() == "False"        # figures only where something is drawn
