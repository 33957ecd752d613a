"""Where the data folders shipped with the package live (schemas/, layouts/).

A wheel installs them inside the package (``warehouse/schemas``,
``warehouse/layouts``, see CMakeLists.txt); an editable install or a source
checkout keeps them at the top of the source tree.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

SOURCE_TREE = Path(__file__).resolve().parents[1]


def data_file(folder: str, name: str) -> Path:
    """``folder/name`` from the installed package if present, else from the source tree."""
    packaged = Path(str(resources.files("warehouse"))) / folder / name
    if packaged.is_file():
        return packaged
    return SOURCE_TREE / folder / name
