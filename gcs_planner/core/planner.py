"""Plan the sprayed passes with obstacle detours: the paper's Section 3.1 steps 1-7."""

from __future__ import annotations

import functools
import itertools
import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from shapely.geometry import Polygon

from ..errors import PlanningError
from .cells import cut_zone_indices, field_passes
from .clearance import ClearanceChecker
from .cluster import Blocker, cluster_path, interaction_interval
from .detours import improved_detour
from .modes import Method
from .objective import Objective, Scale
from .obstacles import Blockage, Zone, find_blockages, is_small
from .pass_angle import AngleChoice, choose_pass_angle
from .passes import Pass, boustrophedon
from .search import ClusterChoices, Evaluate, ExactSearch, Option, Search
from .segments import Line, Segment, area_between_path_and_axis, path_length, sample_path
from .traditional import shortest_taut_path
from .vehicle import VehicleLimits

__all__ = [
    "Problem",
    "DetourChoice",
    "Cluster",
    "PassPath",
    "Plan",
    "plan",
    "pass_lines",
    "with_auto_angle",
    "side_choices",
    "ClusterCache",
    "METHODS",
]

METHODS = tuple(Method)
SIDE_NAMES = {1: "left", -1: "right"}
MAX_ENUMERATED = 10  # clusters this small also try every side choice of the older constructions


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
    swath_overlap_pct: float = 0.0  # neighbouring swaths overlap by this share of the swath
    headland_passes: int = 0  # sprayed rounds along the field's edge (core.headland)
    headland_first: bool = False  # fly them before the passes (default: after)
    angle_choice: AngleChoice | None = None  # how ``pass_angle_rad`` was chosen, for "auto"
    cut_polygons: bool = True  # False: every polygon zone is detoured by its enclosing circle

    def __post_init__(self) -> None:
        for name in ("spray_radius_m", "turn_radius_m"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not self.margin_m >= 0.0:
            raise ValueError(f"margin_m must be >= 0, got {self.margin_m!r}")
        if not 0.0 <= self.swath_overlap_pct < 100.0:
            raise ValueError(f"swath_overlap_pct must be >= 0 and < 100, got {self.swath_overlap_pct!r}")
        if self.headland_passes < 0:
            raise ValueError(f"headland_passes must be >= 0, got {self.headland_passes!r}")

    @property
    def pass_spacing_m(self) -> float:
        """Distance between neighbouring swath lines: the swath less its overlap (each still sprays 2 r_p)."""
        return 2.0 * self.spray_radius_m * (1.0 - self.swath_overlap_pct / 100.0)

    @property
    def headland_inset_m(self) -> float:
        """How far inside the field's edge the innermost headland pass flies (0 without headland)."""
        n = self.headland_passes
        return 0.0 if n == 0 else (n - 0.5) * self.pass_spacing_m

    @property
    def line_inset_m(self) -> float:
        """How far inside the pass region's edge the outer swath lines lie: half a swath, or with a
        headland one spacing (the region's edge is then the innermost round's centre line)."""
        return self.spray_radius_m if self.headland_passes == 0 else self.pass_spacing_m

    def pass_region(self) -> Polygon:
        """Where the passes run: the field, or with a headland the field inside its innermost
        headland pass, so the pass ends (and the pump's switching there) lie on the headland's swath."""
        if self.headland_passes == 0:
            return self.field
        region = self.field.buffer(-self.headland_inset_m, join_style="mitre")
        parts = [g for g in getattr(region, "geoms", [region]) if isinstance(g, Polygon) and not g.is_empty]
        if len(parts) != 1:
            what = "no room for the passes" if not parts else f"the passes {len(parts)} separate areas (a narrow waist)"
            raise PlanningError(
                f"{self.headland_passes} headland pass(es) leave {what}: expected fewer", key="[field] headland_passes"
            )
        return parts[0]

    @property
    def cut_zones(self) -> frozenset[int]:
        """Indices of the polygon zones cut out of the passes instead of detoured (see ``cells``)."""
        return cut_zone_indices(self.zones, self.spray_radius_m) if self.cut_polygons else frozenset()

    def swath_passes(self) -> list[Pass]:
        """The passes of the pass region (the field, or inside its headland), ``pass_spacing_m``
        apart, the cut polygon zones taken out of them (see ``cells.field_passes``)."""
        zones = self.zones if self.cut_polygons else ()
        return field_passes(
            self.pass_region(),
            self.pass_angle_rad,
            2.0 * self.spray_radius_m,
            zones,
            self.turn_radius_m,
            spacing_m=self.pass_spacing_m,
            edge_inset_m=self.line_inset_m,
        )

    @property
    def flight_area(self) -> Polygon:
        """The field grown by the margin: detours may use it, nothing may leave it."""
        return self.field.buffer(self.margin_m) if self.margin_m > 0 else self.field


@dataclass(frozen=True, slots=True)
class DetourChoice:
    """How one avoided obstacle is passed on one pass (lengths in m, areas in m^2)."""

    zone_name: str
    pass_index: int
    side: str  # "left" / "right" of the direction of travel
    relation: str  # opposite / same / centred (improved, alone in its cluster), clustered, shortest
    small: bool
    cluster: int  # id of the cluster of interacting detours it belongs to
    extra_length_m: float | None  # closed form (Eq. 1); None when not separable per obstacle
    area_m2: float | None
    geometric_extra_length_m: float | None = None
    geometric_area_m2: float | None = None


@dataclass(frozen=True, slots=True)
class Cluster:
    """Obstacles on one pass whose detours interact, passed by one path."""

    id: int
    pass_index: int
    zone_names: tuple[str, ...]
    sides: tuple[str, ...]
    extra_length_m: float
    area_m2: float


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
    clusters: tuple[Cluster, ...]
    zones: tuple[Zone, ...]
    avoided: tuple[str, ...]
    small: tuple[str, ...]
    baseline_length_m: float
    objective: float
    search: str
    evaluations: int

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


@dataclass(frozen=True, slots=True)
class _Candidate:
    """One cluster's feasible side choice with its local path."""

    sides: tuple[int, ...]
    segments: tuple[Segment, ...]  # pass-local frame
    extra_length_m: float
    area_m2: float
    closed_form: tuple[float, float] | None  # (dL, S) by Eq. 1 and its area twin, single detours only
    relation: str


@dataclass(frozen=True, slots=True)
class _PassCluster:
    pass_: Pass
    blockages: tuple[Blockage, ...]
    candidates: tuple[_Candidate, ...]


ClusterCache = dict[tuple[int, tuple[float, float]], list["_PassCluster"]]


def with_auto_angle(problem: Problem, limits: VehicleLimits) -> Problem:
    """``problem`` at the pass angle with the least estimated flight time (``pass_angle_deg = "auto"``)."""
    region = shapely.to_wkb(problem.pass_region())
    choice = _auto_angle(region, 2.0 * problem.spray_radius_m, problem.pass_spacing_m, problem.line_inset_m, limits)
    return replace(problem, pass_angle_rad=math.radians(choice.angle_deg), angle_choice=choice)


@functools.lru_cache(maxsize=16)
def _auto_angle(
    region_wkb: bytes, swath_m: float, spacing_m: float, inset_m: float, limits: VehicleLimits
) -> AngleChoice:
    """``choose_pass_angle`` once per field and vehicle: every command stage asks the spec again."""
    region = shapely.from_wkb(region_wkb)
    assert isinstance(region, Polygon)
    return choose_pass_angle(region, swath_m, spacing_m, inset_m, limits)


def pass_lines(problem: Problem) -> list[Pass]:
    """The problem's swath lines: in its pass region, ``pass_spacing_m`` apart, the outer ones half a
    swath inside the field's edge (or one spacing inside the innermost headland pass), the cut
    polygon zones taken out."""
    return problem.swath_passes()


def plan(
    problem: Problem,
    method: str = "improved",
    search: Search | None = None,
    passes: list[Pass] | None = None,
    cache: ClusterCache | None = None,
) -> Plan:
    """Plan every pass of ``problem`` with the ``improved`` or ``traditional`` detour.

    ``search`` chooses the sides of the improved detours (default: the exact solver).
    ``passes``: the directed passes in flight order (default: the adjacent boustrophedon order).
    ``cache``: the detour candidates of each directed pass, shared by plans of the same problem
    (turning strategies fly the same passes in other orders).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    swath = 2.0 * problem.spray_radius_m
    if passes is None:
        passes = boustrophedon(pass_lines(problem))
    if not passes:
        raise PlanningError("the field yields no pass: is it narrower than the swath?")
    zones = problem.zones
    cut = problem.cut_zones  # kept out of the passes themselves: nothing to detour
    blockages = [b for b in find_blockages(passes, list(zones)) if b.zone_index not in cut]
    by_pass: dict[int, list[Blockage]] = defaultdict(list)
    for b in blockages:
        by_pass[b.pass_index].append(b)
    checker = ClearanceChecker(zones, problem.flight_area)
    baseline = sum(p.length_m for p in passes)
    scale = Scale(baseline, swath)
    hit = sorted({b.zone_index for b in blockages})  # in mission-file order
    avoided = tuple(zones[i].name for i in hit)
    small = tuple(zones[i].name for i in hit if is_small(zones[i].radius_m, problem.turn_radius_m))
    if method == "traditional":
        trad_paths, trad_detours = _plan_traditional(passes, by_pass, zones, checker, problem.turn_radius_m)
        _assert_clear(trad_paths, checker, zones)
        total_l, total_s = sum(p.length_m for p in trad_paths), sum(p.area_m2 for p in trad_paths)
        value = float(problem.objective(total_l, total_s, scale))
        return Plan(
            method, tuple(trad_paths), tuple(trad_detours), (), zones, avoided, small, baseline, value, "shortest", 0
        )
    strategy = search or ExactSearch()
    cache = {} if cache is None else cache
    groups = []
    for p in passes:
        key = (p.index, p.start)
        if key not in cache:
            cache[key] = _pass_clusters(p, by_pass.get(p.index, []), zones, checker, problem, cut)
        groups += cache[key]
    choices = _choices(groups)
    result = strategy(choices, lambda dl, ds: problem.objective(baseline + dl, ds, scale))
    picked = [g.candidates[k] for g, k in zip(groups, result.choice)]
    pass_paths, detours, clusters = _assemble(passes, groups, picked, zones, problem.turn_radius_m)
    _assert_clear(pass_paths, checker, zones)
    return Plan(
        method,
        pass_paths,
        detours,
        clusters,
        zones,
        avoided,
        small,
        baseline,
        result.objective,
        strategy.name,
        result.evaluations,
    )


def _choices(groups: Sequence[_PassCluster]) -> list[ClusterChoices]:
    return [
        ClusterChoices(len(g.blockages), tuple(Option(c.sides, c.extra_length_m, c.area_m2) for c in g.candidates))
        for g in groups
    ]


def side_choices(problem: Problem) -> tuple[list[ClusterChoices], Evaluate]:
    """The search problem inside ``plan``: every cluster's feasible options, and f over extra totals.

    For tests and benchmarks that compare searches on the same instance.
    """
    swath = 2.0 * problem.spray_radius_m
    passes = boustrophedon(pass_lines(problem))
    by_pass: dict[int, list[Blockage]] = defaultdict(list)
    cut = problem.cut_zones
    for b in find_blockages(passes, list(problem.zones)):
        if b.zone_index not in cut:
            by_pass[b.pass_index].append(b)
    checker = ClearanceChecker(problem.zones, problem.flight_area)
    groups = [
        g for p in passes for g in _pass_clusters(p, by_pass.get(p.index, []), problem.zones, checker, problem, cut)
    ]
    scale = Scale(sum(p.length_m for p in passes), swath)
    return _choices(groups), lambda dl, ds: problem.objective(scale.baseline_length_m + dl, ds, scale)


def _global(segments: Sequence[Segment], p: Pass) -> list[Segment]:
    return [seg.transformed(p.start, p.direction) for seg in segments]


def _group_along_pass(row: list[Blockage], rz: float) -> list[list[Blockage]]:
    """Blockages whose detours (either side) or zones overlap along the pass, grouped; s order."""
    spans = sorted(
        ((interaction_interval(Blocker(b.s_m, b.t_m, b.radius_m), rz), b) for b in row), key=lambda x: x[0][0]
    )
    groups: list[list[Blockage]] = []
    reach = -math.inf
    for (lo, hi), b in spans:
        if groups and lo < reach:
            groups[-1].append(b)
            reach = max(reach, hi)
        else:
            groups.append([b])
            reach = hi
    return [sorted(g, key=lambda b: b.s_m) for g in groups]


def _pass_clusters(
    p: Pass,
    row: list[Blockage],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    problem: Problem,
    cut: frozenset[int] = frozenset(),
) -> list[_PassCluster]:
    """The clusters of one pass with their feasible candidates.

    Neighbouring clusters whose candidate paths could overlap along the pass (a detour that took
    in a neighbouring zone can reach further than first estimated) are merged, so the clusters
    stay independent and the search over them stays exact.
    """
    groups = _group_along_pass(row, problem.turn_radius_m)
    built = [_cluster(p, g, zones, checker, problem, cut) for g in groups]
    i = 0
    while i + 1 < len(built):
        reach = max(c.segments[-1].end[0] for c in built[i].candidates)
        start = min(c.segments[0].start[0] for c in built[i + 1].candidates)
        if reach > start - 1e-9:
            merged = list(built[i].blockages) + list(built[i + 1].blockages)
            built[i : i + 2] = [_cluster(p, sorted(merged, key=lambda b: b.s_m), zones, checker, problem, cut)]
            i = max(0, i - 1)
        else:
            i += 1
    return built


def _cluster(
    p: Pass,
    group: list[Blockage],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    problem: Problem,
    cut: frozenset[int] = frozenset(),
) -> _PassCluster:
    rz = problem.turn_radius_m
    names = tuple(zones[b.zone_index].name for b in group)
    candidates: list[_Candidate] = []
    reasons: list[str] = []
    if len(group) > 1:
        candidates = _chain_candidates(p, group, zones, checker, rz, cut)
        if not candidates and len(group) <= MAX_ENUMERATED:
            reasons.append("no chain round them clears every zone")
    if len(group) == 1 or (not candidates and len(group) <= MAX_ENUMERATED):
        for sides in itertools.product((1, -1), repeat=len(group)):
            cand, why = _candidate(p, group, sides, zones, checker, rz, cut)
            if cand is None:
                reasons.append(f"{'/'.join(SIDE_NAMES[s] for s in sides)}: {why}")
            else:
                candidates.append(cand)
    if not candidates and not reasons:
        reasons.append(f"no chain round these {len(group)} zones clears every zone")
    if not candidates:
        what = f"obstacle {names[0]!r}" if len(names) == 1 else f"obstacles {', '.join(map(repr, names))}"
        raise PlanningError(f"{what} on pass {p.index} cannot be passed safely: " + "; ".join(reasons), names)
    return _PassCluster(p, tuple(group), tuple(candidates))


def _candidate(
    p: Pass,
    group: list[Blockage],
    sides: tuple[int, ...],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    rz: float,
    cut: frozenset[int] = frozenset(),
) -> tuple[_Candidate | None, str]:
    """The detour of one side choice, or why there is none.

    A zone that touches no pass but is in the detour's way (like the paper's D2 beside pass
    x = 2) is taken into the detour on its own side and the path is rebuilt, up to
    ``_MAX_NEIGHBOURS`` times, before the side choice is declared infeasible.
    """
    blockers = [Blocker(b.s_m, b.t_m, b.radius_m) for b in group]
    chain_sides = list(sides)
    inside = {b.zone_index for b in group}
    for _ in range(_MAX_NEIGHBOURS + 1):
        closed: tuple[float, float] | None = None
        if len(blockers) == 1:
            b = blockers[0]
            d = improved_detour(b.s_m, b.t_m, b.radius_m, chain_sides[0], rz)
            local: list[Segment] = list(d.segments)
            closed, relation = (d.extra_length_m, d.area_m2), d.relation
        else:
            order = sorted(range(len(blockers)), key=lambda i: blockers[i].s_m)
            built = cluster_path([blockers[i] for i in order], [chain_sides[i] for i in order], rz)
            relation = "clustered"
            if built is None:
                return None, "no curvature-feasible path (the zones overlap or leave no room to weave)"
            local = built
        # The candidate replaces the pass between its ends: the straight pass either side of it,
        # as far as its zones reach, must clear them too (a zone the chain left out lies there).
        segs = _global(_with_pass_reach(local, blockers), p)
        hit = checker.zone_violation(segs)
        if hit is not None and hit.zone_index is not None:
            z = zones[hit.zone_index]
            if hit.zone_index in inside or hit.zone_index in cut:  # a cut zone is no circle to weave round
                return None, f"the detour enters zone {z.name!r}"
            ((s_z, t_z),) = p.to_local(np.array([z.center]))
            blockers.append(Blocker(float(s_z), float(t_z), z.radius_m))
            chain_sides.append(1 if t_z >= 0 else -1)
            inside.add(hit.zone_index)
            continue
        if checker.leaves_area(segs):
            return None, "the detour leaves the flight area (field + margin)"
        s_from, s_to = local[0].start[0], local[-1].end[0]
        extra = path_length(local) - (s_to - s_from)
        area = area_between_path_and_axis(local)
        return _Candidate(sides, tuple(local), extra, area, closed, relation), ""
    return None, f"the detour enters zone {zones[hit.zone_index].name!r}"  # type: ignore[union-attr,index]


_MAX_NEIGHBOURS = 4


def _chain_candidates(
    p: Pass,
    group: list[Blockage],
    zones: Sequence[Zone],
    checker: ClearanceChecker,
    rz: float,
    cut: frozenset[int] = frozenset(),
) -> list[_Candidate]:
    """The Pareto front of a cluster's side choices, by dynamic programming along the chain.

    Zones near the cluster that do not touch the pass join the chain on their own side (they
    may be in a detour's way, like the paper's D2); any zone may be left out of it where the path
    clears it anyway.
    """
    from .chain import ChainZone, pareto_front  # a field with no cluster of zones never loads it

    inside = {b.zone_index for b in group}
    lo = min(b.s_m - b.radius_m for b in group) - 2.0 * rz
    hi = max(b.s_m + b.radius_m for b in group) + 2.0 * rz
    reach = max(abs(b.t_m) + b.radius_m for b in group) + 2.0 * rz
    chain: list[tuple[float, ChainZone, int | None]] = [
        (b.s_m, ChainZone(Blocker(b.s_m, b.t_m, b.radius_m)), k) for k, b in enumerate(group)
    ]
    others = [i for i in range(len(zones)) if i not in inside and i not in cut]
    if others:
        st = p.to_local(np.array([zones[i].center for i in others]))
        for i, (s_z, t_z) in zip(others, st):
            r = zones[i].radius_m
            if lo - r < s_z < hi + r and abs(t_z) - r < reach:
                side = 1 if t_z >= 0 else -1
                chain.append((float(s_z), ChainZone(Blocker(float(s_z), float(t_z), r), (side,)), None))
    chain.sort(key=lambda c: c[0])

    def accept(pieces: Sequence[Segment]) -> bool:
        segs = _global(pieces, p)
        return checker.zone_violation(segs) is None and not checker.leaves_area(segs)

    out = []
    for path in pareto_front([c[1] for c in chain], rz, accept):
        sides = [0] * len(group)
        for (_, z, k), side in zip(chain, path.sides):
            if k is not None:
                sides[k] = side if side != 0 else _side_passed(path.segments, z.blocker)
        out.append(_Candidate(tuple(sides), path.segments, path.extra_length_m, path.area_m2, None, "clustered"))
    return out


def _side_passed(segments: Sequence[Segment], b: Blocker) -> int:
    """Which side of zone ``b`` a path left out of its chain passes: +1 to the left of its centre."""
    near = min(segments, key=lambda seg: seg.distance_to((b.s_m, b.t_m)))
    if isinstance(near, Line):
        t_mid = 0.5 * (near.start[1] + near.end[1])
    else:
        t_mid = near.point_at_angle(near.start_angle_rad + 0.5 * near.sweep_rad)[1]
    return 1 if t_mid >= b.t_m else -1


def _with_pass_reach(local: list[Segment], blockers: Sequence[Blocker]) -> list[Segment]:
    """``local`` with the straight pass before and after it over the stretch its blockers occupy."""
    lo = min(b.s_m - b.radius_m for b in blockers)
    hi = max(b.s_m + b.radius_m for b in blockers)
    s0, s1 = local[0].start[0], local[-1].end[0]
    out = [Line((lo, 0.0), (s0, 0.0))] if lo < s0 else []
    return out + local + ([Line((s1, 0.0), (hi, 0.0))] if hi > s1 else [])


def _assemble(
    passes: list[Pass], groups: list[_PassCluster], picked: list[_Candidate], zones: Sequence[Zone], rz: float
) -> tuple[tuple[PassPath, ...], tuple[DetourChoice, ...], tuple[Cluster, ...]]:
    on_pass: dict[int, list[tuple[int, _PassCluster, _Candidate]]] = defaultdict(list)
    detours: list[DetourChoice] = []
    clusters: list[Cluster] = []
    for cid, (g, c) in enumerate(zip(groups, picked)):
        on_pass[g.pass_.index].append((cid, g, c))
        names = tuple(zones[b.zone_index].name for b in g.blockages)
        clusters.append(
            Cluster(cid, g.pass_.index, names, tuple(SIDE_NAMES[s] for s in c.sides), c.extra_length_m, c.area_m2)
        )
        for b, side in zip(g.blockages, c.sides):
            closed = c.closed_form
            detours.append(
                DetourChoice(
                    zones[b.zone_index].name,
                    g.pass_.index,
                    SIDE_NAMES[side],
                    c.relation,
                    is_small(b.radius_m, rz),
                    cid,
                    closed[0] if closed else None,
                    closed[1] if closed else None,
                    c.extra_length_m if closed else None,
                    c.area_m2 if closed else None,
                )
            )
    pass_paths = []
    for p in passes:
        local: list[Segment] = []
        s = min([0.0] + [c.segments[0].start[0] for _, _, c in on_pass.get(p.index, [])])
        for _, _, c in sorted(on_pass.get(p.index, []), key=lambda x: x[2].segments[0].start[0]):
            start = c.segments[0].start[0]
            if start < s - 1e-9:
                raise PlanningError(f"pass {p.index}: two detour clusters overlap along the pass")
            if start > s + 1e-12:
                local.append(Line((s, 0.0), (start, 0.0)))
            local += c.segments
            s = c.segments[-1].end[0]
        if p.length_m > s + 1e-12:
            local.append(Line((s, 0.0), (p.length_m, 0.0)))
        here = [c for _, _, c in on_pass.get(p.index, [])]
        extra = sum(c.extra_length_m for c in here)
        area = sum(c.closed_form[1] if c.closed_form else c.area_m2 for c in here)
        pass_paths.append(PassPath(p, tuple(_global(local, p)), extra, area))
    return tuple(pass_paths), tuple(detours), tuple(clusters)


def _assert_clear(pass_paths: Sequence[PassPath], checker: ClearanceChecker, zones: Sequence[Zone]) -> None:
    """Every assembled pass, straight pieces included, clears every zone: never hand out less."""
    for pp in pass_paths:
        hit = checker.zone_violation(pp.segments)
        if hit is not None and hit.zone_index is not None:
            z = zones[hit.zone_index]
            raise PlanningError(
                f"pass {pp.pass_.index} comes {-hit.clearance_m:.3f} m inside zone {z.name!r}: "
                "no safe detour was found for it",
                (z.name,),
            )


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
            names = tuple(zones[b.zone_index].name for b in row)
            raise PlanningError(f"pass {p.index}: no safe shortest path around {', '.join(map(repr, names))}", names)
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
                    p.index,
                    None,
                    None,
                )
            )
    return pass_paths, detours
