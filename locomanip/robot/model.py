"""Build the MuJoCo model of the G1 from the vendored MJCF with MjSpec.

Everything locomanip adds to the vendored file happens here: the floor, joint-space PD
actuators, armature, effort limits, sensors, and the fixed-torso variant of the upper stage.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from locomanip.robot import g1

VARIANTS = ("floating", "fixed_torso", "cart", "cart_slide")  # cart*: floating + robot/cart.py (weld / sliding grip)
FLOATING = ("floating", "cart", "cart_slide")


@dataclass(frozen=True)
class ModelInfo:
    """Indices into the compiled model that the simulator and envs need."""

    variant: str
    actuated_joints: tuple[str, ...]  # joints with a PD actuator, in ctrl order
    qpos_adr: np.ndarray  # [n_act] qpos address of each actuated joint
    dof_adr: np.ndarray  # [n_act] qvel address of each actuated joint
    default_joint_pos: np.ndarray  # [n_act] rad
    joint_range: np.ndarray  # [n_act, 2] rad
    base_qpos0: np.ndarray  # [7] free-joint qpos at reset (empty for fixed torso)
    torso_body: int
    pelvis_body: int
    hand_sites: tuple[int, int]
    hand_bodies: tuple[int, int]
    foot_bodies: tuple[int, int]
    sensor_adr: dict[str, tuple[int, int]]  # name -> (start, dim) into sensordata


def _rotate_body_by_joint(body: mujoco.MjsBody, axis: np.ndarray, angle: float) -> None:
    """Bake a hinge angle into the body's frame, as if the removed joint sat at that angle."""
    q_joint = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q_joint, axis, angle)
    q_body = np.asarray(body.quat, dtype=np.float64)
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q_body, q_joint)
    body.quat = out


def _standing_height(spec_model: mujoco.MjModel) -> float:
    """Pelvis height that puts the lowest foot geom exactly on the floor at the default pose."""
    data = mujoco.MjData(spec_model)
    for name, q in zip(g1.JOINT_NAMES, g1.DEFAULT_JOINT_POS):
        data.qpos[spec_model.joint(name).qposadr[0]] = q
    data.qpos[2] = 0.0
    data.qpos[3] = 1.0
    mujoco.mj_kinematics(spec_model, data)
    lowest = np.inf
    for gid in range(spec_model.ngeom):
        name = mujoco.mj_id2name(spec_model, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
        if "foot" in name and name.endswith("_collision"):
            # foot capsules are horizontal: their bottom is the centre minus the radius
            lowest = min(lowest, data.geom_xpos[gid, 2] - spec_model.geom_size[gid, 0])
    return float(-lowest)


def _add_sensors(spec: mujoco.MjSpec, floating: bool) -> None:
    # XBODY is a body's own frame; plain BODY would be its inertial (CoM) frame
    obj_site, obj_body = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_XBODY
    S = mujoco.mjtSensor

    def add(name, stype, objtype, objname, reftype=None, refname=None):
        kw = dict(name=name, type=stype, objtype=objtype, objname=objname)
        if reftype is not None:
            kw.update(reftype=reftype, refname=refname)
        spec.add_sensor(**kw)

    add("torso_pos_w", S.mjSENS_FRAMEPOS, obj_body, g1.TORSO_BODY)
    add("torso_quat_w", S.mjSENS_FRAMEQUAT, obj_body, g1.TORSO_BODY)
    add("torso_linvel_w", S.mjSENS_FRAMELINVEL, obj_body, g1.TORSO_BODY)
    add("torso_angvel_w", S.mjSENS_FRAMEANGVEL, obj_body, g1.TORSO_BODY)
    for side, site in zip(("left", "right"), g1.HAND_SITES):
        add(f"{side}_hand_pos_w", S.mjSENS_FRAMEPOS, obj_site, site)
        add(f"{side}_hand_quat_w", S.mjSENS_FRAMEQUAT, obj_site, site)
        add(f"{side}_hand_pos_torso", S.mjSENS_FRAMEPOS, obj_site, site, obj_body, g1.TORSO_BODY)
        add(f"{side}_hand_quat_torso", S.mjSENS_FRAMEQUAT, obj_site, site, obj_body, g1.TORSO_BODY)
        add(f"{side}_hand_linvel_w", S.mjSENS_FRAMELINVEL, obj_site, site)
    if floating:
        # IMU angular velocity and gravity direction, in the IMU (pelvis) frame
        add("imu_gravity_z", S.mjSENS_FRAMEZAXIS, mujoco.mjtObj.mjOBJ_BODY, "world", obj_site, g1.IMU_SITE)
        # feet velocities for the slide penalty (appended: earlier sensor addresses unchanged)
        for side, body in zip(("left", "right"), g1.FOOT_BODIES):
            add(f"{side}_foot_linvel_w", S.mjSENS_FRAMELINVEL, obj_body, body)
        # foot contact forces are read from cfrc_ext of the foot bodies (world-frame net
        # external force; the model's accelerometer already makes MuJoCo compute it)
        # the IMU's orientation as the robot reports it (appended): sensors are evaluated at
        # the start of mj_step, so a deploy controller reads gyro, gravity and this
        # quaternion from the same instant, as on the robot
        add("imu_quat_w", S.mjSENS_FRAMEQUAT, obj_site, g1.IMU_SITE)


def make_spec(variant: str = "floating") -> mujoco.MjSpec:
    """The G1 MjSpec of a variant, before compilation (see ``build_model``)."""
    if variant not in VARIANTS:
        raise ValueError(f"model variant {variant!r} unknown; allowed: {VARIANTS}")
    floating = variant in FLOATING
    spec = mujoco.MjSpec.from_file(str(g1.G1_XML))
    spec.option.timestep = g1.PHYSICS_DT_S
    # implicitfast integrates the PD damping implicitly: stable at 5 ms with the gains above.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # Newton converges in 2-3 iterations on these contacts; the caps only bind on violent
    # events. Measured: 10/20 costs ~15% more physics time under random actions than 6/12
    # with the same standing and falling behaviour (pelvis height within 3 mm).
    spec.option.iterations = 6
    spec.option.ls_iterations = 12
    # visual meshes are never collided with; dropping them keeps compile fast and lets
    # FK libraries load the same file without resolving mesh paths
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    # foot capsules get the soft-contact condim 3; other collision geoms only need contact
    # detection (self-collision penalty) and use frictionless condim 1, as mjlab does
    for geom in spec.geoms:
        if geom.name.endswith("_collision"):
            is_foot = "foot" in geom.name
            geom.condim = 3 if is_foot else 1
            geom.priority = 1 if is_foot else 0
            if is_foot:
                geom.friction = [0.8, 0.005, 0.0001]

    actuated = g1.JOINT_NAMES if floating else g1.UPPER_JOINTS
    pelvis = spec.body(g1.PELVIS_BODY)
    if floating:
        floor = spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
            friction=[0.8, 0.005, 0.0001], condim=3,
        )  # fmt: skip
        floor.contype = 1
        floor.conaffinity = 1
    else:
        spec.delete(pelvis.first_joint())  # the free joint: pelvis welded to the world
        pelvis.pos = [0.0, 0.0, 1.0]
        for name in g1.LOWER_JOINTS:
            joint = spec.joint(name)
            body = joint.parent
            _rotate_body_by_joint(
                body, np.asarray(joint.axis, dtype=np.float64),
                float(g1.DEFAULT_JOINT_POS[g1.JOINT_NAMES.index(name)]),
            )  # fmt: skip
            spec.delete(joint)

    for name in actuated:
        i = g1.JOINT_NAMES.index(name)
        joint = spec.joint(name)
        joint.armature = g1.ARMATURE[i]
        kp, kd, tau_max = g1.KP[i], g1.KD[i], g1.EFFORT_LIMIT[i]
        # general actuator: force = kp * ctrl - kp * q - kd * qdot, i.e. the paper's
        # tau = Kp (q_des - q) - Kd qdot with ctrl = q_des, clipped to the effort limit
        act = spec.add_actuator(name=name.replace("_joint", ""), target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[0] = kp
        act.biasprm[:3] = [0.0, -kp, -kd]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-tau_max, tau_max]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    _add_sensors(spec, floating)
    if variant in ("cart", "cart_slide"):
        from locomanip.robot import cart

        palms = tuple(spec.site(s).parent.name for s in g1.HAND_SITES)
        cart.add_cart(spec, palms, grip="slide" if variant == "cart_slide" else "weld")
    return spec


