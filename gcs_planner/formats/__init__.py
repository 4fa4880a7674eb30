"""File formats: pure dump/load functions (text in, text out)."""

__all__ = ["EXPORTS"]

EXPORTS = ("plan", "waypoints", "geojson")  # what ``plan --out`` writes and ``export --format`` takes
