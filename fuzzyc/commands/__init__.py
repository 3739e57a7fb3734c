"""One module per ``fuzzyc`` subcommand (see ``fuzzyc.cli``), and what several of them share."""

from __future__ import annotations

import sys


def read_rulebook(path: str, source_format: str | None, refused: str):
    """(checked rulebook, its text, its format) for ``path``; on any error print every
    diagnostic and ``path: <refused>: fix the errors first`` to stderr and return None for the
    rulebook (the text too, when the file could not be read)."""
    from fuzzyc.diagnostics import RulebookError
    from fuzzyc.loader import format_of, loads, read_text

    text, problems = read_text(path)
    if text is None:
        print(RulebookError(problems), file=sys.stderr)
        return None, None, None
    fmt = format_of(path, source_format)
    try:
        return loads(text, fmt, path), text, fmt
    except RulebookError as err:
        print(err, file=sys.stderr)
        print(f"{path}: {refused}: fix the errors first", file=sys.stderr)
        return None, text, fmt
