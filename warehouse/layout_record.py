"""Which layout a run was made on, as its config.json records it: runs refuse to go on, or to be counted, on a
layout file edited since (a resized fleet keeps every network size and every folder name)."""

from __future__ import annotations

from typing import Any


def recorded_layout_hash(config: dict[str, Any] | None) -> str | None:
    """The source hash of the layout a run folder's config.json says it was made on: heuristic runs record
    ``source_hash``, learner runs ``layout_source_hash``; None for runs that record neither (synthetic runs,
    runs from before the hash was recorded)."""
    if not isinstance(config, dict):
        return None
    return config.get("source_hash") or config.get("layout_source_hash")


def layout_changed(layout: str) -> str:
    """The reason a run on ``layout`` is refused, for the callers' messages."""
    return (f"the layout {layout} changed since the run was made (its source hash differs; any edit to its values "
            "changes it, its name and description included, but not $comment or source notes)")
