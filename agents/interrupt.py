"""Ctrl-C during training: stop at a consistent point, and never in the middle of a save."""

from __future__ import annotations

import signal


class StopRequest:
    """The first Ctrl-C asks the loop to stop after the current step; a second one interrupts."""

    def __init__(self):
        self.pending = False
        try:
            self.previous = signal.signal(signal.SIGINT, self._note)
        except ValueError:  # not the main thread
            self.previous = None

    def _note(self, signum, frame):
        if self.pending:
            raise KeyboardInterrupt
        self.pending = True

    def restore(self) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            self.previous = None


class sigint_deferred:
    """Hold SIGINT while a checkpoint is written; deliver it afterwards."""

    def __enter__(self):
        self.pending = False
        try:
            self.previous = signal.signal(signal.SIGINT, self._note)
        except ValueError:  # not the main thread: signals cannot be handled here anyway
            self.previous = None
        return self

    def _note(self, signum, frame):
        self.pending = True

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        if self.pending:
            raise KeyboardInterrupt
        return False
