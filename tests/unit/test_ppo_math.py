import pytest
import torch

from locomanip.rl.models import RunningNorm, gaussian_kl
from locomanip.rl.ppo import adaptive_kl_lr, compute_gae


def test_gae_matches_hand_computation_with_termination_and_timeout():
    gamma, lam = 0.9, 0.8
    r = torch.tensor([1.0, 2.0, 3.0, 4.0]).view(1, 4, 1)
    v = torch.tensor([0.5, 0.6, 0.7, 0.8]).view(1, 4, 1)
    # step 1 terminates (its next value must be ignored); step 3 times out and bootstraps
    # from V(final obs) = 1.5
    v_next = torch.tensor([0.6, 99.0, 0.8, 1.5]).view(1, 4, 1)
    term = torch.tensor([False, True, False, False]).view(1, 4, 1)
    trunc = torch.tensor([False, False, False, True]).view(1, 4, 1)
    adv, target = compute_gae(v, v_next, r, term, trunc, gamma, lam)
    # deltas: 1+0.9*0.6-0.5=1.04, 2-0.6=1.4, 3+0.9*0.8-0.7=3.02, 4+0.9*1.5-0.8=4.55
    # A3=4.55, A2=3.02+0.72*4.55, A1=1.4 (terminated), A0=1.04+0.72*1.4
    expected = torch.tensor([1.04 + 0.72 * 1.4, 1.4, 3.02 + 0.72 * 4.55, 4.55])
    torch.testing.assert_close(adv.flatten(), expected)
    torch.testing.assert_close(target.flatten(), expected + v.flatten())


@pytest.mark.parametrize(
    "kl, expected",
    [(0.05, 1e-3 / 1.5), (0.021, 1e-3 / 1.5), (0.004, 1.5e-3), (0.01, 1e-3), (0.019, 1e-3), (0.006, 1e-3)],
)
def test_adaptive_kl_rule(kl, expected):
    assert adaptive_kl_lr(1e-3, kl, 0.01, 1e-5, 1e-2) == pytest.approx(expected)


def test_adaptive_kl_rule_clamps():
    assert adaptive_kl_lr(1e-5, 1.0, 0.01, 1e-5, 1e-2) == 1e-5
    assert adaptive_kl_lr(1e-2, 1e-4, 0.01, 1e-5, 1e-2) == 1e-2


def test_running_norm_equals_batch_statistics():
    torch.manual_seed(0)
    x = torch.randn(1000, 3) * torch.tensor([1.0, 5.0, 0.1]) + torch.tensor([2.0, -1.0, 0.0])
    norm = RunningNorm(3)
    for chunk in x.split(137):
        norm.update(chunk)
    torch.testing.assert_close(norm.mean, x.mean(0))
    torch.testing.assert_close(norm.var, x.var(0, unbiased=False), rtol=1e-4, atol=1e-6)
    assert norm.count.item() == 1000


def test_gaussian_kl_zero_for_equal_and_matches_torch():
    loc, scale = torch.randn(5, 3), torch.rand(5, 3) + 0.1
    assert gaussian_kl(loc, scale, loc, scale).abs() < 1e-6
    loc2, scale2 = torch.randn(5, 3), torch.rand(5, 3) + 0.1
    ref = torch.distributions.kl_divergence(
        torch.distributions.Normal(loc, scale), torch.distributions.Normal(loc2, scale2)
    ).sum(-1).mean()
    torch.testing.assert_close(gaussian_kl(loc, scale, loc2, scale2), ref)


def test_lr_decay_schedule_follows_its_formula():
    from locomanip.config.schema import PPOConfig

    cfg = PPOConfig(learning_rate=1e-3, lr_schedule="decay", lr_decay_start=100, lr_decay_iterations=50,
                    lr_final=1e-4)  # fmt: skip
    assert cfg.lr_at(0) == cfg.lr_at(99) == 1e-3
    assert abs(cfg.lr_at(125) - 5.5e-4) < 1e-12 and cfg.lr_at(150) == cfg.lr_at(10**6) == 1e-4
    assert PPOConfig(lr_schedule="fixed").lr_at(10**6) == PPOConfig().learning_rate
    cfg.entropy_coef, cfg.entropy_final = 0.005, 0.0
    assert cfg.entropy_at(99) == 0.005 and abs(cfg.entropy_at(125) - 0.0025) < 1e-12 and cfg.entropy_at(200) == 0.0
