"""Plan the sprayed passes with obstacle detours: the paper's Section 3.1 steps 1-7."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

from shapely.geometry import Polygon

from ..errors import PlanningError
from .clearance import ClearanceChecker
from .detours import Detour, improved_detour
from .objective import Objective
from .obstacles import Blockage, Zone, find_blockages, is_small
from .passes import Pass, generate_passes
from .search import Option, exhaustive_sides
from .segments import Line, Segment, area_between_path_and_axis, path_length, sample_path
from .traditional import shortest_taut_path

__all__ = ["Problem", "DetourChoice", "PassPath", "Plan", "plan", "METHODS"]

METHODS = ("improved", "traditional")
SIDE_NAMES = {1: "left", -1: "right"}


@dataclass(frozen=True, slots=True)
class Problem:
    """Everything the planner needs, in local ENU metres and radians."""

    field: Polygon
    pass_angle_rad: float
    spray_radius_m: float
    turn_radius_m: float
    zones: tuple[Zone, ...]
    margin_m: float
    objective: Objective = field(default_factory=Objective)

    def __post_init__(self) -> None:
        for name in ("spray_radius_m", "turn_radius_m"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not self.margin_m >= 0.0:
            raise ValueError(f"margin_m must be >= 0, got {self.margin_m!r}")

    @property
    def flight_area(self) -> Polygon:
        """The field grown by the margin: detours may use it, nothing may leave it."""
        return self.field.buffer(self.margin_m) if self.margin_m > 0 else self.field


@dataclass(frozen=True, slots=True)
class DetourChoice:
    """How one avoided obstacle is passed (lengths in m, areas in m^2)."""

    zone_name: str
    pass_index: int
    side: str  # "left" / "right" of the direction of travel
    relation: str  # opposite / same / centred (for the improved detour)
    small: bool
    extra_length_m: float | None  # None where the baseline path is not separable per obstacle
    area_m2: float | None
    geometric_extra_length_m: float | None = None
    geometric_area_m2: float | None = None


@dataclass(frozen=True, slots=True)
class PassPath:
    """One pass as flown: analytic segments in local ENU, and its measures."""

    pass_: Pass
    segments: tuple[Segment, ...]
    extra_length_m: float
    area_m2: float

    @property
    def length_m(self) -> float:
        return path_length(self.segments)


@dataclass(frozen=True, slots=True)
class Plan:
    """The planned sprayed route: passes in flight order, detours and the paper's measures."""

    method: str
    passes: tuple[PassPath, ...]
    detours: tuple[DetourChoice, ...]
    zones: tuple[Zone, ...]
    avoided: tuple[str, ...]
    small: tuple[str, ...]
    baseline_length_m: float
    objective: float

    @property
    def path_length_m(self) -> float:
        """The paper's L: the sprayed passes with their detours, end-of-pass turns excluded."""
        return sum(p.length_m for p in self.passes)

    @property
    def overlap_skip_area_m2(self) -> float:
        """The paper's S: area between the flown passes and the pre-planned lines."""
        return sum(p.area_m2 for p in self.passes)

    @property
    def length_increase_pct(self) -> float:
        return 100.0 * (self.path_length_m / self.baseline_length_m - 1.0)

    def path_xy(self, chord_tol_m: float = 0.05) -> list[list[float]]:
        """The sprayed route sampled within ``chord_tol_m`` of the arcs, passes in flight order."""
        out: list[list[float]] = []
        for p in self.passes:
            out += sample_path(p.segments, chord_tol_m).tolist()
        return out


def plan(problem: Problem, method: str = "improved") -> Plan:
    """Plan every pass of ``problem`` with the ``improved`` or ``traditional`` detour."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    passes = generate_passes(problem.field, problem.pass_angle_rad, 2.0 * problem.spray_radius_m)
    if not passes:
        raise PlanningError("the field yields no pass: is it narrower than the swath?")
    zones = problem.zones
    blockages = find_blockages(passes, list(zones))
    by_pass: dict[int, list[Blockage]] = defaultdict(list)
    for b in blockages:
        by_pass[b.pass_index].append(b)
    checker = ClearanceChecker(zones, problem.flight_area)
    baseline = sum(p.length_m for p in passes)
    rz = problem.turn_radius_m
    if method == "improved":
        pass_paths, detours, value = _plan_improved(passes, by_pass, zones, checker, rz, problem.objective, baseline)
    else:
        pass_paths, detours = _plan_traditional(passes, by_pass, zones, checker, rz)
        value = problem.objective(sum(p.length_m for p in pass_paths), sum(p.area_m2 for p in pass_paths))
    hit = sorted({b.zone_index for b in blockages})  # in mission-file order
    avoided = tuple(zones[i].name for i in hit)
    small = tuple(zones[i].name for i in hit if is_small(zones[i].radius_m, rz))
    return Plan(method, tuple(pass_paths), tuple(detours), zones, avoided, small, baseline, value)


def _global(segments: Sequence[Segment], p: Pass) -> list[Segment]:
    return [seg.transformed(p.start, p.direction) for seg in segments]


def _detour_options(
    b: Blockage, p: Pass, zones: Sequence[Zone], checker: ClearanceChecker, rz: float
) -> tuple[list[Detour], list[str]]:
    """Both sides' detours for one blockage, keeping the safe ones; the reasons for the others."""
    feasible, reasons = [], []
    name = zones[b.zone_index].name
    for side in (1, -1):
        d = improved_detour(b.s_m, b.t_m, b.radius_m, side, rz)
        where = f"{SIDE_NAMES[side]} of pass {p.index}"
        if d.s_from_m < -1e-9 or d.s_to_m > p.length_m + 1e-9:
            span = f"{d.s_from_m:.2f}..{d.s_to_m:.2f} m"
            reasons.append(f"{where}: the detour ({span}) runs past the pass ends (0..{p.length_m:.2f} m)")
            continue
        segs = _global(d.segments, p)
        hit = checker.zone_violation(segs, skip=b.zone_index)
        if hit is not None:
            reasons.append(f"{where}: the detour enters zone {zones[hit.zone_index or 0].name!r}")
            continue
        if checker.leaves_area(segs):
            reasons.append(f"{where}: the detour leaves the flight area (field + margin)")
            continue
        feasible.append(d)
    if not feasible:
        raise PlanningError(f"obstacle {name!r} on pass {p.index} cannot be passed: " + "; ".join(reasons), (name,))
    return feasible, reasons


