"""Reading TOML values through the schema's rows, with one-line errors naming file, key and expected form."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from ..formats.rings import RING_FORM, RingError, open_ring
from .schema import MAX_COORD_M, REQUIRED, KeySpec, Kind, keys_of

__all__ = ["Reader", "SpecWarning", "LatLon", "kind_of"]


@dataclass(frozen=True, slots=True)
class LatLon:
    """A place given in degrees, to be put into local metres once the origin is known."""

    lat_deg: float
    lon_deg: float


@dataclass(frozen=True, slots=True)
class SpecWarning:
    """An implausible but possible setting: the plan goes ahead, the user is told."""

    key: str
    message: str

    def __str__(self) -> str:
        return f"{self.key}: {self.message}"


class Reader:
    """Reads one mission file's tables; collects the warnings it meets on the way."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.warnings: list[SpecWarning] = []

    def fail(self, key: str, problem: str) -> InputError:
        return InputError(self.source, key, problem)

    def warn(self, key: str, message: str) -> None:
        self.warnings.append(SpecWarning(key, message))

    def known(self, data: dict[str, Any], section: str, label: str | None = None) -> None:
        """Refuse keys the schema does not declare for ``section``; ``label`` prefixes the key named."""
        allowed = [k.name for k in keys_of(section)]
        extra = sorted(set(data) - set(allowed))
        if extra:
            prefix = _prefix(section) if label is None else label
            raise self.fail(f"{prefix}{extra[0]}", f"unknown key (expected one of: {', '.join(sorted(allowed))})")

    def get(self, data: dict[str, Any], spec: KeySpec, label: str | None = None) -> Any:
        """The value of ``spec`` in ``data`` (its default when absent), checked against the row.

        ``label`` names the key in messages when the row's own name is not enough (``obstacles[2].radius``).
        """
        where = label or spec.where
        if spec.name not in data:
            if spec.default is REQUIRED:
                table = spec.kind is Kind.TABLE
                raise self.fail(where, "missing table" if table else f"missing (expected {spec.expected})")
            if spec.default is None and spec.kind in _EMPTY:
                return _EMPTY[spec.kind]()
            return spec.default
        value = data[spec.name]
        reader = _READERS[spec.kind]
        return reader(self, value, spec, where)

    def point(self, value: Any, where: str) -> tuple[float, float]:
        ok = isinstance(value, list) and len(value) == 2 and all(_finite(c) for c in value)
        if not ok:
            raise self.fail(where, f"expected [x, y] in metres, got {value!r}")
        if max(abs(value[0]), abs(value[1])) > MAX_COORD_M:
            raise self.fail(where, f"expected coordinates within +-{MAX_COORD_M:.0e} m of the origin, got {value!r}")
        return float(value[0]), float(value[1])


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _number(rd: Reader, value: Any, spec: KeySpec, where: str) -> float | int:
    whole = spec.kind is Kind.WHOLE
    if isinstance(value, bool) or not isinstance(value, int if whole else (int, float)):
        raise rd.fail(where, f"expected {spec.expected}, got {kind_of(value)} {value!r}")
    if not whole and not math.isfinite(value):
        raise rd.fail(where, f"expected {spec.expected}, got {value!r} (not a finite number)")
    lo, hi = spec.low, spec.high
    if (lo is not None and (value < lo or (spec.low_open and value == lo))) or (hi is not None and value > hi):
        raise rd.fail(where, f"expected {spec.expected}, got {value!r}")
    hint = f": {spec.warn_hint}" if spec.warn_hint else ""
    if spec.warn_high is not None and value > spec.warn_high:
        rd.warn(where, f"{value:g} {spec.unit} is implausibly high (over {spec.warn_high:g} {spec.unit}){hint}")
    if spec.warn_low is not None and value < spec.warn_low:
        rd.warn(where, f"{value:g} {spec.unit} is implausibly small (under {spec.warn_low:g} {spec.unit}){hint}")
    return int(value) if whole else float(value)


