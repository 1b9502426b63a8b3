"""Dense-torch PointNet++ (segmentation style) on batched, padded point sets.

PyG's sampling operators need a compiled extension that is not served for this torch, so the three
sampling operators (farthest-point sampling, ball query, k-NN inverse-distance interpolation) are
written here on dense (B, N, .) tensors with a validity mask. They depend only on xyz, so they are
computed once per observation batch (`SamplingPlan`) and shared by the actor, the critic and their
target copies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn

from hacman_drake.learning.configs import BackboneConfig


# ----------------------------------------------------------------------------- sampling operators
def farthest_point_sample(pos_bn3: torch.Tensor, valid_bn: torch.Tensor, m: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices (B, m) of m farthest points among valid ones, starting at the first valid point.

    When a sample has fewer than m valid points the surplus centroids repeat chosen points and are
    marked invalid in the returned mask (B, m), so they never count twice downstream.
    """
    b, n, _ = pos_bn3.shape
    valid_bn = valid_bn.bool()
    idx_bm = torch.zeros(b, m, dtype=torch.long, device=pos_bn3.device)
    dist_bn = torch.full((b, n), float("inf"), device=pos_bn3.device, dtype=pos_bn3.dtype)
    dist_bn = dist_bn.masked_fill(~valid_bn, -1.0)
    far_b = valid_bn.to(torch.uint8).argmax(dim=1)  # first valid point (deterministic start)
    rows = torch.arange(b, device=pos_bn3.device)
    for k in range(m):
        idx_bm[:, k] = far_b
        d_bn = (pos_bn3 - pos_bn3[rows, far_b].unsqueeze(1)).square().sum(-1)
        dist_bn = torch.minimum(dist_bn, d_bn).masked_fill(~valid_bn, -1.0)
        far_b = dist_bn.argmax(dim=1)
    n_valid_b = valid_bn.sum(1)
    valid_bm = torch.arange(m, device=pos_bn3.device).unsqueeze(0) < n_valid_b.unsqueeze(1)
    return idx_bm, valid_bm


