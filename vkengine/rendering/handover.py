"""Where a render pass is handed to lavapipe's rasterisers: a pure plan, no GPU.

lavapipe bins a whole render pass before its rasterisers start; a timestamp written inside
the pass makes it hand over what it has binned so far (record.py's module docs have the
measurements). ``plan_pass`` turns one frame's batches into the list of steps the recorder
walks: draws, each ``(batch, first instance, instance count)``, with ``HAND_OVER`` between
them where a timestamp goes. The pass is cut into about ``parts`` pieces of equal triangle
counts, none smaller than ``min_part`` triangles (but the last, which is what is left), and
an instanced draw is split at instance boundaries where a piece ends inside it. The draws
stay in the order given and cover every instance once, so the pictures do not change.
"""

from __future__ import annotations

from collections.abc import Sequence

#: The step between two draws at which a timestamp hands the binned part over.
HAND_OVER = "hand over"
#: Timestamp queries per frame, so at most this many hand-overs.
HAND_OVER_QUERIES = 32
#: No part smaller than this many triangles: a hand-over costs lavapipe a scene of its own.
MIN_PART_TRIANGLES = 2000

Draw = tuple[int, int, int]        # (batch, first instance, instance count)
Step = Draw | str                  # a draw or HAND_OVER


def plan_pass(order: Sequence[int], triangles: Sequence[int], counts: Sequence[int],
              firsts: Sequence[int], parts: int, min_part: int = MIN_PART_TRIANGLES,
              min_total: float = 0.0, most: int = HAND_OVER_QUERIES) -> list[Step]:
    """The steps of one pass (module docs).

    ``order``: the batches in drawing order; per batch ``i``, ``triangles[i]`` of each
    instance, ``counts[i]`` instances from ``firsts[i]`` (a batch of none is left out).
    ``parts`` <= 1, a pass of at most one part's triangles or of fewer than ``min_total``
    triangles (a window's sparse pass) gets no hand-overs: one draw per batch. ``most``:
    hand-overs at most (the frame's timestamp queries); the rest is then drawn whole.
    """
    total = sum(counts[i] * triangles[i] for i in order) if parts > 1 else 0
    part = max(min_part, -(-total // max(parts, 1)))
    if total <= part or total < min_total:   # one piece (also: parts <= 1)
        return [(i, firsts[i], counts[i]) for i in order if counts[i]]
    steps: list[Step] = []
    binned = written = 0   # triangles since the last hand-over; hand-overs so far
    left = total           # triangles not yet drawn
    for i in order:
        count, first = counts[i], firsts[i]
        each, done = triangles[i], 0
        while done < count:
            n = count - done
            if written < most and each:   # up to the end of this part, in whole instances
                n = min(n, max(1, -(-(part - binned) // each)))
            steps.append((i, first + done, n))
            done += n
            binned += n * each
            left -= n * each
            if binned >= part and left > 0 and written < most:
                steps.append(HAND_OVER)
                written += 1
                binned = 0
    return steps


def hand_overs(steps: Sequence[Step]) -> int:
    """How many ``HAND_OVER`` steps ``steps`` has."""
    return sum(1 for s in steps if s == HAND_OVER)


__all__ = ["HAND_OVER", "HAND_OVER_QUERIES", "MIN_PART_TRIANGLES", "Draw", "Step",
           "hand_overs", "plan_pass"]
