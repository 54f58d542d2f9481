"""PPO from TorchRL parts: a lean rollout loop over the already-batched env, TorchRL's GAE
and ``ClipPPOLoss``, Adam with gradient-norm clipping, and the adaptive-KL learning rate.

Why a lean loop and not TorchRL's ``Collector``: the env is already batched, so a collector
adds only per-step TensorDict bookkeeping (the lean loop measured 11% faster, docs/performance.md).
"""

from __future__ import annotations

import math
import time

import torch
from tensordict import TensorDict
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value.functional import generalized_advantage_estimate

from locomanip.config.schema import PPOConfig
from locomanip.rl.distributed import Single
from locomanip.rl.models import (
    ActorNet,
    CriticNet,
    RunningNorm,
    gaussian_kl,
    make_actor,
    make_critic,
)
from locomanip.sim.device import generator
from locomanip.transforms.obs_groups import CRITIC_OBS_KEY, POLICY_OBS_KEY


def adaptive_kl_lr(lr: float, kl: float, desired_kl: float, lr_min: float, lr_max: float) -> float:
    """The rule of rsl_rl and the locomotion peers: shrink the step 1.5x when the policy moved
    more than twice the desired KL, grow it 1.5x when it moved less than half of it."""
    if kl > 2.0 * desired_kl:
        lr = lr / 1.5
    elif 0.0 < kl < 0.5 * desired_kl:
        lr = lr * 1.5
    return min(max(lr, lr_min), lr_max)


def compute_gae(values, next_values, rewards, terminated, truncated, gamma, lam):
    """Advantages and value targets over [N, T, 1] tensors. Terminations do not bootstrap;
    time-outs do (``next_values`` holds V of the pre-reset final observation there)."""
    done = terminated | truncated
    return generalized_advantage_estimate(
        gamma, lam, values, next_values, rewards, done, terminated, time_dim=-2
    )


def concat_obs(td: TensorDict, keys: list[str]) -> torch.Tensor:
    return torch.cat([td.get(k) for k in keys], dim=-1)


def group_keys(env) -> tuple[list[str], list[str]]:
    """The named keys behind ``policy_obs`` and ``critic_obs``, from the env's
    ``observation_groups`` transform (its two CatTensors)."""
    from torchrl.envs import CatTensors

    found = {}
    for t in env.transform.transforms if hasattr(env.transform, "transforms") else [env.transform]:
        stack = [t]
        while stack:
            x = stack.pop()
            if isinstance(x, CatTensors):
                found[x.out_keys[0]] = [str(k) for k in x.in_keys]
            stack.extend(getattr(x, "transforms", []))
    if POLICY_OBS_KEY not in found or CRITIC_OBS_KEY not in found:
        raise ValueError("the training env has no observation_groups transform (policy_obs / critic_obs)")
    return found[POLICY_OBS_KEY], found[CRITIC_OBS_KEY]


