"""Parsing shared by subcommands."""

from __future__ import annotations

import argparse
from typing import Any

from warehouse.errors import WarehouseError
from warehouse.option_values import option_value


# What run and render play when given no --policy: the paper's baseline for the paradigm
DEFAULT_POLICY = {"gtp": "cta", "ptg": "fm"}


def parse_key_values(pairs: list[str], *, flag: str) -> dict[str, Any]:
    """``["a=1", "b=x"]`` -> ``{"a": 1, "b": "x"}``: values are JSON where they parse
    (numbers, true/false, lists), plain strings otherwise."""
    options: dict[str, Any] = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq or not key:
            raise WarehouseError(f"{flag} expects KEY=VALUE, got {pair!r}")
        options[key] = option_value(value)
    return options


def _integer(text: str, *, at_least: int, why: str = "") -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value < at_least:
        raise argparse.ArgumentTypeError(f"must be at least {at_least}{why}, got {value}")
    return value


def seed_number(text: str) -> int:
    """An argparse type for ``--seed``: numpy's seeds are non-negative, and its own error ("expected
    non-negative integer", deep in the first reset) names no flag."""
    return _integer(text, at_least=0, why=" (numpy's seeds are non-negative)")


def positive_int(text: str) -> int:
    """An argparse type for counts and sizes (episodes, frames, resamples): zero or a negative one was taken
    without a word by some commands (``report --last -1`` averaged all but the first episode) and a traceback
    in others (``render --fps 0``)."""
    return _integer(text, at_least=1)


def policy_by_name(name: str, paradigm: str, *, greedy: bool = False):
    """A heuristic by name (options after a colon), or a trained checkpoint (a .pt path) through the same
    interface: what ``run --policy`` and ``render --policy`` take."""
    from warehouse.learn import is_checkpoint_path

    if is_checkpoint_path(name):
        from warehouse.learn.policy import load_policy  # imports torch, only when asked for
        # One torch thread, as `warehouse eval` and training use: the networks are tiny, and with more threads
        # two such runs side by side on 2 cores played the planner-fed policy's episodes about 7x slower.
        return load_policy(name, greedy=greedy, threads=1)
    if greedy:
        raise WarehouseError(f"--greedy is for trained checkpoints; {name!r} is a heuristic")
    from warehouse.heuristics import make_policy
    return make_policy(name, paradigm=paradigm)


def path_text(text: str) -> str:
    """An argparse type for output paths: an empty one was ignored by some commands and by others taken as the
    working directory (``train --out ''`` trained into it)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text
