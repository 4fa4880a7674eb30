"""The paper's evaluation function f = beta1 * D + beta2 * S* (Eq. 3-4) and its normalisations."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

import numpy as np

__all__ = ["Scale", "Normalization", "ArctanNormalization", "RelativeNormalization", "Objective"]

Num = TypeVar("Num", float, np.ndarray)


@dataclass(frozen=True, slots=True)
class Scale:
    """What a scale-free normalisation divides by: the obstacle-free length and the swath width."""

    baseline_length_m: float
    swath_width_m: float


class Normalization(Protocol):
    """Maps (total length m, total area m^2) to two dimensionless numbers, each increasing."""

    @property
    def name(self) -> str: ...

    def __call__(self, length_m: Num, area_m2: Num, scale: Scale) -> tuple[Num, Num]: ...


@dataclass(frozen=True, slots=True)
class ArctanNormalization:
    """The paper's Eq. (3): x* = (2 / pi) arctan(x) on the totals in m and m^2.

    Saturates at field scale (arctan of 150 and 152 differ by 6e-5), so length barely counts.
    """

    name: str = "arctan"

    def __call__(self, length_m: Num, area_m2: Num, scale: Scale) -> tuple[Num, Num]:
        return (2.0 / math.pi) * np.arctan(length_m), (2.0 / math.pi) * np.arctan(area_m2)


@dataclass(frozen=True, slots=True)
class RelativeNormalization:
    """Scale-free: D = L / L0 - 1 (relative extra length), S* = S / (w L0) (overlap/skip per sprayed area).

    L0 is the obstacle-free length and w the swath width, so both terms are fractions of the job
    and the weights mean the same on a 600 m^2 plot and a 100 ha field.
    """

    name: str = "relative"

    def __call__(self, length_m: Num, area_m2: Num, scale: Scale) -> tuple[Num, Num]:
        base = scale.baseline_length_m
        return length_m / base - 1.0, area_m2 / (scale.swath_width_m * base)


@dataclass(frozen=True, slots=True)
class Objective:
    """f = w_length * D(L) + w_overlap_skip * S*(S); lower is better, fitness = 1 / f (Eq. 5)."""

    w_length: float = 0.5
    w_overlap_skip: float = 0.5
    normalization: Normalization = field(default_factory=ArctanNormalization)

    def __post_init__(self) -> None:
        for name in ("w_length", "w_overlap_skip"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.w_length + self.w_overlap_skip <= 0.0:
            raise ValueError("w_length + w_overlap_skip must be > 0")

    def __call__(self, length_m: Num, area_m2: Num, scale: Scale) -> Num:
        d, s = self.normalization(length_m, area_m2, scale)
        out: Num = self.w_length * d + self.w_overlap_skip * s  # numpy's stubs type the product Any
        return out
