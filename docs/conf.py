"""Sphinx configuration of the kds documentation (built by `.ci/run` with warnings as errors).

The API pages are generated from the installed package's numpydoc docstrings (autosummary +
autodoc + numpydoc); the pages are MyST Markdown, so that the model specification (MODEL.md,
shipped inside the package) and the guides are plain Markdown a reader of GitHub also reads.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

import kds

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "kds"
author = "the kds authors"
copyright = "2026, the kds authors"
release = kds.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "kds_cli",
]
# .rst: the API stubs autosummary writes into generated/.
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3

# API: one page per module, members documented from their docstrings.
autosummary_generate = True
autosummary_ignore_module_all = True  # every public module and member, __all__ or not
# Each object is documented once, on the page of the module that defines it (kds.Vehicle on
# kds.vehicle's); a package's page has its docstring and its submodules.
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_typehints = "none"  # the numpydoc sections state the types
numpydoc_show_class_members = False  # autodoc lists them once
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = f"kds {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []


#: ``|x|`` in a docstring (|λ|, |det|, |W(f)|) is an absolute value, never a reST substitution.
_ABSOLUTE = re.compile(r"(?<![\\`])\|(?=\S)([^|`\n]+?)(?<=\S)\|")


def _absolute_values(
    app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    lines[:] = [_ABSOLUTE.sub(r"\\|\1\\|", line) for line in lines]


def setup(app: Any) -> None:
    app.connect("autodoc-process-docstring", _absolute_values, priority=100)
