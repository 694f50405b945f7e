"""Preallocated, labelled simulation logs (in the spirit of python-control's TimeResponseData).

One row per control sample ``k`` (time ``t_k = k T``): the state at ``t_k``, the actuator
rates applied over ``[t_k, t_k + T)``, the wind held over the sample, the reference, and the
controller's diagnostics. Column names carry their units.

With sensors (a ``[sensors]`` table) the log has :data:`SENSING_COLUMNS` after these: the
readings (NaN where a sensor gave none), the true apparent wind, the estimated state and
wind, and the path errors the guidance saw; the first columns stay the *true* state, wind and
path errors (:meth:`Log.record_sensing`).

The wall-clock columns (:data:`TIMING_COLUMNS`) differ between identical runs; they are
written to ``timing.csv`` beside ``timeseries.csv``, so a seeded run's ``timeseries.csv`` is
byte-identical from run to run.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from sailnmpc.core.state import S
from sailnmpc.core.types import Command, Reference, WindSample
from sailnmpc.sensing.sensors import Measurements


class Col(IntEnum):
    """Column indices of the numeric log (names in :data:`COLUMN_NAMES`)."""

    T = 0
    X = 1
    Y = 2
    PHI = 3
    PSI = 4
    U = 5
    V = 6
    P = 7
    R = 8
    DS = 9
    DR = 10
    OMEGA_S = 11
    OMEGA_R = 12
    WIND_SPEED = 13
    WIND_FROM = 14
    U_REF = 15
    PSI_REF = 16
    X_D = 17
    Y_D = 18
    X_E = 19
    Y_E = 20
    MODE = 21
    TACK = 22
    SOLVE_TIME = 23
    STATUS = 24
    ITERATIONS = 25
    COST = 26


COLUMN_NAMES = (
    "t_s",
    "x_m",
    "y_m",
    "phi_rad",
    "psi_rad",
    "u_mps",
    "v_mps",
    "p_radps",
    "r_radps",
    "delta_s_rad",
    "delta_r_rad",
    "omega_s_radps",
    "omega_r_radps",
    "wind_speed_mps",
    "wind_from_rad",
    "u_ref_mps",
    "psi_ref_rad",
    "x_d_m",
    "y_d_m",
    "x_e_m",
    "y_e_m",
    "mode",
    "tack",
    "solve_time_s",
    "solver_status",
    "iterations",
    "cost",
)
#: the columns a run with sensors adds (readings, true apparent wind, estimates)
SENSING_COLUMNS = (
    "gps_x_m",
    "gps_y_m",
    "compass_rad",
    "gyro_p_radps",
    "gyro_r_radps",
    "imu_roll_rad",
    "vane_rad",
    "anemometer_mps",
    "awa_rad",
    "aws_mps",
    "u_est_mps",
    "v_est_mps",
    "p_est_radps",
    "r_est_radps",
    "phi_est_rad",
    "psi_est_rad",
    "x_est_m",
    "y_est_m",
    "wind_speed_est_mps",
    "wind_from_est_rad",
    "wind_from_raw_rad",
    "x_e_est_m",
    "y_e_est_m",
)
#: wall-clock columns: kept in memory, written to ``timing.csv`` instead of ``timeseries.csv``
TIMING_COLUMNS = ("solve_time_s",)
_STATE_TO_COL = (
    (S.X, Col.X),
    (S.Y, Col.Y),
    (S.PHI, Col.PHI),
    (S.PSI, Col.PSI),
    (S.U, Col.U),
    (S.V, Col.V),
    (S.P, Col.P),
    (S.R, Col.R),
    (S.DS, Col.DS),
    (S.DR, Col.DR),
)
_STATE_IDX = np.array([s for s, _ in _STATE_TO_COL])
_COL_IDX = np.array([c for _, c in _STATE_TO_COL])
_INTEGER_COLUMNS = (Col.MODE, Col.TACK, Col.ITERATIONS)
#: the per-sample scalar columns, in the order :meth:`Log.record` fills them
_SCALAR_COLS = np.array(
    [
        Col.T,
        Col.OMEGA_S,
        Col.OMEGA_R,
        Col.WIND_SPEED,
        Col.WIND_FROM,
        Col.U_REF,
        Col.PSI_REF,
        Col.X_D,
        Col.Y_D,
        Col.X_E,
        Col.Y_E,
        Col.MODE,
        Col.TACK,
        Col.SOLVE_TIME,
        Col.STATUS,
        Col.ITERATIONS,
        Col.COST,
    ]
)


class Outcome(StrEnum):
    """How a run ended: all its samples, or early because the boat capsized (|roll| beyond
    ``plant.capsize_deg``) or the model diverged (a non-finite state)."""

    COMPLETED = "completed"
    CAPSIZED = "capsized"
    DIVERGED = "diverged"


@dataclass
class Result:
    """A finished (or early-ended) run.

    ``data`` has one row per logged sample and one column per name in ``columns``;
    ``statuses`` maps the integer codes of the ``solver_status`` column to words.
    ``outcome`` says how the run ended; ``termination`` is ``"completed"`` or the reason in
    words (one line).
    """

    data: np.ndarray
    statuses: list[str]
    outcome: Outcome = Outcome.COMPLETED
    termination: str = "completed"
    final_state: np.ndarray | None = None
    wall_time_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    columns: tuple[str, ...] = COLUMN_NAMES

    def __getitem__(self, name: str) -> np.ndarray:
        """The column called ``name`` (a view)."""
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {', '.join(self.columns)}") from None

    def __len__(self) -> int:
        return int(self.data.shape[0])

    @property
    def t_s(self) -> np.ndarray:
        return self.data[:, Col.T]

    def status_words(self) -> list[str]:
        """The ``solver_status`` column as words."""
        return [self.statuses[int(c)] for c in self["solver_status"]]

    def to_csv_text(self) -> str:
        """The log without the wall-clock columns as CSV text (``timeseries.csv``; formatting
        ``%.10g``, so identical runs give identical bytes)."""
        keep = [j for j, name in enumerate(self.columns) if name not in TIMING_COLUMNS]
        return self._csv(keep)

    def timing_csv_text(self) -> str:
        """``t_s`` and the wall-clock columns as CSV text (``timing.csv``)."""
        keep = [j for j, name in enumerate(self.columns) if name == "t_s"]
        keep += [j for j, name in enumerate(self.columns) if name in TIMING_COLUMNS]
        return self._csv(keep)

    def _csv(self, keep: list[int]) -> str:
        buf = io.StringIO()
        buf.write(",".join(self.columns[j] for j in keep) + "\n")
        words = self.statuses
        status = self.columns.index("solver_status") if "solver_status" in self.columns else -1
        integer = {self.columns.index(COLUMN_NAMES[c]) for c in _INTEGER_COLUMNS}
        for row in self.data[:, keep]:
            cells = []
            for j, value in zip(keep, row, strict=True):
                if j == status:
                    cells.append(words[int(value)])
                elif j in integer:
                    cells.append(str(int(value)))
                elif math.isnan(value):
                    cells.append("nan")
                else:
                    cells.append(f"{value:.10g}")
            buf.write(",".join(cells) + "\n")
        return buf.getvalue()

    def to_frame(self) -> Any:
        """The log as a pandas DataFrame (pandas is optional: ``pip install pandas``)."""
        try:
            import pandas as pd  # noqa: PLC0415
        except ImportError:
            raise ImportError(
                "Result.to_frame() needs pandas, an optional dependency: pip install pandas"
            ) from None

        frame = pd.DataFrame(self.data, columns=list(self.columns))
        frame["solver_status"] = self.status_words()
        return frame

    @classmethod
    def from_csv(cls, path: Path) -> Result:
        """Read a ``timeseries.csv`` written by :meth:`to_csv_text` (and the wall-clock
        columns of the ``timing.csv`` beside it, when there is one)."""
        result = cls._from_csv(Path(path))
        timing = Path(path).with_name("timing.csv")
        if timing.is_file() and not set(TIMING_COLUMNS) & set(result.columns):
            extra = cls._from_csv(timing)
            names = [c for c in extra.columns if c in TIMING_COLUMNS]
            if len(extra) == len(result) and names:
                cols = [extra.columns.index(c) for c in names]
                result.data = np.hstack([result.data, extra.data[:, cols]])
                result.columns = (*result.columns, *names)
        return result

    @classmethod
    def _from_csv(cls, path: Path) -> Result:
        text = path.read_text().splitlines()
        header = tuple(text[0].split(","))
        statuses: list[str] = []
        rows = []
        status_col = header.index("solver_status") if "solver_status" in header else -1
        for line in text[1:]:
            cells = line.split(",")
            if status_col >= 0:
                word = cells[status_col]
                if word not in statuses:
                    statuses.append(word)
                cells[status_col] = str(statuses.index(word))
            rows.append([float(c) for c in cells])
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
        return cls(data=data, statuses=statuses or ["ok"], columns=header)


class Log:
    """Preallocated log for ``n`` samples; :meth:`record` fills row ``k`` in place
    (``sensing``: with the :data:`SENSING_COLUMNS`, filled by :meth:`record_sensing`)."""

    def __init__(self, n: int, sensing: bool = False) -> None:
        self.columns = COLUMN_NAMES + (SENSING_COLUMNS if sensing else ())
        self.data = np.full((n, len(self.columns)), np.nan)
        self.statuses: list[str] = ["ok"]
        self._status_code: dict[str, int] = {"ok": 0}
        self.rows = 0

    def record(
        self,
        k: int,
        t: float,
        state: np.ndarray,
        rates: np.ndarray,
        ref: Reference,
        wind: WindSample,
        cmd: Command,
    ) -> None:
        word = cmd.word
        code = self._status_code.get(word)
        if code is None:
            code = len(self.statuses)
            self.statuses.append(word)
            self._status_code[word] = code
        row = self.data[k]
        row[_COL_IDX] = state[_STATE_IDX]
        row[_SCALAR_COLS] = (
            t,
            rates[0],
            rates[1],
            wind.speed_mps,
            wind.from_rad,
            ref.u_mps,
            ref.psi_rad,
            ref.x_d_m,
            ref.y_d_m,
            ref.x_e_m,
            ref.y_e_m,
            ref.mode,
            ref.tack,
            cmd.solve_time_s,
            code,
            cmd.iterations,
            cmd.cost,
        )
        self.rows = k + 1

    def record_sensing(
        self,
        k: int,
        meas: Measurements,
        true_apparent: tuple[float, float],
        estimate: np.ndarray,
        wind: WindSample,
        raw_wind: WindSample,
        ref: Reference,
    ) -> None:
        """Fill the :data:`SENSING_COLUMNS` of row ``k``: the readings, the true apparent
        wind ``(angle rad, speed m/s)``, the 10-entry ``estimate``, the filtered and the
        raw estimated wind, and the path errors of ``ref`` (the guidance's, estimated)."""
        self.data[k, len(COLUMN_NAMES) :] = (
            meas.gps_x_m,
            meas.gps_y_m,
            meas.compass_rad,
            meas.gyro_p_radps,
            meas.gyro_r_radps,
            meas.roll_rad,
            meas.vane_rad,
            meas.anemometer_mps,
            *true_apparent,
            *estimate[:8],
            wind.speed_mps,
            wind.from_rad,
            raw_wind.from_rad,
            ref.x_e_m,
            ref.y_e_m,
        )

    def result(self, **kwargs: Any) -> Result:
        data = self.data[: self.rows].copy()
        return Result(data=data, statuses=list(self.statuses), columns=self.columns, **kwargs)
