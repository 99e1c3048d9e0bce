"""The front door and the site's sources: the README stays short and every link in it and in the
pages under docs/ reaches a file of the repository; the tutorials are MyST notebooks; every
example takes its output folder as --out. (The site itself is built by .ci/run, with -W.)"""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\]\(([^)\s#]+)(#[^)\s]*)?\)")
PAGES = [p for p in sorted((ROOT / "docs").glob("*/*.md")) + sorted((ROOT / "docs").glob("*.md"))
         if p.parent.name not in ("formulations", "bench", "figures")]       # generated, data


def missing_links(page: Path) -> list[str]:
    """The relative links of ``page`` whose target is not in the repository (a link into the
    pages the site generates, docs/formulations/ and docs/developing/architecture.md, is taken
    for its source)."""
    out = []
    for target, _ in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):
            continue
        path = (page.parent / target).resolve()
        generated = {ROOT / "docs" / "formulations": ROOT / "formulations",
                     ROOT / "docs" / "developing" / "architecture.md": ROOT / "ARCHITECTURE.md"}
        for made, source in generated.items():
            if path == made or made in path.parents:
                path = source / path.relative_to(made) if path != made else source
                if path.name == "index.md" and path.parent == ROOT / "formulations":
                    path = path.parent
        if not path.exists():
            out.append(f"{page.relative_to(ROOT)}: {target}")
    return out


def test_the_readme_is_a_front_door():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    for where in ("docs/guide/getting-started.md", "docs/tutorials/index.md", "docs/api/index.md",
                  "python -m sphinx -W"):
        assert where in text
    assert not missing_links(ROOT / "README.md")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT / "docs")))
def test_the_links_of_a_page_reach_a_file(page):
    assert not missing_links(page)


def test_the_tutorials_are_myst_notebooks():
    tutorials = [p for p in (ROOT / "docs" / "tutorials").glob("*.md") if p.name != "index.md"]
    assert len(tutorials) == 4
    index = (ROOT / "docs" / "tutorials" / "index.md").read_text()
    for page in tutorials:
        text = page.read_text()
        assert text.startswith("---\nfile_format: mystnb\n") and "{code-cell}" in text, page
        assert page.name in index


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "examples").glob("*.py")))
def test_every_example_takes_its_folder_as_out(script):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / script), "--help"],
                          capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0 and "--out" in done.stdout, done.stderr
