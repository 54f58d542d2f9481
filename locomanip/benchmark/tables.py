"""The tables of README.md and docs/results.md, generated from a committed ``benchmark.json``.

    python -m locomanip.benchmark.tables [docs/data/benchmark/full.json]

Each table sits between ``<!-- benchmark:<name> -->`` and ``<!-- /benchmark:<name> -->`` and is
rewritten whole, so a number typed by hand cannot drift from what was measured;
``tests/unit/test_benchmark_tables.py`` fails when a committed table is stale.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from locomanip.benchmark.report import fmt, gate_text, shown_unit

ROOT = Path(__file__).resolve().parents[2]
FULL = ROOT / "docs" / "data" / "benchmark" / "full.json"
MANIFEST = ROOT / "locomanip" / "pretrained" / "manifest.json"
# the README's rows: each shipped policy with the measures that show what it is for
POLICY_ROWS = {
    "upper": ("upper_position_error_m", "upper_orientation_error_rad"),
    "upper_precise": ("letters_rms_worst_m",),
    "lower": ("lower_f0_lin_vel_error_mps_dr", "lower_f0_fall_rate_dr", "lower_f40_lin_vel_error_mps_dr"),
    "lower_squat": ("squat_trained_lower_torso_drop_m",),
    "delta": ("walk_oscillation_worst_m", "walk_reduction_worst_vs_torso_frame", "cart_push_displacement_10s_m",
              "squat_hand_height_error_worst_m"),
}  # fmt: skip


def _value(name: str, r: dict) -> str:
    u = r["unit"]
    mark = "" if r["pass"] is None else (" ✓" if r["pass"] else " ✗")
    return f"`{name}` {fmt(r['mean'], u)} [{fmt(r['ci95'][0], u)}, {fmt(r['ci95'][1], u)}] {shown_unit(u)}{mark}"


def policies_table(result: dict, manifest: dict) -> str:
    rows = ["| policy | stage | env steps | measured (mean [95 % interval], ✓/✗ its gate) |", "|---|---|---:|---|"]
    for name, measures in POLICY_ROWS.items():
        p = manifest["policies"].get(name, {})
        vals = "; ".join(_value(m, result["measures"][m]) for m in measures if m in result["measures"])
        rows.append(f"| `pretrained:{name}` | {p.get('stage', '?')} | {p.get('env_steps', 0):,} | {vals} |")
    gated = [r for r in result["measures"].values() if r["gate"] is not None]
    rows += ["", f"Tier {result['tier']}, test seeds {result['seeds'][0]}–{result['seeds'][-1]}: "
             f"{sum(bool(r['pass']) for r in gated)} of {len(gated)} gates hold at the unfavourable end of the interval "
             "([docs/results.md](docs/results.md) has every row)."]  # fmt: skip
    return "\n".join(rows)


def headline_table(result: dict, manifest: dict | None = None) -> str:
    rows = ["| measure | mean | 95 % interval | unit | paper | gate | holds | margin |", "|---|---:|---|---|---:|---|---|---:|"]
    for name, r in result["measures"].items():
        u = r["unit"]
        holds = "–" if r["pass"] is None else ("yes" if r["pass"] else "**no**")
        margin = "" if r.get("margin") is None else fmt(r["margin"], u)
        rows.append(f"| `{name}` | {fmt(r['mean'], u)} | [{fmt(r['ci95'][0], u)}, {fmt(r['ci95'][1], u)}] | {shown_unit(u)} "
                    f"| {fmt(r['paper'], u)} | {gate_text(r['gate'], u)} | {holds} | {margin} |")  # fmt: skip
    return "\n".join(rows)


TABLES = {"README.md": {"policies": policies_table}, "docs/results.md": {"headline": headline_table}}


def render(text: str, name: str, body: str) -> str:
    pat = re.compile(rf"(<!-- benchmark:{name} -->\n)(?:.*?\n)?(<!-- /benchmark:{name} -->)", re.S)
    if not pat.search(text):
        raise ValueError(f"no <!-- benchmark:{name} --> ... <!-- /benchmark:{name} --> block")
    return pat.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)


def rendered(path: str, result: dict, manifest: dict) -> str:
    text = (ROOT / path).read_text()
    for name, fn in TABLES[path].items():
        body = fn(result, manifest)
        text = render(text, name, body)
    return text


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    result = json.loads(Path(argv[0] if argv else FULL).read_text())
    manifest = json.loads(MANIFEST.read_text())
    for path in TABLES:
        (ROOT / path).write_text(rendered(path, result, manifest))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
