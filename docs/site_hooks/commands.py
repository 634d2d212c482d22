"""mkdocs hook: the command reference, generated from fuzzyevo's own argument parser.

The page ``commands.md`` holds the line ``<!-- fuzzyevo-commands -->``; at build time
it is replaced by one section per subcommand (its help, usage and every argument with
its help, choices and default), read from :func:`fuzzyevo.cli.build_parser`. So the
reference cannot drift from the command line: a new option appears on the next build.
Also, inline code drops the backslash of a table's escaped pipe (``\\|``), which
Python-Markdown keeps.
"""

from __future__ import annotations

import argparse
import re
from typing import Any

MARKER = "<!-- fuzzyevo-commands -->"


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    for action in parser._actions:  # argparse keeps no public list of subparsers
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            return [(name, helps.get(name, ""), sub) for name, sub in action.choices.items()]
    return []


def _escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _argument_rows(parser: argparse.ArgumentParser) -> list[str]:
    rows = ["| argument | meaning | default |", "| --- | --- | --- |"]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = ", ".join(action.option_strings) or action.dest
        if action.choices and not isinstance(action, argparse._SubParsersAction):
            name += " {" + ",".join(str(c) for c in action.choices) + "}"
        meaning = action.help if action.help not in (None, argparse.SUPPRESS) else ""
        default = action.default
        shown = "" if default in (None, False, argparse.SUPPRESS) or action.required else default
        rows.append(f"| `{_escape(name)}` | {_escape(str(meaning))} | {_escape(str(shown))} |")
    return rows


def command_reference() -> str:
    """The reference as Markdown (also used by the test that keeps the page honest)."""
    from fuzzyevo.cli import build_parser

    parser = build_parser()
    lines: list[str] = []
    for name, help_text, sub in _subcommands(parser):
        lines += [f"## `fuzzyevo {name}`", "", help_text[:1].upper() + help_text[1:] + ".", ""]
        usage = sub.format_usage().strip().removeprefix("usage: ")
        lines += ["```text", usage, "```", ""]
        lines += [*_argument_rows(sub), ""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if MARKER in markdown:
        return markdown.replace(MARKER, command_reference())
    return markdown


#: an inline code span (fenced blocks' code elements carry a class attribute)
_CODE_SPAN = re.compile(r"<code>([^<]*)</code>")


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """A table cell's code writes a pipe as ``\\|`` (GitHub's tables need it, even in
    code); Python-Markdown keeps the backslash inside code, so the site drops it."""
    return _CODE_SPAN.sub(lambda m: "<code>" + m.group(1).replace("\\|", "|") + "</code>", html)
