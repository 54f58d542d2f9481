"""Load a trained actor from a checkpoint for inference: evaluation, a frozen policy inside
another stage's env (``transforms.FrozenPolicyAction``), export."""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import OmegaConf

from locomanip.config.schema import PPOConfig
from locomanip.rl import checkpoint as ckpt_io
from locomanip.rl.models import ActorNet


@dataclass
class LoadedActor:
    net: ActorNet  # obs -> (loc, scale); normaliser statistics inside
    obs_keys: list[str]  # the observation keys it reads, concatenated in this order
    obs_dims: list[int]
    act_dim: int
    stage: str
    checkpoint: str


def algo_config(ckpt: dict) -> PPOConfig:
    saved = OmegaConf.create(ckpt["config_yaml"])
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(PPOConfig), saved.algo))


def orientation_encoding(ckpt: dict) -> str:
    """How the checkpoint's policy encodes orientations (its stage's ``orientation_encoding``;
    checkpoints from before that option read rot6d)."""
    return str(OmegaConf.create(ckpt["config_yaml"]).stage.get("orientation_encoding", "rot6d"))


def load_actor(ref: str | dict, *, frozen: bool = True) -> LoadedActor:
    """``ref``: a run folder, a .pt file, ``pretrained:<name>``, or an already loaded
    checkpoint dict. A frozen actor is in eval mode with ``requires_grad=False``."""
    ckpt = ckpt_io.load(ref) if isinstance(ref, str) else ref
    algo = algo_config(ckpt)
    dims = ckpt["obs_dims"]
    net = ActorNet(sum(dims["policy"]), ckpt["act_dim"], algo.actor_hidden, algo.activation,
                   algo.init_std, algo.normalize_obs)  # fmt: skip
    net.load_state_dict(ckpt["ppo"]["actor"])
    net.eval()
    check_finite(net, ckpt["path"])
    if frozen:
        net.requires_grad_(False)
    return LoadedActor(net, list(dims["policy_keys"]), list(dims["policy"]), int(ckpt["act_dim"]),
                       ckpt["stage"], ckpt["path"])  # fmt: skip


def check_finite(net: ActorNet, where: str) -> None:
    """Refuse a policy whose weights or normaliser statistics hold NaN or inf, or whose action
    at the normaliser's mean observation is not finite: a diverged run evaluates to
    finite-looking errors and exports without a word otherwise."""
    import torch

    bad = [name for name, t in net.state_dict().items() if t.is_floating_point() and not torch.isfinite(t).all()]
    if not bad:
        norm = getattr(net, "norm", None)
        mean = getattr(norm, "mean", None)
        obs = (mean if mean is not None else torch.zeros(net.mlp[0].in_features))[None].float()
        with torch.no_grad():
            if not torch.isfinite(net(obs)[0]).all():
                bad = ["its action at the normaliser's mean observation"]
    if bad:
        raise ckpt_io.CheckpointError(f"policy {where!r} is not finite ({', '.join(bad[:4])}): it cannot be "
                                      "evaluated, exported or run as a frozen policy", fallback=False)  # fmt: skip


def check_obs_dims(actor: LoadedActor, spec, key_map: dict[str, str] | None = None) -> None:
    """Raise unless ``spec`` (an observation spec) holds every key the actor reads, at the
    sizes it was trained with; ``key_map`` renames the actor's keys to the env's."""
    key_map = key_map or {}
    have = []
    for k in actor.obs_keys:
        env_key = key_map.get(k, k)
        if env_key not in spec.keys():
            raise ckpt_io.CheckpointError(
                f"policy {actor.checkpoint!r} reads {env_key!r}, which the env does not provide; "
                f"available: {sorted(spec.keys())}"
            )
        have.append(int(spec[env_key].shape[-1]))
    if have != actor.obs_dims:
        raise ckpt_io.CheckpointError(
            f"policy observation sizes: checkpoint {actor.obs_dims}, env {have} (keys {actor.obs_keys})"
        )
