"""The exception tree: one root, one subclass per layer."""

from __future__ import annotations

__all__ = [
    "GcsPlannerError",
    "InputError",
    "PlanningError",
    "LinkError",
    "LinkTimeout",
    "MissionRejected",
    "VerifyMismatch",
]


class GcsPlannerError(Exception):
    """Root of every error gcs-plan raises on purpose."""


class InputError(GcsPlannerError):
    """A mission file (or other input) is unusable; the message names file, key and expected form."""

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        super().__init__(f"{source}: {key}: {problem}")


class PlanningError(GcsPlannerError):
    """The inputs are well-formed but no safe plan exists; ``obstacles`` names the zones at fault."""

    def __init__(self, message: str, obstacles: tuple[str, ...] = (), key: str | None = None) -> None:
        self.obstacles = obstacles
        self.key = key  # the mission-file setting at fault, when it is not an obstacle
        super().__init__(message)


class LinkError(GcsPlannerError):
    """The link to the vehicle failed: nobody answers, or the transfer timed out (exit 3)."""


class LinkTimeout(LinkError):
    """No answer within the timeout after every retry."""


class MissionRejected(GcsPlannerError):
    """The vehicle refused a transfer with a MISSION_ACK error (exit 1)."""

    def __init__(self, message: str, ack_code: int, mission_type: int, capacity: int | None = None) -> None:
        self.ack_code = ack_code
        self.mission_type = mission_type
        self.capacity = capacity
        super().__init__(message)


class VerifyMismatch(GcsPlannerError):
    """What the vehicle holds differs from what was uploaded (exit 1)."""
