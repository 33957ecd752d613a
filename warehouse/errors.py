"""User-facing errors. The CLI prints them without a traceback and exits 1."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a user's input, located by file and JSON pointer."""

    file: str
    pointer: str   # RFC 6901 JSON pointer, "" for the whole document
    message: str
    rule: str = ""  # short machine-readable rule id, e.g. "schema:required", "partition-overlap"

    def __str__(self) -> str:
        if not self.file and not self.pointer:
            return self.message  # not tied to a document, e.g. an unknown policy name
        return f"{self.file}::{self.pointer or '/'}: {self.message}"


class WarehouseError(Exception):
    """Bad input: carries one or more Problems, best match first."""

    def __init__(self, problems: list[Problem] | str):
        if isinstance(problems, str):
            problems = [Problem(file="", pointer="", message=problems)]
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))
