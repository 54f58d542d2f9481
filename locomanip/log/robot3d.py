"""The G1 (and the cart) in 3D in a Rerun recording: the vendored model's visual meshes, logged
once, and every body's world pose per frame; hand goals as coordinate frames and forces as
arrows beside them.

Entity tree: ``world/robot/<body>`` (a transform per frame) with ``.../<geom>`` meshes under it
(static), ``world/goals/<left|right>`` (a transform per frame, drawn as axes) and
``world/forces/<name>`` (arrows). The simulation models drop the meshes (``robot/model.py``), so
they come from ``g1.xml`` itself, matched to the simulation's bodies by name; the simulation's
own visual primitives (the cart's deck and bar) come from the simulation model.
"""

from __future__ import annotations

import mujoco
import numpy as np

from locomanip.robot import g1

ROOT = "world/robot"


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    q = np.asarray(q_wxyz, dtype=np.float32)
    return q[..., [1, 2, 3, 0]]


def _rot(q_wxyz) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q_wxyz, dtype=np.float64))
    return m.reshape(3, 3)


class RobotScene:
    """``RobotScene(sim_model)``: ``log_static(rec)`` once, then ``log_trajectory`` with the
    simulation's ``data.xpos`` / ``data.xquat`` (all bodies) of every frame."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        visual = mujoco.MjModel.from_xml_path(str(g1.G1_XML))
        names = {model.body(b).name for b in range(model.nbody)}
        self.meshes = []  # (body name, geom index, vertices in the body frame, faces, rgba)
        for g in range(visual.ngeom):
            if visual.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            body = visual.body(visual.geom_bodyid[g]).name
            if body not in names:
                continue
            mid = visual.geom_dataid[g]
            v0, nv = visual.mesh_vertadr[mid], visual.mesh_vertnum[mid]
            f0, nf = visual.mesh_faceadr[mid], visual.mesh_facenum[mid]
            verts = visual.mesh_vert[v0 : v0 + nv] @ _rot(visual.geom_quat[g]).T + visual.geom_pos[g]
            rgba = visual.geom_rgba[g] if visual.geom_matid[g] < 0 else visual.mat_rgba[visual.geom_matid[g]]
            self.meshes.append((body, g, verts.astype(np.float32), visual.mesh_face[f0 : f0 + nf].astype(np.uint32),
                                (np.clip(rgba, 0, 1) * 255).astype(np.uint8)))  # fmt: skip
        # the simulation's own visual boxes (the cart), not the robot's collision capsules
        self.boxes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
                      and model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0]  # fmt: skip
        self.bodies = sorted({b for b, *_ in self.meshes} | {model.body(model.geom_bodyid[g]).name for g in self.boxes})
        self.body_ids = np.array([model.body(b).id for b in self.bodies])

    def log_static(self, rec) -> None:
        import rerun as rr

        for body, g, verts, faces, rgba in self.meshes:
            rec.log(f"{ROOT}/{body}/mesh_{g}", rr.Mesh3D(vertex_positions=verts, triangle_indices=faces,
                                                           albedo_factor=rgba), static=True)  # fmt: skip
        m = self.model
        for g in self.boxes:
            body = m.body(m.geom_bodyid[g]).name
            rec.log(f"{ROOT}/{body}/box_{g}", rr.Boxes3D(half_sizes=[m.geom_size[g]], centers=[m.geom_pos[g]],
                                                          quaternions=[_xyzw(m.geom_quat[g])],
                                                          colors=[(np.clip(m.geom_rgba[g], 0, 1) * 255).astype(np.uint8)],
                                                          fill_mode="solid"), static=True)  # fmt: skip

    def log_trajectory(self, rec, steps, times_s, xpos: np.ndarray, xquat: np.ndarray) -> None:
        """Every frame at once (one column per body): ``xpos`` [T, nbody, 3], ``xquat``
        [T, nbody, 4] (w, x, y, z) of the simulation model, at ``steps`` / ``times_s``."""
        import rerun as rr

        xpos, xquat = np.asarray(xpos, np.float32), np.asarray(xquat, np.float32)
        index = _index(steps, times_s)
        for name, b in zip(self.bodies, self.body_ids):
            rec.send_columns(f"{ROOT}/{name}", indexes=index,
                             columns=rr.Transform3D.columns(translation=xpos[:, b], quaternion=_xyzw(xquat[:, b])))  # fmt: skip


def _index(steps, times_s):
    import rerun as rr

    return [rr.TimeColumn("step", sequence=np.asarray(steps, np.int64)),
            rr.TimeColumn("sim_time", duration=np.asarray(times_s, np.float64))]  # fmt: skip


def log_goals(rec, steps, times_s, pos_w: np.ndarray, quat_w: np.ndarray, axis_length: float = 0.08) -> None:
    """The hands' goals as coordinate frames: ``pos_w`` [T, 2, 3], ``quat_w`` [T, 2, 4] (left, right)."""
    import rerun as rr

    index = _index(steps, times_s)
    for k, side in enumerate(("left", "right")):
        path = f"world/goals/{side}"
        rec.log(path, rr.TransformAxes3D(axis_length), static=True)
        rec.send_columns(path, indexes=index, columns=rr.Transform3D.columns(
            translation=np.asarray(pos_w, np.float32)[:, k], quaternion=_xyzw(np.asarray(quat_w)[:, k])))  # fmt: skip


