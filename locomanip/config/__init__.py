"""Configuration: the typed schemas (``schema``), their value domains (``domain``) and the stage
registry (``registry``). Composing ``conf/`` into a typed ``Config`` needs the stages, so it lives
a layer up, in ``locomanip.factory`` (``compose``, ``to_typed``)."""

from __future__ import annotations

from pathlib import Path

from locomanip.config.schema import Config

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"

__all__ = ["CONF_DIR", "Config"]