def _angle(rd: Reader, value: Any, spec: KeySpec, where: str) -> float | str:
    if value == "auto":
        return "auto"
    if isinstance(value, str):
        raise rd.fail(where, f"expected {spec.expected}, got {value!r}")
    return _number(rd, value, spec, where)


def _choice(rd: Reader, value: Any, spec: KeySpec, where: str) -> Any:
    for c in spec.choices:
        if isinstance(value, str) and c == value:
            return c
    raise rd.fail(where, f"expected {spec.expected}, got {value!r}")


def _string(rd: Reader, value: Any, spec: KeySpec, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise rd.fail(where, f"expected {spec.expected}, got {value!r}")
    return value


def _point(rd: Reader, value: Any, spec: KeySpec, where: str) -> tuple[float, float]:
    return rd.point(value, where)


def _place(rd: Reader, value: Any, spec: KeySpec, where: str) -> tuple[float, float] | LatLon:
    """[x, y] in local metres, or { lat, lon } in degrees (its keys are the rows of ``<section>.<name>``)."""
    if not isinstance(value, dict):
        if not isinstance(value, list):
            raise rd.fail(where, f"expected {spec.expected}, got {kind_of(value)} {value!r}")
        return rd.point(value, where)
    section = f"{spec.section}.{spec.name}"
    rd.known(value, section, f"{where}.")
    v = {k.name: rd.get(value, k, f"{where}.{k.name}") for k in keys_of(section)}
    return LatLon(v["lat"], v["lon"])


def _polygon(rd: Reader, value: Any, spec: KeySpec, where: str) -> tuple[tuple[float, float], ...]:
    """A ring in local metres, closed or not: every vertex kept, the closing repeat dropped."""
    if not isinstance(value, list):
        raise rd.fail(where, f"expected [[x, y], ...] in metres, {RING_FORM}; got {value!r}")
    pts = [rd.point(p, f"{where}[{i}]") for i, p in enumerate(value)]
    try:
        return open_ring(pts)
    except RingError as exc:
        raise rd.fail(where, f"{exc}; expected [[x, y], ...] in metres, {RING_FORM}") from None


def _polygons(rd: Reader, value: Any, spec: KeySpec, where: str) -> tuple[tuple[tuple[float, float], ...], ...]:
    if not isinstance(value, list):
        raise rd.fail(where, f"expected a list of polygons [[[x, y], ...], ...], got {kind_of(value)} {value!r}")
    return tuple(_polygon(rd, p, spec, f"{where}[{k}]") for k, p in enumerate(value))


def _line(rd: Reader, value: Any, spec: KeySpec, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < 2:
        raise rd.fail(where, f"expected [[x, y], ...] with at least 2 points, got {value!r}")
    return tuple(rd.point(p, f"{where}[{i}]") for i, p in enumerate(value))


def _table(rd: Reader, value: Any, spec: KeySpec, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise rd.fail(where, f"expected a table, got {kind_of(value)}")
    return value


def _tables(rd: Reader, value: Any, spec: KeySpec, where: str) -> list[dict[str, Any]]:
    if not isinstance(value, list):
        raise rd.fail(f"[[{spec.name}]]", f"expected an array of tables, got {kind_of(value)}")
    for i, t in enumerate(value):
        if not isinstance(t, dict):
            raise rd.fail(f"{spec.name}[{i}]", f"expected a table, got {kind_of(t)}")
    return value


_EMPTY: dict[Kind, Any] = {Kind.TABLE: dict, Kind.TABLES: list}

_READERS = {
    Kind.NUMBER: _number,
    Kind.WHOLE: _number,
    Kind.ANGLE: _angle,
    Kind.CHOICE: _choice,
    Kind.STRING: _string,
    Kind.FILE: _string,
    Kind.POINT: _point,
    Kind.PLACE: _place,
    Kind.POLYGON: _polygon,
    Kind.POLYGONS: _polygons,
    Kind.LINE: _line,
    Kind.TABLE: _table,
    Kind.TABLES: _tables,
}


def _prefix(section: str) -> str:
    head, _, rest = section.partition(".")
    return "" if not head else f"[{head}] " + (f"{rest}." if rest else "")


def kind_of(value: Any) -> str:
    return {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )
