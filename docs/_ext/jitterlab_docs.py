"""Sphinx helpers of the jitterlab docs.

- ``.. jitterlab-cli::`` renders ``jitterlab --help`` and every command's ``--help`` from the
  Typer/click application itself, so the CLI reference cannot drift from the code.
- Docstrings are made safe for reStructuredText before numpydoc sees them: ``|S|``-style
  magnitudes (not substitutions) are escaped.
"""

from __future__ import annotations

import re

from docutils import nodes
from docutils.parsers.rst import Directive


def _commands():
    import typer

    from jitterlab.cli import app

    root = typer.main.get_command(app)
    ctx_cls = type(root.make_context("jitterlab", ["--help"], resilient_parsing=True))
    return root, ctx_cls


class CliReference(Directive):
    """The help text of the ``jitterlab`` command and of each of its sub-commands."""

    has_content = False

    def run(self):
        root, _ = _commands()
        ctx = root.make_context("jitterlab", [], resilient_parsing=True)
        out = []
        sec = nodes.section(ids=["jitterlab"])
        sec += nodes.title(text="jitterlab")
        sec += nodes.literal_block(text=root.get_help(ctx))
        out.append(sec)
        for name in root.list_commands(ctx):
            cmd = root.get_command(ctx, name)
            sub = cmd.make_context(name, [], parent=ctx, resilient_parsing=True)
            s = nodes.section(ids=[f"cmd-{name}"])
            s += nodes.title(text=f"jitterlab {name}")
            s += nodes.literal_block(text=cmd.get_help(sub))
            out.append(s)
        return out


_BARS = re.compile(r"(?<![`\\])\|([^|\n`]{1,40})\|(?!_)")


def _is_table_row(line: str) -> bool:
    t = line.strip()
    return t.startswith(("+", "|")) and t.endswith(("+", "|")) and t.count("|") > 2


def _offers_as_literal(lines):
    """The ``Offers`` table of contents of a module docstring -> a rubric and a literal block
    (it is aligned text, not reStructuredText)."""
    out, i = [], 0
    while i < len(lines):
        if lines[i].strip() == "Offers" and i + 1 < len(lines) and set(lines[i + 1].strip()) == {"-"}:
            out += [".. rubric:: Offers", "", "::", ""]
            i += 2
            while i < len(lines) and not (i + 1 < len(lines) and lines[i].strip()
                                          and set(lines[i + 1].strip()) == {"-"}):
                out.append("    " + lines[i] if lines[i].strip() else "")
                i += 1
            out.append("")
            continue
        out.append(lines[i])
        i += 1
    return out


def _join_bullet_continuations(lines):
    """Continuation lines of ``- `` bullets joined onto the bullet (numpydoc re-indents them)."""
    out = []
    for line in lines:
        if out and out[-1].lstrip().startswith("- ") and line.startswith("  ") and line.strip() \
                and not line.lstrip().startswith("- "):
            out[-1] = out[-1].rstrip() + " " + line.strip()
        else:
            out.append(line)
    return out


def _escape_bars(app, what, name, obj, options, lines):
    new = _join_bullet_continuations(_offers_as_literal(list(lines)))
    literal = False
    for i, line in enumerate(new):
        if line.strip() == "::" or line.rstrip().endswith("::"):
            literal = True
            continue
        if literal and line.strip() and not line.startswith("    "):
            literal = False
        if not literal and "|" in line and not _is_table_row(line):
            new[i] = _BARS.sub(r"\\|\1\\|", line)
    lines[:] = new


def setup(app):
    app.add_directive("jitterlab-cli", CliReference)
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