def model_xml(variant: str = "floating") -> str:
    """MJCF text of a variant (mesh-free), e.g. for FK libraries such as pytorch-kinematics."""
    return make_spec(variant).to_xml()


@functools.cache
def build_model(variant: str = "floating") -> tuple[mujoco.MjModel, ModelInfo]:
    """Compile the G1 model. ``floating``: free base, all 29 joints under PD, on a floor.
    ``fixed_torso``: the upper stage's robot — pelvis welded in the air, legs and waist baked
    rigid at the default pose, only the 14 arm joints actuated.
    """
    spec = make_spec(variant)
    floating = variant in FLOATING
    actuated = g1.JOINT_NAMES if floating else g1.UPPER_JOINTS
    model = spec.compile()
    if floating:
        # place the robot with its feet on the floor at the default pose
        base_qpos0 = np.array([0.0, 0.0, _standing_height(model), 1.0, 0.0, 0.0, 0.0])
    else:
        base_qpos0 = np.zeros(0)
    # Keyframe 0 is the default pose that resets land on. (qpos0 itself must stay zero: MuJoCo
    # measures hinge angles from qpos0, so changing it would bend the kinematic tree.)
    key_qpos = model.qpos0.copy()
    key_qpos[: base_qpos0.size] = base_qpos0
    for name in actuated:
        key_qpos[model.joint(name).qposadr[0]] = g1.DEFAULT_JOINT_POS[g1.JOINT_NAMES.index(name)]
    key_ctrl = np.array([g1.DEFAULT_JOINT_POS[g1.JOINT_NAMES.index(n)] for n in actuated])
    spec.add_key(name="default", qpos=key_qpos, ctrl=key_ctrl)
    model = spec.compile()

    jids = [model.joint(n).id for n in actuated]
    sensor_adr = {
        model.sensor(i).name: (int(model.sensor_adr[i]), int(model.sensor_dim[i]))
        for i in range(model.nsensor)
    }
    idx = [g1.JOINT_NAMES.index(n) for n in actuated]
    info = ModelInfo(
        variant=variant,
        actuated_joints=tuple(actuated),
        qpos_adr=np.array([model.jnt_qposadr[j] for j in jids]),
        dof_adr=np.array([model.jnt_dofadr[j] for j in jids]),
        default_joint_pos=g1.DEFAULT_JOINT_POS[idx].copy(),
        joint_range=model.jnt_range[jids].copy(),
        base_qpos0=base_qpos0,
        torso_body=model.body(g1.TORSO_BODY).id,
        pelvis_body=model.body(g1.PELVIS_BODY).id,
        hand_sites=tuple(model.site(s).id for s in g1.HAND_SITES),
        hand_bodies=tuple(model.body(b).id for b in g1.HAND_BODIES),
        foot_bodies=tuple(model.body(b).id for b in g1.FOOT_BODIES),
        sensor_adr=sensor_adr,
    )
    return model, info
