"""The hybrid target and actor loss on three points with hand-computed values."""

import math

import pytest

import torch

from hacman_drake.learning.hybrid_td3 import hybrid_actor_loss, hybrid_target, location_weights

CAND = torch.tensor([[True, True, False]])  # third point is background


def test_softmax_weights_with_temperature_and_background_masked():
    q = torch.tensor([[-1.0, -1.1, 100.0]])  # a huge background Q must be ignored
    w = location_weights(q, CAND, beta=0.1)
    e = math.exp(-1.0)
    torch.testing.assert_close(w, torch.tensor([[1 / (1 + e), e / (1 + e), 0.0]]))


def test_uniform_weights_for_random_location_ablation():
    w = location_weights(torch.tensor([[3.0, -7.0, 1.0]]), CAND, beta=0.1, mode="random")
    torch.testing.assert_close(w, torch.tensor([[0.5, 0.5, 0.0]]))


def test_target_uses_softmax_over_min_of_twin_q():
    q1 = torch.tensor([[-1.0, -1.1, 50.0]])
    q2 = torch.tensor([[-0.9, -1.3, 60.0]])
    # min = [-1, -1.3]; softmax(min/0.1) = [1, e^-3] / (1 + e^-3)
    e3 = math.exp(-3.0)
    v = (-1.0 * 1 + -1.3 * e3) / (1 + e3)
    y = hybrid_target(q1, q2, CAND, torch.tensor([-0.5]), torch.tensor([False]), 0.99, 0.1, (-20.0, 0.0))
    torch.testing.assert_close(y, torch.tensor([-0.5 + 0.99 * v]))
    assert abs(float(y) - (-1.5040857)) < 1e-5


def test_target_terminal_no_bootstrap_and_gamma_zero_greedy():
    q = torch.tensor([[-3.0, -4.0, -5.0]])
    y_term = hybrid_target(q, q, CAND, torch.tensor([-0.2]), torch.tensor([True]), 0.99, 0.1, (-20.0, 0.0))
    y_greedy = hybrid_target(q, q, CAND, torch.tensor([-0.2]), torch.tensor([False]), 0.0, 0.1, (-20.0, 0.0))
    torch.testing.assert_close(y_term, torch.tensor([-0.2]))
    torch.testing.assert_close(y_greedy, torch.tensor([-0.2]))


def test_target_clamped_to_return_bounds():
    q = torch.tensor([[-30.0, -30.0, 0.0], [5.0, 5.0, 0.0]])
    cand = CAND.expand(2, 3)
    y = hybrid_target(q, q, cand, torch.tensor([-1.0, 1.0]), torch.tensor([False, False]), 0.99, 0.1, (-20.0, 0.0))
    torch.testing.assert_close(y, torch.tensor([-20.0, 0.0]))


def test_actor_loss_weights_per_point_q_and_only_trains_through_q():
    q = torch.tensor([[-1.0, -1.1, 100.0]], requires_grad=True)
    loss = hybrid_actor_loss(q, CAND, beta=0.1)
    e = math.exp(-1.0)
    w0, w1 = 1 / (1 + e), e / (1 + e)
    assert abs(float(loss) - (w0 * 1.0 + w1 * 1.1)) < 1e-6
    loss.backward()
    # pi_loc is a constant weight: dJ/dQ_i = -pi_loc_i, and 0 on background
    torch.testing.assert_close(q.grad, torch.tensor([[-w0, -w1, 0.0]]))


def test_sample_without_candidates_contributes_nothing():
    q = torch.tensor([[-1.0, -2.0, -3.0]])
    none = torch.zeros(1, 3, dtype=torch.bool)
    assert float(location_weights(q, none, 0.1).sum()) == 0.0
    y = hybrid_target(q, q, none, torch.tensor([-0.3]), torch.tensor([False]), 0.99, 0.1, (-20.0, 0.0))
    torch.testing.assert_close(y, torch.tensor([-0.3]))


