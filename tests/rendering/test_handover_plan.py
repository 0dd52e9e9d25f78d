"""The hand-over plan (vkengine/rendering/handover.py) on plain numbers alone: no GPU.

tests/rendering/test_hand_over.py checks on the device that the plan draws the same pictures; here
the plan itself: equal parts, no part under the minimum, instanced draws split at instance
boundaries, small passes whole, and every instance drawn once, in the order given.
"""

from __future__ import annotations

import itertools
import random

import pytest

from vkengine.rendering.handover import (
    HAND_OVER,
    HAND_OVER_QUERIES,
    MIN_PART_TRIANGLES,
    hand_overs,
    plan_pass,
)

pytestmark = pytest.mark.cpu


def parts_of(steps: list, triangles: list[int]) -> list[int]:
    """The triangles of each part: the draws between two hand-overs."""
    parts = [0]
    for step in steps:
        if step == HAND_OVER:
            parts.append(0)
        else:
            batch, _first, count = step
            parts[-1] += count * triangles[batch]
    return parts


def drawn(steps: list) -> list[tuple[int, int, int]]:
    return [s for s in steps if s != HAND_OVER]


def covers_each_instance_once(steps: list, order: list[int], counts: list[int],
                              firsts: list[int]) -> None:
    """The draws are the batches of ``order`` (none left out but empty ones), each split
    into consecutive runs of whole instances that cover it exactly."""
    runs: dict[int, list[tuple[int, int]]] = {}
    seen: list[int] = []
    for batch, first, count in drawn(steps):
        assert isinstance(count, int) and count >= 1
        if not seen or seen[-1] != batch:
            seen.append(batch)
        runs.setdefault(batch, []).append((first, count))
    assert seen == [i for i in order if counts[i]]   # in order, each batch in one stretch
    for batch, pieces in runs.items():
        at = firsts[batch]
        for first, count in pieces:
            assert first == at
            at += count
        assert at == firsts[batch] + counts[batch]


def test_equal_triangle_parts() -> None:
    # 80,000 one-triangle instances in 8 parts: 7 hand-overs, 10,000 triangles apart.
    steps = plan_pass([0], [1], [80_000], [0], 8)
    assert hand_overs(steps) == 7
    assert parts_of(steps, [1]) == [10_000] * 8
    # Batches of different sizes: each part ends within one instance past its share.
    triangles, counts = [800, 32, 120, 7], [100, 1, 300, 1000]
    total = sum(t * c for t, c in zip(triangles, counts, strict=True))
    steps = plan_pass([2, 0, 3, 1], triangles, counts, [0, 100, 101, 401], 8)
    share = -(-total // 8)
    parts = parts_of(steps, triangles)
    assert len(parts) == 8 and sum(parts) == total
    assert all(share <= p < share + max(triangles) for p in parts[:-1])


def test_no_part_under_the_minimum() -> None:
    # 10,000 triangles asked for in 33 parts: parts of the minimum, so 5 of them.
    steps = plan_pass([0], [10], [1000], [0], 33)
    assert parts_of(steps, [10]) == [MIN_PART_TRIANGLES] * 5
    for parts in (2, 8, 33):
        for total in range(MIN_PART_TRIANGLES + 1, 40_000, 997):
            steps = plan_pass([0], [1], [total], [0], parts)
            sizes = parts_of(steps, [1])
            assert all(s >= MIN_PART_TRIANGLES for s in sizes[:-1]), (parts, total)
            assert sizes[-1] > 0                    # no hand-over at the very end
            assert len(sizes) <= parts


def test_instanced_draws_are_split_at_instance_boundaries() -> None:
    # 100 spheres of 800 triangles and a plane of 32 (tests/rendering/test_hand_over.py's crowd): 7
    # hand-overs, some inside the spheres' draw, and never inside an instance.
    triangles, counts, firsts = [32, 800], [1, 100], [0, 1]
    steps = plan_pass([1, 0], triangles, counts, firsts, 8)
    assert hand_overs(steps) == 7
    assert sum(1 for s in drawn(steps) if s[0] == 1) == 8   # the spheres' draw in 8 pieces
    covers_each_instance_once(steps, [1, 0], counts, firsts)
    assert steps[0] == (1, 1, 13)   # ceil(10,004 / 800) spheres make the first part


def test_a_small_pass_is_one_part() -> None:
    # At most one part's triangles: one draw per batch, in order, no hand-over.
    triangles, counts, firsts = [800, 32], [2, 1], [0, 2]
    assert MIN_PART_TRIANGLES >= 2 * 800 + 32
    assert plan_pass([1, 0], triangles, counts, firsts, 8) == [(1, 2, 1), (0, 0, 2)]
    # A batch with nothing visible is left out; one part asked for is one part.
    assert plan_pass([0, 1], [1, 1], [5000, 0], [0, 5000], 8)[-1] != (1, 5000, 0)
    assert plan_pass([0, 1], [1, 1], [5000, 9000], [0, 5000], 1) == [(0, 0, 5000),
                                                                      (1, 5000, 9000)]
    assert plan_pass([], [], [], [], 8) == []


def test_a_sparse_pass_is_drawn_whole() -> None:
    # A window's pass under its density: 3,232 triangles is two parts offscreen, one here.
    triangles, counts, firsts = [32, 800], [1, 4], [0, 1]
    assert hand_overs(plan_pass([1, 0], triangles, counts, firsts, 8)) == 1
    whole = plan_pass([1, 0], triangles, counts, firsts, 8, min_total=0.05 * 320 * 240)
    assert whole == [(1, 1, 4), (0, 0, 1)]


def test_no_more_hand_overs_than_queries() -> None:
    steps = plan_pass([0], [1], [10**6], [0], 999, min_part=1)
    assert hand_overs(steps) == HAND_OVER_QUERIES
    assert len(drawn(steps)) == HAND_OVER_QUERIES + 1   # the rest drawn whole, not 1 by 1
    assert steps[-1] != HAND_OVER
    covers_each_instance_once(steps, [0], [10**6], [0])


@pytest.mark.parametrize("seed", range(6))
def test_the_totals_are_preserved(seed: int) -> None:
    rng = random.Random(seed)
    batches = rng.randint(1, 20)
    triangles = [rng.choice([0, 1, 2, 12, 168, 800, 5000]) for _ in range(batches)]
    counts = [rng.choice([0, 1, 3, 50, 2000]) for _ in range(batches)]
    firsts = [sum(counts[:i]) for i in range(batches)]
    order = list(range(batches))
    rng.shuffle(order)
    total = sum(t * c for t, c in zip(triangles, counts, strict=True))
    for parts in (1, 2, 8, 33):
        steps = plan_pass(order, triangles, counts, firsts, parts)
        covers_each_instance_once(steps, order, counts, firsts)
        assert sum(parts_of(steps, triangles)) == total
        assert steps[:1] != [HAND_OVER] and steps[-1:] != [HAND_OVER]
        assert all(a != HAND_OVER or b != HAND_OVER for a, b in itertools.pairwise(steps))
        assert hand_overs(steps) <= min(parts - 1, HAND_OVER_QUERIES)
