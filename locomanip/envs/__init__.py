"""The TorchRL environment. The factories that build it for a stage (``make_env``,
``make_training_env``) live in ``locomanip.factory``, a layer above the stages."""

from __future__ import annotations

from locomanip.envs.g1_env import G1Env, NonFiniteActionError

__all__ = ["G1Env", "NonFiniteActionError"]
