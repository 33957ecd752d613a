"""Reading JSON files into Problems-aware Python objects."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from warehouse.errors import Problem, WarehouseError


def pointer(parts) -> str:
    """RFC 6901 pointer for a sequence of keys / indices."""
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


class _DuplicateKey(ValueError):
    pass


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def _reject_constant(name):
    raise ValueError(f"{name} is not valid JSON")


def _finite_float(text: str) -> float:
    """A JSON number as a float, refusing one too large for a float (1e400 became inf, which no check caught
    and the compiler's JSON output then refused with a traceback)."""
    value = float(text)
    if value in (float("inf"), float("-inf")):
        raise ValueError(f"the number {text} is too large (more than about 1.8e308)")
    return value


def read_json(path: str | Path) -> Any:
    """Parse a JSON file; any failure becomes a WarehouseError naming the file (and line/col)."""
    path = Path(path)
    label = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WarehouseError([Problem(label, "", "file not found", "file-not-found")]) from None
    except IsADirectoryError:
        raise WarehouseError([Problem(label, "", "is a directory, not a JSON file", "file-not-found")]) from None
    except UnicodeDecodeError as exc:
        raise WarehouseError([Problem(label, "", f"not UTF-8 text ({exc.reason} at byte {exc.start})", "json-syntax")]) from None
    except OSError as exc:
        raise WarehouseError([Problem(label, "", f"cannot read: {exc.strerror}", "file-not-found")]) from None
    return parse_json(text, label)


def parse_json(text: str, label: str) -> Any:
    try:
        if text.startswith("\ufeff"):   # json says "decode using utf-8-sig", which is no advice for a layout's author
            raise ValueError("the file starts with a byte-order mark (BOM): save it as UTF-8 without one")
        return json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_reject_constant,
                          parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        msg = f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        raise WarehouseError([Problem(label, "", msg, "json-syntax")]) from None
    except _DuplicateKey as exc:
        raise WarehouseError([Problem(label, "", f"duplicate key {exc.args[0]!r} in an object", "json-duplicate-key")]) from None
    except (ValueError, RecursionError) as exc:
        raise WarehouseError([Problem(label, "", f"invalid JSON: {exc}", "json-syntax")]) from None
