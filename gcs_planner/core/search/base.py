"""What a search gets (clusters with their feasible side choices) and what it returns."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["Option", "ClusterChoices", "SearchResult", "Evaluate", "Search"]

# f(total extra length m, total area m^2), for floats or arrays of candidates; increasing in both.
Evaluate = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True, slots=True)
class Option:
    """One feasible side choice for a cluster: its sides (+1 left, -1 right), extra length and area."""

    sides: tuple[int, ...]
    extra_length_m: float
    area_m2: float


@dataclass(frozen=True, slots=True)
class ClusterChoices:
    """The feasible options of one cluster of interacting detours (at least one)."""

    size: int
    options: tuple[Option, ...]

    def __post_init__(self) -> None:
        if not self.options:
            raise ValueError("a cluster needs at least one feasible option")
        if any(len(o.sides) != self.size for o in self.options):
            raise ValueError(f"every option needs {self.size} sides")


@dataclass(frozen=True, slots=True)
class SearchResult:
    choice: tuple[int, ...]  # option index per cluster
    extra_length_m: float
    area_m2: float
    objective: float
    evaluations: int


class Search(Protocol):
    """A side-choice strategy; ``name`` appears in the report."""

    @property
    def name(self) -> str: ...

    def __call__(self, clusters: Sequence[ClusterChoices], evaluate: Evaluate) -> SearchResult: ...
