"""Compact replay buffer for point-cloud transitions (under 5 kB per transition at 800 points).

Observations are stored once, in an observation ring, and transitions refer to them by slot: a
transition's next observation is the next transition's observation in the same env stream, so
it is not stored twice (one extra slot per episode end). Each slot carries a generation
counter, so a transition whose slot was overwritten is never sampled.

One observation slot holds:
  * xyz as one uint32 per point (11/11/10 bits) inside a per-observation box, one box for the
    object points and one for the rest: ~0.03 mm steps on a 10 cm object, ~0.3 mm on a 60 cm
    bin (float16, the former storage, has 0.24 mm steps at 0.3-0.5 m);
  * the goal flow as the 3x4 affine map it is: every flow source here (ground truth,
    registration, the toy) is a rigid motion of the object points, f_i = T p_i - p_i, zero
    elsewhere. The map is fitted on insertion and checked against the given flow; `flow="dense"`
    stores float16 per point instead for flows that are not rigid;
  * object and valid masks as bits;
  * the sampling plan's xyz-only sequential part, the two FPS levels, as uint16/uint8 indices,
    computed here once, on the stored (decoded) points, when the observation enters.
`add_obs` writes the decoded points/flow and the plan back into the observation, so the policy
acts on exactly what the learner will replay. Arrays come from anonymous mmaps: only the pages
that are filled cost memory, whatever the malloc settings.
"""

from __future__ import annotations

import mmap
from math import prod

import numpy as np

from hacman_drake.learning.observations import LEARNER_KEYS

FORMAT = 2
_BITS = (11, 11, 10)
_SHIFT = (0, 11, 22)
_LEVELS = np.array([(1 << b) - 1 for b in _BITS], np.float32)


def _zeros(shape: tuple[int, ...], dtype) -> np.ndarray:
    """Zeroed array backed by its own anonymous mmap (pages are committed when first written)."""
    dtype = np.dtype(dtype)
    count = prod(shape)
    if count == 0:
        return np.zeros(shape, dtype)
    return np.frombuffer(mmap.mmap(-1, count * dtype.itemsize), dtype=dtype, count=count).reshape(shape)


