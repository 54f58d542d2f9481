"""Observation history: ``<key>_history`` is ``<key>`` at this step and the ``frames - 1`` steps
before it, concatenated oldest first (TorchRL ``CatFrames``). After a reset every slot holds the
reset's value (``padding="same"``), so a history never mixes two episodes.

Why a history: the lower policy observes neither its base velocity nor the pushes on its hands;
what a push or a velocity error has done to its joints and IMU over the last steps it can see
(docs/results.md, "What in Table III costs the lower its tracking").

``ObservationHistory`` is ``CatFrames`` with a state that a checkpoint can carry: CatFrames
creates its buffers lazily at the first step, so a freshly built env has nothing to save and
cannot load a saved buffer (its ``state_dict`` raises, and ``load_state_dict`` finds a size-0
buffer). Here a lazy buffer saves nothing and takes the saved shape on load, so a resumed run's
histories continue bit for bit.
"""

from __future__ import annotations

import torch
from torchrl.envs import CatFrames

# the naming rule lives in locomanip/obs_names.py, below both this layer and deploy, which shares it
from locomanip.obs_names import HISTORY_SUFFIX, history_base

__all__ = ["HISTORY_SUFFIX", "ObservationHistory", "history_base", "history_keys", "history_transform"]


def history_keys(keys) -> list[str]:
    """The history keys among ``keys``, in their order, each once."""
    return list(dict.fromkeys(k for k in keys if history_base(k) is not None))


class ObservationHistory(CatFrames):
    """``frames`` steps of each ``in_keys`` entry, written to ``out_keys`` (see the module doc)."""

    def __init__(self, frames: int, in_keys: list[str], out_keys: list[str]) -> None:
        if frames < 2:
            raise ValueError(f"an observation history needs frames >= 2 (this step and one before); got {frames}")
        super().__init__(N=int(frames), dim=-1, in_keys=list(in_keys), out_keys=list(out_keys), padding="same")
        self.frames = int(frames)

    def _save_to_state_dict(self, destination, prefix, keep_vars) -> None:
        for name, buf in self._buffers.items():
            if buf is None or isinstance(buf, torch.nn.parameter.UninitializedBuffer):
                continue  # not stepped yet: nothing to keep
            if name in self._non_persistent_buffers_set:
                continue
            destination[prefix + name] = buf if keep_vars else buf.detach()

    def _load_from_state_dict(self, state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys,
                              error_msgs) -> None:  # fmt: skip
        for name, buf in list(self._buffers.items()):
            saved = state_dict.get(prefix + name)
            if saved is None:
                continue
            if isinstance(buf, torch.nn.parameter.UninitializedBuffer):
                self._buffers[name] = torch.zeros(saved.shape, dtype=saved.dtype)
        super()._load_from_state_dict(state_dict, prefix, local_metadata, False, missing_keys, unexpected_keys,
                                      error_msgs)  # fmt: skip
        # a buffer the checkpoint did not have (saved before the first step) stays lazy
        missing_keys[:] = [k for k in missing_keys if not k.startswith(prefix + "_cat_buffers_")]


def history_transform(frames: int, keys, rename: dict[str, str] | None = None) -> ObservationHistory | None:
    """The transform that provides the history keys among ``keys`` (None if there are none).
    ``rename`` maps a policy's own key to the env's (a frozen policy's ``LOWER_KEYS``): the
    history of ``joint_vel`` is then read from, and written beside, ``rename["joint_vel"]``."""
    hist = history_keys(keys)
    if not hist:
        return None
    rename = rename or {}
    bases = [rename.get(history_base(k), history_base(k)) for k in hist]
    return ObservationHistory(frames, bases, [b + HISTORY_SUFFIX for b in bases])
