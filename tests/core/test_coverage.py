"""True coverage on hand-checkable cases, and section spray control against pass control."""

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

from gcs_planner.core.coverage import footprint, measure_coverage, target_area
from gcs_planner.core.detours import improved_detour
from gcs_planner.core.obstacles import Zone, zone_shape
from gcs_planner.core.segments import Arc, Line
from gcs_planner.pipeline import plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

FIELD = Polygon([(0, 0), (4, 0), (4, 30), (0, 30)])


def test_one_straight_pass_covers_a_rectangle_exactly():
    cov = measure_coverage(FIELD, FIELD, [(0, Line((2, 0), (2, 30)))], 2.0)
    assert cov.coverage_pct == pytest.approx(100.0)
    assert cov.overlap_area_m2 == pytest.approx(0.0, abs=1e-9)
    assert cov.skip_area_m2 == pytest.approx(0.0, abs=1e-9) and cov.outside_area_m2 == pytest.approx(0.0, abs=1e-9)


def test_two_passes_ten_percent_closer_overlap_by_the_strip():
    field = Polygon([(0, 0), (7.6, 0), (7.6, 30), (0, 30)])
    # swath 4 m, lines 3.6 m apart: a 0.4 m strip sprayed twice
    pieces = [(0, Line((2, 0), (2, 30))), (1, Line((5.6, 30), (5.6, 0)))]
    cov = measure_coverage(field, field, pieces, 2.0)
    assert cov.overlap_area_m2 == pytest.approx(0.4 * 30, abs=1e-9)
    assert cov.passes[1].overlap_m2 == pytest.approx(12.0, abs=1e-9)
    assert cov.coverage_pct == pytest.approx(100.0) and cov.skip_area_m2 == pytest.approx(0.0, abs=1e-9)


def test_a_pass_looping_over_itself_counts_its_own_second_layer():
    """A pass whose pieces overlap one another (a full loop over its own track) sprays that target
    twice: its layers are weighed piece by piece; the same pass without the loop has none."""
    field = Polygon([(-5, -10), (45, -10), (45, 20), (-5, 20)])
    loop = Arc((20.0, 3.0), 3.0, -math.pi / 2.0, 2.0 * math.pi)
    straight = [Line((0.0, 0.0), (20.0, 0.0)), Line((20.0, 0.0), (40.0, 0.0))]
    looped = [straight[0], loop, straight[1]]
    cov = measure_coverage(field, field, [(0, seg) for seg in looped], 2.0)
    polys = [footprint(seg, 2.0) for seg in looped]
    twice = sum(p.area for p in polys) - shapely.union_all(polys).area
    assert twice > 20.0  # the loop's annulus over the straight swath, and the straight over the loop
    assert cov.overlap_area_m2 == pytest.approx(twice, abs=1e-6)
    assert cov.passes[0].overlap_m2 == pytest.approx(twice, abs=1e-6)
    plain = measure_coverage(field, field, [(0, seg) for seg in straight], 2.0)
    assert plain.overlap_area_m2 == pytest.approx(0.0, abs=1e-9)


def test_arc_swaths_tile_without_gaps():
    arc = Arc((0, 0), 3.0, 0.0, 1.2)
    a1, a2 = Arc((0, 0), 3.0, 0.0, 0.5), Arc((0, 0), 3.0, 0.5, 0.7)
    whole, parts = footprint(arc, 2.0), footprint(a1, 2.0).union(footprint(a2, 2.0))
    assert whole.symmetric_difference(parts).area < 1e-9
    assert whole.area == pytest.approx(0.5 * 1.2 * ((3 + 2) ** 2 - (3 - 2) ** 2), rel=1e-4)


def _layers(points, pieces, r_p):
    """Independent count: how many pieces' swaths (distance <= r_p, within the flat ends) cover each point."""
    count = np.zeros(len(points), dtype=int)
    for seg in pieces:
        if isinstance(seg, Line):
            a, b = np.array(seg.start), np.array(seg.end)
            d = b - a
            t = (points - a) @ d / (d @ d)
            perp = np.abs((points - a) @ np.array([-d[1], d[0]])) / np.hypot(*d)
            count += ((t >= 0) & (t <= 1) & (perp <= r_p)).astype(int)
        else:
            rel = points - np.array(seg.center)
            ang = np.arctan2(rel[:, 1], rel[:, 0])
            dist = np.hypot(rel[:, 0], rel[:, 1])
            within = (((ang - seg.start_angle_rad) * seg.turn_sign) % (2 * math.pi)) <= abs(seg.sweep_rad)
            count += (within & (np.abs(dist - seg.radius_m) <= r_p)).astype(int)
    return count


@pytest.mark.parametrize("seed", range(6))
def test_the_target_is_the_field_less_the_union_of_every_zone_and_hole(seed):
    """Zones apart, in clusters that overlap or touch, across the field's edge, circles and
    outlines, and holes over zones: the field less the union of them all, though only those that
    meet another are unioned."""
    rng = np.random.default_rng(seed)
    field = Polygon([(0, 0), (120, 0), (120, 80), (60, 110), (0, 80)])
    zones = [Zone(f"t{i}", tuple(rng.uniform(-5, 125, 2)), float(rng.uniform(0.5, 4))) for i in range(40)]
    zones += [Zone("a", (30.0, 30.0), 3.0), Zone("b", (36.0, 30.0), 3.0)]  # touching
    square = ((70.0, 20.0), (80.0, 20.0), (80.0, 30.0), (70.0, 30.0))
    zones.append(Zone("shed", (75.0, 25.0), math.hypot(5.0, 5.0), outline=square))
    holes = [Polygon([(60, 40), (90, 40), (90, 60), (60, 60)]), Polygon([(10, 60), (20, 60), (15, 70)])]
    want = field.difference(shapely.union_all([*(zone_shape(z) for z in zones), *holes]))
    got = target_area(field, zones, holes)
    assert got.is_valid
    assert got.area == pytest.approx(want.area, rel=1e-12)
    assert got.symmetric_difference(want).area < 1e-9
    assert target_area(field, []) is field


