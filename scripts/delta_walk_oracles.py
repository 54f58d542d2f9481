"""What the goal-offset channel can do for the walk, with privileged information: two oracles
that write a^h from the hands' true world heights instead of a delta policy. The loop is the
``walk`` scenario's (v* = 0.7 m/s, hands at 0.9 m with zero roll and pitch, G^u_ref held, the
nominal model), built from a delta checkpoint's config (only its frozen policies and stage
settings are used, not its weights). Prints the hand-height oscillation the scenario reports.

    python scripts/delta_walk_oracles.py pi  <delta ref> kp=1.5 ki=15
    python scripts/delta_walk_oracles.py ilc <delta ref> gain=0.8 lead=3 runs=6 [kp=0 ki=0]

pi: a^h_z = kp e + ki * integral(e) per hand, e = 0.9 m - hand height (integral clamped to
+-15 cm, a^h_z to +-30 cm). ilc: a feed-forward offset table over the gait clock's phase (the
lower policy's 0.8 s cycle, 40 policy steps), updated after each 20 s run by gain x the mean
error at each phase ``lead`` steps ahead (its mean removed), optionally on top of the PI law.
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from locomanip.scenarios import base as S
from locomanip.scenarios import measures
from locomanip.scenarios.training import commanded_episode

V_X_MPS, DURATION_S = 0.7, 20.0


def run(ref: str, table: np.ndarray | None, kp: float, ki: float) -> tuple[float, np.ndarray | None, bool]:
    """One 20 s walk: (oscillation m, per-step errors [steps, 2] or None on a fall, fell)."""
    ep = commanded_episode(ref, V_X_MPS, DURATION_S, hold_goal=True)
    base = ep.base
    dt, scale = base.step_dt_s, ep.action_scale
    integral, errs, heights = np.zeros(2), np.zeros((ep.steps, 2)), []
    with torch.no_grad():
        for k in range(ep.steps):
            e = S.HAND_HEIGHT_M - base.state.hand_pos_w()[0, :, 2].numpy()
            errs[k] = e
            integral = np.clip(integral + ki * e * dt, -0.15, 0.15)
            ff = table[k % len(table)] if table is not None and k * dt >= S.TRANSIENT_S else 0.0
            off = np.clip(kp * e + integral + ff, -0.3, 0.3)
            a = torch.zeros(1, 6)
            a[0, 0], a[0, 3] = off[0] / scale, off[1] / scale
            ep.td["action"] = a
            ep.td = ep.env.step(ep.td)["next"]
            if bool(ep.td["terminated"][0]):
                return float("nan"), None, True
            heights.append(float(base.state.hand_pos_w()[0, :, 2].mean()))
    h = np.asarray(heights)
    return measures.amplitude(h[np.arange(len(h)) * dt >= S.TRANSIENT_S]), errs, False


def main(argv: list[str]) -> None:
    if len(argv) < 2 or argv[0] not in ("pi", "ilc"):
        raise SystemExit(__doc__)
    mode, ref = argv[0], argv[1]
    kw = dict(a.split("=", 1) for a in argv[2:])
    kp, ki = float(kw.get("kp", 0.0)), float(kw.get("ki", 0.0))
    torch.set_num_threads(1)
    if mode == "pi":
        amp, _, fell = run(ref, None, kp, ki)
        print(f"pi kp {kp} ki {ki}: oscillation {amp * 100:.2f} cm, fell {fell}")
        return
    period = 40  # steps of the lower policy's 0.8 s gait clock at 50 Hz
    gain, lead, runs = float(kw.get("gain", 0.8)), int(kw.get("lead", 3)), int(kw.get("runs", 6))
    table = np.zeros((period, 2))
    k0 = round(S.TRANSIENT_S * 50) + period  # whole cycles after the start transient (50 Hz)
    for j in range(runs):
        amp, errs, fell = run(ref, table, kp, ki)
        print(f"ilc run {j}: oscillation {amp * 100:.2f} cm, fell {fell}", flush=True)
        if fell:
            return
        e = errs[k0:]
        phase = (k0 + np.arange(len(e))) % period
        mean = np.stack([e[phase == p].mean(0) for p in range(period)])
        table += gain * np.roll(mean - mean.mean(0), -lead, axis=0)


if __name__ == "__main__":
    main(sys.argv[1:])
