"""Scratch buffers for the numpy interpreter, reused across chunks and calls.

A fresh ``np.empty`` of a megabyte or more is served by ``mmap`` and handed back to the OS when
freed, so every chunk paid page faults on every buffer: at 2048 rows the faults cost more than
the arithmetic (the paper kernel ran at 0.85M instead of 1.8M evaluations/s). Buffers are keyed
by name and shape, so each of the interpreter's buffers keeps one home per chunk width.
"""

from __future__ import annotations

import numpy as np


class Workspace:
    """``ws(name, *shape)`` -> an uninitialised float array, the same one on every call. One per
    interpreter and thread: ``kit`` keys are the interpreter's own."""

    MAX_ITEMS = 256  # batch widths change from call to call: forget them all past this

    def __init__(self):
        self.items = {}

    def kit(self, key, make):
        """``make(key)``, made once per key: e.g. the buffers of one batch width that a caller
        takes together, for one lookup per call instead of one per buffer."""
        item = self.items.get(key)
        if item is None:
            if len(self.items) >= self.MAX_ITEMS:
                self.items.clear()
            item = self.items[key] = make(key)
        return item

    def __call__(self, name, *shape):
        buf = self.items.get((name, shape))
        return buf if buf is not None else self.kit((name, shape), lambda key: np.empty(shape))
