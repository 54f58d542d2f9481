"""``benchmark.md``: the rows of a ``benchmark.json`` as one table, in the measures file's order."""

from __future__ import annotations

import math

SCALE = {"m": (100.0, "cm"), "fraction": (100.0, "%")}  # shown in the unit a reader thinks in


def fmt(v, unit: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    k, _ = SCALE.get(unit, (1.0, unit))
    x = v * k
    return f"{x:.3g}" if abs(x) < 100 else f"{x:.0f}"


def shown_unit(unit: str) -> str:
    return SCALE.get(unit, (1.0, unit))[1]


def gate_text(gate: dict | None, unit: str) -> str:
    if gate is None:
        return "reported"
    v = gate["value"]
    if gate["op"] == "between":
        return f"{fmt(v[0], unit)}–{fmt(v[1], unit)}"
    if gate["op"] == "==":
        return f"= {fmt(v, unit)} in every seed"
    return f"{'≤' if gate['op'] == '<=' else '≥'} {fmt(v, unit)}"


def row_line(name: str, r: dict) -> str:
    u = r["unit"]
    ci = f"[{fmt(r['ci95'][0], u)}, {fmt(r['ci95'][1], u)}]"
    status = "–" if r["pass"] is None else ("pass" if r["pass"] else "FAIL")
    margin = "" if r.get("margin") is None else fmt(r["margin"], u)
    n = f"{r['n']}" + (f" ({r['n_missing']} missing)" if r.get("n_missing") else "")
    return (f"| `{name}` | {shown_unit(u)} | {fmt(r['mean'], u)} | {ci} | {fmt(r['min'], u)} – {fmt(r['max'], u)} | {n} "
            f"| {fmt(r['paper'], u)} | {gate_text(r['gate'], u)} | {status} | {margin} |")


def markdown(result: dict) -> str:
    rows = result["measures"]
    gated = [r for r in rows.values() if r["gate"] is not None]
    lines = [f"# Benchmark, tier {result['tier']} ({result['split']} seeds {result['seeds']})", "",
             f"`{result.get('command', 'python -m locomanip.benchmark')}`", "",
             f"{sum(bool(r['pass']) for r in gated)} of {len(gated)} gates pass at the unfavourable end of the "
             "95 % interval (Student t over seeds). Margin: how far that end clears (+) or misses (−) the gate.", "",
             "| measure | unit | mean | 95 % interval | min – max | n | paper | gate | | margin |",
             "|---|---|---:|---|---|---:|---:|---|---|---:|"]  # fmt: skip
    lines += [row_line(k, r) for k, r in rows.items()]
    lines += ["", "Policies:", ""]
    lines += [f"- {role}: `{p['ref']}` ({p['path']}, sha256 {p['sha256'][:12]})" for role, p in result["policies"].items()]
    return "\n".join(lines) + "\n"