def test_agent_clamps_targets_in_env_reward_units(tiny_cfg):
    """q_clamp bounds the return in env reward units: with the rewards scaled 10x (cpu-small) the
    targets stop at -200, not at the paper's -20, which a run without successes would saturate."""
    from dataclasses import replace

    from hacman_drake.learning.configs import apply_overrides
    from hacman_drake.learning.hybrid_td3 import HybridTD3
    from tests.learning.test_compile import _batch

    assert tiny_cfg.algo.reward_scale == 10.0 and tiny_cfg.algo.target_clamp == (-200.0, 0.0)
    for scale, low in ((10.0, -200.0), (1.0, -20.0)):
        cfg = apply_overrides(tiny_cfg, [f"algo.reward_scale={scale}"])
        agent = HybridTD3(cfg, "cpu", seed=0)
        batch = _batch(cfg)
        n = batch.reward_b.shape[0]
        deep = replace(batch, reward_b=torch.full((n,), -50.0), terminated_b=torch.zeros(n, dtype=torch.bool))
        with torch.no_grad():
            y_b = agent._target(deep)
        assert (y_b >= low - 1e-4).all()
        if scale == 10.0:
            assert (y_b < -40.0).all()  # -50 + gamma Q' of a fresh critic: past the old -20
        else:
            assert torch.allclose(y_b, torch.full_like(y_b, -20.0))


def test_preact_penalty_gives_a_saturated_actor_back_its_gradient():
    """tanh at z = 15 passes no gradient from Q; the penalty pulls z back towards the live range,
    only over candidate points, and the saturation share counts |z| > 5 there."""
    from hacman_drake.learning.hybrid_td3 import with_preact_penalty

    z = torch.tensor([[[15.0, -15.0, 0.5], [20.0, 1.0, -1.0]]], requires_grad=True)  # (B=1, C=2, D=3)
    q_loss = -torch.tanh(z).sum()
    mask = torch.tensor([[True, False]])
    plain, stats0 = with_preact_penalty(q_loss, z, mask, 0.0)
    (g_plain,) = torch.autograd.grad(plain, z, retain_graph=True)
    assert g_plain[0, 0, :2].abs().max() < 1e-9  # the flat tails: nothing to learn from
    assert stats0["actor_saturation"] == pytest.approx(2 / 3)  # point 1 is not a candidate
    pen, _ = with_preact_penalty(q_loss, z, mask, 0.01)
    (g_pen,) = torch.autograd.grad(pen, z)
    assert g_pen[0, 0, 0] > 0.05 and g_pen[0, 0, 1] < -0.05  # descent moves both back towards 0
    assert torch.equal(g_pen[0, 1], g_plain[0, 1])  # the non-candidate point is left alone


def test_train_warns_once_when_the_actor_map_is_saturated(capsys):
    from types import SimpleNamespace

    from hacman_drake.learning.train import Trainer

    run = SimpleNamespace(env_steps=1600, cfg=SimpleNamespace(algo=SimpleNamespace(actor_preact_l2=0.0)),
                          _warned_saturated=False)
    Trainer._warn_if_saturated(run, {"actor_saturation": 0.2, "actor_grad_norm": 0.03})
    assert capsys.readouterr().out == ""
    Trainer._warn_if_saturated(run, {"actor_saturation": 1.0, "actor_grad_norm": 2e-10})
    out = capsys.readouterr().out
    assert "stopped learning" in out and "algo.actor_preact_l2" in out
    Trainer._warn_if_saturated(run, {"actor_saturation": 1.0, "actor_grad_norm": 2e-10})
    assert capsys.readouterr().out == ""  # once per run
    Trainer._warn_if_saturated(SimpleNamespace(env_steps=100, cfg=run.cfg, _warned_saturated=False),
                               {"actor_saturation": ""})  # no actor step yet
    assert capsys.readouterr().out == ""
