"""Observation groups: the policy's and the critic's inputs, concatenated from named keys."""

from __future__ import annotations

from torchrl.envs import CatTensors, Compose

POLICY_OBS_KEY = "policy_obs"
CRITIC_OBS_KEY = "critic_obs"


def observation_groups(policy_keys: list[str], critic_keys: list[str]) -> Compose:
    """Two TorchRL ``CatTensors``, in the order given (``sort=False``: the order is part of a
    trained network's input) and keeping the named keys (other transforms and traces read
    them). The critic's list may hold privileged keys (true base velocity, contact forces,
    q*) that the policy's never does."""
    for group, keys in (("stage.policy_obs", policy_keys), ("stage.critic_obs", critic_keys)):
        if not keys:
            raise ValueError(f"{group} is empty; name at least one observation key")
    return Compose(
        CatTensors(list(policy_keys), POLICY_OBS_KEY, del_keys=False, sort=False),
        CatTensors(list(critic_keys), CRITIC_OBS_KEY, del_keys=False, sort=False),
    )
