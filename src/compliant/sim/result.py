"""A recorded run: named columns over time, export to CSV and a summary dict."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import chatter, verdict

__all__ = ["Result"]


class Result:
    """Columns of equal length (``t`` first) and the run's metadata."""

    def __init__(self, columns: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        self.columns = columns
        self.meta = meta

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def t(self) -> np.ndarray:
        return self.columns["t"]

    @property
    def gains(self) -> list[str]:
        """The adapted gains the run recorded (its law's, by the paper's symbols)."""
        return [name for name in self.meta.get("adapted_gains", ()) if name in self.columns]

    def at(self, name: str, t: float) -> float:
        """The value of column ``name`` at the sample nearest to time ``t``."""
        return float(self.columns[name][int(np.argmin(np.abs(self.t - t)))])

    def window(self, name: str, t0: float, t1: float) -> np.ndarray:
        """The samples of ``name`` with ``t0 <= t <= t1``."""
        t = self.t
        return self.columns[name][(t >= t0 - 1e-12) & (t <= t1 + 1e-12)]

    def to_csv(self, path: str | Path, *, extra: dict[str, Any] | None = None) -> None:
        """Write the columns with a header row (``extra``: constant columns put first),
        lines ending in LF. Every number reads back to the same double (Arrow's writer,
        about 5 times Python's)."""
        import pyarrow as pa
        import pyarrow.csv as pacsv

        extra = extra or {}
        n = len(self.t)
        arrays = [pa.array([str(v)] * n) for v in extra.values()]
        arrays += [pa.array(np.asarray(c, dtype=float)) for c in self.columns.values()]
        table = pa.Table.from_arrays(arrays, names=[f"c{i}" for i in range(len(arrays))])
        with open(path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow([*extra, *self.columns])
        with open(path, "ab") as f:
            options = pacsv.WriteOptions(include_header=False, quoting_style="needed")
            pacsv.write_csv(table, f, options)

    @classmethod
    def read_csv(cls, path: str | Path) -> Result:
        """The columns of a CSV that :meth:`to_csv` wrote (or any numeric CSV with a
        header row); ``ValueError`` naming the file if it is not one."""
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if len(rows) < 2:
            raise ValueError(f"{path}: expected a header row and data rows")
        header, body = rows[0], rows[1:]
        try:
            values = np.array(body, dtype=float)
        except ValueError:
            raise ValueError(f"{path}: data rows must be numbers") from None
        if values.ndim != 2 or values.shape[1] != len(header):
            raise ValueError(f"{path}: every row must have {len(header)} values")
        return cls({name: values[:, i] for i, name in enumerate(header)}, {"source": str(path)})

    def summary(self) -> dict[str, Any]:
        """Figures of the run: final and peak force, errors, adapted gains (a diverging
        run's huge numbers may overflow to inf there: judged, not warned about)."""
        with np.errstate(over="ignore", invalid="ignore"):
            return self._summary()

    def _summary(self) -> dict[str, Any]:
        c, t = self.columns, self.t
        error = c["F"] - c["F_target"]
        second_half = t >= t[-1] / 2.0
        out: dict[str, Any] = {"faults": [], **self.meta}
        out.update(
            samples=len(t),
            duration=float(t[-1]),
            F_final=float(c["F"][-1]),
            F_target_final=float(c["F_target"][-1]),
            peak_force=float(np.max(c["F"])),
            peak_x_f=float(np.max(np.abs(c["x_f"]))),
            peak_x_f_rate=_peak_rate(c["x_f"], t),
            rms_error=float(np.sqrt(np.mean(error**2))),
            rms_error_second_half=float(np.sqrt(np.mean(error[second_half] ** 2))),
            max_abs_error_second_half=float(np.max(np.abs(error[second_half]))),
        )
        if self.meta.get("accel_max") is not None and len(t) > 1:  # the command's bang-bang
            dt = float(self.meta.get("dt", t[1] - t[0]))
            out["chatter"] = chatter(c["x_f"], dt, self.meta["accel_max"])
        if "e_m" in c:  # adaptive PID: how closely e follows its reference model (17)
            out["rms_e_minus_e_m"] = float(np.sqrt(np.mean((c["e"] - c["e_m"]) ** 2)))
        gains = {
            name: {
                "initial": float(c[name][0]),
                "final": float(c[name][-1]),
                "min": float(np.min(c[name])),
                "max": float(np.max(c[name])),
            }
            for name in self.gains
        }
        if gains:
            out["gains"] = gains
        out["verdict"] = verdict(c, self.meta)
        out["stable"] = out["verdict"]["stable"]
        return out


def _peak_rate(x: np.ndarray, t: np.ndarray) -> float:
    """The largest rate of ``x`` between two samples (per second; 0 for a single sample: a
    run that ended at its first)."""
    if len(t) < 2:
        return 0.0
    return float(np.max(np.abs(np.diff(x)))) / float(t[1] - t[0])
