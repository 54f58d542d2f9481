"""Arguments of the commands that are not training (scenario, sim2sim, export, deploy bench):
Hydra overrides composed against a dataclass schema, as train and eval compose ``conf/``.

An unknown key, a value of the wrong type or outside its domain (``config/domain.py``) fails
with one line before any work starts; a bare word is read as the command's positional argument
(``scenario walk``) where it has one, and refused otherwise with the ``key=value`` it may mean.
"""

from __future__ import annotations

import dataclasses


def parse(prog: str, schema: type, argv: list[str], positional: str | None = None):
    """``schema`` (a dataclass) filled from ``argv`` (``key=value`` Hydra overrides)."""
    from hydra import compose, initialize
    from hydra.core.config_store import ConfigStore
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from locomanip.config.domain import validate

    argv = list(argv)
    keys = [f.name for f in dataclasses.fields(schema)]
    if positional is not None and argv and "=" not in argv[0]:
        argv[0] = f"{positional}={argv[0]}"
    bare = [a for a in argv if "=" not in a]
    if bare:
        hint = f"; did you mean {keys[0]}={bare[0]}?" if keys else ""
        raise ValueError(f"{prog}: arguments are key=value, got {bare}{hint} (keys: {keys})")
    unknown = sorted({a.split("=", 1)[0].lstrip("+~") for a in argv} - set(keys))
    if unknown:
        raise ValueError(f"{prog}: unknown keys {unknown}; allowed: {keys}")
    name = f"_args_{schema.__module__}.{schema.__qualname__}"
    ConfigStore.instance().store(name=name, node=schema)
    GlobalHydra.instance().clear()
    try:
        with initialize(version_base="1.3", config_path=None):
            cfg = compose(config_name=name, overrides=argv)
    finally:
        GlobalHydra.instance().clear()
    obj = OmegaConf.to_object(cfg)
    validate(obj)
    return obj


def given(obj) -> dict:
    """The fields of a parsed schema that are set (not None), as a dict."""
    return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}
