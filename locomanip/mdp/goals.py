"""Kinematics-aware goal sampling for the upper body (paper Alg. 1), batched with
pytorch-kinematics.

1. draw the left arm's 7 joints uniformly within their limits;
2. forward kinematics (torso frame) of the left palm;
3. keep samples whose palm lies in the task-space cuboid W_L, whose palm direction is inside
   the orientation cone (aperture delta around the torso's forward axis) and whose elbow-link
   direction makes an angle < 90 deg with the palm direction; redraw the rest (vectorised,
   bounded retries);
4. mirror the left joints onto the right arm and run its FK (ours, ``workspace.mirror=false``:
   mirror a second, independent left sample, so the hands' goals differ);
5. (our addition, ``workspace.collision_free``, on by default) reject goals whose two-arm
   configuration q* is in self-collision: MuJoCo's own collision detection on the
   fixed-torso model at q*. Without it 25.6 % of Alg. 1's goals collide (torso against
   shoulder-yaw, elbow against elbow, hand against hand); approaching them is penalised by
   the collision term, and even driving the joints straight to q* leaves 0.095 m there.

Directions: the palm direction e_L is the palm site's x-axis (the hand points along it); the
elbow-link direction e_elbow is the forearm, from the elbow joint to the wrist-roll joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytorch_kinematics as pk
import pytorch_kinematics.mjcf as pk_mjcf
import torch

from locomanip.config.schema import WorkspaceConfig
from locomanip.robot import g1
from locomanip.robot.model import build_model, model_xml

# pytorch-kinematics 0.10 keys its MuJoCo joint-type table by mjtJoint enums, which no
# longer compare equal to the numpy ints that mujoco 3.14 returns for joint.type; re-key the
# table by plain ints so its MJCF loader accepts the model.
_fixed_types = {int(k): v for k, v in pk_mjcf.JOINT_TYPE_MAP.items()}
pk_mjcf.JOINT_TYPE_MAP.clear()
pk_mjcf.JOINT_TYPE_MAP.update(_fixed_types)


class GoalSamplingError(RuntimeError):
    pass


@dataclass
class HandGoals:
    joint_pos: torch.Tensor  # [B, 14] q^{u*}, left arm then right arm (UPPER_JOINTS order)
    pos_torso: torch.Tensor  # [B, 2, 3] palm positions, torso frame [m]
    quat_torso: torch.Tensor  # [B, 2, 4] palm orientations, torso frame (w, x, y, z)


def _matrix_to_quat(rot: torch.Tensor) -> torch.Tensor:
    q = pk.matrix_to_quaternion(rot)  # (w, x, y, z)
    return q * torch.where(q[..., :1] < 0, -1.0, 1.0)


class GoalSampler:
    def __init__(self, workspace: WorkspaceConfig) -> None:
        self.ws = workspace
        xml = model_xml("fixed_torso")
        self.chains = [
            pk.build_serial_chain_from_mjcf(xml, site, g1.TORSO_BODY).to(dtype=torch.float64)
            for site in g1.HAND_SITES
        ]
        _, info = build_model("fixed_torso")
        rng = torch.as_tensor(info.joint_range, dtype=torch.float64)  # [14, 2] UPPER order
        self.left_lo, self.left_hi = rng[:7, 0], rng[:7, 1]
        self.mirror = torch.as_tensor(g1.ARM_MIRROR_SIGN, dtype=torch.float64)
        self.box_lo = torch.tensor([workspace.x[0], workspace.y[0], workspace.z[0]], dtype=torch.float64)
        self.box_hi = torch.tensor([workspace.x[1], workspace.y[1], workspace.z[1]], dtype=torch.float64)
        self._cmodel, self._cinfo = build_model("fixed_torso")
        self._cdata = mujoco.MjData(self._cmodel)
        names = self.chains[0].get_frame_names()
        self._elbow, self._wrist = g1.ELBOW_BODIES[0], "left_wrist_roll_link"
        assert self._elbow in names and self._wrist in names, names

    def fk(self, arm: int, q: torch.Tensor) -> dict[str, torch.Tensor]:
        """Transforms [B, 4, 4] of every frame of one arm (0 left, 1 right), torso frame."""
        tf = self.chains[arm].forward_kinematics(q.to(torch.float64), end_only=False)
        return {k: v.get_matrix() for k, v in tf.items()}

    def accept(self, frames: dict[str, torch.Tensor]) -> torch.Tensor:
        """The filters of Alg. 1 on left-arm FK results: bool [B]."""
        palm = frames[g1.HAND_SITES[0]]
        pos, e_hand = palm[:, :3, 3], palm[:, :3, 0]
        in_box = ((pos >= self.box_lo) & (pos <= self.box_hi)).all(-1)
        forward = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
        in_cone = (e_hand @ forward).clamp(-1, 1).acos() <= 0.5 * self.ws.aperture_rad + 1e-12
        e_elbow = frames[self._wrist][:, :3, 3] - frames[self._elbow][:, :3, 3]
        cos = (e_elbow * e_hand).sum(-1) / (e_elbow.norm(dim=-1) * e_hand.norm(dim=-1))
        elbow_ok = cos.clamp(-1, 1).acos() < self.ws.max_elbow_angle_rad
        return in_box & in_cone & elbow_ok

    def in_collision(self, q_arms: torch.Tensor) -> torch.Tensor:
        """bool [B]: the fixed-torso G1 at these 14 arm joints (UPPER order) has at least one
        contact. The model has no floor and no contact at the default pose, so any contact is
        a self-collision; every collision geom has margin 0, so a contact means penetration."""
        m, d, adr = self._cmodel, self._cdata, self._cinfo.qpos_adr
        out = np.zeros(q_arms.shape[0], dtype=bool)
        for i, q in enumerate(q_arms.detach().cpu().numpy()):
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            out[i] = d.ncon > 0
        return torch.from_numpy(out)

    def sample(self, n: int, generator: torch.Generator) -> HandGoals:
        q_left = self._sample_left(n, generator)
        # Alg. 1: the right arm mirrors the left; workspace.mirror=false: it mirrors a second
        # left sample, drawn so that the pair of arms is collision-free
        if self.ws.mirror:
            q_right = q_left * self.mirror
        else:
            q_right = self._sample_left(n, generator, partner=q_left, spread=self.ws.pair_spread_rad) * self.mirror
        palms = [self.fk(0, q_left)[g1.HAND_SITES[0]], self.fk(1, q_right)[g1.HAND_SITES[1]]]
        pos = torch.stack([p[:, :3, 3] for p in palms], dim=1)
        quat = torch.stack([_matrix_to_quat(p[:, :3, :3]) for p in palms], dim=1)
        return HandGoals(torch.cat([q_left, q_right], dim=1).float(), pos.float(), quat.float())

    def _sample_left(self, n: int, generator: torch.Generator, partner: torch.Tensor | None = None,
                     spread: float | None = None) -> torch.Tensor:
        """n left-arm joint samples passing Alg. 1's filters; the collision check is of the two
        arms at (q, mirror(q)), or at (partner, mirror(q)) when a left partner is given. With
        ``spread`` [rad], each joint is drawn within +-spread of the partner's (clipped to its
        limits) instead of over its whole range."""
        q_left = torch.empty(n, 7, dtype=torch.float64)
        todo = torch.arange(n)
        for _ in range(self.ws.max_tries):
            u = torch.rand(todo.numel(), 7, generator=generator, dtype=torch.float64)
            if spread is None or partner is None:
                q = self.left_lo + u * (self.left_hi - self.left_lo)
            else:
                q = torch.minimum(torch.maximum(partner[todo] + spread * (2 * u - 1), self.left_lo), self.left_hi)
            ok = self.accept(self.fk(0, q))
            if self.ws.collision_free and ok.any():
                rows = ok.nonzero().flatten()
                left = q[rows] if partner is None else partner[todo[rows]]
                ok[rows[self.in_collision(torch.cat([left, q[rows] * self.mirror], dim=1))]] = False
            q_left[todo[ok]] = q[ok]
            todo = todo[~ok]
            if todo.numel() == 0:
                break
        else:
            raise GoalSamplingError(
                f"goal sampler: {todo.numel()} of {n} samples still rejected after "
                f"stage.workspace.max_tries={self.ws.max_tries}; widen stage.workspace "
                f"(x={self.ws.x}, y={self.ws.y}, z={self.ws.z}, aperture_rad={self.ws.aperture_rad}, "
                f"collision_free={self.ws.collision_free})"
            )
        return q_left


def mirror_pose(pos: torch.Tensor, quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Reflect a pose through the torso's x-z plane: y -> -y; R -> M R M with M = diag(1,-1,1),
    which for a quaternion (w, x, y, z) is (w, -x, y, -z)."""
    m = torch.tensor([1.0, -1.0, 1.0], dtype=pos.dtype)
    qm = torch.tensor([1.0, -1.0, 1.0, -1.0], dtype=quat.dtype)
    return pos * m, quat * qm


__all__ = ["GoalSampler", "GoalSamplingError", "HandGoals", "mirror_pose"]
