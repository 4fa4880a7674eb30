"""A planned route -> the mission bundle (mission, fence, rally) for one autopilot."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

from ..core.route import Route
from ..geo import LocalFrame
from .bundle import MissionBundle
from .convert import MissionSettings, route_to_mission
from .fence import FENCE_TOLERANCE_M, FencePlan, fence_items, plan_fence, rally_items
from .profiles import AutopilotProfile

__all__ = ["build_bundle"]


def build_bundle(
    route: Route,
    frame: LocalFrame,
    profile: AutopilotProfile,
    settings: MissionSettings,
    flight_area: Polygon,
    fence_tolerance_m: float = FENCE_TOLERANCE_M,
    fence_inner_m: float = 0.0,
) -> tuple[MissionBundle, FencePlan]:
    """Mission items for ``route``; a fence (flight area in, every zone out once: holes are zones);
    a rally point at home."""
    mission = route_to_mission(route, frame, profile, settings)
    # the fence keeps the route out of the zones (holes are zones): with none it needs no route
    xy = route.sampled(0.05)[0] if route.plan.zones else np.empty((0, 2))
    fence = plan_fence(
        flight_area,
        route.plan.zones,
        xy,
        fence_capacity=profile.fence_capacity,
        max_circles=profile.max_fence_circles,
        max_vertices=profile.max_fence_vertices,
        tolerance_m=fence_tolerance_m,
        inner_m=fence_inner_m,
    )
    home_ll = frame.to_geo(np.array([route.home]))[0]
    bundle = MissionBundle(
        profile=profile,
        home_lat_deg=float(home_ll[0]),
        home_lon_deg=float(home_ll[1]),
        home_alt_m=frame.alt_m,
        cruise_speed_m_s=route.limits.speed_m_s,
        mission=tuple(mission),
        fence=tuple(fence_items(fence, frame)),
        rally=tuple(rally_items([route.home], settings.altitude_m, frame)),
    )
    return bundle, fence
