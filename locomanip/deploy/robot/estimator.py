"""What the policies read beyond the G1's LowState, estimated from it: forward kinematics of
the encoders on the vendored model.

* the palms' pose in the torso frame (policies that observe their hands): exact kinematics;
* the torso's orientation in the world: the pelvis IMU's quaternion carried through the waist;
* the torso's height above the floor (the delta chain): leg odometry on a flat floor, i.e.
  the lowest point of the soles (the feet's collision capsules) is on the floor, whichever foot
  and whichever part of it (heel, toe) that is. It is off by the contacts' penetration and by
  any floor that is not flat; on uneven ground, replace it with a real state estimator.

The world x, y of the torso are never needed: the delta chain works in the heading frame.
"""

from __future__ import annotations

import mujoco
import numpy as np

from locomanip.deploy.controller import RobotState
from locomanip.deploy.goals import quat_conj, quat_mul
from locomanip.robot import g1


class KinematicEstimator:
    """``KinematicEstimator(joint_names)(sample) -> RobotState`` (joints in ``joint_names``
    order, as the controller reads them)."""

    def __init__(self, joint_names: list[str]) -> None:
        from locomanip.robot.model import build_model

        self.model = model = build_model("floating")[0]
        self.data = data = mujoco.MjData(model)
        self.qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in joint_names])
        self.torso = model.body(g1.TORSO_BODY).id
        feet = {model.body(b).id for b in g1.FOOT_BODIES}
        # the soles: the feet's capsules (radius, half-length); their lowest point is on the floor
        self.soles = [g for g in range(model.ngeom) if model.geom_bodyid[g] in feet
                      and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]  # fmt: skip
        if not self.soles:
            raise ValueError(f"robot: no foot capsules on {g1.FOOT_BODIES} in the vendored model")
        self.hands = [model.site(s).id for s in g1.HAND_SITES]
        imu = model.site(g1.IMU_SITE)
        # the IMU site's orientation in the pelvis (identity in the vendored model)
        self.imu_in_pelvis = np.asarray(imu.quat, dtype=np.float64) if hasattr(imu, "quat") else np.array([1.0, 0, 0, 0])
        mujoco.mj_resetDataKeyframe(model, data, 0)
        mujoco.mj_kinematics(model, data)
        # standing at the default pose the soles' lowest point is this far above z = 0 (the
        # floor's surface; nearly 0: the model is placed with its feet on the floor)
        self.sole_height_m = self._lowest_sole_z()

    def _lowest_sole_z(self) -> float:
        d, m = self.data, self.model
        low = np.inf
        for g in self.soles:
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
            r, half = m.geom_size[g][0], m.geom_size[g][1]
            low = min(low, d.geom_xpos[g][2] - abs(axis[2]) * half - r)
        return float(low)

    def __call__(self, sample) -> RobotState:
        m, d = self.model, self.data
        pelvis_quat = quat_mul(np.asarray(sample.imu_quat_wxyz, np.float64), quat_conj(self.imu_in_pelvis))
        d.qpos[:3] = 0.0
        d.qpos[3:7] = pelvis_quat / np.linalg.norm(pelvis_quat)
        d.qpos[self.qadr] = sample.q
        mujoco.mj_kinematics(m, d)
        pelvis_z = self.sole_height_m - self._lowest_sole_z()  # the pelvis above the floor
        torso_p = d.xpos[self.torso].copy()
        torso_q = d.xquat[self.torso].copy()
        r_t = d.xmat[self.torso].reshape(3, 3)
        hand_pos = np.stack([r_t.T @ (d.site_xpos[s] - torso_p) for s in self.hands])
        hand_quat = []
        for s in self.hands:
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, d.site_xmat[s])
            hand_quat.append(quat_mul(quat_conj(torso_q), q))
        f32 = np.float32
        torso_pos_w = torso_p + np.array([0.0, 0.0, pelvis_z])
        return RobotState(joint_pos=np.asarray(sample.q, f32), joint_vel=np.asarray(sample.dq, f32),
                          imu_quat_wxyz=np.asarray(sample.imu_quat_wxyz, f32), imu_gyro=np.asarray(sample.imu_gyro, f32),
                          hand_pos_torso=hand_pos.astype(f32), hand_quat_torso=np.stack(hand_quat).astype(f32),
                          torso_pos_w=torso_pos_w.astype(f32), torso_quat_w=torso_q.astype(f32))  # fmt: skip
