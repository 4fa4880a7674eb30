"""The paper's genetic algorithm over the detour sides (Section 3.2, Table 1, Eq. 5).

Encoding: one gene per avoided obstacle, 0 for its left vertex D_i1 and 1 for its right vertex
D_i2 (with S and T fixed at the ends, this is the paper's vertex path). Fitness = 1 / f.
The paper gives no operators; ours, settable through the constructor:
- selection: binary tournament on fitness;
- crossover: uniform, applied to a pair with probability ``crossover``;
- mutation: each gene flips with probability ``mutation``;
- elitism: the ``elite`` best individuals survive unchanged;
- repair: a cluster whose genes spell an infeasible side choice (a detour into another zone or
  out of the flight area) takes a random feasible choice instead, so no evaluation is wasted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import PlanningError
from .base import ClusterChoices, Evaluate, SearchResult

__all__ = ["GeneticSearch"]

_MAX_BITS = 62  # a cluster's bit pattern, offset by the clusters before it, is an int64 key


@dataclass(frozen=True, slots=True)
class GeneticSearch:
    """Paper defaults: population 100, 200 generations, crossover 0.9, mutation 0.01."""

    population: int = 100
    generations: int = 200
    crossover: float = 0.9
    mutation: float = 0.01
    seed: int = 1
    elite: int = 2
    name: str = "ga"

    def __post_init__(self) -> None:
        if self.population < 2:
            raise ValueError(f"population must be >= 2, got {self.population!r}")
        if self.generations < 0:
            raise ValueError(f"generations must be >= 0, got {self.generations!r}")
        for name in ("crossover", "mutation"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be within [0, 1], got {value!r}")
        if not 0 <= self.elite < self.population:
            raise ValueError(f"elite must be within [0, population), got {self.elite!r}")

    def __call__(self, clusters: Sequence[ClusterChoices], evaluate: Evaluate) -> SearchResult:
        rng = np.random.default_rng(self.seed)
        code = _Coding(clusters)
        if code.genes == 0:
            value = float(evaluate(np.zeros(1), np.zeros(1))[0])
            return SearchResult((), 0.0, 0.0, value, 1)
        pop = code.random_population(self.population, rng)
        f = code.evaluate(pop, evaluate)
        evaluations = len(pop)
        for _ in range(self.generations):
            order = np.argsort(f, kind="stable")
            elite = pop[order[: self.elite]]
            parents = pop[self._tournament(f, rng, 2 * (self.population - self.elite))]
            a, b = parents[0::2], parents[1::2]
            mix = rng.random(a.shape) < 0.5
            crossing = (rng.random(len(a)) < self.crossover)[:, None]
            child = np.where(crossing & mix, b, a)
            child ^= rng.random(child.shape) < self.mutation
            pop = np.vstack([elite, code.repair(child, rng)])
            f = code.evaluate(pop, evaluate)
            evaluations += len(pop) - len(elite)
        best = int(np.argmin(f))
        choice = code.choice(pop[best])
        opts = [c.options[k] for c, k in zip(clusters, choice)]
        return SearchResult(
            choice, sum(o.extra_length_m for o in opts), sum(o.area_m2 for o in opts), float(f[best]), evaluations
        )

    def _tournament(self, f: np.ndarray, rng: np.random.Generator, count: int) -> np.ndarray:
        i, j = rng.integers(0, len(f), count), rng.integers(0, len(f), count)
        return np.where(f[i] <= f[j], i, j)


class _Coding:
    """Genes <-> cluster options. Each cluster's bit pattern, offset by the cluster's ``base``, is
    a key; the feasible options' keys are kept sorted with their figures (a tree row of 60 trees
    has 2^60 patterns and a few dozen feasible ones)."""

    def __init__(self, clusters: Sequence[ClusterChoices]) -> None:
        sizes = np.array([c.size for c in clusters], dtype=np.int64)
        if len(sizes) and (sizes.max() > _MAX_BITS or float(np.sum(2.0**sizes)) >= 2.0**_MAX_BITS):
            raise PlanningError(
                f"the genetic search codes each obstacle of a cluster as one bit, at most {_MAX_BITS} "
                f"in all; this field has a cluster of {int(sizes.max())}: expected search exact or auto",
                key="[planner] search",
            )
        self.genes = int(sizes.sum())
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.sizes = sizes
        self.base = np.concatenate([[0], np.cumsum(2**sizes)[:-1]]).astype(np.int64)
        keys: list[int] = []
        figures: list[tuple[float, float, int]] = []
        self.feasible_codes: list[np.ndarray] = []
        for c, cluster in enumerate(clusters):
            codes = []
            for k, o in enumerate(cluster.options):
                cd = sum(1 << j for j, side in enumerate(o.sides) if side == -1)
                keys.append(int(self.base[c]) + cd)
                figures.append((o.extra_length_m, o.area_m2, k))
                codes.append(cd)
            self.feasible_codes.append(np.array(codes, dtype=np.int64))
        order = np.argsort(np.array(keys, dtype=np.int64), kind="stable")
        self.keys = np.array(keys, dtype=np.int64)[order]
        extra, area, option = (np.array(col)[order] for col in zip(*figures)) if figures else ([], [], [])
        # a last row for the keys no option has: what an empty table entry held
        self.extra = np.append(np.asarray(extra, dtype=float), 0.0)
        self.area = np.append(np.asarray(area, dtype=float), 0.0)
        self.option_of = np.append(np.asarray(option, dtype=np.int64), -1)
        self.weight = np.zeros(self.genes, dtype=np.int64)
        for s, k in zip(self.starts, sizes):
            self.weight[s : s + k] = 2 ** np.arange(k)

    def _rows(self, keys: np.ndarray) -> np.ndarray:
        """The row of each key among the options' (of two options with one key, the later one, as
        a table filled in order keeps it; the last row where no option has the key)."""
        at = np.searchsorted(self.keys, keys, side="right") - 1
        found = (at >= 0) & (self.keys[np.maximum(at, 0)] == keys) if len(self.keys) else np.zeros(keys.shape, bool)
        return np.where(found, at, len(self.keys))

    def codes(self, pop: np.ndarray) -> np.ndarray:
        return np.add.reduceat(pop.astype(np.int64) * self.weight, self.starts, axis=1)

    def _write(self, pop: np.ndarray, rows: np.ndarray, cluster: int, codes: np.ndarray) -> None:
        s, k = self.starts[cluster], self.sizes[cluster]
        bits = (codes[:, None] >> np.arange(k)) & 1
        pop[rows, s : s + k] = bits.astype(bool)

    def random_population(self, size: int, rng: np.random.Generator) -> np.ndarray:
        pop = np.zeros((size, self.genes), dtype=bool)
        for c, feas in enumerate(self.feasible_codes):
            self._write(pop, np.arange(size), c, feas[rng.integers(0, len(feas), size)])
        return pop

    def repair(self, pop: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        bad = self.option_of[self._rows(self.base + self.codes(pop))] < 0
        for c in np.flatnonzero(bad.any(axis=0)):
            rows = np.flatnonzero(bad[:, c])
            feas = self.feasible_codes[c]
            self._write(pop, rows, int(c), feas[rng.integers(0, len(feas), len(rows))])
        return pop

    def evaluate(self, pop: np.ndarray, evaluate: Evaluate) -> np.ndarray:
        idx = self._rows(self.base + self.codes(pop))
        return np.asarray(evaluate(self.extra[idx].sum(axis=1), self.area[idx].sum(axis=1)), dtype=float)

    def choice(self, individual: np.ndarray) -> tuple[int, ...]:
        idx = self._rows(self.base + self.codes(individual[None, :])[0])
        return tuple(int(k) for k in self.option_of[idx])
