"""Which device the env tensors, networks and buffers use, checked before any work starts."""

from __future__ import annotations

import re

import torch


def check_device(device: str, backend: str) -> torch.device:
    """``device`` (``cpu``, ``cuda``, ``cuda:<i>``) for ``env.backend``; a clear error names
    the key, the value and what is allowed."""
    if not re.fullmatch(r"cpu|cuda(:\d+)?", str(device)):
        raise ValueError(f"device={device!r}; allowed: cpu, cuda, cuda:<index>")
    dev = torch.device(device)
    if dev.type == "cuda":
        if backend != "warp":
            raise ValueError(
                f"device={device!r} needs env.backend=warp (env.backend={backend!r} "
                "simulates in host memory); allowed with mjbatch: device=cpu"
            )
        if not torch.cuda.is_available():
            raise ValueError(
                f"device={device!r}, but torch sees no CUDA device "
                "(a CPU-only torch wheel, or no GPU); use device=cpu"
            )
    return dev


def generator(seed: int) -> torch.Generator:
    """A seeded generator on torch's default device (the env's device while it is built)."""
    return torch.Generator(device=torch.get_default_device()).manual_seed(int(seed))
