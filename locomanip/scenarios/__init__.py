"""The whole-body scenarios of the paper (Sec. IV-C) as objects, one file each, in a registry.

Each scenario (``base.Scenario``) provides ``commands(t)``, ``events(t)``, ``measures(trace)``
and ``plot``; ``training.run`` plays it on the training env, ``locomanip.deploy.sim2sim`` on the
ONNX controller. ``python -m locomanip.scenario <name>`` is the command line.
"""

from __future__ import annotations

from locomanip.scenarios.base import Commands, Event, Scenario
from locomanip.scenarios.cart import CartPull, CartPush
from locomanip.scenarios.letters import Letters
from locomanip.scenarios.payload import Payload
from locomanip.scenarios.squat import Squat
from locomanip.scenarios.walk import Stand, Walk

REGISTRY: dict[str, type[Scenario]] = {c.name: c for c in (Walk, Payload, Letters, CartPush, CartPull, Squat)}
DEPLOY_ONLY: dict[str, type[Scenario]] = {"stand": Stand}  # sim-to-sim's quiet case


def make(name: str, **params) -> Scenario:
    """The scenario ``name`` with ``params`` (None values are left at the scenario's defaults)."""
    cls = REGISTRY.get(name) or DEPLOY_ONLY.get(name)
    if cls is None:
        raise ValueError(f"scenario {name!r} unknown; allowed: {sorted(REGISTRY)}")
    return cls(**{k: v for k, v in params.items() if v is not None})


__all__ = ["REGISTRY", "Commands", "Event", "Scenario", "make"]