def test_one_detour_skip_and_overlap_match_a_numeric_integration():
    # a 4 m swath pass at x = 2 in a 12 m wide field, a zone at (3, 15) r 2, detoured to the west
    field = Polygon([(0, 0), (12, 0), (12, 30), (0, 30)])
    zone = Zone("Z", (3.0, 15.0), 2.0)
    d = improved_detour(15.0, -1.0, 2.0, 1, 2.0)  # pass frame heading north: t to the west
    segs = [Line((0, 0), (d.s_from_m, 0)), *d.segments, Line((d.s_to_m, 0), (30, 0))]

    # pass frame (s north, t west) -> field (x = 2 - t, y = s): mirror and rotate each piece
    def to_field(seg):
        if isinstance(seg, Line):
            return Line((2 - seg.start[1], seg.start[0]), (2 - seg.end[1], seg.end[0]))
        # (s, t) -> (x, y) = (2 - t, s) is a reflection: angles a -> pi/2 - a... via points
        cx, cy = 2 - seg.center[1], seg.center[0]
        a0 = math.atan2(seg.start[0] - cy, 2 - seg.start[1] - cx)
        return Arc((cx, cy), seg.radius_m, a0, -seg.sweep_rad)

    pieces = [to_field(s) for s in segs]
    pieces += [Line((6.0, 30.0), (6.0, 0.0)), Line((10.0, 0.0), (10.0, 30.0))]
    target = target_area(field, [zone])
    cov = measure_coverage(field, target, list(enumerate(pieces)), 2.0)
    h = 0.02
    xs, ys = np.meshgrid(np.arange(h / 2, 12, h), np.arange(h / 2, 30, h))
    pts = np.column_stack((xs.ravel(), ys.ravel()))
    in_target = np.hypot(pts[:, 0] - 3.0, pts[:, 1] - 15.0) > 2.0
    n = _layers(pts, pieces, 2.0)[in_target]
    cell = h * h
    assert cov.skip_area_m2 == pytest.approx((n == 0).sum() * cell, rel=0.03, abs=0.05)
    assert cov.overlap_area_m2 == pytest.approx(np.clip(n - 1, 0, None).sum() * cell, rel=0.03, abs=0.05)
    assert cov.skip_area_m2 > 1.0 and cov.overlap_area_m2 > 1.0, "the detour does leave skip and overlap"


@pytest.mark.parametrize("name", ["paper_sec4", "paper_rz3", "pond", "farmyard"])
def test_section_control_cuts_waste_without_growing_skip(name):
    spec = load_mission(MISSIONS / f"{name}.toml")
    by = {c: plan_mission(spec, spray_control=c).coverage for c in ("pass", "section")}
    waste = {c: v.overlap_area_m2 + v.outside_area_m2 for c, v in by.items()}
    assert waste["section"] < waste["pass"] * 0.9, waste
    assert by["section"].skip_area_m2 <= by["pass"].skip_area_m2 * 1.01 + 1e-9


def test_pump_commands_lead_the_spray_by_the_latency():
    spec = load_mission(MISSIONS / "paper_sec4.toml")
    route = plan_mission(spec, spray_control="pass").route
    pos, on_cmd, on_spray = 0.0, None, None
    for r in route.segments:
        if on_cmd is None and r.pump:
            on_cmd = pos
        if on_spray is None and r.spraying:
            on_spray = pos
        pos += r.segment.length_m
    # the first pass starts at the route start: its command cannot lead; check the second pass
    starts = []
    pos, prev = 0.0, None
    for r in route.segments:
        if prev is not None and r.spraying and not prev.spraying:
            starts.append(pos)
        if prev is not None and r.pump and not prev.pump:
            starts.append(-pos)
        pos += r.segment.length_m
        prev = r
    spray_starts = sorted(s for s in starts if s > 0)
    cmd_starts = sorted(-s for s in starts if s < 0)
    # each command leads its spray by what the vehicle flies in the latency at its pace there (slow
    # out of a turn: well under the cruise speed's worth), never more than at cruise
    lead = spec.vehicle.speed_m_s * spec.vehicle.pump_latency_s
    assert spray_starts and all(any(0.0 <= s - c <= lead + 1e-6 for c in cmd_starts) for s in spray_starts)


# --- the fast paths against the plain geometry they replace ---------------------------------

from itertools import groupby  # noqa: E402

from gcs_planner.core import spray  # noqa: E402
from gcs_planner.core.coverage import LocalClip, footprints  # noqa: E402
from gcs_planner.core.segments import points_along  # noqa: E402
from gcs_planner.core.step_areas import piece_parts, ring_edges, strip_areas  # noqa: E402
from gcs_planner.pipeline import Stages  # noqa: E402


def test_slab_areas_match_the_overlay_of_each_slab():
    # a field corner with a hole, cut into slabs along a slanted direction
    geom = Polygon([(0, 0), (10, 1), (9, 8), (1, 9)], [[(3, 3), (5, 3), (4, 5)]])
    u = np.array([math.cos(0.3), math.sin(0.3)])
    origin = np.array([-1.0, -2.0])
    cuts = np.linspace(0.0, 14.0, 23)
    got = strip_areas(ring_edges(geom), origin, u, math.inf, cuts[:-1], cuts[1:])
    n = np.array([-u[1], u[0]])
    want = []
    for a, b in zip(cuts, cuts[1:]):
        slab = Polygon(
            [origin + a * u - 50 * n, origin + b * u - 50 * n, origin + b * u + 50 * n, origin + a * u + 50 * n]
        )
        want.append(slab.intersection(geom).area)
    assert got == pytest.approx(want, abs=1e-9)
    assert got.sum() == pytest.approx(geom.area, abs=1e-9)


