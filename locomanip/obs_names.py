"""Observation key names that training and the robot side must agree on, in one plain module
(no torch, no Hydra) so both ``transforms`` and ``deploy`` import it from below."""

from __future__ import annotations

# a <key>_history input is <key> over the last stage.obs_history_frames steps, oldest first
HISTORY_SUFFIX = "_history"


def history_base(key: str) -> str | None:
    """``"joint_vel_history"`` -> ``"joint_vel"``; a key that is not a history -> None."""
    return key[: -len(HISTORY_SUFFIX)] if key.endswith(HISTORY_SUFFIX) and len(key) > len(HISTORY_SUFFIX) else None
