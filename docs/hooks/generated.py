"""MkDocs hook: the pages generated from the code (mkdocs.yml ``hooks``).

A page that holds one of the markers below gets, in its place, the Markdown the code
generates: the configuration reference from the schema that validates a configuration,
the command reference from the parser that reads the command line. One source of truth
each; tests/test_docs.py checks both against what they are generated from.
"""

from __future__ import annotations

from typing import Any

MARKERS = {
    "<!-- eea:configuration-reference -->": "eea.config.reference:reference_markdown",
    "<!-- eea:command-reference -->": "eea.cli.reference:commands_markdown",
}


def _generate(target: str) -> str:
    import importlib

    module, name = target.split(":")
    return str(getattr(importlib.import_module(module), name)())


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace each marker by what it names."""
    for marker, target in MARKERS.items():
        if marker in markdown:
            markdown = markdown.replace(marker, _generate(target))
    return markdown
