"""Function-preserving widening of HACMan's networks (Net2WiderNet with zero fan-out).

A fine-tune may start from a checkpoint whose layers are narrower than this run's (`train
--init-from` with wider `network.*_mlp` widths). Every old unit keeps its weights; each new unit gets
the fresh initialisation of the wider network for its inputs and zero weights out of it, so the wider
networks compute exactly the old Q and motion maps at the first step, and the new units start to
learn from the first gradient (their outputs are non-zero, so the zero weights out of them are not).
This tests whether capacity limits a trained policy without throwing its training away.

Only the per-point segmentation networks (HACMan's, one or more primitives) are handled: the layer
graph below is theirs. Column layout: each layer's old units come first, so a concatenation
[A, B] of widened inputs holds A's old columns, A's new ones, then B's old and new ones.
"""
from __future__ import annotations

from typing import Iterable

import torch

from hacman_drake.learning.configs import NetworkConfig

WIDTH_KEYS = tuple(f"network.backbone.{k}" for k in ("sa1_mlp", "sa2_mlp", "global_mlp", "fp3_mlp", "fp2_mlp",
                                                      "fp1_mlp")) + ("network.critic_mlp", "network.actor_mlp")

Segments = list[tuple[int, int]]  # (old width, new width) of each concatenated input, in order


class WidenError(ValueError):
    pass


def _chain(prefix: str, inputs: Segments, old: list[int], new: list[int]) -> dict[str, Segments]:
    """Input segments of an `mlp` chain: layer j of an nn.Sequential of Linear (+ReLU) is module 2j."""
    out, seg = {}, inputs
    for j, (o, n) in enumerate(zip(old, new)):
        out[f"{prefix}.{2 * j}"] = seg
        seg = [(o, n)]
    return out


def _backbone(prefix: str, old: NetworkConfig, new: NetworkConfig, in_features: int) -> dict[str, Segments]:
    bo, bn = old.backbone, new.backbone
    w = lambda a, b: (a[-1], b[-1])  # noqa: E731 - one layer's (old, new) output width
    segs: dict[str, Segments] = {}
    for name, x_in, co, cn in (("sa1", [(in_features, in_features)], bo.sa1_mlp, bn.sa1_mlp),
                               ("sa2", [w(bo.sa1_mlp, bn.sa1_mlp)], bo.sa2_mlp, bn.sa2_mlp)):
        segs[f"{prefix}.{name}.lin_x"] = x_in
        segs[f"{prefix}.{name}.lin_p"] = [(3, 3)]
        segs.update(_chain(f"{prefix}.{name}.rest", [(co[0], cn[0])], co[1:], cn[1:]))
    segs.update(_chain(f"{prefix}.sa3.net", [w(bo.sa2_mlp, bn.sa2_mlp), (3, 3)], bo.global_mlp, bn.global_mlp))
    segs.update(_chain(f"{prefix}.fp3", [w(bo.global_mlp, bn.global_mlp), w(bo.sa2_mlp, bn.sa2_mlp)],
                       bo.fp3_mlp, bn.fp3_mlp))
    segs.update(_chain(f"{prefix}.fp2", [w(bo.fp3_mlp, bn.fp3_mlp), w(bo.sa1_mlp, bn.sa1_mlp)],
                       bo.fp2_mlp, bn.fp2_mlp))
    segs.update(_chain(f"{prefix}.fp1", [w(bo.fp2_mlp, bn.fp2_mlp), (in_features, in_features)],
                       bo.fp1_mlp, bn.fp1_mlp))
    return segs


def input_segments(kind: str, old: NetworkConfig, new: NetworkConfig, in_features: int, motion_dim: int,
                   heads: Iterable[str]) -> dict[str, Segments]:
    """{Linear's module name: input segments} of an ActorMap ("actor") or CriticMap ("critic") whose
    head modules are `heads` (e.g. ["q1", "q2"] or ["q1s.0", ...])."""
    segs = _backbone("backbone", old, new, in_features)
    feat = (old.backbone.fp1_mlp[-1], new.backbone.fp1_mlp[-1])
    for head in heads:
        if kind == "critic":
            segs.update(_chain(head, [feat, (motion_dim, motion_dim)], old.critic_mlp + [1], new.critic_mlp + [1]))
        else:
            segs.update(_chain(head, [feat], old.actor_mlp + [motion_dim], new.actor_mlp + [motion_dim]))
    return segs


def check_widths(old: NetworkConfig, new: NetworkConfig) -> None:
    """Raises where a layer narrows, the depth changes, or the networks have no per-point maps."""
    changed = False
    for key in WIDTH_KEYS:
        path = key.split(".")[1:]
        o, n = old, new
        for p in path:
            o, n = getattr(o, p), getattr(n, p)
        if list(o) == list(n):
            continue
        if len(o) != len(n) or any(b < a for a, b in zip(o, n)):
            raise WidenError(f"{key}: {list(o)} -> {list(n)}; a checkpoint can only be widened (same number of "
                             "layers, each at least as wide)")
        changed = True
    if new.point_features != "segmentation" and changed:
        raise WidenError("widening is for the segmentation (per-point) networks only")