def test_points_along_follow_lines_and_arcs():
    arc = Arc((4.0, 3.0), 3.0, math.pi, -1.0)  # a right turn from (1, 3)
    segs = [Line((1.0, 0.0), (1.0, 3.0)), arc, Line(arc.end, (9.0, 9.0))]
    d = np.array([0.0, 1.5, 3.0, 3.0 + 1.5, 6.0, 6.0 + segs[2].length_m])
    pts = points_along(segs, d)
    want = [(1, 0), (1, 1.5), (1, 3), arc.point_at_angle(math.pi - 0.5), arc.end, (9, 9)]
    assert pts == pytest.approx(np.array(want, dtype=float), abs=1e-12)


def test_local_clip_is_the_geometry_in_the_box():
    field = Polygon([(0, 0), (100, 0), (100, 60), (0, 60)])
    zones = [Zone(f"z{i}", (8.0 + 9 * i, 30.0 + (i % 3) * 9), 2.5 + (i % 2)) for i in range(10)]
    target = target_area(field, zones)
    clip = LocalClip(target)
    for box in [(5, 20, 30, 45), (-10, -10, 5, 70), (40, 0, 60, 60), (200, 200, 210, 210)]:
        assert clip.box(*box).symmetric_difference(target.intersection(shapely.box(*box))).area < 1e-9


@pytest.mark.parametrize("name", ["paper_sec4", "farmyard", "twenty_ha"])
def test_edge_steps_hold_every_step_not_wholly_on_new_target(name):
    """Brute force: every step's thin swath tested against what remains to spray; the steps left
    out of the exact search must all be wholly inside (on, nothing wasted)."""
    stages = Stages(load_mission(MISSIONS / f"{name}.toml"))
    route = stages.route()
    r_p = stages.problem.spray_radius_m
    blocks = [
        [r.segment for r in g]
        for _, g in groupby((r for r in route.segments if r.kind == "pass"), key=lambda r: r.pass_index)
    ]
    done = []
    for segs in blocks[:12]:
        total = sum(s.length_m for s in segs)
        n = math.ceil(total / 0.25)
        step = total / n
        remaining = stages.target.difference(shapely.union_all(done)) if done else stages.target
        found = set(spray._edge_steps(segs, n, step, remaining, r_p).tolist())
        at = np.linspace(0.0, total, 4 * n + 1)
        pts = points_along(segs, at[4 * np.arange(n)[:, None] + np.arange(5)].ravel()).reshape(-1, 5, 2)
        thin = shapely.buffer(shapely.linestrings(pts), r_p - 1e-3, cap_style="flat", quad_segs=8)
        outside = shapely.area(shapely.difference(thin, remaining)) > 1e-9
        assert set(np.flatnonzero(outside).tolist()) <= found
        done.append(shapely.union_all(footprints(segs, r_p)))


@pytest.mark.parametrize("seed", range(8))
def test_edge_steps_on_seeded_tilted_lines_against_every_steps_own_overlay(seed):
    """A tilted line cut into collinear pieces, then an arc; what remains: a box less seeded
    squares, one of them over the whole swath of a stretch (no edge of it inside the swath: the
    stretch is off it all the same), one edge of what remains along the line, inside its swath. Every step whose
    thin swath reaches beyond is found; every step found lies within a step of one that does
    (or of a joint or the arc)."""
    rng = np.random.default_rng(seed)
    heading = float(rng.uniform(0, 2 * math.pi))
    u = np.array([math.cos(heading), math.sin(heading)])
    cuts = np.sort(rng.uniform(5, 55, 3))
    ends = [(0.0, 0.0)] + [tuple(map(float, c * u)) for c in cuts] + [tuple(map(float, 60.0 * u))]
    segs = [Line(a, b) for a, b in zip(ends[:-1], ends[1:])]
    centre = np.array(ends[-1]) + 6.0 * np.array([-u[1], u[0]])
    segs.append(Arc(tuple(map(float, centre)), 6.0, heading - math.pi / 2, 1.0))
    r_p = 2.0
    squares = [
        shapely.box(*(c - h), *(c + h))
        for c, h in ((rng.uniform(0, 60, 1) * u + rng.normal(0, 2, 2), rng.uniform(0.3, 2)) for _ in range(6))
    ]
    whole = 20.0 * u  # a square over the swath round the 20 m mark
    squares.append(shapely.box(*(whole - 3.5), *(whole + 3.5)))
    left = np.array([-u[1], u[0]])  # an edge 1 m left of the line and along it, the far side cut out
    edge = shapely.Polygon([tuple(left - 5 * u), tuple(left + 65 * u), tuple(100 * left + 30 * u)])
    remaining = shapely.box(-100, -100, 100, 100).difference(
        shapely.union_all([*squares, edge] if seed % 2 else squares)
    )
    total = sum(seg.length_m for seg in segs)
    n = math.ceil(total / 0.25)
    step = total / n
    found = set(spray._edge_steps(segs, n, step, remaining, r_p).tolist())
    at = np.linspace(0.0, total, 4 * n + 1)
    pts = points_along(segs, at[4 * np.arange(n)[:, None] + np.arange(5)].ravel()).reshape(-1, 5, 2)
    thin = shapely.buffer(shapely.linestrings(pts), r_p - 1e-3, cap_style="flat", quad_segs=8)
    beyond = np.flatnonzero(shapely.area(shapely.difference(thin, remaining)) > 1e-9)
    assert set(beyond.tolist()) <= found
    assert len(beyond) > 20 and any(abs(i * step - 20.0) < 1.0 for i in beyond), "the square over the whole swath"
    near = set(beyond.tolist())
    joints = np.floor(np.cumsum([seg.length_m for seg in segs])[:-1] / step).astype(int)
    arc = range(int(sum(seg.length_m for seg in segs[:-1]) / step) - 1, n)
    for i in (*joints.tolist(), *arc):
        near.add(i)
    assert all(any(abs(i - j) <= 1 for j in near) for i in found)


