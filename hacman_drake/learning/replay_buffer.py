"""Compact replay buffer for point-cloud transitions.

Observations are stored once in an observation ring (float16 xyz/flow, bit-packed masks) and
transitions refer to them by slot: a transition's next observation is the next transition's
observation in the same env stream, so it is not stored twice (one extra slot per episode end).
Each slot carries a generation counter, so a transition whose slot was overwritten is never sampled.
"""

from __future__ import annotations

import numpy as np

from hacman_drake.learning.observations import LEARNER_KEYS


class ReplayBuffer:
    def __init__(self, capacity: int, num_points: int, obs_capacity: int | None = None,
                 fps_sizes: tuple[int, int] | None = None):
        self.capacity, self.n = int(capacity), int(num_points)
        self.obs_capacity = int(obs_capacity or int(1.25 * capacity) + 64)
        nb = (self.n + 7) // 8
        c, co = self.capacity, self.obs_capacity
        self.points = np.zeros((co, self.n, 3), np.float16)
        self.flow = np.zeros((co, self.n, 3), np.float16)
        self.mask_bits = np.zeros((co, nb), np.uint8)
        self.valid_bits = np.zeros((co, nb), np.uint8)
        self.slot_gen = np.zeros(co, np.int64)
        self.fps_sizes = tuple(fps_sizes) if fps_sizes else (0, 0)
        self.fps1 = np.zeros((co, self.fps_sizes[0]), np.int16)  # cached FPS indices (see attach_fps)
        self.fps2 = np.zeros((co, self.fps_sizes[1]), np.int16)
        self.t_slot = np.zeros((c, 2), np.int64)  # obs slot, next obs slot
        self.t_gen = np.zeros((c, 2), np.int64)
        self.point = np.zeros(c, np.int16 if self.n < 2 ** 15 else np.int32)
        self.motion = np.zeros((c, 3), np.float32)
        self.reward = np.zeros(c, np.float32)
        self.terminated = np.zeros(c, np.bool_)
        self.obs_ptr = 0
        self.ptr = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add_obs(self, obs: dict) -> tuple[int, int]:
        """Store a learner observation; returns a handle (slot, generation) for `add`."""
        s = self.obs_ptr
        self.points[s] = obs["points"]
        self.flow[s] = obs["flow"]
        self.mask_bits[s] = np.packbits(np.asarray(obs["object_mask"]) > 0.5)
        self.valid_bits[s] = np.packbits(np.asarray(obs["valid"]) > 0.5)
        if self.fps_sizes[0]:
            self.fps1[s], self.fps2[s] = obs["fps1"], obs["fps2"]
        self.slot_gen[s] += 1
        self.obs_ptr = (s + 1) % self.obs_capacity
        return s, int(self.slot_gen[s])

    def add(self, obs_h: tuple[int, int], point: int, motion: np.ndarray, reward: float, terminated: bool,
            next_h: tuple[int, int]) -> None:
        i = self.ptr
        self.t_slot[i] = (obs_h[0], next_h[0])
        self.t_gen[i] = (obs_h[1], next_h[1])
        self.point[i], self.motion[i] = point, motion
        self.reward[i], self.terminated[i] = reward, terminated
        self.ptr = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def _live(self, idx: np.ndarray) -> np.ndarray:
        return (self.slot_gen[self.t_slot[idx]] == self.t_gen[idx]).all(axis=1)

    def _obs(self, slots: np.ndarray) -> dict[str, np.ndarray]:
        unpack = lambda bits: np.unpackbits(bits, axis=1, count=self.n).astype(np.float32)  # noqa: E731
        out = {"points": self.points[slots].astype(np.float32), "flow": self.flow[slots].astype(np.float32),
               "object_mask": unpack(self.mask_bits[slots]), "valid": unpack(self.valid_bits[slots])}
        if self.fps_sizes[0]:
            out["fps1"], out["fps2"] = self.fps1[slots], self.fps2[slots]
        return out

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(0, self.size, size=batch_size)
        for _ in range(100):
            dead = ~self._live(idx)
            if not dead.any():
                break
            idx[dead] = rng.integers(0, self.size, size=int(dead.sum()))
        else:
            raise RuntimeError("replay buffer holds almost no live transitions; raise obs_capacity")
        return {"obs": self._obs(self.t_slot[idx, 0]), "next_obs": self._obs(self.t_slot[idx, 1]),
                "point": self.point[idx].astype(np.int64), "motion": self.motion[idx],
                "reward": self.reward[idx], "terminated": self.terminated[idx]}

    # ------------------------------------------------------------------ accounting & persistence
    def bytes_per_obs(self) -> int:
        return (self.points[0].nbytes + self.flow[0].nbytes + self.mask_bits[0].nbytes + self.valid_bits[0].nbytes
                + self.fps1[0].nbytes + self.fps2[0].nbytes + 8)

    def bytes_per_transition(self, mean_episode_length: float = 10.0) -> float:
        """Observation bytes (1 + 1/episode length slots) plus the transition record."""
        rec = (self.t_slot[0].nbytes + self.t_gen[0].nbytes + self.point[:1].nbytes + self.motion[0].nbytes
               + self.reward[:1].nbytes + self.terminated[:1].nbytes)
        return self.bytes_per_obs() * (1.0 + 1.0 / mean_episode_length) + rec

    def allocated_bytes(self) -> int:
        return sum(a.nbytes for a in self._arrays().values())

    def _arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in ("points", "flow", "mask_bits", "valid_bits", "fps1", "fps2", "slot_gen", "t_slot",
                                               "t_gen", "point", "motion", "reward", "terminated")}

    def save(self, path: str) -> None:
        meta = np.array([self.capacity, self.n, self.obs_capacity, self.obs_ptr, self.ptr, self.size,
                         *self.fps_sizes], np.int64)
        with open(path, "wb") as f:
            np.savez(f, meta=meta, **self._arrays())

    @classmethod
    def load(cls, path: str) -> "ReplayBuffer":
        with np.load(path) as z:
            cap, n, ocap, optr, ptr, size, f1, f2 = (int(v) for v in z["meta"])
            buf = cls(cap, n, ocap, (f1, f2))
            for k, arr in buf._arrays().items():
                arr[...] = z[k]
        buf.obs_ptr, buf.ptr, buf.size = optr, ptr, size
        return buf


assert set(LEARNER_KEYS) == {"points", "flow", "object_mask", "valid"}
