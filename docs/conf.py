"""Sphinx configuration of tpsopt's documentation (``sphinx-build -W -n docs docs/_build/html``).

The reference pages under ``reference/generated/`` are written from the code at every build
(``tpsopt.output.reference_pages``): the file keys from the loader's tables, the commands from the
argument parser, the requirement catalogue, the results files and columns."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

project = "tpsopt"
author = "the tpsopt developers"
copyright = "2026, the tpsopt developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "numpydoc", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
html_theme = "pydata_sphinx_theme"
html_title = "tpsopt"
html_static_path = ["_static"]
html_css_files = ["tables.css"]
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2,
                      # the page's contents beside every page but the wide generated tables
                      "secondary_sidebar_items": {p: ["page-toc"] for p in (
                          "index", "tutorial", "howto/*", "explanation/*", "reference/index", "reference/schemas",
                          "reference/conventions", "reference/python", "reference/api")}}
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_typehints = "none"
nitpicky = True
nitpick_ignore_regex = [("py:.*", r".*")]  # types in docstrings are prose here, not cross-references


def _generate(app):
    from tpsopt.cli import build_parser
    from tpsopt.output.reference_pages import write_pages

    write_pages(Path(app.srcdir) / "reference" / "generated", ROOT, build_parser())


def setup(app):
    app.connect("builder-inited", _generate)
