"""Data-parallel PPO across processes: ``torchrun --nproc_per_node=N -m locomanip.train ...``.

Each rank simulates its share of ``env.num_envs`` with its own seed stream and threads, and
the ranks stay one learner: gradients are averaged every mini-batch (one flat all-reduce, as
rsl_rl's multi-GPU PPO does), and every statistic a decision reads is reduced first (the
observation normaliser's moments, the mini-batch's advantage mean and std, the KL of the
learning-rate rule, the plateau schedule's episodes). Rank 0 alone writes files.

``Single`` is the world of one process: every collective is the identity, so a plain
``python -m locomanip.train`` runs the exact code and numbers it ran before this module.
"""

from __future__ import annotations

import datetime
import math
import os
import time

import numpy as np
import torch

from locomanip.rl.models import batch_moments, combine_moments

# rank r simulates with seed + r * RANK_SEED_STRIDE (rank 0 with the run's own seed, so a
# 1-rank torchrun run is the plain run); a prime far above any seed list a sweep uses
RANK_SEED_STRIDE = 1_000_003
BACKENDS = ("auto", "gloo", "nccl")


class DistributedError(RuntimeError):
    """A collective failed: another rank died, stalled past ``dist.timeout_s``, or disagreed."""


class Single:
    """One process, no process group."""

    rank = 0
    world_size = 1
    local_rank = 0
    local_world_size = 1
    is_main = True
    active = False

    def __init__(self) -> None:
        self.comm_s = 0.0  # seconds spent in collectives since the last take_comm_s()

    def take_comm_s(self) -> float:
        out, self.comm_s = self.comm_s, 0.0
        return out

    def seed(self, seed: int) -> int:
        return int(seed) + self.rank * RANK_SEED_STRIDE

    # --- collectives (the identity here) -------------------------------------------------
    def all_reduce_sum_(self, t: torch.Tensor) -> torch.Tensor:
        return t

    def all_reduce_max_(self, t: torch.Tensor) -> torch.Tensor:
        return t

    def all_gather(self, t: torch.Tensor) -> list[torch.Tensor]:
        return [t]

    def all_gather_objects(self, obj) -> list:
        return [obj]

    def gather_objects(self, obj) -> list | None:
        return [obj]

    def broadcast_object(self, obj):
        return obj

    def broadcast_(self, t: torch.Tensor) -> torch.Tensor:
        return t

    def barrier(self) -> None: ...

    def close(self) -> None: ...

    # --- what PPO asks -------------------------------------------------------------------
    def mean_(self, t: torch.Tensor) -> torch.Tensor:
        return self.all_reduce_sum_(t).div_(self.world_size) if self.active else t

    def mean_float(self, x: float) -> float:
        return x if not self.active else float(self.mean_(torch.tensor([float(x)], dtype=torch.float64)))

    def average_gradients(self, params: list[torch.Tensor]) -> None:
        """Every rank's gradients replaced by their mean over ranks (one flat all-reduce)."""
        if not self.active:
            return
        grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in params]
        flat = torch.cat([g.reshape(-1) for g in grads])
        self.mean_(flat)
        start = 0
        for p, g in zip(params, grads, strict=True):
            n = g.numel()
            if p.grad is None:
                p.grad = g
            p.grad.copy_(flat[start:start + n].view_as(g))
            start += n

    def standardize(self, x: torch.Tensor, eps: float) -> torch.Tensor:
        """(x - mean) / std over the union of every rank's ``x`` (std with Bessel's correction,
        clamped at ``eps``: TorchRL's ``_standardize``, which ``ClipPPOLoss`` runs per rank)."""
        s = torch.stack([torch.tensor(float(x.numel()), dtype=torch.float64, device=x.device),
                         x.double().sum(), x.double().square().sum()])  # fmt: skip
        n, s1, s2 = self.all_reduce_sum_(s).tolist()
        mean = s1 / n
        var = max(s2 - n * mean * mean, 0.0) / max(n - 1.0, 1.0)
        return (x - mean) / max(math.sqrt(var), eps)

    def moments(self, x: torch.Tensor) -> tuple[float, torch.Tensor, torch.Tensor]:
        """(count, mean, population variance) per feature of the rows of every rank's ``x``,
        combined pairwise in rank order (Chan et al.), so every rank gets the same numbers."""
        n, mean, var = batch_moments(x)
        if not self.active:
            return n, mean, var
        local = torch.cat([torch.tensor([n], dtype=x.dtype, device=x.device), mean, var])
        parts = self.all_gather(local)
        d = mean.numel()
        n_all, mean_all, var_all = 0.0, torch.zeros_like(mean), torch.zeros_like(var)
        for p in parts:
            if float(p[0]) > 0:
                n_all, mean_all, var_all = combine_moments(n_all, mean_all, var_all, float(p[0]), p[1:1 + d], p[1 + d:])
        return n_all, mean_all, var_all

    def same_on_all_ranks(self, blob: bytes) -> list[str]:
        """sha256 of ``blob`` on every rank (rank order); a check that replicas agree."""
        import hashlib

        return self.all_gather_objects(hashlib.sha256(blob).hexdigest()[:16])


