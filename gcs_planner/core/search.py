"""Side choice per detour: the exact minimum of the objective over all combinations."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

__all__ = ["Option", "SearchResult", "exhaustive_sides"]


@dataclass(frozen=True, slots=True)
class Option:
    """One feasible way past one obstacle: its extra length and area."""

    extra_length_m: float
    area_m2: float


@dataclass(frozen=True, slots=True)
class SearchResult:
    choice: tuple[int, ...]  # index into each obstacle's option list
    extra_length_m: float
    area_m2: float
    objective: float
    evaluations: int


def exhaustive_sides(options: Sequence[Sequence[Option]], evaluate: Callable[[float, float], float]) -> SearchResult:
    """Minimum of ``evaluate(total extra length, total area)`` over every combination of options.

    Equivalent to enumerating all combinations, but only the Pareto front of partial sums
    (extra length, area) is carried from one obstacle to the next: ``evaluate`` increases in
    both arguments, so a dominated partial sum can never complete to the optimum.
    """
    front = [_Node(0.0, 0.0, None, -1)]
    for opts in options:
        if not opts:
            raise ValueError("every obstacle needs at least one option")
        grown = [
            _Node(n.length_m + o.extra_length_m, n.area_m2 + o.area_m2, n, k) for n in front for k, o in enumerate(opts)
        ]
        grown.sort(key=lambda n: (n.length_m, n.area_m2))
        front = []
        for node in grown:
            if not front or node.area_m2 < front[-1].area_m2 - 1e-12:
                front.append(node)
    value, best = min(((evaluate(n.length_m, n.area_m2), n) for n in front), key=lambda vn: vn[0])
    choice: list[int] = []
    walk: _Node | None = best
    while walk is not None and walk.option >= 0:
        choice.append(walk.option)
        walk = walk.parent
    return SearchResult(tuple(reversed(choice)), best.length_m, best.area_m2, value, len(front))


@dataclass(frozen=True, slots=True)
class _Node:
    """A partial sum on the Pareto front; the chain of parents spells the choice."""

    length_m: float
    area_m2: float
    parent: _Node | None
    option: int
