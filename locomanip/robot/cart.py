"""The cart of the paper's pushing and pulling experiments (Sec. IV-C), added to the floating
G1 model as the ``cart`` variant.

Choices, each stated because the paper does not give them:
- Mass: 112.8 kg in total (cart and load), on one rigid body.
- Rolling: the cart moves on the floor plane through two slide joints (x, y) and a yaw hinge;
  wheels are not simulated. Rolling resistance is a Coulomb force C_rr m g with C_rr = 0.02
  (loaded polyurethane casters on a hard floor; 22.1 N here) as ``frictionloss`` on both
  slides, plus a little viscous damping for the bearings.
- Handle bar: a 0.5 m bar across the cart's rear edge at 0.9 m above the floor.
- Hold, two grips (``GRIPS``), each a weld of each palm made at the grasp (the palms' pose at
  that instant); before it the welds are inactive. A weld cannot slip or let go, and the cart's
  geoms do not collide with the robot.
  - ``weld`` (the variant ``cart``): the palms are welded to the cart body, which cannot move
    vertically, so the grip can carry the robot's weight: a modelling shortcut that helps
    (while driving, the welds carried a mean +36 N of the robot's 327 N upward).
  - ``slide`` (the variant ``cart_slide``): the palms are welded to a handle that slides freely
    along the cart's vertical axis (no friction, no limit, its weight compensated). It models a
    handle whose height the robot sets: it transmits the horizontal push and pull and the
    torques, and no vertical force beyond the handle's 0.5 kg inertia.
- ``grip_wrench``: the grip's force and torque on the robot, from MuJoCo's ``cfrc_ext`` of the
  palm bodies, which includes the weld constraints' forces (the palms touch nothing else).
"""

from __future__ import annotations

import mujoco
import numpy as np

MASS_KG = 112.8
BAR_HEIGHT_M = 0.9
BAR_LENGTH_M = 0.5
ROLLING_RESISTANCE = 0.02  # C_rr
GRAVITY = 9.81
RESISTANCE_N = ROLLING_RESISTANCE * MASS_KG * GRAVITY
BEARING_DAMPING = 2.0  # N s / m
DEPTH_M, WIDTH_M = 0.8, 0.6  # platform
START_X_M = 0.55  # the bar's distance ahead of the pelvis at the start
WELDS = ("left_hand_grip", "right_hand_grip")
JOINTS = ("cart_x", "cart_y", "cart_yaw")
GRIPS = {"weld": "cart", "slide": "cart_slide"}  # grip -> model variant
HANDLE_MASS_KG = 0.5


def add_cart(spec: mujoco.MjSpec, palm_bodies: tuple[str, str], grip: str = "weld") -> None:
    cart = spec.worldbody.add_body(name="cart", pos=[START_X_M + DEPTH_M / 2, 0.0, 0.0])
    for name, jtype, axis in (("cart_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
                              ("cart_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                              ("cart_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):  # fmt: skip
        j = cart.add_joint(name=name, type=jtype, axis=axis)
        if jtype == mujoco.mjtJoint.mjJNT_SLIDE:
            j.frictionloss = RESISTANCE_N
            j.damping = [BEARING_DAMPING, 0.0, 0.0]  # (linear, MuJoCo 3.14 has polynomial terms)
    # platform (the load's mass, low), posts and the bar; none collides
    platform = cart.add_geom(name="cart_platform", type=mujoco.mjtGeom.mjGEOM_BOX,
                             size=[DEPTH_M / 2, WIDTH_M / 2, 0.05], pos=[0, 0, 0.3], mass=MASS_KG - 2.0)  # fmt: skip
    bar = cart.add_geom(name="cart_bar", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.015, BAR_LENGTH_M / 2, 0],
                        pos=[-DEPTH_M / 2, 0, BAR_HEIGHT_M], euler=[np.pi / 2, 0, 0], mass=2.0)  # fmt: skip
    for g in (platform, bar):
        g.contype = 0
        g.conaffinity = 0
    if grip not in GRIPS:
        raise ValueError(f"cart grip={grip!r}; allowed: {list(GRIPS)}")
    target = "cart"
    if grip == "slide":  # a handle on a frictionless vertical slide at the bar, its weight compensated
        handle = cart.add_body(name="cart_handle", pos=[-DEPTH_M / 2, 0, BAR_HEIGHT_M], gravcomp=1.0)
        handle.add_joint(name="cart_handle_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
        hg = handle.add_geom(name="cart_handle", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.02, BAR_LENGTH_M / 2, 0],
                             euler=[np.pi / 2, 0, 0], mass=HANDLE_MASS_KG)  # fmt: skip
        hg.contype = hg.conaffinity = 0
        target = "cart_handle"
    for name, palm in zip(WELDS, palm_bodies):
        eq = spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                               name1=palm, name2=target)  # fmt: skip
        eq.active = False
        eq.solref = [0.02, 1.0]


