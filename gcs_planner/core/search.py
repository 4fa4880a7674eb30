"""Side choice per detour: the exact minimum of the objective over all combinations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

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


def exhaustive_sides(
    options: Sequence[Sequence[Option]], evaluate: Callable[[float, float], float]
) -> SearchResult:
    """Minimum of ``evaluate(total extra length, total area)`` over every combination of options.

    Equivalent to enumerating all combinations, but only the Pareto front of partial sums
    (extra length, area) is carried from one obstacle to the next: ``evaluate`` increases in
    both arguments, so a dominated partial sum can never complete to the optimum.
    """
    # Each node: (length, area, parent node, option index); the chain of parents is the choice.
    front: list[tuple[float, float, object, int]] = [(0.0, 0.0, None, -1)]
    for opts in options:
        if not opts:
            raise ValueError("every obstacle needs at least one option")
        grown = [(n[0] + o.extra_length_m, n[1] + o.area_m2, n, k) for n in front for k, o in enumerate(opts)]
        grown.sort(key=lambda n: (n[0], n[1]))
        front = []
        for node in grown:
            if not front or node[1] < front[-1][1] - 1e-12:
                front.append(node)
    scored = [(evaluate(n[0], n[1]), n) for n in front]
    value, best = min(scored, key=lambda vn: vn[0])
    choice: list[int] = []
    node: object = best
    while node is not None and node[3] >= 0:  # type: ignore[index]
        choice.append(node[3])  # type: ignore[index]
        node = node[2]  # type: ignore[index]
    return SearchResult(tuple(reversed(choice)), best[0], best[1], value, len(scored))
