"""Which layout a run was made on, as its config.json records it: runs refuse to go on, or to be counted, on a
layout file edited since (a resized fleet keeps every network size and every folder name)."""

from __future__ import annotations

from typing import Any

# (the behaviour hash's key, the source hash's key) as each kind of run records them
_KEYS = (("behaviour_hash", "source_hash"), ("layout_behaviour_hash", "layout_source_hash"))


def layout_hashes(layout: Any) -> dict[str, str | None]:
    """What a run records of the layout it is made on: heuristic runs put these keys in their config.json,
    learner runs the same with a ``layout_`` prefix (``_KEYS``)."""
    return {"source_hash": getattr(layout, "source_hash", None) or None,
            "behaviour_hash": getattr(layout, "behaviour_hash", None) or None}


def recorded_layout_hash(config: dict[str, Any] | None) -> str | None:
    """Any layout hash a run folder's config.json records (None for synthetic runs and runs from before)."""
    if not isinstance(config, dict):
        return None
    return next((config[key] for pair in _KEYS for key in pair if config.get(key)), None)


def made_on_another_layout(config: dict[str, Any] | None, layout: Any) -> bool:
    """Whether a run folder's config.json says it was made on a layout that behaves otherwise than ``layout``.
    Runs that record the behaviour hash compare it, so renaming a layout or rewording its description keeps
    them; older runs record only the source hash, which covers those labels too. False when the run records
    neither (synthetic runs, runs from before the hash was recorded) or ``layout`` carries no hash."""
    if not isinstance(config, dict):
        return False
    now = layout_hashes(layout)
    for behaviour_key, source_key in _KEYS:
        if config.get(behaviour_key) and now["behaviour_hash"]:
            return config[behaviour_key] != now["behaviour_hash"]
        if config.get(source_key) and now["source_hash"]:
            return config[source_key] != now["source_hash"]
    return False


def layout_changed(layout: str) -> str:
    """The reason a run on ``layout`` is refused, for the callers' messages."""
    return (f"the layout {layout} changed since the run was made (any edit to a value the simulator reads "
            "changes it; names, descriptions, $comment and source notes do not)")
