"""OpenSim models (.osim) as rigbridge bodies: ``rigbridge import-osim`` (docs/importing-opensim.md).

``read_osim`` reads either file layout into a neutral description; ``convert`` turns the chosen
joints of it into a Body. ``import_osim`` does both.
"""

from __future__ import annotations

from pathlib import Path

from rigbridge.formats.osim.document import OsimModel, read_osim
from rigbridge.formats.osim.to_body import OsimImport, OsimImportError, convert


def import_osim(path: str | Path, joints: list[str] | None = None, name: str | None = None) -> OsimImport:
    """The joints of an .osim file (all of them, or those named) as a rigbridge Body."""
    return convert(read_osim(path), joints, name)


__all__ = ["OsimImport", "OsimImportError", "OsimModel", "convert", "import_osim", "read_osim"]
