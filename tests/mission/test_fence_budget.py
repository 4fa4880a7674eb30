"""The fence budget: a tight inclusion polygon, every zone once, circles where they fit, the riskiest zones kept."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from gcs_planner.cli import main
from gcs_planner.core.obstacles import Zone
from gcs_planner.mission.fence import RISK, plan_fence
from gcs_planner.mission.items import Cmd
from gcs_planner.mission.profiles import PROFILES
from gcs_planner.mission.validate import validate_bundle
from gcs_planner.pipeline import checks_for, plan_mission
from gcs_planner.spec import load_mission
from tests.conftest import MISSIONS

AP = PROFILES["ardupilot"]
LIMITS = {"fence_capacity": AP.fence_capacity, "max_circles": AP.max_fence_circles, "max_vertices": 69}
FIELD7 = Polygon([(0, 0), (400, 0), (430, 143), (381, 286), (190, 314), (29, 276), (-19, 133)])


def _lawnmower(poly: Polygon, step: float) -> np.ndarray:
    """Passes across ``poly`` every ``step`` m, joined end to end (a route-like line inside it)."""
    x0, y0, x1, y1 = poly.bounds
    pts = []
    for k, y in enumerate(np.arange(y0 + step / 2, y1, step)):
        seg = poly.intersection(LineString([(x0 - 1, y), (x1 + 1, y)]))
        if seg.is_empty or seg.geom_type != "LineString":
            continue
        a, b = seg.coords[0], seg.coords[-1]
        pts += [a, b] if k % 2 == 0 else [b, a]
    return np.array(pts)


@pytest.mark.parametrize("tol", [0.5, 2.0])
def test_inclusion_of_a_7_corner_field_contains_the_flight_area_within_the_stated_tolerance(tol):
    area = FIELD7.buffer(8.0)  # the flight area: round corners, 71 vertices
    fence = plan_fence(area, (), _lawnmower(FIELD7, 7.0), tolerance_m=tol, **LIMITS)
    inclusion = Polygon(fence.inclusion)
    assert inclusion.contains(area), "the route's whole flight area is inside the fence"
    assert fence.inclusion_beyond_m <= tol + 1e-9
    assert inclusion.exterior.hausdorff_distance(area) <= tol + 0.05  # measured independently (vertices only)
    assert len(fence.inclusion) <= (14 if tol == 2.0 else 21), len(fence.inclusion)  # was 49 for this field
    assert len(area.exterior.coords) - 1 > 3 * len(fence.inclusion)


def _pond_zone():
    pond = Polygon([(170, 115), (220, 105), (240, 152), (190, 180), (162, 152)])
    outline = pond.buffer(0.6, join_style="round")  # the keep-out polygon (holes: 0.6 m), many corners
    c = outline.centroid
    radius = max(c.distance(Point(p)) for p in outline.exterior.coords)
    return pond, outline, Zone("hole1", (c.x, c.y), radius, tuple(outline.exterior.coords)[:-1])


@pytest.mark.parametrize("hug", [False, True])
def test_a_hole_is_fenced_once_by_its_outline_where_its_circle_would_cover_the_route(hug):
    pond, outline, hole = _pond_zone()
    ring = np.array(outline.exterior.coords)
    south = ring[ring[:, 1] < 130.0] + [0.0, 0.0 if hug else -1.5]  # along it, or 1.5 m off it
    route = np.vstack([[[0.0, 95.0]], south[np.argsort(south[:, 0])], [[400.0, 95.0], [400.0, 300.0], [0.0, 300.0]]])
    assert not LineString(route).intersects(outline.buffer(-1e-3)), "the route keeps out of the keep-out polygon"
    assert LineString(route).intersects(Point(hole.center).buffer(hole.radius_m)), "but not out of its circle"
    fence = plan_fence(FIELD7.buffer(8.0), (hole,), route, inner_m=0.3, **LIMITS)
    assert fence.fenced == ("hole1",) and not fence.circles, "one polygon, no circle besides it"
    (poly,) = fence.exclusions
    fenced = Polygon(poly.vertices)
    assert fenced.contains(pond), "the pond itself is inside its exclusion polygon"
    assert not LineString(route).intersects(fenced.buffer(-1e-3)), "the route never enters it"
    assert len(poly.vertices) < (len(outline.exterior.coords) - 1) / 2, "simplified"


def test_a_small_polygon_zone_whose_circle_stays_off_the_route_is_one_circle():
    shed = Polygon([(100, 100), (104, 100), (104, 103), (100, 103)]).buffer(1.0, join_style="mitre")
    c = shed.centroid
    zone = Zone("shed", (c.x, c.y), 3.6, tuple(shed.exterior.coords)[:-1])
    route = np.array([[0.0, 50.0], [300.0, 50.0], [300.0, 150.0], [0.0, 150.0]])
    fence = plan_fence(FIELD7.buffer(8.0), (zone,), route, **LIMITS)
    assert [c.zones for c in fence.circles] == [("shed",)] and not fence.exclusions


def test_when_the_fence_is_full_the_riskiest_zones_stay_and_the_rest_are_named_in_risk_order():
    route = np.array([[-5.0, 2.0], [200.0, 2.0]])  # between the zones: no two can merge
    zones = tuple(Zone(f"Z{i}", (10.0 * i, -3.0 if i % 2 else 7.0), 1.0 + 0.1 * i) for i in range(20))
    area = Polygon([(-20, -20), (220, -20), (220, 20), (-20, 20)])
    fence = plan_fence(area, zones, route, fence_capacity=14, max_circles=42, max_vertices=69)
    assert fence.item_count <= 14 and len(fence.left_out) == 20 - len(fence.circles)
    risk = {
        z.name: np.pi * z.radius_m**2 / (1 + LineString(route).distance(Point(z.center).buffer(z.radius_m)))
        for z in zones
    }
    kept = [n for c in fence.circles for n in c.zones]
    assert min(risk[n] for n in kept) >= max(risk[n] for n in fence.left_out), "the riskiest zones are in the fence"
    assert list(fence.left_out) == sorted(fence.left_out, key=lambda n: -risk[n]), "named biggest risk first"


@pytest.mark.parametrize("name", ["twenty_ha", "twelve_ha_pond"])
def test_bundled_fields_fit_the_ardupilot_fence_with_every_zone_in_it(name):
    spec = load_mission(MISSIONS / f"{name}.toml")
    planned = plan_mission(spec)
    fence, bundle = planned.fence, planned.bundle
    assert sorted(fence.fenced) == sorted(z.name for z in spec.zones()), "every zone, each once"
    assert not fence.left_out
    items = bundle.fence
    circles = [f for f in items if f.command == Cmd.NAV_FENCE_CIRCLE_EXCLUSION]
    assert len(items) <= AP.fence_capacity and len(circles) <= AP.max_fence_circles
    assert all(f.param1 <= AP.max_fence_vertices for f in items if f.command != Cmd.NAV_FENCE_CIRCLE_EXCLUSION)
    assert not [f for f in validate_bundle(bundle, checks_for(spec)) if f.mission_type == "fence"]
    inclusion = Polygon(fence.inclusion)
    assert inclusion.contains(LineString(planned.route.sampled(0.05)[0]))
    assert len(fence.inclusion) <= 3 * len(spec.field.polygon)
    assert fence.inclusion_beyond_m <= spec.mission.fence_tolerance_m


def test_the_summary_and_report_name_the_zones_left_out(tmp_path, capsys):
    trees = "".join(
        f'[[obstacles]]\nname = "t{i}"\ncenter = [{10 + 8 * i}, {12 if i % 2 else 28}]\nradius = 1.0\n'
        for i in range(12)
    )
    path = tmp_path / "m.toml"
    path.write_text(
        "[mission]\norigin = { lat = 47.3977, lon = 8.5456, alt = 488.0 }\nfence_capacity = 10\n"
        "[field]\npolygon = [[0, 0], [110, 0], [110, 40], [0, 40]]\n"
        "[vehicle]\nspray_radius = 2.0\nspeed = 4.0\nmin_turn_radius = 2.0\nmax_lateral_accel = 8.0\n" + trees
    )
    assert main(["plan", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    left = report["fence_left_out"]
    assert left and report["fence_items"] <= 10
    assert main(["plan", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    (row,) = [line for line in lines if line.startswith("fence left out")]
    assert row.split()[3] == str(len(left)) and row.endswith(", ".join(left)), row
    assert any(RISK in line for line in lines)


def test_once_the_circles_run_out_a_circle_zone_goes_in_as_a_polygon_inside_its_circle():
    route = np.array([[-5.0, 0.0], [200.0, 0.0], [200.0, 4.0], [-5.0, 4.0]])  # passes touching each zone, both sides
    zones = tuple(Zone(f"T{i}", (20.0 * i, 2.0), 2.0) for i in range(6))
    area = Polygon([(-20, -20), (220, -20), (220, 20), (-20, 20)])
    fence = plan_fence(area, zones, route, fence_capacity=70, max_circles=2, max_vertices=69, inner_m=0.3)
    assert len(fence.circles) == 2 and len(fence.exclusions) == 4 and not fence.left_out
    line = LineString(route)
    for p in fence.exclusions:
        z = next(z for z in zones if z.name == p.zone)
        poly = Polygon(p.vertices)
        assert Point(z.center).buffer(z.radius_m + 1e-9).contains(poly), "inside the zone: the route never enters"
        assert poly.contains(Point(z.center).buffer(z.radius_m - 0.6, quad_segs=64)), "and covers what it keeps out"
        assert not line.intersects(poly.buffer(-1e-3))
    without = plan_fence(area, zones, route, fence_capacity=70, max_circles=2, max_vertices=69)
    assert len(without.left_out) == 4, "with no margin to spare inside the zones, they are named instead"


def test_each_zones_risk_is_its_keep_out_area_over_one_plus_its_distance_from_the_route():
    """``RISK`` from the bulk queries: each zone's own keep-out polygon (a circle's as
    ``Point.buffer`` draws it, a polygon zone's outline), and the route's distance from it."""
    from gcs_planner.mission.fence import _risks

    route = _lawnmower(FIELD7, 6.0)
    rng = np.random.default_rng(4)
    zones = [
        Zone(f"tree{i}", (float(x), float(y)), float(r))
        for i, (x, y, r) in enumerate(zip(rng.uniform(0, 400, 40), rng.uniform(0, 300, 40), rng.uniform(0.5, 6, 40)))
    ]
    zones.append(Zone("shed", (200.0, 150.0), 15.0, outline=((190.0, 140.0), (212.0, 141.0), (205.0, 163.0))))
    risk, centre = _risks(tuple(zones), route)
    line = LineString(route)
    for z in zones:
        shape = Polygon(z.outline) if z.outline is not None else Point(z.center).buffer(z.radius_m)
        assert risk[z.name] == pytest.approx(shape.area / (1.0 + line.distance(shape)), rel=1e-12, abs=1e-12)
        assert centre[z.name] == pytest.approx(line.distance(Point(z.center)), rel=1e-12, abs=1e-12)


def test_a_zones_risk_measures_the_route_from_its_shape_not_its_centre():
    """A long shed: the route's nearest segment to its centre is not the one nearest its far
    end. Its risk takes the latter (the search keeps every segment within the shape's reach)."""
    from gcs_planner.mission.fence import _risks

    outline = ((-1.0, -0.5), (20.0, -0.5), (20.0, 0.5), (-1.0, 0.5))
    shed = Zone("shed", (0.0, 0.0), math.hypot(20.0, 0.5), outline=outline)
    # past the centre 3 m away on the left; then along x = 21, 1 m beyond the shed's far end
    route = np.array([[-5.0, 3.0], [-1.0, 3.0], [-1.0, 40.0], [21.0, 40.0], [21.0, -40.0]])
    risk, centre = _risks((shed,), route)
    assert centre["shed"] == pytest.approx(math.hypot(1.0, 3.0))
    assert risk["shed"] == pytest.approx(Polygon(outline).area / (1.0 + 1.0))
