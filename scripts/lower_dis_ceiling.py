"""The share of lower-stage command cycles that *can* meet C_dis (xy displacement > eps_dis over
one cycle) if the policy tracked (v*_x, w*_z) perfectly: the path under a constant turn is an
arc, whose chord is 2 |v*/w*| |sin(w* T / 2)| (|v*| T without a turn). Commands are drawn as
``mdp.commands`` draws them, from the stage config's ranges and rest share.

    python scripts/lower_dis_ceiling.py [draws=1000000] [seed=0]
"""

import sys

import torch


def ceiling(draws: int = 1_000_000, seed: int = 0) -> float:
    from locomanip.factory import compose, to_typed

    stage = to_typed(compose(["stage=lower"])).stage
    vel, eps = stage.velocity, stage.force.eps_dis_m
    g = torch.Generator().manual_seed(seed)
    v = vel.lin_vel_x[0] + (vel.lin_vel_x[1] - vel.lin_vel_x[0]) * torch.rand(draws, generator=g, dtype=torch.float64)
    w = vel.ang_vel_z[0] + (vel.ang_vel_z[1] - vel.ang_vel_z[0]) * torch.rand(draws, generator=g, dtype=torch.float64)
    rest = torch.rand(draws, generator=g, dtype=torch.float64) < vel.rest_prob
    v, w = v.masked_fill(rest, 0.0), w.masked_fill(rest, 0.0)
    T = vel.period_s
    turning = w.abs() > 1e-9
    chord = torch.where(turning, 2 * (v / w.where(turning, torch.ones_like(w))).abs() * (w * T / 2).sin().abs(),
                        v.abs() * T)  # fmt: skip
    return float((chord > eps).double().mean())


if __name__ == "__main__":
    opts = dict(a.split("=", 1) for a in sys.argv[1:])
    share = ceiling(int(opts.get("draws", 1_000_000)), int(opts.get("seed", 0)))
    print(f"share of cycles that can meet C_dis with perfect tracking: {share:.4f}")
