"""Dense sampling operators against brute-force references (padding respected)."""

import copy

import numpy as np
import pytest
import torch

from hacman_drake.learning.configs import cpu_small
from hacman_drake.learning.pointnet2 import (PointNet2Seg, ball_query, build_plan, farthest_point_sample,
                                             knn_weights, interpolate)


def _cloud(seed, b=3, n=40):
    g = torch.Generator().manual_seed(seed)
    pos = torch.rand(b, n, 3, generator=g)
    valid = torch.rand(b, n, generator=g) > 0.25
    valid[:, 5] = True
    return pos, valid


def _fps_ref(pos, valid, m):
    idx = [int(np.flatnonzero(valid)[0])]
    cand = np.flatnonzero(valid)
    while len(idx) < min(m, len(cand)):
        d = np.min(((pos[cand][:, None] - pos[idx][None]) ** 2).sum(-1), axis=1)
        idx.append(int(cand[np.argmax(d)]))
    return idx


@pytest.mark.parametrize("seed", [0, 1])
def test_fps_matches_reference_and_skips_padding(seed):
    pos, valid = _cloud(seed)
    idx, vmask = farthest_point_sample(pos, valid, 12)
    for b in range(pos.shape[0]):
        ref = _fps_ref(pos[b].double().numpy(), valid[b].numpy(), 12)
        assert idx[b, : len(ref)].tolist() == ref
        assert valid[b, idx[b]].all()
        assert vmask[b].all()


def test_fps_marks_surplus_centroids_invalid():
    pos = torch.rand(1, 10, 3)
    valid = torch.zeros(1, 10, dtype=torch.bool)
    valid[0, [2, 4, 7]] = True
    idx, vmask = farthest_point_sample(pos, valid, 5)
    assert set(idx[0, :3].tolist()) == {2, 4, 7}
    assert vmask[0].tolist() == [True, True, True, False, False]
    assert valid[0, idx[0]].all()


def test_ball_query_matches_reference():
    pos, valid = _cloud(2, n=60)
    centers = pos[:, :7]
    r, k = 0.35, 6
    idx, mask = ball_query(pos, valid, centers, r, k)
    for b in range(pos.shape[0]):
        for m in range(7):
            d = ((pos[b] - centers[b, m]) ** 2).sum(-1)
            ref = [i for i in range(60) if valid[b, i] and d[i] <= r * r][:k]
            assert idx[b, m][mask[b, m]].tolist() == ref


def test_knn_interpolation_matches_reference():
    pos, valid = _cloud(3, n=30)
    dst = torch.rand(3, 11, 3)
    feat = torch.randn(3, 30, 5)
    idx, w = knn_weights(pos, valid, dst, 3)
    out = interpolate(feat, idx, w)
    for b in range(3):
        for j in range(11):
            d = ((pos[b] - dst[b, j]) ** 2).sum(-1).double()
            d[~valid[b]] = float("inf")
            near = torch.argsort(d)[:3]
            wr = 1.0 / d[near]
            ref = (feat[b, near].double() * (wr / wr.sum())[:, None]).sum(0)
            torch.testing.assert_close(out[b, j].double(), ref, rtol=1e-4, atol=1e-5)


def test_backbone_ignores_padding_content():
    """Changing padded points' coordinates/features must not change valid points' outputs."""
    cfg = cpu_small().network.backbone
    torch.manual_seed(0)
    net = PointNet2Seg(4, cfg)
    pos, valid = _cloud(4, b=2, n=64)
    x = torch.randn(2, 64, 4) * valid.unsqueeze(-1)
    out1, _ = net(x, build_plan(pos, valid, cfg))
    pos2 = torch.where(valid.unsqueeze(-1), pos, torch.full_like(pos, 0.5))
    out2, _ = net(x, build_plan(pos2, valid, cfg))
    torch.testing.assert_close(out1[valid], out2[valid])
    assert out1.shape == (2, 64, cfg.fp1_mlp[-1])