def bar_pos_w(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    gid = model.geom("cart_bar").id
    return data.geom_xpos[gid].copy()


def grasp(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Place the cart so its bar passes through the palms' midpoint, then weld each palm to the
    cart at its current relative pose."""
    from locomanip.robot import g1

    palms = [model.site(s).id for s in g1.HAND_SITES]
    mid = data.site_xpos[palms].mean(axis=0)
    jx, jy = model.joint("cart_x").qposadr[0], model.joint("cart_y").qposadr[0]
    body = model.body("cart").id
    # the bar sits at cart-local (-DEPTH/2, 0, BAR_HEIGHT): move the cart in x, y so it is at mid
    data.qpos[jx] += mid[0] - bar_pos_w(model, data)[0]
    data.qpos[jy] += mid[1] - bar_pos_w(model, data)[1]
    if _has_handle(model):  # the handle slides to the palms' height
        data.qpos[model.joint("cart_handle_z").qposadr[0]] = mid[2] - BAR_HEIGHT_M
    mujoco.mj_kinematics(model, data)
    for name, site in zip(WELDS, palms):
        eq = model.equality(name).id
        b1, body = model.eq_obj1id[eq], model.eq_obj2id[eq]
        # relpose: body2 (cart or handle) frame expressed in body1 (palm body) frame, as MuJoCo's weld data
        rel_p, rel_q = _relpose(data.xpos[b1], data.xquat[b1], data.xpos[body], data.xquat[body])
        model.eq_data[eq, 0:3] = 0.0  # anchor at body2's origin
        model.eq_data[eq, 3:6] = rel_p
        model.eq_data[eq, 6:10] = rel_q
        model.eq_data[eq, 10] = 1.0  # torquescale
        data.eq_active[eq] = 1


def _has_handle(model: mujoco.MjModel) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "cart_handle_z") >= 0


def grip_wrench(model: mujoco.MjModel, cfrc_ext: np.ndarray, subtree_com: np.ndarray, site_xpos: np.ndarray):
    """(force [3] N, world frame; torque [3] N m about the palms' midpoint) that the grip
    exerts on the robot, summed over both palms. ``cfrc_ext`` [nbody, 6] (torque, force about
    the robot's subtree centre of mass ``subtree_com`` [nbody, 3]) after mj_rnePostConstraint;
    ``site_xpos`` [nsite, 3]."""
    from locomanip.robot import g1

    bodies = [int(model.site(s).bodyid[0]) for s in g1.HAND_SITES]
    sites = [model.site(s).id for s in g1.HAND_SITES]
    root = int(model.body_rootid[bodies[0]])
    c, p = np.asarray(subtree_com[root]), np.asarray(site_xpos[sites]).mean(0)
    f = sum(np.asarray(cfrc_ext[b][3:]) for b in bodies)
    tau_c = sum(np.asarray(cfrc_ext[b][:3]) for b in bodies)
    return f, tau_c + np.cross(c - p, f)


def _relpose(p1, q1, p2, q2):
    q1inv = np.zeros(4)
    mujoco.mju_negQuat(q1inv, q1)
    rel_p, rel_q = np.zeros(3), np.zeros(4)
    mujoco.mju_rotVecQuat(rel_p, p2 - p1, q1inv)
    mujoco.mju_mulQuat(rel_q, q1inv, q2)
    return rel_p, rel_q


def grasp_env(env, i: int = 0) -> None:
    """``grasp`` on env ``i`` of a ``G1Env`` through its backend's fields (the simulation's
    own model and data live in the backend)."""
    from locomanip.robot import g1

    m, sim = env.model, env.sim
    sites = [m.site(s).id for s in g1.HAND_SITES]
    for name in ("site_xpos", "geom_xpos", "eq_active"):  # bound before the forward fills them
        sim.field(name)
    sim.forward([i])
    mid = np.asarray(sim.field("site_xpos")[i, sites].double().cpu().mean(0))
    bar = np.asarray(sim.field("geom_xpos")[i, m.geom("cart_bar").id].double().cpu())
    qpos = sim.field("qpos")
    qpos[i, m.joint("cart_x").qposadr[0]] += float(mid[0] - bar[0])
    qpos[i, m.joint("cart_y").qposadr[0]] += float(mid[1] - bar[1])
    if _has_handle(m):  # the handle slides to the palms' height
        qpos[i, m.joint("cart_handle_z").qposadr[0]] = float(mid[2] - BAR_HEIGHT_M)
    sim.forward([i])
    xpos, xquat = sim.field("xpos")[i].double().cpu().numpy(), sim.field("xquat")[i].double().cpu().numpy()
    eq_data, eq_active = sim.model_field("eq_data"), sim.field("eq_active")
    for name in WELDS:
        eq = m.equality(name).id
        b1, body = m.eq_obj1id[eq], m.eq_obj2id[eq]
        rel_p, rel_q = _relpose(xpos[b1], xquat[b1], xpos[body], xquat[body])
        row = eq_data[i, eq].clone()
        row[0:3] = 0.0
        row[3:6] = torch_like(rel_p, row)
        row[6:10] = torch_like(rel_q, row)
        row[10] = 1.0
        eq_data[i, eq] = row
        eq_active[i, eq] = 1
    sim.forward([i])


SEED_SCALE = (0.9, 1.1)  # a benchmark seed's draw of the cart's mass and rolling resistance


def draw(seed: int) -> tuple[float, float]:
    """(mass [kg], rolling resistance [N]) of the cart for ``seed``: the nominal MASS_KG and
    RESISTANCE_N for seed 0, else each x U(0.9, 1.1) (independently; the resistance also
    scales with the drawn mass, C_rr m g)."""
    if seed == 0:
        return MASS_KG, RESISTANCE_N
    rng = np.random.default_rng([seed, 0xCA27])
    m_scale, c_scale = rng.uniform(*SEED_SCALE, size=2)
    mass = MASS_KG * float(m_scale)
    return mass, ROLLING_RESISTANCE * float(c_scale) * mass * GRAVITY


def set_cart_env(sim, model: mujoco.MjModel, mass_kg: float, resistance_n: float) -> None:
    """Give every env of a batched simulation (``G1Env.sim``) the cart's ``mass_kg`` (its
    inertia scaled with it) and ``resistance_n`` on both slides; the nominal values leave the
    model untouched."""
    if mass_kg == MASS_KG and resistance_n == RESISTANCE_N:
        return
    body = model.body("cart").id
    scale = mass_kg / float(model.body_mass[body])
    mass, inertia = sim.model_field("body_mass"), sim.model_field("body_inertia")
    mass[:, body] = torch_like(np.full(mass.shape[0], float(model.body_mass[body]) * scale), mass)
    inertia[:, body] = torch_like(np.tile(model.body_inertia[body] * scale, (inertia.shape[0], 1)), inertia)
    loss = sim.model_field("dof_frictionloss")
    for j in ("cart_x", "cart_y"):
        loss[:, model.joint(j).dofadr[0]] = resistance_n
    sim.set_const()


def torch_like(x, ref):
    import torch

    return torch.as_tensor(x, dtype=ref.dtype, device=ref.device)
