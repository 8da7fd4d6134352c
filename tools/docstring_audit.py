r"""Count docstrings and comments that narrate history, freeze timings or cite issues.

Scanned: every ``*.py`` file under the repository root, skipping hidden folders, ``__pycache__``,
``build``, ``dist`` and ``*.egg-info``. In each file the *items* are its docstrings (module, class and
function docstrings, found with :mod:`ast`) and its comments (each ``#`` comment token, found with
:mod:`tokenize`). Other string literals (messages, labels, f-string parts) are scanned separately and
only for the rules marked S: an issue number shown to a user goes stale like one in a docstring.

Counted: an item is *flagged* when its text matches, case-insensitively, any of these regular
expressions (the rule name is what ``--lines`` prints):

==============  ======================================================================================
rule            regular expression
==============  ======================================================================================
issue (S)       ``\bissues?\s*(?:#|no\.?\s*)?\d+(?:\s*(?:,|and|or|-)\s*\d+)*``
hashref         ``(?<![\w&/])#\d+\b`` (a hash sign and digits)
asbefore        ``\bas\s+before\b``
commit          ``\bsince\s+(?:the\s+)?commit\b`` or ``\bcommit\s+[0-9a-f]{7,40}\b``
adverb          ``\bpreviously\b``, ``\bformerly\b``, ``\bno\s+longer\b``, ``\bany\s?more\b``
usedto          ``\bused\s+to\s+be\b``, or ``\b(?:it|this|that|they|we|which)\s+used\s+to\b``
nowword         ``\bnow\b`` (in prose this word nearly always tells of a change)
measuredthen    ``\bmeasured\s+(?:then|earlier|before|at\s+the\s+time|on\s+this)\b``
earlierthing    ``\b(?:an?\s+|the\s+)?earlier\s+(?:probe|version|code|run|commit|measurement)s?\b``
                or ``\bthe\s+old\s+(?:solver|code|version|scale|implementation|checkpoints?)\b``
wasbefore       ``\bwas\b[^.;:]{0,80}?\bbefore\b`` (one sentence)
parenwas        ``\(\s*was\b``
timing          ``\b(?:took|(?:ran|runs|run)\s+in)\s+(?:about\s+|~\s*)?\d[\d.,]*\s*``
                ``(?:s|ms|us|µs|min|minutes?|seconds?|h)\b``;
                ``\d[\d.,]*\s*(?:s|ms|us|µs|min)\s+(?:a|per|/)\s*(?:step|call|run|case|particle``
                ``|cell|iteration)\b``; ``\d[\d.,]*\s*(?:ms|µs|us|s)?\s+(?:against|vs\.?|versus)\s+``
                ``\d[\d.,]*\s*(?:ms|µs|us)\b``; ``\d[\d.,]*\s*[x×]\s+(?:faster|slower|quicker)\b``;
                ``\bspeed-?up\s+of\b``; ``\bon\s+(?:the|a|this)\s+(?:development|shared|busy|``
                ``\d+-core)\s+machine\b``
session (S)     ``\bthis\s+session\b``
==============  ======================================================================================

The count is the number of flagged items: a docstring with three hits counts once, each comment
token once, each string literal once. ``--lines`` lists every hit with its file, line and rule.

Usage::

    python tools/docstring_audit.py                  # per-file counts and the totals
    python tools/docstring_audit.py --lines          # every hit
    python tools/docstring_audit.py --exclude-listed # without tests/test_docstrings.py's list

The exit status is 0; ``tests/test_docstrings.py`` is what fails.
"""
from __future__ import annotations

import argparse
import ast
import io
import os
import re
import sys
import tokenize
from typing import Iterator, NamedTuple

SKIP_DIRS = {"__pycache__", "build", "dist"}

RULES: dict[str, re.Pattern] = {
    name: re.compile(pattern, re.IGNORECASE)
    for name, pattern in {
        "issue": r"\bissues?\s*(?:#|no\.?\s*)?\d+(?:\s*(?:,|and|or|-)\s*\d+)*",
        "hashref": r"(?<![\w&/])#\d+\b",
        "asbefore": r"\bas\s+before\b",
        "commit": r"\bsince\s+(?:the\s+)?commit\b|\bcommit\s+[0-9a-f]{7,40}\b",
        "adverb": r"\bpreviously\b|\bformerly\b|\bno\s+longer\b|\bany\s?more\b",
        "usedto": r"\bused\s+to\s+be\b|\b(?:it|this|that|they|we|which)\s+used\s+to\b",
        "nowword": r"\bnow\b",
        "measuredthen": r"\bmeasured\s+(?:then|earlier|before|at\s+the\s+time|on\s+this)\b",
        "earlierthing": (r"\b(?:an?\s+|the\s+)?earlier\s+(?:probe|version|code|run|commit|measurement)s?\b"
                         r"|\bthe\s+old\s+(?:solver|code|version|scale|implementation|checkpoints?)\b"),
        "wasbefore": r"\bwas\b[^.;:]{0,80}?\bbefore\b",
        "parenwas": r"\(\s*was\b",
        "timing": (r"\b(?:took|(?:ran|runs|run)\s+in)\s+(?:about\s+|~\s*)?\d[\d.,]*\s*"
                   r"(?:s|ms|us|µs|min|minutes?|seconds?|h)\b"
                   r"|\d[\d.,]*\s*(?:s|ms|us|µs|min)\s+(?:a|per|/)\s*"
                   r"(?:step|call|run|case|particle|cell|iteration)\b"
                   r"|\d[\d.,]*\s*(?:ms|µs|us|s)?\s+(?:against|vs\.?|versus)\s+\d[\d.,]*\s*(?:ms|µs|us)\b"
                   r"|\d[\d.,]*\s*[x×]\s+(?:faster|slower|quicker)\b|\bspeed-?up\s+of\b"
                   r"|\bon\s+(?:the|a|this)\s+(?:development|shared|busy|\d+-core)\s+machine\b"),
        "session": r"\bthis\s+session\b",
    }.items()
}

