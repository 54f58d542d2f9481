"""Atomic checkpoints and the checks that a checkpoint fits the run that loads it.

A checkpoint holds tensors and plain containers only (dict, list, tuple, str, numbers, None)
and is opened with ``torch.load(..., weights_only=True)``, which refuses to unpickle any
object: a shared or downloaded checkpoint cannot run code. A file written before that rule
(format 1) is refused with the command that upgrades it once the user trusts it:
``python -m locomanip.rl.checkpoint upgrade --trust <file>`` (which unpickles it, and so runs
whatever code it holds).

Checkpoints are data, checked on load:
- ``content_sha256``, written by ``save_atomic``, is the sha256 of everything the file holds
  (every tensor's bytes, dtype and shape, every value, by key); a file whose content does not
  match it (flipped bits, a partial copy, an edit) is refused, and a run's ``last.pt`` falls back
  to its newest good milestone as for truncation. Files written before the hash load unchecked.
- The embedded config (``config_yaml``) is plain values: an OmegaConf interpolation or resolver
  (``${oc.env:...}`` would read the user's environment into exported metadata) is refused.
- ``pretrained:<name>`` takes a plain name, never a path (``/``, a backslash, ``..``).
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import torch

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


class CheckpointError(ValueError):
    """``fallback``: whether a run's ``last.pt`` failing so may be replaced by a milestone
    (a damaged file: yes; a file refused for what it holds: no)."""

    def __init__(self, message: str, fallback: bool = True) -> None:
        super().__init__(message)
        self.fallback = fallback


HASH_KEY = "content_sha256"
_UNHASHED = (HASH_KEY, "path")  # "path" is where it was read from, set on load


def content_sha256(obj) -> str:
    """sha256 of a plain checkpoint's content: keys in sorted order, each tensor's dtype,
    shape and bytes, every other value's type and repr."""
    h = hashlib.sha256()

    def feed(x, where: str) -> None:
        if isinstance(x, torch.Tensor):
            t = x.detach().cpu().contiguous()
            h.update(f"{where}:tensor:{t.dtype}:{tuple(t.shape)};".encode())
            h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
        elif isinstance(x, dict):
            keys = sorted((k for k in x if not (where == "" and k in _UNHASHED)), key=str)
            h.update(f"{where}:dict:{len(keys)};".encode())
            for k in keys:
                feed(x[k], f"{where}/{k}")
        elif isinstance(x, (list, tuple)):
            h.update(f"{where}:{type(x).__name__}:{len(x)};".encode())
            for i, v in enumerate(x):
                feed(v, f"{where}[{i}]")
        else:
            h.update(f"{where}:{type(x).__name__}:{x!r};".encode())

    feed(obj, "")
    return h.hexdigest()


def save_atomic(obj: dict, path: str | Path) -> None:
    """Write to a temporary file in the same folder, fsync, then rename over ``path``: a run
    killed mid-save leaves the previous checkpoint intact. ``obj`` is written as plain
    containers (``to_plain``) with its ``content_sha256``. A full disk gives one line naming
    the file and the last good checkpoint, which is left as it was."""
    obj = {k: v for k, v in to_plain(obj).items() if k not in _UNHASHED}
    obj[HASH_KEY] = content_sha256(obj)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; checkpoints are shared like any output
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        if _no_space(exc):
            raise CheckpointError(f"no space left on device while writing {str(path)!r}; last good checkpoint: "
                                  f"{_last_good(path)}") from exc  # fmt: skip
        raise


def _no_space(exc: BaseException) -> bool:
    """ENOSPC, also as torch's serializer reports it (a RuntimeError naming the write that failed)."""
    while exc is not None:
        if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
            return True
        if isinstance(exc, RuntimeError) and ("No space left" in str(exc) or "file write failed" in str(exc)):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _last_good(path: Path) -> str:
    """The file a failed write left in place (unchanged), else the run's newest milestone."""
    if path.is_file():
        return f"{str(path)!r} (unchanged)"
    milestones = _milestones(path.parent)
    return repr(str(milestones[0])) if milestones else "none"


PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


PIN = re.compile(r"^(?P<ref>.+)@(?P<pin>[0-9a-f]{8,64})$")
ARCHIVE_DIR = PRETRAINED_DIR / "archive"  # earlier versions of shipped policies, <name>@<sha8>.pt
FROZEN_KEYS = ("upper_policy", "lower_policy", "squat_policy")  # stage fields that name a frozen policy
_SHA_CACHE: dict[tuple, str] = {}


