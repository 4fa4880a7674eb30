"""Upload, read back and verify a mission bundle; download; clear: only the mission types asked for,
and only those the vehicle says it keeps."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import LinkError, LinkTimeout, MissionRejected, VehicleStateError, VerifyMismatch
from ..mission.bundle import MissionBundle
from ..mission.items import MissionItem, MissionType
from ..mission.profiles import AutopilotProfile
from .messages import Ack, Capability, MissionResult
from .protocol import Clear, Download, Timing, Upload, type_name
from .readback import compare_items, describe_holdings
from .session import Progress, Transport, Vehicle, query_capabilities, run_transfer

__all__ = [
    "TypeReport",
    "VehicleAbilities",
    "abilities",
    "upload_verified",
    "upload_bundle",
    "download_items",
    "download_bundle",
    "clear_items",
    "clear_types",
]

_TYPE_BIT = {MissionType.FENCE: Capability.MISSION_FENCE, MissionType.RALLY: Capability.MISSION_RALLY}


@dataclass(frozen=True, slots=True)
class TypeReport:
    """How one mission type's upload went."""

    mission_type: str
    items: int
    verified: bool
    attempts: int
    notes: tuple[str, ...]
    opaque_id: int


@dataclass(frozen=True, slots=True)
class VehicleAbilities:
    """What the vehicle said it can do (AUTOPILOT_VERSION), or None where it did not say."""

    capabilities: int | None
    mavlink1: bool = False
    notes: tuple[str, ...] = field(default=())

    def refusal(self, mission_type: int) -> str | None:
        """Why ``mission_type`` must not be sent to this vehicle, or None when it may."""
        if mission_type == MissionType.MISSION:
            return None
        kind = type_name(mission_type)
        if self.mavlink1:
            return (
                f"the vehicle speaks MAVLink 1 on this link, which cannot say 'this is a {kind}' "
                "(mission_type is a MAVLink 2 field): use a MAVLink 2 port (ArduPilot: SERIALn_PROTOCOL = 2)"
            )
        if self.capabilities is None:
            return (
                f"the vehicle did not answer AUTOPILOT_VERSION, so it is not known to keep a {kind} apart "
                f"from its mission (older firmware overwrites the mission with it)"
            )
        if not self.capabilities & _TYPE_BIT[mission_type]:
            return f"the vehicle does not support {kind} transfers (no MISSION_{kind.upper()} in AUTOPILOT_VERSION)"
        return None

    @property
    def float_items(self) -> bool:
        """Send and request the float MISSION_ITEM: the vehicle says it has no MISSION_INT."""
        return self.capabilities is not None and not self.capabilities & Capability.MISSION_INT


def abilities(link: Transport, vehicle: Vehicle, timing: Timing) -> VehicleAbilities:
    caps = query_capabilities(link, vehicle, timeout_s=min(timing.timeout_s, 1.0), tries=2)
    return VehicleAbilities(caps, vehicle.mavlink1)


def download_items(
    link: Transport,
    vehicle: Vehicle,
    mission_type: int,
    timing: Timing,
    progress: Progress | None = None,
    *,
    legacy: bool = False,
    attempts: int = 3,
) -> tuple[list[MissionItem], bool]:
    """The vehicle's items of ``mission_type`` and whether they came as float MISSION_ITEMs; a
    transfer the vehicle ends as busy or cancelled is asked again (up to ``attempts``)."""
    for attempt in range(1, attempts + 1):
        d = Download(mission_type, timing, legacy=legacy)
        try:
            run_transfer(link, d, vehicle, progress)
            return d.items, d.as_float
        except MissionRejected:
            if not d.retriable or attempt == attempts:
                raise
            link.sleep(timing.timeout_s)
    raise AssertionError("unreachable")


def clear_items(link: Transport, vehicle: Vehicle, mission_type: int, timing: Timing) -> None:
    run_transfer(link, Clear(mission_type, timing), vehicle)


def _read_back(
    link: Transport, vehicle: Vehicle, mission_type: int, timing: Timing, legacy: bool
) -> tuple[list[MissionItem] | None, bool, Exception | None]:
    try:
        got, as_float = download_items(link, vehicle, mission_type, timing, legacy=legacy)
        return got, as_float, None
    except (LinkError, MissionRejected) as exc:
        return None, False, exc


