"""The exception tree: one root, one subclass per layer; each class carries its exit code."""

from __future__ import annotations

__all__ = [
    "EXIT_OK",
    "EXIT_FAIL",
    "EXIT_BAD_INPUT",
    "EXIT_LINK",
    "GcsPlannerError",
    "InputError",
    "PlanningError",
    "ValidationFailed",
    "LinkError",
    "LinkTimeout",
    "MissionRejected",
    "CommandRefused",
    "VehicleStateError",
    "VerifyMismatch",
    "ParamRejected",
    "InputWarning",
]

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_LINK = 0, 1, 2, 3


class GcsPlannerError(Exception):
    """Root of every error gcs-plan raises on purpose; ``exit_code`` is what the CLI returns for it."""

    exit_code: int = EXIT_FAIL


class InputError(GcsPlannerError):
    """A mission file (or other input) is unusable; the message names file, key and expected form."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        super().__init__(f"{source}: {key}: {problem}")


class PlanningError(GcsPlannerError):
    """The inputs are well-formed but no safe plan exists; ``obstacles`` names the zones at fault."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, obstacles: tuple[str, ...] = (), key: str | None = None) -> None:
        self.obstacles = obstacles
        self.key = key  # the mission-file setting at fault, when it is not an obstacle
        super().__init__(message)


class ValidationFailed(GcsPlannerError):
    """A mission fails its own checks (exit 1); ``findings`` are the validator's lines."""

    exit_code = EXIT_FAIL

    def __init__(self, message: str, findings: tuple[str, ...] = ()) -> None:
        self.findings = findings
        super().__init__(message)


class LinkError(GcsPlannerError):
    """The link to the vehicle failed: nobody answers, or the transfer timed out (exit 3)."""

    exit_code = EXIT_LINK


class LinkTimeout(LinkError):
    """No answer within the timeout after every retry."""


class MissionRejected(GcsPlannerError):
    """The vehicle refused a mission transfer with a MISSION_ACK error (exit 1)."""

    exit_code = EXIT_FAIL

    def __init__(self, message: str, ack_code: int, mission_type: int, capacity: int | None = None) -> None:
        self.ack_code = ack_code
        self.mission_type = mission_type
        self.capacity = capacity
        super().__init__(message)


class CommandRefused(GcsPlannerError):
    """The vehicle answered a COMMAND_LONG with a COMMAND_ACK other than ACCEPTED (exit 1)."""

    exit_code = EXIT_FAIL

    def __init__(self, message: str, command: int, result: int) -> None:
        self.command = command
        self.result = result
        super().__init__(message)


class VehicleStateError(GcsPlannerError):
    """The vehicle is not in a state for the request (wrong autopilot, several vehicles, not armable...) (exit 1)."""

    exit_code = EXIT_FAIL


class VerifyMismatch(GcsPlannerError):
    """What the vehicle holds differs from what was uploaded (exit 1)."""

    exit_code = EXIT_FAIL


class ParamRejected(GcsPlannerError):
    """The vehicle refused a parameter, or holds another value than the one set (exit 1)."""

    exit_code = EXIT_FAIL

    def __init__(self, message: str, name: str) -> None:
        self.name = name
        super().__init__(message)


class InputWarning(UserWarning):
    """An implausible but possible input: the work goes ahead, the CLI prints one warning line."""
