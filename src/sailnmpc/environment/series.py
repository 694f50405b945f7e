"""A speed-and-direction time series read from a CSV file (the csv wind and the csv current).

Columns ``t_s, speed_mps, <direction>_deg``. Linear interpolation in time; the direction is
unwrapped before interpolation so a series crossing north (359 -> 1 deg) interpolates through
0. Before the first and after the last row the end values are held. Times must be finite and
strictly increasing, every cell filled (no gaps), speeds finite, >= 0 and <= ``max_speed_mps``.
The file is UTF-8 text (a byte-order mark is allowed); every error names the field, the file
and the row.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sailnmpc.core.textfile import read_text


class CsvSeries:
    """Speed (m/s) and direction (rad) against time from a CSV file.

    Parameters
    ----------
    path : Path
        The file.
    field : str
        The scenario field that names it, for messages (``"wind.file"``).
    direction : str
        The direction column's name (``"from_deg"`` for the wind, ``"towards_deg"`` for a
        current).
    max_speed_mps : float
        Largest speed allowed.
    """

    def __init__(
        self, path: Path, field: str, direction: str, max_speed_mps: float = math.inf
    ) -> None:
        self.path = Path(path)
        self._field = field
        self._header = ["t_s", "speed_mps", direction]
        t, v, d = self._read(max_speed_mps)
        self._t = t
        self._v = v
        self._d = np.unwrap(np.radians(d))

    def _read(self, max_speed_mps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        path, field = self.path, self._field
        if not path.is_file():
            raise ValueError(f"{field}: {path}: no such file")
        text = read_text(path, f"{field}: {path}")
        reader = csv.reader(io.StringIO(text, newline=""))
        try:
            return self._parse(reader, max_speed_mps)
        except csv.Error as err:
            raise ValueError(f"{field}: {path}:{reader.line_num}: {err}") from None

    def _parse(
        self, reader: Iterator[list[str]], max_speed_mps: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        where = f"{self._field}: {self.path}"
        header = [h.strip() for h in next(reader, [])]
        if header != self._header:
            raise ValueError(f"{where}: header must be '{','.join(self._header)}', got {header}")
        rows: list[tuple[float, float, float]] = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != 3 or any(not c.strip() for c in row):
                raise ValueError(f"{where}:{lineno}: expected 3 values, found a gap")
            try:
                t, v, d = (float(c) for c in row)
            except ValueError:
                raise ValueError(f"{where}:{lineno}: not a number: {row}") from None
            if not all(math.isfinite(x) for x in (t, v, d)):
                raise ValueError(f"{where}:{lineno}: non-finite value {row}")
            if v < 0:
                raise ValueError(f"{where}:{lineno}: speed_mps must be >= 0")
            if v > max_speed_mps:
                raise ValueError(
                    f"{where}:{lineno}: speed_mps {v:g} exceeds the limit of {max_speed_mps:g} m/s"
                )
            if rows and t <= rows[-1][0]:
                raise ValueError(f"{where}:{lineno}: t_s must be strictly increasing")
            rows.append((t, v, d))
        if not rows:
            raise ValueError(f"{where}: no data rows")
        arr = np.array(rows)
        return arr[:, 0], arr[:, 1], arr[:, 2]

    def at(self, t: float) -> tuple[float, float]:
        """``(speed_mps, direction_rad)`` at ``t`` (s), the direction wrapped to [-pi, pi]."""
        speed = float(np.interp(t, self._t, self._v))
        direction = float(np.interp(t, self._t, self._d))
        return speed, math.remainder(direction, 2.0 * math.pi)
