"""Reading TOML values with one-line errors that name the file, the key and the expected form."""

from __future__ import annotations

import math
from typing import Any

from ..errors import InputError

__all__ = ["Reader", "kind_of"]


class Reader:
    def __init__(self, source: str, keys: dict[str, set[str]]) -> None:
        self.source = source
        self.keys = keys  # every key the schema knows, per table

    def fail(self, key: str, problem: str) -> InputError:
        return InputError(self.source, key, problem)

    def table(self, data: dict[str, Any], name: str, key: str, required: bool = True) -> dict[str, Any]:
        if name not in data:
            if required:
                raise self.fail(key, "missing table")
            return {}
        value = data[name]
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {kind_of(value)}")
        return value

    def known(self, data: dict[str, Any], schema: str, key: str) -> None:
        extra = sorted(set(data) - self.keys[schema])
        if extra:
            allowed = ", ".join(sorted(self.keys[schema]))
            raise self.fail(f"{key}{extra[0]}" if key else extra[0], f"unknown key (expected one of: {allowed})")

    def number(
        self,
        data: dict[str, Any],
        name: str,
        key: str,
        *,
        default: float | None = None,
        minimum: float | None = None,
        positive: bool = False,
    ) -> float:
        if name not in data:
            if default is None:
                raise self.fail(key, "missing (expected a number)")
            return default
        value = data[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(key, f"expected a number > 0, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(key, f"expected a number >= {minimum:g}, got {value!r}")
        return float(value)

    def point(self, value: Any, key: str) -> tuple[float, float]:
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in value)
        )
        if not ok:
            raise self.fail(key, f"expected [x, y] in metres, got {value!r}")
        return float(value[0]), float(value[1])

    def choice(self, data: dict[str, Any], name: str, key: str, options: tuple[str, ...], default: str) -> str:
        value = data.get(name, default)
        if value not in options:
            raise self.fail(key, f"expected one of {', '.join(options)}, got {value!r}")
        return str(value)

    def whole(self, data: dict[str, Any], name: str, key: str, default: int | None, minimum: int) -> int:
        value = data.get(name, default)
        if value is None:
            raise self.fail(key, f"missing (expected a whole number >= {minimum})")
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(key, f"expected a whole number >= {minimum}, got {value!r}")
        return value


def kind_of(value: Any) -> str:
    return {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )
