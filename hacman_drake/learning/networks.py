"""Actor map (per-point motion) and twin critic map (per-point Q) on separate PointNet++ backbones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from hacman_drake.envs.spaces import ActionLayout
from hacman_drake.learning.configs import Config, NetworkConfig
from hacman_drake.learning.hardware import resolve_precision
from hacman_drake.learning.pointnet2 import PointNet2Seg, SamplingPlan, build_plan, mlp

# Per-point input features by goal encoding (xyz itself enters through the SA layers):
#   flow            object mask + goal flow xyz (HACMan)
#   goal_transform  object mask + the goal transform as 7 numbers at every object point ("No Flow (Goal Pose)")
#   goal_pc         object mask + goal label, over the observed points and the goal cloud ("No Flow (Goal PC)")
GOAL_ENCODINGS = {"flow": 4, "goal_transform": 8, "goal_pc": 2}
IN_FEATURES = GOAL_ENCODINGS["flow"]


def autocast(device: torch.device, precision: str):
    """bf16 autocast over a network pass when the config asks for it, or says "auto" on a device with
    native bf16 (learning/hardware.py); outputs are cast back to fp32."""
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16,
                          enabled=resolve_precision(precision, device) == "bf16")


def point_features(flow_bn3: torch.Tensor, object_mask_bn: torch.Tensor, valid_bn: torch.Tensor,
                   scale_b: torch.Tensor) -> torch.Tensor:
    """[object mask, flow] per point; flow scaled like the positions so geometry stays consistent."""
    v = valid_bn.to(flow_bn3.dtype).unsqueeze(-1)
    flow = flow_bn3 / scale_b.view(-1, 1, 1) * v
    return torch.cat([object_mask_bn.to(flow_bn3.dtype).unsqueeze(-1) * v, flow], dim=-1)


def _masked_mean(x_bnk: torch.Tensor, m_bn: torch.Tensor) -> torch.Tensor:
    w = m_bn.to(x_bnk.dtype).unsqueeze(-1)
    return (x_bnk * w).sum(1) / w.sum(1).clamp_min(1.0)


def matrix_to_quaternion(R_b33: torch.Tensor) -> torch.Tensor:
    """(B, 4) unit quaternions (w, x, y, z), w >= 0, of rotation matrices (B, 3, 3).

    Shepperd's method: the largest of w, x, y, z comes from a square root, the others from
    differences divided by it, so no component is the square root of a rounding error."""
    m = R_b33
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    cands = torch.stack([  # each row: 4 * (w, x, y, z) * (the component that is largest)
        torch.stack([1 + m00 + m11 + m22, m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], -1),
        torch.stack([m[:, 2, 1] - m[:, 1, 2], 1 + m00 - m11 - m22, m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0]], -1),
        torch.stack([m[:, 0, 2] - m[:, 2, 0], m[:, 0, 1] + m[:, 1, 0], 1 - m00 + m11 - m22, m[:, 1, 2] + m[:, 2, 1]], -1),
        torch.stack([m[:, 1, 0] - m[:, 0, 1], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1], 1 - m00 - m11 + m22], -1),
    ], 1)  # (B, 4 branches, 4)
    diag = torch.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    best = diag.argmax(-1)
    q = cands[torch.arange(len(m), device=m.device), best]
    q = q / q.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    return torch.where(q[:, :1] < 0, -q, q)


def goal_transform_b7(points_bn3: torch.Tensor, flow_bn3: torch.Tensor, obj_bn: torch.Tensor,
                      scale_b: torch.Tensor) -> torch.Tensor:
    """The goal as a 7-vector per sample: displacement of the object's centroid (scaled like the
    positions) and the rotation as a quaternion, the rigid fit (Kabsch) of observed -> goal points.

    The goal flow of a rigid object is exactly such a transform, so this carries the same goal
    information as the flow, only not per point: the ablation the paper calls "Goal Pose"."""
    c_b3 = _masked_mean(points_bn3, obj_bn)
    d_b3 = _masked_mean(flow_bn3, obj_bn)
    w = obj_bn.to(points_bn3.dtype).unsqueeze(-1)
    p = (points_bn3 - c_b3.unsqueeze(1)) * w
    q = (points_bn3 + flow_bn3 - (c_b3 + d_b3).unsqueeze(1)) * w
    U, _, Vh = torch.linalg.svd(p.transpose(1, 2) @ q)
    det = torch.det(Vh.transpose(1, 2) @ U.transpose(1, 2))
    D = torch.diag_embed(torch.stack([torch.ones_like(det), torch.ones_like(det), det.sign()], -1))
    R = Vh.transpose(1, 2) @ D @ U.transpose(1, 2)
    few = obj_bn.sum(1) < 3  # too few points to fit a rotation: identity
    R = torch.where(few.view(-1, 1, 1), torch.eye(3, dtype=R.dtype, device=R.device).expand_as(R), R)
    return torch.cat([d_b3 / scale_b.view(-1, 1), matrix_to_quaternion(R)], -1)


def _used_pd(layout: ActionLayout) -> torch.Tensor:
    """(P, D) float mask of the motion entries each primitive reads (the rest are held at 0)."""
    return torch.as_tensor(np.stack([layout.used(k) for k in range(layout.num_primitives)]), dtype=torch.float32)


class ActorMap(nn.Module):
    """Per-point motion parameters in [-1, 1]^D (or one vector for all points: "No Actor Map").

    D is the action layout's motion width (3 for HACMan's push). With several primitives there is
    one head per primitive and the output is (B, N, P, D), entries a primitive does not read at 0.
    """

    def __init__(self, cfg: NetworkConfig, in_features: int = IN_FEATURES, layout: ActionLayout | None = None):
        super().__init__()
        layout = layout or ActionLayout()
        self.backbone = PointNet2Seg(in_features, cfg.backbone)
        self.per_point = cfg.actor_map
        self.query = cfg.point_features == "global_query"
        point_dim = self.backbone.global_dim + 3 if self.query else self.backbone.out_dim
        in_dim = point_dim if self.per_point else self.backbone.global_dim
        self.num_primitives, self.motion_dim = layout.num_primitives, layout.motion_dim
        if self.num_primitives == 1:  # HACMan's single head (and its state-dict names)
            self.head = mlp([in_dim] + cfg.actor_mlp + [self.motion_dim], last_act=False)
        else:
            self.heads = nn.ModuleList(mlp([in_dim] + cfg.actor_mlp + [self.motion_dim], last_act=False)
                                       for _ in range(self.num_primitives))
            self.register_buffer("used_pd", _used_pd(layout), persistent=False)
        self.precision = cfg.precision

    def _preact(self, h: torch.Tensor) -> torch.Tensor:
        """The heads' outputs before tanh, (..., D) or (..., P, D) with unread entries at 0."""
        if self.num_primitives == 1:
            return self.head(h).float()
        return torch.stack([head(h).float() for head in self.heads], dim=-2) * self.used_pd

    def _out(self, h: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self._preact(h))  # tanh(0) = 0 keeps the unread entries at 0

    def forward(self, x_bnc: torch.Tensor, plan: SamplingPlan, preact: bool = False):
        """Motions (B, N, D); with `preact`, (motions, pre-tanh outputs) for the actor's update."""
        if not self.query:
            plan.up1()  # the lazy k-NN map, built here and not inside the (compiled) backbone
        with autocast(x_bnc.device, self.precision):
            f_bnc, g_bc = (self.backbone.query_features if self.query else self.backbone)(x_bnc, plan)
            if self.per_point:
                z = self._preact(f_bnc)
            else:
                z = self._preact(g_bc).unsqueeze(1)
                z = z.expand(-1, f_bnc.shape[1], *z.shape[2:])
            a = torch.tanh(z)
            return (a, z) if preact else a

    def forward_at(self, x_bnc: torch.Tensor, plan: SamplingPlan, query: "QueryPoints") -> torch.Tensor:
        """Motion at query points outside the set (B, q, D): see `ObsBatch.queries`."""
        with autocast(x_bnc.device, self.precision):
            return self._out(self.backbone.forward_at(x_bnc, plan, query.x_bqc, query.up))


