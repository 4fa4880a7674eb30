"""gcs-plan: obstacle-avoiding spray-route planner for crop-protection drones."""

__version__ = "0.1.0"
