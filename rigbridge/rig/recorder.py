"""Recording of a run to CSV, one row per control tick, flushed as it goes.

Columns: ``t_s``, then for every Dof of the body ``<joint.dof>.asked`` (what the motion
asked), ``.sent`` (what the guard let through) and ``.measured`` (read back from the servo
through the inverse calibration), all in the body's units. A Dof nobody measures (a passive
one) has an empty ``.measured`` cell. A run that stops on a fault leaves every sample up to
its last tick on disk.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from rigbridge.atomic import check_writable
from rigbridge.errors import FileFormatError


def columns(dof_names: tuple[str, ...]) -> list[str]:
    return ["t_s"] + [f"{name}.{what}" for name in dof_names for what in ("asked", "sent", "measured")]


def _cell(value: float) -> str:
    return "" if math.isnan(value) else f"{value:.10g}"  # 1e-6 of a degree for any angle a joint has


class Recorder:
    """Context manager; ``row`` writes and flushes one tick."""

    def __init__(self, path: str | Path, dof_names: tuple[str, ...]):
        self.path = check_writable(path)
        try:
            self._file = self.path.open("w", newline="", encoding="utf-8")
        except OSError as e:  # no permission, a full disk
            raise FileFormatError(self.path, None, None, f"cannot record to the file: {e.strerror or e}") from None
        self._writer = csv.writer(self._file)
        self._writer.writerow(columns(dof_names))
        self._file.flush()
        self.rows = 0

    def row(self, t_s: float, asked: np.ndarray, sent: np.ndarray, measured: np.ndarray) -> None:
        cells = [f"{t_s:.6f}"]
        for a, s, m in zip(asked.tolist(), sent.tolist(), measured.tolist()):
            cells += [_cell(a), _cell(s), _cell(m)]
        self._writer.writerow(cells)
        self._file.flush()  # a crash or a pulled plug loses no sample that was taken
        self.rows += 1

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
