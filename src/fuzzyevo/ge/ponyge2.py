"""PonyGE2's ``.bnf`` notation, read the way PonyGE2 reads it.

The rules, as PonyGE2's ``representation/grammar.py`` applies them:

* A production starts at ``<name> ::=`` (``name``: no white space), anywhere in the
  text, several on a line if need be, and runs to the next one or to the end: an
  alternative may span lines, and a line may end with ``|``. The first one found is
  the start symbol.
* ``|`` separates alternatives; empty ones are skipped (so a trailing ``|`` is fine).
  ``#`` outside quotes starts a comment to the end of the line, which also ends the
  alternative (the next line then starts a new one, ``|`` or not).
* In an alternative, ``<name>`` (no white space, ``>`` or ``|`` inside) is a
  nonterminal; everything else is terminal text, verbatim, and the text between two
  nonterminals is one terminal. ``'...'`` and ``"..."`` quote text on one line (to
  write ``|``, ``#``, ``<`` or the other quote; but PonyGE2 finds ``<name> ::=``
  even inside quotes, hence the ``\\x3c``); ``''`` is the empty terminal. The
  alternative is stripped; a line break inside it is a ``\\n`` in the terminal, with
  the spaces around it dropped (not tabs). Each piece of text (a quoted string, a run
  of bare text) is unescaped as Python's ``unicode_escape`` codec does: ``\\n``,
  ``\\t``, ``\\\\``, ``\\'``, ``\\x41``, ``\\u00e9``, ``\\N{...}``, octal; other
  backslashes stay.
* An alternative that starts with ``GE_RANGE:n`` stands for the alternatives
  ``0 | 1 | ... | n-1``.
* Phenotypes join terminals with nothing.

Where PonyGE2 would silently read something odd, or fail with a traceback, this
module stops with a one-line :class:`~fuzzyevo.errors.GrammarError` naming the line:
text before the first production, an unterminated quote (PonyGE2 drops the quote
character), a piece of text ending in a lone backslash or with a malformed escape,
anything after ``GE_RANGE:n`` in its alternative (PonyGE2 ignores it), two ``::=`` in
one word, a production without alternatives. Not supported:
``GE_RANGE:dataset_n_vars``, ``dataset_n_is`` and ``dataset_n_os``, which PonyGE2
takes from its loaded data set; ``GE_RANGE:n`` above :data:`MAX_RANGE`. Non-ASCII
text is kept as it is (PonyGE2's unescaping turns it into Latin-1 mojibake).
"""

from __future__ import annotations

import bisect
import codecs
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from fuzzyevo.errors import GrammarError

#: The largest ``n`` of ``GE_RANGE:n`` (one alternative each, so this bounds memory).
MAX_RANGE = 100_000

# The end of a production's head: '>' then '::=' (white space between allowed).
_HEAD_END = re.compile(r">\s*::=")
_NONSPACE_RUN = re.compile(r"\S*")
_SPACE = re.compile(r"\s")
# An alternative's tokens: a comment, a quoted string (closed on its line), a '|',
# an unclosed quote, or a run of anything else. Comments, '|' and unclosed quotes end
# an alternative.
_ALTERNATIVE_TOKEN = re.compile(r"#[^\n]*|'[^\n]*?'|\"[^\n]*?\"|[|'\"]|[^'\"|#]+")
# The pieces of a (stripped) alternative, tried in this order: a line break with the
# spaces around it, bare text, a quoted string, a nonterminal, a run of '<'.
_PIECE = re.compile(
    r""" \ *(?P<newline>\n+)\ *
       | (?P<bare>[^'"<\n]+)
       | '(?P<single>[^\n]*?)'
       | "(?P<double>[^\n]*?)"
       | <(?P<nonterminal>[^>|\s]+)>
       | (?P<angles><+)
    """,
    re.VERBOSE,
)
_RANGE = re.compile(r"GE_RANGE:(\w*)")
_DATASET_RANGES = ("dataset_n_vars", "dataset_n_is", "dataset_n_os")
_SIMPLE_ESCAPES = {
    "\n": "", "\\": "\\", "'": "'", '"': '"', "a": "\a", "b": "\b",
    "f": "\f", "n": "\n", "r": "\r", "t": "\t", "v": "\v",
}  # fmt: skip
_LONG_ESCAPE = re.compile(
    r"[0-7]{1,3}|x[0-9a-fA-F]{2}|u[0-9a-fA-F]{4}|U[0-9a-fA-F]{8}|N\{[\x20-\x7c\x7e]*\}"
)

#: One alternative: its symbols as (text, is a nonterminal).
Alternative = tuple[tuple[str, bool], ...]


@dataclass
class Reading:
    """What PonyGE2 reads from a grammar text, before any analysis."""

    start: str
    productions: dict[str, list[Alternative]] = field(default_factory=dict)
    lines: dict[str, int] = field(default_factory=dict)
    alternative_lines: dict[str, list[int]] = field(default_factory=dict)


