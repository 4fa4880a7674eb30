"""A plan as a JSON-ready report (plain dicts and lists, rounded for people, never for tests)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .core.areas import AreaSummary
from .core.coverage import Coverage
from .core.pace import PaceLimits, flown_time_s
from .core.planner import Plan
from .core.route import Route
from .core.segments import Arc
from .spec.reader import SpecWarning

if TYPE_CHECKING:  # an auto pass angle and a split job load their modules only when planned
    from .core.pass_angle import AngleChoice
    from .core.sorties import Application, SortieJob
    from .mission.sorties import SortieMission

__all__ = [
    "PlanReport",
    "plan_report",
    "route_report",
    "coverage_report",
    "comparison_rows",
    "turning_rows",
    "litres_report",
    "sortie_report",
    "h_min",
]


@dataclass(frozen=True, slots=True)
class PlanReport:
    """What ``gcs-plan plan`` reports about one plan; ``to_json()`` gives report.json's keys (README).

    ``optimal``: None lets the search speak for itself (see ``plan_report``). ``warnings`` are the
    mission file's implausible settings the plan went ahead with.
    """

    source: str
    route: Route
    coverage: Coverage
    spray_control: str
    planning_time_s: float
    optimal: bool | None = None
    warnings: tuple[SpecWarning, ...] = ()
    chord_tol_m: float = 0.05
    pass_angle_deg: float | None = None  # the angle flown
    angle_choice: AngleChoice | None = None  # how "auto" chose it
    areas: AreaSummary | None = None  # field, kept out, target and coverage of both
    pace: PaceLimits | None = None  # how the vehicle flies: adds the flight time as flown

    def to_json(self) -> dict[str, Any]:
        """The JSON-ready report: plain dicts, lists and numbers."""
        out = route_report(
            self.route,
            source=self.source,
            planning_time_s=self.planning_time_s,
            optimal=self.optimal,
            chord_tol_m=self.chord_tol_m,
        )
        out.update(coverage_report(self.coverage, self.route, self.spray_control))
        if self.areas is not None:
            out.update(self.areas.to_json())
        if self.pace is not None:  # take-off to landing at ArduCopter's pace (core.pace)
            out["flown_time_s"] = flown_time_s(self.route.segments, self.pace)
        out["warnings"] = [{"key": w.key, "message": w.message} for w in self.warnings]
        if self.pass_angle_deg is not None:
            out["pass_angle_deg"] = self.pass_angle_deg
        if self.angle_choice is not None:
            out["pass_angle_auto"] = pass_angle_report(self.angle_choice)
        out["headland_rounds"] = len({r.pass_index for r in self.route.segments if r.kind == "pass"}) - len(
            self.route.plan.passes
        )
        out["headland_notes"] = list(self.route.notes)
        return out


def pass_angle_report(choice: AngleChoice) -> dict[str, Any]:
    """How ``pass_angle_deg = "auto"`` chose: the chosen and the default angle's estimates."""
    return {
        "chosen_deg": choice.chosen.angle_deg,
        "estimated_time_s": choice.chosen.time_s,
        "estimated_passes": choice.chosen.passes,
        "default_deg": choice.default.angle_deg,
        "default_estimated_time_s": choice.default.time_s,
        "default_estimated_passes": choice.default.passes,
        "candidates": choice.candidates,
    }


