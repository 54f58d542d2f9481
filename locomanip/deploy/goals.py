"""The delta policy's goal composition on the robot side (paper Sec. III-D), numpy only.

Frames as in training (``locomanip/mdp/delta.py``): the baseline goal G^u_ref is per hand
(x, y, z, roll, pitch, yaw) in the *heading frame* (origin under the torso, z up, x along the
torso's heading; z is the height above the floor, roll and pitch are world angles). F adds the
delta policy's offsets (metres and radians) to z, roll and pitch; the result goes to the
torso frame, where the upper policy reads its goals.
"""

from __future__ import annotations

import numpy as np

from locomanip.deploy.observations import euler_xyz

GOAL_DIM = 6  # x, y, z, roll, pitch, yaw
EDITED = (2, 3, 4)  # what a^h moves: height, roll, pitch


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack((aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw), -1)  # fmt: skip


def quat_conj(q: np.ndarray) -> np.ndarray:
    return np.concatenate([q[..., :1], -q[..., 1:]], -1)


def quat_rotate_inv(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """conj(q) v q: a world vector in the frame that ``q`` (frame -> world) describes."""
    vq = np.concatenate([np.zeros_like(v[..., :1]), v], -1)
    return quat_mul(quat_mul(quat_conj(q), vq), q)[..., 1:]


def quat_from_euler_xyz(roll, pitch, yaw) -> np.ndarray:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack((cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy), -1)  # fmt: skip


def yaw_of(q: np.ndarray) -> np.ndarray:
    """Yaw [rad] of R = Rz(yaw) Ry Rx."""
    return euler_xyz(q)[..., 2]


def compose(ref: np.ndarray, delta_m_rad: np.ndarray) -> np.ndarray:
    """F: ref [2, 6] plus the offsets [6] (left hand's (z, roll, pitch), then the right's)."""
    out = np.array(ref, dtype=np.float32, copy=True)
    out[:, list(EDITED)] += np.asarray(delta_m_rad, dtype=np.float32).reshape(2, len(EDITED))
    return out


def heading_to_torso(goal: np.ndarray, torso_pos_w: np.ndarray, torso_quat_w: np.ndarray):
    """Heading-frame goals [2, 6] -> torso-frame positions [2, 3] and quaternions [2, 4]."""
    goal = np.asarray(goal, dtype=np.float32)
    p = np.asarray(torso_pos_w, dtype=np.float32)
    q = np.asarray(torso_quat_w, dtype=np.float32)
    psi = yaw_of(q)
    c, s = np.cos(psi), np.sin(psi)
    x, y = goal[:, 0], goal[:, 1]
    pos_w = np.stack((p[0] + c * x - s * y, p[1] + s * x + c * y, goal[:, 2]), -1)
    quat_w = quat_from_euler_xyz(goal[:, 3], goal[:, 4], goal[:, 5] + psi)
    qq = np.broadcast_to(q, quat_w.shape)
    return quat_rotate_inv(qq, pos_w - p), quat_mul(quat_conj(qq), quat_w)