def test_set_abstraction_matches_explicit_pair_mlp():
    """The factored first layer equals the textbook MLP over [x_j, p_j - p_c] per pair."""
    from hacman_drake.learning.pointnet2 import SetAbstraction, gather_points

    torch.manual_seed(0)
    sa = SetAbstraction(4, [8, 6])
    pos, valid = _cloud(5, b=2, n=30)
    x = torch.randn(2, 30, 4)
    centers = pos[:, :5]
    nbr, _ = ball_query(pos, valid, centers, 0.4, 7)
    out = sa(x, pos, centers, nbr)
    pair = torch.cat([gather_points(x, nbr), gather_points(pos, nbr) - centers.unsqueeze(2)], -1)
    w = torch.cat([sa.lin_x.weight, sa.lin_p.weight], 1)
    ref = sa.rest(torch.relu(pair @ w.T + sa.lin_x.bias)).amax(2)
    torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-5)


def test_chunked_set_abstraction_equals_unchunked_with_gradients():
    """Chunked + checkpointed SA (CPU default) gives the same output and gradients as one pass."""
    from hacman_drake.learning.pointnet2 import SetAbstraction

    torch.manual_seed(0)
    pos, valid = _cloud(6, b=2, n=50)
    centers = pos[:, :9]
    nbr, _ = ball_query(pos, valid, centers, 0.4, 5)
    grads = []
    for rows in (0, 20):  # 20 rows = 2 centres per chunk at b=2, k=5
        torch.manual_seed(1)
        sa = SetAbstraction(4, [8, 6], chunk_rows=rows)
        x = torch.randn(2, 50, 4, generator=torch.Generator().manual_seed(2), requires_grad=True)
        out = sa(x, pos, centers, nbr)
        (out.square().sum()).backward()
        grads.append((out.detach(), x.grad.clone(), [p.grad.clone() for p in sa.parameters()]))
    torch.testing.assert_close(grads[0][0], grads[1][0])
    torch.testing.assert_close(grads[0][1], grads[1][1])
    for a, b in zip(grads[0][2], grads[1][2]):
        torch.testing.assert_close(a, b)


def test_compiled_set_abstraction_runs_unchunked_with_the_same_values_and_gradients():
    """Under torch.compile the pair MLP is one fused pass (no chunk loop of checkpoints to trace):
    same output and gradients as the eager chunked module, and its graph has no checkpoint."""
    from hacman_drake.learning.pointnet2 import SetAbstraction

    torch.manual_seed(0)
    pos, valid = _cloud(6, b=2, n=50)
    centers = pos[:, :9]
    nbr, _ = ball_query(pos, valid, centers, 0.4, 5)
    torch.manual_seed(1)
    eager = SetAbstraction(4, [8, 6], chunk_rows=20)  # 2 centres per chunk: 5 checkpointed chunks
    compiled = copy.deepcopy(eager)
    seen = []

    def count_chunks(gm, example_inputs):  # a dynamo backend that records the traced graph
        seen.append(sum(1 for n in gm.graph.nodes if "checkpoint" in str(n.target)))
        return gm.forward

    compiled.compile(backend=count_chunks, dynamic=False)
    out = []
    for sa in (eager, compiled):
        x = torch.randn(2, 50, 4, generator=torch.Generator().manual_seed(2), requires_grad=True)
        y = sa(x, pos, centers, nbr)
        y.square().sum().backward()
        out.append((y.detach(), x.grad.clone(), [p.grad.clone() for p in sa.parameters()]))
    assert seen == [0]
    torch.testing.assert_close(out[0][0], out[1][0])
    torch.testing.assert_close(out[0][1], out[1][1])
    for a, b in zip(out[0][2], out[1][2]):
        torch.testing.assert_close(a, b)