class ProcessGroup(Single):
    """The torch.distributed world torchrun set up (``RANK``, ``WORLD_SIZE``, ``MASTER_ADDR``...).

    Every collective runs under ``timeout_s``; any failure is re-raised as ``DistributedError``
    naming this rank and what it waited for, so a dead peer ends the job with a message instead
    of a hang (gloo raises when a peer's socket closes, or at the timeout when it stalls)."""

    active = True

    def __init__(self, backend: str = "auto", timeout_s: float = 300.0, device: str = "cpu") -> None:
        import torch.distributed as dist

        super().__init__()
        if backend not in BACKENDS:
            raise ValueError(f"dist.backend={backend!r}; allowed: {list(BACKENDS)}")
        cuda = str(device).startswith("cuda")
        backend = ("nccl" if cuda else "gloo") if backend == "auto" else backend
        if backend == "nccl" and not cuda:
            raise ValueError("dist.backend=nccl needs device=cuda; on CPU use gloo (dist.backend=auto)")
        self.rank = int(os.environ["RANK"])
        self.world_size = int(os.environ["WORLD_SIZE"])
        self.local_rank = int(os.environ.get("LOCAL_RANK", self.rank))
        self.local_world_size = int(os.environ.get("LOCAL_WORLD_SIZE", self.world_size))
        self.is_main = self.rank == 0
        self.backend, self.timeout_s = backend, float(timeout_s)
        self.device = torch.device(f"cuda:{self.local_rank}") if cuda else torch.device("cpu")
        if cuda:
            torch.cuda.set_device(self.device)
        self._dist = dist
        if not dist.is_initialized():
            dist.init_process_group(backend, timeout=datetime.timedelta(seconds=self.timeout_s))

    def _run(self, what: str, fn, *args):
        t0 = time.perf_counter()
        try:
            return fn(*args)
        except Exception as exc:  # gloo / NCCL raise RuntimeError subclasses with long texts
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise DistributedError(
                f"rank {self.rank} of {self.world_size}: {what} failed after {time.perf_counter() - t0:.1f} s "
                f"(dist.timeout_s={self.timeout_s:g}): another rank died or stalled. {type(exc).__name__}: {first}"
            ) from exc
        finally:
            self.comm_s += time.perf_counter() - t0

    def all_reduce_sum_(self, t):
        self._run("all_reduce", self._dist.all_reduce, t)
        return t

    def all_reduce_max_(self, t):
        self._run("all_reduce(max)", self._dist.all_reduce, t, self._dist.ReduceOp.MAX)
        return t

    def all_gather(self, t):
        out = [torch.empty_like(t) for _ in range(self.world_size)]
        self._run("all_gather", self._dist.all_gather, out, t)
        return out

    def all_gather_objects(self, obj):
        out = [None] * self.world_size
        self._run("all_gather_object", self._dist.all_gather_object, out, obj)
        return out

    def gather_objects(self, obj):
        """Every rank's ``obj`` on rank 0 (rank order); None on the others (every rank receives
        them: simple, and a rank's checkpoint part is a few MB)."""
        out = self.all_gather_objects(obj)
        return out if self.is_main else None

    def broadcast_object(self, obj):
        box = [obj]
        self._run("broadcast_object_list", self._dist.broadcast_object_list, box, 0)
        return box[0]

    def broadcast_(self, t):
        self._run("broadcast", self._dist.broadcast, t, 0)
        return t

    def barrier(self):
        self._run("barrier", self._dist.barrier)

    def close(self):
        if self._dist.is_initialized():
            self._dist.destroy_process_group()