def log_forces(rec, name: str, steps, times_s, origins_w: np.ndarray, forces_w: np.ndarray, newtons_per_m: float = 100.0,
               color=(255, 120, 0)) -> None:  # fmt: skip
    """A force per frame as an arrow from ``origins_w`` [T, 3], 1 m per ``newtons_per_m`` N."""
    import rerun as rr

    path = f"world/forces/{name}"
    rec.log(path, rr.Arrows3D.from_fields(colors=[color]), static=True)
    vec = np.asarray(forces_w, np.float32) / np.float32(newtons_per_m)
    rec.send_columns(path, indexes=_index(steps, times_s),
                     columns=rr.Arrows3D.columns(origins=np.asarray(origins_w, np.float32), vectors=vec))  # fmt: skip


def log_run(trace, variant: str, arr: dict, stride: int = 2) -> None:
    """A rollout's arrays (``xpos``, ``xquat`` [T, nbody, .], ``goal_pos_w`` / ``goal_quat_w``
    [T, 2, .], ``hands_w`` and ``force_cmd_w`` [T, 3], optionally ``grip_force_w``) into a
    ``RerunTrace``, every ``stride``-th step, on model ``variant`` (``robot/model.py``)."""
    from locomanip.robot.model import build_model

    if "xpos" not in arr or not len(arr["xpos"]):
        return
    k = np.arange(0, len(arr["xpos"]), stride)
    steps, times = k, np.asarray(arr["t"])[k]
    scene = RobotScene(build_model(variant)[0])
    scene.log_static(trace.rec)
    scene.log_trajectory(trace.rec, steps, times, arr["xpos"][k], arr["xquat"][k])
    if "goal_pos_w" in arr and len(arr["goal_pos_w"]) == len(arr["xpos"]):
        log_goals(trace.rec, steps, times, arr["goal_pos_w"][k], arr["goal_quat_w"][k])
    log_forces(trace.rec, "commanded", steps, times, arr["hands_w"][k], arr["force_cmd_w"][k])
    if "grip_force_w" in arr and len(arr["grip_force_w"]) == len(arr["xpos"]):  # the cart's force at the palms
        log_forces(trace.rec, "measured", steps, times, arr["hands_w"][k], arr["grip_force_w"][k], color=(0, 160, 255))


def _quat_mul(a, b) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, np.float64), np.asarray(b, np.float64))
    return out


def record_frame(tr: dict, xpos, xquat, torso_pos_w, torso_quat_w, hands_w, goal_torso=None,
                 force_cmd_n: float = 0.0) -> None:  # fmt: skip
    """Append one frame to ``tr`` in ``log_run``'s layout: every body's pose (``xpos`` /
    ``xquat`` of all bodies), the hand goals in the world (``goal_torso``: torso-frame positions
    [2, 3] and quaternions [2, 4]; the torso's pose applied) and the commanded force f* along the
    heading, at the hands (``hands_w`` [2, 3])."""
    tr.setdefault("xpos", []).append(np.asarray(xpos, np.float32).copy())
    tr.setdefault("xquat", []).append(np.asarray(xquat, np.float32).copy())
    p_t, q_t = np.asarray(torso_pos_w, np.float64), np.asarray(torso_quat_w, np.float64)
    r_t = _rot(q_t)
    if goal_torso is not None:
        pos, quat = (np.asarray(x, np.float64) for x in goal_torso)
        tr.setdefault("goal_pos_w", []).append(p_t + pos @ r_t.T)
        tr.setdefault("goal_quat_w", []).append(np.stack([_quat_mul(q_t, q) for q in quat]))
    heading = r_t[:, 0] * np.array([1.0, 1.0, 0.0])
    heading /= max(float(np.linalg.norm(heading)), 1e-9)
    tr.setdefault("hands_w", []).append(np.asarray(hands_w, np.float64).mean(0))
    tr.setdefault("force_cmd_w", []).append(float(force_cmd_n) * heading)


def record_env(tr: dict, base, goal_torso=None, force_cmd_n: float = 0.0, env: int = 0) -> None:
    """``record_frame`` of env ``env`` of a batched env (``base.sim.field``, ``base.state``)."""
    s = base.state
    record_frame(tr, base.sim.field("xpos")[env], base.sim.field("xquat")[env], s.torso_pos_w[env], s.torso_quat_w[env],
                 s.hand_pos_w()[env], goal_torso, force_cmd_n)  # fmt: skip