def plan_report(
    plan: Plan, *, source: str, planning_time_s: float, optimal: bool | None = None, chord_tol_m: float = 0.05
) -> dict[str, Any]:
    """The report of one plan; keys documented in the README.

    ``optimal``: None lets the search speak for itself (the exact solver is optimal by
    construction); otherwise the outcome of an explicit check against the exact solver.
    """
    cut = [plan.zones[i].name for i in range(len(plan.zones)) if plan.zones[i].outline is not None]
    return {
        "mission": source,
        "method": plan.method,
        "search": plan.search,
        "evaluations": plan.evaluations,
        "optimal": (plan.search == "exact") if optimal is None else optimal,
        "path_length_m": plan.path_length_m,
        "baseline_length_m": plan.baseline_length_m,
        "length_increase_pct": plan.length_increase_pct,
        "overlap_skip_area_m2": plan.overlap_skip_area_m2,
        "objective": plan.objective,
        "pass_count": len(plan.passes),
        "passes": [
            {
                "index": p.pass_.index,
                "line": p.pass_.line_index,
                "start": list(p.pass_.start),
                "end": list(p.pass_.end),
                "length_m": p.length_m,
                "extra_length_m": p.extra_length_m,
                "overlap_skip_area_m2": p.area_m2,
            }
            for p in plan.passes
        ],
        "avoided_obstacles": list(plan.avoided),
        "polygon_zones": [n for n in cut if n not in plan.avoided],  # kept out of the passes by their outline
        "small_obstacles": list(plan.small),
        "detours": [
            {
                "name": d.zone_name,
                "pass_index": d.pass_index,
                "side": d.side,
                "relation": d.relation,
                "small": d.small,
                "cluster": d.cluster,
                "extra_length_m": d.extra_length_m,
                "area_m2": d.area_m2,
            }
            for d in plan.detours
        ],
        "clusters": [
            {
                "id": c.id,
                "pass_index": c.pass_index,
                "obstacles": list(c.zone_names),
                "sides": list(c.sides),
                "extra_length_m": c.extra_length_m,
                "area_m2": c.area_m2,
            }
            for c in plan.clusters
        ],
        "path_chord_tolerance_m": chord_tol_m,
        "path_xy": plan.path_xy(chord_tol_m),
        "planning_time_s": planning_time_s,
    }


def comparison_rows(improved: Plan, traditional: Plan) -> list[dict[str, Any]]:
    """The paper's Section 4.2 table: L, increase vs obstacle-free, S, and S reduction vs traditional.

    ``s_reduction_pct`` follows the paper's convention, (S_traditional - S) / S (its "205.1 %");
    ``s_change_vs_traditional_pct`` is the usual (S - S_traditional) / S_traditional.
    """
    s_trad = traditional.overlap_skip_area_m2
    rows = []
    for p in (improved, traditional):
        s = p.overlap_skip_area_m2
        rows.append(
            {
                "method": p.method,
                "path_length_m": p.path_length_m,
                "length_increase_pct": p.length_increase_pct,
                "overlap_skip_area_m2": s,
                "s_reduction_pct": 100.0 * (s_trad - s) / s if s > 0 else None,
                "s_change_vs_traditional_pct": 100.0 * (s - s_trad) / s_trad if s_trad > 0 else None,
            }
        )
    return rows


def route_report(
    route: Route, *, source: str, planning_time_s: float, optimal: bool | None = None, chord_tol_m: float = 0.05
) -> dict[str, Any]:
    """The plan report plus the whole flown route (turns, transit, speeds)."""
    report = plan_report(
        route.plan, source=source, planning_time_s=planning_time_s, optimal=optimal, chord_tol_m=chord_tol_m
    )
    xy, speed = route.sampled(chord_tol_m)
    report.update(
        {
            "turning_strategy": route.strategy,
            "circled_polygon_zones": list(route.circled),  # fell back to their enclosing circle
            "pass_order": list(route.pass_order),
            "home": list(route.home),
            "turn_length_m": route.turn_length_m,
            "total_length_m": route.total_length_m,
            "speed_changes": route.speed_changes,
            "flight_time_s": route.flight_time_s,
            "route_xy": xy.tolist(),
            "route_speed": speed.tolist(),
            "segments": [_segment(r) for r in route.segments],
        }
    )
    return report


def _segment(r: Any) -> dict[str, Any]:
    seg = r.segment
    out: dict[str, Any] = {
        "type": "arc" if isinstance(seg, Arc) else "line",
        "kind": r.kind,
        "start": list(seg.start),
        "end": list(seg.end),
        "length_m": seg.length_m,
        "speed_m_s": r.speed_m_s,
        "spraying": r.spraying,
    }
    if isinstance(seg, Arc):
        out.update({"center": list(seg.center), "radius_m": seg.radius_m, "sweep_deg": math.degrees(seg.sweep_rad)})
    return out