def test_coverage_pictures_agree_with_the_figures():
    stages = Stages(load_mission(MISSIONS / "pond.toml"))
    _, cov = stages.sprayed(stages.route(), "section")
    assert cov.skip.area == pytest.approx(cov.skip_area_m2, rel=1e-6, abs=1e-6)
    assert 0.0 < cov.overlap.area <= cov.overlap_area_m2 + 1e-6


def test_compare_plans_each_route_once_and_builds_no_mission(monkeypatch, capsys):
    from gcs_planner import pipeline
    from gcs_planner.cli import main

    calls = {"route": 0, "build": 0, "spray": 0}

    def counting(name, fn):
        def wrapped(*a, **k):
            calls[name] += 1
            return fn(*a, **k)

        return wrapped

    monkeypatch.setattr(pipeline, "plan_route", counting("route", pipeline.plan_route))
    monkeypatch.setattr(pipeline, "build_bundle", counting("build", pipeline.build_bundle))
    monkeypatch.setattr(pipeline, "apply_spray_control", counting("spray", pipeline.apply_spray_control))
    assert main(["compare", str(MISSIONS / "paper_sec4.toml"), "--json"]) == 0
    # three turning strategies (their fastest is "auto") and the traditional detours
    assert calls == {"route": 4, "build": 0, "spray": 4}
    assert capsys.readouterr().out.startswith("{")


@pytest.mark.parametrize("name", ["farmyard", "twenty_ha"])
def test_skip_area_is_the_coverage_skip_exactly(name):
    """Section control's skip budget comes from ``skip_area``: the same sums as the full coverage."""
    from gcs_planner.core.coverage import skip_area

    stages = Stages(load_mission(MISSIONS / f"{name}.toml"))
    route = stages.route()
    pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.kind == "pass"]
    r_p = stages.problem.spray_radius_m
    full = measure_coverage(stages.problem.field, stages.target, pieces, r_p)
    assert full.skip_area_m2 > 0.0
    assert skip_area(stages.target, pieces, r_p) == full.skip_area_m2


def _tree_square(seed: int) -> dict:
    """A seeded 110 m square with 15 trees at least 12 m apart, passes at a random angle."""
    rng = np.random.default_rng(seed)
    centres: list[np.ndarray] = []
    while len(centres) < 15:
        c = rng.uniform(15.0, 95.0, 2)
        if not centres or np.min(np.hypot(*(np.asarray(centres) - c).T)) >= 12.0:
            centres.append(c)
    return {
        "schema": 1,
        "field": {"polygon": [[0, 0], [110, 0], [110, 110], [0, 110]], "pass_angle_deg": float(rng.uniform(0, 180))},
        "vehicle": {"spray_radius": 2.0, "speed": 3.0, "min_turn_radius": 2.0, "safety_distance": 0.5},
        "planner": {"spray_control": "section"},
        "obstacles": [
            {"name": f"t{i}", "center": [float(c[0]), float(c[1])], "radius": float(rng.uniform(0.5, 3.0))}
            for i, c in enumerate(centres)
        ],
    }


def _mission_or_square(case: str | int):
    """A bundled mission by name, or ``_tree_square`` of a seed."""
    from gcs_planner.spec import parse_mission

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tight turns at speed: what the vehicle does is not tested here
        if isinstance(case, str):
            return load_mission(MISSIONS / f"{case}.toml")
        return parse_mission(_tree_square(case), f"square{case}", MISSIONS)


@pytest.mark.parametrize("case", ["twenty_ha", "farmyard", 1, 2])
def test_each_pass_skip_is_its_strip_less_every_swath(case):
    """Per pass: its nominal strip on the target less the union of every spraying swath, by one
    plain overlay, equals the figure the pieces-and-parts search gives."""
    from gcs_planner.pipeline import coverage_of

    spec = _mission_or_square(case)
    stages = Stages(spec)
    route, cov = stages.sprayed(stages.route(), "section")
    r_p = stages.problem.spray_radius_m
    every = shapely.union_all(footprints([r.segment for r in route.segments if r.spraying], r_p))
    skips = {p.pass_index: p.skip_m2 for p in coverage_of(spec, route, stages.target, stages.problem).passes}
    assert skips == {p.pass_index: p.skip_m2 for p in cov.passes}
    strips = footprints([Line(pp.pass_.start, pp.pass_.end) for pp in route.plan.passes], r_p)
    plain = {
        pp.pass_.index: float(strip.intersection(stages.target).difference(every).area)
        for pp, strip in zip(route.plan.passes, strips)
    }
    assert any(v > 1e-3 for v in plain.values())
    for k, v in skips.items():
        assert v == pytest.approx(plain[k], abs=1e-6), k


def _g1_path(pieces: list[tuple], heading: float = 0.3) -> list:
    """A tangent-continuous path from the origin: ("L", length) and ("A", radius, sweep) pieces
    (a positive sweep turns left)."""
    from gcs_planner.core.segments import Arc as _Arc

    p, h, out = np.zeros(2), heading, []
    for piece in pieces:
        if piece[0] == "L":
            q = p + piece[1] * np.array([math.cos(h), math.sin(h)])
            out.append(Line(tuple(p), tuple(q)))
            p = q
        else:
            _, radius, sweep = piece
            a0 = h - math.pi / 2 if sweep > 0 else h + math.pi / 2
            centre = p - radius * np.array([math.cos(a0), math.sin(a0)])
            arc = _Arc(tuple(centre), radius, a0, sweep)
            out.append(arc)
            p, h = np.array(arc.end), h + sweep
    return out


