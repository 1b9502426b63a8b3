"""Turning actor/critic maps into env actions: softmax(Q/beta)+epsilon while training, argmax at eval.

The policy lives with the learner: envs only receive {"point", "motion"} actions.
"""

from __future__ import annotations

import numpy as np
import torch

from hacman_drake.learning.configs import AlgoConfig, NetworkConfig, ObsConfig
from hacman_drake.learning.hybrid_td3 import HybridTD3, location_weights
from hacman_drake.learning.networks import ObsBatch, check_dense_map
from hacman_drake.learning.observations import LEARNER_KEYS, QUERY_KEYS, attach_fps, env_point_queries, stack, to_learner_obs
from hacman_drake.policy.decision import CriticMap, Decision


def choose_points(q_bn: np.ndarray, cand_bn: np.ndarray, mode: str, beta: float, epsilon: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Per-sample point index. mode: "greedy" (argmax), "explore" (eps-uniform else softmax), "uniform"."""
    out = np.zeros(len(q_bn), np.int64)
    for b in range(len(q_bn)):
        cand = np.flatnonzero(cand_bn[b])
        if len(cand) == 0:
            raise ValueError("observation has no valid object points to choose from")
        if mode == "uniform" or (mode == "explore" and rng.random() < epsilon):
            out[b] = rng.choice(cand)
        elif mode == "greedy":
            out[b] = cand[np.argmax(q_bn[b, cand])]
        elif mode == "explore":
            w = location_weights(torch.as_tensor(q_bn[b:b + 1]), torch.as_tensor(cand_bn[b:b + 1]), beta)[0]
            p = w.double().numpy()[cand]
            out[b] = cand[rng.choice(len(cand), p=p / p.sum())]
        else:
            raise ValueError(f"unknown location mode {mode!r}")
    return out


class HybridPolicy:
    """The learned HACMan policy: acts on learner observations with the learner's networks.

    Training and `eval` call `act` on batches of learner observations (`observe` makes them from
    env observations: the one subsampling step). The Drake policy system, the demo and the
    cross-check call `decide` on one env observation; it is `act(..., "greedy")` plus the critic map.
    """

    def __init__(self, agent: HybridTD3, net_cfg: NetworkConfig, algo: AlgoConfig, obs_cfg: ObsConfig | None = None,
                 seed: int = 0, cfg=None, meta: dict | None = None):
        self.agent, self.net_cfg, self.algo, self.obs_cfg = agent, net_cfg, algo, obs_cfg
        self.cfg, self.meta = cfg, meta or {}  # the checkpoint's full config and meta, when loaded from one
        self._rng = np.random.default_rng(seed)  # decide()'s own subsampling stream
        # Display only (`run`): decide() returns the maps scored at every env object point, with the
        # learner's subsample(s) as context, while the decision stays the learner's own (as eval's).
        self.show_dense = False
        check_dense_map(agent.cfg, (obs_cfg is not None and obs_cfg.acting_only) or algo.explore_map_subsamples > 1)

    def reset(self, seed: int) -> None:
        """Reseed decide()'s subsampling: an episode's decisions then depend on its seed alone, not
        on how many decisions came before (the cross-check runs each seed in two engines)."""
        self._rng = np.random.default_rng(seed)

    @property
    def layout(self):
        """The action layout its actions follow (envs/spaces.ActionLayout)."""
        return self.agent.cfg.action.layout

    @classmethod
    def from_config(cls, agent: HybridTD3, cfg, seed: int = 0, meta: dict | None = None) -> "HybridPolicy":
        return cls(agent, cfg.network, cfg.algo, cfg.obs, seed=seed, cfg=cfg, meta=meta)

    def observe(self, env_obs: list[dict], rng: np.random.Generator) -> list[dict]:
        """Env observations -> learner observations (subsampled to the learner's point counts)."""
        return [to_learner_obs(o, self.obs_cfg, rng) for o in env_obs]

    def act(self, obs_list: list[dict], mode: str, rng: np.random.Generator) -> tuple[list[dict], dict]:
        """mode: "random" (initial steps), "explore" (training), "greedy" (evaluation).

        Returns env actions (point index mapped back to env indices) and per-sample extras
        (learner point index, Q of the chosen point, and the Q and motion maps) for logging,
        the buffer and the critic-map pictures.
        """
        batch = stack(obs_list)
        cand = (batch["valid"] > 0.5) & (batch["object_mask"] > 0.5)
        b, n = cand.shape
        layout = self.agent.cfg.action.layout
        prims, width = layout.num_primitives, layout.motion_dim
        if prims > 1:  # choices are (point, primitive) pairs where the primitive's precondition holds
            cand = cand[:, :, None] & (batch["primitive_valid"] > 0.5)
        dense = mode != "random" and "query_points" in batch  # obs.dense_map: choose among all env object points
        if mode == "random":
            q = np.zeros(cand.shape, np.float32)
            motion = rng.uniform(-1.0, 1.0, size=(*cand.shape, width)).astype(np.float32)
        elif dense:
            q, motion = self.maps_at_queries(batch)
            cand = batch["query_valid"] > 0.5
        elif "ensemble_points" in batch:  # the mean maps at the set's own points (explore_map_subsamples, map_points subsample)
            own = {"query_points": batch["points"], "query_flow": batch["flow"],
                   "query_valid": ((batch["valid"] > 0.5) & (batch["object_mask"] > 0.5)).astype(np.float32)}
            q, motion = self.maps_at_queries({**batch, **own})
        else:
            obs_t = ObsBatch.from_arrays(batch, self.net_cfg, self.agent.device, self.agent.cfg.obs.goal_encoding)
            q_t, m_t = self.agent.point_values(obs_t)
            q, motion = q_t.cpu().numpy(), m_t.cpu().numpy()
        if mode == "random" or self.algo.location_policy == "random":
            loc_mode = "uniform"
        else:
            loc_mode = "greedy" if mode == "greedy" else "explore"
        choice = choose_points(q.reshape(b, -1), cand.reshape(b, -1), loc_mode, self.algo.beta, self.algo.epsilon, rng)
        pts, prim = (choice // prims, choice % prims) if prims > 1 else (choice, np.zeros(b, np.int64))
        rows = np.arange(b)
        m_b3 = motion[rows, pts, prim] if prims > 1 else motion[rows, pts]
        if mode == "explore" and self.algo.exploration_noise > 0:
            m_b3 = m_b3 + rng.normal(0.0, self.algo.exploration_noise, size=m_b3.shape)
        m_b3 = np.clip(m_b3, -1.0, 1.0).astype(np.float32)
        if prims > 1:  # entries the chosen primitive does not read stay 0 (the critic sees them)
            m_b3 = m_b3 * np.stack([layout.used(k) for k in prim]).astype(np.float32)
        index_key = "query_index" if dense else "index"  # learner (or query) index -> env index
        actions = [{"point": int(obs_list[i][index_key][pts[i]]), "motion": m_b3[i]} for i in range(b)]
        extra = {"learner_point": pts, "q": q[rows, pts, prim] if prims > 1 else q[rows, pts], "q_map": q,
                 "motion_map": motion}
        if dense:  # learner_point and the maps index the queries
            extra["dense"] = True
        if prims > 1:
            for i in range(b):
                actions[i]["primitive"] = int(prim[i])
            extra["primitive"] = prim
        return actions, extra

    def maps_at_queries(self, batch: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Q (B, q) and motion (B, q, D) at the `query_*` points of a stacked batch of learner
        observations (every env object point for obs.dense_map, the set's own for the averaged
        rule at its points, any for scripts/map_noise.py), the learner's subsample as the networks'
        context; with `ensemble_*` subsamples (obs.map_subsamples), the mean of both over the
        subsamples, each scored at the same queries."""
        dev = self.agent.device
        if "ensemble_points" in batch:
            batch = _with_ensemble(batch)
        obs_t = ObsBatch.from_arrays(batch, self.net_cfg, dev, self.agent.cfg.obs.goal_encoding)
        query = obs_t.queries(*(torch.as_tensor(batch[k], device=dev) for k in ("query_points", "query_flow", "query_valid")))
        q_t, m_t = self.agent.point_values_at(obs_t, query)
        q, m = q_t.cpu().numpy(), m_t.cpu().numpy()
        if "subsamples" in batch:  # rows b*M .. b*M+M-1 are sample b's subsamples
            per = int(batch["subsamples"])
            q = q.reshape(-1, per, *q.shape[1:]).mean(1)
            m = m.reshape(-1, per, *m.shape[1:]).mean(1)
        return q, m

    def decide(self, obs: dict[str, np.ndarray]) -> Decision:
        """Greedy, as at evaluation: argmax of the critic map over valid object points, with the
        actor map's motion there; the critic map comes along for display."""
        if self.obs_cfg is None:
            raise ValueError("decide() needs the observation config (build the policy with from_config)")
        lobs = self.observe([obs], self._rng)[0]
        attach_fps([lobs], self.net_cfg.backbone)
        (action,), extra = self.act([lobs], "greedy", self._rng)
        k = int(extra["learner_point"][0])
        if extra.get("dense"):  # the map covers every env object point, the queries
            return Decision(action, self._env_point_map(obs, lobs["query_index"], extra["q_map"][0],
                                                        extra["motion_map"][0], action))
        if self.show_dense:  # display only: the same maps at every env object point, this decision marked
            shown = {**lobs, **env_point_queries(obs)}
            q, motion = self.maps_at_queries(stack([shown]))
            return Decision(action, self._env_point_map(obs, shown["query_index"], q[0], motion[0], action))
        kept = int((lobs["index"] >= 0).sum())  # kept points come first, padding after
        q_k, motion_k = extra["q_map"][0, :kept], extra["motion_map"][0, :kept]
        best = None
        if q_k.ndim == 2:  # several primitives: show each point's best valid primitive
            q_k = np.where(lobs["primitive_valid"][:kept] > 0.5, q_k, -np.inf)
            best = q_k.argmax(1)
            q_k, motion_k = q_k[np.arange(kept), best], motion_k[np.arange(kept), best]
        critic_map = CriticMap(
            points_k3=obs["points"][lobs["index"][:kept]], object_mask_k=lobs["object_mask"][:kept],
            q_k=q_k, motion_k3=motion_k,
            chosen=k, chosen_env_index=int(action["point"]), observation=obs, primitive_k=best, layout=self.layout)
        return Decision(action, critic_map)


    def _env_point_map(self, obs: dict, query_index: np.ndarray, q: np.ndarray, motion: np.ndarray,
                       action: dict) -> CriticMap:
        """The critic map at every env object point (the queries, kept ones first), the chosen env
        point marked: under show_dense the decision was made on the learner's own points, so the
        marked point need not be this map's argmax."""
        kq = int((query_index >= 0).sum())
        chosen = int(np.flatnonzero(query_index[:kq] == int(action["point"]))[0])
        return CriticMap(points_k3=obs["points"][query_index[:kq]], object_mask_k=np.ones(kq, np.float32),
                         q_k=q[:kq], motion_k3=motion[:kq], chosen=chosen, chosen_env_index=int(action["point"]),
                         observation=obs, layout=self.layout)


def _with_ensemble(batch: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A batch of B observations with M - 1 `ensemble_*` subsamples each -> B * M rows (each
    sample's own subsample first), every row with its sample's queries; FPS is re-run for all."""
    b, extra = batch["ensemble_points"].shape[:2]
    out = {"subsamples": extra + 1}
    for key in LEARNER_KEYS:
        both = np.concatenate([batch[key][:, None], batch["ensemble_" + key]], 1)  # (B, M, size, ...)
        out[key] = both.reshape(b * (extra + 1), *both.shape[2:])
    for key in QUERY_KEYS:
        if key in batch:  # query_index only where the queries are env points
            out[key] = np.repeat(batch[key], extra + 1, axis=0)
    return out