def _plan_improved(
    passes: list[Pass],
    by_pass: dict[int, list[Blockage]],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    rz: float,
    objective: Objective,
    baseline: float,
) -> tuple[list[PassPath], list[DetourChoice], float]:
    entries: list[tuple[Blockage, list[Detour]]] = []
    for p in passes:
        row = by_pass.get(p.index, [])
        opts = [(b, _detour_options(b, p, zones, checker, rz)[0]) for b in row]
        for (b0, o0), (b1, o1) in zip(opts, opts[1:]):
            if max(d.s_to_m for d in o0) > min(d.s_from_m for d in o1) - 1e-9:
                raise PlanningError(
                    f"obstacles {zones[b0.zone_index].name!r} and {zones[b1.zone_index].name!r} on pass {p.index} "
                    "are too close along the pass for separate detours (interacting obstacles are not supported yet)",
                    (zones[b0.zone_index].name, zones[b1.zone_index].name),
                )
        entries += opts
    result = exhaustive_sides(
        [[Option(d.extra_length_m, d.area_m2) for d in ds] for _, ds in entries],
        lambda dl, ds: objective(baseline + dl, ds),
    )
    chosen: dict[int, list[Detour]] = defaultdict(list)
    detours: list[DetourChoice] = []
    for (b, ds), k in zip(entries, result.choice):
        d = ds[k]
        chosen[b.pass_index].append(d)
        detours.append(
            DetourChoice(
                zones[b.zone_index].name,
                b.pass_index,
                SIDE_NAMES[d.side],
                d.relation,
                is_small(b.radius_m, rz),
                d.extra_length_m,
                d.area_m2,
                d.geometric_extra_length_m,
                d.geometric_area_m2,
            )
        )
    pass_paths = []
    for p in passes:
        local: list[Segment] = []
        s = 0.0
        for d in chosen.get(p.index, []):
            if d.s_from_m > s + 1e-12:
                local.append(Line((s, 0.0), (d.s_from_m, 0.0)))
            local += d.segments
            s = d.s_to_m
        if p.length_m > s + 1e-12:
            local.append(Line((s, 0.0), (p.length_m, 0.0)))
        ds_here = chosen.get(p.index, [])
        pass_paths.append(
            PassPath(
                p, tuple(_global(local, p)), sum(d.extra_length_m for d in ds_here), sum(d.area_m2 for d in ds_here)
            )
        )
    return pass_paths, detours, result.objective


def _plan_traditional(
    passes: list[Pass],
    by_pass: dict[int, list[Blockage]],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    rz: float,
) -> tuple[list[PassPath], list[DetourChoice]]:
    pass_paths, detours = [], []
    for p in passes:
        row = by_pass.get(p.index, [])

        def safe(segs: list[Segment], p: Pass = p) -> bool:
            g = _global(segs, p)
            return checker.zone_violation(g) is None and not checker.leaves_area(g)

        found = shortest_taut_path(p.length_m, [(b.s_m, b.t_m, b.radius_m) for b in row], rz, safe)
        if found is None:
            names = ", ".join(repr(zones[b.zone_index].name) for b in row)
            raise PlanningError(
                f"pass {p.index}: no safe shortest path around {names}", tuple(zones[b.zone_index].name for b in row)
            )
        local, sides = found
        pass_paths.append(
            PassPath(p, tuple(_global(local, p)), path_length(local) - p.length_m, area_between_path_and_axis(local))
        )
        for b, side in zip(row, sides):
            detours.append(
                DetourChoice(
                    zones[b.zone_index].name,
                    p.index,
                    SIDE_NAMES[side],
                    "shortest",
                    is_small(b.radius_m, rz),
                    None,
                    None,
                )
            )
    return pass_paths, detours