def _step_swaths(segs: list, r_p: float, step_m: float) -> list:
    """Every step's swath as section control weighs it: the swaths of its parts of the pieces, or
    for a step on an arc tighter than r_p, its chords' buffer."""
    from gcs_planner.core.segments import split_segment

    total = sum(seg.length_m for seg in segs)
    n, _, at = spray._step_grid(total, step_m)
    parts = piece_parts(segs, at[0:-1:4], at[4::4])
    tight = spray._tight_steps(segs, parts, n, r_p)
    out: list = [[] for _ in range(n)]
    for k, js, a, b in parts:
        for j, lo, hi in zip(js.tolist(), a.tolist(), b.tolist()):
            seg = segs[k]
            if hi - lo > 1e-9 and not tight[j]:
                if hi < seg.length_m - 1e-12:
                    seg = split_segment(seg, hi)[0]
                if lo > 1e-12:
                    seg = split_segment(seg, lo)[1]
                out[j].append(footprint(seg, r_p))
    chords = spray._chord_swaths(segs, at, np.flatnonzero(tight), [r_p])[0]
    for j, swath in zip(np.flatnonzero(tight).tolist(), chords):
        out[j] = [swath]
    return [shapely.union_all(parts) for parts in out if parts]


def test_a_pass_reach_and_box_hold_every_step_swath():
    """A pass's reach and box hold the swath of every step it weighs, the steps on arcs tighter
    than the boom's half width too, whose chords' buffers (flat ends square to a chord) stick out
    of the pieces' swaths: a review's path (a wide arc, then within a step a tight one) and seeded
    tangent-continuous paths of tight and wide arcs and short lines."""
    rng = np.random.default_rng(23)
    cases = [(0.5, [("A", 1.0, 0.22), ("A", 0.15, -0.3), ("L", 2.0)])]
    for _ in range(40):
        r_p = float(rng.choice([0.5, 2.0, 3.0]))
        pieces: list[tuple] = []
        for _ in range(int(rng.integers(2, 6))):
            kind = rng.choice(["L", "tight", "wide"])
            sweep = float(rng.choice([-1, 1]) * rng.uniform(0.05, 2.5))
            if kind == "L":
                pieces.append(("L", float(rng.choice([0.02, rng.uniform(0.05, 3.0)]))))
            else:
                radius = rng.uniform(0.1, r_p) if kind == "tight" else rng.uniform(r_p, 3 * r_p)
                pieces.append(("A", float(radius), sweep))
        cases.append((r_p, pieces))
    tight_seen = 0
    for r_p, pieces in cases:
        segs = _g1_path(pieces, heading=float(rng.uniform(-math.pi, math.pi)))
        section = spray._Section(Polygon(), Polygon(), r_p, spray.SprayControl(mode="section"), lambda: (0.0, {}), segs)
        reach = shapely.union_all(section._reach(segs, section._tight_reach(segs)))
        box = shapely.box(*section._near(segs))
        for swath in _step_swaths(segs, r_p, section.control.step_m):
            # (a step at the pass's end ends where its piece's swath does: rounding, 1e-16 m²)
            assert swath.difference(reach).area < 1e-12 and box.covers(swath), (r_p, pieces)
        tight_seen += any(isinstance(seg, Arc) and seg.radius_m < r_p for seg in segs)
    assert tight_seen > 20


def test_arc_hulls_hold_every_arc_swath():
    """Which earlier swaths a pass meets is tested against polygons round its arcs' swaths: each
    must hold the swath, on seeded arcs of every radius and sweep, both ways round; round an arc
    tighter than the boom's half width, all within that of the arc's chords (the steps there are
    their chords' buffers) and of its centre."""
    rng = np.random.default_rng(7)
    arcs = [
        Arc(
            (float(rng.uniform(-50, 50)), float(rng.uniform(-50, 50))),
            float(rng.choice([0.5, 2.0, 3.0, rng.uniform(0.2, 20.0)])),
            float(rng.uniform(-math.pi, math.pi)),
            float(rng.choice([-1.0, 1.0]) * rng.uniform(0.01, 2.0 * math.pi)),
        )
        for _ in range(300)
    ]
    tight_seen = 0
    for width, boom in ((0.5, 0.5), (3.0, 3.0), (2.01, 2.0), (3.01, 3.0)):  # (the reach, the boom's half width)
        hulls = np.array(spray._arc_hulls(arcs, width, boom), dtype=object)
        assert all(hull.is_valid for hull in hulls)
        held = shapely.covers(hulls, footprints(arcs, width))
        assert held.all(), [arcs[i] for i in np.flatnonzero(~held)][:3]
        tight = [i for i, arc in enumerate(arcs) if arc.radius_m < boom]
        tight_seen += len(tight)
        discs = [Point(arcs[i].center).buffer(arcs[i].radius_m + boom, 64) for i in tight]
        assert shapely.covers(hulls[tight], discs).all()
    assert tight_seen > 100


