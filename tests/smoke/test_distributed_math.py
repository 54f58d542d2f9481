"""The collectives PPO reads, on a real 2-rank gloo group: the normaliser's moments, the
advantage standardisation and the averaged gradients equal what one process computes over
both ranks' data."""

from __future__ import annotations

import os
import socket

import pytest
import torch
import torch.multiprocessing as mp

pytestmark = pytest.mark.smoke


def _worker(rank: int, port: int, out: dict) -> None:
    os.environ.update(RANK=str(rank), WORLD_SIZE="2", LOCAL_RANK=str(rank), LOCAL_WORLD_SIZE="2",
                      MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))  # fmt: skip
    from locomanip.rl import distributed as ddp
    from locomanip.rl.models import RunningNorm

    dist = ddp.init("gloo", 30.0)
    try:
        g = torch.Generator().manual_seed(rank)
        x = torch.randn(50 + 30 * rank, 4, generator=g) * (1 + rank) + rank  # unequal shares
        norm = RunningNorm(4)
        norm.update(x, dist.moments)
        adv = torch.randn(64, 1, generator=g) * 3 + rank
        w = torch.nn.Parameter(torch.zeros(3))
        w.grad = torch.full((3,), float(rank + 1))
        dist.average_gradients([w])
        out[rank] = {"mean": norm.mean.clone(), "var": norm.var.clone(), "count": float(norm.count),
                     "adv": adv, "std_adv": dist.standardize(adv, 1e-6), "grad": w.grad.clone(), "x": x,
                     "kl": dist.mean_float(0.01 * (rank + 1))}  # fmt: skip
    finally:
        dist.close()


def test_ranks_compute_what_one_process_computes_over_both_ranks_data():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = mp.Manager().dict()
    mp.spawn(_worker, args=(port, out), nprocs=2, join=True)
    a, b = out[0], out[1]
    x = torch.cat([a["x"], b["x"]])
    for r in (a, b):
        assert r["count"] == 130
        torch.testing.assert_close(r["mean"], x.mean(0))
        torch.testing.assert_close(r["var"], x.var(0, unbiased=False))
        assert torch.equal(r["grad"], torch.full((3,), 1.5))
        assert r["kl"] == pytest.approx(0.015)
    # TorchRL's standardisation of the union, which ClipPPOLoss would run in one process
    from torchrl._utils import _standardize

    union = _standardize(torch.cat([a["adv"], b["adv"]]), eps=1e-6)
    torch.testing.assert_close(torch.cat([a["std_adv"], b["std_adv"]]), union, rtol=1e-5, atol=1e-6)
    assert torch.equal(a["mean"], b["mean"]) and torch.equal(a["var"], b["var"])  # bit-identical replicas
