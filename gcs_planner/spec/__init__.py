"""Mission files (TOML) -> validated, frozen spec objects and the objects each stage needs."""

from .model import FieldSpec, MissionSection, MissionSpec, ObstacleSpec, PlannerSpec, SpraySection, VehicleSpec
from .parse import load_mission, parse_mission

__all__ = [
    "FieldSpec",
    "MissionSection",
    "MissionSpec",
    "ObstacleSpec",
    "PlannerSpec",
    "SpraySection",
    "VehicleSpec",
    "load_mission",
    "parse_mission",
]
