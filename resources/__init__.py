"""dgcalib's data files: icons, the desktop entry, AppStream metadata, the MIME type.

Installed as the package ``dgcalib_gui.resources`` (pyproject.toml maps it onto this
top-level folder); read it with :func:`dgcalib_gui.resource_files.resources`, which
also finds it in a source checkout run with ``PYTHONPATH=.``. No code lives here.
"""
