"""The leg posture of a squat: the hip-pitch, knee and ankle-pitch offsets from the default pose
that lower the pelvis by a given drop with both feet flat and straight under it (ours, the
squat extension's posture prior; see ``mdp.commands.HeightCommand``).

Why a prior: the lower policy's joint targets are q_default + 0.1 a (Table I's action scale).
Lowering the pelvis 10 cm with the feet flat needs +0.88 rad of knee, -0.40 rad of hip pitch and
-0.48 rad of ankle pitch (``posture_table``), so an action of 8.8 on each knee, near the
env's +-10 clip and 77 per knee in the action-magnitude penalty. A policy fine-tuned from the
walking one never went there (its pelvis stayed at 0.753-0.762 m for every h*; docs/results.md).
With the prior the default pose itself follows h*, and the policy's actions stay residuals.

Solved once by Gauss-Newton on MuJoCo's kinematics of the fixed-base model (each leg its own
chain, the foot's position in the pelvis frame and its pitch as the constraints), tabulated
every ``STEP_M`` and interpolated.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

STEP_M = 0.005
MAX_DROP_M = 0.15
LEG_JOINTS = tuple(f"{side}_{j}_joint" for side in ("left", "right") for j in ("hip_pitch", "knee", "ankle_pitch"))


def _solve_leg(model, data, adr: list[int], foot: int, drop_m: float, q0: np.ndarray) -> np.ndarray:
    import mujoco

    def fk(q):
        data.qpos[:] = model.key_qpos[0]
        data.qpos[:3], data.qpos[3:7] = 0.0, (1.0, 0.0, 0.0, 0.0)
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        r = data.xmat[foot].reshape(3, 3)
        return np.array([data.xpos[foot, 0], data.xpos[foot, 2], np.arctan2(r[0, 2], r[2, 2])])

    goal = fk(q0) + np.array([0.0, drop_m, 0.0])
    q = q0.copy()
    for _ in range(50):
        e = fk(q) - goal
        if np.abs(e).max() < 1e-9:
            break
        jac = np.stack([(fk(q + dq) - fk(q - dq)) / 2e-6 for dq in np.eye(3) * 1e-6], axis=1)
        q = q - np.linalg.solve(jac, e)
    else:
        raise RuntimeError(f"leg IK did not converge for a {drop_m} m drop (residual {np.abs(e).max():.2e})")
    return q - q0


@functools.lru_cache(maxsize=8)
def posture_table(stance_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(drops [K] m, offsets [K, 6] rad of LEG_JOINTS). ``stance_rad``: the (hip pitch, knee,
    ankle pitch) the legs stand at, from the default pose; the IK starts there, so the offsets
    are the squat's change from that stance (see ``HeightCommand``: a policy that stands with
    bent knees drops further for the same offsets, the legs being less straight)."""
    import mujoco

    from locomanip.robot.model import build_model

    model, _ = build_model("floating")
    data = mujoco.MjData(model)
    drops = np.arange(0.0, MAX_DROP_M + STEP_M / 2, STEP_M)
    out = np.zeros((drops.size, 6))
    for leg, side in enumerate(("left", "right")):
        names = LEG_JOINTS[3 * leg : 3 * leg + 3]
        adr = [int(model.joint(n).qposadr[0]) for n in names]
        q0 = model.key_qpos[0][adr] + np.asarray(stance_rad, dtype=np.float64)
        foot = model.body(f"{side}_ankle_roll_link").id
        for k, d in enumerate(drops):
            out[k, 3 * leg : 3 * leg + 3] = _solve_leg(model, data, adr, foot, float(d), q0)
    return drops, out


@functools.lru_cache(maxsize=8)
def _table_tensor(stance_rad: tuple[float, ...]) -> torch.Tensor:
    return torch.as_tensor(posture_table(stance_rad)[1], dtype=torch.float32)


def leg_offsets(drop_m: torch.Tensor, stance_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> torch.Tensor:
    """Offsets [N, 6] rad of LEG_JOINTS for pelvis drops ``drop_m`` [N] (clamped to
    [0, MAX_DROP_M]) from ``stance_rad``, linear between the table's entries. Called every
    policy step by ``HeightCommand``: the table's tensor is made once per stance."""
    t = _table_tensor(tuple(float(x) for x in stance_rad))
    x = (drop_m.float().clamp(0.0, MAX_DROP_M) / STEP_M).clamp(max=len(t) - 1)
    lo = x.floor().long().clamp(max=len(t) - 2)
    w = (x - lo)[:, None]
    return t[lo] * (1 - w) + t[lo + 1] * w
