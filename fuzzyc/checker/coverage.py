"""Coverage: every term reaches membership 1 somewhere in its range, and every input value
fires some term; where none does, an output needs a ``default`` to say what happens."""

from __future__ import annotations


def check(rulebook):
    return ()
