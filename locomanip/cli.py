"""One-line errors for every command-line entry point.

A user's mistake (a bad key, a missing checkpoint, a wrong stage) prints one line on stderr,
``<prog>: error: <message>``, and exits with 2; the traceback stays available with
``HYDRA_FULL_ERROR=1``, the switch Hydra users already know.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

_USER_FULL_ERROR = os.environ.get("HYDRA_FULL_ERROR") == "1"


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line, with the causes Hydra wraps its reason in."""
    parts: list[str] = []
    while exc is not None:
        text = " ".join(str(exc).split())
        if text and text not in parts:
            parts.append(text)
        exc = exc.__cause__ if type(exc).__module__.startswith("hydra") else None
    return ": ".join(parts) or "unknown error"


def run_cli(fn: Callable[[], object], prog: str) -> object:
    if not _USER_FULL_ERROR:
        os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra then raises instead of printing its own report
    try:
        return fn()
    except (SystemExit, KeyboardInterrupt):
        raise
    except Exception as exc:
        if _USER_FULL_ERROR:
            raise
        print(f"{prog}: error: {one_line(exc)} (HYDRA_FULL_ERROR=1 shows the traceback)", file=sys.stderr)
        sys.exit(2)
