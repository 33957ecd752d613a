"""The one rule for option values typed as text (``--env KEY=VALUE``, ``--set``, ``rollout:candidates=2``):
JSON where it parses (numbers, true/false, null, lists), the plain string otherwise; and the one rule for
taking such a value as the type its parameter declares (``as_declared``)."""

from __future__ import annotations

import json
from typing import Any

import numpy as np


def option_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


EXPECTED = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}


def as_declared(name: str, kind: type, value: Any) -> Any:
    """``value`` as a parameter declared ``kind`` (int, float, bool or str) takes it, or a ValueError naming
    ``name``: an integral 3.0 is the int 3, an int is a float, numpy scalars count as their kinds; a bool is
    never a number, and no string is read as one (``int()`` would truncate 2.5 and ``bool()`` take "no")."""
    if kind is str:
        ok = isinstance(value, str)
    elif kind is bool:
        ok = isinstance(value, (bool, np.bool_))
    else:
        number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
        ok = number and (kind is float or float(value).is_integer())
    if not ok:
        raise ValueError(f"{name} must be {EXPECTED[kind]}, got {value!r} ({type(value).__name__})")
    return kind(value)
