"""Each sortie of a split job as its own mission bundle, checked by the project's validator; and
where an interrupted mission stopped, in metres of spray on the ground."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..core.route import Route
from ..core.sorties import Sortie, SortieJob
from ..core.work import distances_along, sprayed_before
from ..geo import LocalFrame
from .bundle import MissionBundle
from .fence import FencePlan
from .items import MissionItem, MissionType
from .validate import Checks, Finding, validate_bundle

__all__ = ["SortieMission", "sortie_missions", "sprayed_at_item"]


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


def sprayed_at_item(
    route: Route,
    items: Sequence[MissionItem],
    frame: LocalFrame,
    seq: int,
    tol_m: float = 0.5,
    position: tuple[float, float] | None = None,
) -> tuple[float, float, bool]:
    """Metres of spray on the ground, metres flown, and whether ``position`` told, once the
    mission flying ``route`` has reached item ``seq`` (MISSION_ITEM_REACHED; a command item counts
    as the waypoint before it).

    The items' waypoints are followed along the route in order (each within ``tol_m``: arcs fly
    as circumscribed polygons, their corners a chord tolerance off the arc). ``position`` (lat,
    lon: where the vehicle stopped, e.g. hovering mid-leg) counts instead of the waypoint when it
    lies on the route between item ``seq`` and the next waypoint, within ``tol_m``; elsewhere (it
    flew home) it is ignored. Raises ValueError for a ``seq`` the mission does not have.
    """
    if not 0 <= seq < len(items):
        raise ValueError(f"expected an item number 0 to {len(items) - 1}, got {seq}")
    located = [k for k, it in enumerate(items) if it.has_position and it.mission_type == MissionType.MISSION]
    upto = [k for k in located if k <= seq]
    later = [k for k in located if k > seq][:1]
    if not upto:
        return 0.0, 0.0, False
    segs = [r.segment for r in route.segments]
    xy = frame.to_local(np.array([(items[k].lat_deg, items[k].lon_deg) for k in upto + later]))
    d_all = distances_along(segs, xy, tol_m)
    d = float(d_all[len(upto) - 1])
    if position is not None and later:
        here = frame.to_local(np.array([position]))
        try:
            d_here = float(distances_along(segs, here, tol_m, from_m=d)[0])
        except ValueError:
            d_here = math.inf
        if d_here <= float(d_all[-1]) + 1e-6:
            return sprayed_before(route, d_here), d_here, True
    return sprayed_before(route, d), d, False
