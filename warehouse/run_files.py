"""Reading a run folder's files as a killed or damaged run leaves them: a torn last progress.csv row, a JSON file
cut short or overwritten with something else. The trainer, the sweep's runners and the report all read them so."""

from __future__ import annotations

import csv
import json
from pathlib import Path


def read_json(path: Path) -> dict | None:
    """A run folder's JSON object, or None when it is missing or damaged (not JSON, not UTF-8, not an object:
    the callers read keys, and a damaged file was a traceback in them)."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (FileNotFoundError, NotADirectoryError, IsADirectoryError, ValueError):   # JSONDecodeError, UnicodeDecodeError
        return None
    return data if isinstance(data, dict) else None


def read_progress(path: Path) -> list[dict[str, str]]:
    """Rows of a progress.csv, dropping a torn last line (a run killed mid-write)."""
    path = Path(path)
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        text = fh.read()
    if not text:
        return []
    lines = text.splitlines(keepends=True)
    if not lines[-1].endswith("\n"):
        lines = lines[:-1]
    # A row with too few fields gets None values, one with too many a None key: both are damage.
    return [r for r in csv.DictReader(lines) if None not in r and None not in r.values()]


def set_final_aside(run_dir: Path) -> None:
    """A finished run about to be extended: its final.json becomes final.previous.json, so that until the run
    finishes again it reads as unfinished (a failed or stopped extension was reported finished at the shorter
    run's score). Runners call it once their checks have passed: a refused extension changes nothing."""
    final = Path(run_dir) / "final.json"
    if final.exists():
        final.replace(final.with_name("final.previous.json"))
