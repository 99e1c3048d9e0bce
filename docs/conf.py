"""The documentation site: Sphinx with MyST (myst-nb executes the tutorials), built by

    python -m sphinx -W --keep-going -b html docs site

(`pip install -e ".[docs]"` installs the tools). docs/ is the source: the pages in Markdown, the
tutorials as MyST notebooks (text, executed at every build), the API reference from the
numpydoc docstrings, the method pages of formulations/ included as they are; docs/bench and
docs/figures are data the pages show. Why Sphinx and what the build costs: docs/about-the-site.md.
"""
from __future__ import annotations

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))              # the API reference documents this checkout

import meicp  # noqa: E402

project = "meicp"
release = version = meicp.__version__
copyright = "the meicp authors, MIT licence"

extensions = [
    "myst_nb",                   # MyST Markdown pages and executed MyST notebooks
    "sphinx.ext.autodoc",        # the API reference, from the docstrings
    "sphinx.ext.napoleon",       # ... read as numpydoc
    "sphinx.ext.mathjax",
]
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}
root_doc = "index"
# data the pages show, not pages: benchmark outputs (their tables are included by the benchmark
# pages) and figures
exclude_patterns = ["bench/**", "figures/**", "_build", "**/.ipynb_checkpoints"]

# -- MyST ---------------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3          # [text](page.md#a-heading) links are checked like page links
suppress_warnings: list[str] = []

# -- the tutorials: executed at every build, each within NOTEBOOK_SECONDS ------------------------
# MEICP_DOCS_EXECUTE=off skips them for a quick look at the pages (CI always executes)
nb_execution_mode = os.environ.get("MEICP_DOCS_EXECUTE", "force")
nb_execution_timeout = 60         # seconds per cell
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
#: a tutorial must run within this many seconds on the project's loaded 2-core machine
NOTEBOOK_SECONDS = 60.0

# -- the API reference ----------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_class_signature = "separated"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True          # Attributes as a field list: a property is documented once
# a type written as prose ("ndarray of shape (n,)") may name several objects; not a broken link
suppress_warnings += ["ref.python"]

# -- HTML -----------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"meicp {release}"
html_static_path: list[str] = []


def formulation_pages(app) -> None:
    """docs/formulations/NAME.md includes ../formulations/NAME.md: the method pages stay where
    ADDING.md puts them, and a new one joins the site by itself. Written only when it changes
    (an unchanged file keeps Sphinx's cache)."""
    out = DOCS / "formulations"
    out.mkdir(exist_ok=True)
    wanted = {}
    for page in sorted((ROOT / "formulations").glob("*.md")):
        # :relative-docs: a link "../docs/X.md" of the method page reaches the site's page X
        wanted[page.name] = (f"```{{include}} ../../formulations/{page.name}\n"
                             ":relative-docs: ../\n```\n")
    pages = "\n".join(sorted(Path(n).stem for n in wanted))
    wanted["index.md"] = ("# Method pages\n\nOne page per formulation: the mathematics, when it "
                          "applies, its cost, the measurements behind its defaults (the files "
                          "of `formulations/`, included as they are).\n\n```{toctree}\n"
                          f":maxdepth: 1\n\n{pages}\n```\n")
    for name, text in wanted.items():
        path = out / name
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    for stale in out.glob("*.md"):
        if stale.name not in wanted:
            stale.unlink()


def architecture_page(app) -> None:
    """docs/developing/architecture.md: ARCHITECTURE.md, its links made relative to the page."""
    text = (ROOT / "ARCHITECTURE.md").read_text().replace("](formulations/", "](../formulations/")
    path = DOCS / "developing" / "architecture.md"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def notebook_times(app, env) -> None:
    """A tutorial that ran longer than NOTEBOOK_SECONDS is a warning (an error under -W)."""
    from sphinx.util import logging

    from myst_nb.sphinx_ import NbMetadataCollector
    log = logging.getLogger("meicp.docs")
    for docname in sorted(env.found_docs):
        data = NbMetadataCollector.get_exec_data(env, docname)
        if data and data.get("runtime") and data["runtime"] > NOTEBOOK_SECONDS:
            log.warning(f"tutorial {docname} ran {data['runtime']:.0f} s, over the "
                        f"{NOTEBOOK_SECONDS:.0f} s it may take", location=docname)


