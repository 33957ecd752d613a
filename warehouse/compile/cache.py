"""load_layout: a layout JSON (compiled on the fly, cached) or a compiled .npz."""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

from warehouse.compile.build import compile_spec
from warehouse.compile.compiled import FORMAT_VERSION, CompiledLayout
from warehouse.compile.npz import load_compiled, save_compiled
from warehouse.data_files import data_file
from warehouse.errors import Problem, WarehouseError
from warehouse.spec import load_spec


def cache_dir() -> Path:
    """$WAREHOUSE_CACHE_DIR, else $XDG_CACHE_HOME/warehouse, else ~/.cache/warehouse."""
    if os.environ.get("WAREHOUSE_CACHE_DIR"):
        return Path(os.environ["WAREHOUSE_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "warehouse"


@functools.lru_cache(maxsize=1)
def compiler_fingerprint() -> str:
    """Hash of the spec and compile code and the format version: a cache entry made by
    different code is never reused."""
    h = hashlib.sha256(f"format={FORMAT_VERSION}".encode())
    root = Path(__file__).resolve().parent.parent
    for folder in ("spec", "compile"):
        for file in sorted((root / folder).glob("*.py")):
            h.update(file.name.encode())
            h.update(file.read_bytes())
    for name in ("layout.schema.json", "orders.schema.json"):
        from warehouse.spec.schemas import _schema_text
        h.update(_schema_text(name).encode())
    return h.hexdigest()


def resolve_layout_path(name: str | Path) -> Path:
    """``name`` as given if it exists; else a shipped layout of the source tree named like
    ``ptg/small``, ``ptg_small``, ``ptg-small`` or ``gtp/large.json`` (from the installed
    package, else the source tree)."""
    path = Path(name)
    if path.exists():
        return path
    text = str(name).replace("\\", "/")
    text = text.removesuffix(".json")
    candidates = [text]
    for sep in ("_", "-"):
        if "/" not in text and sep in text:
            candidates.append(text.replace(sep, "/", 1))
    for cand in candidates:
        shipped = data_file("layouts", f"{cand}.json")
        if shipped.is_file():
            return shipped
    return path


def shipped_layouts() -> list[str]:
    """The names ``resolve_layout_path`` takes for the shipped layouts: ``gtp/small``, ``examples/...``."""
    root = data_file("layouts", "gtp/small.json").parents[1]
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.glob("*/*.json")
                  if p.parent.name != "orders")


def is_npz(path: Path) -> bool:
    if path.suffix.lower() == ".npz":
        return True
    try:
        with open(path, "rb") as fh:
            return fh.read(4) == b"PK\x03\x04"
    except OSError:
        return False


def compile_file(path: str | Path) -> CompiledLayout:
    """Validate and compile a layout JSON file (no cache)."""
    return compile_spec(load_spec(path))


def load_layout(layout: str | Path | CompiledLayout, *, use_cache: bool = True) -> CompiledLayout:
    """The CompiledLayout for a layout JSON file, a compiled .npz, a CompiledLayout, or
    the name of a shipped layout (``gtp/small``, ``ptg_large``; see resolve_layout_path).

    JSON layouts are compiled once per (source hash, compiler version) and cached in
    :func:`cache_dir`; a corrupt cache entry is recompiled; an unwritable cache is skipped.
    """
    if isinstance(layout, CompiledLayout):
        return layout
    path = resolve_layout_path(layout)
    if not path.exists():
        raise WarehouseError([Problem(str(layout), "", "no such file, nor a shipped layout (shipped: "
                                      f"{', '.join(shipped_layouts())})", "file-not-found")])
    if is_npz(path):
        return load_compiled(path)
    spec = load_spec(path)
    if not use_cache:
        return compile_spec(spec)
    entry = cache_dir() / f"{spec.name}-{spec.source_hash[:20]}-{compiler_fingerprint()[:12]}.npz"
    if entry.is_file():
        try:
            cached = load_compiled(entry)
            if cached.source_hash == spec.source_hash:
                return _with_source(cached, spec)
        except WarehouseError:
            pass  # corrupt or foreign: recompile over it
    compiled = compile_spec(spec)
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        save_compiled(compiled, entry)
    except OSError as exc:   # the run goes on; said once, since every later run then compiles the layout again
        _warn_once(f"warehouse: cannot write the compiled-layout cache ({exc.filename or entry}: "
                   f"{exc.strerror or exc}); layouts are compiled on every run (set WAREHOUSE_CACHE_DIR to a "
                   "writable folder)")
    return compiled


_warned: set[str] = set()


def _warn_once(message: str) -> None:
    if message not in _warned:
        _warned.add(message)
        print(message, file=sys.stderr)


def _with_source(layout: CompiledLayout, spec) -> CompiledLayout:
    """A cached entry may have been compiled from another copy of the same file."""
    if layout.meta.get("source_path") == spec.path:
        return layout
    import dataclasses
    meta = dict(layout.meta, source_path=spec.path, orders_path=spec.orders_path)
    return dataclasses.replace(layout, meta=meta)
