"""Each config field declares its domain once, beside its default, and one validator checks them.

    num_envs: int = num(1024, ge=1)
    gamma: float = num(0.99, ge=0.0, le=1.0)
    lin_vel_x: tuple[float, float] = pair((-0.6, 1.0))           # low <= high
    sampling: str = choice("paper", ("paper", "max", "uniform"))

``validate(cfg)`` walks a composed config (``to_typed`` calls it) and raises one line naming
the key, the value and what is allowed, before anything is built. Every numeric value must be
finite. ``tests/unit/test_config_domains.py`` fails for a numeric field without a domain and
tries an out-of-domain value of each through the command line.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Domain:
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    ordered: bool = False  # a (low, high) pair with low <= high
    choices: tuple | None = None
    nonempty: bool = False  # a list that must hold at least one value

    def describe(self) -> str:
        if self.choices is not None:
            return f"one of {list(self.choices)}"
        parts = [f"{op} {v}" for op, v in ((">=", self.ge), (">", self.gt), ("<=", self.le), ("<", self.lt)) if v is not None]
        text = "a finite number" + (" " + " and ".join(parts) if parts else "")
        if self.ordered:
            text = f"[low, high] with low <= high, each {text}"
        return text

    def _scalar_ok(self, v) -> bool:
        if self.choices is not None:
            return v in self.choices
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return False
        return not ((self.ge is not None and v < self.ge) or (self.gt is not None and v <= self.gt)
                    or (self.le is not None and v > self.le) or (self.lt is not None and v >= self.lt))  # fmt: skip

    def problem(self, value) -> str | None:
        """None if ``value`` is in the domain, else what is allowed."""
        if value is None:
            return None  # Optional fields: None is their "off" (the type says whether it is allowed)
        if isinstance(value, dict):
            values = list(value.values())
        elif isinstance(value, (list, tuple)):
            values = list(value)
            if self.nonempty and not values:
                return "a non-empty list of " + self.describe()
        else:
            values = [value]
        if not all(self._scalar_ok(v) for v in values):
            return self.describe()
        if self.ordered and (len(values) != 2 or values[0] > values[1]):
            return self.describe()
        return None

    def bad_value(self, default):
        """A value outside the domain (for the test that tries each field)."""
        if self.choices is not None:
            return "no_such_choice"
        if self.ordered:
            lo, hi = default
            return (hi + 1.0, lo) if lo == hi else (hi, lo)
        if self.ge is not None:
            bad = self.ge - 1
        elif self.gt is not None:
            bad = self.gt - 1
        elif self.le is not None:
            bad = self.le + 1
        elif self.lt is not None:
            bad = self.lt + 1
        else:
            bad = math.inf
        if isinstance(default, (list, tuple)):
            return [bad] * max(1, len(default))
        if isinstance(default, dict):
            return {"x": bad}
        return int(bad) if isinstance(default, int) and math.isfinite(bad) else bad


def _field(default, domain: Domain, default_factory=None):
    meta = {"domain": domain}
    if default_factory is not None:
        return field(default_factory=default_factory, metadata=meta)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: type(d)(d), metadata=meta)
    return field(default=default, metadata=meta)


def num(default=dataclasses.MISSING, *, ge=None, gt=None, le=None, lt=None, nonempty=False, default_factory=None):
    """A number (or each number of a list / dict) in [ge | gt, le | lt]."""
    return _field(default, Domain(ge=ge, gt=gt, le=le, lt=lt, nonempty=nonempty), default_factory)


def pair(default, *, ge=None, gt=None, le=None, lt=None):
    """A (low, high) range: both in the bounds, low <= high."""
    return _field(default, Domain(ge=ge, gt=gt, le=le, lt=lt, ordered=True))


def choice(default, choices: tuple):
    return _field(default, Domain(choices=tuple(choices)))


def domain_of(f: dataclasses.Field) -> Domain | None:
    return f.metadata.get("domain")


def validate(obj: Any, prefix: str = "") -> None:
    """Check every field with a domain in ``obj`` (a dataclass instance), recursively through
    nested dataclasses and lists / dicts of them. Raises ``ValueError`` on the first problem."""
    if not dataclasses.is_dataclass(obj):
        return
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        key = f"{prefix}{f.name}"
        d = domain_of(f)
        if d is not None:
            problem = d.problem(value)
            if problem:
                raise ValueError(f"{key}={_show(value)}: must be {problem}")
        if dataclasses.is_dataclass(value):
            validate(value, key + ".")
        elif isinstance(value, dict):
            for k, v in value.items():
                validate(v, f"{key}.{k}.")
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                validate(v, f"{key}[{i}].")


def _show(value) -> str:
    if isinstance(value, tuple):
        value = list(value)
    return repr(value)
