"""The paper's evaluation function f = beta1 * D + beta2 * S* (Eq. 3-4) and its normalisations."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

__all__ = ["Normalization", "ArctanNormalization", "Objective"]


class Normalization(Protocol):
    """Maps (total length m, total area m^2) to two dimensionless numbers, each increasing."""

    def __call__(self, length_m: float, area_m2: float) -> tuple[float, float]: ...


@dataclass(frozen=True, slots=True)
class ArctanNormalization:
    """The paper's Eq. (3): x* = (2 / pi) arctan(x), applied to the totals in m and m^2."""

    def __call__(self, length_m: float, area_m2: float) -> tuple[float, float]:
        return (2.0 / math.pi) * math.atan(length_m), (2.0 / math.pi) * math.atan(area_m2)


@dataclass(frozen=True, slots=True)
class Objective:
    """f = w_length * D(L) + w_overlap_skip * S*(S); lower is better, fitness = 1 / f (Eq. 5)."""

    w_length: float = 0.5
    w_overlap_skip: float = 0.5
    normalization: Normalization = ArctanNormalization()

    def __post_init__(self) -> None:
        for name in ("w_length", "w_overlap_skip"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.w_length + self.w_overlap_skip <= 0.0:
            raise ValueError("w_length + w_overlap_skip must be > 0")

    def __call__(self, length_m: float, area_m2: float) -> float:
        d, s = self.normalization(length_m, area_m2)
        return self.w_length * d + self.w_overlap_skip * s
