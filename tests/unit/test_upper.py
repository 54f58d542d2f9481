import math

import mujoco
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from locomanip import make_env
from locomanip.config.schema import ScheduleStage, WorkspaceConfig
from locomanip.factory import compose
from locomanip.mdp.goals import GoalSampler, GoalSamplingError, mirror_pose
from locomanip.mdp.math import quat_error_angle
from locomanip.mdp.rewards import hand_orientation_exp, hand_position_exp, heuristic_joint, heuristic_pose
from locomanip.mdp.schedule import PlateauSchedule
from locomanip.robot import g1
from locomanip.robot.model import build_model


@pytest.fixture(scope="module")
def sampler():
    return GoalSampler(WorkspaceConfig())


@pytest.fixture(scope="module")
def goals(sampler):
    return sampler.sample(256, torch.Generator().manual_seed(0))


def _mujoco_palm_poses(q_arms: np.ndarray):
    """Palm poses in the torso frame from MuJoCo's own kinematics of the fixed-torso model."""
    model, info = build_model("fixed_torso")
    data = mujoco.MjData(model)
    out_pos, out_quat, frames = [], [], []
    torso = model.body(g1.TORSO_BODY).id
    for q in q_arms:
        data.qpos[info.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        r_t = data.xmat[torso].reshape(3, 3)
        pos, quat = [], []
        for site in g1.HAND_SITES:
            s = model.site(site).id
            pos.append(r_t.T @ (data.site_xpos[s] - data.xpos[torso]))
            q_rel = np.zeros(4)
            mujoco.mju_mat2Quat(q_rel, (r_t.T @ data.site_xmat[s].reshape(3, 3)).ravel())
            quat.append(q_rel)
        elbow = model.body("left_elbow_link").id
        wrist = model.body("left_wrist_roll_link").id
        frames.append((r_t.T @ (data.xpos[wrist] - data.xpos[elbow]),
                       r_t.T @ data.site_xmat[model.site(g1.HAND_SITES[0]).id].reshape(3, 3)[:, 0]))
        out_pos.append(pos)
        out_quat.append(quat)
    return np.array(out_pos), np.array(out_quat), frames


def test_sampler_goals_equal_mujoco_forward_kinematics(goals):
    pos, quat, _ = _mujoco_palm_poses(goals.joint_pos.double().numpy())
    assert np.abs(pos - goals.pos_torso.numpy()).max() < 1e-5
    ang = quat_error_angle(torch.as_tensor(quat), goals.quat_torso.double())
    assert ang.max() < 1e-5


def test_every_accepted_goal_passes_both_filters(goals):
    ws = WorkspaceConfig()
    pos, _, frames = _mujoco_palm_poses(goals.joint_pos.double().numpy())
    left = pos[:, 0]
    lo, hi = np.array([ws.x[0], ws.y[0], ws.z[0]]), np.array([ws.x[1], ws.y[1], ws.z[1]])
    assert ((left >= lo - 1e-9) & (left <= hi + 1e-9)).all()
    for forearm, hand_dir in frames:
        cos = forearm @ hand_dir / (np.linalg.norm(forearm) * np.linalg.norm(hand_dir))
        assert math.acos(np.clip(cos, -1, 1)) < math.pi / 2
        assert hand_dir[0] >= -1e-9  # aperture pi: within 90 deg of the torso's forward axis
    # the joint samples respect the left arm's limits
    _, info = build_model("fixed_torso")
    q = goals.joint_pos.numpy()
    assert (q[:, :7] >= info.joint_range[:7, 0] - 1e-6).all() and (q[:, :7] <= info.joint_range[:7, 1] + 1e-6).all()


def test_right_goal_is_the_left_mirrored_through_torso_xz_plane(goals):
    pos_m, quat_m = mirror_pose(goals.pos_torso[:, 0], goals.quat_torso[:, 0])
    # the vendored model is symmetric to ~2e-5 m (shoulder offsets 0.10022 vs -0.10021)
    assert (pos_m - goals.pos_torso[:, 1]).abs().max() < 1e-4
    assert quat_error_angle(quat_m, goals.quat_torso[:, 1]).max() < 1e-4
    torch.testing.assert_close(goals.joint_pos[:, 7:], goals.joint_pos[:, :7] * torch.as_tensor(g1.ARM_MIRROR_SIGN).float())


def test_sampler_fails_clearly_when_filters_accept_nothing():
    s = GoalSampler(WorkspaceConfig(x=(5.0, 6.0), max_tries=3))
    with pytest.raises(GoalSamplingError, match=r"max_tries=3.*widen stage.workspace"):
        s.sample(4, torch.Generator().manual_seed(0))


def _env_at_goal():
    env = make_env("upper", 4, stage__randomization__enabled=False)
    env.reset()
    qpos = env.sim.field("qpos")
    qpos[:, torch.as_tensor(env.info.qpos_adr)] = env.task.command("hand_goal").joint_pos.double()
    env.sim.forward()
    return env


def test_joint_reward_is_one_and_pose_term_zero_at_the_goal():
    env = _env_at_goal()
    torch.testing.assert_close(heuristic_joint(env, sigma=2.0), torch.ones(4))
    assert heuristic_pose(env).abs().max() < 1e-4
    # and away from the goal the joint term drops below one and the pose term grows
    qpos = env.sim.field("qpos")
    qpos[:, torch.as_tensor(env.info.qpos_adr)] += 0.2
    env.sim.forward()
    assert (heuristic_joint(env, sigma=2.0) < 1).all() and (heuristic_pose(env) > 0.01).all()


def test_joint_reward_follows_the_paper_formula():
    env = _env_at_goal()
    qpos = env.sim.field("qpos")
    delta = torch.linspace(-0.3, 0.3, 14, dtype=torch.float64)
    qpos[:, torch.as_tensor(env.info.qpos_adr)] += delta
    env.sim.forward()
    sigma = env.task.curriculum("phase").schedule.current.sigma
    term = env.task.reward_manager["heuristic_joint"]
    assert term.params["sigma"] == sigma  # the phase curriculum set it
    expected = math.exp(-delta.norm().item() / sigma**2)
    torch.testing.assert_close(term.fn(env, **term.params), torch.full((4,), expected), rtol=1e-5, atol=1e-6)


def _palms_moved_off_the_goal(dq: float):
    """An env at its goals, then every arm joint moved by ``dq`` [rad]: the env and MuJoCo's own
    palm positions and quaternions (torso frame) at the moved joints."""
    env = _env_at_goal()
    qpos = env.sim.field("qpos")
    qpos[:, torch.as_tensor(env.info.qpos_adr)] += dq
    env.sim.forward()
    pos, quat, _ = _mujoco_palm_poses(env.sim.field("qpos")[:, torch.as_tensor(env.info.qpos_adr)].numpy())
    return env, pos, quat


def test_hand_position_kernel_against_a_hand_computation():
    """upper_precise's term: sum over hands of exp(-(|d* - d| / std)^2), the palms' distances
    recomputed here from MuJoCo's site positions in the torso frame."""
    torch.testing.assert_close(hand_position_exp(_env_at_goal(), std=0.04), torch.full((4,), 2.0), atol=1e-4, rtol=0)
    env, pos, _ = _palms_moved_off_the_goal(0.1)
    dist = np.linalg.norm(pos - env.task.command("hand_goal").pos.double().numpy(), axis=-1)  # [4, 2]
    assert (dist > 0.01).all() and (dist < 0.2).all()  # the kernel is neither flat nor saturated here
    expected = np.exp(-((dist / 0.04) ** 2)).sum(-1)
    torch.testing.assert_close(hand_position_exp(env, std=0.04).double(), torch.as_tensor(expected), rtol=1e-4, atol=1e-5)


def test_hand_orientation_kernel_against_a_hand_computation():
    """The shipped upper's orientation term: sum over hands of exp(-(angle / std)^2), the palms' angles to
    their goals recomputed here from MuJoCo's site frames in the torso frame."""
    torch.testing.assert_close(hand_orientation_exp(_env_at_goal(), std=0.1), torch.full((4,), 2.0), atol=1e-4, rtol=0)
    env, _, quat = _palms_moved_off_the_goal(0.03)
    goal = env.task.command("hand_goal").quat.double().numpy()
    angle = 2 * np.arccos(np.clip(np.abs((quat * goal).sum(-1)), 0.0, 1.0))  # [4, 2]
    assert (angle > 0.02).all() and (angle < 0.3).all()  # the kernel is neither flat nor saturated here
    expected = np.exp(-((angle / 0.1) ** 2)).sum(-1)
    torch.testing.assert_close(hand_orientation_exp(env, std=0.1).double(), torch.as_tensor(expected), rtol=1e-3, atol=1e-4)


STAGES = [ScheduleStage(1, 0, 2), ScheduleStage(1, -0.2, 1), ScheduleStage(1, -2, 0.8)]


def test_schedule_advances_when_the_mean_return_stops_moving():
    s = PlateauSchedule(STAGES, window=5, threshold=1.5)
    assert not s.add([0.0, 10.0, 10.5, 10.0, 10.2], [0] * 5)  # one window: no criterion yet
    assert s.criterion() is None and s.index == 0
    assert not s.add([10.1, 10.0, 10.3, 10.2], [0] * 4)  # 9 of the 10 episodes needed
    # newest 5 [10.1, 10, 10.3, 10.2, 10.2] mean 10.16; before [0, 10, 10.5, 10, 10.2] mean 8.14
    assert not s.add([10.2], [0])
    assert abs(s.criterion() - (10.16 - 8.14)) < 1e-9
    assert s.add([10.4], [0])  # before [10, 10.5, 10, 10.2, 10.1] 10.16, newest 10.22
    assert s.index == 1 and len(s.history) == 0 and s.current.sigma == 1
    # episodes that started in the old phase do not count for the new one
    assert not s.add([5.0] * 10, [0] * 10) and len(s.history) == 0
    assert not s.add([5.0] * 5 + [6.5] * 4, [1] * 9)
    assert not s.add([6.5], [1])  # |6.5 - 5.0| = 1.5 is not < 1.5
    assert s.add([6.4], [1])  # newest [6.5]*4 + [6.4] vs [5]*4 + [6.5]: 6.48 - 5.3 = 1.18
    assert s.index == 2
    assert not s.add([1.0] * 20, [2] * 20) and s.index == 2  # the last phase is final


def test_a_rising_return_stream_never_advances():
    s = PlateauSchedule(STAGES, window=100, threshold=1.5)
    rng = torch.Generator().manual_seed(0)
    # returns rise by 0.02 per episode (2 per window) under noise of spread ~8
    for i in range(2000):
        assert not s.add([0.02 * i + 4.0 * float(torch.rand(1, generator=rng))], [0])
    assert s.index == 0 and s.criterion() > 1.5


def test_a_flat_stream_with_a_large_spread_advances():
    """A constant mean with a spread of ~10 (random goals and pushes): the old max - min rule
    could never fire on it; the mean rule fires as soon as 2W episodes are in."""
    s = PlateauSchedule(STAGES, window=100, threshold=1.5)
    rng = torch.Generator().manual_seed(1)
    returns = (5.0 + 10.0 * (torch.rand(199, generator=rng) - 0.5)).tolist()
    assert not s.add(returns, [0] * 199)
    assert max(returns) - min(returns) > 9.0
    assert s.add([5.0], [0]) and s.index == 1


def test_schedule_state_round_trips():
    s = PlateauSchedule(STAGES, window=5, threshold=1.5)
    s.add([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], [0] * 7)
    t = PlateauSchedule(STAGES, window=5, threshold=1.5)
    t.load_state_dict(s.state_dict())
    assert t.means() == s.means() and t.index == s.index
    assert s.add([9.0, 9.0, 9.0], [0] * 3) == t.add([9.0, 9.0, 9.0], [0] * 3)


TABLE_IV = {  # (alpha_joint, alpha_pose, sigma) per stage
    "optimal_sigma": [(1, 0, 2), (1, -0.2, 1), (1, -2, 0.8)],
    "poor_sigma": [(1, 0, 2), (1, -0.2, 0.5), (1, -2, 0.5)],
    "wo_pose": [(1, 0, 2), (1, 0, 1), (1, 0, 0.8)],
    "wo_joint": [(0, -0.2, 2), (0, -2, 2), (0, -2, 2)],
}


def _flat(cfg):
    return {k: v for k, v in _walk(OmegaConf.to_container(cfg, resolve=True))}


def _walk(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _walk(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


@pytest.mark.parametrize("ablation", sorted(TABLE_IV))
def test_ablation_configs_compose_and_change_only_the_schedule(ablation):
    base = _flat(compose(["stage=upper"]))
    abl = _flat(compose(["stage=upper", f"ablation={ablation}"]))
    changed = {k for k in base.keys() | abl.keys() if base.get(k) != abl.get(k)}
    assert changed <= {"ablation", "stage.curriculum.phase.schedule"}, changed
    assert abl["ablation"] == ablation
    got = [(s["alpha_joint"], s["alpha_pose"], s["sigma"]) for s in abl["stage.curriculum.phase.schedule"]]
    assert got == [tuple(float(x) for x in row) for row in TABLE_IV[ablation]]


def test_ablation_on_a_stage_without_schedule_is_rejected():
    with pytest.raises(Exception, match="curriculum"):
        compose(["stage=whole_body", "ablation=poor_sigma"])


def test_unknown_ablation_names_the_choices():
    with pytest.raises(Exception, match=r"ablation/nope[\s\S]*poor_sigma"):
        compose(["stage=upper", "ablation=nope"])


def test_domain_randomisation_of_table_iii():
    env = make_env("upper", 64, seed=3)
    env.reset()
    model, info = env.model, env.info
    hands = list(info.hand_bodies)
    scale = env.sim.model_field("body_mass")[:, hands] / torch.as_tensor(model.body_mass[hands])
    assert scale.min() >= 1.0 - 1e-9 and scale.max() <= 1.5 + 1e-9 and scale.std() > 0.05
    mu = env.sim.model_field("geom_friction")[:, :, 0]
    assert mu.min() >= 0.6 - 1e-9 and mu.max() <= 1.0 + 1e-9
    q = env.state.joint_pos
    default = torch.as_tensor(info.default_joint_pos, dtype=torch.float32)
    nz = default.abs() > 0
    ratio = q[:, nz] / default[nz]
    assert ratio.min() >= 0.5 - 1e-4 and ratio.max() <= 1.5 + 1e-4 and ratio.std() > 0.1
    # pushes on the hands: some env gets a force within 5 s, never above 35 N
    seen = 0.0
    for _ in range(int(5.0 / env.step_dt_s)):
        env.task.pre_physics()  # the events manager: hand pushes
        f = env.sim.field("xfrc_applied")[:, hands, :3].norm(dim=-1)
        assert f.max() <= 35.0 + 1e-6
        seen = max(seen, float(f.max()))
    assert seen > 0.0


def test_a_moving_goal_goes_from_the_last_goal_to_the_new_one_linearly_and_by_slerp():
    """stage.goal_move_s (ours): a goal resampled within an episode moves over the drawn time;
    at a reset the goal is there at once; [0, 0] keeps the paper's jumps."""
    from locomanip.mdp.math import quat_slerp

    env = make_env("upper", 2, stage__randomization__enabled=False, stage__goal_move_s=[1.0, 1.0], stage__goal_period_s=2.0)
    env.reset()
    g = env.task.command("hand_goal")
    assert (g.pos == g.to_pos).all() and (g.move_dur_s == 0).all()  # a reset: no motion
    from tensordict import TensorDict

    zero = TensorDict({"action": torch.zeros(2, 14)}, batch_size=[2])
    start_pos, start_quat = g.pos.clone(), g.quat.clone()
    for _ in range(g.period_steps):  # up to the first resample
        env.step(zero)
    assert (g.from_pos == start_pos).all() and (g.move_dur_s == 1.0).all()
    assert (g.to_pos - start_pos).norm(dim=-1).min() > 1e-3  # a new goal was drawn
    torch.testing.assert_close(g.pos, start_pos)  # at the resample the goal is still the last one
    steps = round(0.5 / env.step_dt_s)
    for _ in range(steps):
        env.step(zero)
    frac = steps * env.step_dt_s / 1.0
    torch.testing.assert_close(g.pos, start_pos + frac * (g.to_pos - start_pos))
    torch.testing.assert_close(g.quat, quat_slerp(start_quat, g.to_quat, torch.full((2, 2), frac)))
    # half-way by slerp: the angle to either end is half the whole turn
    half = quat_slerp(start_quat, g.to_quat, torch.full((2, 2), 0.5))
    torch.testing.assert_close(quat_error_angle(half, start_quat), 0.5 * quat_error_angle(g.to_quat, start_quat), atol=1e-5, rtol=1e-4)
    for _ in range(steps + 2):
        env.step(zero)
    torch.testing.assert_close(g.pos, g.to_pos)  # arrived, and stays
    with pytest.raises(ValueError, match=r"stage.goal_move_s=\[3.0, 1.0\]"):
        make_env("upper", 1, stage__goal_move_s=[3.0, 1.0])


def test_independent_arm_goals_differ_and_keep_the_filters():
    """workspace.mirror=false (ours): the right goal mirrors a second left sample; both pass
    Alg. 1's filters, and the pair of arms is collision-free."""
    s = GoalSampler(WorkspaceConfig(mirror=False))
    g = s.sample(64, torch.Generator().manual_seed(0))
    q = g.joint_pos.double()
    right_as_left = q[:, 7:] * torch.as_tensor(g1.ARM_MIRROR_SIGN, dtype=torch.float64)
    assert (right_as_left - q[:, :7]).abs().max(dim=1).values.min() > 1e-3  # no pair is mirrored
    assert s.accept(s.fk(0, right_as_left)).all() and s.accept(s.fk(0, q[:, :7])).all()
    assert not s.in_collision(q).any()
    pos, _, _ = _mujoco_palm_poses(q.numpy())  # the goal poses are the FK of these joints
    assert np.abs(pos - g.pos_torso.numpy()).max() < 1e-5
    # mirrored, the default, stays Alg. 1 exactly
    m = GoalSampler(WorkspaceConfig()).sample(8, torch.Generator().manual_seed(0))
    torch.testing.assert_close(m.joint_pos[:, 7:], m.joint_pos[:, :7] * torch.as_tensor(g1.ARM_MIRROR_SIGN).float())


def test_near_mirrored_pairs_stay_within_the_spread():
    """pair_spread_rad (ours): the right arm's joints, mirrored back, lie within +-spread of the
    left's, still pass the filters and are collision-free as a pair."""
    s = GoalSampler(WorkspaceConfig(mirror=False, pair_spread_rad=0.3))
    g = s.sample(64, torch.Generator().manual_seed(1))
    q = g.joint_pos.double()
    right_as_left = q[:, 7:] * torch.as_tensor(g1.ARM_MIRROR_SIGN, dtype=torch.float64)
    diff = (right_as_left - q[:, :7]).abs()
    assert diff.max() <= 0.3 + 1e-6 and diff.max(dim=1).values.min() > 1e-3
    assert s.accept(s.fk(0, right_as_left)).all() and not s.in_collision(q).any()
