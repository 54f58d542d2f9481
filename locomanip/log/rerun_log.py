"""Rerun traces of evaluation rollouts, saved as .rrd (the only module importing rerun)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class RerunTrace:
    """One .rrd file; ``log`` writes one policy step of named scalars and 3D points.

    Entity paths follow ``<group>/<name>`` (e.g. ``hand/left/pos_torso/goal``), so the viewer
    groups goal and actual curves of the same quantity under one parent.
    """

    def __init__(self, path: str | Path, application_id: str = "locomanip", recording: str = "eval"):
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(application_id, recording_id=recording)
        self.rec.save(str(self.path))

    def log(self, step: int, time_s: float, scalars: dict[str, float | np.ndarray],
            points: dict[str, np.ndarray] | None = None) -> None:
        rr = self._rr
        self.rec.set_time("step", sequence=step)
        self.rec.set_time("sim_time", duration=time_s)
        for name, value in scalars.items():
            self.rec.log(name, rr.Scalars(np.atleast_1d(np.asarray(value, dtype=np.float64))))
        for name, xyz in (points or {}).items():
            self.rec.log(name, rr.Points3D(np.asarray(xyz, dtype=np.float32).reshape(-1, 3), radii=0.01))

    def log_series(self, times_s, series: dict) -> None:
        """Whole scalar series at once (``series``: name -> [T] values at ``times_s``; a step
        index per sample), far cheaper than ``log`` per step for long recordings."""
        rr = self._rr
        t = np.asarray(times_s, dtype=np.float64)
        index = [rr.TimeColumn("step", sequence=np.arange(len(t))), rr.TimeColumn("sim_time", duration=t)]
        for name, values in series.items():
            self.rec.send_columns(name, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(values, np.float64)))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