def policy_sha256(path: str | Path) -> str:
    """The content sha256 of a checkpoint file (its ``content_sha256``, which load verifies, or
    computed for a file written before it): the pin of a frozen policy. It names the policy's
    content, so re-saving the same tensors keeps it; the manifest also gives each file's sha256."""
    path = Path(path)
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _SHA_CACHE:
        raw = torch.load(path, map_location="cpu", weights_only=True)
        _SHA_CACHE[key] = raw.get(HASH_KEY) if isinstance(raw, dict) and raw.get(HASH_KEY) else content_sha256(raw)
    return _SHA_CACHE[key]


def frozen_ref(stage_cfg, key: str) -> str | None:
    """``stage.<key>`` (a frozen policy's reference) with the sha256 the run recorded for it
    (``stage.frozen_sha256``) appended as a pin, so it resolves to the policy the run was
    trained with or fails in one line; unpinned where the run recorded none for that reference."""
    ref = _field(stage_cfg, key)
    return _pinned(str(ref), dict(_field(stage_cfg, "frozen_sha256") or {})) if ref else ref


def frozen_refs(ckpt: dict) -> dict[str, str]:
    """Each frozen policy the checkpoint ``ckpt`` (as ``load`` returns it) runs over, by its stage
    field (``FROZEN_KEYS``), pinned as ``frozen_ref`` pins it; fields that name none are left out."""
    from omegaconf import OmegaConf

    stage = OmegaConf.create(ckpt["config_yaml"]).stage
    return {key: ref for key in FROZEN_KEYS if (ref := frozen_ref(stage, key))}


def _field(cfg, key: str):
    """``cfg.key`` of a dataclass, or ``cfg[key]`` of a dict / DictConfig (None if absent)."""
    return cfg.get(key) if hasattr(cfg, "get") else getattr(cfg, key, None)


def _pinned(ref: str, pins: dict) -> str:
    """``ref@<its recorded pin>`` where ``pins`` has one and ``ref`` names no pin of its own."""
    pin = pins.get(ref)
    return f"{ref}@{pin}" if pin and not PIN.match(ref) else ref


def pin_frozen_policies(stage_cfg, *saved_stages) -> list[str]:
    """Record in ``stage_cfg.frozen_sha256`` the content sha256 of each frozen policy it names:
    the pin a run carries in its config, so resume, eval and init_from refuse a file that has
    changed since. Pins recorded in ``saved_stages`` (a resumed or init_from checkpoint's stage
    config) for the same reference are kept, and checked. Returns a log line per policy."""
    pins: dict[str, str] = {}
    for saved in (*saved_stages, stage_cfg):  # the run's own (a user's explicit pin) last
        if saved is not None:
            pins.update(dict(_field(saved, "frozen_sha256") or {}))
    used, lines = {}, []
    for key in FROZEN_KEYS:
        ref = getattr(stage_cfg, key, None)
        if not ref:
            continue
        path = resolve(_pinned(ref, pins))  # refuses a changed file
        used[ref] = pins.get(ref) or policy_sha256(path)
        lines.append(f"frozen stage.{key}={ref} -> {path} (sha256 {used[ref]})")
    if hasattr(stage_cfg, "frozen_sha256"):
        stage_cfg.frozen_sha256 = used
    return lines


FINISHED = "policy.pt"  # a finished run's stripped checkpoint (python -m locomanip.ship finish)
# a committed run's resumable checkpoint: last.pt gzip-compressed (``ship finish --resumable``
# with ``log.metrics.compress``; half the size: most of it is the 1024 envs' float64 state). A
# resume writes a plain last.pt beside it, which then wins.
RESUMABLE_GZ = "last.pt.gz"


def resolve(ref: str) -> Path:
    """A run folder (its checkpoints/last.pt), a .pt file, or ``pretrained:<name>``; with
    ``@<sha>`` (8 to 64 hex digits of its content sha256) the file must hold that policy: a
    shipped name whose current file differs resolves to the archived version, if kept."""
    m = PIN.match(ref)
    if m is None:
        return _resolve_path(ref)
    base, pin = m.group("ref"), m.group("pin")
    path = _resolve_path(base)
    have = policy_sha256(path)
    if have.startswith(pin):
        return path
    if base.startswith("pretrained:"):
        archived = ARCHIVE_DIR / f"{base.split(':', 1)[1]}@{pin[:8]}.pt"
        if archived.is_file() and policy_sha256(archived).startswith(pin):
            return archived
    raise CheckpointError(f"{ref!r}: {str(path)!r} now holds the policy with sha256 {have[:12]}, not {pin[:12]}; "
                          "give the file that was meant (its path, or a pin the manifest lists)", fallback=False)  # fmt: skip


