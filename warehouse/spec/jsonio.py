"""Reading JSON files into Problems-aware Python objects."""

from __future__ import annotations

import json
import json.decoder
import json.scanner
from pathlib import Path
from typing import Any

from warehouse.errors import Problem, WarehouseError


def pointer(parts) -> str:
    """RFC 6901 pointer for a sequence of keys / indices."""
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


class _DuplicateKey(ValueError):
    def __init__(self, key: str, text: str, start: int):
        line = text.count("\n", 0, start) + 1
        column = start - (text.rfind("\n", 0, start) + 1)   # the object's "{" is one before ``start``
        super().__init__(f"duplicate key {key!r} in the object that opens at line {line}, column {column}")


def _decoder(text: str) -> json.JSONDecoder:
    """A decoder that refuses duplicate keys and says where their object opens: a layout has a "count" in each
    worker block, so the key alone does not say which one. The pure-Python scanner is the one that lets the
    object parser be wrapped; a layout is small."""
    decoder = json.JSONDecoder(parse_constant=_reject_constant, parse_float=_finite_float)

    def parse_object(s_and_end, strict, scan_once, object_hook, object_pairs_hook, memo=None, _w=None):
        pairs, end = json.decoder.JSONObject(s_and_end, strict, scan_once, None, list, memo)
        out: dict[str, Any] = {}
        for key, value in pairs:
            if key in out:
                raise _DuplicateKey(key, text, s_and_end[1])
            out[key] = value
        return out, end

    decoder.parse_object = parse_object
    decoder.scan_once = json.scanner.py_make_scanner(decoder)
    return decoder


def _hint(text: str, exc: json.JSONDecodeError) -> str:
    """What a first-time author most likely did, where the parser's own words do not say."""
    rest, before = text[exc.pos:exc.pos + 2], text[:exc.pos].rstrip()
    if rest.startswith(("//", "/*", "#")):
        return ' (JSON has no comments: put notes in a "$comment" key)'
    if before.endswith(",") and rest[:1] in ("}", "]"):
        return f" (a comma before {rest[:1]!r}: JSON allows none after the last item)"
    if rest.startswith("'"):
        return " (JSON strings take double quotes)"
    return ""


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
        return _decoder(text).decode(text)
    except json.JSONDecodeError as exc:
        msg = f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}{_hint(text, exc)}"
        raise WarehouseError([Problem(label, "", msg, "json-syntax")]) from None
    except _DuplicateKey as exc:
        raise WarehouseError([Problem(label, "", str(exc), "json-duplicate-key")]) from None
    except (ValueError, RecursionError) as exc:
        raise WarehouseError([Problem(label, "", f"invalid JSON: {exc}", "json-syntax")]) from None
