"""The TorchRL environment: N batched G1 simulations behind one ``EnvBase``.

Contract (TorchRL's): specs are built once in ``__init__``; ``_reset`` honours the
``"_reset"`` mask and touches only those envs; ``terminated`` (failure, no bootstrap) and
``truncated`` (time-out, bootstrap) are kept apart; ``_step`` never resets an env by itself.
The one exception is an env whose physics went unstable: its state is unusable, so it is
restored to the default pose at once (so no NaN reaches the batch), flagged ``terminated``
and counted in ``"sim_unstable"``; the collector then resets it through ``"_reset"``.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from locomanip.envs.state import RobotState
from locomanip.envs.task import Task
from locomanip.robot.model import build_model
from locomanip.sim.mjbatch_sim import MjBatchSim

NAN_ACTION_MODES = ("raise", "reset")
# derived data a step reads before its physics, saved beside the integration state: the
# sensors come from the last substep's mj_step, one substep behind qpos/qvel, and a restore's
# mj_forward would recompute them at the current qpos instead (the delta stage's goal frame
# reads the torso pose at action time, so its resumed runs drifted from the uninterrupted one)
DERIVED_STATE = ("sensordata",)


class NonFiniteActionError(ValueError):
    pass


class G1Env(EnvBase):
    """Batched G1 env for one ``Task``. Observation keys are the task's.

    Inputs (what transforms send, see ``locomanip/transforms``):
    - ``"action"`` [N, len(task.action_joints)]: joint targets of the named joints relative to
      the default pose, q_des = q_default + scale * action, with one scale per joint
      (``task.action_scale``, a float or one per joint: the upper policy's arms are 0.5 and
      the lower policy's legs 0.1 in the same action);
    - ``"wrench"`` [N, len(task.wrench_bodies), 6], only for tasks that name wrench bodies:
      an external force [N] and torque [N m] in the world frame at each named body's CoM,
      held over the step's substeps (the force command's reaction on the torso).
    """

    batch_locked = True

    def __init__(
        self,
        task: Task,
        num_envs: int,
        *,
        seed: int = 0,
        num_threads: int = 0,
        decimation: int = 4,
        action_clip: float = 10.0,
        nan_actions: str = "raise",
        backend: str = "mjbatch",
        device: str = "cpu",
        nconmax: int = 48,
        njmax: int = 256,
    ) -> None:
        from locomanip.sim.device import check_device, generator

        if nan_actions not in NAN_ACTION_MODES:
            raise ValueError(f"env.nan_actions={nan_actions!r}; allowed: {NAN_ACTION_MODES}")
        dev = check_device(device, backend)
        model, info = build_model(task.variant)
        if backend == "warp":
            from locomanip.sim.warp_sim import WarpSim

            sim = WarpSim(model, num_envs, decimation, "cpu" if dev.type == "cpu" else str(dev),
                          nconmax=nconmax, njmax=njmax)  # fmt: skip
        else:
            sim = MjBatchSim(model, num_envs, decimation, num_threads)
        super().__init__(batch_size=torch.Size([num_envs]), device=sim.device)
        self.task = task
        self.num_envs = num_envs
        self.nan_actions = nan_actions
        self.action_clip = action_clip
        self.backend = backend
        self.model, self.info = model, info
        self.sim = sim
        self.state = RobotState(self.sim, self.info)
        self.step_dt_s = self.model.opt.timestep * decimation
        self.max_episode_steps = int(round(task.episode_length_s / self.step_dt_s))
        self.rng = generator(seed)

        missing = [j for j in task.action_joints if j not in self.info.actuated_joints]
        if missing:
            raise ValueError(f"task {task.name!r} acts on joints the model does not actuate: {missing}")
        self.action_ctrl_idx = torch.tensor(
            [self.info.actuated_joints.index(j) for j in task.action_joints]
        )
        scale = torch.as_tensor(task.action_scale, dtype=torch.float64)
        if scale.ndim and scale.shape != (len(task.action_joints),):
            raise ValueError(
                f"task {task.name!r}: {scale.numel()} action scales for {len(task.action_joints)} joints"
            )
        # a float stays a float: the product is then bit-identical to the scalar formula
        self.action_scale = float(scale) if scale.ndim == 0 else scale
        self.wrench_bodies = tuple(getattr(task, "wrench_bodies", ()))
        self.wrench_body_ids = [self.model.body(b).id for b in self.wrench_bodies]
        self.default_ctrl = torch.as_tensor(self.info.default_joint_pos, dtype=torch.float64)
        self.ctrl = self.sim.field("ctrl")
        self.num_actions = len(task.action_joints)
        self.action = torch.zeros(num_envs, self.num_actions)
        self.last_action = torch.zeros(num_envs, self.num_actions)
        self.episode_step = torch.zeros(num_envs, dtype=torch.long)
        self.episode_return = torch.zeros(num_envs)
        # episodes that did not start from a reset (see stagger_episodes) are left out of
        # episode statistics and schedules
        self.partial_episode = torch.zeros(num_envs, dtype=torch.bool)
        self.episode_terms: dict[str, torch.Tensor] = {}
        self.counters = {"sim_unstable": 0, "nan_action": 0}
        self._finished: list[dict[str, torch.Tensor]] = []  # ended-episode stats for logging

        task.bind(self)
        self._make_specs()

    # --- specs --------------------------------------------------------------------------
    def _make_specs(self) -> None:
        n = self.num_envs
        obs = {
            k: Unbounded(shape=(n, d), dtype=torch.float32)
            for k, d in self.task.observation_dims().items()
        }
        self.observation_spec = Composite(**obs, shape=(n,))
        self.action_spec = Bounded(
            low=-self.action_clip, high=self.action_clip, shape=(n, self.num_actions),
            dtype=torch.float32,
        )  # fmt: skip
        if self.wrench_bodies:
            self.full_action_spec["wrench"] = Unbounded(shape=(n, len(self.wrench_bodies), 6), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(n, 1), dtype=torch.float32)
        flag = Categorical(2, shape=(n, 1), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=(n,))
        # per-step fault flags travel with the step output so trainers can count them
        self.observation_spec["sim_unstable"] = flag.clone()
        self.observation_spec["nan_action"] = flag.clone()

    # --- TorchRL hooks ------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self.rng.manual_seed(int(seed) if seed is not None else 0)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(self.num_envs)
        ids = torch.arange(self.num_envs) if mask is None else mask.nonzero().flatten()
        self.reset_envs(ids)
        zeros = torch.zeros(self.num_envs, 1, dtype=torch.bool)
        return self._output(zeros, zeros, zeros, zeros, None)

    def reset_envs(self, ids: torch.Tensor) -> None:
        if ids.numel() == 0:
            return
        self.sim.reset(ids)
        self.action[ids] = 0.0
        self.last_action[ids] = 0.0
        self.episode_step[ids] = 0
        self.partial_episode[ids] = False
        self.episode_return[ids] = 0.0
        for v in self.episode_terms.values():
            v[ids] = 0.0
        self.task.reset_envs(ids)
        self.ctrl[ids] = self.default_ctrl.to(self.ctrl)
        self.sim.forward(ids)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action")
        bad = ~torch.isfinite(action).all(dim=-1)
        if bad.any():
            bad_ids = bad.nonzero().flatten().tolist()
            if self.nan_actions == "raise":
                raise NonFiniteActionError(
                    f"non-finite action (NaN or inf) for envs {bad_ids[:10]}"
                    f"{'...' if len(bad_ids) > 10 else ''}; set env.nan_actions=reset to reset "
                    "such envs and count them instead"
                )
            action = torch.where(bad[:, None], torch.zeros_like(action), action)
            self.counters["nan_action"] += len(bad_ids)
        self.last_action.copy_(self.action)
        self.action.copy_(action.clamp(-self.action_clip, self.action_clip))
        delay = self.task.action_delay_substeps
        held = None if delay is None else self.ctrl[:, self.action_ctrl_idx].clone()
        target = self.default_ctrl[self.action_ctrl_idx] + self.action_scale * self.action.double()
        if self.task.pose_offset is not None:
            target = target + self.task.pose_offset[:, self.action_ctrl_idx].to(target)
        self.ctrl[:, self.action_ctrl_idx] = target.to(self.ctrl)
        if self.wrench_bodies:
            wrench = tensordict.get("wrench", None)
            xfrc = self.sim.field("xfrc_applied")
            xfrc[:, self.wrench_body_ids] = 0.0 if wrench is None else wrench.to(xfrc.dtype)

        self.task.pre_physics()
        unstable = self.sim.step() if held is None else self._delayed_substeps(held, delay)
        if unstable.any():
            ids = unstable.nonzero().flatten()
            self.counters["sim_unstable"] += int(ids.numel())
            self.reset_envs(ids)
        self.episode_step += 1
        self.task.post_physics()

        reward, terms = self.task.compute_rewards()
        terminated = self.task.terminated() | unstable | bad
        reward = torch.where(unstable | bad, torch.zeros_like(reward), reward)
        truncated = (self.episode_step >= self.max_episode_steps) & ~terminated
        self._accumulate(reward, terms, terminated | truncated)
        return self._output(
            terminated[:, None], truncated[:, None], unstable[:, None], bad[:, None], reward
        )

    # --- helpers ------------------------------------------------------------------------
    def _delayed_substeps(self, held: torch.Tensor, delay: torch.Tensor) -> torch.Tensor:
        """The substeps one at a time: env i keeps ``held`` (the step before's targets) for its
        first ``delay[i]`` substeps, then the new ones (the actuation latency)."""
        idx = self.action_ctrl_idx
        new = self.ctrl[:, idx].clone()
        unstable = torch.zeros(self.num_envs, dtype=torch.bool, device=self.ctrl.device)
        delay = delay.to(self.ctrl.device)[:, None]
        for s in range(self.sim.decimation):
            self.ctrl[:, idx] = torch.where(delay > s, held, new)
            unstable |= self.sim.step(nstep=1)
        self.ctrl[:, idx] = new  # the next step holds these (a whole step's delay never wrote them)
        return unstable

    def _output(self, terminated, truncated, unstable, bad, reward) -> TensorDict:
        out = dict(self.task.observations())
        out["sim_unstable"] = unstable
        out["nan_action"] = bad
        out["terminated"] = terminated
        out["truncated"] = truncated
        out["done"] = terminated | truncated
        if reward is not None:
            out["reward"] = reward[:, None]
        return TensorDict(out, batch_size=self.batch_size)

    def _accumulate(self, reward, terms, done) -> None:
        self.episode_return += reward
        for k, v in terms.items():
            buf = self.episode_terms.get(k)
            if buf is None:
                buf = self.episode_terms[k] = torch.zeros(self.num_envs)
            buf += v
        done = done & ~self.partial_episode
        if done.any():
            ids = done.nonzero().flatten()
            ended = {
                "return": self.episode_return[ids].clone(),
                "length": self.episode_step[ids].float(),
            }
            for k, v in self.episode_terms.items():
                # per-term values are reported per second of episode, comparable across lengths
                ended[f"reward/{k}"] = v[ids] / (self.episode_step[ids].float() * self.step_dt_s)
            self._finished.append(ended)
            self.task.on_episodes_end(ids, ended["return"])

    def stagger_episodes(self) -> None:
        """Start every env at a random point of its episode (as rsl_rl does), so episode ends
        and statistics arrive at a steady rate from the first iteration. These first,
        shortened episodes are marked partial and not reported."""
        self.episode_step.copy_(torch.randint(0, self.max_episode_steps, (self.num_envs,), generator=self.rng))
        self.partial_episode[:] = True

    def pop_finished_episodes(self) -> dict[str, torch.Tensor] | None:
        """Per-episode stats (return, length, per-term reward per second) of the episodes that
        ended since the last call, concatenated; None if none ended."""
        if not self._finished:
            return None
        keys = dict.fromkeys(k for f in self._finished for k in f)  # a term may start mid-run
        cat = {k: torch.cat([f[k] for f in self._finished if k in f]) for k in keys}
        self._finished.clear()
        return cat

    def get_env_state(self) -> dict:
        """Everything needed to continue the env exactly (checkpoint/resume)."""
        return {
            "sim_state": self.sim.get_state(),
            "derived": {k: self.sim.field(k).clone() for k in DERIVED_STATE},
            "rng": self.rng.get_state(),
            "action": self.action.clone(),
            "last_action": self.last_action.clone(),
            "episode_step": self.episode_step.clone(),
            "episode_return": self.episode_return.clone(),
            "partial_episode": self.partial_episode.clone(),
            "episode_terms": {k: v.clone() for k, v in self.episode_terms.items()},
            "model_params": {k: v.clone() for k, v in self.sim.expanded_model_fields().items()},
            "finished": [dict(f) for f in self._finished],
            "counters": dict(self.counters),
            "task": self.task.state_dict(),
        }

    def set_env_state(self, state: dict) -> None:
        for k, v in state["model_params"].items():
            self.sim.model_field(k).copy_(v)
        if state["model_params"]:
            self.sim.set_const()
        self.sim.set_state(np.asarray(state["sim_state"]))
        for k, v in state.get("derived", {}).items():  # (older checkpoints: forward's values)
            field = self.sim.field(k)
            field.copy_(torch.as_tensor(v, dtype=field.dtype))
        self.rng.set_state(state["rng"])
        self.action.copy_(state["action"])
        self.last_action.copy_(state["last_action"])
        self.episode_step.copy_(state["episode_step"])
        self.episode_return.copy_(state["episode_return"])
        self.partial_episode.copy_(state["partial_episode"])
        self.episode_terms = {k: v.clone() for k, v in state["episode_terms"].items()}
        self._finished = [dict(f) for f in state["finished"]]
        self.counters = dict(state["counters"])
        self.task.load_state_dict(state["task"])