def unescape(text: str) -> str:
    """Backslash escapes decoded as Python's ``unicode_escape`` codec decodes them.

    Raises ValueError for a malformed escape or a lone backslash at the end.
    """
    out, position = [], 0
    while (slash := text.find("\\", position)) >= 0:
        out.append(text[position:slash])
        char = text[slash + 1 : slash + 2]
        position = slash + 2
        if not char:
            raise ValueError("a lone backslash ends a piece of text")
        if char in _SIMPLE_ESCAPES:
            out.append(_SIMPLE_ESCAPES[char])
        elif char in "01234567xuUN":
            long = _LONG_ESCAPE.match(text, slash + 1)
            if not long:
                raise ValueError(f"a malformed escape '\\{char}'")
            out.append(_long_escape(long.group()))
            position = long.end()
        else:
            out.append("\\" + char)  # unknown escapes keep their backslash
    out.append(text[position:])
    return "".join(out)


def _long_escape(escape: str) -> str:
    if escape[0] == "N":  # the codec itself, for the exact names it knows
        try:
            return codecs.decode(f"\\{escape}".encode("ascii"), "unicode_escape")
        except UnicodeDecodeError:
            raise ValueError(f"an unknown character name in '\\{escape}'") from None
    value = int(escape, 8) if escape[0] in "01234567" else int(escape[1:], 16)
    if value > 0x10FFFF or 0xD800 <= value <= 0xDFFF:  # surrogates cannot be printed
        raise ValueError(f"'\\{escape}' is not a Unicode character")
    return chr(value)


class _Lines:
    """Line numbers of offsets in a text."""

    def __init__(self, text: str) -> None:
        self.breaks = [m.start() for m in re.finditer("\n", text)]

    def __call__(self, offset: int) -> int:
        return bisect.bisect_left(self.breaks, offset) + 1


class _Head(NamedTuple):
    opening: int  # the '<'
    closing: int  # after the '>'
    body: int  # after the '::='
    ambiguous: bool  # the word holds another '>::=' after the '<'


def _head_candidates(text: str) -> list[_Head]:
    """Every word that can start a production, in order. PonyGE2 takes the word's
    longest ``<...>`` followed by ``::=``: with two of them the name holds ``::=``."""
    ends = [(m.start(), m.end()) for m in _HEAD_END.finditer(text)]
    backwards = text[::-1]
    candidates: list[_Head] = []
    first = 0
    while first < len(ends):
        # the '>::=' of one word: no white space between them
        last = first
        while last + 1 < len(ends) and not _SPACE.search(text, ends[last][0], ends[last + 1][0]):
            last += 1
        gt = ends[last][0]
        run = _NONSPACE_RUN.match(backwards, len(text) - gt) if gt else None  # \S* always matches
        word = len(run.group()) if run else 0
        opening = text.find("<", gt - word, gt - 1)
        if opening >= 0:
            inside = sum(1 for g, _ in ends[first : last + 1] if g >= opening + 2)
            candidates.append(_Head(opening, gt + 1, ends[last][1], inside > 1))
        first = last + 1
    return candidates


def read(text: str, source: str = "<grammar>") -> Reading:
    """Read a grammar as PonyGE2 does; see the module docstring for the rules."""
    text = text.replace("\r\n", "\n").replace("\r", "\n")  # PonyGE2 reads in text mode
    line = _Lines(text)
    candidates = _head_candidates(text)
    if not candidates:
        raise GrammarError("no productions ('<name> ::= ...')", source)
    _check_preamble(text[: candidates[0].opening], line, source)
    # PonyGE2 skips a candidate that a comment of the production before holds: one
    # with a '#' before it on its line, after that production's start. The text is
    # scanned once, whatever the number of candidates on a line.
    heads = [candidates[0]]
    scanned, comment = candidates[0].body, False
    for candidate in candidates[1:]:
        newline = text.rfind("\n", scanned, candidate.opening)
        if newline >= 0:
            comment = "#" in text[newline + 1 : candidate.opening]
        else:
            comment = comment or "#" in text[scanned : candidate.opening]
        scanned = candidate.opening
        if not comment:
            heads.append(candidate)
            scanned = candidate.body
    reading = Reading(text[heads[0].opening + 1 : heads[0].closing - 1])
    for index, (opening, closing, body_start, ambiguous) in enumerate(heads):
        name = text[opening + 1 : closing - 1]
        number = line(opening)
        if ambiguous:
            raise GrammarError("two '::=' in one word (a name cannot hold '::=')", source, number)
        if name in reading.productions:
            first_line = reading.lines[name]
            raise GrammarError(
                f"<{name}> is defined twice (first on line {first_line})", source, number
            )
        body_end = heads[index + 1].opening if index + 1 < len(heads) else len(text)
        alternatives, numbers = _alternatives(text, body_start, body_end, line, source)
        if not alternatives:
            raise GrammarError(f"<{name}> has no alternatives", source, number)
        reading.productions[name] = alternatives
        reading.lines[name] = number
        reading.alternative_lines[name] = numbers
    return reading


