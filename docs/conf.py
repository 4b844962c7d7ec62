"""Sphinx configuration of the project's documentation (`make docs`).

Sphinx with MyST Markdown pages, as docs.ros.org's rosdoc2 builds ROS 2 packages, so that the
pages read as plain Markdown on a code host too; numpydoc renders the cores' docstrings. The
build is offline and strict (`-W`: a broken link, a missing anchor or a bad docstring fails it).
The reference pages under reference/ are generated from the code (generate_reference.py).
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for package in ("auv_msgs_py", "auv_sim", "auv_guidance", "auv_mpc"):
    sys.path.insert(0, str(ROOT / "src" / package))

project = "auv-minimax-mpc"
author = "the auv-minimax-mpc developers"
copyright = "2026, " + author

extensions = ["myst_parser", "sphinx.ext.autodoc", "numpydoc"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "**/node_modules"]

# Headings up to level 4 get GitHub-style anchors, so that `page.md#section` links resolve (and are checked).
myst_heading_anchors = 4
myst_enable_extensions = ["dollarmath"]


autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
numpydoc_show_class_members = False
numpydoc_xref_param_type = False

html_theme = "sphinx_rtd_theme"
html_title = "Path-following minimax MPC of a coupled AUV"