def launched_by_torchrun() -> bool:
    """torchrun (or a launcher like it) set this process's rank; a plain command sets neither."""
    return "RANK" in os.environ and "WORLD_SIZE" in os.environ


def slurm_to_torch_env() -> bool:
    """Inside a Slurm job that submitit started with several tasks (``hydra/launcher=slurm_ddp``),
    export the ranks as torchrun would (RANK, WORLD_SIZE, MASTER_ADDR, ...), so each task joins
    one process group; True where it did."""
    if launched_by_torchrun() or os.environ.get("SUBMITIT_EXECUTOR") != "slurm":
        return False
    if int(os.environ.get("SLURM_NTASKS", "1")) < 2:
        return False
    from submitit.helpers import TorchDistributedEnvironment

    # every task sees all of its node's GPUs; the rank picks cuda:<local rank> itself
    TorchDistributedEnvironment().export(set_cuda_visible_devices=False)
    return True


def init(backend: str = "auto", timeout_s: float = 300.0, device: str = "cpu") -> Single:
    """The process group torchrun asked for (a world of one included, so a 1-GPU torchrun run
    exercises NCCL), or the one a multi-task Slurm job implies, or ``Single`` for a plain
    ``python -m locomanip.train``."""
    slurm_to_torch_env()
    if not launched_by_torchrun():
        return Single()
    return ProcessGroup(backend, timeout_s, device)


