"""The G1's wireless remote, as the 40 bytes of ``LowState.wireless_remote``.

Layout (little-endian): bytes 0-1 a header, 2-3 the buttons (a bit each, below), then five
float32 axes in [-1, 1]: lx (4), rx (8), ry (12), the L2 trigger (16), ly (20); the rest unused.

What the robot controller does with it (``actions``): **select** or **L2 + B** is the e-stop
(damp), **start** starts (ramp to the default pose), **A** runs the policies; the left stick's
ly is v*_x, the right stick's rx is -w*_z (stick right turns right).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

BUTTONS = ("R1", "L1", "start", "select", "R2", "L2", "F1", "F2", "A", "B", "X", "Y", "up", "right", "down", "left")
SIZE = 40


@dataclass
class Remote:
    buttons: frozenset = frozenset()
    lx: float = 0.0
    rx: float = 0.0
    ry: float = 0.0
    l2: float = 0.0
    ly: float = 0.0

    def encode(self) -> bytes:
        unknown = set(self.buttons) - set(BUTTONS)
        if unknown:
            raise ValueError(f"remote: unknown buttons {sorted(unknown)}; allowed: {list(BUTTONS)}")
        bits = sum(1 << BUTTONS.index(b) for b in self.buttons)
        body = struct.pack("<2BH5f", 0x55, 0x51, bits, self.lx, self.rx, self.ry, self.l2, self.ly)
        return body + bytes(SIZE - len(body))


def decode(raw) -> Remote:
    raw = bytes(bytearray(int(b) & 0xFF for b in raw)) if not isinstance(raw, bytes | bytearray) else bytes(raw)
    if len(raw) < 24:
        return Remote()
    _, _, bits, lx, rx, ry, l2, ly = struct.unpack_from("<2BH5f", raw)
    axes = [float(v) if np.isfinite(v) else 0.0 for v in (lx, rx, ry, l2, ly)]
    return Remote(frozenset(b for i, b in enumerate(BUTTONS) if bits >> i & 1), *axes)


def actions(r: Remote) -> set[str]:
    """The state machine's events the remote asks for (deploy/robot/fsm.py ``EVENTS``)."""
    out = set()
    if "select" in r.buttons or {"L2", "B"} <= r.buttons:
        out.add("estop")
    if "start" in r.buttons:
        out.add("start")
    if "A" in r.buttons:
        out.add("run")
    return out


def velocity(r: Remote, lin_range=(-0.6, 1.0), ang_range=(-1.0, 1.0), deadband: float = 0.05) -> tuple[float, float]:
    """(v*_x m/s, w*_z rad/s) from the sticks, full deflection at the ends of the trained ranges
    (the export metadata's ``command_ranges``; the robot controller passes them)."""

    def scale(v, lo, hi):
        v = 0.0 if abs(v) < deadband else float(np.clip(v, -1.0, 1.0))
        return v * (hi if v > 0 else -lo)

    return scale(r.ly, *lin_range), scale(-r.rx, *ang_range)
