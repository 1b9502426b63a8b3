"""Env observation -> the learner's fixed-size point set (what the networks see and the buffer stores).

The env may return many points; the learner keeps `num_object_points` object points and
`num_background_points` background points (padding with valid=0 when short) and remembers which
env index each kept point came from, so a chosen point maps back to an env action.
"""

from __future__ import annotations

import numpy as np

from hacman_drake.learning.configs import ObsConfig

LEARNER_KEYS = ("points", "flow", "object_mask", "valid")


def _pick(idx: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    if len(idx) <= n:
        return idx
    return np.sort(rng.choice(idx, size=n, replace=False))


def _subsample(obs: dict, valid: np.ndarray, obj: np.ndarray, cfg: ObsConfig,
               rng: np.random.Generator) -> dict[str, np.ndarray]:
    """One draw of the learner's point set: `index` is the env index of each slot (-1 for padding)."""
    if cfg.num_object_points <= 0:
        keep = np.arange(len(valid))
        size = len(valid)
    else:
        keep = np.concatenate([_pick(np.flatnonzero(obj), cfg.num_object_points, rng),
                               _pick(np.flatnonzero(valid & ~obj), cfg.num_background_points, rng)])
        size = cfg.num_object_points + cfg.num_background_points
    k = len(keep)
    out = {
        "points": np.zeros((size, 3), np.float32),
        "flow": np.zeros((size, 3), np.float32),
        "object_mask": np.zeros(size, np.float32),
        "valid": np.zeros(size, np.float32),
        "index": np.full(size, -1, np.int64),
    }
    # rounded to float16 precision here so acting and replay (stored as float16) see the same input
    out["points"][:k] = np.asarray(obs["points"][keep], np.float16)
    out["flow"][:k] = np.asarray(obs["flow"][keep], np.float16)
    out["object_mask"][:k] = obj[keep]
    out["valid"][:k] = valid[keep]
    out["index"][:k] = keep
    return out


def env_point_queries(obs: dict) -> dict[str, np.ndarray]:
    """Every valid object point of an env observation as queries (QUERY_KEYS, padded to its N
    points, `query_index` the env index, -1 for padding), rounded as the learner's points are."""
    valid = np.asarray(obs["valid"]) > 0.5
    qi = np.flatnonzero(valid & (np.asarray(obs["object_mask"]) > 0.5))
    n = len(valid)
    out = {"query_points": np.zeros((n, 3), np.float32), "query_flow": np.zeros((n, 3), np.float32),
           "query_valid": np.zeros(n, np.float32), "query_index": np.full(n, -1, np.int64)}
    out["query_points"][: len(qi)] = np.asarray(obs["points"][qi], np.float16)
    out["query_flow"][: len(qi)] = np.asarray(obs["flow"][qi], np.float16)
    out["query_valid"][: len(qi)] = 1.0
    out["query_index"][: len(qi)] = qi
    return out


def to_learner_obs(obs: dict, cfg: ObsConfig, rng: np.random.Generator,
                   subsamples: int | None = None) -> dict[str, np.ndarray]:
    """Subsample object/background points; returns arrays + `index` (env index, -1 for padding).

    With M = `subsamples` (default `cfg.map_subsamples`) > 1 the M - 1 further draws ride along
    as `ensemble_*` arrays (M - 1, size, ...), drawn after the first, so the first is the one drawn
    without them. Collection passes algo.explore_map_subsamples here.
    """
    valid = np.asarray(obs["valid"]) > 0.5
    obj = valid & (np.asarray(obs["object_mask"]) > 0.5)
    out = _subsample(obs, valid, obj, cfg, rng)
    m = cfg.map_subsamples if subsamples is None else subsamples
    if m > 1:  # acting only: the maps are averaged over these and the first
        more = [_subsample(obs, valid, obj, cfg, rng) for _ in range(m - 1)]
        for key in LEARNER_KEYS:
            out["ensemble_" + key] = np.stack([draw[key] for draw in more])
    if "state" in obs:  # the state baselines' flat input (envs/action_modes.state_vector)
        out["state"] = np.asarray(obs["state"], np.float32).copy()
    if cfg.scores_env_points:  # every env object point, scored beside the subsample
        out.update(env_point_queries(obs))
    if "primitive_valid" in obs:  # (N, P): each primitive's precondition at each point (several primitives)
        pv = np.asarray(obs["primitive_valid"], np.float32)
        size = len(out["valid"])
        out["primitive_valid"] = np.zeros((size, pv.shape[1]), np.float32)
        keep = out["index"][out["index"] >= 0]
        out["primitive_valid"][: len(keep)] = pv[keep]
    return out


def stack(obs_list: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    keys = LEARNER_KEYS + tuple(k for k in (*FPS_KEYS, "state", "primitive_valid", *QUERY_KEYS, *ENSEMBLE_KEYS)
                                if k in obs_list[0])
    return {k: np.stack([o[k] for o in obs_list]) for k in keys}


def full_obs_config(cfg: ObsConfig) -> ObsConfig:
    """The ObsConfig that keeps every env point (what a replay_resample buffer stores)."""
    import dataclasses

    return dataclasses.replace(cfg, num_object_points=0, num_background_points=0, dense_map=False,
                               map_subsamples=1)


def _draw(keys_bn: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The k smallest finite keys per row: (indices (B, k), whether each is a real pick (B, k)),
    picks in index order first, padding (inf keys) after."""
    b, n = keys_bn.shape
    if k < n:
        idx = np.argpartition(keys_bn, k - 1, axis=1)[:, :k]
    else:
        idx = np.broadcast_to(np.arange(n), (b, n)).copy()
    real = np.isfinite(np.take_along_axis(keys_bn, idx, 1))
    order = np.argsort(np.where(real, idx, n + idx), axis=1, kind="stable")
    idx, real = np.take_along_axis(idx, order, 1), np.take_along_axis(real, order, 1)
    if k > n:  # fewer points than slots: pad
        idx = np.concatenate([idx, np.zeros((b, k - n), idx.dtype)], 1)
        real = np.concatenate([real, np.zeros((b, k - n), bool)], 1)
    return idx, real


def draw_subsample(valid_bn: np.ndarray, obj_bn: np.ndarray, cfg: ObsConfig, rng: np.random.Generator,
                   keep_b: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Which points a fresh learner subsample of each of B whole observations takes, as
    `to_learner_obs` draws one when acting: `cfg.num_object_points` object and
    `cfg.num_background_points` other valid points, uniformly without replacement.

    Returns (idx (B, k): the whole observation's index of each slot, real (B, k): False where a
    slot is padding, pos (B,) or None: where each `keep_b` point, which must be drawn (the chosen
    contact), sits). algo.replay_resample: each update sees new subsamples of the stored
    observations, so the critic fits Q over subsamples rather than one draw's."""
    keys = rng.random(valid_bn.shape)
    obj_keys = np.where(obj_bn, keys, np.inf)
    if keep_b is not None:
        rows = np.arange(len(valid_bn))
        if not obj_bn[rows, keep_b].all():
            raise ValueError("a kept point is not a valid object point of its observation")
        obj_keys[rows, keep_b] = -1.0
    io, ro = _draw(obj_keys, cfg.num_object_points)
    ib, rb = _draw(np.where(valid_bn & ~obj_bn, keys, np.inf), cfg.num_background_points)
    pos = None if keep_b is None else np.argmax(io == keep_b[:, None], axis=1)
    return np.concatenate([io, ib], 1), np.concatenate([ro, rb], 1), pos


FPS_KEYS = ("fps1", "fps2")
QUERY_KEYS = ("query_points", "query_flow", "query_valid", "query_index")  # obs.dense_map
ENSEMBLE_KEYS = tuple("ensemble_" + k for k in LEARNER_KEYS)  # obs.map_subsamples


def attach_fps(obs_list: list[dict[str, np.ndarray]], backbone_cfg) -> None:
    """Compute the two FPS levels once per observation (batched) and keep them with it.

    FPS is the only sequential sampling step; caching it in the observation means the replay
    buffer stores 2 small index arrays instead of every update re-running it for s and s'.
    """
    import torch

    from hacman_drake.learning.pointnet2 import fps_indices

    pts = torch.as_tensor(np.stack([o["points"] for o in obs_list]))
    valid = torch.as_tensor(np.stack([o["valid"] for o in obs_list])) > 0.5
    idx1, idx2 = fps_indices(pts, valid, backbone_cfg)
    for o, i1, i2 in zip(obs_list, idx1.numpy(), idx2.numpy()):
        o["fps1"], o["fps2"] = i1.astype(np.int16), i2.astype(np.int16)