#: in a docstring, |C| and |λ| are the size of a set and an absolute value, never reStructuredText
#: substitutions; "RANDEICP_-1_1_50" is a name, not a link target
_BARS = re.compile(r"(?<!\\)\|")
_TRAILING_UNDERSCORE = re.compile(r"(?<=\w)_(?=\W|$)")
_LITERAL = re.compile(r"(``.+?``)")


def plain_docstring(app, what, name, obj, options, lines: list[str]) -> None:
    """Escape, outside ``literals`` and code, what reStructuredText would read as markup in the
    project's plain-text notation: the bars of |C| and the trailing underscore of a name."""
    indent = None                          # the indentation of the line before a literal block
    for k, line in enumerate(lines):
        stripped = line.lstrip()
        depth = len(line) - len(stripped)
        if indent is not None and (not stripped or depth > indent):
            continue                           # inside a literal block (after "::")
        indent = None
        if stripped.startswith((">>>", "...")):
            continue                           # a doctest
        if line.rstrip().endswith("::"):
            indent = depth
        parts = _LITERAL.split(line)
        for i in range(0, len(parts), 2):        # the even parts are outside ``literals``
            parts[i] = _TRAILING_UNDERSCORE.sub(r"\\_", _BARS.sub(r"\\|", parts[i]))
        lines[k] = "".join(parts)


#: links of the repository's own Markdown (right on GitHub) to pages outside docs/, and where
#: those pages are in the site
OUTSIDE = {"README.md": "index.md", "ARCHITECTURE.md": "developing/architecture.md"}
_LINK = re.compile(r"\]\(([^)#\s]+(?:\.md|/))(#[^)\s]*)?\)")


def site_links(app, docname: str, source: list[str]) -> None:
    """A page's links to ../formulations/X.md, ../README.md or ../ARCHITECTURE.md point to
    where the site has those pages (docs/formulations/X.md includes the method page)."""
    here = (DOCS / docname).parent

    def where(match: re.Match) -> str:
        target = (here / match.group(1)).resolve()
        if DOCS in target.parents:
            return match.group(0)
        rel = target.relative_to(ROOT) if ROOT in target.parents else None
        page = None
        if rel is not None and rel.parts[0] == "formulations":
            page = DOCS / rel if rel.suffix == ".md" else DOCS / "formulations" / "index.md"
        elif rel is not None and str(rel) in OUTSIDE:
            page = DOCS / OUTSIDE[str(rel)]
        if page is None:
            return match.group(0)
        link = Path(*[".."] * len(here.relative_to(DOCS).parts), page.relative_to(DOCS))
        return f"]({link.as_posix()}{match.group(2) or ''})"
    source[0] = _LINK.sub(where, source[0])


def executed_inside_site(app) -> None:
    """myst-nb writes the executed notebooks' outputs to ``jupyter_execute/`` beside the output
    folder: the repository's root for ``-b html docs site``. Keep them inside the output folder
    (``site/.jupyter_execute``), so that a build writes nothing else."""
    config = getattr(app.env, "mystnb_config", None)
    if config is not None:
        app.env.mystnb_config = config.copy(
            output_folder=str(Path(app.outdir, ".jupyter_execute").resolve()))


def setup(app):
    # after myst-nb's own builder-inited handler (priority 500), which sets the folder
    app.connect("builder-inited", executed_inside_site, priority=900)
    app.connect("source-read", site_links)
    app.connect("autodoc-process-docstring", plain_docstring)
    app.connect("config-inited", lambda app, config: formulation_pages(app))
    app.connect("config-inited", lambda app, config: architecture_page(app))
    app.connect("env-updated", notebook_times)