def _resolve_path(ref: str) -> Path:
    if ref.startswith("pretrained:"):
        name = ref.split(":", 1)[1]
        if not PLAIN_NAME.fullmatch(name) or ".." in name:
            raise CheckpointError(f"checkpoint={ref!r}: a shipped policy is named by a plain name (letters, digits, "
                                  f"'_', '-', '.'; no '/' or '..'), e.g. pretrained:upper", fallback=False)  # fmt: skip
        path = PRETRAINED_DIR / f"{name}.pt"
        if not path.is_file():
            shipped = sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))
            raise CheckpointError(f"checkpoint={ref!r}: no shipped policy {name!r}; shipped: {shipped}")
        return path
    p = Path(ref)
    if p.is_dir():  # a run folder: its resumable checkpoint (plain, then compressed), or a finished run's stripped policy
        found = [c for c in (p / "checkpoints" / "last.pt", p / "checkpoints" / RESUMABLE_GZ, p / FINISHED) if c.is_file()]
        p = found[0] if found else p / "checkpoints" / "last.pt"
    if not p.is_file():
        raise CheckpointError(f"checkpoint {str(p)!r} does not exist (from {ref!r})")
    return p


def _open(path: Path):
    """The file's bytes as torch.load reads them; a ``.gz`` is decompressed in memory."""
    if path.name.endswith(".gz"):
        import gzip
        import io

        return io.BytesIO(gzip.decompress(path.read_bytes()))
    return path


def _read(path: Path) -> dict:
    try:
        ckpt = torch.load(_open(path), map_location="cpu", weights_only=True)
    except Exception as exc:
        text = str(exc)
        first = text.split("WeightsUnpickler error:")[-1].strip().splitlines()[0] if text.strip() else type(exc).__name__
        if re.search(r"unsupported global", str(exc), re.IGNORECASE):  # an object, not a damaged file
            raise CheckpointError(
                f"checkpoint {str(path)!r} holds pickled objects and is refused (weights_only=True); "
                f"upgrading it unpickles it, which runs any code it holds: only for a file you trust, "
                f"python -m locomanip.rl.checkpoint upgrade --trust {path}", fallback=False,
            ) from exc
        raise CheckpointError(f"checkpoint {str(path)!r} could not be read: {first}") from exc
    if not isinstance(ckpt, dict) or "format" not in ckpt:
        raise CheckpointError(f"{str(path)!r} is not a locomanip checkpoint")
    want = ckpt.get(HASH_KEY)
    if want is not None and content_sha256(ckpt) != want:
        raise CheckpointError(f"checkpoint {str(path)!r} is damaged: its content does not match its sha256 "
                              f"(flipped bits, a partial copy or an edit)")  # fmt: skip
    if "config_yaml" in ckpt:
        check_plain_config(ckpt["config_yaml"], path)
    ckpt = from_plain(ckpt)
    ckpt["path"] = str(path)
    return ckpt


def check_plain_config(text: str, path) -> None:
    """Refuse a checkpoint config that holds an OmegaConf interpolation or resolver call: a
    trained run's config is plain values, and resolving ``${oc.env:SECRET}`` from a file that
    came from elsewhere would read the user's environment."""
    from omegaconf import OmegaConf

    try:
        plain = OmegaConf.to_container(OmegaConf.create(text), resolve=False)
    except Exception as exc:
        raise CheckpointError(f"checkpoint {str(path)!r}: its config_yaml does not parse ({exc})") from exc

    def walk(x, key):
        if isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{key}.{k}" if key else str(k))
        elif isinstance(x, list):
            for i, v in enumerate(x):
                walk(v, f"{key}[{i}]")
        elif isinstance(x, str) and "${" in x:
            raise CheckpointError(f"checkpoint {str(path)!r} is refused: its config holds an interpolation at "
                                  f"{key}={x!r}; a checkpoint's config is plain values", fallback=False)  # fmt: skip

    walk(plain, "")


def _milestones(ckpt_dir: Path) -> list[Path]:
    """iter_NNNNNN.pt files of a run, newest first."""
    found = [p for p in ckpt_dir.glob("iter_*.pt") if re.fullmatch(r"iter_\d+\.pt", p.name)]
    return sorted(found, key=lambda p: int(p.stem.split("_")[1]), reverse=True)


