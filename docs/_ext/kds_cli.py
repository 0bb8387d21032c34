"""``{kds-cli}``: the help of ``kds`` and of every command, from the parser itself, so the
command-line reference cannot drift from the code."""

from __future__ import annotations

import argparse
import os
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective


def _commands(parser: argparse.ArgumentParser, prefix: str) -> list[tuple[str, str]]:
    """(command, help text) for the parser and every sub-command, depth first."""
    out = [(prefix, parser.format_help())]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                out += _commands(child, f"{prefix} {name}")
    return out


class KdsCli(SphinxDirective):
    has_content = False

    def run(self) -> list[nodes.Node]:
        from kds.cli import build_parser

        os.environ["COLUMNS"] = "96"  # argparse wraps the help to this width
        sections: list[nodes.Node] = []
        for command, text in _commands(build_parser(), "kds"):
            section = nodes.section(ids=[nodes.make_id(command)])
            section += nodes.title(text=command)
            section += nodes.literal_block(text, text)
            sections.append(section)
        return sections


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("kds-cli", KdsCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
