"""Open the Rerun viewer on a run's traces: ``python -m locomanip.view <run dir or .rrd>``.

``--print`` only prints the files it would open (for headless machines and tests).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path


def find_recordings(ref: str) -> list[Path]:
    p = Path(ref)
    if p.is_file() and p.suffix == ".rrd":
        return [p]
    if p.is_dir():
        files = sorted(p.rglob("*.rrd"))
        if files:
            return files
        raise SystemExit(f"view: no .rrd files under {str(p)!r}")
    raise SystemExit(f"view: {ref!r} is neither a run folder nor a .rrd file")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    dry = "--print" in args
    args = [a for a in args if a != "--print"]
    if len(args) != 1:
        raise SystemExit("usage: python -m locomanip.view <run dir or .rrd> [--print]")
    files = find_recordings(args[0])
    if dry:
        print("\n".join(str(f) for f in files))
        return 0
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    return subprocess.call([exe, *map(str, files)])


if __name__ == "__main__":
    from locomanip.cli import run_cli

    sys.exit(run_cli(main, "locomanip.view"))
