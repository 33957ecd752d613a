"""A runner's side of the run-folder contract (docs/CONTRACTS.md): run-folder JSON written atomically,
progress.csv appended row by row so a killed run keeps its rows, and ``final.json``'s body. Custom runners
(``--runner module:function``) use these too."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from warehouse.atomic import atomic_write_json, atomic_write_text
from warehouse.run_files import read_json, read_progress

FINAL_WINDOW = 50  # final.json's pick_rate_final = mean of the last 50 episodes (contract)


def write_json_atomic(path: Path, data: Any) -> None:
    """Run-folder JSON: numpy scalars and arrays allowed."""
    atomic_write_json(path, data, default=json_default)


def json_default(obj: Any) -> Any:
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if dataclasses.is_dataclass(obj):
        return dataclasses.asdict(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def is_finished(run_dir: Path, episodes: int | None = None) -> bool:
    """final.json says done (with at least ``episodes`` episodes, when given: a rerun asking
    for more episodes extends a finished run)."""
    final = read_json(Path(run_dir) / "final.json")
    if not final or final.get("status") != "done":
        return False
    return episodes is None or int(final.get("episodes", episodes)) >= episodes


class ProgressLog:
    """Append-only progress.csv that survives being killed: each row is flushed as written.

    Opening it repairs the file (drops a torn last line) and returns the rows kept,
    so a resuming runner knows where to continue. ``max_rows`` keeps only the first rows
    (a rerun asking for fewer episodes gives what an uninterrupted shorter run gives).
    """

    def __init__(self, path: Path, fields: list[str], *, max_rows: int | None = None):
        self.path = Path(path)
        self.fields = list(fields)
        self.rows = read_progress(self.path)[:max_rows]   # a run asked for fewer episodes than it has
        if self.rows and list(self.rows[0].keys()) != self.fields:
            raise ValueError(f"{self.path}: columns {list(self.rows[0])} differ from {self.fields}")
        text = io.StringIO()
        w = csv.DictWriter(text, fieldnames=self.fields, lineterminator="\n")
        w.writeheader()
        w.writerows(self.rows)
        atomic_write_text(self.path, text.getvalue())
        self._fh = open(self.path, "a", newline="")  # noqa: SIM115 -- closed by close() / __exit__
        self._writer = csv.DictWriter(self._fh, fieldnames=self.fields, lineterminator="\n")

    def append(self, row: dict[str, Any]) -> None:
        self._writer.writerow({k: _fmt(row[k]) for k in self.fields})
        self._fh.flush()
        self.rows.append({k: str(_fmt(row[k])) for k in self.fields})

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> ProgressLog:  # noqa: PYI034
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _fmt(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # round-trips exactly
    return value


def final_summary(pick_rates: list[float], **extra: Any) -> dict[str, Any]:
    """The contract's final.json body from the per-episode pick rates."""
    rates = np.asarray(pick_rates, dtype=np.float64)
    last = rates[-FINAL_WINDOW:]
    return {
        "status": "done",
        "episodes": int(rates.size),
        "pick_rate_final": float(last.mean()) if last.size else math.nan,
        "pick_rate_final_window": int(last.size),
        "pick_rate_mean": float(rates.mean()) if rates.size else math.nan,
        **extra,
    }