def _check_preamble(preamble: str, line: _Lines, source: str) -> None:
    # PonyGE2 ignores whatever comes before the first production, and finds that one
    # even inside a comment; only blank lines and comments are accepted here.
    offset = 0
    for raw in preamble.split("\n"):
        stripped = raw.strip()
        last = offset + len(raw) == len(preamble)
        if last and stripped.startswith("#"):
            raise GrammarError(
                "a production inside a comment (PonyGE2 would read it)", source, line(offset)
            )
        if stripped and not stripped.startswith("#"):
            raise GrammarError("expected a production '<name> ::= ...'", source, line(offset))
        offset += len(raw) + 1


def _alternatives(
    text: str, start: int, end: int, line: _Lines, source: str
) -> tuple[list[Alternative], list[int]]:
    alternatives: list[Alternative] = []
    numbers: list[int] = []
    pending: list[re.Match[str]] = []

    def flush() -> None:
        if not pending:
            return
        begin, stop = pending[0].start(), pending[-1].end()
        pending.clear()
        body = text[begin:stop].lstrip()
        if not body:
            return  # empty alternatives are skipped
        offset = stop - len(body)
        number = line(offset)
        ranged = _RANGE.match(body)
        if ranged:
            count = _range_size(ranged.group(1), source, number)
            if body[ranged.end() :].strip():
                raise GrammarError(
                    f"text after {ranged.group()} in its alternative", source, number
                )
            alternatives.extend(((str(i), False),) for i in range(count))
            numbers.extend([number] * count)
            return
        alternatives.append(_symbols(body.rstrip(), offset, line, source))
        numbers.append(number)

    for token in _ALTERNATIVE_TOKEN.finditer(text, start, end):
        first = token.group()[0]
        if first in "'\"" and len(token.group()) == 1:
            raise GrammarError("unterminated quoted terminal", source, line(token.start()))
        if first in "#|":
            flush()
        else:
            pending.append(token)
    flush()
    return alternatives, numbers


def _range_size(word: str, source: str, number: int) -> int:
    if word in _DATASET_RANGES:
        raise GrammarError(
            f"GE_RANGE:{word} is not supported: PonyGE2 takes it from its data set "
            "(write the alternatives 0 | 1 | ... out instead)",
            source,
            number,
        )
    try:
        count = int(word)  # as PonyGE2 does, so '1_0' is 10
    except ValueError:
        raise GrammarError(f"GE_RANGE needs a whole number, not {word!r}", source, number) from None
    if count > MAX_RANGE:
        raise GrammarError(f"GE_RANGE:{word} is too large (at most {MAX_RANGE})", source, number)
    return count


def _symbols(body: str, offset: int, line: _Lines, source: str) -> Alternative:
    symbols: list[tuple[str, bool]] = []
    terminal: list[str] | None = None  # the text since the last nonterminal
    position = 0
    for piece in _PIECE.finditer(body):
        if piece.start() != position:  # only a quote that is never closed is skipped
            raise GrammarError("unterminated quoted terminal", source, line(offset + position))
        position = piece.end()
        if piece.lastgroup == "nonterminal":
            if terminal is not None:
                symbols.append(("".join(terminal), False))
                terminal = None
            symbols.append((piece.group("nonterminal"), True))
            continue
        if terminal is None:
            terminal = []
        try:
            terminal.append(unescape(piece.group(piece.lastgroup or "")))
        except ValueError as error:
            raise GrammarError(str(error), source, line(offset + piece.start())) from None
    if position != len(body):
        raise GrammarError("unterminated quoted terminal", source, line(offset + position))
    if terminal is not None:
        symbols.append(("".join(terminal), False))
    return tuple(symbols)


def format_grammar(productions: Mapping[str, Sequence[Alternative]]) -> str:
    """The productions in PonyGE2's notation, one per line, every terminal quoted.

    Reading the text back gives the same productions.
    """
    out = []
    for name, alternatives in productions.items():
        rendered = ["".join(_quote(t, nt) for t, nt in alt) for alt in alternatives]
        out.append(f"<{name}> ::= " + " | ".join(rendered))
    return "\n".join(out) + "\n"


def _quote(text: str, nonterminal: bool) -> str:
    if nonterminal:
        return f"<{text}>"
    # '<' and '>' are escaped because PonyGE2 looks for '<name> ::=' even inside quotes
    escaped = (
        text.replace("\\", "\\\\")
        .replace("'", "\\x27")
        .replace("<", "\\x3c")
        .replace(">", "\\x3e")
        .replace("\n", "\\n")
        .replace("\r", "\\r")
    )
    return f"'{escaped}'"
