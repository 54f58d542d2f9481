"""Actor and critic networks, running observation normalisation, and their TorchRL wrappers."""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import IndependentNormal, ProbabilisticActor, ValueOperator

ACTIVATIONS = {"elu": nn.ELU, "relu": nn.ReLU, "tanh": nn.Tanh, "silu": nn.SiLU}

from locomanip.transforms.obs_groups import CRITIC_OBS_KEY, POLICY_OBS_KEY


class RunningNorm(nn.Module):
    """Per-feature running mean/variance (Chan et al. parallel update); statistics are
    buffers, so they live in the state dict, the checkpoint and the exported policy.

    Inputs are divided by ``std + eps`` with ``eps = 1e-2`` (rsl_rl's EmpiricalNormalization),
    not by ``sqrt(var + 1e-8)``: many inputs are constant over the first observations
    (velocities, the last action and zero-default joints at reset), and with a 1e-4 scale
    the first move of such an input is multiplied by 1e4 and clips at +-10. That put 60 % of
    the upper stage's inputs at the clip in iteration 0 (KL 0.076, the KL rule then dropped
    the learning rate to its floor at once).

    ``std_floor`` [dim] (0 = none) bounds the divisor from below, in the input's units: for
    inputs that are constant for a long stretch of training and then start to move (the lower
    stage's f*, 0 N until the curriculum's first raise). After 70 M samples at 0 N, the running
    statistics barely move, so 2 N read as +10 (the clip) for millions of steps after, and
    so did every larger force."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-2) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(0.0))
        self.register_buffer("std_floor", torch.zeros(dim))
        self.clip, self.eps = clip, eps

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        # checkpoints from before std_floor: no floor (what they were trained with)
        state_dict.setdefault(prefix + "std_floor", torch.zeros_like(self.std_floor))
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    @torch.no_grad()
    def update(self, x: torch.Tensor, moments=None) -> None:  # x [B, dim]
        """Absorb the rows of ``x``; ``moments(x) -> (count, mean, var)`` replaces this
        process's own ``batch_moments`` (data-parallel training passes the moments over every
        rank's rows)."""
        n, batch_mean, batch_var = (moments or batch_moments)(x)
        if n == 0:
            return
        total, mean, var = combine_moments(self.count, self.mean, self.var, n, batch_mean, batch_var)
        self.mean.copy_(mean)
        self.var.copy_(var)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        std = torch.maximum(torch.sqrt(self.var), self.std_floor)
        return ((x - self.mean) / (std + self.eps)).clamp(-self.clip, self.clip)


def batch_moments(x: torch.Tensor) -> tuple[float, torch.Tensor, torch.Tensor]:
    """(count, mean, population variance) per feature of the rows of ``x`` [B, dim] (zeros
    for no rows)."""
    if x.shape[0] == 0:
        return 0.0, x.new_zeros(x.shape[-1]), x.new_zeros(x.shape[-1])
    return float(x.shape[0]), x.mean(0), x.var(0, unbiased=False)


def combine_moments(n_a, mean_a, var_a, n_b, mean_b, var_b):
    """The (count, mean, population variance) of two sets of rows from each one's (Chan et
    al.'s parallel update): the normaliser absorbing a batch, and the ranks' batches joined."""
    total = n_a + n_b
    delta = mean_b - mean_a
    mean = mean_a + delta * (n_b / total)
    m2 = var_a * n_a + var_b * n_b + delta.square() * n_a * n_b / total
    return total, mean, m2 / total


def mlp(in_dim: int, hidden: list[int], out_dim: int, activation: str) -> nn.Sequential:
    if activation not in ACTIVATIONS:
        raise ValueError(f"algo.activation={activation!r}; allowed: {sorted(ACTIVATIONS)}")
    layers: list[nn.Module] = []
    d = in_dim
    for h in hidden:
        layers += [nn.Linear(d, h), ACTIVATIONS[activation]()]
        d = h
    layers.append(nn.Linear(d, out_dim))
    return nn.Sequential(*layers)


class ActorNet(nn.Module):
    """obs -> (loc, scale) of a diagonal Gaussian with a learnable, state-independent std."""

    def __init__(self, obs_dim, act_dim, hidden, activation, init_std, normalize=True):
        super().__init__()
        self.norm = RunningNorm(obs_dim) if normalize else nn.Identity()
        self.mlp = mlp(obs_dim, hidden, act_dim, activation)
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(init_std)))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        loc = self.mlp(self.norm(obs))
        return loc, self.log_std.exp().expand_as(loc)


class CriticNet(nn.Module):
    def __init__(self, obs_dim, hidden, activation, normalize=True):
        super().__init__()
        self.norm = RunningNorm(obs_dim) if normalize else nn.Identity()
        self.mlp = mlp(obs_dim, hidden, 1, activation)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.norm(obs))


def make_actor(net: ActorNet) -> ProbabilisticActor:
    module = TensorDictModule(net, in_keys=[POLICY_OBS_KEY], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module, in_keys=["loc", "scale"], distribution_class=IndependentNormal,
        return_log_prob=True, log_prob_key="action_log_prob",
    )  # fmt: skip


def make_critic(net: CriticNet) -> ValueOperator:
    return ValueOperator(net, in_keys=[CRITIC_OBS_KEY], out_keys=["state_value"])


def gaussian_kl(loc_old, scale_old, loc_new, scale_new) -> torch.Tensor:
    """Mean over the batch of KL(old || new) for diagonal Gaussians (summed over dims)."""
    kl = (
        torch.log(scale_new / scale_old)
        + (scale_old.square() + (loc_old - loc_new).square()) / (2.0 * scale_new.square())
        - 0.5
    )
    return kl.sum(-1).mean()