@pytest.mark.parametrize("case", ["rotated_quad", "farmyard", 3, "tight"])
def test_a_pass_reach_finds_every_earlier_swath_under_its_steps(case, monkeypatch):
    """What remains to spray under a pass is its target less the earlier swaths its reach meets:
    each weighed step's areas and the steps found at edges are those of the target less every
    earlier swath (seeded tree squares at random pass angles; "tight": turns tighter than the
    boom's half width, whose steps are their chords' buffers)."""
    if case == "tight":
        data = _tree_square(9)
        data["vehicle"].update(spray_radius=3.0, min_turn_radius=1.0)
        from gcs_planner.spec import parse_mission

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            spec = parse_mission(data, "tight", MISSIONS)
    else:
        spec = _mission_or_square(case)
    stages = Stages(spec)
    route, p = stages.route(), stages.problem
    weigh, edges = spray._Section._weigh, spray._edge_steps
    seen = {"weighed": 0, "tight": 0}

    def everything_less(section, geom):  # (``geom`` is cut to the pass's box: the swaths there are all that count)
        near = [g for g in section.done if g.intersects(shapely.box(*geom.bounds))] if not geom.is_empty else []
        return geom.difference(shapely.union_all(near)) if near else geom

    def checked_weigh(self, segs, at, idx, geoms):
        got = weigh(self, segs, at, idx, geoms)
        want = weigh(self, segs, at, idx, (everything_less(self, geoms[1]), *geoms[1:]))
        assert got[0] == pytest.approx(want[0], abs=1e-7)
        seen["weighed"] += len(idx)
        parts = piece_parts(segs, at[4 * idx], at[4 * idx + 4])
        seen["tight"] += int(spray._tight_steps(segs, parts, len(idx), self.r_p).sum())  # steps weighed as chords
        return got

    monkeypatch.setattr(spray._Section, "_weigh", checked_weigh)
    section_of = {}
    init = spray._Section.__init__

    def remember(self, *a, **k):
        init(self, *a, **k)
        section_of["it"] = self

    def checked_edges(segs, n, step, remaining, r_p, thin=None):
        got = edges(segs, n, step, remaining, r_p, thin)
        section = section_of["it"]
        box = section._near(segs)
        want = edges(segs, n, step, everything_less(section, section.target.box(*box)), r_p, thin)
        assert got.tolist() == want.tolist()
        return got

    monkeypatch.setattr(spray._Section, "__init__", remember)
    monkeypatch.setattr(spray, "_edge_steps", checked_edges)
    control = replace(spec.spray_control(), mode="section")
    spray.apply_spray_control(route, p.field, stages.target, p.spray_radius_m, control)
    assert seen["weighed"] > 100
    assert case != "tight" or seen["tight"] > 20


@pytest.mark.parametrize("name", ["ditch", "farmyard", "paper_sec4"])
def test_section_control_does_not_switch_off_for_rounding_noise(name, monkeypatch):
    """A stretch whose switch-off avoids no waste is never switched off, however the rounding of
    its areas falls: seeded noise of 1e-12 m² on every weighed step leaves every on-run where it
    was. (ditch once switched off 1.2 m of a pass, 2.04 m² of skip, for a gain of 1e-16 m².)"""
    stages = Stages(load_mission(MISSIONS / f"{name}.toml"))
    route, p = stages.route(), stages.problem
    control = stages.spec.spray_control()
    plain = spray.apply_spray_control(route, p.field, stages.target, p.spray_radius_m, control)
    rng = np.random.default_rng(5)
    weigh = spray._Section._weigh

    def noisy(self, *args):
        return tuple(a + rng.uniform(-1e-12, 1e-12, len(a)) for a in weigh(self, *args))

    monkeypatch.setattr(spray._Section, "_weigh", noisy)
    shaken = spray.apply_spray_control(route, p.field, stages.target, p.spray_radius_m, control)

    def on_runs(r):
        return [(round(x.segment.start[0], 6), round(x.segment.start[1], 6)) for x in r.segments if x.spraying]

    assert control.mode == "section"
    assert on_runs(shaken) == on_runs(plain)


@pytest.mark.parametrize("kind", ["plain", "holes", "shells"])
def test_local_clips_in_bulk_are_the_clips_one_at_a_time(kind):
    """``LocalClip.boxes`` cuts every box in one go: bit for bit what ``box`` gives each alone
    (a field, a field with holes, two fields with holes, boxes inside, across and outside)."""
    rng = np.random.default_rng({"plain": 1, "holes": 2, "shells": 3}[kind])
    field = Polygon([(0, 0), (100, 0), (110, 80), (-5, 90)])
    holes = [shapely.Point(c).buffer(r) for c, r in zip(rng.uniform(5, 95, (12, 2)), rng.uniform(0.5, 4, 12))]
    geom = field if kind == "plain" else field.difference(shapely.union_all(holes))
    if kind == "shells":
        geom = geom.difference(Polygon([(40, -10), (55, -10), (60, 100), (45, 100)]))
        assert geom.geom_type == "MultiPolygon"
    lo = rng.uniform(-30, 110, (200, 2))
    bounds = np.column_stack((lo, lo + rng.uniform(0, 50, (200, 2))))
    got = LocalClip(geom).boxes(bounds)
    want = [LocalClip(geom).box(*b) for b in bounds.tolist()]
    assert [g.wkb for g in got] == [w.wkb for w in want]
    assert 0 < sum(g.is_empty for g in got) < 100  # boxes outside, and most inside
    holed = shapely.get_num_interior_rings(shapely.get_parts(got)) > 0
    assert holed.any() == (kind != "plain")  # some boxes hold a whole hole


def test_clips_expected_ahead_are_the_clips_asked_for():
    """``LocalClip.expect`` cuts the boxes to come in bulk: each box asked for gets its own clip,
    in order, with a box asked twice in a row and one never expected."""
    geom = Polygon([(0, 0), (100, 0), (100, 80), (0, 80)]).difference(shapely.Point(50, 40).buffer(5))
    rng = np.random.default_rng(4)
    lo = rng.uniform(-10, 90, (80, 2))
    boxes = [tuple(b) for b in np.column_stack((lo, lo + rng.uniform(1, 30, (80, 2)))).tolist()]
    boxes[10] = boxes[9]
    clip = LocalClip(geom)
    clip.expect(boxes)
    asked = boxes[:40] + [(1.0, 1.0, 2.0, 2.0)] + boxes[40:]
    got = [clip.box(*b) for b in asked]
    assert [g.wkb for g in got] == [LocalClip(geom).box(*b).wkb for b in asked]
    assert clip._next == len(boxes)  # every expected box came from the cuts ahead


