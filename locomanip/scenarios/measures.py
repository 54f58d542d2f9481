"""The measures scenarios report, each defined once, as pure functions of a trace.

Conventions: a trace's time ``t`` [s] is the end of each 20 ms step; the start transient
(the robot settling from its reset pose, which the paper leaves out as the "initial sharp
drop") is the samples with ``t < transient_s``.
"""

from __future__ import annotations

import numpy as np


def after(t: np.ndarray, x: np.ndarray, transient_s: float) -> np.ndarray:
    """The samples of ``x`` after the start transient."""
    return np.asarray(x)[np.asarray(t) >= transient_s]


def amplitude(h: np.ndarray) -> float:
    """Oscillation amplitude of a height trace: half the 5-95 % spread (robust to single spikes)."""
    h = np.asarray(h, dtype=np.float64)
    if h.size < 2:
        return float("nan")
    lo, hi = np.percentile(h, [5, 95])
    return float((hi - lo) / 2)


def peak_to_peak(h: np.ndarray) -> float:
    h = np.asarray(h, dtype=np.float64)
    return float(h.max() - h.min()) if h.size else float("nan")


def per_hand_oscillation(t: np.ndarray, hand_z: np.ndarray, transient_s: float) -> dict:
    """Each hand's amplitude and peak-to-peak after the transient, and the worst hand's
    (``hand_z``: [T, 2] world heights, left then right)."""
    z = after(t, hand_z, transient_s)
    left, right = (amplitude(z[:, i]) for i in (0, 1))
    return {"hand_height_oscillation_left_m": left, "hand_height_oscillation_right_m": right,
            "hand_height_oscillation_worst_m": float(max(left, right)),
            "hand_height_peak_to_peak_left_m": peak_to_peak(z[:, 0]),
            "hand_height_peak_to_peak_right_m": peak_to_peak(z[:, 1])}  # fmt: skip


def reduction(with_policy: float, baseline: float) -> float:
    """1 - with / baseline (NaN where the baseline is not a positive number)."""
    return float(1.0 - with_policy / baseline) if baseline and np.isfinite(baseline) and baseline > 0 else float("nan")


def yaw_drift_radps(t: np.ndarray, yaw: np.ndarray, transient_s: float) -> float:
    """|net heading change| / time after the transient, the yaw unwrapped (a commanded straight
    walk should give 0)."""
    tt, y = after(t, t, transient_s), np.unwrap(after(t, yaw, transient_s))
    return float(abs(y[-1] - y[0]) / (tt[-1] - tt[0])) if tt.size > 1 and tt[-1] > tt[0] else float("nan")


def path_speed_mps(t: np.ndarray, xy: np.ndarray, transient_s: float) -> float:
    """Length of the base's horizontal path after the transient / its time."""
    tt, p = after(t, t, transient_s), after(t, xy, transient_s)
    if tt.size < 2 or tt[-1] <= tt[0]:
        return float("nan")
    return float(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum() / (tt[-1] - tt[0]))


def displacement_m(xy: np.ndarray) -> float:
    """Straight-line distance from the first to the last sample."""
    p = np.asarray(xy, dtype=np.float64)
    return float(np.linalg.norm(p[-1] - p[0])) if len(p) > 1 else 0.0


def hand_drops(t: np.ndarray, hand_z: np.ndarray, at_s: float, end_s: float, window_s: float = 1.5) -> np.ndarray:
    """Each hand's drop [2] m under a load attached at ``at_s``: its mean world height over the
    ``window_s`` before ``at_s`` minus its mean over the last ``window_s`` before ``end_s``
    (NaN for a hand whose windows are empty, e.g. after a fall)."""
    t, z = np.asarray(t), np.asarray(hand_z, dtype=np.float64).reshape(len(t), -1)
    before, last = (t >= at_s - window_s) & (t < at_s), t >= end_s - window_s
    if not before.any() or not last.any():
        return np.full(z.shape[1], np.nan)
    # a 1-D mean per hand (numpy's pairwise sum), the arithmetic of the one-hand measure before
    return np.array([z[before, i].mean() - z[last, i].mean() for i in range(z.shape[1])])
