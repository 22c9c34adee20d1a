"""Sphinx configuration of the granular documentation site.

Build: ``bash scripts/docs.sh`` (installs the docs extra, then runs
``python -m sphinx -W --keep-going -b html docs build/docs/html``). autodoc
imports the installed package (``pip install .``); the native module
granular._cpp is imported with it, never mocked, and is not documented here.
"""

import os

# The documentation build's own command line is no PETSc option list.
os.environ.setdefault("GRANULAR_PETSC_ARGV", "0")

import granular  # noqa: E402

project = "granular"
author = "the granular developers"
copyright = "2026, the granular developers"
release = granular.__version__
version = ".".join(release.split(".")[:2])

extensions = ["sphinx.ext.autodoc"]

# The scene folders under docs/ (flat_bottom_silo/, hysteresis/, moving_bed/,
# scaleup/) hold a scene's output files and a Markdown README: data the pages
# show, not pages.
exclude_patterns = ["_build", "flat_bottom_silo", "hysteresis", "moving_bed", "scaleup"]
root_doc = "index"
templates_path: list = []

# -- autodoc ----------------------------------------------------------------
autodoc_default_options = {
    "members": True,
    "member-order": "bysource",
    "show-inheritance": True,
}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autoclass_content = "class"


# -- HTML -------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"granular {release}"
html_theme_options = {
    "description": "Continuum simulation of dense granular flows",
    "fixed_sidebar": True,
}
html_static_path: list = []


# -- docstrings -------------------------------------------------------------
# The package's docstrings are written to be read as plain text in a
# terminal (help(), IDEs): "Parameters" headings underlined with dashes
# followed by "name: text" entries, formulas such as |gd| or mu* inline.
# Before autodoc hands a docstring to reST, each heading becomes a rubric and
# its entries a bullet list; a docstring that reST would still misread is
# shown with its special characters escaped, or else verbatim as a literal
# block, so that every docstring renders and none is dropped.
import io  # noqa: E402
import re  # noqa: E402

from docutils.core import publish_doctree  # noqa: E402

_HEADING = re.compile(r"^(\S.*)$")
_ENTRY = re.compile(r"^[A-Za-z_*][\w*.\[\]]*(?:\s*,\s*[A-Za-z_*][\w*.\[\]]*)*\s*:(\s|$)")
_LITERAL_OR_ROLE = re.compile(r"(``.+?``|:[\w:+-]+:`[^`]*`|`[^`]*`_{0,2})")


def _underlined(lines, i):
    return (i + 1 < len(lines) and _HEADING.match(lines[i]) and re.fullmatch(r"-{3,}\s*", lines[i + 1])
            and not lines[i].startswith(" "))


def _sections_to_lists(lines):
    """Underlined headings as rubrics, their "name: text" entries as bullets."""
    out, i = [], 0
    while i < len(lines):
        if not _underlined(lines, i):
            out.append(lines[i])
            i += 1
            continue
        out += [f".. rubric:: {lines[i].strip()}", ""]
        i += 2
        while i < len(lines):
            line = lines[i]
            if not line.strip():
                # A blank line ends the section unless another entry follows.
                j = next((k for k in range(i + 1, len(lines)) if lines[k].strip()), len(lines))
                following = lines[j] if j < len(lines) else ""
                if following.startswith(" ") or not _ENTRY.match(following) or _underlined(lines, j):
                    break
                out.append("")
            elif not line.startswith(" ") and _ENTRY.match(line):
                out.append(f"- {line}")
            else:
                out.append(f"  {line.strip()}")
            i += 1
        out.append("")
    return out


def _problems(text, env):
    """reST's warnings and errors for ``text``, parsed on its own (Sphinx's
    roles and directives known through ``env``)."""
    stream = io.StringIO()
    publish_doctree(text, settings_overrides={"report_level": 2, "halt_level": 5, "warning_stream": stream,
                                              "env": env})
    return stream.getvalue()


def _escape(line):
    parts = _LITERAL_OR_ROLE.split(line)
    for k in range(0, len(parts), 2):  # the text between literals and roles
        p = parts[k].replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")
        parts[k] = re.sub(r"(\w)_(?=\W|$)", r"\1\\_", p)
    return "".join(parts)


def _as_rest(app, what, name, obj, options, lines):
    converted = _sections_to_lists(list(lines))
    if _problems("\n".join(converted), app.env):
        converted = [_escape(x) for x in converted]
        if _problems("\n".join(converted), app.env):
            converted = ["::", ""] + ["    " + x for x in lines] if any(x.strip() for x in lines) else []
    lines[:] = converted


def setup(app):
    app.connect("autodoc-process-docstring", _as_rest)
