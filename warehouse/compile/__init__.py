"""Compile layer: LayoutSpec -> CompiledLayout (grid, CSR graph in metres, locations,
zones, distance matrix), saved as .npz with JSON metadata.

Use :func:`load_layout` wherever a LAYOUT argument is accepted: it takes a layout JSON
(compiled and cached) or a compiled .npz.
"""

from warehouse.compile.build import compile_spec
from warehouse.compile.cache import (
    cache_dir,
    compile_file,
    load_layout,
    resolve_layout_path,
)
from warehouse.compile.compiled import FORMAT_VERSION, CellType, CompiledLayout
from warehouse.compile.npz import load_compiled, save_compiled, summary_counts

__all__ = [
    "FORMAT_VERSION",
    "CellType",
    "CompiledLayout",
    "cache_dir",
    "compile_file",
    "compile_spec",
    "load_compiled",
    "load_layout",
    "resolve_layout_path",
    "save_compiled",
    "summary_counts",
]