def test_features_at_chosen_points_equal_the_full_map():
    """The critic step computes the last FP layer at the chosen point only: same values."""
    cfg = cpu_small().network.backbone
    torch.manual_seed(0)
    net = PointNet2Seg(4, cfg)
    pos, valid = _cloud(7, b=3, n=48)
    x = torch.randn(3, 48, 4) * valid.unsqueeze(-1)
    cols = torch.arange(10, 40)
    plan = build_plan(pos, valid, cfg, cols)
    full, _ = net(x, plan)
    pick = torch.tensor([[12], [30], [39]])
    at, _ = net(x, plan, pick)
    torch.testing.assert_close(at[:, 0], full[torch.arange(3), pick[:, 0] - 10], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_cpu_kernels_equal_dense_torch_versions(seed, monkeypatch):
    """numba kernels (CPU) and the dense torch ops (the CUDA path) give the same plan."""
    from hacman_drake.learning import neighbours_cpu

    assert neighbours_cpu.AVAILABLE
    pos, valid = _cloud(seed, b=4, n=90)
    centers = pos[:, :20]
    kern = (farthest_point_sample(pos, valid, 25), ball_query(pos, valid, centers, 0.3, 9),
            knn_weights(centers, valid[:, :20], pos, 3))
    monkeypatch.setattr(neighbours_cpu, "AVAILABLE", False)
    dense = (farthest_point_sample(pos, valid, 25), ball_query(pos, valid, centers, 0.3, 9),
             knn_weights(centers, valid[:, :20], pos, 3))
    for a, b in zip(kern[:2], dense[:2]):
        assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    assert torch.equal(kern[2][0], dense[2][0])
    torch.testing.assert_close(kern[2][1], dense[2][1])


def test_max_over_neighbours_without_autograd_equals_amax():
    from hacman_drake.learning.pointnet2 import max_over_neighbours

    h = torch.randn(2, 4, 6, 5)
    h[:, :, 4:] = h[:, :, :1]  # padding repeats the first neighbour
    with torch.no_grad():
        assert torch.equal(max_over_neighbours(h), h.amax(dim=2))


def test_max_over_neighbours_gradient_is_amaxs_bit_for_bit_with_ties():
    from hacman_drake.learning.pointnet2 import max_over_neighbours

    gen = torch.Generator().manual_seed(3)
    h = torch.randn(3, 7, 8, 5, generator=gen)
    h[:, :, 5:] = h[:, :, :1]  # padding repeats the first neighbour: 4-way ties
    g = torch.randn(3, 7, 5, generator=gen)
    a = h.clone().requires_grad_(True)
    b = h.clone().requires_grad_(True)
    out_a = max_over_neighbours(a)
    out_b = b.amax(dim=2)
    (grad_a,) = torch.autograd.grad(out_a, a, g)
    (grad_b,) = torch.autograd.grad(out_b, b, g)
    assert torch.equal(out_a, out_b)
    assert torch.equal(grad_a, grad_b)
    assert torch.equal(grad_a.sum(2), g)  # ties share the gradient; nothing is lost


def test_pointwise_mlp_keeps_sequential_names_and_values_on_nd_inputs():
    from hacman_drake.learning.pointnet2 import mlp

    torch.manual_seed(0)
    net = mlp([4, 8, 3], last_act=False)
    ref = torch.nn.Sequential(*net)  # the same layers, applied by nn.Linear to the N-D tensor
    assert list(net.state_dict()) == ["0.weight", "0.bias", "2.weight", "2.bias"]
    x = torch.randn(2, 5, 6, 4, requires_grad=True)
    y = net(x)
    assert y.shape == (2, 5, 6, 3)
    assert torch.equal(y, ref(x))
    (gx,) = torch.autograd.grad(y.sum(), x)
    (gref,) = torch.autograd.grad(ref(x).sum(), x)
    assert torch.equal(gx, gref)


def test_set_abstraction_pools_before_its_last_relu_with_the_same_values_and_gradients():
    """relu(max) = max(relu): the SA applies its last ReLU after the max-pool, bit for bit."""
    from hacman_drake.learning.pointnet2 import SetAbstraction, gather_points

    torch.manual_seed(1)
    sa = SetAbstraction(4, [8, 6, 5])
    pos, valid = _cloud(5, b=2, n=40)
    centers = pos[:, :6]
    nbr, _ = ball_query(pos, valid, centers, 0.4, 7)  # small balls: padding repeats, ties in the max
    x = torch.randn(2, 40, 4, requires_grad=True)

    def relu_then_max(x):
        h = sa.lin_x(x) + sa.lin_p(pos)
        pairs = gather_points(h, nbr) - sa.lin_p(centers).unsqueeze(2)
        return sa.rest(pairs.relu()).amax(2)  # the whole MLP, its last ReLU included, then the max

    out, ref = sa(x, pos, centers, nbr), relu_then_max(x)
    assert torch.equal(out, ref)
    g = torch.randn_like(out)
    assert torch.equal(torch.autograd.grad(out, x, g)[0], torch.autograd.grad(ref, x, g)[0])
