"""The one rule for option values typed as text (``--env KEY=VALUE``, ``--set``, ``rollout:candidates=2``):
JSON where it parses (numbers, true/false, null, lists), the plain string otherwise."""

from __future__ import annotations

import json
from typing import Any


def option_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text
