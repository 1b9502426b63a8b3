"""Dense-torch PointNet++ (segmentation style) on batched, padded point sets.

PyG's sampling operators need a compiled extension that is not served for this torch, so the three
sampling operators (farthest-point sampling, ball query, k-NN inverse-distance interpolation) are
written here on dense (B, N, .) tensors with a validity mask. They depend only on xyz, so they are
computed once per observation batch (`SamplingPlan`) and shared by the actor, the critic and their
target copies.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.utils.checkpoint import checkpoint

from hacman_drake.learning import neighbours_cpu
from hacman_drake.learning.configs import BackboneConfig


# ----------------------------------------------------------------------------- sampling operators
# On CPU the three searches run as numba loops (neighbours_cpu); elsewhere (CUDA) as the dense
# torch versions below, which return the same indices. Both are tested against each other.
def _use_cpu_kernels(t: torch.Tensor) -> bool:
    return t.device.type == "cpu" and neighbours_cpu.AVAILABLE


def _np(t: torch.Tensor) -> np.ndarray:
    return t.detach().contiguous().numpy()


def farthest_point_sample(pos_bn3: torch.Tensor, valid_bn: torch.Tensor, m: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices (B, m) of m farthest points among valid ones, starting at the first valid point.

    When a sample has fewer than m valid points the surplus centroids repeat chosen points and are
    marked invalid in the returned mask (B, m), so they never count twice downstream.
    """
    valid_bn = valid_bn.bool()
    if _use_cpu_kernels(pos_bn3):
        idx_bm = torch.from_numpy(neighbours_cpu.farthest_point_sample(_np(pos_bn3.float()), _np(valid_bn), m))
    else:
        idx_bm = _fps_dense(pos_bn3, valid_bn, m)
    n_valid_b = valid_bn.sum(1)
    valid_bm = torch.arange(m, device=pos_bn3.device).unsqueeze(0) < n_valid_b.unsqueeze(1)
    return idx_bm, valid_bm


def _fps_dense(pos_bn3: torch.Tensor, valid_bn: torch.Tensor, m: int) -> torch.Tensor:
    """Batched torch FPS: one vectorised step per centroid (a GPU runs each step in microseconds)."""
    b, n, _ = pos_bn3.shape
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
    return idx_bm


def _sq_dist(a_bm3: torch.Tensor, b_bn3: torch.Tensor) -> torch.Tensor:
    """(B, m, n) squared distances summed as dx^2 + dy^2 + dz^2 (the CPU kernels' exact order)."""
    return (a_bm3.unsqueeze(2) - b_bn3.unsqueeze(1)).square().sum(-1)


