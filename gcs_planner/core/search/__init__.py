"""Side choice per cluster of detours: the exact solver and the paper's genetic algorithm."""

from .base import ClusterChoices, Evaluate, Option, Search, SearchResult
from .exact import ExactSearch
from .genetic import GeneticSearch

__all__ = ["ClusterChoices", "Evaluate", "Option", "Search", "SearchResult", "ExactSearch", "GeneticSearch"]