def turning_rows(routes: dict[str, Route | str]) -> list[dict[str, Any]]:
    """The turning comparison: per strategy its totals, or why it does not fit."""
    rows = []
    for name, r in routes.items():
        if isinstance(r, str):
            rows.append({"strategy": name, "fits": False, "reason": r})
            continue
        rows.append(
            {
                "strategy": name,
                "fits": True,
                "pass_order": list(r.pass_order),
                "total_length_m": r.total_length_m,
                "turn_length_m": r.turn_length_m,
                "speed_changes": r.speed_changes,
                "flight_time_s": r.flight_time_s,
            }
        )
    return rows


def coverage_report(cov: Coverage, route: Route, spray_control: str) -> dict[str, Any]:
    """True coverage and the spray switching (keys documented in the README)."""
    switches = []
    pos, spraying, pump = 0.0, False, False
    for r in route.segments:
        if r.spraying != spraying:
            switches.append(
                {"what": "spray_on" if r.spraying else "spray_off", "at": list(r.segment.start), "route_m": pos}
            )
            spraying = r.spraying
        if r.pump != pump:
            switches.append({"what": "pump_on" if r.pump else "pump_off", "at": list(r.segment.start), "route_m": pos})
            pump = r.pump
        pos += r.segment.length_m
    return {
        "spray_control": spray_control,
        "target_area_m2": cov.target_m2,
        "skip_area_m2": cov.skip_area_m2,
        "overlap_area_m2": cov.overlap_area_m2,
        "outside_area_m2": cov.outside_area_m2,
        "coverage_pct": cov.coverage_pct,
        "coverage_passes": [
            {
                "index": p.pass_index,
                "sprayed_m2": p.sprayed_m2,
                "overlap_m2": p.overlap_m2,
                "outside_m2": p.outside_m2,
                "skip_m2": p.skip_m2,
            }
            for p in cov.passes
        ],
        "spray_switches": switches,
    }


def h_min(seconds: float) -> str:
    """A duration as h:min (minutes rounded up: a reserve is never overstated)."""
    minutes = math.ceil(seconds / 60.0 - 1e-9)
    return f"{minutes // 60}:{minutes % 60:02d}"


def litres_report(route: Route, app: Application, flown_time_s: float | None = None) -> dict[str, Any]:
    """Litres and hectares sprayed, per pass and in all (keys documented in the README)."""
    per: dict[int, float] = {}
    for r in route.segments:
        if r.spraying:
            per[r.pass_index or 0] = per.get(r.pass_index or 0, 0.0) + r.segment.length_m
    sprayed = sum(per.values())
    return {
        "spray_rate_l_ha": app.rate_l_ha,
        "flow_l_s": app.flow_l_s(route.limits.speed_m_s),
        "litres_total": app.litres(sprayed),
        "sprayed_ha": sprayed * app.swath_m / 10_000.0,
        "flight_time_h_min": h_min(route.flight_time_s if flown_time_s is None else flown_time_s),
        "litres_passes": [
            {"index": k, "sprayed_m": m, "litres": app.litres(m), "sprayed_ha": m * app.swath_m / 10_000.0}
            for k, m in per.items()
        ],
    }


def sortie_report(job: SortieJob, missions: tuple[SortieMission, ...], app: Application | None) -> dict[str, Any]:
    """The sorties: per sortie litres, hectares, flight time, items and transit (README)."""
    rows = []
    for m in missions:
        s = m.sortie
        rows.append(
            {
                "sortie": s.number,
                "file": m.name,
                "work_m": list(s.work_m),
                "passes": list(s.route.pass_order),
                "litres": None if app is None else app.litres(s.sprayed_m),
                "sprayed_ha": None if app is None else s.sprayed_m * app.swath_m / 10_000.0,
                "sprayed_m": s.sprayed_m,
                "flight_time_s": s.flight_time_s,
                "flight_time_h_min": h_min(s.flight_time_s),
                "mission_items": None if m.bundle is None else len(m.bundle.mission),
                "fence_items": None if m.bundle is None else len(m.bundle.fence),
                "transit_m": s.transit_m,
                "valid": m.valid,
                "validation": [str(f) for f in m.findings],
            }
        )
    return {
        "sortie_count": len(job.sorties),
        "sortie_lower_bound": job.lower_bound,
        "refill": list(job.refill),
        "sorties": rows,
    }
