"""Batched rotation helpers. Quaternions are MuJoCo's (w, x, y, z), shape [..., 4]."""

from __future__ import annotations

import torch


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    return torch.cat([q[..., :1], -q[..., 1:]], dim=-1)


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        dim=-1,
    )


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v [..., 3] by unit quaternions q [..., 4]."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * torch.cross(u, v, dim=-1)
    return v + w * t + torch.cross(u, t, dim=-1)


def quat_rotate_inv(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    return quat_rotate(quat_conj(q), v)


def quat_error_angle(q: torch.Tensor, q_target: torch.Tensor) -> torch.Tensor:
    """||Log(q ⊗ conj(q_target))||: the rotation angle [rad] between two orientations, in [0, pi].

    Computed with atan2 of the vector and scalar parts, which stays accurate near zero where
    acos of the scalar part loses half the digits; abs() picks the shorter of q and -q.
    """
    d = quat_mul(q, quat_conj(q_target))
    return 2.0 * torch.atan2(d[..., 1:].norm(dim=-1), d[..., 0].abs())


def quat_slerp(q0: torch.Tensor, q1: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Spherical interpolation from q0 (t = 0) to q1 (t = 1) along the shorter arc; t [...]
    broadcasts against the quaternions' leading dimensions."""
    dot = (q0 * q1).sum(-1, keepdim=True)
    q1 = torch.where(dot < 0, -q1, q1)
    dot = dot.abs().clamp(max=1.0)
    t = t[..., None]
    theta = torch.acos(dot)
    s = torch.sin(theta)
    near = s < 1e-6  # (almost) the same orientation: linear, then normalised
    w0 = torch.where(near, 1.0 - t, torch.sin((1.0 - t) * theta) / torch.where(near, 1.0, s))
    w1 = torch.where(near, t, torch.sin(t * theta) / torch.where(near, 1.0, s))
    q = w0 * q0 + w1 * q1
    return q / q.norm(dim=-1, keepdim=True)


def quat_to_euler_xyz(q: torch.Tensor) -> torch.Tensor:
    """Roll-pitch-yaw [rad] (extrinsic x-y-z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll))."""
    w, x, y, z = q.unbind(-1)
    roll = torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = torch.asin(torch.clamp(2 * (w * y - z * x), -1.0, 1.0))
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return torch.stack((roll, pitch, yaw), dim=-1)


def euler_xyz_to_quat(rpy: torch.Tensor) -> torch.Tensor:
    r, p, y = (rpy[..., i] * 0.5 for i in range(3))
    cr, sr, cp, sp, cy, sy = r.cos(), r.sin(), p.cos(), p.sin(), y.cos(), y.sin()
    return torch.stack(
        (
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ),
        dim=-1,
    )


def quat_to_rot6d(q: torch.Tensor) -> torch.Tensor:
    """First two columns of the rotation matrix [..., 6]: a continuous encoding for networks
    (Zhou et al. 2019), unlike Euler angles which jump at +-pi."""
    w, x, y, z = q.unbind(-1)
    c0 = torch.stack((1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)), -1)
    c1 = torch.stack((2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)), -1)
    return torch.cat((c0, c1), dim=-1)


def quat_from_euler_xyz(roll: torch.Tensor, pitch: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll): the inverse of ``quat_to_euler_xyz``."""
    cr, sr = torch.cos(roll / 2), torch.sin(roll / 2)
    cp, sp = torch.cos(pitch / 2), torch.sin(pitch / 2)
    cy, sy = torch.cos(yaw / 2), torch.sin(yaw / 2)
    return torch.stack((cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                        cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy), -1)  # fmt: skip


def yaw_of(q: torch.Tensor) -> torch.Tensor:
    """Yaw [rad] of R = Rz(yaw) Ry Rx."""
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