def ball_query(
    pos_bn3: torch.Tensor, valid_bn: torch.Tensor, center_bm3: torch.Tensor, radius: float, k: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Up to k valid neighbours within `radius` of each centre, lowest point index first.

    Returns idx (B, m, k) and mask (B, m, k); masked-out slots point at the first neighbour.
    """
    n = pos_bn3.shape[1]
    k = min(k, n)
    if _use_cpu_kernels(pos_bn3):
        idx, cnt = neighbours_cpu.ball_query(_np(pos_bn3), _np(valid_bn.bool()), _np(center_bm3), radius, k)
        idx_bmk, cnt_bm = torch.from_numpy(idx), torch.from_numpy(cnt)
    else:
        # sort key: inside points by index, then outside ones; the k smallest keys are the answer
        inside_bmn = (_sq_dist(center_bm3, pos_bn3) <= radius * radius) & valid_bn.bool().unsqueeze(1)
        ar = torch.arange(n, device=pos_bn3.device, dtype=torch.int32)
        key_bmn = torch.where(inside_bmn, ar, ar + n)
        key_bmk = torch.topk(key_bmn, k, dim=-1, largest=False, sorted=True).values
        cnt_bm = inside_bmn.sum(-1)
        idx_bmk = torch.where(key_bmk < n, key_bmk, key_bmk[..., :1] % n).long()
    mask_bmk = torch.arange(k, device=pos_bn3.device) < cnt_bm.unsqueeze(-1)
    idx_bmk = torch.where(mask_bmk, idx_bmk, idx_bmk[..., :1])
    return idx_bmk.to(pos_bn3.device), mask_bmk


def knn_weights(
    src_bm3: torch.Tensor, src_valid_bm: torch.Tensor, dst_bn3: torch.Tensor, k: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """k nearest valid sources of each destination and normalised inverse-squared-distance weights.

    Returns idx (B, n, k) and weights (B, n, k) summing to 1 (as PyG's knn_interpolate).
    """
    k = min(k, src_bm3.shape[1])
    if _use_cpu_kernels(src_bm3):
        idx, w = neighbours_cpu.knn_weights(_np(src_bm3), _np(src_valid_bm.bool()), _np(dst_bn3), k)
        return torch.from_numpy(idx), torch.from_numpy(w)
    d2_bnm = _sq_dist(dst_bn3, src_bm3).masked_fill(~src_valid_bm.bool().unsqueeze(1), float("inf"))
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
    """Weighted sum of source features at k-NN indices -> (B, n, C).

    The k (3) terms are added one slice at a time, in the order a reduction over dim -2 adds
    them: torch's reduction over a middle dimension is slow on CPU (see max_over_neighbours)."""
    w_bnk1 = w_bnk.unsqueeze(-1).to(feat_bmc.dtype)
    out_bnc = gather_points(feat_bmc, idx_bnk[:, :, 0]) * w_bnk1[:, :, 0]
    for j in range(1, idx_bnk.shape[2]):  # one gather per slice: backward scatters into (B, m, C) only
        out_bnc = out_bnc + gather_points(feat_bmc, idx_bnk[:, :, j]) * w_bnk1[:, :, j]
    return out_bnc


def normalize_positions(pos_bn3: torch.Tensor, valid_bn: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Centre on the mean of valid points and scale into the unit ball; returns (pos, scale_b)."""
    pos, scale_b, _ = _normalize(pos_bn3, valid_bn)
    return pos, scale_b


def _normalize(pos_bn3: torch.Tensor, valid_bn: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """normalize_positions and the frame's origin (B, 1, 3), which query points outside the set need."""
    v_bn1 = valid_bn.unsqueeze(-1).to(pos_bn3.dtype)
    centre_b13 = (pos_bn3 * v_bn1).sum(1, keepdim=True) / v_bn1.sum(1, keepdim=True).clamp_min(1.0)
    rel_bn3 = (pos_bn3 - centre_b13) * v_bn1
    scale_b = rel_bn3.norm(dim=-1).amax(dim=1).clamp_min(1e-6)
    return rel_bn3 / scale_b.view(-1, 1, 1), scale_b, centre_b13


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
    interp_k: int
    _up1: tuple[torch.Tensor, torch.Tensor] | None = None
    centre_b13: torch.Tensor | None = None  # the normalised frame's origin in the input's frame

    def up1(self) -> tuple[torch.Tensor, torch.Tensor]:
        """level1 -> level0[out_cols] k-NN interpolation (idx, w), computed on first use: a critic
        step only needs it at the chosen points (`up1_at`), so most updates never build it for s."""
        if self._up1 is None:
            with torch.no_grad():
                self._up1 = knn_weights(self.pos1_bm3, self.valid1_bm, self.pos0_bn3[:, self.out_cols], self.interp_k)
        return self._up1

    def up1_at(self, points_br: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The same interpolation at r level-0 points per sample (B, r full-point indices)."""
        with torch.no_grad():
            return knn_weights(self.pos1_bm3, self.valid1_bm, gather_points(self.pos0_bn3, points_br), self.interp_k)

    def normalize(self, points_bq3: torch.Tensor, valid_bq: torch.Tensor) -> torch.Tensor:
        """Points that are not in the set (dense queries) in the set's normalised frame (0 where invalid)."""
        if self.centre_b13 is None:
            raise ValueError("this sampling plan has no frame origin (build it with build_plan)")
        v_bq1 = valid_bq.bool().unsqueeze(-1).to(points_bq3.dtype)
        return (points_bq3 - self.centre_b13) * v_bq1 / self.scale_b.view(-1, 1, 1)

    def up1_query(self, query_bq3: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """level1 -> normalised query points k-NN interpolation (idx, w), as `up1` for the set's own."""
        with torch.no_grad():
            return knn_weights(self.pos1_bm3, self.valid1_bm, query_bq3, self.interp_k)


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
        pos0, scale_b, centre_b13 = _normalize(points_bn3.float(), valid_bn)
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
    return SamplingPlan(pos0, valid_bn, scale_b, idx1, pos1, valid1, nbr1, idx2, pos2, valid2, nbr2,
                        up2_idx, up2_w, out_cols, cfg.interp_k, centre_b13=centre_b13)


# ----------------------------------------------------------------------------- modules
class PointwiseMLP(nn.Sequential):
    """Linear+ReLU stack applied to the last dimension, run on the 2-D (rows, C) view.

    On an N-D input nn.Linear returns a view of its 2-D product, so an in-place ReLU after it is an
    in-place op on a view, which autograd undoes in backward with full-size copies (CopySlices):
    ~5% of a cpu-config update at 400+400. The parameters and their names are nn.Sequential's."""

    @property
    def ends_in_relu(self) -> bool:
        return len(self) > 0 and isinstance(self[-1], nn.ReLU)

    def forward(self, x: torch.Tensor, last_act: bool = True) -> torch.Tensor:
        """`last_act=False` leaves out a final ReLU, for callers that apply it after a max-pool
        (max and ReLU commute, and the pooled tensor is k times smaller)."""
        lead = x.shape[:-1]
        h = x.reshape(-1, x.shape[-1])
        n = len(self) - 1 if not last_act and self.ends_in_relu else len(self)
        for layer in itertools.islice(self, n):
            h = layer(h)
        return h.view(*lead, h.shape[-1])


def mlp(channels: list[int], last_act: bool = True) -> PointwiseMLP:
    """Linear+ReLU stack (no batch norm: padded points would pollute the statistics).

    ReLUs are in place: a Linear's backward needs its input, not its output, so nothing is lost,
    and the largest activations (one row per centre-neighbour pair) are not allocated twice.
    """
    layers: list[nn.Module] = []
    for i in range(len(channels) - 1):
        layers.append(nn.Linear(channels[i], channels[i + 1]))
        if i < len(channels) - 2 or last_act:
            layers.append(nn.ReLU(inplace=True))
    return PointwiseMLP(*layers)


def _max_slices(h_bmkc: torch.Tensor) -> torch.Tensor:
    out = h_bmkc.select(2, 0).clone()
    for j in range(1, h_bmkc.shape[2]):
        torch.maximum(out, h_bmkc.select(2, j), out=out)
    return out


class _MaxOverNeighbours(torch.autograd.Function):
    """amax over dim 2 with amax's own backward, grad / (number of tied maxima) at every tied slot,
    computed in the same operations, so gradients are bit-identical. Written out because torch's
    AmaxBackward counts the ties in int64 and reduces over the middle dimension: 14% of a
    cpu-config update at 400+400, against ~4% here."""

    @staticmethod
    def forward(ctx, h_bmkc: torch.Tensor) -> torch.Tensor:
        out_bmc = _max_slices(h_bmkc)
        ctx.save_for_backward(h_bmkc, out_bmc)
        return out_bmc

    @staticmethod
    def backward(ctx, g_bmc: torch.Tensor) -> torch.Tensor:
        h_bmkc, out_bmc = ctx.saved_tensors
        mask_bmkc = h_bmkc.eq(out_bmc.unsqueeze(2)).to(g_bmc.dtype)
        count_bmc = mask_bmkc.select(2, 0).clone()
        for j in range(1, mask_bmkc.shape[2]):
            count_bmc.add_(mask_bmkc.select(2, j))
        return mask_bmkc.mul_((g_bmc / count_bmc).unsqueeze(2))


def max_over_neighbours(h_bmkc: torch.Tensor) -> torch.Tensor:
    """max over dim 2. On CPU a loop of in-place maxima over the k slices: torch's reduction over a
    middle dimension ran 5x slower there (36 vs 7 ms on 6.5M values). Under autograd its backward
    splits ties (padding slots repeat the first neighbour) exactly as amax's does (_MaxOverNeighbours).
    (A slice-wise backward that gives each max to its first slot saved ~12% of an SA1 pass but
    moves gradients by float rounding, enough to change the seeded toy run.) On CUDA, and under
    autograd in torch.compile: amax."""
    if h_bmkc.device.type != "cpu":
        return h_bmkc.amax(dim=2)
    if torch.is_grad_enabled() and h_bmkc.requires_grad:
        return h_bmkc.amax(dim=2) if torch.compiler.is_compiling() else _MaxOverNeighbours.apply(h_bmkc)
    return _max_slices(h_bmkc)


class SetAbstraction(nn.Module):
    """PointConv-style SA: MLP([x_j, p_j - p_c]) over each ball, max over neighbours.

    The first layer is linear, so W[x_j, p_j - p_c] = (W_x x_j + W_p p_j) - W_p p_c: it is applied
    once per point and per centre and then gathered, instead of once per (centre, neighbour) pair.

    The pair MLP has one row per (centre, neighbour): at the paper's sizes 655k rows, ~0.3 GB per
    layer, so a pass was bound by memory traffic and page faults. On CPU it runs in chunks of
    about 1M values (`chunk_rows` rows); under autograd each chunk is checkpointed (its
    activations are recomputed in backward instead of stored), which costs one extra chunk
    forward and keeps the working set small. Small activations (under ~8M values) are not
    chunked: there the extra ops cost more than the traffic saved. chunk_rows=0 computes
    everything at once (the default on CUDA, where memory bandwidth is not the limit, and under
    torch.compile, which fuses the pair work so the traffic chunking saves is not there: at paper
    sizes compiled in bf16 unchunked 1.34 s/update vs 3.95 s eager chunked; compiling the chunk
    loop with its checkpoints gave no figure within 7 min).
    """

    def __init__(self, in_ch: int, channels: list[int], chunk_rows: int | None = None):
        super().__init__()
        self.lin_x = nn.Linear(in_ch, channels[0])
        self.lin_p = nn.Linear(3, channels[0], bias=False)
        self.rest = mlp(channels)
        self.chunk_rows = chunk_rows  # None: chunk large activations on CPU only; 0: never

    def _pairs(self, h_bnc: torch.Tensor, hc_bmc: torch.Tensor, nbr_bmk: torch.Tensor) -> torch.Tensor:
        h_bmkc = gather_points(h_bnc, nbr_bmk) - hc_bmc.unsqueeze(2)
        # masked neighbour slots repeat the first (always inside) neighbour, so a plain max is exact;
        # the MLP's last ReLU runs after the max (relu(max) = max(relu), same values and gradients
        # but for exact zeros), on k times fewer values
        pooled_bmc = max_over_neighbours(self.rest(h_bmkc.relu_(), last_act=False))
        return pooled_bmc.relu() if self.rest.ends_in_relu else pooled_bmc

    def forward(self, x_bnc, pos_bn3, center_bm3, nbr_bmk):
        h_bnc = self.lin_x(x_bnc) + self.lin_p(pos_bn3)
        hc_bmc = self.lin_p(center_bm3)
        b, m, k = nbr_bmk.shape
        width = max(l.out_features for l in self.rest if isinstance(l, nn.Linear)) if len(self.rest) else hc_bmc.shape[-1]
        rows = 0 if torch.compiler.is_compiling() else self.chunk_rows
        if rows is None:  # chunk only activations over ~8M values (32 MB fp32), into ~1M-value chunks
            rows = (1 << 20) // width if x_bnc.device.type == "cpu" and b * m * k * width > (8 << 20) else 0
        step = max(1, rows // max(1, b * k)) if rows > 0 else m
        if step >= m:
            return self._pairs(h_bnc, hc_bmc, nbr_bmk)
        recompute = torch.is_grad_enabled() and (h_bnc.requires_grad or hc_bmc.requires_grad)
        outs = []
        for s in range(0, m, step):
            args = (h_bnc, hc_bmc[:, s:s + step], nbr_bmk[:, s:s + step])
            outs.append(checkpoint(self._pairs, *args, use_reentrant=False) if recompute else self._pairs(*args))
        return torch.cat(outs, dim=1)


class GlobalSetAbstraction(nn.Module):
    """MLP([x, p]) on all valid points, max-pooled to one global feature per sample."""

    def __init__(self, in_ch: int, channels: list[int]):
        super().__init__()
        self.net = mlp([in_ch + 3] + channels)

    def forward(self, x_bmc, pos_bm3, valid_bm):
        h = self.net(torch.cat([x_bmc, pos_bm3], dim=-1))
        return h.masked_fill(~valid_bm.unsqueeze(-1), float("-inf")).amax(dim=1)


class PointNet2Cls(nn.Module):
    """Classification-style PointNet++ (the point-cloud baselines, App. B): the set abstractions of
    `PointNet2Seg` and no feature propagation; one global feature (B, global_dim) per cloud."""

    def __init__(self, in_features: int, cfg: BackboneConfig):
        super().__init__()
        self.cfg = cfg
        self.sa1 = SetAbstraction(in_features, cfg.sa1_mlp)
        self.sa2 = SetAbstraction(cfg.sa1_mlp[-1], cfg.sa2_mlp)
        self.sa3 = GlobalSetAbstraction(cfg.sa2_mlp[-1], cfg.global_mlp)
        self.global_dim = cfg.global_mlp[-1]

    def forward(self, x_bnc: torch.Tensor, plan: SamplingPlan) -> torch.Tensor:
        p = plan
        x1 = self.sa1(x_bnc, p.pos0_bn3, p.pos1_bm3, p.nbr1_bmk)
        x2 = self.sa2(x1, p.pos1_bm3, p.pos2_bm3, p.nbr2_bmk)
        return self.sa3(x2, p.pos2_bm3, p.valid2_bm)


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

    def global_feature(self, x_bnc: torch.Tensor, plan: SamplingPlan) -> torch.Tensor:
        """The classification-style global feature (B, global_dim): the set abstractions only."""
        p = plan
        x1 = self.sa1(x_bnc, p.pos0_bn3, p.pos1_bm3, p.nbr1_bmk)
        x2 = self.sa2(x1, p.pos1_bm3, p.pos2_bm3, p.nbr2_bmk)
        return self.sa3(x2, p.pos2_bm3, p.valid2_bm)

    def query_features(self, x_bnc: torch.Tensor, plan: SamplingPlan,
                       points_br: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """[global feature, query location] per point ("global feature + query contact location"
        baseline): at plan.out_cols, or at `points_br`; locations in the plan's normalised frame."""
        g_bc = self.global_feature(x_bnc, plan)
        pos = plan.pos0_bn3[:, plan.out_cols] if points_br is None else gather_points(plan.pos0_bn3, points_br)
        return torch.cat([g_bc.unsqueeze(1).expand(-1, pos.shape[1], -1), pos.to(g_bc.dtype)], -1), g_bc

    def forward(self, x_bnc: torch.Tensor, plan: SamplingPlan, points_br: torch.Tensor | None = None,
                up_at: tuple[torch.Tensor, torch.Tensor] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-point features at plan.out_cols, or only at `points_br` (B, r full-point indices):
        the last FP layer is the only per-point one, so that is all that changes. `up_at`: the
        plan's interpolation at `points_br` when the caller has it (`plan.up1_at(points_br)`)."""
        p = plan
        h1, g_bc = self._level1(x_bnc, p)
        if points_br is None:
            up_idx, up_w = p.up1()
            x0 = x_bnc[:, p.out_cols]
        else:
            up_idx, up_w = up_at if up_at is not None else p.up1_at(points_br)
            x0 = gather_points(x_bnc, points_br)
        h0 = self.fp1(torch.cat([interpolate(h1, up_idx, up_w), x0], dim=-1))
        return h0, g_bc

    def _level1(self, x_bnc: torch.Tensor, p: SamplingPlan) -> tuple[torch.Tensor, torch.Tensor]:
        """Set abstractions, then FP back to level 1: (level-1 features, global feature)."""
        x1 = self.sa1(x_bnc, p.pos0_bn3, p.pos1_bm3, p.nbr1_bmk)
        x2 = self.sa2(x1, p.pos1_bm3, p.pos2_bm3, p.nbr2_bmk)
        g_bc = self.sa3(x2, p.pos2_bm3, p.valid2_bm)
        # FP k=1 from the single global point is a broadcast
        h2 = self.fp3(torch.cat([g_bc.unsqueeze(1).expand(-1, x2.shape[1], -1), x2], dim=-1))
        return self.fp2(torch.cat([interpolate(h2, p.up2_idx, p.up2_w), x1], dim=-1)), g_bc

    def forward_at(self, x_bnc: torch.Tensor, plan: SamplingPlan, x_query_bqc: torch.Tensor,
                   up_query: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        """Per-point features at query points that are not in the set (B, q, out_dim): the set
        gives the context (set abstractions and FP to level 1) and each query point is scored by
        the last FP layer from its own input features and its level-1 neighbours, as a point of
        the set would be. `up_query`: plan.up1_query of the normalised query positions."""
        h1, _ = self._level1(x_bnc, plan)
        return self.fp1(torch.cat([interpolate(h1, *up_query), x_query_bqc], dim=-1))
