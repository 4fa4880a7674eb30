"""The exact solver: the true minimum of the objective over all side choices."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .base import ClusterChoices, Evaluate, SearchResult

__all__ = ["ExactSearch"]


@dataclass(frozen=True, slots=True)
class ExactSearch:
    """Minimum of f(total extra length, total area) over every combination of cluster options.

    Clusters are independent, so only the Pareto front of partial sums (extra length, area) is
    carried from one cluster to the next: f increases in both totals, so a dominated partial sum
    never completes to the optimum, whatever the normalisation (the paper's arctan of the totals
    is not additive, the front handles it exactly). To keep the front small, a partial sum whose
    lower bound (each remaining cluster at its own least length and least area) is already worse
    than a known complete solution is dropped: bound and prune, still exact.
    """

    name: str = "exact"

    def __call__(self, clusters: Sequence[ClusterChoices], evaluate: Evaluate) -> SearchResult:
        n = len(clusters)
        min_l = np.array([min(o.extra_length_m for o in c.options) for c in clusters])
        min_s = np.array([min(o.area_m2 for o in c.options) for c in clusters])
        rest_l = np.concatenate([np.cumsum(min_l[::-1])[::-1], [0.0]])
        rest_s = np.concatenate([np.cumsum(min_s[::-1])[::-1], [0.0]])
        bound = float(min(evaluate(np.array([t]), np.array([a]))[0] for t, a in _complete_guesses(clusters, evaluate)))
        evaluations = 0
        front = [_Node(0.0, 0.0, None, -1)]
        for i, cluster in enumerate(clusters):
            grown = [
                _Node(nd.length_m + o.extra_length_m, nd.area_m2 + o.area_m2, nd, k)
                for nd in front
                for k, o in enumerate(cluster.options)
            ]
            grown.sort(key=lambda nd: (nd.length_m, nd.area_m2))
            front = []
            for node in grown:
                if not front or node.area_m2 < front[-1].area_m2 - 1e-12:
                    front.append(node)
            if len(front) > 1 and i + 1 < n:
                low = evaluate(
                    np.array([nd.length_m for nd in front]) + rest_l[i + 1],
                    np.array([nd.area_m2 for nd in front]) + rest_s[i + 1],
                )
                evaluations += len(front)
                front = [nd for nd, v in zip(front, low) if v <= bound + 1e-12]
        values = evaluate(np.array([n.length_m for n in front]), np.array([n.area_m2 for n in front]))
        best_i = int(np.argmin(values))
        best = front[best_i]
        choice: list[int] = []
        walk: _Node | None = best
        while walk is not None and walk.option >= 0:
            choice.append(walk.option)
            walk = walk.parent
        evaluations += len(front)
        return SearchResult(tuple(reversed(choice)), best.length_m, best.area_m2, float(values[best_i]), evaluations)


def _complete_guesses(clusters: Sequence[ClusterChoices], evaluate: Evaluate) -> list[tuple[float, float]]:
    """Totals of a few complete solutions, for the pruning bound: least length, least area, and
    per cluster the best option under f linearised at the first guess."""
    by_l = [min(c.options, key=lambda o: (o.extra_length_m, o.area_m2)) for c in clusters]
    by_s = [min(c.options, key=lambda o: (o.area_m2, o.extra_length_m)) for c in clusters]
    guesses = [(sum(o.extra_length_m for o in pick), sum(o.area_m2 for o in pick)) for pick in (by_l, by_s)]
    l0, s0 = guesses[0]
    eps_l, eps_s = max(1e-6, 1e-6 * abs(l0)), max(1e-6, 1e-6 * abs(s0))
    base = evaluate(np.array([l0, l0 + eps_l, l0]), np.array([s0, s0, s0 + eps_s]))
    gl, gs = (base[1] - base[0]) / eps_l, (base[2] - base[0]) / eps_s
    lin = [min(c.options, key=lambda o: gl * o.extra_length_m + gs * o.area_m2) for c in clusters]
    guesses.append((sum(o.extra_length_m for o in lin), sum(o.area_m2 for o in lin)))
    return guesses


@dataclass(frozen=True, slots=True)
class _Node:
    """A partial sum on the Pareto front; the chain of parents spells the choice."""

    length_m: float
    area_m2: float
    parent: _Node | None
    option: int
