"""Sphinx configuration of the moth documentation (``make docs``; offline, warnings are errors)."""

import os
import pathlib
import sys

DOCS = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

from moth import __version__

project = "moth"
author = "the moth contributors"
copyright = "the moth contributors, BSD-3-Clause"
version = release = __version__

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
    "myst_nb",
    "moth_docs",  # docs/_ext: API pages, command pages and the notebook, generated at each build
    "moth_math",  # docs/_ext: $...$ drawn as SVG by matplotlib at build time (no MathJax, no TeX)
]

# Math offline: MathJax would load its script from the network when a page is viewed.
html_math_renderer = "mathtext"

# Markdown (MyST) and notebooks; GitHub-style anchors so "decisions.md#d13-..." links work.
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath", "colon_fence"]
root_doc = "index"
exclude_patterns = ["_build", "_ext", "**/.ipynb_checkpoints", "results/*/flights.csv"]

# The walkthrough is executed at each build (about half a minute); an error fails the build.
# MOTH_DOCS_EXECUTE=off renders it without outputs (for quick local rebuilds only).
nb_execution_mode = os.environ.get("MOTH_DOCS_EXECUTE", "force")
nb_execution_timeout = 900
nb_execution_raise_on_error = True
nb_execution_show_tb = True
# A Markdown output (the study report's tables, shown by display(Markdown(...))) is read as
# MyST, which has tables; myst-nb's default, CommonMark, has none and showed their pipes.
nb_render_markdown_format = "myst"

# API reference: the members of each module's __all__, in that order; numpydoc sections.
autodoc_default_options = {"members": True, "undoc-members": True, "member-order": "bysource"}
autodoc_typehints = "none"          # the numpydoc Parameters sections give the types and units
numpydoc_show_class_members = False  # autodoc lists the members; no autosummary tables
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Dead cross-references fail the build, except to libraries outside moth (no network to
# resolve them: no intersphinx) and builtin names.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", (r"(numpy|np|scipy|xarray|xr|pandas|pd|matplotlib|mpl|dask|distributed|numba|tqdm|"
               r"control|movement|PIL|imageio_ffmpeg|pathlib|os|io|json|time|typing|collections|"
               r"argparse|concurrent|multiprocessing|dataclasses|tomllib|contextlib|shutil|"
               r"scikit_posthocs|sympy)(\..*)?")),
    (r"py:.*", (r"(int|float|str|bool|dict|list|tuple|set|bytes|None|object|callable|"
               r"Exception|ValueError|OSError|FileNotFoundError|KeyError|RuntimeError)")),
]

html_theme = "pydata_sphinx_theme"
html_title = f"moth {__version__}"
html_static_path = ["_static"]
html_css_files = ["moth.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "header_links_before_dropdown": 4,
    "show_toc_level": 2,
    # the study reports' wide tables get the right-hand column's room
    "secondary_sidebar_items": {"results/*/report": []},
    "footer_start": ["copyright"],
    "footer_end": [],
}
# No left sidebar on the pages that have no sub-pages (it would be an empty "Section Navigation").
html_sidebars = {page: [] for page in (
    "index", "usage", "notebooks/walkthrough", "configurations", "model", "decisions", "engine",
    "engine-levers", "engine-gpu", "experiments", "study", "layout", "developing", "changelog",
    "citing")}
# The study reports' tables have up to nine columns of numbers: the whole width is theirs (and
# docs/_static/moth-report.css, added to those pages by docs/_ext/moth_docs.py, keeps each
# number on one line).
html_sidebars["results/*/report"] = []
html_show_sourcelink = False
html_last_updated_fmt = None