def ball_query(
    pos_bn3: torch.Tensor, valid_bn: torch.Tensor, center_bm3: torch.Tensor, radius: float, k: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Up to k valid neighbours within `radius` of each centre, lowest point index first.

    Returns idx (B, m, k) and mask (B, m, k); masked-out slots point at the first neighbour.
    """
    b, m, _ = center_bm3.shape
    n = pos_bn3.shape[1]
    k = min(k, n)
    # membership only needs d2 <= r^2, so the matmul form |c|^2 + |p|^2 - 2 c.p is good enough here
    d2_bmn = torch.baddbmm((pos_bn3 * pos_bn3).sum(-1).unsqueeze(1), center_bm3, pos_bn3.transpose(1, 2), alpha=-2.0)
    d2_bmn = d2_bmn + (center_bm3 * center_bm3).sum(-1, keepdim=True)
    inside_bmn = (d2_bmn <= radius * radius) & valid_bn.bool().unsqueeze(1)
    # 1-based rank of each inside point in index order; write the first k into their slots
    rank_bmn = inside_bmn.to(torch.int32).cumsum(-1, dtype=torch.int32)
    bi, mi, ni = (inside_bmn & (rank_bmn <= k)).nonzero(as_tuple=True)
    idx_bmk = torch.zeros(b, m, k, dtype=torch.long, device=pos_bn3.device)
    idx_bmk[bi, mi, (rank_bmn[bi, mi, ni] - 1).long()] = ni
    mask_bmk = torch.arange(k, device=pos_bn3.device) < rank_bmn[..., -1:]
    return torch.where(mask_bmk, idx_bmk, idx_bmk[..., :1]), mask_bmk


def knn_weights(
    src_bm3: torch.Tensor, src_valid_bm: torch.Tensor, dst_bn3: torch.Tensor, k: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """k nearest valid sources of each destination and normalised inverse-squared-distance weights.

    Returns idx (B, n, k) and weights (B, n, k) summing to 1 (as PyG's knn_interpolate).
    """
    k = min(k, src_bm3.shape[1])
    d2_bnm = torch.cdist(dst_bn3, src_bm3, compute_mode="donot_use_mm_for_euclid_dist").square()
    d2_bnm = d2_bnm.masked_fill(~src_valid_bm.bool().unsqueeze(1), float("inf"))
    d2_bnk, idx_bnk = torch.topk(d2_bnm, k, dim=-1, largest=False, sorted=True)
    w_bnk = 1.0 / d2_bnk.clamp_min(1e-16)
    w_bnk = torch.where(torch.isfinite(d2_bnk), w_bnk, torch.zeros_like(w_bnk))
    w_bnk = w_bnk / w_bnk.sum(-1, keepdim=True).clamp_min(1e-30)
    return idx_bnk, w_bnk


def gather_points(x_bnc: torch.Tensor, idx_b_any: torch.Tensor) -> torch.Tensor:
    """x[b, idx[b, ...]] for a batch of index tensors of any trailing shape."""
    b, n, c = x_bnc.shape
    offs = (torch.arange(b, device=x_bnc.device) * n).view(b, *([1] * (idx_b_any.dim() - 1)))
    flat = (idx_b_any + offs).reshape(-1)
    return x_bnc.reshape(b * n, c).index_select(0, flat).view(*idx_b_any.shape, c)


def interpolate(feat_bmc: torch.Tensor, idx_bnk: torch.Tensor, w_bnk: torch.Tensor) -> torch.Tensor:
    """Weighted sum of source features at k-NN indices -> (B, n, C)."""
    return (gather_points(feat_bmc, idx_bnk) * w_bnk.unsqueeze(-1)).sum(-2)


def normalize_positions(pos_bn3: torch.Tensor, valid_bn: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Centre on the mean of valid points and scale into the unit ball; returns (pos, scale_b)."""
    v_bn1 = valid_bn.unsqueeze(-1).to(pos_bn3.dtype)
    centre_b13 = (pos_bn3 * v_bn1).sum(1, keepdim=True) / v_bn1.sum(1, keepdim=True).clamp_min(1.0)
    rel_bn3 = (pos_bn3 - centre_b13) * v_bn1
    scale_b = rel_bn3.norm(dim=-1).amax(dim=1).clamp_min(1e-6)
    return rel_bn3 / scale_b.view(-1, 1, 1), scale_b


# ----------------------------------------------------------------------------- sampling plan
@dataclass
class SamplingPlan:
    """Everything PointNet++ needs that depends on xyz only (shared by all networks on a batch).

    Per-point outputs are only produced at `out_cols` (columns holding a candidate point in some
    sample): background points feed the set abstractions but are never scored.
    """

    pos0_bn3: torch.Tensor
    valid0_bn: torch.Tensor
    scale_b: torch.Tensor
    idx1_bm: torch.Tensor
    pos1_bm3: torch.Tensor
    valid1_bm: torch.Tensor
    nbr1_bmk: torch.Tensor
    idx2_bm: torch.Tensor
    pos2_bm3: torch.Tensor
    valid2_bm: torch.Tensor
    nbr2_bmk: torch.Tensor
    up2_idx: torch.Tensor  # level2 -> level1 interpolation
    up2_w: torch.Tensor
    out_cols: torch.Tensor  # level-0 columns that get per-point outputs
    up1_idx: torch.Tensor  # level1 -> level0[out_cols] interpolation
    up1_w: torch.Tensor


def fps_sizes(n: int, cfg: BackboneConfig) -> tuple[int, int]:
    m1 = max(1, math.ceil(cfg.sa1_ratio * n))
    return m1, max(1, math.ceil(cfg.sa2_ratio * m1))


def fps_indices(points_bn3: torch.Tensor, valid_bn: torch.Tensor, cfg: BackboneConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """The two sequential FPS levels (the only non-vectorised step), cacheable per observation."""
    with torch.no_grad():
        valid_bn = valid_bn.bool()
        pos0, _ = normalize_positions(points_bn3.float(), valid_bn)
        m1, m2 = fps_sizes(pos0.shape[1], cfg)
        idx1, valid1 = farthest_point_sample(pos0, valid_bn, m1)
        idx2, _ = farthest_point_sample(gather_points(pos0, idx1), valid1, m2)
    return idx1, idx2


def build_plan(points_bn3: torch.Tensor, valid_bn: torch.Tensor, cfg: BackboneConfig,
               out_cols: torch.Tensor | None = None, fps: tuple[torch.Tensor, torch.Tensor] | None = None) -> SamplingPlan:
    """FPS (or cached FPS indices), ball queries and k-NN interpolation maps, with no gradients."""
    with torch.no_grad():
        valid_bn = valid_bn.bool()
        pos0, scale_b = normalize_positions(points_bn3.float(), valid_bn)
        b, n, _ = pos0.shape
        if fps is None:
            fps = fps_indices(points_bn3, valid_bn, cfg)
        idx1, idx2 = fps[0].long(), fps[1].long()
        ar = lambda m: torch.arange(m, device=pos0.device).unsqueeze(0)  # noqa: E731
        n_valid = valid_bn.sum(1, keepdim=True)
        valid1 = ar(idx1.shape[1]) < n_valid
        valid2 = ar(idx2.shape[1]) < valid1.sum(1, keepdim=True)
        pos1 = gather_points(pos0, idx1)
        nbr1, _ = ball_query(pos0, valid_bn, pos1, cfg.sa1_radius, cfg.max_neighbors)
        pos2 = gather_points(pos1, idx2)
        nbr2, _ = ball_query(pos1, valid1, pos2, cfg.sa2_radius, cfg.max_neighbors)
        up2_idx, up2_w = knn_weights(pos2, valid2, pos1, cfg.interp_k)
        if out_cols is None:
            out_cols = torch.arange(n, device=pos0.device)
        up1_idx, up1_w = knn_weights(pos1, valid1, pos0[:, out_cols], cfg.interp_k)
    return SamplingPlan(pos0, valid_bn, scale_b, idx1, pos1, valid1, nbr1, idx2, pos2, valid2, nbr2,
                        up2_idx, up2_w, out_cols, up1_idx, up1_w)


# ----------------------------------------------------------------------------- modules
def mlp(channels: list[int], last_act: bool = True) -> nn.Sequential:
    """Linear+ReLU stack (no batch norm: padded points would pollute the statistics)."""
    layers: list[nn.Module] = []
    for i in range(len(channels) - 1):
        layers.append(nn.Linear(channels[i], channels[i + 1]))
        if i < len(channels) - 2 or last_act:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    """PointConv-style SA: MLP([x_j, p_j - p_c]) over each ball, max over neighbours.

    The first layer is linear, so W[x_j, p_j - p_c] = (W_x x_j + W_p p_j) - W_p p_c: it is applied
    once per point and per centre and then gathered, instead of once per (centre, neighbour) pair.
    """

    def __init__(self, in_ch: int, channels: list[int]):
        super().__init__()
        self.lin_x = nn.Linear(in_ch, channels[0])
        self.lin_p = nn.Linear(3, channels[0], bias=False)
        self.rest = mlp(channels)

    def forward(self, x_bnc, pos_bn3, center_bm3, nbr_bmk):
        h_bnc = self.lin_x(x_bnc) + self.lin_p(pos_bn3)
        h_bmkc = gather_points(h_bnc, nbr_bmk) - self.lin_p(center_bm3).unsqueeze(2)
        # masked neighbour slots repeat the first (always inside) neighbour, so a plain max is exact
        return self.rest(torch.relu(h_bmkc)).amax(dim=2)


class GlobalSetAbstraction(nn.Module):
    """MLP([x, p]) on all valid points, max-pooled to one global feature per sample."""

    def __init__(self, in_ch: int, channels: list[int]):
        super().__init__()
        self.net = mlp([in_ch + 3] + channels)

    def forward(self, x_bmc, pos_bm3, valid_bm):
        h = self.net(torch.cat([x_bmc, pos_bm3], dim=-1))
        return h.masked_fill(~valid_bm.unsqueeze(-1), float("-inf")).amax(dim=1)


class PointNet2Seg(nn.Module):
    """Segmentation-style PointNet++: per-point features (B, len(out_cols), out_dim) + global feature."""

    def __init__(self, in_features: int, cfg: BackboneConfig):
        super().__init__()
        self.cfg = cfg
        self.sa1 = SetAbstraction(in_features, cfg.sa1_mlp)
        c1 = cfg.sa1_mlp[-1]
        self.sa2 = SetAbstraction(c1, cfg.sa2_mlp)
        c2 = cfg.sa2_mlp[-1]
        self.sa3 = GlobalSetAbstraction(c2, cfg.global_mlp)
        c3 = cfg.global_mlp[-1]
        self.fp3 = mlp([c3 + c2] + cfg.fp3_mlp)
        self.fp2 = mlp([cfg.fp3_mlp[-1] + c1] + cfg.fp2_mlp)
        self.fp1 = mlp([cfg.fp2_mlp[-1] + in_features] + cfg.fp1_mlp)
        self.out_dim = cfg.fp1_mlp[-1]
        self.global_dim = c3

    def forward(self, x_bnc: torch.Tensor, plan: SamplingPlan) -> tuple[torch.Tensor, torch.Tensor]:
        p = plan
        x1 = self.sa1(x_bnc, p.pos0_bn3, p.pos1_bm3, p.nbr1_bmk)
        x2 = self.sa2(x1, p.pos1_bm3, p.pos2_bm3, p.nbr2_bmk)
        g_bc = self.sa3(x2, p.pos2_bm3, p.valid2_bm)
        # FP k=1 from the single global point is a broadcast
        h2 = self.fp3(torch.cat([g_bc.unsqueeze(1).expand(-1, x2.shape[1], -1), x2], dim=-1))
        h1 = self.fp2(torch.cat([interpolate(h2, p.up2_idx, p.up2_w), x1], dim=-1))
        h0 = self.fp1(torch.cat([interpolate(h1, p.up1_idx, p.up1_w), x_bnc[:, p.out_cols]], dim=-1))
        return h0, g_bc