def dense_map_supported(cfg: Config) -> bool:
    """Whether the maps can be evaluated at query points (`obs.dense_map`): HACMan's per-point
    segmentation maps (point contact, not a continuous baseline), one primitive, the flow goal encoding."""
    return (cfg.algo.contact_mode == "point" and cfg.network.point_features == "segmentation"
            and cfg.network.actor_map and cfg.action.layout.num_primitives == 1 and cfg.obs.goal_encoding == "flow")


def check_dense_map(cfg: Config, wanted: bool) -> None:
    """Refuse `obs.dense_map`, `obs.map_subsamples` or `algo.explore_map_subsamples` (wanted) where
    the networks of `cfg` have no per-point map to score, when the policy is built: ignoring it
    would show a user the plain maps (or a baseline's one action) as dense ones."""
    if wanted and not dense_map_supported(cfg):
        raise ValueError(f"obs.dense_map=true (and obs.map_subsamples, algo.explore_map_subsamples > 1) needs "
                         f"HACMan's per-point maps with one primitive and the flow goal encoding; config "
                         f"{cfg.name!r} (contact_mode={cfg.algo.contact_mode}, point_features="
                         f"{cfg.network.point_features}, actor_map={cfg.network.actor_map}, primitives="
                         f"{cfg.action.layout.num_primitives}, goal_encoding={cfg.obs.goal_encoding}) has none to "
                         f"score: drop the override")


