"""Sphinx configuration of the jitterlab documentation (built in CI with ``-W``: warnings are errors)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"  # figures shown in the tutorials

from jitterlab._version import __version__  # noqa: E402

project = "jitterlab"
author = "jitterlab developers"
copyright = "jitterlab developers"  # noqa: A001
version = release = __version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "jitterlab_docs",
]

# Sources: the user guide, tutorials (MyST notebooks, executed at every build), the scenario and
# paper-check pages kept in docs/ beside them, the CLI reference generated from the commands and
# the API reference generated from the docstrings.
# reference/ (the paper, the parameter sheet, the verification cases) and design.md are source
# material kept beside the docs as plain Markdown, not pages of the site
exclude_patterns = ["_build", "**.ipynb_checkpoints", "Thumbs.db", ".DS_Store", "reference", "design.md"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
root_doc = "index"

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = "force"          # every tutorial runs in every build
nb_execution_timeout = 300
nb_execution_raise_on_error = True   # a failing cell fails the build
nb_merge_streams = True

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"           # the numpydoc sections state types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
autosummary_generate = False

html_theme = "pydata_sphinx_theme"
html_title = f"jitterlab {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_static_path: list[str] = []
nitpicky = False