# Policies shipped before runs recorded their frozen policies' hashes name ``pretrained:upper``
# unpinned, so a newer upper file would silently run under them. Keyed by their content sha256:
# the pins of the policies they were trained beside and measured with (the upper: smooth_mild@3699).
_UPPER_3699 = "aa1cbfa1f8fa86d5b7ea848cf03c632bee17b16a834c06547cf7c5be99766887"  # pretrained:upper@aa1cbfa1 (smooth_mild@3699)
_LOWER_6279 = "2cc46ec94aa5800d663f3ff262d06359302f3ffd15f67cad0ad9525a7ef4e71a"  # pretrained:lower (walk_fine6019_ang2@6279)
LEGACY_FROZEN_PINS = {
    _LOWER_6279:  # pretrained:lower (6279)
        {"pretrained:upper": _UPPER_3699},
    "f88e332ba2ca1f00771e7bf39d1aa693aa5f21a3242f333af82131b9750c0fb2":  # pretrained:lower_squat (899)
        {"pretrained:upper": _UPPER_3699},
    "886c8a74db5457793efd382bc342f0940ffc3790bf74a7581f5d6c9b27828c23":  # pretrained:delta@886c8a74 (979)
        {"pretrained:upper": _UPPER_3699, "pretrained:lower": _LOWER_6279},
}  # fmt: skip


def _with_legacy_pins(ckpt: dict) -> dict:
    """``ckpt`` with ``LEGACY_FROZEN_PINS`` added to its stage's ``frozen_sha256`` (a pin the run
    recorded itself is kept); after the file's own hash was checked, so the file is unchanged."""
    pins = LEGACY_FROZEN_PINS.get(ckpt.get(HASH_KEY) or "")
    if not pins or "config_yaml" not in ckpt:
        return ckpt
    from omegaconf import OmegaConf

    cfg = OmegaConf.create(ckpt["config_yaml"])
    recorded = dict(cfg.stage.get("frozen_sha256") or {})
    cfg.stage.frozen_sha256 = {**pins, **recorded}
    ckpt["config_yaml"] = OmegaConf.to_yaml(cfg)
    return ckpt


def load(ref: str) -> dict:
    """Open a checkpoint. A run's ``last.pt`` that cannot be read (a disk filled mid-copy, a
    truncated download) falls back to the newest readable milestone, with a warning that
    names both files."""
    path = resolve(ref)
    try:
        return _with_legacy_pins(_read(path))
    except CheckpointError as exc:
        if path.name not in ("last.pt", RESUMABLE_GZ) or not exc.fallback:
            raise
        for milestone in _milestones(path.parent):
            try:
                ckpt = _read(milestone)
            except CheckpointError:
                continue
            warnings.warn(f"checkpoint {str(path)!r} is unreadable ({exc}); using {str(milestone)!r} instead",
                          stacklevel=2)  # fmt: skip
            return ckpt
        raise


def config_from_checkpoint(ckpt: dict, base, stage_overrides: list[str] | tuple = ()):
    """The training run's stage and algo config (so observations and networks match), with
    ``base``'s env, eval and logger settings (``base``: the typed ``Config`` of this command).
    ``stage_overrides`` (``key=value`` relative to ``stage``, e.g. the command line's
    ``stage.randomization.action_delay_ms=[10,10]`` less its ``stage.``) go on top of the
    checkpoint's stage: what the user names wins, the rest is the run's."""
    import copy

    from omegaconf import OmegaConf

    from locomanip.config.registry import stage_schemas, upgrade_config
    from locomanip.config.schema import PPOConfig

    saved = OmegaConf.create(ckpt["config_yaml"])
    name = saved.stage.name
    stage = upgrade_config(name, OmegaConf.to_container(saved.stage))  # older layouts too
    cfg = copy.deepcopy(base)
    cfg.stage = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(stage_schemas()[name]), stage,
                                                    OmegaConf.from_dotlist(list(stage_overrides))))  # fmt: skip
    if stage_overrides:
        from locomanip.config.domain import validate

        validate(cfg.stage, "stage.")
    cfg.algo = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(PPOConfig), saved.algo))
    return cfg


# --- plain containers ---------------------------------------------------------------------
def to_plain(obj):
    """Tensors and plain containers only: numpy arrays become tensors, TensorDicts dicts
    tagged with their batch size (``from_plain`` restores both)."""
    from tensordict import TensorDictBase

    if isinstance(obj, TensorDictBase):
        return {"__tensordict__": {k: to_plain(v) for k, v in obj.items()}, "batch_size": list(obj.batch_size)}
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(obj))}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_plain(v) for v in obj)
    return obj


