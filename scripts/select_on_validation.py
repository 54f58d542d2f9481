"""Compare candidate checkpoints of one role on the benchmark's validation seeds (never the test
seeds the chosen one is then reported on; docs/benchmark.md), and write one table.

    python scripts/select_on_validation.py out=<dir> role=lower groups=lower_dr,lower tier=quick \
        candidates=pretrained:lower,runs/lower/<run>/checkpoints/iter_006600.pt,... [seeds=1001,1002] \
        [threads=1]

Each candidate runs ``python -m locomanip.benchmark split=validation tier=<tier> <role>=<candidate>
measures=[<every measure of the groups>] out=<dir>/<n> [threads=<n>]``; ``<dir>/selection.json`` holds every
candidate's rows (mean, ci95, gate, pass) and ``<dir>/selection.md`` the table. A killed
comparison reuses each candidate's finished records (the benchmark's own resume).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from locomanip.benchmark.run import main as benchmark


def parse(argv: list[str]) -> dict:
    args = dict(a.split("=", 1) for a in argv)
    missing = {"out", "role", "groups", "candidates"} - set(args)
    if missing:
        raise SystemExit(f"missing {sorted(missing)}\n{__doc__}")
    unknown = set(args) - {"out", "role", "groups", "candidates", "tier", "seeds", "threads"}
    if unknown:
        raise SystemExit(f"unknown keys {sorted(unknown)}; allowed: out, role, groups, candidates, tier, seeds, threads")
    return {"out": Path(args["out"]), "role": args["role"], "groups": args["groups"].split(","),
            "candidates": args["candidates"].split(","), "tier": args.get("tier", "quick"),
            "seeds": args.get("seeds"), "threads": args.get("threads")}  # fmt: skip


def measures_of(groups: list[str]) -> list[str]:
    table = yaml.safe_load((REPO / "conf/benchmark/measures.yaml").read_text())["measures"]
    names = [m for m, row in table.items() if row["group"] in groups]
    if not names:
        raise SystemExit(f"groups={groups}: no measure has one of these groups")
    return names


def cell(row: dict) -> str:
    lo, hi = row["ci95"]
    flag = "" if row.get("pass") is None else (" ✓" if row["pass"] else " ✗")
    return f"{row['mean']:.4g} [{lo:.4g}, {hi:.4g}]{flag}"


def main(argv: list[str]) -> dict:
    a = parse(argv)
    names = measures_of(a["groups"])
    results = {}
    for i, cand in enumerate(a["candidates"]):
        out = a["out"] / f"{i}"
        extra = [f"seeds=[{a['seeds']}]"] if a["seeds"] else []  # validation seeds only (1001, ...)
        extra += [f"threads={a['threads']}"] if a["threads"] else []
        r = benchmark(["split=validation", f"tier={a['tier']}", f"{a['role']}={cand}",
                       f"measures=[{','.join(names)}]", f"out={out}", *extra])  # fmt: skip
        results[cand] = {"seeds": r["seeds"], "sha256": r["policies"][a["role"]]["sha256"],
                         "measures": {m: r["measures"][m] for m in names}}  # fmt: skip
    a["out"].mkdir(parents=True, exist_ok=True)
    (a["out"] / "selection.json").write_text(json.dumps({"tier": a["tier"], "split": "validation", "role": a["role"],
                                                           "command": "python scripts/select_on_validation.py " + " ".join(argv),
                                                           "candidates": results}, indent=1))  # fmt: skip
    lines = ["| measure | " + " | ".join(f"`{c}`" for c in results) + " |", "|---|" + "---|" * len(results)]
    for m in names:
        lines.append(f"| `{m}` | " + " | ".join(cell(results[c]["measures"][m]) for c in results) + " |")
    (a["out"] / "selection.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return results


if __name__ == "__main__":
    main(sys.argv[1:])