class PPO:
    """PPO on a TransformedEnv whose transforms provide ``policy_obs`` and ``critic_obs``;
    the networks are sized from the env's specs."""

    def __init__(self, env, cfg: PPOConfig, seed: int, obs_std_floor: dict[str, float] | None = None,
                 dist: Single | None = None):  # fmt: skip
        """``obs_std_floor``: observation key -> the least std its normaliser divides by, in
        the key's units (``stage.obs_std_floor``; see ``RunningNorm``). ``dist``: the ranks
        of a data-parallel run (``rl/distributed.py``); None for one process."""
        self.env, self.cfg = env, cfg
        self.dist = dist if dist is not None else Single()
        self.obs_std_floor = dict(obs_std_floor or {})
        spec = env.base_env.observation_spec
        self.policy_keys, self.critic_keys = group_keys(env)
        for group, keys in (("stage.policy_obs", self.policy_keys), ("stage.critic_obs", self.critic_keys)):
            unknown = [k for k in keys if k not in env.observation_spec.keys()]
            if unknown:
                raise ValueError(f"{group} has unknown keys {unknown}; available: {sorted(spec.keys())}")
        full = env.observation_spec
        self.obs_dims = {
            "policy": [int(full[k].shape[-1]) for k in self.policy_keys],
            "critic": [int(full[k].shape[-1]) for k in self.critic_keys],
        }
        self.num_actions = int(env.action_spec.shape[-1])
        policy_dim, critic_dim = int(full[POLICY_OBS_KEY].shape[-1]), int(full[CRITIC_OBS_KEY].shape[-1])
        torch.manual_seed(seed)
        self.actor_net = ActorNet(
            policy_dim, self.num_actions, cfg.actor_hidden, cfg.activation, cfg.init_std, cfg.normalize_obs,
        )  # fmt: skip
        self.critic_net = CriticNet(critic_dim, cfg.critic_hidden, cfg.activation, cfg.normalize_obs)
        self.actor = make_actor(self.actor_net)
        self.critic = make_critic(self.critic_net)
        self.loss = ClipPPOLoss(
            self.actor, self.critic, clip_epsilon=cfg.clip_eps, entropy_bonus=cfg.entropy_coef > 0,
            entropy_coeff=cfg.entropy_coef, critic_coeff=cfg.value_coef, loss_critic_type="l2",
            # over ranks, the mini-batch's advantages are standardised in update() with the
            # statistics of every rank's mini-batch; the loss's own would use this rank's only
            normalize_advantage=not self.dist.active,
        )  # fmt: skip
        self.loss.set_keys(sample_log_prob="action_log_prob", value="state_value")
        self.params = list(self.actor_net.parameters()) + list(self.critic_net.parameters())
        self.optimizer = torch.optim.Adam(self.params, lr=cfg.learning_rate)
        self.learning_rate = cfg.learning_rate
        self.gen = generator(seed + 1)  # action noise and mini-batches
        self.td: TensorDict | None = None  # the env's current step output
        self._cap_std()
        self._set_std_floor()
        if self.dist.active:  # each rank drew its own init from its seed; rank 0's wins
            for net in (self.actor_net, self.critic_net):
                for t in net.state_dict().values():
                    self.dist.broadcast_(t)

    @torch.no_grad()
    def _set_std_floor(self) -> None:
        """The config's floors into both normalisers, at the key's slice of each group (also
        after a load: the config wins, so a resume can add one)."""
        known = set(self.policy_keys) | set(self.critic_keys)
        unknown = sorted(set(self.obs_std_floor) - known)
        if unknown:
            raise ValueError(f"stage.obs_std_floor has keys {unknown} that are no observation of this "
                             f"stage; allowed: {sorted(known)}")  # fmt: skip
        for net, keys, dims in ((self.actor_net, self.policy_keys, self.obs_dims["policy"]),
                                (self.critic_net, self.critic_keys, self.obs_dims["critic"])):  # fmt: skip
            if not isinstance(net.norm, RunningNorm):
                continue
            net.norm.std_floor.zero_()
            start = 0
            for key, dim in zip(keys, dims, strict=True):
                if key in self.obs_std_floor:
                    net.norm.std_floor[start:start + dim] = float(self.obs_std_floor[key])
                start += dim

    @torch.no_grad()
    def _cap_std(self) -> None:
        """``algo.max_std``: std <= max_std (a clamp of the log-std parameter)."""
        if self.cfg.max_std is not None:
            self.actor_net.log_std.clamp_(max=math.log(self.cfg.max_std))

    @torch.no_grad()
    def warm_start_normalizers(self, td: TensorDict) -> None:
        """Seed the observation statistics before the first update (``algo.obs_norm_warm_start``).

        ``rollout`` (default): one rollout of the initial policy (raw-scale inputs, unit
        statistics), whose observations seed the statistics; it is not trained on, and the
        env carries on from where it ended. ``reset``: the reset observations only; inputs
        that are constant there (velocities, last action, zero-default joints) then have a
        zero variance, and their first real values sit at the clip (48 % of the upper
        stage's first-rollout inputs, KL 0.9 in the first update at init_std 0.5).
        ``none``: unit statistics until the first update absorbs the first rollout."""
        if not self.cfg.normalize_obs or self.cfg.obs_norm_warm_start == "none":
            return
        self.actor_net.norm.update(td[POLICY_OBS_KEY], self.dist.moments)
        self.critic_net.norm.update(td[CRITIC_OBS_KEY], self.dist.moments)
        if self.cfg.obs_norm_warm_start == "rollout":
            self.td = td
            rollout, _ = self.collect()
            flat = rollout.reshape(-1)
            self.actor_net.norm.update(flat[POLICY_OBS_KEY], self.dist.moments)
            self.critic_net.norm.update(flat[CRITIC_OBS_KEY], self.dist.moments)

    # --- rollout ------------------------------------------------------------------------
    @torch.no_grad()
    def collect(self) -> tuple[TensorDict, dict]:
        env, T = self.env, self.cfg.steps_per_env
        if self.td is None:
            self.td = env.reset()
        n, a = env.num_envs, self.num_actions
        pdim, cdim = sum(self.obs_dims["policy"]), sum(self.obs_dims["critic"])
        buf = {
            POLICY_OBS_KEY: torch.empty(n, T, pdim), CRITIC_OBS_KEY: torch.empty(n, T, cdim),
            "action": torch.empty(n, T, a), "action_log_prob": torch.empty(n, T),
            "loc": torch.empty(n, T, a), "scale": torch.empty(n, T, a),
            "state_value": torch.empty(n, T, 1), "next_value": torch.zeros(n, T, 1),
            "reward": torch.empty(n, T, 1),
            "terminated": torch.empty(n, T, 1, dtype=torch.bool),
            "truncated": torch.empty(n, T, 1, dtype=torch.bool),
        }  # fmt: skip
        faults = {"sim_unstable": 0, "nan_action": 0}
        t0 = time.perf_counter()
        td = self.td
        for t in range(T):
            pobs, cobs = td[POLICY_OBS_KEY], td[CRITIC_OBS_KEY]
            loc, scale = self.actor_net(pobs)
            action = loc + scale * torch.randn(loc.shape, generator=self.gen)
            logp = torch.distributions.Normal(loc, scale).log_prob(action).sum(-1)
            buf[POLICY_OBS_KEY][:, t], buf[CRITIC_OBS_KEY][:, t] = pobs, cobs
            buf["action"][:, t], buf["action_log_prob"][:, t] = action, logp
            buf["loc"][:, t], buf["scale"][:, t] = loc, scale
            buf["state_value"][:, t] = self.critic_net(cobs)
            td["action"] = action
            stepped, td = env.step_and_maybe_reset(td)
            nxt = stepped["next"]
            buf["reward"][:, t] = nxt["reward"]
            term, trunc = nxt["terminated"], nxt["truncated"]
            buf["terminated"][:, t], buf["truncated"][:, t] = term, trunc
            faults["sim_unstable"] += int(nxt["sim_unstable"].sum())
            faults["nan_action"] += int(nxt["nan_action"].sum())
            rows = trunc.squeeze(-1).nonzero().flatten()
            if rows.numel():  # bootstrap time-outs from the pre-reset observation
                buf["next_value"][rows, t] = self.critic_net(nxt[CRITIC_OBS_KEY][rows])
        self.td = td
        # V(s_{t+1}) inside the rollout is the next step's V(s); after the last step, V(s_T)
        last_value = self.critic_net(td[CRITIC_OBS_KEY])
        inner = ~(buf["terminated"] | buf["truncated"])[:, :-1]
        buf["next_value"][:, :-1] = torch.where(inner, buf["state_value"][:, 1:], buf["next_value"][:, :-1])
        last_done = (buf["terminated"] | buf["truncated"])[:, -1]
        buf["next_value"][:, -1] = torch.where(last_done, buf["next_value"][:, -1], last_value)
        collect_s = time.perf_counter() - t0
        rollout = TensorDict(buf, batch_size=[n, T])
        return rollout, {"collect_s": collect_s, **faults}

    # --- update -------------------------------------------------------------------------
    def update(self, rollout: TensorDict, iteration: int | None = None) -> dict:
        cfg = self.cfg
        t0 = time.perf_counter()
        if cfg.lr_schedule == "decay" and iteration is not None:
            self.learning_rate = cfg.lr_at(iteration)
            for g in self.optimizer.param_groups:
                g["lr"] = self.learning_rate
            if cfg.entropy_final is not None and cfg.entropy_coef > 0:
                self.loss.entropy_coeff.fill_(cfg.entropy_at(iteration))
        with torch.no_grad():
            adv, target = compute_gae(
                rollout["state_value"], rollout["next_value"], rollout["reward"],
                rollout["terminated"], rollout["truncated"], cfg.gamma, cfg.lam,
            )  # fmt: skip
        rollout["advantage"], rollout["value_target"] = adv, target
        flat = rollout.reshape(-1)
        n = flat.shape[0]
        mb_size = max(1, n // cfg.minibatches)
        sums = {"loss_policy": 0.0, "loss_value": 0.0, "loss_entropy": 0.0, "entropy": 0.0,
                "approx_kl": 0.0, "clip_fraction": 0.0}  # fmt: skip
        count = 0
        for _ in range(cfg.epochs):
            perm = torch.randperm(n, generator=self.gen)
            for i in range(cfg.minibatches):
                mb = flat[perm[i * mb_size : (i + 1) * mb_size]]
                if self.dist.active:
                    mb["advantage"] = self.dist.standardize(mb["advantage"], torch.finfo(torch.float).resolution)
                out = self.loss(mb)
                loss = out["loss_objective"] + out["loss_critic"]
                if "loss_entropy" in out.keys():
                    loss = loss + out["loss_entropy"]
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.dist.average_gradients(self.params)  # before the clip: one norm for all ranks
                torch.nn.utils.clip_grad_norm_(self.params, cfg.max_grad_norm)
                if cfg.lr_schedule == "adaptive":
                    with torch.no_grad():
                        loc, scale = self.actor_net(mb[POLICY_OBS_KEY])
                        kl = self.dist.mean_float(gaussian_kl(mb["loc"], mb["scale"], loc, scale).item())
                    self.learning_rate = adaptive_kl_lr(
                        self.learning_rate, kl, cfg.desired_kl, cfg.lr_min, cfg.lr_max
                    )
                    for g in self.optimizer.param_groups:
                        g["lr"] = self.learning_rate
                self.optimizer.step()
                self._cap_std()
                sums["loss_policy"] += out["loss_objective"].item()
                sums["loss_value"] += out["loss_critic"].item()
                if "loss_entropy" in out.keys():
                    sums["loss_entropy"] += out["loss_entropy"].item()
                if "entropy" in out.keys():  # absent when entropy_coef is 0
                    sums["entropy"] += out["entropy"].item()
                sums["approx_kl"] += out["kl_approx"].item()
                sums["clip_fraction"] += out["clip_fraction"].item()
                count += 1
        # the observation statistics stayed fixed while training on the rollout that used
        # them (so old and new log-probs compare like with like); now they absorb it
        if cfg.normalize_obs:
            self.actor_net.norm.update(flat[POLICY_OBS_KEY], self.dist.moments)
            self.critic_net.norm.update(flat[CRITIC_OBS_KEY], self.dist.moments)
        metrics = {k: v / count for k, v in sums.items()}
        ret, val = flat["value_target"].flatten(), flat["state_value"].flatten()
        var = ret.var()
        metrics["explained_variance"] = float(1.0 - (ret - val).var() / var) if var > 0 else 0.0
        metrics["learning_rate"] = self.learning_rate
        if cfg.entropy_final is not None and iteration is not None:  # only where it anneals
            metrics["entropy_coef"] = cfg.entropy_at(iteration)
        metrics["action_std"] = float(self.actor_net.log_std.detach().exp().mean())
        metrics["step_reward_mean"] = float(rollout["reward"].mean())
        metrics["update_s"] = time.perf_counter() - t0
        return metrics

    # --- state --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "actor": self.actor_net.state_dict(),
            "critic": self.critic_net.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "learning_rate": self.learning_rate,
            "gen": self.gen.get_state(),
            "td": None if self.td is None else self.td.clone(),
        }

    def load_state_dict(self, state: dict, *, weights_only: bool = False) -> None:
        self.actor_net.load_state_dict(state["actor"])
        self.critic_net.load_state_dict(state["critic"])
        self._cap_std()
        self._set_std_floor()
        if weights_only:
            return
        self.optimizer.load_state_dict(state["optimizer"])
        self.learning_rate = state["learning_rate"]
        for g in self.optimizer.param_groups:
            g["lr"] = self.learning_rate
        self.gen.set_state(state["gen"])
        td = state["td"]
        if td is not None and POLICY_OBS_KEY not in td.keys():  # format 1: groups were concatenated later
            for keys, out in ((self.policy_keys, POLICY_OBS_KEY), (self.critic_keys, CRITIC_OBS_KEY)):
                td[out] = concat_obs(td, keys)
        self.td = td
