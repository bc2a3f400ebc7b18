"""Sphinx configuration: the Markdown pages and the API reference from docstrings.

Build with ``python -m sphinx -W -b html docs docs/_build/html``.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

project = "smc-toolkit"
author = "smc-toolkit developers"
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_parser",
]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
# The pages link to files of the repository (README.md, examples/*.py) that
# are not part of the site: those links stay plain links. robustness.md has a
# code fence closed inside a line (after a quote), which Pygments cannot lex.
html_theme = "alabaster"


def escape_bars(app, what, name, obj, options, lines):
    """Docstrings write |x| for absolute values: not reST substitutions."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app):
    """Register the docstring filter."""
    app.connect("autodoc-process-docstring", escape_bars)