def threads_per_rank(requested: int, ranks_on_node: int) -> int:
    """``env.num_threads`` (0 = every logical CPU) for one of ``ranks_on_node`` ranks: 0 becomes
    this node's CPUs shared out; an explicit count that oversubscribes the node is refused."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if requested == 0:
        return max(1, cpus // ranks_on_node)
    if requested * ranks_on_node > cpus:
        raise ValueError(f"env.num_threads={requested} x {ranks_on_node} ranks on this node = "
                         f"{requested * ranks_on_node} > {cpus} CPUs; set env.num_threads<={max(1, cpus // ranks_on_node)} "
                         "or 0 (the CPUs shared out)")  # fmt: skip
    return requested


# --- checkpoints over ranks ------------------------------------------------------------------
# A checkpoint holds the state of all envs, concatenated in rank order, whatever the number of
# ranks that wrote it. Per-env entries are found by probing (``per_env_paths``): the leaves
# whose first dimension follows the env count. Random streams are per rank: the merged state
# carries rank 0's, and ``rank_streams`` every rank's.
STREAM_KEYS = ("rng", "gen")


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, str(k)))
    elif isinstance(node, (list, tuple)) and not (path and path[-1] == "finished"):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, str(i)))
    else:
        yield path, node


def _first_dim(x) -> int | None:
    if isinstance(x, (torch.Tensor, np.ndarray)):
        return int(x.shape[0]) if x.ndim else None
    batch = getattr(x, "batch_size", None)  # a TensorDict
    return int(batch[0]) if batch is not None and len(batch) else None


def per_env_paths(small: dict, larger: dict, n_small: int, n_larger: int) -> set[tuple]:
    """The leaf paths of two states of the same env with ``n_small`` and ``n_larger`` envs whose
    first dimension is the env count in both: the per-env entries, exactly, with no guess from a
    size that could be a network width or a joint count."""
    a, b = dict(_leaves(small)), dict(_leaves(larger))
    return {p for p, v in a.items() if p in b and _first_dim(v) == n_small and _first_dim(b[p]) == n_larger}


def _is_stream(path: tuple) -> bool:
    return any(k in STREAM_KEYS for k in path)


def _cat(values):
    if isinstance(values[0], np.ndarray):
        return np.concatenate(values)
    return torch.cat(values)


def merge_states(states: list[dict], per_env: set[tuple]) -> tuple[dict, dict]:
    """The ranks' states as one (per-env leaves concatenated in rank order, ``finished``
    episode lists joined, counters summed, everything else rank 0's), and each stream's
    per-rank values ``{"/".join(path): [rank 0, rank 1, ...]}``."""
    streams: dict[str, list] = {}

    def walk(nodes, path):
        head = nodes[0]
        if path and path[-1] == "finished" and isinstance(head, list):
            return [f for n in nodes for f in n]
        if path and path[-1] == "counters" and isinstance(head, dict):
            return {k: sum(n[k] for n in nodes) for k in head}
        if path and path[-1] in STREAM_KEYS:
            streams["/".join(path)] = list(nodes)
            return head
        if isinstance(head, dict):
            return {k: walk([n[k] for n in nodes], (*path, str(k))) for k in head}
        if isinstance(head, (list, tuple)) and all(len(n) == len(head) for n in nodes):
            out = [walk([n[i] for n in nodes], (*path, str(i))) for i in range(len(head))]
            return type(head)(out) if isinstance(head, tuple) else out
        if path in per_env:
            return _cat(list(nodes))
        return head

    return walk(states, ()), streams


def split_state(state: dict, per_env: set[tuple], rank: int, world: int, streams: dict | None,
                fresh_stream) -> dict:  # fmt: skip
    """Rank ``rank``'s share of a merged state: its contiguous slice of every per-env leaf, the
    ``finished`` episodes and counters on rank 0 only, and its own random streams (from
    ``streams`` where the writer had this rank, else ``fresh_stream(path, old_value)``)."""

    def walk(node, path):
        if path and path[-1] == "finished" and isinstance(node, list):
            return node if rank == 0 else []
        if path and path[-1] == "counters" and isinstance(node, dict):
            return node if rank == 0 else {k: 0 for k in node}
        if path and path[-1] in STREAM_KEYS:
            key = "/".join(path)
            if rank == 0:
                return node
            if streams and key in streams and rank < len(streams[key]):
                return streams[key][rank]
            return fresh_stream(path, node)
        if isinstance(node, dict):
            return {k: walk(v, (*path, str(k))) for k, v in node.items()}
        if isinstance(node, (list, tuple)):
            out = [walk(v, (*path, str(i))) for i, v in enumerate(node)]
            return type(node)(out) if isinstance(node, tuple) else out
        if path in per_env:
            n = _first_dim(node)
            if n % world:
                raise ValueError(f"checkpoint entry {'/'.join(path)} has {n} envs, which {world} ranks cannot share")
            k = n // world
            return node[rank * k:(rank + 1) * k]
        return node

    return walk(state, ())


def fresh_stream_for(seed: int, rank: int, iteration: int):
    """A stream for a rank the checkpoint's writer did not have: seeded from the run's seed,
    the rank and the iteration (a resume on more ranks is a new draw, not a continuation)."""

    def make(path, old):
        x = (int(seed) * 1_000_003 + rank * 7919 + int(iteration) * 104_729 + sum(map(ord, "/".join(path)))) % 2**62
        if isinstance(old, dict) and set(old) == {"torch", "numpy"}:
            return {"torch": torch.Generator().manual_seed(x).get_state(),
                    "numpy": np.random.RandomState(x % 2**32).get_state()}  # fmt: skip
        if isinstance(old, torch.Tensor):
            return torch.Generator().manual_seed(x).get_state()
        return old

    return make