def from_plain(obj):
    from tensordict import TensorDict

    if isinstance(obj, dict):
        if "__tensordict__" in obj:
            return TensorDict({k: from_plain(v) for k, v in obj["__tensordict__"].items()},
                              batch_size=obj["batch_size"])  # fmt: skip
        if set(obj) == {"__ndarray__"}:
            return obj["__ndarray__"].numpy()
        return {k: from_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(from_plain(v) for v in obj)
    return obj


def upgrade(src: str | Path, dst: str | Path | None = None) -> Path:
    """Rewrite a format-1 checkpoint (pickled numpy arrays and TensorDicts) as plain tensors.
    Unpickles ``src`` with weights_only=False: run it only on files you trust."""
    src = Path(src)
    ckpt = torch.load(src, map_location="cpu", weights_only=False)
    ckpt.pop("path", None)
    ckpt["format"] = max(int(ckpt.get("format", 1)), 2)
    out = Path(dst) if dst else src
    save_atomic(to_plain(ckpt), out)
    return out


def require_stage(ref: str, stage: str, key: str) -> dict:
    """The checkpoint ``ref`` given as ``key=``, which must be a ``stage`` policy (one line otherwise)."""
    try:
        ckpt = load(ref)
    except CheckpointError as exc:
        raise CheckpointError(f"{key}={ref!r}: {exc}", fallback=exc.fallback) from None
    if ckpt.get("stage") != stage:
        raise CheckpointError(f"{key}={ref!r} is a {ckpt.get('stage')!r} policy; {key}= takes a {stage} checkpoint",
                              fallback=False)  # fmt: skip
    return ckpt


def schedule_phase(ckpt: dict) -> int | None:
    """The 0-based plateau-schedule phase a checkpoint reached (None for stages without a
    schedule); read from the env state, or the older ``schedule_stage`` name, for checkpoints
    written before the top-level field existed."""
    phase = ckpt.get("schedule_phase", ckpt.get("schedule_stage"))
    if phase is None and "env" in ckpt:
        task = ckpt["env"]["task"]
        sched = task.get("schedule") or task.get("curricula", {}).get("phase", {}).get("schedule", {})
        phase = sched.get("index")
    return phase


def check_compatible(ckpt: dict, *, stage: str, obs_dims: dict[str, int], act_dim: int) -> None:
    """Raise naming every difference between the checkpoint and the run that loads it."""
    problems = []
    if ckpt["stage"] != stage:
        problems.append(f"stage: checkpoint {ckpt['stage']!r}, run {stage!r}")
    for group, dims in obs_dims.items():
        theirs = ckpt["obs_dims"].get(group)
        if theirs != dims:
            problems.append(f"{group} observation sizes: checkpoint {theirs}, run {dims}")
    if ckpt["act_dim"] != act_dim:
        problems.append(f"action size: checkpoint {ckpt['act_dim']}, run {act_dim}")
    if problems:
        raise CheckpointError(f"checkpoint {ckpt.get('path')!r} does not fit this run: " + "; ".join(problems))


UPGRADE_USAGE = ("usage: python -m locomanip.rl.checkpoint upgrade --trust <old.pt> [new.pt]\n"
                 "  Rewrites a format-1 checkpoint as plain tensors. It UNPICKLES the old file, which EXECUTES any\n"
                 "  code the file holds: run it only on a file you made or trust; --trust says you do.")


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] in (["-h"], ["--help"]) or args[1:2] in (["-h"], ["--help"]):
        print(UPGRADE_USAGE)
        return
    trust = "--trust" in args
    args = [a for a in args if a != "--trust"]
    if len(args) not in (2, 3) or args[0] != "upgrade":
        raise SystemExit(UPGRADE_USAGE)
    if not trust:
        raise SystemExit(f"upgrade unpickles {args[1]}, which executes any code the file holds; if you trust it, "
                         f"run: python -m locomanip.rl.checkpoint upgrade --trust {' '.join(args[1:])}")  # fmt: skip
    out = upgrade(args[1], args[2] if len(args) == 3 else None)
    print(f"upgraded {args[1]} -> {out} (opens with weights_only=True)")


if __name__ == "__main__":
    from locomanip.cli import run_cli

    run_cli(main, "locomanip.rl.checkpoint")
