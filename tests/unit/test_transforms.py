"""Each transform checked the way TorchRL checks its own: ``check_env_specs`` on a
TransformedEnv, plus the transform on a tensordict without an env."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Unbounded
from torchrl.envs import Compose, Transform, TransformedEnv
from torchrl.envs.utils import check_env_specs

from locomanip import make_env
from locomanip.envs.g1_env import G1Env
from locomanip.factory import compose, to_typed
from locomanip.rl.models import ActorNet
from locomanip.stages import STAGES, whole_body
from locomanip.transforms import DeltaGoal, ForceCommand, FrozenPolicyAction, observation_groups
from locomanip.transforms.delta_goal import DELTA_DIM

N = 4


@pytest.fixture
def upper_env():
    env = make_env("upper", N, seed=0, stage__randomization__enabled=False)
    yield env
    env.close()


def test_observation_groups_on_an_env_and_alone(upper_env):
    policy = ["joint_pos_rel", "joint_vel", "last_action", "hand_goal_torso"]
    critic = [*policy, "goal_joint_error", "hand_pose_error"]
    env = TransformedEnv(upper_env, observation_groups(policy, critic))
    check_env_specs(env)
    assert env.observation_spec["policy_obs"].shape == (N, 60)
    assert env.observation_spec["critic_obs"].shape == (N, 82)
    td = TensorDict({"a": torch.ones(N, 2), "b": torch.zeros(N, 3), "c": torch.full((N, 1), 7.0)}, [N])
    out = observation_groups(["b", "a"], ["c", "a", "b"])(td)
    torch.testing.assert_close(out["policy_obs"], torch.cat([td["b"], td["a"]], -1))  # order kept
    torch.testing.assert_close(out["critic_obs"], torch.cat([td["c"], td["a"], td["b"]], -1))
    assert "a" in out.keys()  # named keys stay for other readers
    with pytest.raises(ValueError, match="stage.policy_obs is empty"):
        observation_groups([], critic)


def _frozen_actor(obs_dim, act_dim):
    torch.manual_seed(0)
    return ActorNet(obs_dim, act_dim, [16], "elu", 1.0, normalize=False)


def test_frozen_policy_fills_its_joints_and_gets_no_gradient(upper_env):
    right = list(range(7, 14))
    actor = _frozen_actor(28, 7)
    t = FrozenPolicyAction(actor, ["joint_pos_rel", "joint_vel"], right)
    env = TransformedEnv(upper_env, t)
    check_env_specs(env)
    assert env.action_spec.shape == (N, 7)  # the learner keeps the left arm only
    td = env.reset()
    learner = torch.full((N, 7), 0.3, requires_grad=True)
    td["action"] = learner
    frozen = actor(torch.cat([td["joint_pos_rel"], td["joint_vel"]], -1))[0].detach()
    env.step(td)
    ctrl = upper_env.sim.field("ctrl")
    default = upper_env.default_ctrl
    scale = upper_env.action_scale
    torch.testing.assert_close(ctrl[:, right], default[right] + scale * frozen.double().clamp(-10, 10))
    torch.testing.assert_close(ctrl[:, :7], default[:7] + scale * torch.full((N, 7), 0.3, dtype=torch.float64))
    assert all(not p.requires_grad and p.grad is None for p in actor.parameters())
    # without an env: slots and order
    td = TensorDict({"o": torch.randn(N, 28), "action": torch.arange(7.0).expand(N, 7)}, [N])
    t2 = FrozenPolicyAction(actor, ["o"], [0, 2, 4, 6, 8, 10, 12])
    out = t2._inv_call(td.clone())["action"]
    assert out.shape == (N, 14)
    torch.testing.assert_close(out[:, 1::2], torch.arange(7.0).expand(N, 7))
    torch.testing.assert_close(out[:, 0::2], actor(td["o"])[0].detach())


class ConstantRef(Transform):
    """Test helper: a reference hand goal as an observation."""

    def __init__(self, ref):
        super().__init__(in_keys=[], out_keys=["hand_goal_ref_w"])
        self.ref = ref

    def _call(self, td):
        td.set("hand_goal_ref_w", self.ref.expand(td.shape[0], 2, 6).clone())
        return td

    def _reset(self, td, td_reset):
        return self._call(td_reset)

    def transform_observation_spec(self, spec):
        spec["hand_goal_ref_w"] = Unbounded(shape=(*spec.shape, 2, 6))
        return spec


def test_delta_goal_changes_exactly_the_six_entries(upper_env):
    ref = torch.tensor([[0.3, 0.2, 0.9, 0.1, -0.2, 0.5], [0.3, -0.2, 0.9, -0.1, -0.2, -0.5]])
    delta = torch.tensor([[1.0, -2.0, 3.0, -4.0, 5.0, -6.0]]).expand(N, 6)
    out = DeltaGoal.compose(ref.expand(N, 2, 6), delta)
    changed = (out != ref).any(0)
    assert changed.tolist() == [[False, False, True, True, True, False]] * 2
    torch.testing.assert_close(out[:, 0, 2:5], ref[0, 2:5] + delta[:, :3])
    torch.testing.assert_close(out[:, 1, 2:5], ref[1, 2:5] + delta[:, 3:])
    # on an env: the learner's action is [a^h, rest]; the rest still drives the joints
    env = TransformedEnv(upper_env, Compose(ConstantRef(ref), DeltaGoal(scale=0.1)))
    check_env_specs(env)
    assert env.action_spec.shape == (N, DELTA_DIM + 14)
    td = env.reset()
    td["action"] = torch.cat([delta, torch.zeros(N, 14)], -1)
    inner = env.transform.inv(td.clone())
    torch.testing.assert_close(inner["hand_goal_w"], DeltaGoal.compose(ref.expand(N, 2, 6), 0.1 * delta))
    assert inner["action"].shape == (N, 14) and torch.equal(inner["delta_action"], delta)


class StubRule:
    """Tests only: f* = f_max; reaction -f* along world x on the torso; +2 N per cycle, cap 50."""

    def sample(self, n, f_max, gen):
        return f_max.clone()

    def wrench(self, td, force):
        w = torch.zeros(force.shape[0], 1, 6)
        w[:, 0, 0] = -force
        return w

    def on_step(self, next_td, command):
        pass

    def on_cycle_end(self, ids, command):
        return (command.f_max[ids] + 2.0).clamp(max=50.0)


def _pushed_whole_body():
    task = whole_body.build(to_typed(compose(["stage=whole_body"])).stage)
    task.wrench_bodies = ("torso_link",)  # the env takes a wrench on the torso
    return task


def _force_env(seed=0):
    base = G1Env(_pushed_whole_body(), N, seed=seed, nan_actions="raise")
    return TransformedEnv(base, ForceCommand(StubRule(), N, cycle_steps=3, f_max_init_n=10.0, seed=seed))


def test_force_command_observes_applies_and_updates():
    check_env_specs(_force_env())
    env = _force_env()  # fresh: the spec check stepped its curriculum
    assert "wrench" not in env.full_action_spec.keys() and env.action_spec.shape == (N, 29)
    td = env.reset()
    assert torch.equal(td["force_command"], torch.full((N, 1), 10.0))
    td["action"] = torch.zeros(N, 29)
    out = env.step(td)
    base = env.base_env
    torso = base.model.body("torso_link").id
    xfrc = base.sim.field("xfrc_applied")[:, torso]
    torch.testing.assert_close(xfrc[:, 0], torch.full((N,), -10.0, dtype=torch.float64))
    # the applied reaction is not a contact: the torso touches nothing
    assert base.state.contact_force_norm([torso]).max() < 1e-6
    assert torch.equal(out["next", "force_command"], torch.full((N, 1), 10.0))
    td = out["next"]
    for _ in range(2):  # the third step ends the 3-step cycle: f_max 10 -> 12, f* resampled
        td["action"] = torch.zeros(N, 29)
        td = env.step(td)["next"]
    assert torch.equal(env.transform.f_max, torch.full((N,), 12.0)) and torch.equal(td["force_command"][:, 0], env.transform.f_max)


def test_force_command_state_round_trips():
    a = _force_env()
    a.reset()
    a.transform.f_max.fill_(44.0)
    a.transform.gen.manual_seed(123)
    state = a.transform.state_dict()
    b = _force_env(seed=5)
    b.transform.load_state_dict(state)
    assert torch.equal(b.transform.f_max, a.transform.f_max)
    assert torch.equal(b.transform.gen.get_state(), a.transform.gen.get_state())


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_registered_stage_passes_check_env_specs(stage):
    from locomanip.factory import make_training_env

    # the delta stage runs on the shipped pretrained:lower (no tiny lower policy to train here)
    cfg = to_typed(compose([f"stage={stage}", f"env.num_envs={N}"]))
    env = make_training_env(cfg)
    check_env_specs(env)
    td = env.reset()
    assert td["policy_obs"].shape[0] == N and td["critic_obs"].shape[0] == N


class GatedRule(StubRule):
    """Tests only: C holds for the envs in ``passing`` and only at f* = f_max (C_force)."""

    def __init__(self, passing):
        self.passing = torch.tensor(passing)

    def on_cycle_end(self, ids, command):
        ok = self.passing[ids] & (command.force[ids] >= command.f_max[ids])
        return torch.where(ok, command.f_max[ids] + 2.0, command.f_max[ids]).clamp(max=50.0)


def _bare_force_command(scope, passing, cycle_step):
    from tensordict import TensorDict

    fc = ForceCommand(GatedRule(passing), 4, cycle_steps=3, f_max_init_n=10.0, scope=scope)
    fc._new_cycle(torch.arange(4))  # f* = f_max = 10 everywhere
    fc.cycle_step.copy_(torch.tensor(cycle_step))

    def step():
        fc._step(TensorDict({}, [4]), TensorDict({}, [4]))

    return fc, step


def test_global_force_scope_raises_every_env_once_per_passing_step():
    # envs 0 and 1 end their cycle on the first step and both pass: per env, each gains 2 N;
    # globally the batch gains 2 N once (the second pass was sampled at the old bound)
    per_env, step = _bare_force_command("env", [True, True, False, True], [2, 2, 0, 1])
    step()
    assert per_env.f_max.tolist() == [12.0, 12.0, 10.0, 10.0]
    fc, step = _bare_force_command("global", [True, True, False, True], [2, 2, 0, 1])
    step()
    assert fc.f_max.tolist() == [12.0] * 4
    # env 3 ends next and "passes", but its f* (10 N) was drawn before the raise: C_force fails
    step()
    assert fc.f_max.tolist() == [12.0] * 4
    # env 2 ends without passing; then envs 0 and 1, which drew f* = 12 N at their new cycle,
    # end it passing, and the bound moves
    step()
    assert fc.f_max.tolist() == [12.0] * 4
    step()
    assert fc.f_max.tolist() == [14.0] * 4
    # nobody passes at the cap: it stays
    fc.f_max.fill_(50.0)
    fc.force.fill_(50.0)
    fc.cycle_step.fill_(2)
    step()
    assert fc.f_max.tolist() == [50.0] * 4


def test_global_force_scope_branched_from_per_env_state_starts_at_the_weakest_env():
    per_env, _ = _bare_force_command("env", [False] * 4, [0] * 4)
    per_env.f_max.copy_(torch.tensor([2.0, 0.0, 6.0, 2.0]))
    fc, _ = _bare_force_command("global", [False] * 4, [0] * 4)
    fc.load_state_dict(per_env.state_dict())
    assert fc.f_max.tolist() == [0.0] * 4


def test_unknown_force_scope_is_refused_with_its_key():
    with pytest.raises(ValueError, match=r"stage.force.scope='batch'.*allowed: \['env', 'global'\]"):
        ForceCommand(StubRule(), 4, cycle_steps=3, scope="batch")


def test_observation_history_specs_and_a_saved_buffer_loads_into_a_fresh_transform(upper_env):
    """``ObservationHistory`` passes TorchRL's spec check; a fresh one (before its first step,
    when CatFrames' buffers are still lazy) saves nothing and loads a stepped one's buffers, after
    which both give the same history."""
    from locomanip.transforms.history import ObservationHistory

    env = TransformedEnv(upper_env, ObservationHistory(3, ["joint_vel"], ["joint_vel_history"]))
    check_env_specs(env)
    assert env.observation_spec["joint_vel_history"].shape == (N, 3 * 14)
    a = ObservationHistory(2, ["x"], ["x_history"])
    b = ObservationHistory(2, ["x"], ["x_history"])
    assert b.state_dict() == {}  # lazy: nothing to keep yet
    for v in (1.0, 2.0):
        a._call(TensorDict({"x": torch.full((N, 2), v)}, [N]))
    b.load_state_dict(a.state_dict())
    step = TensorDict({"x": torch.full((N, 2), 3.0)}, [N])
    want = torch.tensor([2.0, 2.0, 3.0, 3.0]).expand(N, 4)
    torch.testing.assert_close(a._call(step.clone())["x_history"], want)
    torch.testing.assert_close(b._call(step.clone())["x_history"], want)
    with pytest.raises(ValueError, match="frames >= 2"):
        ObservationHistory(1, ["x"], ["x_history"])