@pytest.mark.parametrize("case", ["twenty_ha", 3, 4])
def test_passes_ruled_out_by_their_turned_boxes_change_no_figure(case, monkeypatch):
    """Tilted passes: earlier swaths whose boxes in the passes' frame lie apart are not tested
    exactly, in section control and in coverage. The route and every figure are the same as
    with the plain boxes alone, and the turned boxes do rule pairs out."""
    from gcs_planner.core import coverage

    spec = _mission_or_square(case)

    def run():
        stages = Stages(spec)
        route, cov = stages.sprayed(stages.route(), "section")
        pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.spraying]
        return route.segments, cov, coverage._NewCover(stages.target, pieces, stages.problem.spray_radius_m)

    segments, cov, cover = run()
    assert cover.turned is not None
    n = len(cover.mines)
    src, hit = cover.tree.query(cover.mines)
    earlier = hit < src
    apart = earlier & ~coverage.turned_meet(cover.turned[hit], cover.turned[src])
    assert apart.any()  # pairs the plain boxes keep
    assert not shapely.intersects(cover.mines[hit[apart]], cover.mines[src[apart]]).any()
    monkeypatch.setattr(coverage, "pass_frame", lambda segs: None)
    monkeypatch.setattr(spray, "pass_frame", lambda segs: None)
    plain_segments, plain_cov, plain_cover = run()
    assert plain_cover.turned is None and n == len(plain_cover.mines)
    assert segments == plain_segments
    assert cov == plain_cov


def test_swaths_side_by_side_meet_in_their_turned_boxes():
    """Neighbouring swaths of tilted passes share an edge exactly: their turned boxes meet; a
    millimetre apart they do not."""
    from gcs_planner.core.coverage import pass_frame, turned_bounds, turned_meet

    h = math.radians(37.0)
    u, n = np.array([math.cos(h), math.sin(h)]), np.array([-math.sin(h), math.cos(h)])
    lines = [Line(tuple(k * 4.0 * n), tuple(k * 4.0 * n + 300.0 * u)) for k in range(3)]
    frame = pass_frame(lines)
    assert frame == pytest.approx(tuple(u))
    apart = Line(tuple(8.001 * n + 10.0 * u), tuple(8.001 * n + 200.0 * u))  # its swath 1 mm off the second
    boxes = turned_bounds(footprints([*lines, apart], 2.0), frame)
    assert turned_meet(boxes[[0, 1]], boxes[[1, 2]]).all()
    assert shapely.intersects(footprints(lines[:2], 2.0), footprints(lines[1:], 2.0)).all()
    assert not turned_meet(boxes[[1]], boxes[[3]]).any()
    assert pass_frame([Line((0.0, 0.0), (0.0, 50.0))]) is None  # the map's own frame: plain boxes


def _random_arcs(seed: int, n: int) -> list[Arc]:
    rng = np.random.default_rng(seed)
    return [
        Arc(
            (float(rng.uniform(-50, 50)), float(rng.uniform(-50, 50))),
            float(rng.uniform(2.0, 30.0)),
            float(rng.uniform(-math.pi, math.pi)),
            float(rng.choice([-1, 1]) * rng.uniform(0.05, 2 * math.pi)),
        )
        for _ in range(n)
    ]


def test_shared_arc_footprints_are_the_footprints_built_once(monkeypatch):
    """Shared footprints are bit for bit those built without sharing; each arc's is built once,
    whoever asks, and ``keep_only`` forgets the others."""
    from gcs_planner.core import coverage

    arcs = _random_arcs(5, 40)
    segs = [*arcs[:25], Line((0.0, 0.0), (10.0, 3.0)), *arcs[25:]]
    plain = footprints(segs, 2.0)
    built: list[int] = []
    real = coverage._annular_sectors
    monkeypatch.setattr(coverage, "_annular_sectors", lambda a, r: (built.append(len(a)), real(a, r))[1])
    shared = coverage.SharedFootprints()
    first = footprints(segs[:30], 2.0, shared)
    again = footprints(segs[10:], 2.0, shared)
    assert built == [29, 11]  # 29 arcs, then the 11 not asked for before
    for got, want in zip([*first, *again[20:]], plain):
        np.testing.assert_array_equal(shapely.get_coordinates(got), shapely.get_coordinates(want))
    assert all(a is b for a, b in zip(first[10:25], again[:15]))  # the same polygons
    shared.keep_only(arcs[:3])
    footprints(arcs[:5], 2.0, shared)
    assert built[-1] == 2


def test_section_control_prepares_no_shared_footprint():
    """A pass sprayed as one arc: what section control remembers of it (and prepares, an index
    GEOS builds lazily, unsafe across threads) is a copy, not the footprint coverage shares."""
    from gcs_planner.core import coverage
    from gcs_planner.core.route import RouteSegment

    arc = Arc((0.0, 0.0), 10.0, 0.0, 2.0)
    field = Polygon([(-20, -20), (20, -20), (20, 20), (-20, 20)])
    shared = coverage.SharedFootprints()
    section = spray._Section(field, field, 2.0, spray.SprayControl(mode="section"), lambda: (0.0, {}), [arc], shared)
    section.runs([RouteSegment(arc, 3.0, True, "pass", None, 0)], arc.length_m)
    (mine,) = shared.arcs([arc], 2.0)
    assert shapely.is_prepared(section.done[-1]) and not shapely.is_prepared(mine)
    assert shapely.equals_exact(section.done[-1], mine, 0.0)


