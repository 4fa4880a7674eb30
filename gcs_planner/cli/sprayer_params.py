"""``upload --set-params``: the mission file's AC_Sprayer values, checked before the link opens, then
set on the vehicle one by one with a read-back of each."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..mission.sprayer import SprayerParams

if TYPE_CHECKING:
    from ..core.route import Route
    from ..mavlink.link import Link
    from ..mavlink.params import ParamResult
    from ..mavlink.session import Vehicle
    from ..spec import MissionSpec

__all__ = ["sprayer_to_set", "set_sprayer_params", "param_lines"]


def sprayer_to_set(args: argparse.Namespace, spec: MissionSpec | None, route: Route | None) -> SprayerParams:
    """The values ``--set-params`` will set; InputError (one line, nothing sent) when there are none."""
    from ..pipeline import sprayer_for

    where = "--set-params"
    if spec is None or route is None:
        raise InputError(args.file, where, "expected a mission file (.toml): the values come from its [spray] table")
    if spec.mission.autopilot != "ardupilot":
        raise InputError(
            spec.source,
            where,
            f"{spec.mission.autopilot} has no AC_Sprayer parameters (SPRAY_*): ArduPilot only; nothing was set",
        )
    if spec.vehicle.spray.kind != "sprayer":
        raise InputError(
            spec.source,
            where,
            f"the pump is switched by {spec.vehicle.spray.kind} items, not DO_SPRAYER: AC_Sprayer does not drive it "
            "(remove [vehicle] spray_output to use DO_SPRAYER)",
        )
    if spec.spray.pump_max_l_min is None:
        raise InputError(spec.source, "[spray] pump_max_l_min", "missing (expected the pump's flow at 100 % in L/min)")
    sprayer = sprayer_for(spec, route)
    assert sprayer is not None
    if sprayer.problems:
        raise InputError(spec.source, "[spray] pump_max_l_min", f"{sprayer.problems[0]}; nothing was set")
    return sprayer


def set_sprayer_params(
    args: argparse.Namespace, sprayer: SprayerParams, link: Link, vehicle: Vehicle
) -> list[ParamResult]:
    """Set and read back every value (the vehicle must be ArduPilot)."""
    from ..errors import VehicleStateError
    from ..mavlink.messages import Autopilot
    from ..mavlink.params import ParamChange, ParamType, write_params
    from ..mavlink.protocol import Timing

    if vehicle.autopilot != Autopilot.ARDUPILOTMEGA:
        raise VehicleStateError(f"--set-params: the vehicle is {vehicle.kind}, AC_Sprayer is ArduPilot's; nothing set")
    changes = [ParamChange(n, v, ParamType(t)) for n, v, t in sprayer.values()]
    return write_params(link, vehicle, changes, Timing(args.timeout, args.retries))


def param_lines(results: list[ParamResult]) -> list[str]:
    return [
        f"param    {r.name:<16} {r.before:g} -> {r.after:g}  verified"
        if r.changed
        else f"param    {r.name:<16} {r.after:g}  already so, not written"
        for r in results
    ]


def param_json(results: list[ParamResult]) -> list[dict[str, Any]]:
    return [{"name": r.name, "before": r.before, "after": r.after, "changed": r.changed} for r in results]
