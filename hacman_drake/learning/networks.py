"""Actor map (per-point motion) and twin critic map (per-point Q) on separate PointNet++ backbones."""

from __future__ import annotations

import torch
from torch import nn

from hacman_drake.learning.configs import NetworkConfig
from hacman_drake.learning.pointnet2 import PointNet2Seg, SamplingPlan, build_plan, mlp

IN_FEATURES = 4  # object mask + goal flow xyz (xyz itself enters through the SA layers)


def autocast(device: torch.device, precision: str):
    """bf16 autocast over a network pass when the config asks for it (outputs are cast back to fp32)."""
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16, enabled=precision == "bf16")


def point_features(flow_bn3: torch.Tensor, object_mask_bn: torch.Tensor, valid_bn: torch.Tensor,
                   scale_b: torch.Tensor) -> torch.Tensor:
    """[object mask, flow] per point; flow scaled like the positions so geometry stays consistent."""
    v = valid_bn.to(flow_bn3.dtype).unsqueeze(-1)
    flow = flow_bn3 / scale_b.view(-1, 1, 1) * v
    return torch.cat([object_mask_bn.to(flow_bn3.dtype).unsqueeze(-1) * v, flow], dim=-1)


class ActorMap(nn.Module):
    """Per-point motion parameters in [-1, 1]^3 (or one vector for all points: "No Actor Map")."""

    def __init__(self, cfg: NetworkConfig):
        super().__init__()
        self.backbone = PointNet2Seg(IN_FEATURES, cfg.backbone)
        self.per_point = cfg.actor_map
        in_dim = self.backbone.out_dim if self.per_point else self.backbone.global_dim
        self.head = mlp([in_dim] + cfg.actor_mlp + [3], last_act=False)
        self.precision = cfg.precision

    def forward(self, x_bnc: torch.Tensor, plan: SamplingPlan) -> torch.Tensor:
        with autocast(x_bnc.device, self.precision):
            f_bnc, g_bc = self.backbone(x_bnc, plan)
            if self.per_point:
                return torch.tanh(self.head(f_bnc).float())
            return torch.tanh(self.head(g_bc).float()).unsqueeze(1).expand(-1, f_bnc.shape[1], -1)


class CriticMap(nn.Module):
    """Per-point features f_i and twin heads Q_k(f_i, a_i), each an MLP over [f_i, a_i]."""

    def __init__(self, cfg: NetworkConfig):
        super().__init__()
        self.backbone = PointNet2Seg(IN_FEATURES, cfg.backbone)
        d = self.backbone.out_dim + 3
        self.q1 = mlp([d] + cfg.critic_mlp + [1], last_act=False)
        self.q2 = mlp([d] + cfg.critic_mlp + [1], last_act=False)
        self.precision = cfg.precision

    def features(self, x_bnc: torch.Tensor, plan: SamplingPlan, points_br: torch.Tensor | None = None) -> torch.Tensor:
        """Per-point features at plan.out_cols, or at `points_br` only (B, r full-point indices);
        in bf16 under bf16 precision (they only feed the Q heads)."""
        with autocast(x_bnc.device, self.precision):
            return self.backbone(x_bnc, plan, points_br)[0]

    def q(self, f_bnc: torch.Tensor, a_bn3: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        with autocast(f_bnc.device, self.precision):
            h = torch.cat([f_bnc, a_bn3.to(f_bnc.dtype)], dim=-1)
            return self.q1(h).squeeze(-1).float(), self.q2(h).squeeze(-1).float()

    def q1_only(self, f_bnc: torch.Tensor, a_bn3: torch.Tensor) -> torch.Tensor:
        with autocast(f_bnc.device, self.precision):
            return self.q1(torch.cat([f_bnc, a_bn3.to(f_bnc.dtype)], dim=-1)).squeeze(-1).float()


class ObsBatch:
    """A batch of learner observations as tensors plus the shared sampling plan.

    Per-point outputs live on `cols` (columns with a candidate in some sample); `candidates_bc`
    is the candidate mask on those columns and `col_of` maps a full point index to its column.
    """

    def __init__(self, points_bn3, flow_bn3, object_mask_bn, valid_bn, cfg: NetworkConfig, fps=None):
        self.valid_bn = valid_bn.bool()
        self.candidates_bn = self.valid_bn & (object_mask_bn > 0.5)
        n = self.valid_bn.shape[1]
        self.cols = self.candidates_bn.any(0).nonzero().squeeze(-1)
        if self.cols.numel() == 0:  # no candidates anywhere: keep one column so shapes stay valid
            self.cols = torch.zeros(1, dtype=torch.long, device=self.valid_bn.device)
        self.candidates_bc = self.candidates_bn[:, self.cols]
        self.col_of = torch.full((n,), -1, dtype=torch.long, device=self.valid_bn.device)
        self.col_of[self.cols] = torch.arange(len(self.cols), device=self.valid_bn.device)
        self.plan = build_plan(points_bn3, self.valid_bn, cfg.backbone, self.cols, fps)
        self.x_bnc = point_features(flow_bn3.float(), object_mask_bn.float(), self.valid_bn, self.plan.scale_b)

    def to_full(self, v_bc: torch.Tensor, fill: float = 0.0) -> torch.Tensor:
        """Scatter per-column values (B, C', ...) back to all N points."""
        b, n = self.valid_bn.shape
        out = torch.full((b, n, *v_bc.shape[2:]), fill, dtype=v_bc.dtype, device=v_bc.device)
        out[:, self.cols] = v_bc
        return out

    @classmethod
    def from_arrays(cls, obs: dict, cfg: NetworkConfig, device: torch.device) -> "ObsBatch":
        t = {k: torch.as_tensor(obs[k], device=device) for k in ("points", "flow", "object_mask", "valid")}
        fps = None
        if "fps1" in obs and "fps2" in obs:
            fps = (torch.as_tensor(obs["fps1"], device=device).long(), torch.as_tensor(obs["fps2"], device=device).long())
        return cls(t["points"].float(), t["flow"].float(), t["object_mask"].float(), t["valid"], cfg, fps)
