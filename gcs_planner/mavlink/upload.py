"""Upload, read back and verify a mission bundle over a link; download; clear."""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import LinkTimeout, MissionRejected, VerifyMismatch
from ..mission.bundle import MissionBundle
from ..mission.items import Frame, MissionItem
from ..mission.profiles import AutopilotProfile
from .link import Link, to_message
from .messages import Ack, Result
from .protocol import TYPE_NAMES, Clear, Download, Timing, Upload, _Transfer

__all__ = [
    "run_transfer",
    "normalised",
    "compare_items",
    "upload_verified",
    "download_items",
    "clear_items",
    "TypeReport",
]

_ONLY_N = re.compile(r"only (\d+) items", re.IGNORECASE)
Progress = Callable[[str, int, int], None]  # (mission type, done, total)


def run_transfer(link: Link, machine: _Transfer, target: tuple[int, int], progress: Progress | None = None) -> None:
    """Drive a protocol state machine over ``link`` until it is done; raise its error."""
    clock = time.monotonic
    for m in machine.start(clock()):
        link.send(m, target)
    total = len(getattr(machine, "items", [])) if isinstance(machine, Upload) else 0
    while not machine.done:
        wait = max(0.0, min(0.05, machine.deadline - clock()))
        raw = link.recv(wait)
        now = clock()
        out = []
        if raw is not None and raw.get_srcSystem() == target[0]:
            if raw.get_type() == "STATUSTEXT" and isinstance(machine, Upload):
                found = _ONLY_N.search(raw.text)
                if found:
                    machine.capacity_hint = int(found.group(1))
            msg = to_message(raw)
            if msg is not None:
                out = machine.receive(msg, now)
        out += machine.tick(now)
        for m in out:
            link.send(m, target)
        if progress is not None:
            if isinstance(machine, Upload):
                progress(TYPE_NAMES[machine.mission_type], len(machine.requested), total)
            elif isinstance(machine, Download) and machine.count:
                progress(TYPE_NAMES[machine.mission_type], len(machine.items), machine.count)
    err = machine.error
    if isinstance(machine, Upload) and isinstance(err, MissionRejected) and err.ack_code == Result.NO_SPACE:
        if machine.capacity_hint is None:  # the explaining STATUSTEXT may trail the ack: listen a moment
            end = clock() + 0.3
            while clock() < end and machine.capacity_hint is None:
                raw = link.recv(0.05)
                if raw is not None and raw.get_type() == "STATUSTEXT" and _ONLY_N.search(raw.text):
                    machine.capacity_hint = int(_ONLY_N.search(raw.text).group(1))  # type: ignore[union-attr]
        err = machine._rejected(
            Ack(Result.NO_SPACE, machine.mission_type),
            machine.capacity_hint,
            f"{TYPE_NAMES[machine.mission_type]} upload",
        )
    if err is not None:
        raise err


def _f32(v: float) -> float:
    return float(np.float32(v))


def normalised(it: MissionItem, profile: AutopilotProfile, downloaded: bool) -> MissionItem:
    """An item as the comparison sees it: float32 (the wire format) and, on ArduPilot only, its
    documented read-back changes: frame 6 comes back as 3, items without a position in frame 0."""
    out = replace(
        it,
        param1=_f32(it.param1),
        param2=_f32(it.param2),
        param3=_f32(it.param3),
        param4=_f32(it.param4),
        z=_f32(it.z),
        target_system=0,
        target_component=0,
    )
    if profile.home_at_seq0:  # ArduPilot
        if out.frame == Frame.GLOBAL_RELATIVE_ALT_INT:
            out = replace(out, frame=Frame.GLOBAL_RELATIVE_ALT)
        if not out.has_position and out.frame == Frame.MISSION:
            out = replace(out, frame=Frame.GLOBAL)
    return out


def compare_items(
    sent: list[MissionItem], got: list[MissionItem], profile: AutopilotProfile, mission_type: int
) -> list[str]:
    """Differences, item by item (empty when identical after the documented normalisations)."""
    if len(sent) != len(got):
        return [f"{len(got)} items on the vehicle, {len(sent)} sent"]
    diffs = []
    for a, b in zip(sent, got):
        if profile.home_at_seq0 and mission_type == 0 and a.seq == 0:
            continue  # ArduPilot replaces item 0 with its own home
        na, nb = normalised(a, profile, False), normalised(b, profile, True)
        for name in (
            "seq",
            "frame",
            "command",
            "autocontinue",
            "param1",
            "param2",
            "param3",
            "param4",
            "x",
            "y",
            "z",
            "mission_type",
        ):
            va, vb = getattr(na, name), getattr(nb, name)
            same = (isinstance(va, float) and math.isnan(va) and isinstance(vb, float) and math.isnan(vb)) or va == vb
            if not same:
                diffs.append(f"item {a.seq}: {name} sent {va!r}, vehicle has {vb!r}")
    return diffs