def _obs_layout(n: int, fps_sizes: tuple[int, int], flow: str, state_dim: int = 0,
                num_primitives: int = 1) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    m1, m2 = fps_sizes
    lay = {"xyz": ((n,), np.uint32), "box": ((2, 2, 3), np.float32),  # [object|rest][lo|span][xyz]
           "mask_bits": (((n + 7) // 8,), np.uint8), "valid_bits": (((n + 7) // 8,), np.uint8),
           "fps1": ((m1,), np.uint16), "fps2": ((m2,), np.uint8 if m1 <= 256 else np.uint16),
           "slot_gen": ((), np.uint32)}
    lay["flow_map" if flow == "rigid" else "flow16"] = ((4, 3) if flow == "rigid" else (n, 3),
                                                        np.float32 if flow == "rigid" else np.float16)
    if state_dim:  # the state baselines' pose vector
        lay["state"] = ((state_dim,), np.float32)
    if num_primitives > 1:  # each primitive's precondition per point, as bits
        lay["prim_bits"] = ((num_primitives, (n + 7) // 8), np.uint8)
    return lay


def _transition_layout(n: int, action_dim: int = 3, num_primitives: int = 1) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    lay = {"t_slot": ((2,), np.int32), "t_gen": ((2,), np.uint32),
           "point": ((), np.int16 if n < 2 ** 15 else np.int32), "motion": ((action_dim,), np.float32),
           "reward": ((), np.float32), "terminated": ((), np.bool_)}
    if num_primitives > 1:
        lay["primitive"] = ((), np.int8)
    return lay


def _row_bytes(layout: dict) -> int:
    return sum(prod(shape) * np.dtype(dt).itemsize for shape, dt in layout.values())


# ----------------------------------------------------------------------------- codecs
def encode_points(points: np.ndarray, obj: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(xyz uint32 (n,), box (2,2,3)) for one observation's points."""
    pts = np.asarray(points, np.float64)
    box = np.zeros((2, 2, 3), np.float32)
    q = np.zeros((len(pts), 3), np.uint32)
    for g, sel in enumerate((valid & obj, valid & ~obj)):
        if not sel.any():
            continue
        lo = pts[sel].min(0)
        span = np.maximum(pts[sel].max(0) - lo, 1e-9)
        box[g] = (lo, span)
        lo32, span32 = box[g, 0].astype(np.float64), box[g, 1].astype(np.float64)
        u = np.clip(np.rint((pts[sel] - lo32) / span32 * _LEVELS), 0, _LEVELS)
        q[sel] = u.astype(np.uint32)
    xyz = q[:, 0] | (q[:, 1] << _SHIFT[1]) | (q[:, 2] << _SHIFT[2])
    return xyz.astype(np.uint32), box


def decode_points(xyz: np.ndarray, box: np.ndarray, obj: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Points (..., n, 3) float32 from packed xyz (..., n) and boxes (..., 2, 2, 3); zeros where invalid."""
    q = np.stack([(xyz >> s) & ((1 << b) - 1) for s, b in zip(_SHIFT, _BITS)], axis=-1).astype(np.float32)
    grp = np.where(obj, 0, 1)[..., None]  # (..., n, 1)
    lo = np.take_along_axis(box[..., :, 0, :], np.broadcast_to(grp, grp.shape[:-1] + (3,)), axis=-2)
    span = np.take_along_axis(box[..., :, 1, :], np.broadcast_to(grp, grp.shape[:-1] + (3,)), axis=-2)
    return ((lo + q / _LEVELS * span) * valid[..., None]).astype(np.float32)


def fit_flow_map(points: np.ndarray, flow: np.ndarray, obj: np.ndarray) -> np.ndarray:
    """The affine map A (4,3) with [p, 1] A = p + f on the object points (least squares)."""
    sel = obj
    a = np.zeros((4, 3))
    a[:3] = np.eye(3)
    if sel.any():
        x = np.concatenate([np.asarray(points, np.float64)[sel], np.ones((int(sel.sum()), 1))], axis=1)
        y = np.asarray(points, np.float64)[sel] + np.asarray(flow, np.float64)[sel]
        a = np.linalg.lstsq(x, y, rcond=None)[0]
    return a.astype(np.float32)


def apply_flow_map(points: np.ndarray, flow_map: np.ndarray, obj: np.ndarray) -> np.ndarray:
    """Flow (..., n, 3) = ([p, 1] A - p) on object points, 0 elsewhere."""
    moved = points @ flow_map[..., :3, :] + flow_map[..., 3:, :]
    return ((moved - points) * obj[..., None]).astype(np.float32)


class ReplayBuffer:
    def __init__(self, capacity: int, num_points: int, obs_capacity: int | None = None,
                 fps_sizes: tuple[int, int] | None = None, backbone=None, flow: str = "rigid",
                 state_dim: int = 0, action_dim: int = 3, num_primitives: int = 1):
        """backbone: the BackboneConfig whose FPS plan is computed on insertion (sets fps_sizes);
        without it, observations must bring `fps1`/`fps2` of size fps_sizes, or none (0, 0).
        state_dim > 0 stores each observation's "state" vector; action_dim is the stored action's
        length (3: HACMan's motion, the action layout's motion_dim with the App. C options; the
        baselines' continuous action: 6 regress, 3 delta). With num_primitives > 1, observations
        bring `primitive_valid` (n, P) and transitions their primitive."""
        from hacman_drake.learning.pointnet2 import fps_sizes as plan_sizes

        if flow not in ("rigid", "dense"):
            raise ValueError(f"flow must be 'rigid' or 'dense', got {flow!r}")
        self.capacity, self.n = int(capacity), int(num_points)
        self.obs_capacity = int(obs_capacity or int(1.25 * capacity) + 64)
        self.backbone = backbone
        self.fps_sizes = tuple(plan_sizes(self.n, backbone)) if backbone is not None else tuple(fps_sizes or (0, 0))
        self.flow = flow
        self.state_dim, self.action_dim = int(state_dim), int(action_dim)
        self.num_primitives = int(num_primitives)
        self._obs_lay = _obs_layout(self.n, self.fps_sizes, flow, self.state_dim, self.num_primitives)
        self._tr_lay = _transition_layout(self.n, self.action_dim, self.num_primitives)
        for k, (shape, dt) in self._obs_lay.items():
            setattr(self, k, _zeros((self.obs_capacity, *shape), dt))
        for k, (shape, dt) in self._tr_lay.items():
            setattr(self, k, _zeros((self.capacity, *shape), dt))
        self.obs_ptr = 0
        self.obs_count = 0  # observations ever added (the ring has wrapped once this passes obs_capacity)
        self.ptr = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    # ------------------------------------------------------------------ writing
    def add_obs(self, obs: dict) -> tuple[int, int]:
        """Store a learner observation; returns a handle (slot, generation) for `add`.

        Replaces obs["points"], obs["flow"] by their stored (decoded) values and sets obs["fps1"],
        obs["fps2"] to the stored plan (computed here when the buffer has a backbone).
        """
        s = self.obs_ptr
        valid = np.asarray(obs["valid"]) > 0.5
        obj = (np.asarray(obs["object_mask"]) > 0.5) & valid
        self.xyz[s], self.box[s] = encode_points(obs["points"], obj, valid)
        pts = decode_points(self.xyz[s], self.box[s], obj, valid)
        if self.flow == "rigid":
            self.flow_map[s] = fit_flow_map(obs["points"], obs["flow"], obj)
            flow = apply_flow_map(pts, self.flow_map[s], obj)
            self._check_rigid(np.asarray(obs["flow"], np.float32), flow, obj)
        else:
            self.flow16[s] = obs["flow"]
            flow = self.flow16[s].astype(np.float32)
        if self.state_dim:
            self.state[s] = obs["state"]
        self.mask_bits[s] = np.packbits(obj)
        self.valid_bits[s] = np.packbits(valid)
        if self.num_primitives > 1:
            self.prim_bits[s] = np.packbits(np.asarray(obs["primitive_valid"]).T > 0.5, axis=1)
        if self.fps_sizes[0]:
            if self.backbone is not None:
                fps1, fps2 = self._plan(pts, valid)
            else:
                fps1, fps2 = obs["fps1"], obs["fps2"]
            self.fps1[s], self.fps2[s] = fps1, fps2
            obs["fps1"], obs["fps2"] = self.fps1[s].astype(np.int64), self.fps2[s].astype(np.int64)
        obs["points"], obs["flow"] = pts, flow
        self.slot_gen[s] += 1
        self.obs_ptr = (s + 1) % self.obs_capacity
        self.obs_count += 1
        return s, int(self.slot_gen[s])

    def _plan(self, pts: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import torch

        from hacman_drake.learning.pointnet2 import fps_indices

        i1, i2 = fps_indices(torch.from_numpy(pts[None]), torch.from_numpy(valid[None]), self.backbone)
        return i1[0].numpy(), i2[0].numpy()

    @staticmethod
    def _check_rigid(given: np.ndarray, decoded: np.ndarray, obj: np.ndarray) -> None:
        scale = float(np.abs(given).max()) if given.size else 0.0
        err = float(np.abs(given - decoded).max()) if given.size else 0.0
        if err > 1e-3 + 2e-3 * scale:
            raise ValueError(f"goal flow is not a rigid motion of the object points (max error {err:.2e} m "
                             f"after fitting one); store it per point with ReplayBuffer(flow='dense')")

    def add(self, obs_h: tuple[int, int], point: int, motion: np.ndarray, reward: float, terminated: bool,
            next_h: tuple[int, int], primitive: int = 0) -> None:
        i = self.ptr
        if self.num_primitives > 1:
            self.primitive[i] = primitive
        self.t_slot[i] = (obs_h[0], next_h[0])
        self.t_gen[i] = (obs_h[1], next_h[1])
        self.point[i], self.motion[i] = point, motion
        self.reward[i], self.terminated[i] = reward, terminated
        self.ptr = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    # ------------------------------------------------------------------ reading
    def _live(self, idx: np.ndarray) -> np.ndarray:
        return (self.slot_gen[self.t_slot[idx]] == self.t_gen[idx]).all(axis=1)

    def _unpack(self, bits: np.ndarray) -> np.ndarray:
        return np.unpackbits(bits, axis=1, count=self.n).astype(bool)

    def _decode(self, slots: np.ndarray, obj: np.ndarray, valid: np.ndarray, idx: np.ndarray | None = None,
                real: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Points, flow, masks (and primitive preconditions) of the stored observations, all of
        their points, or only those at `idx` (B, k) with `real` False on padding slots (zeroed)."""
        xyz = self.xyz[slots]
        if idx is not None:
            obj, valid, xyz = np.take_along_axis(obj, idx, 1) & real, real, np.take_along_axis(xyz, idx, 1)
        pts = decode_points(xyz, self.box[slots], obj, valid)
        if self.flow == "rigid":
            flow = apply_flow_map(pts, self.flow_map[slots], obj)
        elif idx is None:
            flow = self.flow16[slots].astype(np.float32)
        else:
            flow = np.take_along_axis(self.flow16[slots], idx[..., None], 1).astype(np.float32) * valid[..., None]
        out = {"points": pts, "flow": flow, "object_mask": obj.astype(np.float32), "valid": valid.astype(np.float32)}
        if self.num_primitives > 1:
            bits = np.unpackbits(self.prim_bits[slots], axis=2, count=self.n).transpose(0, 2, 1)  # (B, n, P)
            if idx is not None:
                bits = np.take_along_axis(bits, idx[..., None], 1) * valid[..., None]
            out["primitive_valid"] = bits.astype(np.float32)
        return out

    def _obs(self, slots: np.ndarray) -> dict[str, np.ndarray]:
        out = self._decode(slots, self._unpack(self.mask_bits[slots]), self._unpack(self.valid_bits[slots]))
        if self.fps_sizes[0]:
            out["fps1"], out["fps2"] = self.fps1[slots].astype(np.int64), self.fps2[slots].astype(np.int64)
        if self.state_dim:
            out["state"] = self.state[slots].copy()
        return out

    def _subsampled_obs(self, slots: np.ndarray, obs_cfg, rng: np.random.Generator,
                        keep_b: np.ndarray | None = None) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        """A fresh learner subsample of each stored (whole) observation (observations.draw_subsample),
        decoding only the drawn points; values rounded to float16 as acting's subsample is."""
        from hacman_drake.learning.observations import draw_subsample

        obj, valid = self._unpack(self.mask_bits[slots]), self._unpack(self.valid_bits[slots])  # obj within valid
        idx, real, pos = draw_subsample(valid, obj, obs_cfg, rng, keep_b)
        out = self._decode(slots, obj, valid, idx, real)
        for key in ("points", "flow"):
            out[key] = out[key].astype(np.float16).astype(np.float32)
        return out, pos

    def _sample_idx(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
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
        return idx

    def _transitions(self, idx: np.ndarray) -> dict:
        out = {"point": self.point[idx].astype(np.int64), "motion": self.motion[idx],
               "reward": self.reward[idx], "terminated": self.terminated[idx]}
        if self.num_primitives > 1:
            out["primitive"] = self.primitive[idx].astype(np.int64)
        return out

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict:
        idx = self._sample_idx(batch_size, rng)
        return {"obs": self._obs(self.t_slot[idx, 0]), "next_obs": self._obs(self.t_slot[idx, 1]),
                **self._transitions(idx)}

    def sample_subsampled(self, batch_size: int, rng: np.random.Generator, obs_cfg,
                          next_copies: int = 1) -> dict:
        """algo.replay_resample: transitions of whole stored observations, each s as a fresh learner
        subsample of `obs_cfg`'s counts that keeps the chosen point (`point` then indexes the
        subsample), and `next_copies` fresh subsamples of each s' (copy-major, next_copies * B rows:
        algo.target_subsamples)."""
        idx = self._sample_idx(batch_size, rng)
        out = self._transitions(idx)
        obs, out["point"] = self._subsampled_obs(self.t_slot[idx, 0], obs_cfg, rng, keep_b=out["point"])
        nxt, _ = self._subsampled_obs(np.tile(self.t_slot[idx, 1], next_copies), obs_cfg, rng)
        return {"obs": obs, "next_obs": nxt, **out}

    # ------------------------------------------------------------------ accounting
    def bytes_per_obs(self) -> int:
        return _row_bytes(self._obs_lay)

    def bytes_per_transition(self, mean_episode_length: float = 10.0) -> float:
        """Observation bytes (1 + 1/episode length slots) plus the transition record."""
        return self.bytes_per_obs() * (1.0 + 1.0 / mean_episode_length) + _row_bytes(self._tr_lay)

    def allocated_bytes(self) -> int:
        return sum(a.nbytes for a in self._arrays().values())

    @staticmethod
    def allocated_bytes_for(capacity: int, num_points: int, fps_sizes: tuple[int, int], flow: str = "rigid",
                            obs_capacity: int | None = None) -> int:
        """What `allocated_bytes` would be, without allocating (default 1.25x observation ring)."""
        oc = int(obs_capacity or int(1.25 * capacity) + 64)
        return (oc * _row_bytes(_obs_layout(num_points, tuple(fps_sizes), flow))
                + capacity * _row_bytes(_transition_layout(num_points)))

    def _arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in (*self._obs_lay, *self._tr_lay)}

    # ------------------------------------------------------------------ persistence
    def save(self, path: str) -> None:
        """Write the filled part only: the slots and transitions written so far (all, once wrapped)."""
        n_obs = min(self.obs_count, self.obs_capacity)
        meta = np.array([FORMAT, self.capacity, self.n, self.obs_capacity, self.obs_ptr, self.obs_count,
                         self.ptr, self.size, *self.fps_sizes, int(self.flow == "rigid")], np.int64)
        arrays = {k: getattr(self, k)[:n_obs] for k in self._obs_lay}
        arrays.update({k: getattr(self, k)[:self.size] for k in self._tr_lay})
        with open(path, "wb") as f:
            np.savez(f, meta=meta, **arrays)

    @classmethod
    def load(cls, path: str, backbone=None) -> "ReplayBuffer":
        """Load a saved buffer; `backbone` (as given to the constructor) must match its plan sizes."""
        with np.load(path) as z:
            meta = [int(v) for v in z["meta"]]
            if meta[0] != FORMAT or len(meta) != 11:
                raise ValueError(f"{path} is a replay buffer of format {meta[0] if len(meta) == 11 else 1}; "
                                 f"this build reads format {FORMAT}")
            _, cap, n, ocap, optr, ocount, ptr, size, f1, f2, rigid = meta
            # state, action and primitive sizes are the saved arrays' own (buffers saved before they
            # existed: 0, 3, 1)
            state_dim = int(z["state"].shape[1]) if "state" in z.files else 0
            prims = int(z["prim_bits"].shape[1]) if "prim_bits" in z.files else 1
            buf = cls(cap, n, ocap, (f1, f2), flow="rigid" if rigid else "dense", state_dim=state_dim,
                      action_dim=int(z["motion"].shape[1]), num_primitives=prims)
            if backbone is not None:
                from hacman_drake.learning.pointnet2 import fps_sizes as plan_sizes

                if tuple(plan_sizes(n, backbone)) != (f1, f2):
                    raise ValueError(f"{path} holds FPS plans of sizes {(f1, f2)}, the config needs "
                                     f"{tuple(plan_sizes(n, backbone))}")
                buf.backbone = backbone
            for k, arr in buf._arrays().items():
                saved = z[k]
                arr[: len(saved)] = saved
        buf.obs_ptr, buf.obs_count, buf.ptr, buf.size = optr, ocount, ptr, size
        return buf


assert set(LEARNER_KEYS) == {"points", "flow", "object_mask", "valid"}
