"""Sphinx configuration of petalsim's documentation site (``pip install -e '.[docs]'``, then
``python -m sphinx -W -b html docs docs/_build/html``)."""
project = "petalsim"
author = "petalsim contributors"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.napoleon",
              "sphinx.ext.mathjax", "sphinx_gallery.gen_gallery"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "generated/*.md"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header", "myst.xref_missing"]
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_typehints = "none"
napoleon_numpy_docstring = True
napoleon_use_ivar = True
napoleon_use_param = False
html_theme = "alabaster"
sphinx_gallery_conf = {
    "examples_dirs": "../examples/gallery",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "abort_on_example_error": True,
}
