"""Docstrings and comments say what the code does: none narrates history, freezes a timing or cites an issue.

The rules and what is counted are in the docstring of ``tools/docstring_audit.py``. The files of
``NOT_YET_CLEANED`` are left out until their owners clean them; the list may only shrink (a test fails
when a listed file is clean, so it is taken off).
"""
from __future__ import annotations

import importlib.util
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

NOT_YET_CLEANED: tuple[str, ...] = ()
"""Files (relative to the repository root) with flagged docstrings, comments or strings, not yet cleaned."""


def _audit_module():
    spec = importlib.util.spec_from_file_location("docstring_audit", os.path.join(ROOT, "tools", "docstring_audit.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


audit = _audit_module()


def _listing(result):
    return "\n".join(f"{hit.path}:{hit.line} [{hit.rule}] {hit.text!r}"
                     for flagged in result.values() for item in flagged["prose"] + flagged["strings"] for hit in item)


def test_no_docstring_or_comment_narrates_history_outside_the_listed_files():
    result = audit.audit(ROOT, frozenset(NOT_YET_CLEANED))
    prose, strings = audit.counts(result)
    assert (prose, strings) == (0, 0), "flagged (fix the text, or see tools/docstring_audit.py):\n" + _listing(result)


@pytest.mark.parametrize("path", NOT_YET_CLEANED)
def test_listed_files_exist_and_still_need_cleaning(path):
    assert os.path.isfile(os.path.join(ROOT, path)), f"{path} is gone: take it off NOT_YET_CLEANED"
    with open(os.path.join(ROOT, path), encoding="utf-8") as handle:
        flagged = audit.hits_in(path, handle.read())
    assert flagged["prose"] or flagged["strings"], f"{path} is clean: take it off NOT_YET_CLEANED"


@pytest.mark.parametrize("text, rule", [
    ("Fixed in issue| 12.", "issue"),
    ("see #|4", "hashref"),
    ("Same as| before.", "asbefore"),
    ("faster since| commit abc1234", "commit"),
    ("It previous|ly clipped.", "adverb"),
    ("The solver no| longer halves.", "adverb"),
    ("it used| to clip", "usedto"),
    ("The limiter n|ow locates it.", "nowword"),
    ("(measured| then: 3 %)", "measuredthen"),
    ("in an earlier| probe", "earlierthing"),
    ("the tolerance was 1e-6 be|fore", "wasbefore"),
    ("tol 1e-9 (|was 1e-6)", "parenwas"),
    ("a step took| 3.2 s", "timing"),
    ("0.15 ms| a step", "timing"),
    ("about 15x| faster", "timing"),
    ("written in this| session", "session"),
])
def test_each_rule_flags_its_example(text, rule):
    """Each rule flags its example; the examples are split by "|" (removed here) so this file stays clean."""
    source = f'"""{text.replace("|", "")}"""\n'
    flagged = audit.hits_in("example.py", source)["prose"]
    assert rule in {hit.rule for item in flagged for hit in item}


@pytest.mark.parametrize("text", [
    "Heat-transfer coefficient [W/(m2 K)] for 0.1 <= Re <= 1e4 (Wakao & Kaguei 1982).",
    "The factor used to scale the drag.",
    "Known issues of the closure: none in its range.",
    "Step size dt = 5 ms.",
    "The DEM takes 1 ms steps; run 100 s, then restart.",
])
def test_plain_descriptions_are_not_flagged(text):
    assert not audit.hits_in("example.py", f'"""{text}"""\n')["prose"]


def test_every_rule_is_stated_in_the_audit_docstring():
    stated = {line.split()[0] for line in audit.__doc__.splitlines() if line[:1].isalpha()}
    assert set(audit.RULES) <= stated


def test_comments_and_user_strings_are_scanned():
    source = 'x = 1  # see issue| 3\nlabel = "target of issue| 4"\ncolour = "#222"\n'.replace("|", "")
    flagged = audit.hits_in("example.py", source)
    assert len(flagged["prose"]) == 1 and len(flagged["strings"]) == 1
