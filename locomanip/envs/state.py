"""Named, typed access to the batched simulator data; frames and units are in the names."""

from __future__ import annotations

import torch

from locomanip.robot.model import ModelInfo
from locomanip.sim.backend import SimBackend


class RobotState:
    """Read-only views of the G1 state across all envs. Every accessor returns float32 [N, ...].

    Sensor-derived values (``*_w``, ``*_torso``) come from the last physics substep's
    ``mj_step``, so they lag qpos/qvel by one 5 ms substep, as on MuJoCo's own ``mj_step``.
    """

    def __init__(self, sim: SimBackend, info: ModelInfo) -> None:
        self.sim = sim
        self.info = info
        self._qpos = sim.field("qpos")
        self._qvel = sim.field("qvel")
        self._sensordata = sim.field("sensordata")
        self._qpos_adr = torch.as_tensor(info.qpos_adr)
        self._dof_adr = torch.as_tensor(info.dof_adr)
        self.floating = info.variant in ("floating", "cart", "cart_slide")

    def sensor(self, name: str) -> torch.Tensor:
        start, dim = self.info.sensor_adr[name]
        return self._sensordata[:, start : start + dim].float()

    @property
    def joint_pos(self) -> torch.Tensor:  # [N, n_act] rad
        return self._qpos[:, self._qpos_adr].float()

    @property
    def joint_vel(self) -> torch.Tensor:  # [N, n_act] rad/s
        return self._qvel[:, self._dof_adr].float()

    @property
    def root_pos_w(self) -> torch.Tensor:  # [N, 3] pelvis position, world
        return self._qpos[:, 0:3].float()

    @property
    def root_quat_w(self) -> torch.Tensor:  # [N, 4]
        return self._qpos[:, 3:7].float()

    @property
    def root_lin_vel_w(self) -> torch.Tensor:  # free-joint linear velocity is world-frame
        return self._qvel[:, 0:3].float()

    @property
    def base_ang_vel_b(self) -> torch.Tensor:  # IMU gyro, pelvis frame
        return self.sensor("imu_ang_vel")

    @property
    def projected_gravity_b(self) -> torch.Tensor:  # unit gravity direction in the IMU frame
        return -self.sensor("imu_gravity_z")

    @property
    def torso_pos_w(self) -> torch.Tensor:
        return self.sensor("torso_pos_w")

    @property
    def torso_quat_w(self) -> torch.Tensor:
        return self.sensor("torso_quat_w")

    def hand_pos_torso(self) -> torch.Tensor:  # [N, 2, 3] left, right
        return torch.stack(
            (self.sensor("left_hand_pos_torso"), self.sensor("right_hand_pos_torso")), dim=1
        )

    def hand_quat_torso(self) -> torch.Tensor:  # [N, 2, 4]
        return torch.stack(
            (self.sensor("left_hand_quat_torso"), self.sensor("right_hand_quat_torso")), dim=1
        )

    def hand_pos_w(self) -> torch.Tensor:  # [N, 2, 3]
        return torch.stack((self.sensor("left_hand_pos_w"), self.sensor("right_hand_pos_w")), 1)

    def hand_quat_w(self) -> torch.Tensor:  # [N, 2, 4]
        return torch.stack((self.sensor("left_hand_quat_w"), self.sensor("right_hand_quat_w")), 1)

    def hand_lin_vel_w(self) -> torch.Tensor:  # [N, 2, 3] palm sites' linear velocity, world
        return torch.stack((self.sensor("left_hand_linvel_w"), self.sensor("right_hand_linvel_w")), 1)

    @property
    def joint_acc(self) -> torch.Tensor:  # [N, n_act] rad/s^2
        return self.sim.field("qacc")[:, self._dof_adr].float()

    @property
    def joint_torque(self) -> torch.Tensor:  # [N, n_act] N m, the PD actuators' output
        return self.sim.field("actuator_force").float()

    @property
    def torso_ang_vel_w(self) -> torch.Tensor:  # [N, 3] the torso (and head) angular velocity
        return self.sensor("torso_angvel_w")

    def foot_lin_vel_w(self) -> torch.Tensor:  # [N, 2, 3] left, right
        return torch.stack((self.sensor("left_foot_linvel_w"), self.sensor("right_foot_linvel_w")), 1)

    def foot_pos_w(self) -> torch.Tensor:  # [N, 2, 3] foot-body origins (z = 0.035 m standing)
        return self.sim.field("xpos")[:, list(self.info.foot_bodies)].float()

    def foot_force_w(self) -> torch.Tensor:  # [N, 2, 3] contact force (applied wrenches removed)
        feet = list(self.info.foot_bodies)
        return (self.sim.field("cfrc_ext")[:, feet, 3:6] - self.sim.field("xfrc_applied")[:, feet, 0:3]).float()

    def contact_force_norm(self, body_ids: list[int] | None = None) -> torch.Tensor:
        """[N, nbody] norm of the contact force on each body [N].

        MuJoCo's ``cfrc_ext`` is the net external force on a body: contacts plus
        ``xfrc_applied`` (the randomisation pushes, a wrench on the torso). The force part of
        an applied wrench is the same vector in any frame, so subtracting ``xfrc_applied``
        leaves only what contacts (and equality constraints) exert: a push on a free hand is
        not a collision. mjbatch exposes no ncon; cfrc_ext is computed for the accelerometer.
        """
        cfrc = self.sim.field("cfrc_ext")
        xfrc = self.sim.field("xfrc_applied")
        rows = slice(1, None) if body_ids is None else body_ids
        f = cfrc[:, rows, 3:6] - xfrc[:, rows, 0:3]
        return f.norm(dim=-1).float()