STRING_RULES = ("issue", "session")
"""Rules applied to string literals that are not docstrings."""


class Hit(NamedTuple):
    """One rule matched in one item: file (relative to the root), line of the match, rule, text."""
    path: str
    line: int
    rule: str
    text: str


class Item(NamedTuple):
    """A docstring or a comment: its kind, first line and text."""
    kind: str
    line: int
    text: str


def python_files(root: str) -> Iterator[str]:
    """Yield the ``*.py`` files under ``root`` (relative, ``/``-separated, sorted)."""
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d not in SKIP_DIRS
                         and not d.endswith(".egg-info"))
        for name in sorted(files):
            if name.endswith(".py"):
                yield os.path.relpath(os.path.join(folder, name), root).replace(os.sep, "/")


def items(source: str) -> list[Item]:
    """Docstrings and other string literals (via :mod:`ast`), ``#`` comments (via :mod:`tokenize`)."""
    found: list[Item] = []
    docstrings = set()
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                docstrings.add(id(body[0].value))
                found.append(Item("docstring", body[0].lineno, body[0].value.value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            found.append(Item("string", node.lineno, node.value))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            found.append(Item("comment", tok.start[0], tok.string.lstrip("#")))
    return found


def hits_in(path: str, source: str) -> dict[str, list[list[Hit]]]:
    """Hits of ``source`` per flagged item, grouped ``{"prose": ..., "strings": ...}``.

    "prose" holds docstrings and comments (every rule), "strings" the other string literals
    (the rules of :data:`STRING_RULES`).
    """
    flagged: dict[str, list[list[Hit]]] = {"prose": [], "strings": []}
    for item in items(source):
        rules = STRING_RULES if item.kind == "string" else RULES
        item_hits = []
        for rule in rules:
            for match in RULES[rule].finditer(item.text):
                line = item.line + item.text.count("\n", 0, match.start())
                item_hits.append(Hit(path, line, rule, match.group(0)))
        if item_hits:
            flagged["strings" if item.kind == "string" else "prose"].append(item_hits)
    return flagged


def audit(root: str, exclude: frozenset[str] = frozenset()) -> dict[str, dict[str, list[list[Hit]]]]:
    """:func:`hits_in` for each file under ``root`` but those in ``exclude``; clean files omitted."""
    result = {}
    for path in python_files(root):
        if path in exclude:
            continue
        with open(os.path.join(root, path), encoding="utf-8") as handle:
            flagged = hits_in(path, handle.read())
        if flagged["prose"] or flagged["strings"]:
            result[path] = flagged
    return result


def counts(result: dict[str, dict[str, list[list[Hit]]]]) -> tuple[int, int]:
    """Total flagged (docstrings and comments, other string literals) of an :func:`audit` result."""
    return (sum(len(f["prose"]) for f in result.values()), sum(len(f["strings"]) for f in result.values()))


def main(argv: list[str] | None = None) -> int:
    """Print per-file counts of flagged items and their total (``--lines``: every hit)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--lines", action="store_true", help="list every hit")
    parser.add_argument("--exclude-listed", action="store_true",
                        help="leave out the files listed in tests/test_docstrings.py")
    args = parser.parse_args(argv)
    exclude: frozenset[str] = frozenset()
    if args.exclude_listed:
        sys.path.insert(0, os.path.join(args.root, "tests"))
        from test_docstrings import NOT_YET_CLEANED
        exclude = frozenset(NOT_YET_CLEANED)
    result = audit(args.root, exclude)
    print("prose strings  file")
    for path, flagged in result.items():
        print(f"{len(flagged['prose']):5d} {len(flagged['strings']):7d}  {path}")
        if args.lines:
            for item_hits in flagged["prose"] + flagged["strings"]:
                for hit in item_hits:
                    print(f"        {hit.path}:{hit.line}  [{hit.rule}]  {hit.text!r}")
    prose, strings = counts(result)
    print(f"{prose:5d} {strings:7d}  flagged in {len(result)} files "
          f"(prose: docstrings and comments; strings: other string literals)")
    return 0

if __name__ == "__main__":
    sys.exit(main())
