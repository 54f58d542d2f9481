"""locomanip: kinematics-aware multi-policy RL for force-capable G1 loco-manipulation."""

__version__ = "0.1.0"


def make_env(stage: str, num_envs: int = 64, **overrides):
    """See ``locomanip.factory.make_env``."""
    from locomanip.factory import make_env as _make_env

    return _make_env(stage, num_envs, **overrides)


__all__ = ["__version__", "make_env"]
