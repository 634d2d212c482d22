"""BNF grammars: the paper's notation and PonyGE2's ``.bnf`` notation.

Paper notation::

    <rule> ::= <antecedent> <consequent> <rule>
             | <antecedent> <consequent>
    <e>    ::= <e> "+" <e> | "x"        # quoted terminals

* A production is ``<name> ::= alternatives``; ``⟨name⟩`` works too. Alternatives
  are separated by ``|``, on one line or on following lines that start with ``|``
  (any line without ``::=`` continues the production above it).
* A symbol is a nonterminal ``<name>``, a quoted terminal (``"..."`` or ``'...'``,
  taken verbatim; ``""`` is the empty string) or bare text: the words between
  symbols, joined by single spaces, form one terminal (``VERY ( <a> )`` has the
  terminals ``VERY (`` and ``)``).
* ``#`` outside quotes starts a comment. The first production's left side is the
  start symbol.
* Phenotypes join terminals with a single space when the grammar has no quoted
  terminal (the paper's form) and with nothing otherwise.

PonyGE2's notation (multi-line alternatives, a trailing ``|``, verbatim text with
escapes, ``GE_RANGE:n``) is read as PonyGE2 reads it: see
:mod:`fuzzyevo.ge.ponyge2`. ``notation="auto"`` (the default) picks it when the
source name ends in ``.pybnf`` or the text has what the paper's notation has not: a
symbol written against another with no space between (``<e>+<e>``, ``'x'<a>``), a
line ending in ``|`` that the next line continues, or ``GE_RANGE:``. Otherwise (and
always when a ``⟨name⟩`` appears) it is the paper's notation.

Errors (:class:`~fuzzyevo.errors.GrammarError`, with the line): undefined,
duplicate, unreachable (paper notation only: PonyGE2 allows them) and
non-terminating nonterminals, empty alternatives (paper notation only: PonyGE2 skips
them).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from fuzzyevo.errors import FuzzyevoError, GrammarError
from fuzzyevo.ge import ponyge2

#: How a grammar text is read: see the module docstring.
Notation = Literal["auto", "paper", "ponyge2"]

_NONTERMINAL = re.compile(r"<([^<>\s|\"']+)>|⟨([^⟨⟩\s|\"']+)⟩")
_UNICODE_NONTERMINAL = re.compile(r"⟨[^⟨⟩\s|\"']+⟩")
_DEFINITION = re.compile(r"^\s*(?:<([^<>\s]+)>|⟨([^⟨⟩\s]+)⟩)\s*::=(.*)$")


@dataclass(frozen=True)
class Symbol:
    text: str
    nonterminal: bool


@dataclass(frozen=True)
class Grammar:
    """A context-free grammar with the analysis the mapper needs.

    Attributes:
        start: the start symbol's name (without brackets).
        productions: for each nonterminal, its alternatives (tuples of symbols).
        separator: joins terminals into the phenotype text.
        recursive: per nonterminal, per alternative: True when the alternative can
            derive its own left side again.
        min_depth: per nonterminal, the least derivation-tree height that ends in
            terminals only.
        terminating: per nonterminal, the alternatives allowed once a mapping limit
            is reached: the non-recursive ones, or, if there are none, those of least
            depth. Either choice strictly shortens what is left, so it ends.
        notation: "paper" or "ponyge2", how the text was read.
    """

    start: str
    productions: dict[str, tuple[tuple[Symbol, ...], ...]]
    separator: str = " "
    lines: dict[str, int] = field(default_factory=dict, compare=False)
    recursive: dict[str, tuple[bool, ...]] = field(default_factory=dict, compare=False)
    min_depth: dict[str, int] = field(default_factory=dict, compare=False)
    terminating: dict[str, tuple[int, ...]] = field(default_factory=dict, compare=False)
    notation: str = field(default="paper", compare=False)

    def format(self) -> str:
        """The grammar in its notation (quoted terminals where needed); parsing the
        text again gives the same productions."""
        if self.notation == "ponyge2":
            return ponyge2.format_grammar(
                {
                    name: tuple(tuple((s.text, s.nonterminal) for s in alt) for alt in alts)
                    for name, alts in self.productions.items()
                }
            )
        out = []
        for name, alternatives in self.productions.items():
            rendered = [" ".join(_render(s, self.separator) for s in alt) for alt in alternatives]
            pad = " " * (len(name) + 3)
            out.append(f"<{name}> ::= " + f"\n{pad}| ".join(rendered))
        return "\n\n".join(out) + "\n"


def _render(symbol: Symbol, separator: str) -> str:
    if symbol.nonterminal:
        return f"<{symbol.text}>"
    if separator == " " and symbol.text and not re.search(r"[<>|\"'#⟨⟩]", symbol.text):
        return symbol.text
    quote = "'" if '"' in symbol.text else '"'
    return f"{quote}{symbol.text}{quote}"


def _strip_comment(line: str) -> str:
    quote = None
    for i, char in enumerate(line):
        if quote:
            if char == quote:
                quote = None
        elif char in "\"'":
            quote = char
        elif char == "#":
            return line[:i]
    return line


def _split_alternatives(text: str, source: str, line: int) -> list[str]:
    parts, current, quote = [], [], None
    for char in text:
        if quote:
            current.append(char)
            if char == quote:
                quote = None
        elif char in "\"'":
            quote = char
            current.append(char)
        elif char == "|":
            parts.append("".join(current))
            current = []
        else:
            current.append(char)
    if quote:
        raise GrammarError("unterminated quoted terminal", source, line)
    parts.append("".join(current))
    return parts


def _symbols(text: str, source: str, line: int) -> tuple[tuple[Symbol, ...], bool]:
    """Symbols of one alternative, and whether it used quotes."""
    symbols: list[Symbol] = []
    bare: list[str] = []
    quoted = False
    position = 0

    def flush() -> None:
        if bare:
            symbols.append(Symbol(" ".join(bare), False))
            bare.clear()

    while position < len(text):
        char = text[position]
        if char.isspace():
            position += 1
            continue
        match = _NONTERMINAL.match(text, position)
        if match:
            flush()
            symbols.append(Symbol(match.group(1) or match.group(2), True))
            position = match.end()
            continue
        if char in "\"'":
            end = text.find(char, position + 1)
            if end < 0:
                raise GrammarError("unterminated quoted terminal", source, line)
            flush()
            symbols.append(Symbol(text[position + 1 : end], False))
            quoted = True
            position = end + 1
            continue
        end = position
        while end < len(text) and not text[end].isspace() and text[end] not in "\"'":
            if _NONTERMINAL.match(text, end):
                break
            end += 1
        bare.append(text[position:end])
        position = end
    flush()
    return tuple(symbols), quoted


def parse_grammar(text: str, source: str = "<grammar>", notation: Notation = "auto") -> Grammar:
    """Parse and check a grammar; see the module docstring for the notations."""
    if "\x00" in text:
        raise GrammarError("binary data, not a grammar", source)
    if notation == "auto":
        notation = "ponyge2" if uses_ponyge2_notation(text, source) else "paper"
    if notation == "paper":
        return _parse_paper(text, source)
    if notation != "ponyge2":
        raise GrammarError(f"unknown notation {notation!r} (auto, paper or ponyge2)", source)
    reading = ponyge2.read(text, source)
    productions = {
        name: tuple(tuple(Symbol(t, nt) for t, nt in alt) for alt in alternatives)
        for name, alternatives in reading.productions.items()
    }
    _check_defined(productions, reading.alternative_lines, source)
    return _analysed(reading.start, productions, "", reading.lines, source, "ponyge2")


def uses_ponyge2_notation(text: str, source: str = "<grammar>") -> bool:
    """Whether ``notation="auto"`` reads ``text`` as PonyGE2's notation.

    Yes for a ``.pybnf`` source, or for text with what only PonyGE2's notation has: a
    nonterminal or quoted terminal written against another symbol (``<e>+<e>``,
    ``'x'<a>``), ``GE_RANGE:``, or a line ending in ``|`` that the next line
    continues. No whenever a ``⟨name⟩`` appears (PonyGE2 has no such symbol).
    """
    if source.endswith(".pybnf"):
        return True
    if _UNICODE_NONTERMINAL.search(text):
        return False
    lines = [(_strip_comment(raw) if "#" in raw else raw).strip() for raw in text.splitlines()]
    lines = [line for line in lines if line]
    for number, line in enumerate(lines):
        if "GE_RANGE:" in line:
            return True
        match = _DEFINITION.match(line)
        body = match.group(3) if match else line
        if _glued(body):
            return True
        continued = number + 1 < len(lines) and not _DEFINITION.match(lines[number + 1])
        if body.endswith("|") and continued:
            return True
    return False


# a nonterminal or a quoted string, or a quote never closed (which ends the search)
_SPANS = re.compile(r"<[^<>\s|\"']+>|\"[^\"]*\"|'[^']*'|[\"']")


def _glued(body: str) -> bool:
    """A nonterminal or quoted terminal touches another symbol (not white space or '|')."""
    for span in _SPANS.finditer(body):
        if len(span.group()) == 1:
            return False
        before = body[span.start() - 1] if span.start() else " "
        after = body[span.end()] if span.end() < len(body) else " "
        if not (before.isspace() or before == "|") or not (after.isspace() or after == "|"):
            return True
    return False


def _check_defined(
    productions: dict[str, tuple[tuple[Symbol, ...], ...]],
    alternative_lines: dict[str, list[int]],
    source: str,
    names: tuple[str, ...] | None = None,
) -> None:
    """Every nonterminal used (in the alternatives of ``names``, or all) is defined."""
    for name in productions if names is None else names:
        alternatives = productions[name]
        for alternative, number in zip(alternatives, alternative_lines[name], strict=True):
            for symbol in alternative:
                if symbol.nonterminal and symbol.text not in productions:
                    raise GrammarError(f"<{symbol.text}> is used but never defined", source, number)


def _parse_paper(text: str, source: str) -> Grammar:
    productions: dict[str, list[tuple[Symbol, ...]]] = {}
    lines: dict[str, int] = {}
    alternative_lines: dict[str, list[int]] = {}
    current: str | None = None
    any_quoted = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw)
        if not line.strip():
            continue
        match = _DEFINITION.match(line)
        if match:
            current = match.group(1) or match.group(2)
            if current in productions:
                raise GrammarError(
                    f"<{current}> is defined twice (first on line {lines[current]})", source, number
                )
            productions[current] = []
            alternative_lines[current] = []
            lines[current] = number
            body = match.group(3)
            if not body.strip():
                continue  # the alternatives follow on the next lines
        else:
            if current is None:
                raise GrammarError("expected a production '<name> ::= ...'", source, number)
            body = line.strip()
            if not body.startswith("|"):
                raise GrammarError(
                    "a continuation line must start with '|' (or read the grammar with "
                    "notation='ponyge2', whose alternatives may span lines)",
                    source,
                    number,
                )
            body = body[1:]
        for piece in _split_alternatives(body, source, number):
            if not piece.strip():
                raise GrammarError(f"empty alternative in <{current}>", source, number)
            symbols, quoted = _symbols(piece, source, number)
            any_quoted = any_quoted or quoted
            productions[current].append(symbols)
            alternative_lines[current].append(number)
    if not productions:
        raise GrammarError("no productions", source)
    frozen = {k: tuple(v) for k, v in productions.items()}
    for name, alternatives in frozen.items():
        if not alternatives:
            raise GrammarError(f"<{name}> has no alternatives", source, lines[name])
        _check_defined(frozen, alternative_lines, source, (name,))
    start = next(iter(productions))
    return _analysed(start, frozen, "" if any_quoted else " ", lines, source, "paper")


def _analysed(
    start: str,
    productions: dict[str, tuple[tuple[Symbol, ...], ...]],
    separator: str,
    lines: dict[str, int],
    source: str,
    notation: str,
) -> Grammar:
    # reachability from the start, and from every nonterminal (for recursion)
    edges = {
        n: {s.text for alt in alts for s in alt if s.nonterminal} for n, alts in productions.items()
    }

    def reach(origin: str) -> set[str]:
        seen: set[str] = set()
        todo = list(edges[origin])
        while todo:
            n = todo.pop()
            if n not in seen:
                seen.add(n)
                todo.extend(edges[n])
        return seen

    reachable = reach(start) | {start}
    for name in productions:
        if name not in reachable and notation == "paper":  # PonyGE2 ignores them
            raise GrammarError(
                f"<{name}> cannot be reached from the start symbol <{start}>",
                source,
                lines.get(name),
            )
    # least derivation height, by fixed point
    inf = 1 << 60
    depth = dict.fromkeys(productions, inf)
    changed = True
    while changed:
        changed = False
        for name, alternatives in productions.items():
            for alternative in alternatives:
                d = 1 + max((depth[s.text] for s in alternative if s.nonterminal), default=0)
                if d < depth[name]:
                    depth[name] = d
                    changed = True
    for name, d in depth.items():
        if d >= inf:
            raise GrammarError(
                f"<{name}> can never derive terminals only (it cannot terminate)",
                source,
                lines.get(name),
            )
    reaches = {n: reach(n) for n in productions}
    recursive: dict[str, tuple[bool, ...]] = {}
    terminating: dict[str, tuple[int, ...]] = {}
    for name, alternatives in productions.items():
        flags = tuple(
            any(s.nonterminal and (s.text == name or name in reaches[s.text]) for s in alt)
            for alt in alternatives
        )
        recursive[name] = flags
        allowed = tuple(i for i, f in enumerate(flags) if not f)
        if not allowed:
            heights = [
                1 + max((depth[s.text] for s in alt if s.nonterminal), default=0)
                for alt in alternatives
            ]
            allowed = tuple(i for i, h in enumerate(heights) if h == depth[name])
        terminating[name] = allowed
    return Grammar(start, productions, separator, lines, recursive, depth, terminating, notation)


def load_grammar(path: str | Path, notation: Notation = "auto") -> Grammar:
    """Read and parse a grammar file; errors name the file."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise FuzzyevoError(f"{path}: is a directory, not a grammar file") from None
    except OSError as error:
        raise FuzzyevoError(f"{path}: cannot read ({error.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise GrammarError("not UTF-8 text", str(path), line) from None
    return parse_grammar(text, str(path), notation)
