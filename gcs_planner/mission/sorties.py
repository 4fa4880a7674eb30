"""Each sortie of a split job as its own mission bundle, checked by the project's validator."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..core.route import Route
from ..core.sorties import Sortie, SortieJob
from .bundle import MissionBundle
from .fence import FencePlan
from .validate import Checks, Finding, validate_bundle

__all__ = ["SortieMission", "sortie_missions"]


@dataclass(frozen=True, slots=True)
class SortieMission:
    """One sortie, its bundle (None without an origin) and what the validator says of it."""

    sortie: Sortie
    bundle: MissionBundle | None
    fence: FencePlan | None
    findings: tuple[Finding, ...] = ()

    @property
    def valid(self) -> bool:
        return self.bundle is not None and not self.findings

    @property
    def name(self) -> str:
        return f"sortie_{self.sortie.number:02d}"


def sortie_missions(
    job: SortieJob,
    build: Callable[[Route], tuple[MissionBundle, FencePlan] | None],
    checks: Checks | None,
) -> tuple[SortieMission, ...]:
    """Every sortie built (its own fence and rally at the refill point) and validated."""
    out = []
    for s in job.sorties:
        built = build(s.route)
        if built is None:
            out.append(SortieMission(s, None, None))
            continue
        bundle, fence = built
        findings = tuple(validate_bundle(bundle, checks)) if checks is not None else ()
        out.append(SortieMission(s, bundle, fence, findings))
    return tuple(out)
