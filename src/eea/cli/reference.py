"""The command reference, generated from the parser that reads the command line.

The documentation site's command page is `commands_markdown`: for every ``eea COMMAND``
its usage, what it does and a table of its arguments (flags, what each takes, its
default and help), as `eea.cli.parser.build_parser` declares them; a test checks it
names every command and argument the parser has.
"""

from __future__ import annotations

import argparse

from eea.cli.parser import build_parser


def subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[str, argparse.ArgumentParser]]:
    """Each command's name -> (its one-line help, its parser), in declaration order."""
    for action in parser._actions:  # argparse keeps its sub-parsers only here
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            return {name: (helps.get(name, ""), p) for name, p in action.choices.items()}
    return {}


def arguments(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    """A command's arguments, help aside, in declaration order."""
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


def _takes(action: argparse.Action) -> str:
    if action.nargs == 0 or not action.option_strings:
        return ""
    if action.choices is not None:
        return " or ".join(f"`{c}`" for c in action.choices)
    if action.metavar:  # "paper|FILE": either
        return " or ".join(f"`{m}`" for m in str(action.metavar).split("|"))
    kind = getattr(action.type, "__name__", "")
    return {"int": "whole number", "float": "number"}.get(kind, "text")


def _default(action: argparse.Action) -> str:
    if action.required or action.nargs == 0 or action.default in (None, "", argparse.SUPPRESS):
        return ""
    return f"`{action.default}`"


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`" + ("" if action.nargs != "?" else " (optional)")
    return ", ".join(f"`{o}`" for o in action.option_strings) + (
        " (required)" if action.required else ""
    )


def commands_markdown() -> str:
    """The command reference as Markdown: one section per command."""
    parser = build_parser()
    out = [f"`{parser.format_usage().strip().removeprefix('usage: ')}`", ""]
    for name, (summary, sub) in subcommands(parser).items():
        usage = " ".join(sub.format_usage().split()).removeprefix("usage: ")
        out += [f"## `eea {name}`", "", summary[:1].upper() + summary[1:] + ".", ""]
        out += ["```text", usage, "```", ""]
        out += ["| argument | takes | default | what it does |", "|---|---|---|---|"]
        for action in arguments(sub):
            cells = (_flags(action), _takes(action), _default(action), action.help or "")
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        out.append("")
    return "\n".join(out)
