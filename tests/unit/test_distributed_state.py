"""The pieces of data-parallel training that need no process group: a checkpoint's state
split over ranks and merged back, the metrics reduction, the thread and env-count rules."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from locomanip.rl import distributed as ddp
from locomanip.rl.trainer import Trainer, reduce_rows


def _state(n: int, offset: float = 0.0) -> dict:
    """A rank's state in the shape the trainer's is: per-env leaves, a network-sized leaf that
    must never be split (its first dimension equals the env count on purpose), streams."""
    return {
        "env": {"sim_state": np.arange(n * 3, dtype=float).reshape(n, 3) + offset,
                "rng": torch.full((7,), int(offset), dtype=torch.uint8),
                "episode_step": torch.arange(n) + int(offset),
                "counters": {"sim_unstable": int(offset)},
                "finished": [{"return": torch.tensor([offset])}],
                "transforms": {"frozen.weight": torch.ones(n, 5) * -1, "_extra_state": {"gen": torch.zeros(3)}}},
        "rng": {"torch": torch.full((4,), int(offset), dtype=torch.uint8), "numpy": ("MT", offset)},
        "ppo": {"gen": torch.full((5,), int(offset), dtype=torch.uint8),
                "td": TensorDict({"obs": torch.full((n, 2), offset)}, batch_size=[n])},
    }  # fmt: skip


def _per_env(n_small=1, n_large=2) -> set:
    small, large = _state(n_small), _state(n_large)
    large["env"]["transforms"]["frozen.weight"] = torch.ones(n_small, 5)  # a weight: no env dimension
    small["env"]["transforms"]["frozen.weight"] = torch.ones(n_small, 5)
    return ddp.per_env_paths(small, large, n_small, n_large)


def test_the_probe_finds_exactly_the_per_env_leaves():
    paths = _per_env()
    assert paths == {("env", "sim_state"), ("env", "episode_step"), ("ppo", "td")}


def test_merge_then_split_gives_every_rank_its_own_state_back():
    per_env = _per_env()
    ranks = [_state(4, offset=10.0 * r) for r in range(2)]
    merged, streams = ddp.merge_states(ranks, per_env)
    assert merged["env"]["sim_state"].shape == (8, 3) and merged["ppo"]["td"].batch_size == torch.Size([8])
    assert merged["env"]["counters"] == {"sim_unstable": 10} and len(merged["env"]["finished"]) == 2
    assert torch.equal(merged["env"]["transforms"]["frozen.weight"], -torch.ones(4, 5))  # not concatenated
    assert set(streams) == {"env/rng", "rng", "ppo/gen", "env/transforms/_extra_state/gen"}
    for r in range(2):
        share = ddp.split_state(merged, per_env, r, 2, streams, fresh_stream=None)
        assert np.array_equal(share["env"]["sim_state"], ranks[r]["env"]["sim_state"])
        assert torch.equal(share["env"]["episode_step"], ranks[r]["env"]["episode_step"])
        assert torch.equal(share["ppo"]["td"]["obs"], ranks[r]["ppo"]["td"]["obs"])
        assert torch.equal(share["ppo"]["gen"], ranks[r]["ppo"]["gen"]) and share["rng"] == ranks[r]["rng"]
    assert ddp.split_state(merged, per_env, 1, 2, streams, None)["env"]["finished"] == []


def test_a_rank_the_writer_did_not_have_gets_a_fresh_stream_not_a_copy():
    per_env = _per_env()
    merged, streams = ddp.merge_states([_state(4)], per_env)  # a one-process checkpoint
    fresh = ddp.fresh_stream_for(seed=3, rank=1, iteration=7)
    share = ddp.split_state(merged, per_env, 1, 2, streams, fresh)
    assert share["env"]["sim_state"].shape == (2, 3)
    g = torch.Generator()
    g.set_state(share["ppo"]["gen"])  # a valid generator state, other than rank 0's
    assert not torch.equal(share["ppo"]["gen"], merged["ppo"]["gen"])
    assert set(share["rng"]) == {"torch", "numpy"}
    with pytest.raises(ValueError, match="3 ranks cannot share"):
        ddp.split_state(merged, per_env, 0, 3, streams, fresh)


def test_metrics_rows_sum_counts_average_rates_and_keep_rank_0s_timings():
    rows = [{"collect_s": 1.0, "sim_unstable": 2, "reward_mean": 1.0, "approx_kl": 0.01},
            {"collect_s": 9.0, "sim_unstable": 3, "reward_mean": 3.0, "approx_kl": 0.03, "only_here": 5.0}]  # fmt: skip
    out = reduce_rows(rows)
    assert out == {"collect_s": 1.0, "sim_unstable": 5, "reward_mean": 2.0, "approx_kl": pytest.approx(0.02),
                   "only_here": 5.0}  # fmt: skip


def test_threads_per_rank_shares_the_cpus_and_refuses_to_oversubscribe(monkeypatch):
    monkeypatch.setattr(ddp.os, "sched_getaffinity", lambda _: set(range(8)), raising=False)
    assert ddp.threads_per_rank(0, 2) == 4 and ddp.threads_per_rank(0, 16) == 1 and ddp.threads_per_rank(3, 2) == 3
    with pytest.raises(ValueError, match=r"env.num_threads=3 x 4 ranks on this node = 12 > 8 CPUs"):
        ddp.threads_per_rank(3, 4)


class _TwoRanks(ddp.Single):
    """Rank 0 of 2 without a process group: enough for what is decided before any collective."""

    active, world_size = True, 2


def test_an_env_count_the_ranks_cannot_share_fails_before_any_env_is_built(tmp_path):
    from tests.helpers import smoke_cfg

    cfg = smoke_cfg(tmp_path, "env.num_envs=15", stage="upper")
    cfg.smoke = False
    built = []
    with pytest.raises(ValueError, match=r"env.num_envs=15: must be a multiple of the 2 ranks"):
        Trainer(cfg, lambda *a, **k: built.append(1), dist=_TwoRanks())
    assert not built


def test_a_rank_seeds_its_own_stream_and_rank_0_keeps_the_runs_seed():
    d = _TwoRanks()
    assert d.seed(5) == 5
    d.rank = 1
    assert d.seed(5) == 5 + ddp.RANK_SEED_STRIDE


def test_a_multi_task_slurm_job_exports_the_ranks_torchrun_would(monkeypatch):
    """hydra/launcher=slurm_ddp: submitit starts nodes x tasks_per_node tasks; each must find its
    rank, the world and the head node in the variables torch.distributed reads."""
    for k in ("RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT"):
        # set, then delete: monkeypatch then removes what slurm_to_torch_env exports when the test
        # ends (a plain delenv of an absent key records nothing, and RANK=3 leaked into later tests)
        monkeypatch.setenv(k, "")
        monkeypatch.delenv(k)
    slurm = {"SUBMITIT_EXECUTOR": "slurm", "SLURM_JOB_ID": "42", "SLURM_NTASKS": "4", "SLURM_PROCID": "3",
             "SLURM_LOCALID": "1", "SLURM_JOB_NUM_NODES": "2", "SLURM_JOB_NODELIST": "gpu[07-08]", "SLURM_NODEID": "1"}  # fmt: skip
    for k, v in slurm.items():
        monkeypatch.setenv(k, v)
    assert ddp.slurm_to_torch_env()
    import os

    assert (os.environ["RANK"], os.environ["WORLD_SIZE"], os.environ["LOCAL_RANK"], os.environ["LOCAL_WORLD_SIZE"]) == (
        "3", "4", "1", "2")  # fmt: skip
    assert os.environ["MASTER_ADDR"] == "gpu07" and ddp.launched_by_torchrun()
    assert not ddp.slurm_to_torch_env()  # already exported: nothing twice