class CriticMap(nn.Module):
    """Per-point features f_i and twin heads Q_k(f_i, a_i), each an MLP over [f_i, a_i].

    With several primitives each has its own pair of heads: Q (B, N, P) from motions (B, N, P, D).
    """

    def __init__(self, cfg: NetworkConfig, in_features: int = IN_FEATURES, layout: ActionLayout | None = None):
        super().__init__()
        layout = layout or ActionLayout()
        self.backbone = PointNet2Seg(in_features, cfg.backbone)
        self.query = cfg.point_features == "global_query"
        d = (self.backbone.global_dim + 3 if self.query else self.backbone.out_dim) + layout.motion_dim
        self.num_primitives = layout.num_primitives
        if self.num_primitives == 1:
            self.q1 = mlp([d] + cfg.critic_mlp + [1], last_act=False)
            self.q2 = mlp([d] + cfg.critic_mlp + [1], last_act=False)
        else:
            self.q1s = nn.ModuleList(mlp([d] + cfg.critic_mlp + [1], last_act=False) for _ in range(self.num_primitives))
            self.q2s = nn.ModuleList(mlp([d] + cfg.critic_mlp + [1], last_act=False) for _ in range(self.num_primitives))
        self.precision = cfg.precision

    def features(self, x_bnc: torch.Tensor, plan: SamplingPlan, points_br: torch.Tensor | None = None) -> torch.Tensor:
        """Per-point features at plan.out_cols, or at `points_br` only (B, r full-point indices);
        in bf16 under bf16 precision (they only feed the Q heads).

        The plan's k-NN maps are built here, eagerly: a numba search inside a compiled backbone
        is a graph break (5 per critic pass at 400+400 points), which splits its fused kernels."""
        if self.query:
            with autocast(x_bnc.device, self.precision):
                return self.backbone.query_features(x_bnc, plan, points_br)[0]
        if points_br is None:
            plan.up1()
            with autocast(x_bnc.device, self.precision):
                return self.backbone(x_bnc, plan)[0]
        up_at = plan.up1_at(points_br)
        with autocast(x_bnc.device, self.precision):
            return self.backbone(x_bnc, plan, points_br, up_at)[0]

    def features_at(self, x_bnc: torch.Tensor, plan: SamplingPlan, query: "QueryPoints") -> torch.Tensor:
        """Per-point features at query points outside the set (B, q, C): see `ObsBatch.queries`."""
        with autocast(x_bnc.device, self.precision):
            return self.backbone.forward_at(x_bnc, plan, query.x_bqc, query.up)

    def _heads(self, heads, f: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """Per-primitive Q: f (..., C), a (..., P, D) -> (..., P)."""
        return torch.stack([head(torch.cat([f, a[..., k, :].to(f.dtype)], -1)).squeeze(-1).float()
                            for k, head in enumerate(heads)], -1)

    def q(self, f_bnc: torch.Tensor, a_bn3: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        with autocast(f_bnc.device, self.precision):
            if self.num_primitives > 1:
                return self._heads(self.q1s, f_bnc, a_bn3), self._heads(self.q2s, f_bnc, a_bn3)
            h = torch.cat([f_bnc, a_bn3.to(f_bnc.dtype)], dim=-1)
            return self.q1(h).squeeze(-1).float(), self.q2(h).squeeze(-1).float()

    def q1_only(self, f_bnc: torch.Tensor, a_bn3: torch.Tensor) -> torch.Tensor:
        with autocast(f_bnc.device, self.precision):
            if self.num_primitives > 1:
                return self._heads(self.q1s, f_bnc, a_bn3)
            return self.q1(torch.cat([f_bnc, a_bn3.to(f_bnc.dtype)], dim=-1)).squeeze(-1).float()

    def q_chosen(self, f_bc: torch.Tensor, a_bd: torch.Tensor, primitive_b: torch.Tensor | None
                 ) -> tuple[torch.Tensor, torch.Tensor]:
        """Twin Q at each sample's chosen point (features f_bc) for its motion and primitive."""
        if self.num_primitives == 1:
            return self.q(f_bc, a_bd)
        with autocast(f_bc.device, self.precision):
            idx = primitive_b.view(-1, 1)
            q1 = torch.cat([h(torch.cat([f_bc, a_bd.to(f_bc.dtype)], -1)).float() for h in self.q1s], -1)
            q2 = torch.cat([h(torch.cat([f_bc, a_bd.to(f_bc.dtype)], -1)).float() for h in self.q2s], -1)
            return q1.gather(1, idx).squeeze(1), q2.gather(1, idx).squeeze(1)


@dataclass
class QueryPoints:
    """Object points scored by the maps without entering the backbone's set (`obs.dense_map`).

    The set (the learner's subsample) is the context; each query point gets the set's level-1
    features interpolated to it plus its own input features, through the last FP layer, which is
    exactly how a point of the set is scored. A query point that is also in the set gets the same
    values it gets there.
    """

    x_bqc: torch.Tensor  # per-point input features (object mask, scaled flow), as ObsBatch.x_bnc
    up: tuple[torch.Tensor, torch.Tensor]  # level1 -> query k-NN interpolation (idx, w)


class ObsBatch:
    """A batch of learner observations as tensors plus the shared sampling plan.

    Per-point outputs live on `cols` (columns with a candidate in some sample); `candidates_bc`
    is the candidate mask on those columns and `col_of` maps a full point index to its column.
    With `goal="goal_pc"` the goal cloud (object points moved by their flow) is appended after the
    N observed points; it is seen by the backbone but is never a candidate, and outputs keep N.
    """

    def __init__(self, points_bn3, flow_bn3, object_mask_bn, valid_bn, cfg: NetworkConfig, fps=None,
                 goal: str = "flow", primitive_valid_bnp=None):
        if goal not in GOAL_ENCODINGS:
            raise ValueError(f"unknown goal encoding {goal!r}; known: {sorted(GOAL_ENCODINGS)}")
        self.n_points = valid_bn.shape[1]
        goal_label_bn = None
        if goal == "goal_pc":
            obj = (object_mask_bn > 0.5) & valid_bn.bool()
            points_bn3 = torch.cat([points_bn3, points_bn3 + flow_bn3 * obj.unsqueeze(-1)], 1)
            goal_label_bn = torch.cat([torch.zeros_like(object_mask_bn), obj.to(object_mask_bn.dtype)], 1)
            valid_bn = torch.cat([valid_bn.bool(), obj], 1)
            object_mask_bn = torch.cat([object_mask_bn, torch.zeros_like(object_mask_bn)], 1)
            fps = None  # a stored plan covers the N observed points only
        self.valid_bn = valid_bn.bool()
        self.candidates_bn = self.valid_bn & (object_mask_bn > 0.5)
        n = self.valid_bn.shape[1]
        self.cols = self.candidates_bn.any(0).nonzero().squeeze(-1)
        if self.cols.numel() == 0:  # no candidates anywhere: keep one column so shapes stay valid
            self.cols = torch.zeros(1, dtype=torch.long, device=self.valid_bn.device)
        self.candidates_bc = self.candidates_bn[:, self.cols]
        self.col_of = torch.full((n,), -1, dtype=torch.long, device=self.valid_bn.device)
        self.col_of[self.cols] = torch.arange(len(self.cols), device=self.valid_bn.device)
        # (B, C', P): a (point, primitive) pair is a candidate where the primitive's precondition holds
        self.candidates_bcp = None
        if primitive_valid_bnp is not None:
            self.candidates_bcp = self.candidates_bc.unsqueeze(-1) & (primitive_valid_bnp[:, self.cols] > 0.5)
        self.plan = build_plan(points_bn3, self.valid_bn, cfg.backbone, self.cols, fps)
        if goal == "flow":  # the default path builds only what it uses
            self.x_bnc = point_features(flow_bn3.float(), object_mask_bn.float(), self.valid_bn, self.plan.scale_b)
            return
        v = self.valid_bn.float().unsqueeze(-1)
        mask_bn1 = object_mask_bn.float().unsqueeze(-1) * v
        if goal == "goal_transform":
            g_b7 = goal_transform_b7(points_bn3.float(), flow_bn3.float(), self.candidates_bn, self.plan.scale_b)
            self.x_bnc = torch.cat([mask_bn1, g_b7.unsqueeze(1) * mask_bn1], -1)
        else:
            self.x_bnc = torch.cat([mask_bn1, goal_label_bn.float().unsqueeze(-1) * v], -1)

    def queries(self, points_bq3: torch.Tensor, flow_bq3: torch.Tensor, valid_bq: torch.Tensor) -> QueryPoints:
        """Object points outside the set, in the set's frame, for `forward_at` / `features_at`
        (the flow goal encoding: `dense_map_supported`)."""
        valid_bq = valid_bq.bool()
        pos_bq3 = self.plan.normalize(points_bq3.float(), valid_bq)
        x_bqc = point_features(flow_bq3.float(), valid_bq.float(), valid_bq, self.plan.scale_b)
        return QueryPoints(x_bqc, self.plan.up1_query(pos_bq3))

    def to_full(self, v_bc: torch.Tensor, fill: float = 0.0) -> torch.Tensor:
        """Scatter per-column values (B, C', ...) back to all N observed points."""
        b, n = self.valid_bn.shape[0], self.n_points
        out = torch.full((b, n, *v_bc.shape[2:]), fill, dtype=v_bc.dtype, device=v_bc.device)
        out[:, self.cols] = v_bc
        return out

    @classmethod
    def from_arrays(cls, obs: dict, cfg: NetworkConfig, device: torch.device, goal: str = "flow") -> "ObsBatch":
        t = {k: torch.as_tensor(obs[k], device=device) for k in ("points", "flow", "object_mask", "valid")}
        fps = None
        if "fps1" in obs and "fps2" in obs:
            fps = (torch.as_tensor(obs["fps1"], device=device).long(), torch.as_tensor(obs["fps2"], device=device).long())
        pv = torch.as_tensor(obs["primitive_valid"], device=device) if "primitive_valid" in obs else None
        return cls(t["points"].float(), t["flow"].float(), t["object_mask"].float(), t["valid"], cfg, fps, goal, pv)
