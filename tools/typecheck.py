"""Type-check rigbridge as the wheel lays it out: ``python tools/typecheck.py [mypy options]``.

The wheel maps ``sim/`` to ``rigbridge.sim`` and ``firmware_profiles/`` to
``rigbridge.firmware_profiles`` (pyproject's package-dir); mypy knows nothing of that mapping,
so it is given a tree of symbolic links in that layout. The settings are pyproject's
``[tool.mypy]``. Exits with mypy's status; the tests run it (tests/test_typecheck.py).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PROJECT = Path(__file__).resolve().parents[1]


def wheel_layout(root: Path) -> Path:
    """Links under ``root`` that lay the sources out as the installed package; returns the package."""
    mapping = tomllib.loads((PROJECT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    package = root / "rigbridge"
    package.mkdir()
    for child in (PROJECT / mapping["rigbridge"]).iterdir():
        if child.name != "__pycache__":
            (package / child.name).symlink_to(child)
    for name, folder in mapping.items():
        if name != "rigbridge":
            (package / name.split(".", 1)[1]).symlink_to(PROJECT / folder)
    return package


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="rigbridge-typecheck-") as tmp:
        wheel_layout(Path(tmp))
        command = [sys.executable, "-m", "mypy", "--config-file", str(PROJECT / "pyproject.toml"), *argv, "rigbridge"]
        return subprocess.run(command, cwd=tmp).returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