def upload_verified(
    link: Transport,
    vehicle: Vehicle,
    items: list[MissionItem],
    mission_type: int,
    profile: AutopilotProfile,
    *,
    timing: Timing = Timing(),
    attempts: int = 3,
    boot_wait_s: float = 5.0,
    progress: Progress | None = None,
    float_items: bool = False,
) -> TypeReport:
    """Upload, read back, compare. Any attempt that does not end in a clean ACCEPTED is judged by a
    read-back: what the vehicle holds decides, not the answers that went astray. A refusal of the
    items themselves is final; anything else (time-out, busy, cancelled) starts again clean, up to
    ``attempts``. Every error says what the vehicle now holds."""
    name = type_name(mission_type)
    notes: list[str] = []
    boot_deadline = link.now() + boot_wait_s
    attempt = 0
    read_error: Exception | None = None
    while attempt < attempts:
        attempt += 1
        if attempt > 1:  # end any transfer the vehicle still has open (PX4 stays busy otherwise)
            link.send(Ack(MissionResult.OPERATION_CANCELLED, mission_type), vehicle.target, vehicle.mavlink1)
        up = Upload(items, mission_type, timing, as_float=float_items)
        failure = ""
        try:
            run_transfer(link, up, vehicle, progress)
        except MissionRejected as exc:
            if exc.ack_code == MissionResult.NO_SPACE and up.capacity_hint == 0 and link.now() < boot_deadline:
                notes.append("the vehicle is still starting (it takes 0 items): waiting")
                link.sleep(0.5)
                attempt -= 1
                continue
            if not up.retriable:
                got, _, _ = _read_back(link, vehicle, mission_type, timing, float_items)
                raise MissionRejected(
                    f"{exc}; {describe_holdings(items, got, profile, mission_type)}",
                    exc.ack_code,
                    exc.mission_type,
                    exc.capacity,
                ) from None
            failure = str(exc)
        except LinkTimeout as exc:
            failure = str(exc)
        got, as_float, read_error = _read_back(link, vehicle, mission_type, timing, float_items)
        if got is None:
            diffs = [f"the read-back failed: {read_error}"]
        else:
            diffs = compare_items(items, got, profile, mission_type, as_float)
        if not diffs:
            if failure:
                notes.append(f"attempt {attempt}: {failure}; the read-back shows every item arrived")
            return TypeReport(name, len(items), True, attempt, tuple(notes), up.opaque_id)
        holds = describe_holdings(items, got, profile, mission_type)
        why = failure or f"read-back differs ({diffs[0]}{' ...' if len(diffs) > 1 else ''})"
        notes.append(f"attempt {attempt}: {why}; {holds}")
    message = f"{name}: not verified after {attempts} attempt(s): " + "; ".join(notes[-1:])
    if isinstance(read_error, LinkError):
        raise LinkTimeout(message)  # the vehicle stopped answering altogether: a link problem (exit 3)
    raise VerifyMismatch(message)


def _planned_types(
    bundle: MissionBundle, types: set[int] | None, clear_fence: bool, clear_rally: bool
) -> list[tuple[int, list[MissionItem]]]:
    """The types this upload touches: those the file holds (and ``types`` allows), plus an explicit clear."""
    out = []
    for t, items, clear in (
        (MissionType.MISSION, bundle.mission, False),
        (MissionType.FENCE, bundle.fence, clear_fence),
        (MissionType.RALLY, bundle.rally, clear_rally),
    ):
        if (items or clear) and (types is None or t in types):
            out.append((int(t), list(items) if not clear else []))
    return out


def upload_bundle(
    link: Transport,
    vehicle: Vehicle,
    bundle: MissionBundle,
    *,
    timing: Timing = Timing(),
    attempts: int = 3,
    progress: Progress | None = None,
    types: set[int] | None = None,
    clear_fence: bool = False,
    clear_rally: bool = False,
    can: VehicleAbilities | None = None,
) -> list[TypeReport]:
    """Mission, then fence, then rally, each verified by read-back; a type the file does not hold is
    left as the vehicle has it (``clear_fence`` / ``clear_rally`` empty those explicitly). Before
    anything is sent, every type is checked against what the vehicle says it supports."""
    planned = _planned_types(bundle, types, clear_fence, clear_rally)
    if not planned:
        raise VehicleStateError("nothing to upload: the file holds no mission, fence or rally items")
    can = can if can is not None else abilities(link, vehicle, timing)
    for t, items in planned:
        why = can.refusal(t)
        if why:
            others = ",".join(type_name(o) for o, _ in planned if o != t)
            hint = f" (--types {others} uploads the rest)" if others else ""
            raise VehicleStateError(f"{len(items)} {type_name(t)} items not uploaded, nor anything else: {why}{hint}")
    return [
        upload_verified(
            link,
            vehicle,
            items,
            t,
            bundle.profile,
            timing=timing,
            attempts=attempts,
            progress=progress,
            float_items=can.float_items,
        )
        for t, items in planned
    ]


def download_bundle(
    link: Transport,
    vehicle: Vehicle,
    profile: AutopilotProfile,
    *,
    timing: Timing = Timing(),
    progress: Progress | None = None,
    can: VehicleAbilities | None = None,
) -> tuple[MissionBundle, tuple[str, ...]]:
    """Everything the vehicle holds of the types it supports, and notes on the types skipped.

    The planned home is its item 0 (ArduPilot) or the take-off point."""
    can = can if can is not None else abilities(link, vehicle, timing)
    lists: dict[int, list[MissionItem]] = {0: [], 1: [], 2: []}
    notes = []
    for t in (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY):
        why = can.refusal(t)
        if why:
            notes.append(f"{type_name(t)} not read: {why}")
            continue
        lists[t], _ = download_items(link, vehicle, t, timing, progress, legacy=can.float_items)
    mission = lists[0]
    home = mission[0] if mission and profile.home_at_seq0 else next((i for i in mission if i.has_position), None)
    lat, lon, alt = (home.lat_deg, home.lon_deg, home.z) if home is not None else (0.0, 0.0, 0.0)
    speed = next((i.param2 for i in mission if i.command == 178), 0.0)
    bundle = MissionBundle(profile, lat, lon, alt, speed, tuple(mission), tuple(lists[1]), tuple(lists[2]))
    return bundle, tuple(notes)


def clear_types(
    link: Transport, vehicle: Vehicle, types: list[int], timing: Timing, can: VehicleAbilities | None = None
) -> tuple[list[str], list[str]]:
    """Clear each of ``types`` the vehicle supports; (cleared, notes on the ones skipped)."""
    can = can if can is not None else abilities(link, vehicle, timing)
    cleared, notes = [], []
    for t in types:
        why = can.refusal(t)
        if why:
            notes.append(f"{type_name(t)} not cleared: {why}")
            continue
        clear_items(link, vehicle, t, timing)
        cleared.append(type_name(t))
    return cleared, notes
