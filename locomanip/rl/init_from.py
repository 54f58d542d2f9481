"""``init_from=<checkpoint>``: start a fresh run from a trained policy whose observations differ.

A new input (say the squat extension's ``height_command`` on the shipped lower policy) is
usually the reason a trained policy cannot be resumed: the first layers no longer fit. Here the
actor's and the critic's weights are copied input key by input key: a key both runs have keeps
its first-layer columns and its normaliser statistics, a key only this run has gets zero
columns (and the statistics this run's warm start measured), a key only the checkpoint had is
dropped. With no key dropped, the run starts with exactly the checkpoint's actions and values.
The rest of the networks (hidden layers, action head, log-std) must match in shape and is
copied. Nothing else is taken: optimiser, counters, env state and RNG start fresh, as in a
new run (``resume=`` is the way to continue one).
"""

from __future__ import annotations

import torch

from locomanip.rl.checkpoint import CheckpointError


def _slices(keys: list[str], dims: list[int]) -> dict[str, slice]:
    out, start = {}, 0
    for k, d in zip(keys, dims, strict=True):
        out[k] = slice(start, start + d)
        start += d
    return out


def _expand_net(new: dict, old: dict, new_keys, new_dims, old_keys, old_dims, what: str) -> list[str]:
    """Write ``old``'s tensors into ``new`` (both state dicts), mapping the first layer and the
    normaliser by input key. Returns the keys copied, added and dropped, as text."""
    ns, os_ = _slices(new_keys, new_dims), _slices(old_keys, old_dims)
    for k in set(ns) & set(os_):
        if ns[k].stop - ns[k].start != os_[k].stop - os_[k].start:
            raise CheckpointError(f"init_from: {what} input {k!r} has {os_[k].stop - os_[k].start} values in the "
                                  f"checkpoint and {ns[k].stop - ns[k].start} in this run")  # fmt: skip
    first = "mlp.0.weight"
    for name, tensor in old.items():
        if name not in new:
            raise CheckpointError(f"init_from: {what} tensor {name!r} is not in this run's network")
        if name == first or (name.startswith("norm.") and name != "norm.count"):
            continue  # mapped by input key below (std_floor: the config's, set by the caller)
        if new[name].shape != tensor.shape:
            raise CheckpointError(f"init_from: {what} tensor {name!r} is {tuple(tensor.shape)} in the checkpoint "
                                  f"and {tuple(new[name].shape)} in this run (hidden sizes and actions must match)")  # fmt: skip
        new[name] = tensor.clone()
    w = torch.zeros_like(new[first])
    for k in set(ns) & set(os_):
        w[:, ns[k]] = old[first][:, os_[k]]
        for stat in ("norm.mean", "norm.var"):
            if stat in old:
                new[stat][ns[k]] = old[stat][os_[k]]
    new[first] = w
    added, dropped = [k for k in new_keys if k not in os_], [k for k in old_keys if k not in ns]
    return [f"{what}: kept {len(ns) - len(added)} inputs, added (zero weights) {added}, dropped {dropped}"]


def load_expanded(ppo, ckpt: dict) -> list[str]:
    """Load ``ckpt``'s actor and critic into ``ppo`` (a fresh ``PPO``) key by key (module doc).
    Returns one line per network for the run's log."""
    if ckpt["act_dim"] != ppo.num_actions:
        raise CheckpointError(f"init_from: checkpoint {ckpt.get('path')!r} has {ckpt['act_dim']} actions, "
                              f"this run {ppo.num_actions}")  # fmt: skip
    theirs = ckpt["obs_dims"]
    if "policy_keys" not in theirs:
        raise CheckpointError(f"init_from: checkpoint {ckpt.get('path')!r} does not name its input keys "
                              "(saved before obs_dims had them)")  # fmt: skip
    lines = []
    for net, what, keys, group in ((ppo.actor_net, "actor", ppo.policy_keys, "policy"),
                                   (ppo.critic_net, "critic", ppo.critic_keys, "critic")):  # fmt: skip
        state = {k: v.clone() for k, v in net.state_dict().items()}
        lines += _expand_net(state, ckpt["ppo"][what], keys, ppo.obs_dims[group],
                             theirs[f"{group}_keys"], theirs[group], what)  # fmt: skip
        net.load_state_dict(state)
    ppo._cap_std()
    ppo._set_std_floor()
    return lines
