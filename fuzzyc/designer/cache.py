"""Parsed, checked and compiled rulebooks, kept by the hash of their text.

The page sends its whole text with every request (a few KB), so the server holds no editing
state; a slider drag then costs one dictionary look-up and one kernel call, not a compile.
"""

from __future__ import annotations

import functools
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

from fuzzyc.designer.api import DEFUZZ_MODES, RequestError, digest, expectations_json, read


@dataclass
class Entry:
    rulebook: object | None
    diagnostics: list
    kernels: dict = field(default_factory=dict)

    @functools.cached_property
    def rules(self) -> list:
        """``expanded_rules()``, built once per text (a table's rules are rebuilt on every call)."""
        return self.rulebook.expanded_rules()

    def kernel(self, defuzz: str = "matlab"):
        """The text's kernel in ``defuzz`` mode, compiled once per text and mode."""
        found = self.kernels.get(defuzz)
        if found is None:
            found = self.kernels[defuzz] = _compile(self.rulebook, defuzz)
        return found

    @functools.cached_property
    def expectations(self) -> list:
        """``api.expectations_json``, evaluated once per text on the text's matlab-mode kernel (the
        one ``fuzzyc validate`` checks them with): each monotonicity or bounds claim is a dense grid
        (about 0.1 s for the paper rulebook), and typing a character and deleting it again returns
        to a text already checked."""
        return expectations_json(self.rulebook, self.kernel())

    @property
    def ok(self) -> bool:
        return self.rulebook is not None and not any(d.severity == "error" for d in self.diagnostics)


class RulebookCache:
    def __init__(self, format: str, path: str | None, capacity: int = 8):
        self.format = format
        self.path = path
        self.capacity = capacity
        self._entries: OrderedDict[str, Entry] = OrderedDict()
        self._lock = threading.Lock()

    def entry(self, text: str) -> Entry:
        key = digest(text)
        with self._lock:
            found = self._entries.get(key)
            if found is not None:
                self._entries.move_to_end(key)
                return found
        rulebook, diagnostics = read(text, self.format, self.path)
        found = Entry(rulebook, diagnostics)
        with self._lock:
            self._entries[key] = found
            while len(self._entries) > self.capacity:
                self._entries.popitem(last=False)
        return found

    def compiled(self, text: str, defuzz: str = "matlab"):
        """(rulebook, kernel) for text without errors; a RequestError while it has some."""
        found = self.checked(text)
        return found.rulebook, found.kernel(defuzz)

    def checked(self, text: str) -> Entry:
        """The entry for a text without errors; a RequestError while it has some."""
        found = self.entry(text)
        if not found.ok:
            raise RequestError("the rulebook has errors; fix them to see its numbers")
        return found


def _compile(rulebook, defuzz: str):
    import fuzzyc

    if defuzz not in DEFUZZ_MODES:
        raise RequestError(f"defuzz must be one of: {', '.join(DEFUZZ_MODES)}")
    return fuzzyc.compile(rulebook, defuzz=defuzz)
