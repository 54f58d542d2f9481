"""Per-measure statistics over seeds and the gate rule.

A row is summarised by the Student-t 95 % interval of the mean over seeds; a gate holds only
at the interval's unfavourable end (the upper end for ``<=``, the lower end for ``>=``, both
ends inside for ``between``). A seed that produced no value (a group that failed, a NaN) counts
as missing, and a gate with a missing seed does not pass: a measure cannot pass by losing the
seeds where it did badly.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as _st

GATE_OPS = ("<=", ">=", "between", "==")


def t_interval(values, level: float = 0.95) -> tuple[float, float]:
    """The two-sided Student-t interval of the mean of ``values`` (NaN for fewer than 2 values;
    a zero spread gives the mean twice)."""
    x = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if x.size < 2:
        return (float("nan"), float("nan"))
    m, s = float(x.mean()), float(x.std(ddof=1))
    half = float(_st.t.ppf(0.5 + level / 2, df=x.size - 1)) * s / math.sqrt(x.size)
    return (m - half, m + half)


def summarise(values) -> dict:
    """``n``, ``mean``, ``std`` (ddof 1), ``ci95``, ``min``, ``max`` of the finite values, and
    ``n_missing`` for the rest."""
    vals = [None if v is None or not np.isfinite(v) else float(v) for v in values]
    x = np.asarray([v for v in vals if v is not None], dtype=np.float64)
    nan = float("nan")
    return {"n": int(x.size), "n_missing": len(vals) - int(x.size),
            "mean": float(x.mean()) if x.size else nan,
            "std": float(x.std(ddof=1)) if x.size > 1 else (0.0 if x.size else nan),
            "ci95": list(t_interval(x)) if x.size > 1 else ([float(x[0])] * 2 if x.size else [nan, nan]),
            "min": float(x.min()) if x.size else nan, "max": float(x.max()) if x.size else nan}  # fmt: skip


def unfavourable_end(gate: dict, ci95) -> float | tuple[float, float]:
    """The end of the interval the gate is judged at."""
    lo, hi = ci95
    op = gate["op"]
    if op == "<=":
        return hi
    if op == ">=":
        return lo
    return (lo, hi)


def passes(gate: dict | None, row: dict) -> bool | None:
    """Whether ``row`` (a ``summarise`` result) holds ``gate`` at its interval's unfavourable
    end; None where there is no gate. ``==`` (a rate that must be exactly ``value``, e.g. no
    fall in any seed) compares every seed's value, through ``min`` and ``max``."""
    if gate is None:
        return None
    if row["n"] == 0 or row["n_missing"] > 0:
        return False
    op, v = gate["op"], gate["value"]
    if op == "==":
        return bool(row["min"] == v and row["max"] == v)
    end = unfavourable_end(gate, row["ci95"])
    if op == "between":
        lo, hi = end
        return bool(np.isfinite(lo) and np.isfinite(hi) and v[0] <= lo and hi <= v[1])
    if not np.isfinite(end):
        return False
    return bool(end <= v) if op == "<=" else bool(end >= v)


def margin(gate: dict | None, row: dict) -> float | None:
    """How far the unfavourable end clears (> 0) or misses (< 0) the gate, in the measure's
    unit; None for ``==`` and ungated rows."""
    if gate is None or gate["op"] == "==" or row["n"] == 0:
        return None
    end = unfavourable_end(gate, row["ci95"])
    v = gate["value"]
    if gate["op"] == "<=":
        return float(v - end)
    if gate["op"] == ">=":
        return float(end - v)
    lo, hi = end
    return float(min(lo - v[0], v[1] - hi))
