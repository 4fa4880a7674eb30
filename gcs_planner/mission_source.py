"""What a command uploads or validates: the mission of a mission file (planned), or of a .plan or
.waypoints file (read, with the checks its own fence allows; nothing of the planner loads)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InputError

if TYPE_CHECKING:
    from .core.route import Route
    from .mission.bundle import MissionBundle
    from .mission.validate import Checks
    from .spec import MissionSpec

__all__ = ["load_bundle", "load_job", "planned_job"]


def load_bundle(
    path: str, autopilot: str | None = None, sortie: int | None = None
) -> tuple[MissionBundle, Checks, MissionSpec | None]:
    """A bundle from a .plan, a .waypoints or a mission file (or one of its sorties), with the
    checks that file supports."""
    bundle, checks, spec, _ = load_job(path, autopilot, sortie)
    return bundle, checks, spec


def load_job(
    path: str, autopilot: str | None = None, sortie: int | None = None
) -> tuple[MissionBundle, Checks, MissionSpec | None, Route | None]:
    """``load_bundle``, and for a mission file also the whole job's sprayed route."""
    suffix = Path(path).suffix.lower()
    if sortie is not None and suffix != ".toml":
        raise InputError(path, "--sortie", "expected a mission file (.toml) to take a sortie of")
    if suffix == ".toml":
        from .spec import load_mission

        return planned_job(load_mission(path), sortie)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, "file", f"cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    from .formats.qgc_plan import load_plan  # the readers load only when a file is read
    from .formats.waypoints import load_waypoints
    from .mission.profiles import PROFILES
    from .mission.validate import checks_from_fence

    if suffix == ".plan":
        bundle = load_plan(text, path, PROFILES[autopilot] if autopilot else None)
    elif suffix == ".waypoints":
        bundle = load_waypoints(text, PROFILES[autopilot or "ardupilot"], path)
    else:
        raise InputError(path, "file", "expected a .plan, .waypoints or .toml file")
    return bundle, checks_from_fence(bundle), None, None


def planned_job(spec: MissionSpec, sortie: int | None = None) -> tuple[MissionBundle, Checks, MissionSpec, Route]:
    """``load_job`` of a mission file already read: its (sortie's) bundle, its checks, and the
    whole job's sprayed route."""
    from .pipeline import Stages, checks_for

    stages = Stages(spec)
    planned = stages.plan(coverage=False)
    bundle = stages.sortie(sortie).bundle if sortie is not None else planned.bundle
    if bundle is None:
        raise InputError(spec.source, "[mission] origin", "missing (needed to build the mission items)")
    return bundle, checks_for(spec), spec, planned.route