def test_a_vertex_on_a_tilted_edge_meets_it_in_the_turned_boxes():
    """Polygons that GEOS says meet (a vertex on the other's tilted edge) meet in their turned
    boxes too: turned, such a pair can seem a rounding error apart (up to 1e-13 m within 1 km),
    which the margin covers and no margin would not."""
    from gcs_planner.core.coverage import boxes_meet, pass_frame, turned_bounds, turned_meet

    rng = np.random.default_rng(21)
    a_boxes, b_boxes = [], []
    for _ in range(3000):
        h = float(rng.uniform(0.0, 2.0 * math.pi))
        start = rng.uniform(-1000.0, 1000.0, 2)
        line = Line(tuple(start), tuple(start + rng.uniform(5.0, 300.0) * np.array([math.cos(h), math.sin(h)])))
        a = footprints([line], 2.0)[0]
        p0, p1 = np.asarray(a.exterior.coords[0]), np.asarray(a.exterior.coords[1])  # its left side
        q = p0 + rng.uniform(0.01, 0.99) * (p1 - p0)
        out = np.array([-math.sin(h), math.cos(h)])  # away from the swath
        b = Polygon([tuple(q), tuple(q + 3.0 * out + (p1 - p0) * 0.01), tuple(q + 3.0 * out - (p1 - p0) * 0.01)])
        if not a.intersects(b):
            continue
        frame = pass_frame([line])
        turned = turned_bounds(np.array([a, b], dtype=object), frame)
        a_boxes.append(turned[0])
        b_boxes.append(turned[1])
    a_arr, b_arr = np.array(a_boxes), np.array(b_boxes)
    assert len(a_arr) > 1000
    assert turned_meet(a_arr, b_arr).all()
    assert not boxes_meet(a_arr, b_arr).all()  # some would be apart without the margin


@pytest.mark.parametrize("case", ["twenty_ha", 1])
def test_pass_controls_unions_are_the_unions_section_control_builds(case):
    """The swath unions pass control's skip hands to section control are, to the bit, the unions
    section control would build of the same pieces; a pass of one piece (its own footprint,
    maybe shared) is not handed over."""
    from gcs_planner.core.bands import swath_unions
    from gcs_planner.core.coverage import skip_and_unions

    stages = Stages(_mission_or_square(case))
    route = stages.route()
    pieces = [(r.pass_index or 0, r.segment) for r in route.segments if r.kind == "pass"]
    r_p = stages.problem.spray_radius_m
    skip, unions = skip_and_unions(stages.target, pieces, r_p)
    assert skip == measure_coverage(stages.problem.field, stages.target, pieces, r_p).skip_area_m2
    by_pass: dict[int, list] = {}
    for k, seg in pieces:
        by_pass.setdefault(k, []).append(seg)
    assert set(unions) == {k for k, segs in by_pass.items() if len(segs) > 1}
    for k, (segs, union) in unions.items():
        assert list(segs) == by_pass[k]
        fresh = swath_unions([list(segs)], [footprints(list(segs), r_p)], r_p)[0][0]
        assert shapely.to_wkb(union) == shapely.to_wkb(fresh), k


@pytest.mark.parametrize("case", ["twenty_ha", 1])
def test_section_control_takes_the_unions_of_the_passes_it_sprays_whole(case, monkeypatch):
    """Passes that section control sprays whole take their union from pass control's skip; the
    others build their own. The route is the route with every union built by section control."""
    built: list[int] = []
    real_unions, real_skip = spray.swath_unions, spray.skip_and_unions
    monkeypatch.setattr(spray, "swath_unions", lambda *a: (built.append(1), real_unions(*a))[1])
    spec = _mission_or_square(case)
    stages = Stages(spec)
    shared = stages.switched(stages.route(), "section")
    n_shared = len(built)
    monkeypatch.setattr(spray, "skip_and_unions", lambda *a: (real_skip(*a)[0], {}))
    built.clear()
    alone = Stages(spec)
    own = alone.switched(alone.route(), "section")
    assert own.segments == shared.segments
    passes = len({r.pass_index for r in own.segments if r.kind == "pass"})
    assert len(built) == passes
    # fewer: the passes sprayed whole once a stretch asked for the budget (twenty_ha: 52 of 70)
    assert 0 < n_shared < passes


@pytest.mark.parametrize("case", ["twenty_ha", 1])
def test_what_section_control_remembers_of_each_pass_is_what_it_sprays(case, monkeypatch):
    """The swath section control remembers of a pass (what later passes find sprayed) is the union
    of the pieces it sprays there: passes it sprays in part too, after pass control's skip was found."""
    made: list[spray._Section] = []

    class Kept(spray._Section):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(spray, "_Section", Kept)
    stages = Stages(_mission_or_square(case))
    out = stages.switched(stages.route(), "section")
    (section,) = made
    assert section._budget is not None  # pass control's skip was found
    blocks = [list(g) for _, g in groupby([r for r in out.segments if r.kind == "pass"], key=lambda r: r.pass_index)]
    sprayed = [[r.segment for r in b if r.spraying] for b in blocks]
    assert any(segs and len(segs) < len(b) for segs, b in zip(sprayed, blocks))  # some passes in part
    sprayed = [segs for segs in sprayed if segs]
    assert len(section.done) == len(sprayed)
    r_p = stages.problem.spray_radius_m
    for done, segs in zip(section.done, sprayed):
        assert done.area == pytest.approx(shapely.union_all(footprints(segs, r_p)).area, abs=1e-6)
