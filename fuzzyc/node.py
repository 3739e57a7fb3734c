"""The base of every rulebook model node: frozen, strict, and carrying its source span.

The span says where a node came from (file, line, column) so a diagnostic can point at it.
It is not part of the node's value: two rulebooks that say the same thing, one read from YAML
and one from ``.fz``, compare equal and dump to the same data.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field


class Span(BaseModel):
    """A 1-based position in a source file (``end_*`` inclusive line, exclusive column)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    path: str | None = None
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.path or '<string>'}:{self.line}:{self.column}"


class Node(BaseModel):
    """A model node. ``span`` is excluded from equality, hashing, repr and dumps."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    span: Span | None = Field(default=None, exclude=True, repr=False)

    def _value(self) -> tuple[Any, ...]:
        # spans (``span`` and any other field excluded from dumps) are not part of the value
        return tuple(getattr(self, name) for name, f in type(self).model_fields.items() if not f.exclude)

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        return self._value() == other._value()  # type: ignore[union-attr]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._value()))
