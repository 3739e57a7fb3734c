"""Inclusion-exclusion over an output's units, for the closed forms of the centroid.

``max_u v_u(y)`` is ``sum over nonempty subsets S of sign(S) * min_{u in S} v_u(y)``, and only the
subsets whose members overlap (are nonzero together somewhere) contribute. Exact mode's closed
form (``exact_closed_form.min_max_bands``) enumerates those subsets here.
"""

from __future__ import annotations

MAX_SUBSETS = 64
"""Past this many overlapping subsets a closed form is not worth it (it grows as 2^overlap)."""


def sign(subset) -> float:
    return 1.0 if len(subset) % 2 else -1.0


def overlapping_subsets(n: int, overlap):
    """``[(subset, overlap(subset)), ...]`` over subsets of ``range(n)`` where ``overlap`` is not
    None, grown one member at a time (a subset overlaps only where each of its parts does), by
    size, then in order of their parents; None past ``MAX_SUBSETS``."""
    level = [((u,), v) for u in range(n) if (v := overlap((u,))) is not None]
    found = list(level)
    while level:
        grown = []
        for units, _ in level:
            for extra in range(units[-1] + 1, n):
                key = units + (extra,)
                v = overlap(key)
                if v is not None:
                    grown.append((key, v))
        found.extend(grown)
        if len(found) > MAX_SUBSETS:
            return None
        level = grown
    return found
