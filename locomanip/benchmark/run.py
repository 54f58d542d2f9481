"""``python -m locomanip.benchmark``: every headline measure, over seeds, with intervals and gates.

    python -m locomanip.benchmark [tier=quick|full|smoke] [seeds=[1,2,3]] [split=test|validation]
                                  [measures=[walk_oscillation_worst_m,...]] [out=<dir>]
                                  [upper=<ref>] [lower=<ref>] [delta=<ref>] [upper_precise=<ref>]
                                  [lower_squat=<ref>] [letters=[T,J,L,U,O]] [reuse=<benchmark.json>]
                                  [threads=<n>]

Each measure group (``groups.py``) runs once per seed; its raw values go to
``<out>/raw/<group>_s<seed>.json``, and a run given the same ``out=`` reuses the groups it has
already finished (a killed benchmark resumes). Then ``benchmark.json`` and ``benchmark.md`` hold
one row per measure: the policy and its sha256, n, mean, std, the Student-t 95 % interval, min,
max, the paper's value, the gate and whether it holds at the interval's unfavourable end. The
measures, units, paper values, gates and tiers are in ``conf/benchmark/measures.yaml``; the
protocol (seeds, what they change, how checkpoints are chosen) is in ``docs/benchmark.md``.
Test seeds are 1..N, validation seeds 1001..1000+N: a checkpoint is chosen on validation seeds.
``reuse=<benchmark.json>`` takes a (group, seed) from an earlier benchmark of the same tier and
split whose policies for that group have the same file or weights sha256s (a shipped file reuses
the rows of the run checkpoint it was stripped from), and run over the same frozen policies
(so a new delta re-runs only the delta's groups, and a new upper also re-runs every group whose
lower or delta runs over it); every reused group is named in ``reused`` of the result.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from locomanip.benchmark import stats
from locomanip.benchmark.groups import DEFAULT_LETTERS, GROUPS, ROLES, Context
from locomanip.config.domain import choice, num
from locomanip.log.run_dir import output_dir
from locomanip.rl.checkpoint import FROZEN_KEYS

MEASURES_FILE = Path(__file__).resolve().parents[2] / "conf" / "benchmark" / "measures.yaml"
TIERS = ("smoke", "quick", "full")
SPLITS = {"test": 0, "validation": 1000}  # seed offset
STAGE_OF_ROLE = {"upper": "upper", "upper_precise": "upper", "lower": "lower", "lower_squat": "lower", "delta": "delta"}


@dataclass
class BenchmarkArgs:
    tier: str = choice("quick", TIERS)
    seeds: list[int] | None = None  # default: the tier's count, 1..N (test) or 1001.. (validation)
    split: str = choice("test", tuple(SPLITS))
    measures: list[str] | None = None  # default: all of conf/benchmark/measures.yaml
    letters: list[str] | None = None  # default: every letter of conf/letters.yaml
    out: str | None = None
    upper: str = "pretrained:upper"
    lower: str = "pretrained:lower"
    delta: str = "pretrained:delta"
    upper_precise: str = "pretrained:upper_precise"
    lower_squat: str = "pretrained:lower_squat"
    reuse: str | None = None  # an earlier benchmark.json: its records whose policies match are taken, not re-run
    # torch's and every simulator's thread count; 0: their defaults (every logical CPU). Two
    # benchmarks side by side on two cores each take threads=1 instead of fighting over both.
    threads: int = num(0, ge=0)


def load_spec(path: Path = MEASURES_FILE) -> dict:
    spec = yaml.safe_load(path.read_text())
    for name, m in spec["measures"].items():
        if m["group"] not in GROUPS:
            raise ValueError(f"{path}: measure {name!r} names group {m['group']!r}; groups: {sorted(GROUPS)}")
        gate = m.get("gate")
        if gate is not None and gate["op"] not in stats.GATE_OPS:
            raise ValueError(f"{path}: measure {name!r}: gate op {gate['op']!r}; allowed: {list(stats.GATE_OPS)}")
    return spec


def check_args(a: BenchmarkArgs, spec: dict) -> tuple[list[int], list[str]]:
    """(seeds, measures) of the request, or one line naming the key and what is allowed."""
    known = list(spec["measures"])
    measures = list(a.measures) if a.measures else known
    unknown = [m for m in measures if m not in spec["measures"]]
    if unknown:
        raise ValueError(f"benchmark: measures={unknown} unknown; allowed: {known}")
    if a.seeds is not None:
        bad = [s for s in a.seeds if not isinstance(s, int) or s <= 0]
        if bad or not a.seeds:
            raise ValueError(f"benchmark: seeds={list(a.seeds)}: each seed must be an integer > 0 (seed 0 is the "
                             "nominal model of the single-run commands, not a benchmark seed)")  # fmt: skip
        if len(set(a.seeds)) != len(a.seeds):
            raise ValueError(f"benchmark: seeds={list(a.seeds)} repeats a seed")
        seeds = list(a.seeds)
    else:
        n = spec["tiers"][a.tier]["seeds"]
        seeds = [SPLITS[a.split] + i for i in range(1, n + 1)]
    if a.split == "test" and any(s > 1000 for s in seeds) or a.split == "validation" and any(s <= 1000 for s in seeds):
        raise ValueError(f"benchmark: seeds={seeds} are not all {a.split} seeds (test: 1..1000, validation: > 1000)")
    if a.letters is not None:
        from locomanip.scenarios.letters import letter_shapes

        have = letter_shapes()
        unknown = [x for x in a.letters if x not in have]
        if unknown or not a.letters:
            raise ValueError(f"benchmark: letters={list(a.letters)}: unknown {unknown}; known: {sorted(have)}")
    if a.reuse is not None and not Path(a.reuse).is_file():
        raise ValueError(f"benchmark: reuse={a.reuse!r} is not a file; give an earlier run's benchmark.json")
    return seeds, measures


def reusable(prior: dict, group: str, seed: int, shas: dict, tier: str, split: str, letters: tuple, spec: dict,
             wanted: list[str]) -> dict | None:
    """The values of the ``wanted`` measures of ``group`` at ``seed`` in an earlier
    ``benchmark.json``, or None where that run differs in tier, split, letters or the sha256 of any
    policy the group runs, or lacks one of the values."""
    if prior.get("tier") != tier or prior.get("split") != split or seed not in prior.get("seeds", []):
        return None
    if group == "letters" and tuple(prior.get("letters", DEFAULT_LETTERS)) != letters:
        return None
    if not same_policies(group_key(prior["policies"], ROLES[group]), shas):
        return None
    i = prior["seeds"].index(seed)
    names = [m for m in wanted if spec["measures"][m]["group"] == group]
    vals = {m: prior["measures"][m]["values"][i] for m in names if m in prior["measures"]}
    if len(vals) != len(names) or any(v is None for v in vals.values()):
        return None  # a measure added since, or a seed that failed there: run it
    return vals


def group_key(policies: dict, roles) -> dict[str, str | None]:
    """What a (group, seed) record's values depend on: the sha256 of each of the group's roles,
    the sha256 of what its evaluation reads (``<role>/weights``, ``ship.weights_sha256``; None
    in a benchmark.json written before it was recorded), and the content sha256 of every frozen
    policy those roles run over (``<role>/<field>``, e.g. ``lower/upper_policy``), so a record
    measured over another frozen upper is never reused. A benchmark.json written before the
    frozen policies were recorded gives None for them, so its lower and delta records are run
    again (its upper records, over no frozen policy, match)."""
    key: dict[str, str | None] = {}
    for r in roles:
        rec = policies.get(r, {})
        key[r] = rec.get("sha256")
        key[f"{r}/weights"] = rec.get("weights_sha256")
        frozen = rec.get("frozen")
        for field in FROZEN_KEYS:  # None where the role runs over none (an upper policy)
            key[f"{r}/{field}"] = None if frozen is None else frozen.get(field)
    return key


def same_policies(prior: dict, now: dict) -> bool:
    """Whether an earlier record's ``group_key`` ``prior`` was measured on the policies of
    ``now``: each role the same file or the same weights (a shipped file and the run checkpoint it
    was stripped from), and every frozen policy the same."""
    for k, v in now.items():
        if k.endswith("/weights") or prior.get(k) == v:
            continue
        weights = now.get(f"{k}/weights")
        if weights is not None and prior.get(f"{k}/weights") == weights:
            continue
        return False
    return True


def frozen_of(ckpt: dict) -> dict[str, str]:
    """The content sha256 of each frozen policy the loaded checkpoint ``ckpt`` runs over, resolved
    as its stage resolves them (the pins its run recorded, and the legacy pins)."""
    from locomanip.rl import checkpoint as ckpt_io

    return {field: ckpt_io.policy_sha256(ckpt_io.resolve(ref)) for field, ref in ckpt_io.frozen_refs(ckpt).items()}


def check_policies(a: BenchmarkArgs, roles: set[str]) -> dict[str, dict]:
    """Each role's reference, resolved path, file sha256 and the content sha256 of the frozen
    policies it runs over; a policy of the wrong stage fails in one line naming its key."""
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.ship import weights_sha256

    out = {}
    for role in sorted(roles):
        ref = getattr(a, role)
        ckpt = ckpt_io.require_stage(ref, STAGE_OF_ROLE[role], role)
        path = ckpt_io.resolve(ref)
        shown = path.resolve()
        root = MEASURES_FILE.parents[2]
        shown = shown.relative_to(root) if shown.is_relative_to(root) else shown  # the repo's own files, relative
        out[role] = {"ref": ref, "path": str(shown), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                     "weights_sha256": weights_sha256(ckpt), "frozen": frozen_of(ckpt)}  # fmt: skip
    return out


def run(a: BenchmarkArgs) -> dict:
    spec = load_spec()
    seeds, measures = check_args(a, spec)
    with thread_count(a.threads):
        return _run(a, spec, seeds, measures)


@contextlib.contextmanager
def thread_count(n: int):
    """``threads=n``: torch and every simulator built inside use ``n`` threads, as before after
    (0: leave both as they are)."""
    if not n:
        yield
        return
    import torch

    from locomanip.sim import mjbatch_sim

    before = torch.get_num_threads(), mjbatch_sim.default_threads()
    torch.set_num_threads(n)
    mjbatch_sim.set_default_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before[0])
        mjbatch_sim.set_default_threads(before[1])


def _run(a: BenchmarkArgs, spec: dict, seeds: list[int], measures: list[str]) -> dict:
    groups = sorted({spec["measures"][m]["group"] for m in measures}, key=list(GROUPS).index)
    policies = check_policies(a, {r for g in groups for r in ROLES[g]} | {spec["measures"][m]["policy"] for m in measures})
    tier = spec["tiers"][a.tier]
    out = output_dir(a.out, Path("runs") / "benchmark", "{stamp}_" + a.tier)
    raw_dir = out / "raw"
    raw_dir.mkdir(exist_ok=True)
    scratch = out / "scratch"
    scratch.mkdir(exist_ok=True)
    ctx = Context({k: v["ref"] for k, v in policies.items()}, tier, scratch,
                  letters=tuple(a.letters) if a.letters else DEFAULT_LETTERS)  # fmt: skip
    prior = json.loads(Path(a.reuse).read_text()) if a.reuse else None
    reused: dict[str, list[int]] = {}
    from tqdm import tqdm

    values: dict[str, dict[int, float]] = {m: {} for m in measures}
    wall: dict[str, float] = {}
    jobs = [(g, s) for g in groups for s in seeds]
    for g, s in tqdm(jobs, desc="benchmark", unit="run", file=sys.stderr):
        path = raw_dir / f"{g}_s{s}.json"
        shas = group_key(policies, ROLES[g])
        rec = json.loads(path.read_text()) if path.is_file() else None
        # a record written before one of the group's measures existed is run again, not read as missing
        stale = (rec is None or rec.get("sha256") != shas or rec.get("tier") != a.tier
                 or any(m not in rec["values"] for m in measures if spec["measures"][m]["group"] == g))
        old = reusable(prior, g, s, shas, a.tier, a.split, ctx.letters, spec, measures) if stale and prior else None
        if old is not None:
            n = len(prior["seeds"])
            rec = {"group": g, "seed": s, "tier": a.tier, "sha256": shas, "values": old, "error": None,
                   "wall_s": prior.get("group_wall_s", {}).get(g, 0.0) / n, "reused_from": a.reuse}  # fmt: skip
            reused.setdefault(g, []).append(s)
        elif stale:
            t0 = time.perf_counter()
            try:
                vals, error = GROUPS[g](ctx, s), None
            except Exception as exc:  # a group that fails counts as missing for its seed, never as a pass
                vals, error = {}, f"{type(exc).__name__}: {exc}"
                print(f"benchmark: group {g} seed {s} failed: {error}", file=sys.stderr)
            rec = {"group": g, "seed": s, "tier": a.tier, "sha256": shas, "values": vals, "error": error,
                   "wall_s": time.perf_counter() - t0}  # fmt: skip
            if error is None:
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(rec, indent=1))
                tmp.replace(path)  # atomic: a killed run leaves no half-written record
        wall[g] = wall.get(g, 0.0) + rec["wall_s"]
        for m, v in rec["values"].items():
            if m in values:
                values[m][s] = v
    rows = {}
    for m in measures:
        ms = spec["measures"][m]
        row = stats.summarise([values[m].get(s) for s in seeds])
        role = ms["policy"]
        row.update({"unit": ms["unit"], "paper": ms.get("paper"), "gate": ms.get("gate"),
                    "pass": stats.passes(ms.get("gate"), row), "margin": stats.margin(ms.get("gate"), row),
                    "policy": policies[role]["ref"], "sha256": policies[role]["sha256"], "group": ms["group"],
                    "values": [values[m].get(s) for s in seeds]})  # fmt: skip
        rows[m] = row
    result = {"tier": a.tier, "split": a.split, "seeds": seeds, "letters": list(ctx.letters), "measures": rows,
              "policies": policies, "group_wall_s": wall, "reused": {g: {"from": a.reuse, "seeds": v} for g, v in reused.items()},
              "host": {"machine": platform.machine(), "processor": platform.processor(), "python": platform.python_version(),
                       "threads": a.threads},
              "command": "python -m locomanip.benchmark " + " ".join(sys.argv[1:])}  # fmt: skip
    (out / "benchmark.json").write_text(json.dumps(result, indent=2))
    from locomanip.benchmark.report import markdown

    (out / "benchmark.md").write_text(markdown(result))
    gated = [r for r in rows.values() if r["gate"] is not None]
    print(f"benchmark {a.tier}: {sum(bool(r['pass']) for r in gated)} of {len(gated)} gates pass "
          f"({len(seeds)} seeds, {len(rows)} measures)")  # fmt: skip
    print(f"run dir: {out}")
    return result


def main(argv: list[str] | None = None) -> dict:
    from locomanip import cli_args

    a = cli_args.parse("benchmark", BenchmarkArgs, sys.argv[1:] if argv is None else argv)
    return run(a)
