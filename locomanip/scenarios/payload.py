"""``payload``: standing, a ``mass_kg`` (4 kg) payload appears on the left palm at 4 s; each
hand's height drop from before the load to the end, with the delta and at a^h = 0."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from locomanip.scenarios import measures
from locomanip.scenarios.base import Commands, Event, Scenario

ATTACH_S = 4.0


@dataclass
class Payload(Scenario):
    name: ClassVar[str] = "payload"
    keys: ClassVar[tuple[str, ...]] = ("delta", "duration_s", "mass_kg")
    duration_s: float = 12.0
    mass_kg: float = 4.0

    def commands(self, t_s: float) -> Commands:
        return Commands()

    def events(self, t_s: float, dt_s: float) -> list[Event]:
        return [Event("payload", mass_kg=self.mass_kg, hand="left")] if abs(t_s - ATTACH_S) < dt_s / 2 else []

    def header(self) -> dict:
        return {"scenario": self.name, "mass_kg": self.mass_kg, "hand": "left", "attached_at_s": ATTACH_S, "seed": self.seed}

    def measures(self, tr: dict) -> dict:
        drops = measures.hand_drops(tr["t"], tr["hand_z"], ATTACH_S, self.duration_s)
        return {"hand_height_drop_m": float(drops[0]), "hand_height_drop_right_m": float(drops[1]),
                "hand_height_drop_worst_m": float(np.max(np.abs(drops)))}  # fmt: skip
