"""Scratch buffers for the numpy interpreter, reused across chunks and calls.

A fresh ``np.empty`` of a megabyte or more is served by ``mmap`` and handed back to the OS when
freed, so every chunk paid page faults on every buffer: at 2048 rows the faults cost more than
the arithmetic (the paper kernel ran at 0.85M instead of 1.8M evaluations/s). Buffers are keyed
by name and shape, so each of the interpreter's buffers keeps one home per chunk width.
"""

from __future__ import annotations

import numpy as np


class Workspace:
    """``ws(name, *shape)`` -> an uninitialised float array, the same one on every call."""

    MAX_BUFFERS = 256  # batch widths change from call to call: forget them all past this

    def __init__(self):
        self.buffers = {}
        self.kits = {}

    def kit(self, owner, width, make):
        """``make(width)``, made once per owner and width: buffers a caller takes together, for
        one lookup per call instead of one per buffer."""
        kit = self.kits.get((id(owner), width))
        if kit is None:
            if len(self.kits) >= self.MAX_BUFFERS:
                self.kits.clear()
            kit = self.kits[(id(owner), width)] = make(width)
        return kit

    def __call__(self, name, *shape):
        key = (name, shape)
        buf = self.buffers.get(key)
        if buf is None:
            if len(self.buffers) >= self.MAX_BUFFERS:
                self.buffers.clear()
            buf = self.buffers[key] = np.empty(shape)
        return buf
