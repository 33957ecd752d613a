"""CompiledLayout <-> .npz: one array per field plus a JSON metadata string (no pickle)."""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path

import numpy as np

from warehouse.atomic import atomic_write
from warehouse.compile.compiled import FORMAT_VERSION, CompiledLayout
from warehouse.errors import Problem, WarehouseError

FORMAT_NAME = "warehouse.compiled-layout"
_META_FIELDS = ("name", "paradigm", "source_hash", "behaviour_hash", "grid_shape", "n_delivery", "zone_names",
                "workers", "time_model", "orders", "episode", "meta")
ARRAY_FIELDS = tuple(f.name for f in dataclasses.fields(CompiledLayout) if f.name not in _META_FIELDS)
_DTYPES = {
    "cell_type": np.int8, "row_pitch_m": np.float64, "col_pitch_m": np.float64, "node_cell": np.int32,
    "cell_node": np.int32, "csr_indptr": np.int32, "csr_indices": np.int32, "csr_length_m": np.float64,
    "location_cell": np.int32, "location_node": np.int32, "location_zone": np.int32, "location_level": np.int8,
    "location_aisle": np.int32, "location_section": np.int32, "highway": np.bool_,
    "location_dist_index": np.int32, "dist_m": np.float32,
}


def summary_counts(layout: CompiledLayout) -> dict:
    workers = {k: int(v.get("count", 0)) for k, v in layout.workers.items()}
    return {
        "grid": list(layout.grid_shape), "nodes": layout.n_nodes, "edges": layout.n_edges,
        "item_locations": layout.n_items, "delivery_locations": layout.n_delivery, "zones": layout.n_zones,
        "workers": workers,
    }


def metadata(layout: CompiledLayout) -> dict:
    out = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION}
    for name in _META_FIELDS:
        value = getattr(layout, name)
        out[name] = list(value) if isinstance(value, tuple) else value
    out["counts"] = summary_counts(layout)
    return out


def save_compiled(layout: CompiledLayout, path: str | Path) -> None:
    """Write ``layout`` to ``path`` (.npz) atomically."""
    arrays = {name: np.ascontiguousarray(getattr(layout, name)) for name in ARRAY_FIELDS}
    arrays["metadata"] = np.array([json.dumps(metadata(layout), sort_keys=True, allow_nan=False)])
    atomic_write(path, lambda fh: np.savez(fh, **arrays))


def _bad(path, message, rule="compiled-format") -> WarehouseError:
    return WarehouseError([Problem(str(path), "", message, rule)])


def load_compiled(path: str | Path) -> CompiledLayout:
    """Read a .npz written by :func:`save_compiled`. A corrupt or foreign file raises
    WarehouseError (never a pickle load)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(4) != b"PK\x03\x04":
                raise _bad(path, "not a compiled layout (.npz) file: it is not a zip archive")
        with np.load(path, allow_pickle=False) as npz:
            files = set(npz.files)
            if "metadata" not in files:
                raise _bad(path, "not a compiled warehouse layout (no metadata array)")
            meta = json.loads(str(npz["metadata"].reshape(-1)[0]))
            if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
                raise _bad(path, "not a compiled warehouse layout (unknown metadata format)")
            if meta.get("format_version") != FORMAT_VERSION:
                raise _bad(path, f"compiled with format version {meta.get('format_version')}, this version reads "
                                 f"{FORMAT_VERSION}; recompile the layout", "compiled-version")
            missing = [n for n in ARRAY_FIELDS if n not in files]
            if missing:
                raise _bad(path, f"compiled layout lacks arrays: {', '.join(missing)}")
            arrays = {}
            for name in ARRAY_FIELDS:
                a = npz[name]
                if a.dtype != _DTYPES[name]:
                    raise _bad(path, f"array {name!r} has dtype {a.dtype}, expected {np.dtype(_DTYPES[name])}")
                arrays[name] = a
    except WarehouseError:
        raise
    except FileNotFoundError:
        raise _bad(path, "file not found", "file-not-found") from None
    except (OSError, ValueError, KeyError, IndexError, TypeError, EOFError, zipfile.BadZipFile,
            json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise _bad(path, f"not a readable compiled layout ({type(exc).__name__}: {exc})") from None
    try:
        layout = CompiledLayout(
            **arrays,
            name=str(meta["name"]), paradigm=str(meta["paradigm"]), source_hash=str(meta["source_hash"]),
            grid_shape=(int(meta["grid_shape"][0]), int(meta["grid_shape"][1])), n_delivery=int(meta["n_delivery"]),
            zone_names=tuple(str(z) for z in meta["zone_names"]), workers=dict(meta["workers"]),
            time_model=dict(meta["time_model"]), orders=dict(meta["orders"]), episode=dict(meta["episode"]),
            meta=dict(meta["meta"]), behaviour_hash=str(meta.get("behaviour_hash", "")),
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise _bad(path, f"compiled layout metadata is incomplete ({type(exc).__name__}: {exc})") from None
    _check_shapes(layout, path)
    return layout


def _check_shapes(L: CompiledLayout, path) -> None:
    rows, cols = L.grid_shape
    n, m, k = L.node_cell.shape[0], L.csr_indices.shape[0], L.location_node.shape[0]
    u = L.dist_m.shape[0] if L.dist_m.ndim == 2 else -1
    expect = {
        "cell_type": (rows, cols), "row_pitch_m": (rows,), "col_pitch_m": (cols,), "cell_node": (rows * cols,),
        "csr_indptr": (n + 1,), "csr_length_m": (m,), "location_cell": (k, 2), "location_zone": (k,),
        "location_level": (k,), "location_aisle": (k,), "location_section": (k,), "location_dist_index": (k,),
        "dist_m": (u, u),
    }
    for name, shape in expect.items():
        if getattr(L, name).shape != shape:
            raise _bad(path, f"array {name!r} has shape {getattr(L, name).shape}, expected {shape}")
    ok = (
        (L.highway.shape in ((rows, cols), (0, 0)))
        and L.n_delivery <= k
        and (n == 0 or (L.node_cell.min() >= 0 and L.node_cell.max() < rows * cols))
        and (m == 0 or (L.csr_indices.min() >= 0 and L.csr_indices.max() < n))
        and (k == 0 or (L.location_node.min() >= 0 and L.location_node.max() < n))
        and (k == 0 or (L.location_dist_index.min() >= 0 and L.location_dist_index.max() < u))
        and L.csr_indptr[0] == 0 and L.csr_indptr[-1] == m and bool(np.all(np.diff(L.csr_indptr) >= 0))
    )
    if not ok:
        raise _bad(path, "compiled layout arrays are inconsistent (indices out of range)")
