"""Parsing shared by subcommands."""

from __future__ import annotations

import json
from typing import Any

from warehouse.errors import WarehouseError


def parse_key_values(pairs: list[str], *, flag: str) -> dict[str, Any]:
    """``["a=1", "b=x"]`` -> ``{"a": 1, "b": "x"}``: values are JSON where they parse
    (numbers, true/false, lists), plain strings otherwise."""
    options: dict[str, Any] = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq or not key:
            raise WarehouseError(f"{flag} expects KEY=VALUE, got {pair!r}")
        try:
            options[key] = json.loads(value)
        except json.JSONDecodeError:
            options[key] = value
    return options