def _embed(old_t: torch.Tensor, new_t: torch.Tensor, rows: int | None, cols: list[tuple[int, int, int]] | None,
           fill_new_inputs: float = 0.0) -> torch.Tensor:
    """new_t with old_t written into its old rows (first `rows`) and old columns (`cols`: (old
    start, new start, length)); the old rows' new columns set to `fill_new_inputs`."""
    out = new_t.clone()
    if cols is None:  # a bias or a 1-D state entry
        out[: old_t.shape[0]] = old_t
        return out
    out[:rows] = fill_new_inputs
    for o0, n0, length in cols:
        out[:rows, n0:n0 + length] = old_t[:, o0:o0 + length]
    return out


def _col_map(segs: Segments) -> list[tuple[int, int, int]]:
    cols, o0, n0 = [], 0, 0
    for o, n in segs:
        cols.append((o0, n0, o))
        o0, n0 = o0 + o, n0 + n
    return cols


def _widen(key: str, old_t: torch.Tensor, template: torch.Tensor, segs: dict[str, Segments],
           fill_new_inputs: float = 0.0) -> torch.Tensor:
    """One parameter-shaped tensor of the wider module: `old_t` in its old rows and columns, the rest
    from `template`, and the old rows' entries for new inputs at `fill_new_inputs`."""
    if old_t.shape == template.shape:
        return old_t.clone()
    module, name = key.rsplit(".", 1)
    if name != "weight":  # a bias: its old units come first
        return _embed(old_t, template, None, None)
    if module not in segs:
        raise WidenError(f"{key}: no input layout for a widened layer {tuple(old_t.shape)} -> {tuple(template.shape)}")
    return _embed(old_t, template, old_t.shape[0], _col_map(segs[module]), fill_new_inputs)


def widen_state(old_sd: dict[str, torch.Tensor], new_sd: dict[str, torch.Tensor], segs: dict[str, Segments]
                ) -> dict[str, torch.Tensor]:
    """A module state dict of the wider module: old weights in place, the old units' weights from new
    inputs zero, the new units' weights as in `new_sd` (the wider module's fresh initialisation)."""
    return {key: _widen(key, old_sd[key], new_t, segs) for key, new_t in new_sd.items()}


def widen_optimiser(old_opt: dict, names: list[str], old_sd: dict[str, torch.Tensor],
                    new_sd: dict[str, torch.Tensor], segs: dict[str, Segments]) -> dict:
    """Adam's state for the wider parameters (`names`, in the optimiser's order): the old entries in
    place; a new entry's first moment 0 and its second moment the mean of its tensor's old ones, so
    its first steps are about lr in size (zero would make them ~3 lr: at a late step Adam's bias
    correction is ~1)."""
    state = {}
    for i, name in enumerate(names):
        if i not in old_opt["state"]:
            continue
        s = dict(old_opt["state"][i])
        m, v, template = s["exp_avg"], s["exp_avg_sq"], new_sd[name]
        s["exp_avg"] = _widen(name, m, torch.zeros_like(template), segs)
        v_mean = float(v.mean())
        s["exp_avg_sq"] = _widen(name, v, torch.full_like(template, v_mean), segs, fill_new_inputs=v_mean)
        state[i] = s
    return {"state": state, "param_groups": old_opt["param_groups"]}


def _head_names(module: torch.nn.Module, kind: str) -> list[str]:
    if kind == "actor":
        return ["head"] if hasattr(module, "head") else [f"heads.{k}" for k in range(len(module.heads))]
    if hasattr(module, "q1"):
        return ["q1", "q2"]
    return [f"{q}.{k}" for q in ("q1s", "q2s") for k in range(len(module.q1s))]


def widen_agent_state(sd: dict, agent, old: NetworkConfig) -> dict:
    """A HybridTD3 state dict (`agent.state_dict()` layout) of networks `old` as one for `agent`,
    whose networks are at least as wide: networks and targets widened, Adam's moments with them.
    Raises WidenError where `agent` is not wider (or is a baseline)."""
    from hacman_drake.learning.networks import ActorMap

    if not isinstance(getattr(agent, "actor", None), ActorMap):
        raise WidenError("only HACMan's actor and critic maps can be widened, not a baseline's networks")
    new = agent.cfg.network
    check_widths(old, new)
    in_features, motion_dim = agent.actor.backbone.sa1.lin_x.in_features, agent.actor.motion_dim
    out = dict(sd)
    for kind, module, keys, opt_key in (("actor", agent.actor, ("actor", "actor_target"), "actor_opt"),
                                        ("critic", agent.critic, ("critic", "critic_target"), "critic_opt")):
        segs = input_segments(kind, old, new, in_features, motion_dim, _head_names(module, kind))
        fresh = module.state_dict()
        for key in keys:
            if key in sd:
                out[key] = widen_state(sd[key], fresh, segs)
        if opt_key in sd:  # the optimiser holds module.parameters(), in this order
            names = [n for n, _ in module.named_parameters()]
            out[opt_key] = widen_optimiser(sd[opt_key], names, sd[kind], fresh, segs)
    return out