@dataclass(frozen=True, slots=True)
class TypeReport:
    """How one mission type's upload went."""

    mission_type: str
    items: int
    verified: bool
    attempts: int
    notes: tuple[str, ...]
    opaque_id: int


def download_items(
    link: Link, target: tuple[int, int], mission_type: int, timing: Timing, progress: Progress | None = None
) -> list[MissionItem]:
    d = Download(mission_type, timing)
    run_transfer(link, d, target, progress)
    return d.items


def clear_items(link: Link, target: tuple[int, int], mission_type: int, timing: Timing) -> None:
    run_transfer(link, Clear(mission_type, timing), target)


def upload_verified(
    link: Link,
    target: tuple[int, int],
    items: list[MissionItem],
    mission_type: int,
    profile: AutopilotProfile,
    *,
    timing: Timing = Timing(),
    attempts: int = 3,
    boot_wait_s: float = 5.0,
    progress: Progress | None = None,
) -> TypeReport:
    """Upload, read back, compare; on a timeout or a lost final ack read back first, and only
    restart the whole upload (up to ``attempts`` times) when what the vehicle holds differs."""
    name = TYPE_NAMES[mission_type]
    notes: list[str] = []
    opaque = 0
    boot_deadline = time.monotonic() + boot_wait_s
    attempt = 0
    while attempt < attempts:
        attempt += 1
        up = Upload(items, mission_type, timing)
        try:
            run_transfer(link, up, target, progress)
            opaque = up.opaque_id
        except MissionRejected as exc:
            if exc.ack_code == Result.NO_SPACE and up.capacity_hint == 0 and time.monotonic() < boot_deadline:
                notes.append("the vehicle is still starting (it takes 0 items): waiting")
                time.sleep(0.5)
                attempt -= 1
                continue
            raise
        except LinkTimeout as exc:
            notes.append(
                f"attempt {attempt}: {exc}; reading the {name} back"
                + (" (all items were sent, the final ack was lost)" if up.final_ack_lost else "")
            )
        got = download_items(link, target, mission_type, timing)
        diffs = compare_items(items, got, profile, mission_type)
        if not diffs:
            return TypeReport(name, len(items), True, attempt, tuple(notes), opaque)
        notes.append(
            f"attempt {attempt}: read-back differs ({diffs[0]}{' ...' if len(diffs) > 1 else ''}); uploading again"
        )
    raise VerifyMismatch(f"{name}: not verified after {attempts} attempts: " + "; ".join(notes[-2:]))


def upload_bundle(
    link: Link,
    target: tuple[int, int],
    bundle: MissionBundle,
    *,
    timing: Timing = Timing(),
    attempts: int = 3,
    progress: Progress | None = None,
) -> list[TypeReport]:
    """Mission, then fence, then rally (an empty list clears that type), each verified by read-back."""
    reports = []
    for mission_type, items in ((0, bundle.mission), (1, bundle.fence), (2, bundle.rally)):
        reports.append(
            upload_verified(
                link,
                target,
                list(items),
                mission_type,
                bundle.profile,
                timing=timing,
                attempts=attempts,
                progress=progress,
            )
        )
    return reports


def download_bundle(
    link: Link,
    target: tuple[int, int],
    profile: AutopilotProfile,
    *,
    timing: Timing = Timing(),
    progress: Progress | None = None,
) -> MissionBundle:
    """Everything the vehicle holds; the planned home is its item 0 (ArduPilot) or the take-off point."""
    mission = download_items(link, target, 0, timing, progress)
    fence = download_items(link, target, 1, timing, progress)
    rally = download_items(link, target, 2, timing, progress)
    home = mission[0] if mission else None
    if not profile.home_at_seq0:
        home = next((i for i in mission if i.has_position), None)
    lat, lon, alt = (home.lat_deg, home.lon_deg, home.z) if home is not None else (0.0, 0.0, 0.0)
    speed = next((i.param2 for i in mission if i.command == 178), 0.0)
    return MissionBundle(profile, lat, lon, alt, speed, tuple(mission), tuple(fence), tuple(rally))
